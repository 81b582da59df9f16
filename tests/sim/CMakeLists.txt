pilelab_add_tests(test_sim
  SOURCES test_contact_law.cpp
  LIBS pilelab_sim)

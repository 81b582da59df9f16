pilelab_add_tests(test_calib
  SOURCES test_mixture.cpp test_runner.cpp test_scaling.cpp test_contacts.cpp test_friction.cpp
          test_analysis.cpp
  LIBS pilelab_calib)

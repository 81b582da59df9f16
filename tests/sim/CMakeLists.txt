pilelab_add_tests(test_sim
  SOURCES
    test_contact_law.cpp
    test_determinism.cpp
    test_energy.cpp
    test_impacts.cpp
    test_observables.cpp
    test_rest.cpp
    test_tangential.cpp
  LIBS pilelab_sim)

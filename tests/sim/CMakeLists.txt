pilelab_add_tests(test_sim
  SOURCES
    test_contact_law.cpp
    test_determinism.cpp
    test_energy.cpp
    test_impacts.cpp
    test_observables.cpp
    test_poly_bench.cpp
    test_poly_column.cpp
    test_poly_contact.cpp
    test_poly_distance.cpp
    test_poly_engine.cpp
    test_poly_mass.cpp
    test_poly_voronoi.cpp
    test_rest.cpp
    test_rolling_tube.cpp
    test_tangential.cpp
  LIBS pilelab_sim)

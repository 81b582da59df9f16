pilelab_add_tests(test_vision
  SOURCES test_batch.cpp test_bad_input.cpp test_experiment_table.cpp test_measure_pile.cpp
          test_plane_map.cpp test_tilt.cpp test_lab.cpp
  LIBS pilelab_vision)
add_dependencies(test_vision pilelab) # the command-line tests run PILELAB_EXE

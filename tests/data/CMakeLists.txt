pilelab_add_tests(test_data
  SOURCES test_lammps_dump.cpp test_run_file.cpp test_run_file_poly.cpp
  LIBS pilelab_data pilelab_sim)

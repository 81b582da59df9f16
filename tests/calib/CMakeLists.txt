pilelab_add_tests(test_calib
  SOURCES test_mixture.cpp test_runner.cpp test_scaling.cpp
  LIBS pilelab_calib)

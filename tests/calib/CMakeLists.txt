pilelab_add_tests(test_calib
  SOURCES test_mixture.cpp test_runner.cpp test_scaling.cpp
  LIBS pilelab_calib)
# calibration (calib/calibrate.h, pilelab calibrate): surrogate, data, CLI, twin experiment
pilelab_add_tests(test_calib_calibrate
  SOURCES test_calib_surrogate.cpp
  LIBS pilelab_calib)
add_dependencies(test_calib_calibrate pilelab) # the command-line tests run PILELAB_EXE

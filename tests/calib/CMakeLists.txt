pilelab_add_tests(test_calib
  SOURCES test_mixture.cpp test_runner.cpp test_scaling.cpp test_contacts.cpp test_friction.cpp
          test_analysis.cpp
  LIBS pilelab_calib)
# calibration (calib/calibrate.h, pilelab calibrate): surrogate, NLopt layer, bad input through
# the command, twin experiment with cache and resume
pilelab_add_tests(test_calib_calibrate
  SOURCES test_calib_surrogate.cpp test_calib_optimizer.cpp test_calib_cli.cpp test_calib_data.cpp
          test_calib_twin.cpp test_calib_voronoi.cpp
  LIBS pilelab_calib pilelab_apps
  COST 200) # the twin at R_i/d = 10 takes ~3 min: start these first
add_dependencies(test_calib_calibrate pilelab) # the command-line tests run PILELAB_EXE

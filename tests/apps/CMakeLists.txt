pilelab_add_tests(test_apps
  SOURCES test_bad_input.cpp test_cli.cpp test_config.cpp test_lab_view.cpp
  LIBS pilelab_apps pilelab_vision)
add_dependencies(test_apps pilelab)
# the sweeps' tests run whole sweeps: the sanitizer job (-DPILELAB_SANITIZE=ON) leaves them out
if(PILELAB_SANITIZE)
  return()
endif()
find_package(ZLIB REQUIRED) # tests/render/pdf_text.h reads the figures' PDF back
pilelab_add_tests(test_sweep SOURCES test_sweep.cpp LIBS pilelab_calib pilelab_plots ZLIB::ZLIB)
add_dependencies(test_sweep pilelab)
pilelab_add_tests(test_sweep_voronoi SOURCES test_sweep_voronoi.cpp LIBS pilelab_calib COST 60)
add_dependencies(test_sweep_voronoi pilelab)

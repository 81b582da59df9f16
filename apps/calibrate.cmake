# pilelab calibrate (apps/cmd_calibrate*.cpp): the calibration library and PLplot for the plot.
if(NOT TARGET PkgConfig::PLPLOT)
  pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)
endif()
target_sources(pilelab PRIVATE cmd_calibrate.cpp cmd_calibrate_report.cpp)
target_link_libraries(pilelab PRIVATE pilelab_calib PkgConfig::PLPLOT)

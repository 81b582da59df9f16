# pilelab calibrate (apps/cmd_calibrate*.cpp): the calibration library; the plot goes through
# pilelab_plots (render/plots.h), the one figure style.
target_sources(pilelab PRIVATE cmd_calibrate.cpp cmd_calibrate_report.cpp)
target_link_libraries(pilelab PRIVATE pilelab_calib pilelab_plots)

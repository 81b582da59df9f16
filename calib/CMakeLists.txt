# pilelab_calib: mixture theory, scaling-law fits, calibration. Reads sim/ and data/.
add_library(pilelab_calib STATIC
  mixture.cpp
  runner.cpp
  scaling.cpp
)
add_library(pilelab::calib ALIAS pilelab_calib)
target_include_directories(pilelab_calib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pilelab_calib PUBLIC pilelab_data pilelab_sim pilelab_version PRIVATE pilelab_warnings)

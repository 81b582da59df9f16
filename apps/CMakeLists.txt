# pilelab: the command-line front end (TOML and CLI parsing live here, nowhere below).
# pilelab_apps: configuration reading and terminal helpers, shared by the command and its tests.
add_library(pilelab_apps STATIC
  config.cpp
  toml_reader.cpp
  terminal.cpp
)
target_include_directories(pilelab_apps PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pilelab_apps PUBLIC pilelab_data pilelab_sim tomlplusplus::tomlplusplus
                      PRIVATE pilelab_warnings)

add_executable(pilelab
  cmd_bench.cpp
  cmd_render.cpp
  cmd_simulate.cpp
  cmd_sweep.cpp cmd_analyze.cpp
  cmd_vision.cpp
  main.cpp
)
target_link_libraries(pilelab PRIVATE pilelab_apps pilelab_data pilelab_sim pilelab_vision
                      pilelab_render pilelab_version CLI11::CLI11 pilelab_warnings
                      pilelab_calib pilelab_plots)
include(calibrate.cmake) # pilelab calibrate

# pilelab: the command-line front end (TOML and CLI parsing live here, nowhere below).
add_executable(pilelab
  cmd_bench.cpp
  cmd_simulate.cpp
  cmd_vision.cpp
  config.cpp
  main.cpp
  terminal.cpp
)
target_link_libraries(pilelab PRIVATE pilelab_data pilelab_sim pilelab_vision pilelab_version
                      tomlplusplus::tomlplusplus CLI11::CLI11 pilelab_warnings)

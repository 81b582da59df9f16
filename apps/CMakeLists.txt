# pilelab: the command-line front end (TOML and CLI parsing live here, nowhere below).
add_executable(pilelab
  cmd_bench.cpp
  cmd_render.cpp
  cmd_simulate.cpp
  config.cpp
  main.cpp
  terminal.cpp
)
target_link_libraries(pilelab PRIVATE pilelab_render pilelab_data pilelab_sim pilelab_version
                      tomlplusplus::tomlplusplus CLI11::CLI11 pilelab_warnings)

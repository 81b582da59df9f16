# Benchmarks (executables, not tests: their timings depend on the machine and its load).
# pilelab_bench_render: render frame times on synthetic piles (render/README.md has results).
add_executable(pilelab_bench_render bench_render.cpp)
target_link_libraries(pilelab_bench_render PRIVATE pilelab_render pilelab_warnings)

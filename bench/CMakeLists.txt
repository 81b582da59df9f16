# benchmarks: see bench/README.md
# ---- vision (vision/README.md): bench_vision timing | accuracy | tilt
add_executable(bench_vision bench_vision.cpp)
target_link_libraries(bench_vision PRIVATE pilelab_vision pilelab_warnings)

# Benchmarks (executables, not tests: their timings depend on the machine and its load).
# pilelab_bench_render: render frame times on synthetic piles (render/README.md has results).
add_executable(pilelab_bench_render bench_render.cpp)
target_link_libraries(pilelab_bench_render PRIVATE pilelab_render pilelab_warnings)

# bench_poly: the Voronoi engine alone, for profiling (callgrind) and state hashes.
add_executable(bench_poly bench_poly.cpp)
target_link_libraries(bench_poly PRIVATE pilelab_sim pilelab_warnings)

# bench_sphere: the sphere engine alone, for profiling (callgrind) and state hashes.
add_executable(bench_sphere bench_sphere.cpp)
target_link_libraries(bench_sphere PRIVATE pilelab_apps pilelab_warnings)

# benchmarks: see bench/README.md
# ---- vision (vision/README.md): bench_vision timing | accuracy | tilt
add_executable(bench_vision bench_vision.cpp)
target_link_libraries(bench_vision PRIVATE pilelab_vision pilelab_warnings)

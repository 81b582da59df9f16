// SPDX-License-Identifier: MIT
// When to use OpenMP threads. A parallel region costs a fork and a barrier (microseconds on an
// idle machine, up to a scheduler time slice on a busy one), so loops over fewer items than
// parallel_min_items() run on the calling thread. Results do not depend on it (every loop is
// deterministic whatever the number of threads); tests set it to 0 to exercise the threads.
#pragma once

#include <cstddef>

#include <omp.h>

namespace pilelab::sim {

/// Items (grains or pairs) below which a loop runs serially; 0 = always parallel.
inline std::size_t& parallel_min_items() {
    static std::size_t n = 2048;
    return n;
}

/// Threads to use for a loop over n items.
inline int threads_for(std::size_t n) {
    return n >= parallel_min_items() ? omp_get_max_threads() : 1;
}

/// Scoped accumulation of wall time (omp_get_wtime) into one counter (s).
class ScopedTimer {
public:
    explicit ScopedTimer(double& acc) : acc_(acc), t0_(omp_get_wtime()) {}
    ~ScopedTimer() { acc_ += omp_get_wtime() - t0_; }
    ScopedTimer(const ScopedTimer&) = delete;
    ScopedTimer& operator=(const ScopedTimer&) = delete;

private:
    double& acc_;
    double t0_;
};

} // namespace pilelab::sim

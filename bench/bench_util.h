// SPDX-License-Identifier: MIT
// Small helpers the engine benchmarks share: the process's CPU time and a state hash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <sys/resource.h>

namespace pilelab::bench {

/// User + system CPU time of the process so far (s).
inline double cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

/// FNV-1a over raw bytes: equal state, equal hash (bitwise checks across builds and threads).
struct Hash {
    std::uint64_t h = 1469598103934665603ull;
    void add(const void* p, std::size_t n) {
        const auto* c = static_cast<const unsigned char*>(p);
        for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
    }
};

} // namespace pilelab::bench

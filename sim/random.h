// SPDX-License-Identifier: MIT
// Seeded random numbers with conversions that are the same on every platform (the standard
// distributions are implementation-defined). One Rng per purpose, seeded by mix_seed(seed, tag).
#pragma once

#include <cstdint>
#include <random>
#include <utility>
#include <vector>

namespace pilelab::sim {

/// A distinct, well-mixed seed for each purpose derived from the run's seed.
inline std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t tag) {
    std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (tag + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

class Rng {
public:
    explicit Rng(std::uint64_t seed) : e_(seed) {}
    /// Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(e_() >> 11) * 0x1.0p-53; }
    double uniform(double a, double b) { return a + (b - a) * uniform(); }
    /// Uniform integer in [0, n), unbiased (rejection of the incomplete top range).
    std::uint64_t below(std::uint64_t n) {
        const std::uint64_t lim = UINT64_MAX - UINT64_MAX % n;
        std::uint64_t x = e_();
        while (x >= lim) x = e_();
        return x % n;
    }
    template <class T>
    void shuffle(std::vector<T>& v) {
        for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[below(i)]);
    }
    std::uint64_t next() { return e_(); }

private:
    std::mt19937_64 e_;
};

} // namespace pilelab::sim

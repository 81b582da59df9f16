// SPDX-License-Identifier: MIT
// The sphere benchmark column shared by `pilelab bench` (shape sphere) and bench_sphere.
#pragma once

#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>

#include "sim/settings.h"

namespace pilelab::bench {

/// Settings of a poured sphere column of about `n` grains at aspect ratio `alpha` (d = 2 mm).
inline sim::Settings sphere_bench_settings(std::size_t n, double alpha) {
    sim::Settings s;
    const double d = s.grains.diameter_m, p = s.grains.polydispersity;
    const double v = sim::pi / 6 * d * d * d * (1 + p * p);
    const double R = std::cbrt(static_cast<double>(n) * v / (0.57 * sim::pi * alpha));
    s.column.radius_m = R;
    s.column.height_m = alpha * R;
    s.column.settle_speed_m_s = 3e-3; // a benchmark column needs to be still, not perfectly so
    s.seed = 1;
    return s;
}

/// The cache file of that column's poured packing in folder `dir`.
inline std::string sphere_bench_cache_file(const std::string& dir, std::size_t n, double alpha) {
    std::ostringstream name;
    name << dir << "/bench_sphere_n" << n << "_a" << alpha << "_v1.h5";
    return name.str();
}

} // namespace pilelab::bench

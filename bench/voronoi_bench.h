// SPDX-License-Identifier: MIT
// The Voronoi benchmark column shared by `pilelab bench --shape voronoi` and bench_poly.
#pragma once

#include <cmath>
#include <cstddef>

#include "sim/settings.h"

namespace pilelab::bench {

/// Settings of a Voronoi column of about n grains at aspect ratio alpha (d = 2 mm, phi_i = 0.8,
/// a 1:1 glass/sand mixture): n = 0.8 pi R^2 H / d^3, H = alpha R.
inline sim::Settings voronoi_bench_settings(std::size_t n, double alpha) {
    sim::Settings s;
    s.grains.shape = sim::GrainShape::voronoi;
    s.column.packing = sim::PackingSource::voronoi;
    s.base.kind = sim::BaseKind::flat; // what Voronoi grains stand on
    const double d = s.grains.diameter_m;
    const double R = std::cbrt(static_cast<double>(n) * d * d * d / (0.8 * sim::pi * alpha));
    s.column.radius_m = R;
    s.column.height_m = alpha * R;
    s.grains.species = {{"glass", 0.5, 2678, 0.3, 0.4}, {"sand", 0.5, 2664, 0.6, 0.4}};
    s.seed = 1;
    return s;
}

} // namespace pilelab::bench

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

/// The lab's own column with the paper's grains (examples/lab_column.toml, `pilelab bench --job
/// lab`): R_i = 23 mm, H_i = 50 mm, 2 mm Voronoi cells rounded by R_s = 0.1 mm, phi_i = 0.8,
/// glass-like mu = 0.3 on mu_w = 0.4, rho = 2500 kg/m^3, released at once, run to rest (at most
/// 1.5 s); about 8,300 grains. Everything else at its default.
inline sim::Settings lab_column_settings() {
    sim::Settings s;
    s.seed = 1;
    s.grains.shape = sim::GrainShape::voronoi;
    s.grains.diameter_m = 0.002;
    s.grains.sphero_radius_over_d = 0.05;
    s.grains.species = {{"glass", 1.0, 2500, 0.3, 0.4}};
    s.column.radius_m = 0.023;
    s.column.height_m = 0.05;
    s.column.packing = sim::PackingSource::voronoi;
    s.column.solid_fraction = 0.8;
    s.base.kind = sim::BaseKind::flat;
    s.time.t_end_s = 1.5;
    s.output.snapshot_interval_s = 0.02;
    return s;
}

} // namespace pilelab::bench

// SPDX-License-Identifier: MIT
// Small worlds built by hand for the sim tests.
#pragma once

#include <vector>

#include "sim/contact_law.h"
#include "sim/world.h"

namespace pilelab::test {

using sim::Vec3;

struct Ball {
    Vec3 x = Vec3::Zero();
    Vec3 v = Vec3::Zero();
    Vec3 w = Vec3::Zero();
    double r = 1e-3;
    int species = 0;
    bool fixed = false;
};

/// Contact parameters with dt = t_c / dt_div for the lightest pair of `balls`.
inline sim::ContactParams params(const std::vector<Ball>& balls, double kn, double e, double mu,
                                 double dt_div = 20.0, double density = 2650.0) {
    sim::ContactParams c;
    c.kn = kn;
    c.kt = 2.0 / 7.0 * kn;
    c.zeta = sim::damping_ratio(e);
    c.friction.n_species = 2;
    for (auto& row : c.friction.mu) row.fill(mu);
    c.friction.mu_base.fill(mu);
    c.friction.mu_tube = mu;
    double m_min = 1e300;
    for (const auto& b : balls)
        m_min = std::min(m_min, density * 4.0 / 3.0 * sim::pi * b.r * b.r * b.r);
    c.dt = sim::contact_time(kn, 0.5 * m_min) / dt_div;
    return c;
}

/// A world of the given balls (mobile first, then fixed), flat base plane at plane_z.
inline sim::World make_world(const std::vector<Ball>& balls, const sim::ContactParams& c,
                             double plane_z = -1.0, double density = 2650.0, double skin = 2e-4) {
    sim::Particles p;
    p.resize(balls.size());
    std::size_t out = 0;
    for (int pass = 0; pass < 2; ++pass)
        for (std::size_t k = 0; k < balls.size(); ++k) {
            const Ball& b = balls[k];
            if (b.fixed != (pass == 1)) continue;
            const double m = density * 4.0 / 3.0 * sim::pi * b.r * b.r * b.r;
            const double I = 0.4 * m * b.r * b.r;
            p.x[out] = b.x;
            p.v[out] = b.v;
            p.w[out] = b.w;
            p.r[out] = b.r;
            p.m[out] = m;
            p.inv_m[out] = 1 / m;
            p.inertia[out] = Vec3::Constant(I);
            p.inv_inertia[out] = Vec3::Constant(1 / I);
            p.species[out] = static_cast<std::uint8_t>(b.species);
            p.id[out] = static_cast<std::uint32_t>(k);
            if (pass == 0) p.n_mobile = out + 1;
            ++out;
        }
    sim::World w(std::move(p), c, plane_z, skin, 0.0);
    return w;
}

} // namespace pilelab::test

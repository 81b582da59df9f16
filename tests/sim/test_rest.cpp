// SPDX-License-Identifier: MIT
// A settled column at rest stays at rest: the pour builder settles a small column inside the
// tube, the residual motion is removed (v = w = 0; a grain that settled spinning about a
// contact normal keeps spinning in this law, which has no twisting resistance), and stepping on
// for 0.2 s must leave every grain where it is (below 1e-3 d) with a negligible kinetic energy.
// The tangential springs are undamped (physics.md 2.2), so micro-oscillations of the contact
// network persist; they must not grow into motion.
#include <catch2/catch.hpp>

#include "sim/scenario.h"

using namespace pilelab;

TEST_CASE("a settled pile at rest stays at rest", "[sim][rest]") {
    sim::Settings s;
    s.column.radius_m = 0.006;
    s.column.height_m = 0.008;
    s.base.kind = sim::BaseKind::rough;
    s.base.half_width_m = 0.01;
    s.seed = 5;
    s.column.settle_speed_m_s = 1e-4; // settle well below the default 1 mm/s
    const sim::Scenario sc = sim::resolve_scenario(s, sim::pour_stats(s));
    sim::FillReport rep;
    sim::World w = sim::build_sphere_column(sc, {}, &rep);
    REQUIRE(rep.grains > 100);
    auto& p = w.particles();
    std::vector<sim::Vec3> x0(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        x0[p.id[i]] = p.x[i];
        p.v[i].setZero();
        p.w[i].setZero();
    }
    const auto steps = static_cast<int>(0.2 / w.dt());
    double ke_max = 0;
    for (int k = 0; k < steps; ++k) {
        w.step();
        if (k % 100 == 0) ke_max = std::max(ke_max, w.energy().kinetic_translational);
    }
    double moved = 0;
    for (std::size_t i = 0; i < p.n_mobile; ++i)
        moved = std::max(moved, (p.x[i] - x0[p.id[i]]).norm());
    INFO("max displacement " << moved << " m, max KE " << ke_max << " J, " << rep.grains
                             << " grains");
    CHECK(moved < 1e-3 * s.grains.diameter_m);
    // below a millionth of the work needed to lift the column by one grain diameter
    double weight = 0;
    for (std::size_t i = 0; i < p.n_mobile; ++i) weight += p.m[i] * sim::g_earth;
    CHECK(ke_max < 1e-6 * weight * s.grains.diameter_m);
}

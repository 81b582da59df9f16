// SPDX-License-Identifier: MIT
// Rolling resistance (optional, off by default) and the tube.
#include <cmath>

#include <catch2/catch.hpp>

#include "sim/scenario.h"

#include "fixtures.h"

using namespace pilelab;
using pilelab::sim::Vec3;
using pilelab::test::Ball;

namespace {

/// A sphere rolling without slip on the base: distance to stop and final speed.
std::pair<double, double> roll(double mu_roll, double v0, double t_max) {
    std::vector<Ball> balls(1);
    const double r = 1e-3, m = 2650 * 4.0 / 3.0 * sim::pi * r * r * r;
    balls[0].x = Vec3(0, 0, r - m * sim::g_earth / 2000);
    balls[0].v = Vec3(v0, 0, 0);
    balls[0].w = Vec3(0, v0 / r, 0); // rolling: v = w r
    auto c = test::params(balls, 2000, 0.5, 0.5);
    c.rolling = mu_roll > 0 ? sim::RollingModel::epsd : sim::RollingModel::none;
    c.mu_roll = mu_roll;
    sim::World w = test::make_world(balls, c, 0.0);
    w.prime();
    while (w.time() < t_max) w.step();
    return {w.particles().x[0].x(), w.particles().v[0].x()};
}

} // namespace

TEST_CASE("without rolling resistance a sphere rolls on", "[sim][rolling]") {
    const auto [s, v] = roll(0.0, 0.05, 0.2);
    CHECK(v == Approx(0.05).epsilon(1e-3));
    CHECK(s == Approx(0.05 * 0.2).epsilon(2e-3));
}

TEST_CASE("EPSD rolling resistance stops a rolling sphere where the constant torque predicts",
          "[sim][rolling]") {
    // |M_r| = mu_r R* |F_n| (R* = r on a wall) while rolling: (7/5) m a = -mu_r m g, so the sphere
    // stops after s = 7 v0^2 / (10 mu_r g); the elastic part of the EPSD spring adds a rocking
    // amplitude of order M/k_r, far below the tolerance.
    // After stopping, the undamped EPSD spring (model C without its dashpot, as LIGGGHTS epsd2)
    // keeps rocking the sphere in place: it must not drift.
    for (double mu_r : {0.05, 0.1}) {
        const double v0 = 0.05;
        const auto [s, v] = roll(mu_r, v0, 0.5);
        const auto [s_later, v_later] = roll(mu_r, v0, 0.6);
        const double expect = 7 * v0 * v0 / (10 * mu_r * sim::g_earth);
        INFO("mu_r = " << mu_r << ": stopped after " << s << " m, expected " << expect);
        CHECK(s == Approx(expect).epsilon(0.01));
        CHECK(std::abs(s_later - s) < 1e-3 * expect);
        CHECK(std::abs(v) < 0.02 * v0);
        CHECK(std::abs(v_later) < 0.02 * v0);
    }
}

TEST_CASE("a lifted tube rises at its speed and releases grains from below", "[sim][tube]") {
    sim::Settings s;
    s.column.radius_m = 0.005;
    s.column.height_m = 0.01;
    s.base.half_width_m = 0.015;
    s.tube.lift_speed_m_s = 0.05;
    s.seed = 3;
    const sim::Scenario sc = sim::resolve_scenario(s, sim::pour_stats(s));
    sim::World w = sim::build_sphere_column(sc, {}, nullptr);
    sim::release_tube(w, sc);
    REQUIRE(w.tube().active);
    w.prime();
    double r_out = 0, r_in_max = 0;
    while (w.time() < 0.1) {
        w.step();
        const auto& p = w.particles();
        for (std::size_t i = 0; i < p.n_mobile; ++i)
            if (p.x[i].z() > w.tube().rim_z + p.r[i]) // still inside the tube: confined
                r_in_max = std::max(r_in_max, std::hypot(p.x[i].x(), p.x[i].y()) + p.r[i]);
            else
                r_out = std::max(r_out, std::hypot(p.x[i].x(), p.x[i].y()));
    }
    CHECK(r_in_max < s.column.radius_m + 1e-4);
    CHECK(w.tube().rim_z == Approx(sc.plane_z + 0.05 * w.time()).epsilon(1e-9));
    CHECK(r_out > s.column.radius_m); // grains below the rim flowed out
}

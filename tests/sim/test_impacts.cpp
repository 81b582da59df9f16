// SPDX-License-Identifier: MIT
// Binary impacts against the linear spring-dashpot (physics.md 2.2): e fixes gamma_n through
// e = exp(-gamma/2 pi / sqrt(K/m_e - gamma^2/4)), which holds exactly for the continuous model
// when the normal does not turn during the contact (head-on, and any impact on a wall).
//
// Tolerances: the velocity-Verlet discretisation with the window-averaged force
// (sim/contact_law.h) deviates from e by at most +1.5 % (e = 0.1), 0.3 % (e = 0.5) and 0.05 %
// (e = 0.9) at the default dt = t_c/20, whatever the phase of the impact within a step (swept
// in a 1-D model of the same scheme); the error falls as dt^2 (< 0.3 % at t_c/50). The plain
// scheme (force at the step point) is 13-29 % off at e = 0.1.
#include <cmath>

#include <catch2/catch.hpp>

#include "fixtures.h"

using namespace pilelab;
using pilelab::sim::Vec3;
using pilelab::test::Ball;

namespace {

double tolerance(double e) {
    return e < 0.3 ? 0.016 : (e < 0.7 ? 0.004 : 0.0005);
}

/// Steps until balls 0 and 1 separate; -v_n(after)/v_n(before) with the normal taken at the
/// first touch (before) and at separation (after).
double pair_restitution(sim::World& w) {
    auto& p = w.particles();
    // storage order changes when the list re-sorts grains: always look grains up by id
    auto a = [&] { return p.index_of_id[0]; };
    auto b = [&] { return p.index_of_id[1]; };
    const Vec3 v_rel0 = p.v[a()] - p.v[b()]; // ballistic until the first touch (no gravity)
    w.prime();
    bool touched = false;
    double vn0 = 0;
    for (int s = 0; s < 2000000; ++s) {
        w.step();
        const double gap = (p.x[a()] - p.x[b()]).norm() - p.r[a()] - p.r[b()];
        if (gap < 0 && !touched) {
            touched = true;
            vn0 = v_rel0.dot((p.x[a()] - p.x[b()]).normalized());
        }
        if (touched && gap > 0) break;
    }
    REQUIRE(touched);
    // a contact acts over the half step around each step point: let the last kick finish
    w.step();
    w.step();
    const Vec3 n = (p.x[a()] - p.x[b()]).normalized();
    return -(p.v[a()] - p.v[b()]).dot(n) / vn0;
}

double head_on(double e, double dt_div, double offset) {
    std::vector<Ball> balls(2);
    balls[0].x = Vec3(-1.2e-3 - offset, 0, 0);
    balls[0].v = Vec3(0.5, 0, 0);
    balls[1].x = Vec3(1.2e-3, 0, 0);
    balls[1].v = Vec3(-0.5, 0, 0);
    balls[1].r = 1.1e-3; // unequal sizes: the reduced mass must be used
    auto c = test::params(balls, 2000, e, 0.4, dt_div);
    sim::World w = test::make_world(balls, c);
    w.set_gravity(0);
    return pair_restitution(w);
}

double oblique_pair(double e, double mu, double dt_div) {
    std::vector<Ball> balls(2);
    balls[0].x = Vec3(-1.0e-3, 0.6e-3, 0);
    balls[0].v = Vec3(0.4, -0.1, 0.05);
    balls[0].w = Vec3(0, 0, 30);
    balls[1].x = Vec3(1.0e-3, -0.6e-3, 0);
    balls[1].v = Vec3(-0.4, 0.1, 0);
    auto c = test::params(balls, 2000, e, mu, dt_div);
    sim::World w = test::make_world(balls, c);
    w.set_gravity(0);
    return pair_restitution(w);
}

double wall_impact(double e, double angle_deg, double dt_div, double height) {
    std::vector<Ball> balls(1);
    const double a = angle_deg * sim::pi / 180;
    balls[0].x = Vec3(0, 0, height);
    balls[0].v = Vec3(0.3 * std::sin(a), 0, -0.3 * std::cos(a));
    balls[0].w = Vec3(0, 20, 0);
    auto c = test::params(balls, 2000, e, 0.4);
    c.dt = sim::contact_time(2000, 2650 * 4.0 / 3.0 * sim::pi * 1e-9) / dt_div;
    sim::World w = test::make_world(balls, c, 0.0);
    w.set_gravity(0);
    w.prime();
    auto& p = w.particles();
    const double vn0 = p.v[0].z();
    bool touched = false;
    for (int s = 0; s < 2000000; ++s) {
        w.step();
        if (p.x[0].z() < p.r[0]) touched = true;
        if (touched && p.x[0].z() > p.r[0]) break;
    }
    REQUIRE(touched);
    w.step();
    w.step();
    return -p.v[0].z() / vn0;
}

} // namespace

TEST_CASE("head-on impacts give the configured restitution", "[sim][contact]") {
    for (double e : {0.1, 0.5, 0.9})
        for (double offset : {0.0, 3.1e-6, 7.7e-6}) { // different phases within a step
            const double got = head_on(e, 20, offset);
            INFO("e = " << e << ", offset " << offset << ": measured " << got);
            CHECK(std::abs(got / e - 1) < tolerance(e));
        }
}

TEST_CASE("impacts on the base at an angle give the configured restitution", "[sim][contact]") {
    for (double e : {0.1, 0.5, 0.9})
        for (double angle : {0.0, 25.0, 40.0, 60.0}) {
            const double got = wall_impact(e, angle, 20, 1.2e-3);
            INFO("e = " << e << ", angle " << angle << " deg: measured " << got);
            CHECK(std::abs(got / e - 1) < tolerance(e));
        }
}

TEST_CASE("restitution converges with the time step", "[sim][contact]") {
    for (double e : {0.1, 0.5, 0.9}) {
        const double h = head_on(e, 50, 0.0), wl = wall_impact(e, 40, 50, 1.2e-3);
        INFO("e = " << e << ": head-on " << h << ", wall " << wl << " at dt = t_c/50");
        CHECK(std::abs(h / e - 1) < 0.003);
        CHECK(std::abs(wl / e - 1) < 0.003);
    }
}

TEST_CASE("oblique pair impacts match the converged solution", "[sim][contact]") {
    // the contact normal turns while the grains slide past each other, so the continuous model
    // itself deviates from e (0.1013 for e = 0.1 and mu = 0.5); the discrete one must match it,
    // with twice the head-on tolerance (the turning normal adds its own O(dt^2) error)
    for (double e : {0.1, 0.5, 0.9}) {
        const double ref = oblique_pair(e, 0.5, 1000);
        const double got = oblique_pair(e, 0.5, 20);
        INFO("e = " << e << ": measured " << got << ", converged " << ref);
        CHECK(std::abs(got / ref - 1) < 2 * tolerance(e));
        CHECK(std::abs(ref / e - 1) < 0.05);
    }
}

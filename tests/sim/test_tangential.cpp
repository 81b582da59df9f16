// SPDX-License-Identifier: MIT
// The tangential law of physics.md 2.2 against hand calculations: the spring, the Coulomb cap
// with truncation, the history kept in the tangent plane, and its lifetime in the engine.
#include <cmath>

#include <catch2/catch.hpp>

#include "fixtures.h"

using namespace pilelab;
using pilelab::sim::Vec3;
using pilelab::test::Ball;

TEST_CASE("tangential spring below the cap", "[sim][tangential]") {
    Vec3 xi = Vec3::Zero();
    const Vec3 n = Vec3::UnitZ();
    const Vec3 vt(0.01, 0, 0);
    const double kt = 500, dt = 1e-5, cap = 1.0;
    Vec3 f;
    for (int k = 0; k < 10; ++k) f = sim::tangential_force_spec(xi, n, vt, dt, kt, cap);
    // xi = 10 * vt * dt = 1e-6 m, F = -kt xi = -5e-4 N
    CHECK(xi.x() == Approx(1e-6).epsilon(1e-12));
    CHECK(f.x() == Approx(-5e-4).epsilon(1e-12));
    CHECK(f.y() == 0.0);
}

TEST_CASE("Coulomb cap truncates the history", "[sim][tangential]") {
    Vec3 xi(4e-6, 3e-6, 0); // |xi| = 5e-6, kt |xi| = 2.5e-3 N
    const double kt = 500, cap = 1e-3;
    const Vec3 f = sim::tangential_force_spec(xi, Vec3::UnitZ(), Vec3::Zero(), 1e-5, kt, cap);
    CHECK(f.norm() == Approx(cap).epsilon(1e-12));
    CHECK(xi.norm() == Approx(cap / kt).epsilon(1e-12));
    // direction kept: xi parallel to the old one, force opposite to it
    CHECK(xi.x() / xi.y() == Approx(4.0 / 3.0));
    CHECK(f.dot(xi) < 0);
}

TEST_CASE("history turns with the tangent plane and keeps its length", "[sim][tangential]") {
    Vec3 xi(2e-6, 0, 0);
    const Vec3 n = Vec3(1, 0, 1).normalized(); // normal tilted by 45 degrees
    sim::tangential_force_spec(xi, n, Vec3::Zero(), 1e-5, 500, 1.0);
    CHECK(xi.dot(n) == Approx(0.0).margin(1e-18));
    CHECK(xi.norm() == Approx(2e-6).epsilon(1e-12));
}

TEST_CASE("LAMMPS form: spring plus damper on the cap", "[sim][tangential]") {
    Vec3 xi(1e-5, 0, 0);
    const Vec3 vt(0.1, 0, 0);
    const double kt = 500, ct = 0.01, cap = 1e-3, dt = 1e-5;
    const Vec3 f = sim::tangential_force_gamma(xi, Vec3::UnitZ(), vt, dt, kt, ct, cap);
    // uncapped: -(kt (1e-5 + 1e-6) + ct 0.1) = -6.5e-3 -> capped to 1e-3, and xi such that
    // kt xi + ct vt = cap
    CHECK(f.norm() == Approx(cap));
    CHECK(kt * xi.x() + ct * vt.x() == Approx(cap));
}

TEST_CASE("a sliding sphere starts rolling at 5/7 of its speed", "[sim][tangential]") {
    // Classical result: friction mu m g decelerates the centre and spins the sphere up until
    // v = r w; then v = 5/7 v0 at t = 2 v0 / (7 mu g), whatever mu.
    for (double mu : {0.2, 0.5}) {
        std::vector<Ball> balls(1);
        const double m = 2650 * 4.0 / 3.0 * sim::pi * 1e-9;
        balls[0].x = Vec3(0, 0, 1e-3 - m * sim::g_earth / 2000); // resting overlap m g / k_n
        balls[0].v = Vec3(0.2, 0, 0);
        auto c = test::params(balls, 2000, 0.5, mu);
        c.dt = sim::contact_time(2000, 2650 * 4.0 / 3.0 * sim::pi * 1e-9) / 50;
        sim::World w = test::make_world(balls, c, 0.0);
        w.prime();
        auto& p = w.particles();
        const double t_roll = 2 * 0.2 / (7 * mu * sim::g_earth);
        double t_slip_end = -1;
        for (int s = 0; w.time() < 2 * t_roll; ++s) {
            w.step();
            const double slip = p.v[0].x() - p.r[0] * p.w[0].y(); // contact point speed
            if (t_slip_end < 0 && slip < 1e-4) t_slip_end = w.time();
        }
        INFO("mu = " << mu);
        CHECK(p.v[0].x() == Approx(5.0 / 7.0 * 0.2).epsilon(0.01));
        CHECK(p.r[0] * p.w[0].y() == Approx(p.v[0].x()).epsilon(0.01));
        CHECK(t_slip_end == Approx(t_roll).epsilon(0.03));
    }
}

TEST_CASE("contact history lives as long as the contact", "[sim][tangential]") {
    // a sphere resting on a fixed one (at its equilibrium overlap) is sheared, then lifted off
    std::vector<Ball> balls(2);
    balls[0].x = Vec3(0, 0, 0);
    balls[0].fixed = true;
    const double m = 2650 * 4.0 / 3.0 * sim::pi * 1e-9;
    balls[1].x = Vec3(0, 0, 2e-3 - m * sim::g_earth / 2000);
    balls[1].v = Vec3(0.002, 0, 0);
    auto c = test::params(balls, 2000, 0.5, 0.5);
    sim::World w = test::make_world(balls, c);
    w.prime();
    for (int s = 0; s < 20; ++s) w.step();
    REQUIRE(w.neighbors().size() == 1);
    CHECK(w.neighbors().contacts.xi[0].norm() > 0);
    CHECK(w.touching_pairs() == 1);
    // lifted off: the history is cleared, and a new contact starts from zero
    auto& p = w.particles();
    const std::uint32_t g = p.index_of_id[1];
    p.x[g].z() += 1e-4;
    w.step();
    w.step();
    CHECK(w.neighbors().contacts.xi[0].norm() == 0.0);
    CHECK(w.neighbors().contacts.fn[0] == 0.0);
    CHECK(w.touching_pairs() == 0);
}

TEST_CASE("a list rebuild carries the history of touching pairs by stable id",
          "[sim][tangential]") {
    // a small cluster of touching spheres; give every pair a history derived from its ids,
    // shuffle the storage (spatial sort) and rebuild: each pair must find its own history
    sim::Particles p;
    const int n = 27;
    p.resize(n);
    for (int k = 0; k < n; ++k) {
        p.x[k] = Vec3(1.9e-3 * (k % 3) + 1e-5 * (k % 5), 1.9e-3 * ((k / 3) % 3), 1.9e-3 * (k / 9));
        p.r[k] = 1e-3;
        p.m[k] = 1e-5;
        p.id[k] = static_cast<std::uint32_t>(n - 1 - k); // ids in reverse storage order
    }
    p.n_mobile = n;
    p.rebuild_index_of_id();
    sim::NeighborList nl;
    nl.configure(2e-4, 0.0);
    nl.rebuild(p, false);
    REQUIRE(nl.size() > 20);
    auto tag = [](std::uint32_t a, std::uint32_t b) {
        Vec3 t(1e-9 * a, 1e-9 * b, 1e-9 * (100.0 * a + b));
        return t;
    };
    for (std::size_t k = 0; k < nl.size(); ++k) {
        nl.contacts.xi[k] = tag(p.id[nl.first[k]], p.id[nl.second[k]]);
        nl.contacts.fn[k] = 1e-3 * (p.id[nl.first[k]] + 1);
        nl.contacts.active[k] = 2;
    }
    const std::size_t pairs = nl.size();
    nl.rebuild(p, true); // sorts the grains along the cells: storage order changes
    REQUIRE(nl.size() == pairs);
    for (std::size_t k = 0; k < nl.size(); ++k) {
        const std::uint32_t a = p.id[nl.first[k]], b = p.id[nl.second[k]];
        CHECK(a < b);
        CHECK(nl.contacts.xi[k] == tag(a, b));
        CHECK(nl.contacts.fn[k] == 1e-3 * (a + 1));
    }
}

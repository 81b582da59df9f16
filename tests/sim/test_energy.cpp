// SPDX-License-Identifier: MIT
// Conservation: with e = 1 and mu = 0 the contact law is a conservative Hookean spring, so the
// total energy (kinetic + gravitational + elastic) of grains bouncing in the tube on the base
// must not drift. Velocity Verlet keeps a shadow energy: during a contact the measured energy
// wanders by O((omega dt)^2) of the contact energy and comes back, so the drift is measured
// between contact-free instants. Each elastic collision changes the energy by up to ~1e-5 of
// its own energy at dt = t_c/20 (random sign); 1e-5 over 1e4 steps is the budget for a dozen
// grains bouncing in the tube. (The force at the step point instead of the window average,
// sim/contact_law.h, is 20x worse.)
#include <cmath>

#include <catch2/catch.hpp>

#include "sim/random.h"

#include "fixtures.h"

using namespace pilelab;
using pilelab::sim::Vec3;
using pilelab::test::Ball;

TEST_CASE("e = 1, mu = 0: total energy does not drift over 1e4 steps", "[sim][energy]") {
    sim::Rng rng(3);
    std::vector<Ball> balls;
    for (int k = 0; k < 12; ++k) {
        Ball b;
        b.r = 1e-3 * rng.uniform(0.9, 1.1);
        b.x = Vec3(rng.uniform(-3e-3, 3e-3), rng.uniform(-3e-3, 3e-3), 1.5e-3 + k * 0.6e-3);
        b.v = Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5));
        balls.push_back(b);
    }
    // start without overlaps: push grains apart along z where needed
    for (std::size_t a = 0; a < balls.size(); ++a)
        for (std::size_t b = 0; b < a; ++b)
            while ((balls[a].x - balls[b].x).norm() < balls[a].r + balls[b].r + 1e-5)
                balls[a].x.z() += 0.2e-3;
    auto c = test::params(balls, 2000, 1.0, 0.0);
    sim::World w = test::make_world(balls, c, 0.0);
    w.tube().active = true;
    w.tube().radius = 5e-3;
    w.tube().rim_z = -1;
    w.prime();
    const double e0 = w.energy().total();
    double last_free = e0, max_dev = 0;
    int free_samples = 0, contacts_seen = 0;
    for (int s = 1; s <= 10000; ++s) {
        w.step();
        const auto e = w.energy();
        max_dev = std::max(max_dev, std::abs(e.total() - e0) / e0);
        if (e.elastic == 0.0) {
            last_free = e.total();
            ++free_samples;
        } else {
            ++contacts_seen;
        }
    }
    INFO("contact-free samples " << free_samples << ", steps with contacts " << contacts_seen
                                 << ", max excursion " << max_dev);
    REQUIRE(contacts_seen > 500); // the test must exercise contacts
    REQUIRE(free_samples > 100);
    CHECK(std::abs(last_free - e0) / e0 < 1e-5);
    CHECK(max_dev < 1e-3);
}

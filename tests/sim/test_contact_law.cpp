// SPDX-License-Identifier: MIT
// The contact law's small functions against hand calculations (physics.md 2.2).
#include <cmath>

#include <catch2/catch.hpp>

#include "sim/contact_law.h"

using namespace pilelab::sim;

TEST_CASE("friction mixing rules", "[sim][contact]") {
    CHECK(mix_friction(0.2, 0.6, FrictionRule::harmonic) == Approx(2 * 0.2 * 0.6 / 0.8));
    CHECK(mix_friction(0.2, 0.6, FrictionRule::arithmetic) == Approx(0.4));
    CHECK(mix_friction(0.2, 0.6, FrictionRule::min) == Approx(0.2));
    CHECK(mix_friction(0.2, 0.6, FrictionRule::max) == Approx(0.6));
    CHECK(mix_friction(0.0, 0.0, FrictionRule::harmonic) == 0.0);
}

TEST_CASE("friction table: harmonic rule unless explicit", "[sim][contact]") {
    GrainSettings g;
    g.species = {{"glass", 0.5, 2678, 0.2, 0.4}, {"sand", 0.5, 2664, 0.8, 0.3}};
    FrictionTable t = make_friction_table(g, 0.5);
    CHECK(t.mu[0][0] == 0.2);
    CHECK(t.mu[1][1] == 0.8);
    CHECK(t.mu[0][1] == Approx(0.32));
    CHECK(t.mu[1][0] == t.mu[0][1]);
    CHECK(t.mu_base[0] == 0.4);
    CHECK(t.mu_base[1] == 0.3);
    CHECK(t.mu_tube == 0.5);
    g.friction_pairs = {{0, 1, 0.7}};
    t = make_friction_table(g, 0.5);
    CHECK(t.mu[0][1] == 0.7);
    CHECK(t.mu[1][0] == 0.7);
}

TEST_CASE("damping ratio reproduces the restitution formula", "[sim][contact]") {
    for (double e : {0.1, 0.5, 0.9, 1.0}) {
        const double z = damping_ratio(e);
        // e = exp(-zeta pi / sqrt(1 - zeta^2)) for an underdamped oscillator
        const double back = std::exp(-z * pi / std::sqrt(1 - z * z));
        CHECK(back == Approx(e).epsilon(1e-12));
    }
}

// SPDX-License-Identifier: MIT
// Friction matrices of mixtures: the rules for unlike species (harmonic as in the paper,
// arithmetic, min, max), explicit pairs overriding them, per-species base friction, and the
// mixture theory's mu_p and alpha_eff against values worked out by hand.
#include <cmath>

#include <catch2/catch.hpp>

#include "calib/mixture.h"
#include "calib/results_table.h"
#include "sim/contact_law.h"

using namespace pilelab;

namespace {
sim::GrainSettings three_species() {
    sim::GrainSettings g;
    g.species.clear();
    const double mu[] = {0.1, 0.4, 0.8}, mw[] = {0.3, 0.4, 0.5};
    for (int i = 0; i < 3; ++i) {
        sim::SpeciesSettings s;
        s.mu = mu[i];
        s.mu_base = mw[i];
        s.number_fraction = 1;
        g.species.push_back(s);
    }
    return g;
}
} // namespace

TEST_CASE("friction rules for unlike species", "[calib][friction]") {
    using sim::FrictionRule;
    CHECK(sim::mix_friction(0.2, 0.8, FrictionRule::harmonic) == Approx(2 * 0.2 * 0.8 / 1.0));
    CHECK(sim::mix_friction(0.2, 0.8, FrictionRule::arithmetic) == Approx(0.5));
    CHECK(sim::mix_friction(0.2, 0.8, FrictionRule::min) == Approx(0.2));
    CHECK(sim::mix_friction(0.2, 0.8, FrictionRule::max) == Approx(0.8));
    CHECK(sim::mix_friction(0.0, 0.8, FrictionRule::harmonic) == Approx(0.0)); // no 0/0
    CHECK(sim::mix_friction(0.0, 0.0, FrictionRule::harmonic) == Approx(0.0));
    CHECK(std::isfinite(sim::mix_friction(0.0, 0.0, FrictionRule::harmonic)));

    sim::GrainSettings g = three_species();
    auto t = sim::make_friction_table(g, 0.4);
    CHECK(t.n_species == 3);
    CHECK(t.mu[0][0] == Approx(0.1));
    CHECK(t.mu[0][1] == Approx(2 * 0.1 * 0.4 / 0.5));
    CHECK(t.mu[1][0] == t.mu[0][1]); // symmetric
    CHECK(t.mu[1][2] == Approx(2 * 0.4 * 0.8 / 1.2));
    CHECK(t.mu_base[2] == Approx(0.5));
    g.friction_rule = FrictionRule::max;
    g.friction_pairs.push_back({0, 2, 0.05}); // explicit mu_13 wins over the rule
    t = sim::make_friction_table(g, 0.4);
    CHECK(t.mu[0][1] == Approx(0.4));
    CHECK(t.mu[0][2] == Approx(0.05));
    CHECK(t.mu[2][0] == Approx(0.05));
    CHECK(t.mu[1][2] == Approx(0.8));
}

TEST_CASE("mu_p and alpha_eff by hand", "[calib][mixture]") {
    // 9:1, mu_11 = 0.1, mu_22 = 0.8, harmonic mu_12 = 0.16/0.9 = 0.177778
    const double mu12 = 2 * 0.1 * 0.8 / 0.9;
    const double mp = calib::effective_friction({0.9, 0.1}, {0.1, mu12, mu12, 0.8});
    CHECK(mp == Approx(0.81 * 0.1 + 0.18 * mu12 + 0.01 * 0.8)); // = 0.121
    CHECK(mp == Approx(0.121).epsilon(1e-12));
    // alpha 4, mu_w 0.4, beta 2: 4 / sqrt(0.4 + 0.242) = 4 / 0.801249 = 4.99220
    CHECK(calib::effective_aspect_ratio(4.0, 0.4, mp) == Approx(4.99220).epsilon(1e-5));
    // three species, equal fractions: P_ii = 1/9, P_ij = 2/9
    const auto g = three_species();
    const auto t = sim::make_friction_table(g, 0.4);
    std::vector<double> mu;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) mu.push_back(t.mu[a][b]);
    const double m3 = calib::effective_friction({1, 1, 1}, mu);
    const double hand = (0.1 + 0.4 + 0.8) / 9 +
                        2.0 / 9 * (2 * 0.1 * 0.4 / 0.5 + 2 * 0.1 * 0.8 / 0.9 + 2 * 0.4 * 0.8 / 1.2);
    CHECK(m3 == Approx(hand));
    CHECK(calib::effective_base_friction({1, 1, 1}, {0.3, 0.4, 0.5}) == Approx(0.4));
    // the sweep table computes the same mu_p and mu_w from the settings
    sim::Settings s;
    s.grains = g;
    const auto row = calib::make_row("x", s, sim::RunResult{});
    CHECK(row.get("mu_p") == Approx(hand));
    CHECK(row.get("mu_w") == Approx(0.4));
    CHECK(row.get("n_species") == 3);
    CHECK(row.get("mu_12") == Approx(0.16));
}

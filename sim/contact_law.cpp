// SPDX-License-Identifier: MIT
#include "sim/contact_law.h"

#include <algorithm>

namespace pilelab::sim {

double mix_friction(double mu_a, double mu_b, FrictionRule rule) {
    switch (rule) {
    case FrictionRule::harmonic:
        return mu_a + mu_b > 0 ? 2 * mu_a * mu_b / (mu_a + mu_b) : 0.0;
    case FrictionRule::arithmetic:
        return 0.5 * (mu_a + mu_b);
    case FrictionRule::min:
        return std::min(mu_a, mu_b);
    case FrictionRule::max:
        return std::max(mu_a, mu_b);
    }
    return 0.0;
}

FrictionTable make_friction_table(const GrainSettings& g, double mu_tube) {
    FrictionTable t;
    t.n_species = static_cast<int>(g.species.size());
    for (int a = 0; a < t.n_species; ++a) {
        t.mu_base[static_cast<std::size_t>(a)] = g.species[static_cast<std::size_t>(a)].mu_base;
        for (int b = 0; b < t.n_species; ++b)
            t.mu[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)] =
                a == b ? g.species[static_cast<std::size_t>(a)].mu
                       : mix_friction(g.species[static_cast<std::size_t>(a)].mu,
                                      g.species[static_cast<std::size_t>(b)].mu, g.friction_rule);
    }
    for (const auto& p : g.friction_pairs) {
        t.mu[static_cast<std::size_t>(p.a)][static_cast<std::size_t>(p.b)] = p.mu;
        t.mu[static_cast<std::size_t>(p.b)][static_cast<std::size_t>(p.a)] = p.mu;
    }
    t.mu_tube = mu_tube;
    return t;
}

} // namespace pilelab::sim

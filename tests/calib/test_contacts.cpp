// SPDX-License-Identifier: MIT
// Contact-type fractions of a large random mixture on a real contact network (a lattice packing
// given to sim::make_world, species assigned by the engine, pairs counted by sim::Observer) match
// the well-mixed theory P_ij = (2 - d_ij) x_i x_j of calib/mixture.h within sampling error; a
// segregated assignment of the same counts does not (the check can fail).
#include <cmath>

#include <catch2/catch.hpp>

#include "calib/mixture.h"
#include "sim/observables.h"
#include "sim/scenario.h"

using namespace pilelab;

namespace {

constexpr double d = 0.002;

/// n^3 spheres of diameter d on a simple cubic lattice, neighbours overlapping by 0.1 % of d.
sim::Packing lattice(int n) {
    sim::Packing pk;
    const double a = 0.999 * d;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) {
                pk.x.emplace_back((i - n / 2) * a, (j - n / 2) * a, d + k * a);
                pk.r.push_back(d / 2);
                pk.fixed.push_back(0);
                pk.species.push_back(-1);
            }
    return pk;
}

sim::Settings mixture(const std::vector<double>& x, std::uint64_t seed) {
    sim::Settings s;
    s.column.packing = sim::PackingSource::file;
    s.column.file = "lattice";
    s.column.radius_m = 0.05;
    s.grains.polydispersity = 0;
    s.grains.species.clear();
    for (std::size_t i = 0; i < x.size(); ++i) {
        sim::SpeciesSettings sp;
        sp.name = std::string("s").append(std::to_string(i + 1));
        sp.number_fraction = x[i];
        s.grains.species.push_back(sp);
    }
    s.seed = seed;
    return s;
}

struct Counted {
    std::vector<double> P;
    std::uint64_t contacts = 0;
    std::vector<std::size_t> per_species;
};

Counted count(sim::World& w, int n_species) {
    w.prime();
    sim::ObserverConfig oc;
    oc.R_i = 0.05;
    oc.cluster_gap = 0.02 * d;
    oc.axis_radius = d;
    oc.n_species = n_species;
    sim::Observer obs(oc);
    const sim::Observation o = obs.observe(w);
    Counted c;
    c.P = o.contact_fraction;
    c.contacts = o.contacts;
    c.per_species.assign(static_cast<std::size_t>(n_species), 0);
    for (std::size_t i = 0; i < w.particles().n_mobile; ++i)
        ++c.per_species[w.particles().species[i]];
    return c;
}

} // namespace

TEST_CASE("contact types of a random mixture follow the well-mixed theory", "[calib][mixture]") {
    const int n = 20; // 8000 grains, 22,800 contacts
    for (const auto& x :
         std::vector<std::vector<double>>{{0.9, 0.1}, {0.7, 0.3}, {0.5, 0.5}, {0.5, 0.3, 0.2}}) {
        const sim::Packing pk = lattice(n);
        const sim::Settings s = mixture(x, 7);
        const double z_ref = sim::packing_z_ref(pk, 0.0);
        const sim::Scenario sc = sim::resolve_scenario(s, sim::packing_stats(pk, z_ref));
        sim::World w = sim::make_world(sc, pk);
        const Counted c = count(w, static_cast<int>(x.size()));
        const auto theory = calib::contact_probabilities(x);
        REQUIRE(c.contacts == 3u * n * n * (n - 1)); // the six lattice neighbours, each once
        REQUIRE(c.P.size() == theory.size());
        for (std::size_t k = 0; k < x.size(); ++k) // exact counts by number fraction
            CHECK(std::abs(static_cast<double>(c.per_species[k]) - x[k] * n * n * n) <= 1.0);
        double sum = 0;
        for (std::size_t k = 0; k < theory.size(); ++k) {
            // binomial sampling error of a fraction of M pairs, x 1.5 for pairs sharing grains
            const double sigma =
                1.5 * std::sqrt(theory[k] * (1 - theory[k]) / static_cast<double>(c.contacts));
            INFO("x_1 = " << x[0] << ", pair " << k << ": P = " << c.P[k] << ", theory "
                          << theory[k] << ", sigma " << sigma);
            CHECK(std::abs(c.P[k] - theory[k]) < 4 * sigma + 1e-12);
            sum += c.P[k];
        }
        CHECK(sum == Approx(1.0));
    }
}

TEST_CASE("a segregated column fails the well-mixed check", "[calib][mixture]") {
    const int n = 20;
    const sim::Packing pk = lattice(n);
    const sim::Settings s = mixture({0.7, 0.3}, 7);
    const sim::Scenario sc =
        sim::resolve_scenario(s, sim::packing_stats(pk, sim::packing_z_ref(pk, 0)));
    sim::World w = sim::make_world(sc, pk);
    // the same 70 / 30 counts, species 2 in the top 30 % of the column
    auto& p = w.particles();
    double zlo = 1e9, zhi = -1e9;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
        zlo = std::min(zlo, p.x[i].z());
        zhi = std::max(zhi, p.x[i].z());
    }
    for (std::size_t i = 0; i < p.n_mobile; ++i)
        p.species[i] = p.x[i].z() > zlo + 0.69 * (zhi - zlo) ? 1 : 0;
    const Counted c = count(w, 2);
    const auto theory = calib::contact_probabilities({0.7, 0.3});
    CHECK(std::abs(c.P[1] - theory[1]) > 0.3); // almost no 1-2 contacts
}

TEST_CASE("different seeds mix differently, the same seed the same", "[calib][mixture]") {
    const sim::Packing pk = lattice(8);
    auto species = [&](std::uint64_t seed) {
        const sim::Settings s = mixture({0.5, 0.5}, seed);
        const sim::Scenario sc =
            sim::resolve_scenario(s, sim::packing_stats(pk, sim::packing_z_ref(pk, 0)));
        sim::World w = sim::make_world(sc, pk);
        std::vector<int> byid(w.particles().size());
        for (std::size_t i = 0; i < w.particles().size(); ++i)
            byid[w.particles().id[i]] = w.particles().species[i];
        return byid;
    };
    CHECK(species(3) == species(3));
    CHECK(species(3) != species(4));
}

// SPDX-License-Identifier: MIT
// Observables (physics.md 3) on configurations whose answers are known by hand.
#include <cmath>
#include <set>

#include <catch2/catch.hpp>

#include "sim/observables.h"
#include "sim/random.h"
#include "sim/run.h"

#include "fixtures.h"

using namespace pilelab;
using pilelab::sim::Vec3;
using pilelab::test::Ball;

TEST_CASE("front radius, main mass, R99, height and contact types", "[sim][observables]") {
    // a chain of 11 touching grains along +x from the axis, alternating species, plus one
    // grain that rolled far away along -y
    const double r = 1e-3, ov = 1e-6; // small overlap so neighbours touch
    std::vector<Ball> balls;
    for (int k = 0; k <= 10; ++k) {
        Ball b;
        b.x = Vec3(k * (2 * r - ov), 0, r);
        b.r = r;
        b.species = k % 2;
        balls.push_back(b);
    }
    Ball far;
    far.x = Vec3(0, -0.05, r);
    balls.push_back(far);
    auto c = test::params(balls, 2000, 0.5, 0.4);
    sim::World w = test::make_world(balls, c, 0.0, 2650, 2e-4);
    w.prime();
    sim::ObserverConfig oc;
    oc.R_i = 0.005;
    oc.z_ref = 0;
    oc.cluster_gap = 4e-5;
    oc.axis_radius = 1e-3;
    oc.n_species = 2;
    sim::Observer obs(oc);
    const sim::Observation o = obs.observe(w);

    CHECK(o.n_cluster == 11);
    const double x_end = 10 * (2 * r - ov) + r;
    CHECK(o.radii[0] == Approx(x_end)); // +x: the end of the chain
    CHECK(o.radii[4] == Approx(r));     // -x: only the grain on the axis
    CHECK(o.radii[2] == Approx(r));     // +y
    CHECK(o.radii[6] == Approx(r));     // -y: the far grain is not part of the main mass
    // 45 degrees: the ray misses the second grain (its centre is 1.41 r from the ray)
    CHECK(o.radii[1] == Approx(r));
    double mean = 0;
    for (double v : o.radii) mean += v / 8;
    CHECK(o.r_front == Approx(mean));
    CHECK(o.r_cluster == Approx(x_end));
    // R99 of all 12 grains (numpy-style interpolation): the two largest extents are the far
    // grain (0.05 + r) and the chain end
    const double pos = 0.99 * 11, frac = pos - std::floor(pos);
    CHECK(o.r99 == Approx(x_end + frac * (0.05 + r - x_end)));
    CHECK(o.h_axis == Approx(2 * r)); // the axis grain's top (grains within 1 mm of the axis)
    // contacts: 10 neighbours in the chain, all of unlike species
    CHECK(o.contacts == 10);
    REQUIRE(o.contact_fraction.size() == 3);
    CHECK(o.contact_fraction[0] == 0.0); // 11
    CHECK(o.contact_fraction[1] == 1.0); // 12
    CHECK(o.contact_fraction[2] == 0.0); // 22
}

TEST_CASE("the pair list holds every pair within the cutoff", "[sim][neighbors]") {
    // random polydisperse grains; compare with brute force, then move every grain by less than
    // the allowed displacement and check that all touching pairs are still listed
    sim::Rng rng(7);
    sim::Particles p;
    const int n = 400;
    p.resize(n);
    for (int k = 0; k < n; ++k) {
        p.x[k] = Vec3(rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01), rng.uniform(0, 0.02));
        p.r[k] = rng.uniform(0.9e-3, 1.1e-3);
        p.id[k] = static_cast<std::uint32_t>((k * 37) % n); // scrambled ids
    }
    p.n_mobile = n - 20; // the last 20 are fixed: fixed-fixed pairs are never listed
    p.rebuild_index_of_id();
    const double skin = 4e-4, gap = 4e-5;
    sim::NeighborList nl;
    nl.configure(skin, gap);
    nl.rebuild(p, true);
    std::set<std::pair<std::uint32_t, std::uint32_t>> listed;
    for (std::size_t k = 0; k < nl.size(); ++k) {
        const std::uint32_t a = p.id[nl.first[k]], b = p.id[nl.second[k]];
        CHECK(a < b);
        listed.insert({a, b});
    }
    std::size_t expected = 0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            if (p.id[i] >= p.id[j]) continue;
            if (i >= static_cast<int>(p.n_mobile) && j >= static_cast<int>(p.n_mobile)) continue;
            if ((p.x[i] - p.x[j]).norm() < p.r[i] + p.r[j] + skin) {
                ++expected;
                CHECK(listed.count({p.id[i], p.id[j]}) == 1);
            }
        }
    CHECK(listed.size() == expected);
    // rows are contiguous by owner and ordered by the partner's id (the gather order)
    bool ordered = true;
    for (std::size_t a = 0; a < p.size(); ++a)
        for (std::uint32_t k = nl.row_begin[a]; k < nl.row_begin[a + 1]; ++k) {
            ordered = ordered && nl.first[k] == a;
            if (k > nl.row_begin[a])
                ordered = ordered && p.id[nl.second[k - 1]] < p.id[nl.second[k]];
        }
    CHECK(ordered);
    // displacements up to (skin - gap)/2 keep every pair closer than gap listed
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
        Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        p.x[i] += 0.999 * 0.5 * (skin - gap) * d.normalized();
    }
    CHECK_FALSE(nl.needs_rebuild(p));
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            if (p.id[i] >= p.id[j]) continue;
            if (i >= static_cast<int>(p.n_mobile) && j >= static_cast<int>(p.n_mobile)) continue;
            if ((p.x[i] - p.x[j]).norm() < p.r[i] + p.r[j] + gap)
                CHECK(listed.count({p.id[i], p.id[j]}) == 1);
        }
    p.x[0] += Vec3(0.6 * (skin - gap), 0, 0);
    CHECK(nl.needs_rebuild(p));
}

TEST_CASE("the expected end of a run follows an exponential energy decay to the halt",
          "[sim][progress]") {
    sim::Settings s;
    s.time.t_end_s = 2.0;
    s.time.halt_ke_fraction = 1e-3;
    s.time.halt_extra_s = 0.05;
    sim::RunState st;
    const double E0 = 1e-6, t0 = 0.1, tau = 0.04; // peak at t0, then E0 exp(-(t - t0)/tau)
    auto sample = [&](double t) {
        sim::Observation o;
        o.t = t;
        o.ke_mean = t <= t0 ? E0 * t / t0 : E0 * std::exp(-(t - t0) / tau);
        st.series.push_back(o);
    };
    st.e_max = E0;
    st.t_max = t0;
    for (double t = 0.002; t <= t0 + 1e-12; t += 0.002) sample(t);
    // at the peak and while E > E_max / 2 the end is not predictable: t_end
    CHECK(sim::expected_end_time(st, s, t0, false) == s.time.t_end_s);
    for (double t = t0 + 0.002; t <= 0.2 + 1e-12; t += 0.002) sample(t);
    // E = 1e-3 E_max at t0 + tau ln(1000): exact for an exponential, + halt_extra_s
    const double t_halt = t0 + tau * std::log(1000.0);
    CHECK(sim::expected_end_time(st, s, st.series.back().t, false) ==
          Approx(t_halt + s.time.halt_extra_s).epsilon(1e-9));
    // never beyond t_end; once halted, t_f + halt_extra_s
    s.time.t_end_s = 0.25;
    CHECK(sim::expected_end_time(st, s, st.series.back().t, false) == 0.25);
    st.t_f = 0.21;
    CHECK(sim::expected_end_time(st, s, 0.22, true) == 0.25);
    s.time.t_end_s = 2.0;
    CHECK(sim::expected_end_time(st, s, 0.22, true) == Approx(0.26).epsilon(1e-12));
    // an energy that rises again: no prediction
    s.time.t_end_s = 2.0;
    for (double t = 0.202; t <= 0.26; t += 0.002) {
        sim::Observation o;
        o.t = t;
        o.ke_mean = 1e-8 * (1 + 100 * (t - 0.2));
        st.series.push_back(o);
    }
    CHECK(sim::expected_end_time(st, s, 0.26, false) == s.time.t_end_s);
}

// SPDX-License-Identifier: MIT
// The adaptive time step of sphero-polyhedra (sim/time_step.h): the ladder never takes a step
// above its bound and follows it down at once and up slowly; the contacts' frequency bound is
// the block Gershgorin sum of the touching springs, for grain pairs and for walls, and it bounds
// the exact frequency of a grain on the plane; an adaptive run lands on its sampling grid.
#include <cmath>
#include <random>

#include <catch2/catch.hpp>

#include "sim/poly_contacts.h"
#include "sim/run.h"
#include "sim/scenario.h"
#include "sim/time_step.h"

#include "poly_fixtures.h"

using namespace pilelab;
using sim::Vec3;

namespace {

/// sqrt(1/m + r^2 / I_min) of grain i, as the bound defines it.
double sw(const sim::Particles& p, std::size_t i) {
    return std::sqrt(p.inv_m[i] + p.r[i] * p.r[i] / p.inertia[i].minCoeff());
}

} // namespace

TEST_CASE("the adaptive step's ladder stays within its bound, down at once, up slowly",
          "[sim][poly][dt]") {
    sim::AdaptiveStep a{.dt_max = 1e-5, .fraction = 0.5};
    // the rungs are dt_max 2^(-k/8): exact octaves, each rung 2^(1/8) below the last
    CHECK(a.rung(0) == 1e-5);
    CHECK(a.rung(8) == 0.5e-5);
    CHECK(a.rung(16) == 0.25e-5);
    for (int k = 0; k < 40; ++k)
        CHECK(a.rung(k + 1) / a.rung(k) == Approx(std::pow(2.0, -1.0 / 8)).epsilon(1e-15));
    // no contact: the longest step
    CHECK(a.next(0.0) == 1e-5);
    // a random walk of the bound over four decades: every step is allowed, and the longest
    // allowed rung is taken once the bound has stayed for hold_steps
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    double lw = std::log(1e10);
    for (int s = 0; s < 20000; ++s) {
        lw = std::clamp(lw + u(rng), std::log(1e8), std::log(1e14));
        const double w2 = std::exp(lw);
        const double dt = a.next(w2);
        REQUIRE(dt <= 1e-5);
        REQUIRE(0.5 * dt * std::sqrt(w2) <= 0.5 * (1 + 1e-12));
    }
    // the bound jumps up 100x: the very next step is within it
    a.level = 0;
    a.hold = 0;
    const double w2 = 1e12;
    const double dt1 = a.next(w2);
    CHECK(a.allowed(dt1, w2));
    CHECK_FALSE(a.allowed(a.rung(a.level - 1), w2)); // and the longest rung that is
    // it falls 100x: one rung longer only after hold_steps steps, and so on up
    const int level = a.level;
    for (int s = 1; s < sim::AdaptiveStep::hold_steps; ++s) CHECK(a.next(w2 / 100) == dt1);
    CHECK(a.next(w2 / 100) > dt1);
    CHECK(a.level == level - 1);
}

TEST_CASE("the contacts' frequency bound is the Gershgorin sum of the touching springs",
          "[sim][poly][dt]") {
    auto t = test::voronoi_shapes();
    const double m0 = test::shape_mass(*t, 0);
    const sim::ContactParams c = test::poly_params(1000.0, 0.5, 0.3, m0);

    SECTION("one grain on the plane: n vertex springs, and it bounds n K / m") {
        // grain 0 lowered onto the plane until a few vertices are within R_s of it
        std::vector<test::PolyBody> b(1);
        b[0].shape = 0;
        double zmin = 1e9;
        for (std::size_t v = 0; v < (*t)[0].nv; ++v)
            zmin = std::min(zmin, t->vert[(*t)[0].v0 + v].z());
        const double rs = (*t)[0].sphero_radius;
        b[0].x = Vec3(0, 0, -zmin + 0.5 * rs); // the lowest vertex R_s/2 deep
        sim::World w = test::make_poly_world(t, b, c, 0.0);
        w.prime();
        const auto& gv = w.poly()->features().view(0);
        std::uint32_t n = 0;
        for (std::size_t v = 0; v < (*t)[0].nv; ++v) n += gv.v[v].z() < rs ? 1 : 0;
        REQUIRE(n >= 1);
        const sim::Particles& p = w.particles();
        const double s0 = sw(p, 0);
        CHECK(w.omega2_bound() == Approx(c.kn * n * s0 * s0).epsilon(1e-14));
        // the exact frequency of its vertical bounce, n K / m, lies below the bound
        CHECK(w.omega2_bound() >= c.kn * n / p.m[0]);
    }

    SECTION("a few grains pressed together: the pair sums, partner by partner") {
        // the column's grains 0..5 at their places in the tessellation, pushed 2 % closer:
        // shared faces overlap and make contacts of many springs
        sim::poly::VoronoiColumnSettings vs;
        vs.radius_m = 0.006;
        vs.height_m = 0.006;
        vs.seed = 5;
        const sim::poly::PolyGrains g = sim::poly::build_voronoi_column(vs);
        std::vector<test::PolyBody> b;
        for (std::size_t i = 0; i < g.x.size() && b.size() < 12; ++i) {
            test::PolyBody pb;
            pb.shape = g.shape[i];
            pb.q = g.q[i];
            pb.x = 0.98 * g.x[i] + Vec3(0, 0, 0.05);
            b.push_back(pb);
        }
        sim::World w = test::make_poly_world(t, b, c, 0.0); // the plane far below
        w.prime();
        const sim::Particles& p = w.particles();
        const sim::NeighborList& nl = w.neighbors();
        std::vector<double> lam(p.size(), 0.0);
        std::uint32_t most = 0;
        for (std::size_t k = 0; k < nl.first.size(); ++k) {
            const std::uint32_t n = w.poly()->pair_springs(k);
            const std::uint32_t i = nl.first[k], j = nl.second[k];
            lam[i] += n * sw(p, i) * (sw(p, i) + sw(p, j));
            lam[j] += n * sw(p, j) * (sw(p, j) + sw(p, i));
            most = std::max(most, n);
        }
        REQUIRE(most >= 3); // face contacts of several springs
        double lmax = 0;
        for (double l : lam) lmax = std::max(lmax, l);
        CHECK(w.omega2_bound() == Approx(c.kn * lmax).epsilon(1e-12));
    }
}

TEST_CASE("an adaptive Voronoi run samples on its grid with steps of its own", "[sim][poly][dt]") {
    sim::Settings s;
    s.grains.shape = sim::GrainShape::voronoi;
    s.column.packing = sim::PackingSource::voronoi;
    s.column.radius_m = 0.005;
    s.column.height_m = 0.01;
    s.time.t_end_s = 0.02;
    s.time.stop_when_halted = false;
    s.output.observe_interval_s = 0.001;
    s.time.dt_rule = sim::DtRule::adaptive;
    s.seed = 4;
    sim::VoronoiColumn c = sim::build_voronoi_column_world(s);
    CHECK(c.sc.adaptive_dt);
    CHECK(c.sc.contact.dt == Approx(c.sc.t_c / 20)); // the longest rung
    sim::release_tube(c.world, c.sc);
    sim::RunState st = sim::begin_run(c.world, c.sc);
    struct Keep : sim::RunSink {
        std::vector<sim::Observation> obs;
        void observe(const sim::Observation& o) override { obs.push_back(o); }
    } k;
    sim::RunResult r;
    sim::run_collapse(c.world, c.sc, st, {}, k, &r);
    REQUIRE(k.obs.size() == 21);
    double lo = 1, hi = 0;
    for (std::size_t i = 0; i < k.obs.size(); ++i) {
        CHECK(k.obs[i].t == static_cast<double>(i) * 0.001); // on the grid, exactly
        CHECK(k.obs[i].dt <= c.sc.contact.dt);
        lo = std::min(lo, k.obs[i].dt);
        hi = std::max(hi, k.obs[i].dt);
    }
    CHECK(lo < hi); // the step followed the contacts
    // the sample at the release reports the step that was taken: within the bound
    CHECK(k.obs[0].dt_over_limit <= 0.5);
    CHECK(r.adaptive_dt);
    CHECK(r.dt == Approx(r.t_end / static_cast<double>(r.steps)).epsilon(1e-12));
}

TEST_CASE("the adaptive step refuses the fixed step's keys and spheres", "[sim][dt]") {
    sim::Settings s;
    s.grains.shape = sim::GrainShape::voronoi;
    s.column.packing = sim::PackingSource::voronoi;
    s.time.dt_rule = sim::DtRule::adaptive;
    sim::GrainStats g;
    g.d_mean = g.d_min = g.d_max = 0.002;
    g.height = 0.012;
    g.m_min = 4e-6;
    CHECK_NOTHROW(sim::resolve_scenario(s, g));
    s.time.dt_s = 1e-6;
    CHECK_THROWS_WITH(sim::resolve_scenario(s, g),
                      Catch::Contains("time.dt_s") && Catch::Contains("adaptive"));
    s.time.dt_s = sim::unset;
    s.time.dt_multiplicity = 4;
    CHECK_THROWS_WITH(sim::resolve_scenario(s, g), Catch::Contains("time.dt_multiplicity"));
    sim::Settings sp;
    sp.time.dt_rule = sim::DtRule::adaptive;
    CHECK_THROWS_WITH(sim::resolve_scenario(sp, sim::pour_stats(sp)),
                      Catch::Contains("time.dt_rule"));
    // the key enters a case's id only when adaptive: fixed-step caches keep their ids
    sim::Settings f = s;
    f.time.dt_multiplicity = sim::unset;
    f.time.dt_rule = sim::DtRule::fixed;
    CHECK(sim::canonical(f).find("dt_rule") == std::string::npos);
    f.time.dt_rule = sim::DtRule::adaptive;
    CHECK(sim::canonical(f).find("time.dt_rule = adaptive") != std::string::npos);
}

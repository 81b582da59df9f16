// SPDX-License-Identifier: MIT
// Voronoi columns in the engine: a small collapse is bitwise identical on 1 and 2 threads and
// whatever the list settings (skins, refresh rule, re-sorting, per-pair margins, the inside
// cache), it collapses to a
// pile, and the time step accounts for the contact multiplicity.
#include <cmath>

#include <catch2/catch.hpp>
#include <omp.h>

#include "sim/poly_contacts.h"
#include "sim/run.h"
#include "sim/scenario.h"

using namespace pilelab;

namespace {

struct Keep : sim::RunSink {
    std::vector<sim::Observation> obs;
    void observe(const sim::Observation& o) override { obs.push_back(o); }
};

sim::Settings small_voronoi() {
    sim::Settings s;
    s.grains.shape = sim::GrainShape::voronoi;
    s.column.packing = sim::PackingSource::voronoi;
    s.column.radius_m = 0.005;
    s.column.height_m = 0.01;
    s.grains.species = {{"glass", 0.5, 2678, 0.3, 0.4}, {"sand", 0.5, 2664, 0.6, 0.4}};
    s.time.t_end_s = 0.025;
    s.time.stop_when_halted = false;
    s.seed = 17;
    return s;
}

struct Outcome {
    std::vector<sim::Observation> obs;
    sim::WorldState state;
    sim::RunResult result;
    sim::PolyCounters counters;
};

Outcome collapse(int threads, const sim::Settings& s, bool force_parallel = false,
                 bool pair_margins = true, bool inside_cache = true) {
    omp_set_num_threads(threads);
    sim::VoronoiColumn c = sim::build_voronoi_column_world(s);
    if (force_parallel) c.world.poly()->set_parallel_threshold(0); // exercise the threads
    c.world.poly()->set_pair_margins(pair_margins);
    c.world.poly()->set_inside_cache(inside_cache);
    sim::release_tube(c.world, c.sc);
    sim::RunState st = sim::begin_run(c.world, c.sc);
    Keep k;
    Outcome o;
    sim::run_collapse(c.world, c.sc, st, {}, k, &o.result);
    omp_set_num_threads(2);
    o.obs = k.obs;
    o.state = sim::save_state(c.world);
    o.counters = c.world.poly()->counters();
    return o;
}

void same(const Outcome& a, const Outcome& b) {
    REQUIRE(a.obs.size() == b.obs.size());
    for (std::size_t k = 0; k < a.obs.size(); ++k) {
        CHECK(a.obs[k].ke_mean == b.obs[k].ke_mean);
        CHECK(a.obs[k].r_front == b.obs[k].r_front);
        CHECK(a.obs[k].contacts == b.obs[k].contacts);
        CHECK(a.obs[k].springs == b.obs[k].springs);
        CHECK(a.obs[k].n_cluster == b.obs[k].n_cluster);
    }
    REQUIRE(a.state.x.size() == b.state.x.size());
    bool x_same = true, q_same = true, w_same = true;
    for (std::size_t i = 0; i < a.state.x.size(); ++i) {
        x_same = x_same && a.state.x[i] == b.state.x[i];
        q_same = q_same && a.state.q[i].coeffs() == b.state.q[i].coeffs();
        w_same = w_same && a.state.w[i] == b.state.w[i];
    }
    CHECK(x_same);
    CHECK(q_same);
    CHECK(w_same);
    // the same contacts with the same history, bitwise (keys and schema-ordered values)
    CHECK(a.state.contacts.keys == b.state.contacts.keys);
    CHECK(a.state.contacts.values == b.state.contacts.values);
}

} // namespace

TEST_CASE("a Voronoi collapse is bitwise identical on 1 and 2 threads and for any list settings",
          "[sim][poly]") {
    sim::Settings s = small_voronoi();
    s.time.t_end_s = 0.005; // the first fall: every grain moving, lists rebuilt and kept
    const Outcome a = collapse(1, s, true), b = collapse(2, s, true);
    same(a, b);
    // the lists never change a force: other skins, refresh rule and sorting give the same run
    sim::Settings s2 = s;
    s2.neighbor.skin_over_d = 0.3;
    s2.neighbor.feature_skin_over_d = 0.05;
    s2.neighbor.refresh_fraction = 0.0; // every rebuild enumerates every pair
    s2.neighbor.sort_every = 3;
    const Outcome c = collapse(2, s2, true);
    same(a, c);
    CHECK(c.counters.enumerated_pairs > a.counters.enumerated_pairs);
    // nor do the per-pair window margins: every spring at the run's margin, the same run, with
    // more feature pairs evaluated
    const Outcome e = collapse(2, s, true, false);
    same(a, e);
    CHECK(e.counters.evaluated > a.counters.evaluated);
    CHECK(c.counters.kept_pairs == 0);
    CHECK(a.counters.kept_pairs > 0); // the default rebuilds keep most lists
    CHECK(a.obs.back().ke_mean > 0);  // it moved
    CHECK(a.result.max_springs > 3);  // contacts with several feature springs occurred
    CHECK(a.result.max_overlap_over_d > 0);
    // the adaptive step: a step of its own every step, the same on 1 and 2 threads
    sim::Settings s3 = s;
    s3.time.dt_rule = sim::DtRule::adaptive;
    const Outcome f = collapse(1, s3, true), g = collapse(2, s3, true);
    same(f, g);
    CHECK(f.result.steps == g.result.steps);
    CHECK(f.result.steps != a.result.steps);
    CHECK(f.result.t_end == s.time.t_end_s); // it lands on t_end, not a sum of steps past it
}

TEST_CASE("a flowing Voronoi column keeps its feature lists and misses no contact", "[sim][poly]") {
    // the per-pair rebuild rule (sim/poly_contacts.h): in the flow after the release the
    // default lists are kept across many steps; a feature skin of 0.006 d re-enumerates them
    // every few steps, close to an exact search at every step. The same run, bitwise.
    sim::Settings s = small_voronoi();
    s.time.t_end_s = 0.03;
    const Outcome a = collapse(2, s, true);
    sim::Settings s3 = s;
    s3.neighbor.feature_skin_over_d = 0.006;
    const Outcome t = collapse(2, s3, true);
    same(a, t);
    INFO("rebuilds: default " << a.counters.rebuilds << ", fine skin " << t.counters.rebuilds);
    CHECK(t.counters.rebuilds > 4 * a.counters.rebuilds);
    CHECK(a.counters.kept_pairs > a.counters.enumerated_pairs); // most lists are kept
    CHECK(a.obs.back().ke_mean > 0);
    // nor does the inside cache of the vertex-face pairs (poly::InsideCache): with every edge
    // of every face tested, the same run. A bound that ignored the path since it was computed
    // fails this; its rotation term (|sd| / r < 0.2 of the path) is below what this run shows
    // and rests on the proof in sim/poly/eval.h
    const Outcome u = collapse(2, s, true, true, false);
    same(a, u);
    INFO("vertex-face pairs proven inside: " << a.counters.inside_hits << " of "
                                             << a.counters.evaluated << " evaluations");
    CHECK(u.counters.inside_hits == 0);
    CHECK(a.counters.inside_hits > a.counters.evaluated / 10);
}

TEST_CASE("a Voronoi run whose grains interpenetrate fails instead of giving a result",
          "[sim][poly]") {
    // three times the default time step (t_c/13 of one spring, inside the t_c/10 that is
    // accepted) cannot hold the many-spring contacts of a tall column right after the release
    // (data/timestep_study: at only twice the default, 6 of 12 such runs blew up): the overlap
    // reaches the two sphero-radii and the run must stop. (At twice the default whether a given
    // column blows up is chaotic: it changed with the last bits of the rotation.)
    sim::Settings s = small_voronoi();
    s.column.radius_m = 0.006;
    s.column.height_m = 0.024;
    s.grains.species = {{"glass", 1.0, 2500, 0.3, 0.4}};
    s.seed = 1;
    s.time.t_end_s = 0.05;
    double dt = 0; // the default: the column runs
    CHECK_NOTHROW(dt = collapse(1, s).result.dt);
    REQUIRE(dt > 0);
    s.time.dt_s = 3.0 * dt;
    try {
        collapse(1, s);
        FAIL("the run went on");
    } catch (const sim::RunFailed& e) {
        CHECK_THAT(e.what(), Catch::Contains("grains interpenetrate") &&
                                 Catch::Contains("time.dt_multiplicity"));
        CHECK(e.failure.t < 0.05);
    }
}

TEST_CASE("a Voronoi column collapses to a pile", "[sim][poly]") {
    sim::Settings s = small_voronoi();
    s.column.radius_m = 0.005;
    s.column.height_m = 0.008;
    s.time.t_end_s = 0.6;
    s.time.stop_when_halted = true;
    const Outcome o = collapse(2, s);
    const sim::RunResult& r = o.result;
    INFO("R_inf " << r.R_inf << ", H_inf " << r.H_inf << ", t_f " << r.t_f << ", overlap "
                  << r.max_overlap_over_d << ", wall overlap " << r.max_wall_overlap_over_d);
    CHECK(r.halted);
    CHECK(r.Rr > 0.3);            // it spread ...
    CHECK(r.H_inf < 0.8 * r.H_i); // ... and lost height
    CHECK(r.H_inf > 2 * 0.002);   // a pile, not a monolayer
    // the rounded shape must carry the overlap: below half the sphero-radius (R_s = 0.05 d)
    CHECK(r.max_overlap_over_d < 0.025);
    CHECK(r.max_wall_overlap_over_d < 0.025);
    CHECK(r.phi_i == Approx(0.8).margin(0.02));
    CHECK(r.contact_fraction.size() == 3);
}

TEST_CASE("the time step accounts for the contact multiplicity", "[sim][poly]") {
    sim::Settings s = small_voronoi();
    sim::GrainStats g;
    g.d_mean = g.d_min = g.d_max = 0.002;
    g.height = 0.012;
    g.m_min = 4e-6;
    const sim::Scenario sc = sim::resolve_scenario(s, g);
    const double t_c = sim::contact_time(sc.contact.kn, 0.5 * g.m_min);
    CHECK(sc.t_c == t_c);
    CHECK(sc.dt_multiplicity == sim::default_dt_multiplicity);
    // default dt = t_c(N K_n) / 20 = t_c / (20 sqrt(N)), refused above t_c / (5 sqrt(N))
    CHECK(sc.contact.dt == Approx(t_c / (20 * std::sqrt(sim::default_dt_multiplicity))));
    CHECK(sc.dt_max == Approx(t_c / (5 * std::sqrt(sim::default_dt_multiplicity))));
    CHECK(sc.contact.kn == Approx(sim::auto_kn_poly(2678, 0.012, 0.002)));
    CHECK(sc.contact.kt == Approx(0.5 * sc.contact.kn));
    s.time.dt_multiplicity = 30;
    const sim::Scenario s30 = sim::resolve_scenario(s, g);
    CHECK(s30.contact.dt == Approx(t_c / (20 * std::sqrt(30.0))));
    s.time.dt_s = 1.01 * t_c / (5 * std::sqrt(30.0));
    CHECK_THROWS_WITH(sim::resolve_scenario(s, g),
                      Catch::Contains("time.dt_s") && Catch::Contains("time.dt_multiplicity"));
    s.time.dt_s = 0.99 * t_c / (5 * std::sqrt(30.0));
    CHECK_NOTHROW(sim::resolve_scenario(s, g));
    s.time.dt_multiplicity = 0.5;
    CHECK_THROWS_WITH(sim::resolve_scenario(s, g), Catch::Contains("time.dt_multiplicity"));
    // spheres ignore it
    sim::Settings sp;
    const sim::Scenario ss = sim::resolve_scenario(sp, sim::pour_stats(sp));
    CHECK(ss.dt_multiplicity == 1.0);
    CHECK(ss.contact.dt == Approx(ss.t_c / 20));
}

TEST_CASE("a run reports the worst multiplicity against its time step", "[sim][poly]") {
    // an under-resolved run (dt at the limit for N = 1) must show dt / t_c(N_max) above 0.2
    sim::Settings s = small_voronoi();
    s.time.t_end_s = 0.01;
    s.time.dt_multiplicity = 1;
    const Outcome o = collapse(2, s);
    const sim::RunResult& r = o.result;
    INFO("max springs " << r.max_springs << ", wall " << r.max_wall_springs);
    REQUIRE(r.max_springs >= 4);
    const double n = std::max(double(r.max_springs), 0.5 * double(r.max_wall_springs));
    CHECK(r.dt_over_tc_worst == Approx(r.dt * std::sqrt(n) / r.t_c).epsilon(1e-12));
    CHECK(r.dt_over_tc_worst > 0.1); // dt = t_c/20 for one spring is t_c(N)/10 at N = 4
    CHECK(r.springs_per_contact >= 1.0);
}

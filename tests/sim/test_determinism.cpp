// SPDX-License-Identifier: MIT
// Determinism: pair forces go to pair-indexed arrays and are summed per grain in stable-id
// order, so the same column collapses bitwise identically on 1 and 2 threads, with or without
// spatial re-sorting of the grains.
#include <catch2/catch.hpp>
#include <omp.h>

#include "sim/parallel.h"
#include "sim/run.h"
#include "sim/scenario.h"

using namespace pilelab;

namespace {

struct Keep : sim::RunSink {
    std::vector<sim::Observation> obs;
    void observe(const sim::Observation& o) override { obs.push_back(o); }
};

struct Outcome {
    std::vector<sim::Observation> obs;
    sim::WorldState state;
};

Outcome collapse(int threads, int sort_every) {
    omp_set_num_threads(threads);
    sim::parallel_min_items() = 0; // the small column must run on the threads too
    sim::Settings s;
    s.column.radius_m = 0.005;
    s.column.height_m = 0.01;
    s.base.half_width_m = 0.015;
    s.time.t_end_s = 0.08;
    s.time.stop_when_halted = false;
    s.neighbor.sort_every = sort_every;
    s.seed = 11;
    const sim::Scenario sc = sim::resolve_scenario(s, sim::pour_stats(s));
    sim::World w = sim::build_sphere_column(sc, {}, nullptr);
    sim::release_tube(w, sc);
    sim::RunState st = sim::begin_run(w, sc);
    Keep k;
    sim::run_collapse(w, sc, st, {}, k, nullptr);
    omp_set_num_threads(2);
    sim::parallel_min_items() = 2048;
    return {k.obs, sim::save_state(w)};
}

} // namespace

TEST_CASE("a collapse is bitwise identical on 1 and 2 threads", "[sim][determinism]") {
    const Outcome a = collapse(1, 20), b = collapse(2, 20), c = collapse(2, 3);
    REQUIRE(a.obs.size() == b.obs.size());
    REQUIRE(a.obs.size() > 50);
    for (std::size_t k = 0; k < a.obs.size(); ++k) {
        CHECK(a.obs[k].ke_mean == b.obs[k].ke_mean);
        CHECK(a.obs[k].r_front == b.obs[k].r_front);
        CHECK(a.obs[k].contacts == b.obs[k].contacts);
        CHECK(a.obs[k].ke_mean == c.obs[k].ke_mean);
    }
    REQUIRE(a.state.x.size() == b.state.x.size());
    for (std::size_t i = 0; i < a.state.x.size(); ++i) {
        CHECK(a.state.x[i] == b.state.x[i]);
        CHECK(a.state.x[i] == c.state.x[i]);
        CHECK(a.state.w[i] == b.state.w[i]);
    }
    CHECK(a.obs.back().ke_mean > 0); // it moved
}

TEST_CASE("run_column runs a column from settings alone", "[sim][run]") {
    sim::Settings s;
    s.column.radius_m = 0.005;
    s.column.height_m = 0.006;
    s.base.half_width_m = 0.013;
    s.time.t_end_s = 0.4;
    s.seed = 2;
    sim::RunStatus st = sim::RunStatus::interrupted;
    const sim::RunResult r = sim::run_column(s, nullptr, {}, nullptr, &st);
    CHECK(st == sim::RunStatus::finished);
    CHECK(r.n_grains > 50);
    CHECK(r.R_inf > s.column.radius_m);
    CHECK(r.halted);
    CHECK(r.H_inf < r.H_i);
    s.column.packing = sim::PackingSource::file;
    CHECK_THROWS_AS(sim::run_column(s), sim::SettingsError);
}

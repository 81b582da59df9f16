// SPDX-License-Identifier: MIT
// The AVX2 gamma law (sim/sphere_gamma_avx2.h) gives the bits of the scalar law: the same column
// collapses with the kernel and without it (sim::use_simd), on 1 and 2 threads, for both lever
// arms, and every position, velocity, force and torque is bitwise equal.
#include <catch2/catch.hpp>
#include <omp.h>

#include "sim/parallel.h"
#include "sim/run.h"
#include "sim/scenario.h"
#include "sim/sphere_gamma_avx2.h"

using namespace pilelab;

namespace {

sim::WorldState collapse(bool simd, int threads, bool full_lever, std::uint64_t* touching) {
    omp_set_num_threads(threads);
    sim::parallel_min_items() = 0; // the small column must run on the threads too
    sim::use_simd() = simd;
    sim::Settings s;
    s.column.radius_m = 0.005;
    s.column.height_m = 0.01;
    s.base.half_width_m = 0.015; // a rough base: fixed grains' rows, grain-fixed overlaps
    s.contact.damping = sim::DampingModel::gamma;
    s.contact.gamma_n_per_s = 20000;
    s.contact.gamma_t_per_s = 10000;
    s.contact.wall_gamma_n_per_s = 15000;
    s.contact.wall_gamma_t_per_s = 7500;
    s.contact.lever_arm_full_radius = full_lever;
    s.time.t_end_s = 0.06;
    s.time.stop_when_halted = false;
    s.seed = 5;
    const sim::Scenario sc = sim::resolve_scenario(s, sim::pour_stats(s));
    sim::World w = sim::build_sphere_column(sc, {}, nullptr);
    sim::release_tube(w, sc);
    sim::RunState st = sim::begin_run(w, sc);
    sim::RunSink none;
    sim::run_collapse(w, sc, st, {}, none, nullptr);
    *touching = w.touching_pairs();
    omp_set_num_threads(2);
    sim::parallel_min_items() = 2048;
    sim::use_simd() = true;
    return sim::save_state(w);
}

} // namespace

TEST_CASE("the AVX2 gamma law gives the scalar law's bits", "[sim][determinism][simd]") {
    if (!sim::sphere_gamma_avx2_available()) WARN("this CPU has no AVX2: only the scalar law ran");
    for (const bool full_lever : {true, false}) {
        std::uint64_t c_scalar = 0, c_simd = 0, c_simd2 = 0;
        const sim::WorldState a = collapse(false, 1, full_lever, &c_scalar);
        const sim::WorldState b = collapse(true, 1, full_lever, &c_simd);
        const sim::WorldState c = collapse(true, 2, full_lever, &c_simd2);
        CHECK(c_scalar > 50); // the pile has contacts at the end
        CHECK(c_simd == c_scalar);
        CHECK(c_simd2 == c_scalar);
        REQUIRE(a.x.size() == b.x.size());
        REQUIRE(a.x.size() == c.x.size());
        std::size_t moved = 0, differ = 0;
        for (std::size_t i = 0; i < a.x.size(); ++i) {
            moved += a.mobile[i] && a.v[i] != Eigen::Vector3d::Zero() ? 1 : 0;
            for (const sim::WorldState* o : {&b, &c})
                differ += a.x[i] != o->x[i] || a.v[i] != o->v[i] || a.w[i] != o->w[i] ||
                                  a.f[i] != o->f[i] || a.tq[i] != o->tq[i]
                              ? 1
                              : 0;
        }
        CHECK(moved > 50);
        CHECK(differ == 0);
    }
}

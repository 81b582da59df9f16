// SPDX-License-Identifier: MIT
// bench_poly: the Voronoi engine alone (links only pilelab_sim, so it runs under valgrind's
// callgrind, which the full pilelab binary does not: one of its libraries uses rdtscp).
//   build/bin/bench_poly [grains=2000] [threads=1] [warmup=500] [steps=500] [alpha=2]
// Builds the column of `pilelab bench --shape voronoi`, releases it, runs the warm-up and the
// measured steps, and prints the CPU and wall time per grain-step, the engine's stages and
// counters, and a hash of the final state (x, v, q, w, f, tq by stable id): equal hashes on 1
// and 2 threads, or before and after a change, mean bitwise equal trajectories.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sys/resource.h>

#include <omp.h>

#include "sim/poly_contacts.h"
#include "sim/scenario.h"
#include "sim/world.h"

#include "bench/bench_util.h"
#include "bench/voronoi_bench.h"

namespace {

using pilelab::bench::cpu_seconds;
using pilelab::bench::Hash;

} // namespace

int main(int argc, char** argv) {
    using namespace pilelab;
    auto arg = [&](int i, double d) { return argc > i ? std::atof(argv[i]) : d; };
    const auto n = static_cast<std::size_t>(arg(1, 2000));
    const int threads = static_cast<int>(arg(2, 1));
    const auto warm = static_cast<std::uint64_t>(arg(3, 500));
    const auto steps = static_cast<std::uint64_t>(arg(4, 500));
    const double alpha = arg(5, 2.0);
    omp_set_num_threads(threads);
    sim::VoronoiColumn c = sim::build_voronoi_column_world(bench::voronoi_bench_settings(n, alpha));
    sim::World& w = c.world;
    sim::release_tube(w, c.sc);
    w.prime();
    for (std::uint64_t k = 0; k < warm; ++k) w.step();
    w.poly()->reset_times();
    w.poly()->reset_counters();
    const double c0 = cpu_seconds(), t0 = omp_get_wtime();
    for (std::uint64_t k = 0; k < steps; ++k) w.step();
    const double wall = omp_get_wtime() - t0, cpu = cpu_seconds() - c0;
    const sim::Particles& p = w.particles();
    const double gs = static_cast<double>(p.n_mobile) * static_cast<double>(steps);
    Hash h;
    for (std::size_t id = 0; id < p.size(); ++id) {
        const std::size_t i = p.index_of_id[id];
        h.add(p.x[i].data(), sizeof(double) * 3);
        h.add(p.v[i].data(), sizeof(double) * 3);
        h.add(p.q[i].coeffs().data(), sizeof(double) * 4);
        h.add(p.w[i].data(), sizeof(double) * 3);
        h.add(p.f[i].data(), sizeof(double) * 3);
        h.add(p.tq[i].data(), sizeof(double) * 3);
    }
    const sim::PolyTimes& t = w.poly()->times();
    const sim::PolyCounters& k = w.poly()->counters();
    const double us = 1e6 / gs;
    std::printf("grains %zu threads %d steps %llu: cpu %.3f us/gs, wall %.3f us/gs (%.3e gs/s)\n",
                p.n_mobile, threads, static_cast<unsigned long long>(steps), cpu * us, wall * us,
                gs / wall);
    std::printf("stages (wall us/gs): integrate %.3f features %.3f neighbor %.3f lists %.3f "
                "narrow %.3f gather %.3f\n",
                t.integrate * us, t.features * us, t.neighbor * us, t.lists * us, t.narrow * us,
                t.gather * us);
    const double st = static_cast<double>(std::max<std::uint64_t>(k.steps, 1));
    std::printf("per step: evaluated %.0f springs %.0f listed %llu; rebuilds %llu\n",
                static_cast<double>(k.evaluated) / st, static_cast<double>(k.springs) / st,
                static_cast<unsigned long long>(k.listed_features),
                static_cast<unsigned long long>(k.rebuilds));
    const double vb = w.poly()->speed_bound(w.state()), dt = w.contact().dt;
    std::printf("dt %.3e s, speed bound %.3e m/s, window margin 1.05 v dt = %.3e m (R_s %.3e m)\n",
                dt, vb, 1.05 * vb * dt, w.poly()->shapes()[0].sphero_radius);
    std::printf("state hash %016llx\n", static_cast<unsigned long long>(h.h));
    return 0;
}

// SPDX-License-Identifier: MIT
// bench_sphere: the sphere engine alone, for profiling (it runs under valgrind's callgrind, which
// the full pilelab binary does not: one of its libraries uses rdtscp) and state hashes.
//   build/bin/bench_sphere N [threads=1] [warmup=500] [steps=500]
//       the poured column of `pilelab bench --grains N` (alpha 2), from its cache file
//       (~/.cache/pilelab; run `pilelab bench --grains N` once to pour it)
//   build/bin/bench_sphere CONFIG.toml [threads] [warmup] [steps] [key=value ...]
//       the packing of a configuration (column.packing = "file"), as `pilelab bench --config`
// Releases the column, runs the warm-up and the measured steps, and prints the wall time per
// grain-step, the stages, the pair list's size and rebuilds, and a hash of the final state (x, v,
// w, f, tq by stable id): equal hashes on 1 and 2 threads, or before and after a change, mean
// bitwise equal trajectories. BENCH_SIMD=0 runs the scalar contact law instead of the AVX2 one
// (the same bits). BENCH_STATE=FILE saves the state after the warm-up (first run) or starts
// from it (later runs, which then skip the warm-up).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <sys/resource.h>
#include <vector>

#include <omp.h>

#include "apps/config.h"
#include "data/lammps_dump.h"
#include "data/packing_file.h"
#include "data/run_file.h"
#include "sim/scenario.h"
#include "sim/sphere_gamma_avx2.h"
#include "sim/world.h"

#include "bench/bench_util.h"
#include "bench/sphere_bench.h"

namespace {

using pilelab::bench::cpu_seconds;
using pilelab::bench::Hash;

} // namespace

int main(int argc, char** argv) {
    using namespace pilelab;
    if (argc < 2) {
        std::fprintf(stderr, "usage: bench_sphere N|CONFIG.toml [threads] [warmup] [steps] "
                             "[key=value ...]\n");
        return 2;
    }
    auto arg = [&](int i, double d) { return argc > i ? std::atof(argv[i]) : d; };
    const std::string what = argv[1];
    const int threads = static_cast<int>(arg(2, 1));
    const auto warm = static_cast<std::uint64_t>(arg(3, 500));
    const auto steps = static_cast<std::uint64_t>(arg(4, 500));
    sim::Packing pk;
    sim::Settings s;
    if (what.size() > 5 && what.substr(what.size() - 5) == ".toml") {
        std::vector<std::string> sets;
        for (int i = 5; i < argc; ++i) sets.emplace_back(argv[i]);
        s = apps::load_config_file(what, sets).settings;
        const auto& col = s.column;
        pk = data::is_hdf5(col.file)
                 ? data::read_packing(col.file)
                 : data::read_lammps_dump(col.file, col.file_units, col.file_fixed_types);
    } else {
        const auto n = static_cast<std::size_t>(std::atof(what.c_str()));
        s = bench::sphere_bench_settings(n, 2.0);
        const char* home = std::getenv("HOME");
        const std::string file = bench::sphere_bench_cache_file(
            std::string(home ? home : ".") + "/.cache/pilelab", n, 2.0);
        if (!std::filesystem::exists(file)) {
            std::fprintf(stderr, "bench_sphere: no %s (run `pilelab bench --grains %zu` once)\n",
                         file.c_str(), n);
            return 2;
        }
        pk = data::read_packing(file);
    }
    const sim::Scenario sc =
        sim::resolve_scenario(s, sim::packing_stats(pk, sim::packing_z_ref(pk, 0.0)));
    omp_set_num_threads(threads);
    if (const char* e = std::getenv("BENCH_SIMD")) sim::use_simd() = std::atoi(e) != 0;
    // BENCH_STATE=FILE: the state after the warm-up, written by the first run and read by the
    // next ones (a late window of a long run without its warm-up; the same bits as running it)
    const char* state_file = std::getenv("BENCH_STATE");
    const bool have_state = state_file && std::filesystem::exists(state_file);
    sim::World w = have_state ? sim::restore_world(data::read_fill_checkpoint(state_file).world, sc)
                              : sim::make_world(sc, pk);
    if (const char* e = std::getenv("BENCH_SORT_EVERY")) w.set_sort_every(std::atoi(e));
    if (!have_state) {
        sim::release_tube(w, sc);
        w.prime();
        for (std::uint64_t k = 0; k < warm; ++k) w.step();
        if (state_file)
            data::write_fill_checkpoint(state_file, "", {"grain"}, sim::save_state(w), {});
    }
    w.reset_stage_times();
    const std::uint64_t builds0 = w.neighbors().builds();
    const double c0 = cpu_seconds(), t0 = omp_get_wtime();
    double touching = 0;
    for (std::uint64_t k = 0; k < steps; ++k) {
        w.step();
        if (k % 10 == 0) touching += static_cast<double>(w.touching_pairs());
    }
    const double wall = omp_get_wtime() - t0, cpu = cpu_seconds() - c0;
    touching /= static_cast<double>((steps + 9) / 10);
    const sim::Particles& p = w.particles();
    const double gs = static_cast<double>(p.n_mobile) * static_cast<double>(steps);
    Hash h;
    for (std::size_t id = 0; id < p.size(); ++id) {
        const std::size_t i = p.index_of_id[id];
        h.add(p.x[i].data(), sizeof(double) * 3);
        h.add(p.v[i].data(), sizeof(double) * 3);
        h.add(p.w[i].data(), sizeof(double) * 3);
        h.add(p.f[i].data(), sizeof(double) * 3);
        h.add(p.tq[i].data(), sizeof(double) * 3);
    }
    const sim::StageTimes& t = w.stage_times();
    const double us = 1e6 / gs;
    std::printf("grains %zu (+%zu fixed) threads %d steps %llu: wall %.4f us/gs (%.3e gs/s), cpu "
                "%.4f us/gs\n",
                p.n_mobile, p.size() - p.n_mobile, threads, static_cast<unsigned long long>(steps),
                wall * us, gs / wall, cpu * us);
    std::printf("stages (wall us/gs): kick_drift %.4f broad %.4f narrow %.4f gather %.4f\n",
                t.kick_drift * us, t.broad_phase * us, t.narrow_phase * us, t.gather * us);
    std::printf("pairs %zu, touching %.0f (mean of every 10th step), rebuilds %llu\n",
                w.neighbors().size(), touching,
                static_cast<unsigned long long>(w.neighbors().builds() - builds0));
    std::printf("hash %016llx\n", static_cast<unsigned long long>(h.h));
    return 0;
}

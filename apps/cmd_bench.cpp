// SPDX-License-Identifier: MIT
// pilelab bench: particle-steps per second and contacts per second of column collapses, for
// several column sizes and thread counts, with the time per stage and the growth of the cost
// with N. Columns are poured once and cached as packing files (data/packing_file.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sys/resource.h>

#include <omp.h>

#include "apps/commands.h"
#include "apps/config.h"
#include "apps/terminal.h"
#include "data/json.h"
#include "data/lammps_dump.h"
#include "data/packing_file.h"
#include "sim/poly_contacts.h"
#include "sim/scenario.h"

#include "bench/sphere_bench.h"
#include "bench/voronoi_bench.h"

namespace pilelab::apps {
using data::Json;
namespace fs = std::filesystem;

namespace {

struct BenchOptions {
    std::string shape = "sphere";
    std::vector<std::size_t> grains; ///< default: 5k/20k/80k spheres, 2k/10k/40k Voronoi
    std::vector<int> threads{1, 2};
    std::vector<double> alpha{2.0};
    std::uint64_t steps = 0, warmup = 500; ///< steps default: 2000 spheres, 500 Voronoi
    double warmup_s = 0;                   ///< Voronoi: simulated warm-up time (s), 0 = steps
    std::string cache, config;
    std::string job;           ///< "lab" or a configuration file: one whole run, timed
    double t_end_s = 0;        ///< job: stop at this simulated time (s), 0 = the run's own end
    double project_to_s = 0.6; ///< job: simulated time the projection extrapolates to (s)
    bool json = false;
};

struct BenchResult {
    std::string shape;
    std::size_t grains = 0, fixed = 0;
    int threads = 1;
    std::uint64_t steps = 0;
    double wall_s = 0, grain_steps_per_s = 0, contacts_per_s = 0, mean_contacts = 0;
    sim::StageTimes stages;
    std::uint64_t builds = 0;
    // [poly]
    double alpha = 0, cpu_s = 0, t0 = 0; ///< aspect ratio, process CPU time, simulated start (s)
    sim::PolyTimes poly;                 ///< engine stages (s)
    sim::PolyCounters counters;
    double build_s = 0; ///< building the Voronoi column (s)

    /// Rates from grains, steps and wall_s; contacts summed over `samples` sampled steps.
    void set_rates(double contacts, std::uint64_t samples) {
        grain_steps_per_s = static_cast<double>(grains) * static_cast<double>(steps) / wall_s;
        mean_contacts = samples ? contacts / static_cast<double>(samples) : 0.0;
        contacts_per_s = mean_contacts * static_cast<double>(steps) / wall_s;
    }
};

double cpu_seconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string cache_dir(const std::string& given) {
    if (!given.empty()) return given;
    if (const char* x = std::getenv("XDG_CACHE_HOME")) return std::string(x) + "/pilelab";
    if (const char* h = std::getenv("HOME")) return std::string(h) + "/.cache/pilelab";
    return "bench-cache";
}

/// The packing and scenario of one benchmark column (built and cached on first use).
struct Column {
    sim::Scenario sc;
    sim::Packing pk;
};

Column sphere_bench_column(std::size_t n, double alpha, const std::string& dir, bool quiet) {
    const sim::Settings s = bench::sphere_bench_settings(n, alpha);
    fs::create_directories(dir);
    const std::string name = bench::sphere_bench_cache_file(dir, n, alpha);
    Column c;
    if (fs::exists(name)) {
        c.pk = data::read_packing(name);
    } else {
        if (!quiet)
            std::fprintf(stderr,
                         "pilelab bench: pouring a column of ~%zu spheres (once; cached "
                         "in %s)\n",
                         n, name.c_str());
        Progress prog(quiet);
        sim::PrepControl ctl;
        ctl.progress = [&](const sim::PrepProgress& p) { prog.fill(p); };
        ctl.stop_requested = [] { return stop_requested(); };
        const sim::Scenario sc0 = sim::resolve_scenario(s, sim::pour_stats(s));
        sim::World w = sim::build_sphere_column(sc0, ctl, nullptr);
        prog.done();
        c.pk = data::packing_of(w);
        c.pk.source = "pilelab bench: poured sphere column";
        data::write_packing(name, c.pk, {{"alpha", alpha}});
    }
    const double z_ref = sim::packing_z_ref(c.pk, 0.0);
    c.sc = sim::resolve_scenario(s, sim::packing_stats(c.pk, z_ref));
    return c;
}

BenchResult measure_voronoi(std::size_t n, double alpha, int threads, const BenchOptions& o,
                            std::uint64_t steps) {
    omp_set_num_threads(threads);
    const double b0 = omp_get_wtime();
    sim::VoronoiColumn c = sim::build_voronoi_column_world(bench::voronoi_bench_settings(n, alpha));
    BenchResult r;
    r.build_s = omp_get_wtime() - b0;
    sim::World& w = c.world;
    sim::release_tube(w, c.sc);
    w.prime();
    const auto warm = o.warmup_s > 0
                          ? static_cast<std::uint64_t>(std::llround(o.warmup_s / c.sc.contact.dt))
                          : o.warmup;
    for (std::uint64_t k = 0; k < warm; ++k) {
        if ((k & 255) == 0 && stop_requested()) break;
        w.step();
    }
    w.reset_stage_times();
    w.poly()->reset_times();
    w.poly()->reset_counters();
    const std::uint64_t builds0 = w.neighbors().builds();
    r.t0 = w.time();
    double contacts = 0;
    std::uint64_t samples = 0;
    const double c0 = cpu_seconds(), t0 = omp_get_wtime();
    for (std::uint64_t k = 0; k < steps; ++k) {
        w.step();
        if (k % 50 == 0) {
            contacts += static_cast<double>(w.touching_pairs());
            ++samples;
        }
    }
    r.wall_s = omp_get_wtime() - t0;
    r.cpu_s = cpu_seconds() - c0;
    r.shape = "voronoi";
    r.alpha = alpha;
    r.grains = w.particles().n_mobile;
    r.threads = threads;
    r.steps = steps;
    r.set_rates(contacts, samples);
    r.stages = w.stage_times();
    r.poly = w.poly()->times();
    r.counters = w.poly()->counters();
    r.builds = w.neighbors().builds() - builds0;
    return r;
}

Column config_column(const std::string& path) {
    const Config cfg = load_config_file(path);
    if (cfg.settings.column.packing != sim::PackingSource::file)
        throw InputError("bench --config: the configuration must read a packing file "
                         "(column.packing = \"file\")");
    Column c;
    const auto& col = cfg.settings.column;
    c.pk = data::is_hdf5(col.file)
               ? data::read_packing(col.file)
               : data::read_lammps_dump(col.file, col.file_units, col.file_fixed_types);
    const double z_ref = sim::packing_z_ref(c.pk, 0.0);
    c.sc = sim::resolve_scenario(cfg.settings, sim::packing_stats(c.pk, z_ref));
    return c;
}

BenchResult measure(const Column& c, int threads, std::uint64_t warmup, std::uint64_t steps,
                    const std::string& shape) {
    omp_set_num_threads(threads);
    sim::World w = sim::make_world(c.sc, c.pk);
    sim::release_tube(w, c.sc);
    w.prime();
    for (std::uint64_t k = 0; k < warmup; ++k) w.step();
    w.reset_stage_times();
    const std::uint64_t builds0 = w.neighbors().builds();
    double contacts = 0;
    std::uint64_t samples = 0;
    const double t0 = omp_get_wtime();
    for (std::uint64_t k = 0; k < steps; ++k) {
        w.step();
        if (k % 50 == 0) {
            contacts += static_cast<double>(w.touching_pairs());
            ++samples;
        }
    }
    BenchResult r;
    r.wall_s = omp_get_wtime() - t0;
    r.shape = shape;
    r.grains = w.particles().n_mobile;
    r.fixed = w.particles().size() - r.grains;
    r.threads = threads;
    r.steps = steps;
    r.set_rates(contacts, samples);
    r.stages = w.stage_times();
    r.builds = w.neighbors().builds() - builds0;
    return r;
}

/// Least-squares slope of log(wall per step) against log N.
double growth_exponent(const std::vector<BenchResult>& rs, int threads) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int n = 0;
    for (const auto& r : rs) {
        if (r.threads != threads) continue;
        const double x = std::log(static_cast<double>(r.grains));
        const double y = std::log(r.wall_s / static_cast<double>(r.steps));
        sx += x;
        sy += y;
        sxx += x * x;
        sxy += x * y;
        ++n;
    }
    if (n < 2) return std::nan("");
    return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

/// World's stage times as a JSON object (s).
std::string stages_json(const sim::StageTimes& t) {
    Json st;
    st.num("kick_drift_s", t.kick_drift);
    st.num("broad_phase_s", t.broad_phase);
    st.num("narrow_phase_s", t.narrow_phase);
    st.num("gather_s", t.gather);
    return st.text();
}

std::string result_json(const BenchResult& r) {
    Json j;
    j.str("shape", r.shape);
    j.num("grains", static_cast<double>(r.grains));
    j.num("fixed", static_cast<double>(r.fixed));
    j.num("threads", r.threads);
    j.num("steps", static_cast<double>(r.steps));
    j.num("wall_s", r.wall_s);
    j.num("grain_steps_per_s", r.grain_steps_per_s);
    j.num("contacts_per_s", r.contacts_per_s);
    j.num("mean_contacts", r.mean_contacts);
    j.num("neighbor_builds", static_cast<double>(r.builds));
    j.raw("stages", stages_json(r.stages));
    if (r.shape == "voronoi") { // [poly]
        j.num("alpha", r.alpha);
        j.num("cpu_s", r.cpu_s);
        j.num("t_start_s", r.t0);
        j.num("build_column_s", r.build_s);
        Json ps;
        ps.num("integrate_s", r.poly.integrate + r.poly.features);
        ps.num("broad_phase_s", r.poly.neighbor);
        ps.num("lists_s", r.poly.lists);
        ps.num("narrow_phase_s", r.poly.narrow);
        ps.num("gather_s", r.poly.gather);
        j.raw("poly_stages", ps.text());
        j.num("rebuilds", static_cast<double>(r.counters.rebuilds));
        j.num("pairs_enumerated", static_cast<double>(r.counters.enumerated_pairs));
        j.num("pairs_kept", static_cast<double>(r.counters.kept_pairs));
        j.num("feature_evaluations_per_step",
              static_cast<double>(r.counters.evaluated) / static_cast<double>(r.steps));
        j.num("springs_per_step",
              static_cast<double>(r.counters.springs) / static_cast<double>(r.steps));
    }
    return j.text();
}

int bench_voronoi(const BenchOptions& o) { // [poly]
    const std::vector<std::size_t> grains =
        o.grains.empty() ? std::vector<std::size_t>{2000, 10000, 40000} : o.grains;
    const std::uint64_t steps = o.steps ? o.steps : 500;
    std::vector<BenchResult> rs;
    if (!o.json)
        std::printf("%-8s %5s %7s %3s %5s %8s %8s %12s %10s %8s %7s  stage share: integrate "
                    "broad lists narrow gather\n",
                    "shape", "alpha", "grains", "thr", "steps", "wall_s", "cpu_s", "grain-steps/s",
                    "cpu_us/gs", "contacts", "springs");
    for (double alpha : o.alpha)
        for (std::size_t n : grains)
            for (int t : o.threads) {
                if (stop_requested()) return 130;
                const BenchResult r = measure_voronoi(n, alpha, t, o, steps);
                rs.push_back(r);
                if (o.json) continue;
                const sim::PolyTimes& p = r.poly;
                const double tot = std::max(p.total(), 1e-12);
                std::printf("%-8s %5.1f %7zu %3d %5llu %8.2f %8.2f %12.3e %10.3f %8.0f %7.0f   "
                            "%4.0f%% %4.0f%% %4.0f%% %5.0f%% %5.0f%%\n",
                            "voronoi", r.alpha, r.grains, r.threads,
                            static_cast<unsigned long long>(r.steps), r.wall_s, r.cpu_s,
                            r.grain_steps_per_s,
                            1e6 * r.cpu_s / (static_cast<double>(r.grains) * r.steps),
                            r.mean_contacts,
                            static_cast<double>(r.counters.springs) / static_cast<double>(r.steps),
                            100 * (p.integrate + p.features) / tot, 100 * p.neighbor / tot,
                            100 * p.lists / tot, 100 * p.narrow / tot, 100 * p.gather / tot);
                std::fflush(stdout);
            }
    if (o.json) {
        std::string arr = "[";
        for (std::size_t k = 0; k < rs.size(); ++k) arr += (k ? ", " : "") + result_json(rs[k]);
        Json j;
        j.raw("results", arr + "]");
        j.num("omp_max_threads", omp_get_num_procs());
        std::cout << j.text() << "\n";
    }
    return 0;
}

/// One whole run from the release to rest (or to --t-end), timed: what a user waits for. No run
/// file is written; the building of the column is timed apart.
int bench_job(const BenchOptions& o) {
    sim::Settings s =
        o.job == "lab" ? bench::lab_column_settings() : load_config_file(o.job).settings;
    if (o.t_end_s > 0) s.time.t_end_s = o.t_end_s;
    s.validate();
    const int threads = *std::max_element(o.threads.begin(), o.threads.end());
    omp_set_num_threads(threads);
    Progress prog(o.json);
    sim::RunControl ctl;
    ctl.progress = [&](const sim::RunProgress& p) { prog.run(p); };
    ctl.stop_requested = [] { return stop_requested(); };
    const double t0 = omp_get_wtime(), c0 = cpu_seconds();
    sim::RunStatus status = sim::RunStatus::finished;
    const sim::RunResult r = sim::run_column(s, nullptr, ctl, nullptr, &status);
    prog.done();
    const double total_s = omp_get_wtime() - t0, cpu_s = cpu_seconds() - c0;
    const double gs = static_cast<double>(r.n_grains) * static_cast<double>(r.steps);
    const double rate = r.wall_s > 0 ? gs / r.wall_s : 0.0;
    const double per_sim_s = r.t_end > 0 ? r.wall_s / r.t_end : 0.0; // wall s per simulated s
    const bool rest = r.halted;
    const double projected = rest ? r.wall_s : per_sim_s * o.project_to_s;
    if (o.json) {
        Json j;
        j.str("job", o.job);
        j.num("grains", static_cast<double>(r.n_grains));
        j.num("threads", threads);
        j.num("steps", static_cast<double>(r.steps));
        j.num("dt_s", r.dt);
        j.num("kn_N_m", r.kn);
        j.num("t_end_s", r.t_end);
        j.boolean("halted", rest);
        j.num("t_f_s", r.t_f);
        j.num("R_inf_m", r.R_inf);
        j.num("H_inf_m", r.H_inf);
        j.num("collapse_wall_s", r.wall_s);
        j.num("total_wall_s", total_s);
        j.num("build_wall_s", total_s - r.wall_s);
        j.num("cpu_s", cpu_s);
        j.num("grain_steps_per_s", rate);
        j.num("wall_s_per_simulated_s", per_sim_s);
        j.num("projected_collapse_wall_s", projected);
        j.num("projected_to_s", rest ? r.t_end : o.project_to_s);
        j.raw("stages", stages_json(r.stage_times));
        std::cout << j.text() << "\n";
    } else {
        std::printf("job %s: %llu grains, %d threads, K_n = %.4g N/m, dt = %.3g s\n", o.job.c_str(),
                    static_cast<unsigned long long>(r.n_grains), threads, r.kn, r.dt);
        std::printf(
            "  column built in %.1f s wall; collapse %.4f s simulated in %llu steps, %.1f s "
            "wall (%.3e grain-steps/s, %.0f s wall per simulated s)\n",
            total_s - r.wall_s, r.t_end, static_cast<unsigned long long>(r.steps), r.wall_s, rate,
            per_sim_s);
        const sim::StageTimes& t = r.stage_times;
        const double tot = std::max(t.total(), 1e-12);
        std::printf("  stage share: kick-drift %.0f %%, broad phase %.0f %%, narrow phase %.0f %%, "
                    "gather %.0f %%\n",
                    100 * t.kick_drift / tot, 100 * t.broad_phase / tot, 100 * t.narrow_phase / tot,
                    100 * t.gather / tot);
        if (rest)
            std::printf(
                "  at rest (t_f = %.3f s): R_inf = %.2f mm, H_inf = %.2f mm; release to rest "
                "took %.1f s wall (%.1f min)\n",
                r.t_f, 1e3 * r.R_inf, 1e3 * r.H_inf, r.wall_s, r.wall_s / 60);
        else
            std::printf("  not at rest by t = %.4f s%s; at this rate %.3f s of collapse would take "
                        "%.0f s wall (%.1f min)\n",
                        r.t_end, status == sim::RunStatus::interrupted ? " (interrupted)" : "",
                        o.project_to_s, projected, projected / 60);
    }
    return status == sim::RunStatus::interrupted ? 130 : 0;
}

int bench(BenchOptions o) {
    install_stop_handlers();
    if (!o.job.empty()) return bench_job(o);
    if (o.shape == "voronoi" && o.config.empty()) return bench_voronoi(o); // [poly]
    if (o.grains.empty()) o.grains = {5000, 20000, 80000};
    if (o.steps == 0) o.steps = 2000;
    std::vector<Column> columns;
    if (!o.config.empty()) {
        columns.push_back(config_column(o.config));
    } else if (o.shape == "sphere") {
        for (double a : o.alpha)
            for (std::size_t n : o.grains)
                columns.push_back(sphere_bench_column(n, a, cache_dir(o.cache), o.json));
    } else {
        throw InputError("bench --shape " + o.shape + ": unknown shape (sphere, voronoi)");
    }
    std::vector<BenchResult> rs;
    if (!o.json)
        std::printf("%-8s %8s %7s %7s %6s %8s %14s %12s %8s   stage share: drift broad narrow "
                    "gather\n",
                    "shape", "grains", "fixed", "threads", "steps", "wall_s", "grain-steps/s",
                    "contacts/s", "contacts");
    for (const Column& c : columns)
        for (int t : o.threads) {
            if (stop_requested()) return 130;
            BenchResult r = measure(c, t, o.warmup, o.steps, o.config.empty() ? o.shape : o.config);
            rs.push_back(r);
            if (!o.json) {
                const double tot = std::max(r.stages.total(), 1e-12);
                std::printf("%-8s %8zu %7zu %7d %6llu %8.2f %14.3e %12.3e %8.0f   %4.0f%% %4.0f%% "
                            "%5.0f%% %5.0f%%\n",
                            o.config.empty() ? o.shape.c_str() : "config", r.grains, r.fixed,
                            r.threads, static_cast<unsigned long long>(r.steps), r.wall_s,
                            r.grain_steps_per_s, r.contacts_per_s, r.mean_contacts,
                            100 * r.stages.kick_drift / tot, 100 * r.stages.broad_phase / tot,
                            100 * r.stages.narrow_phase / tot, 100 * r.stages.gather / tot);
                std::fflush(stdout);
            }
        }
    Json growth;
    for (int t : o.threads) growth.num("threads_" + std::to_string(t), growth_exponent(rs, t));
    if (o.json) {
        std::string arr = "[";
        for (std::size_t k = 0; k < rs.size(); ++k) arr += (k ? ", " : "") + result_json(rs[k]);
        Json j;
        j.raw("results", arr + "]");
        j.raw("cost_exponent_vs_N", growth.text());
        j.num("omp_max_threads", omp_get_num_procs());
        std::cout << j.text() << "\n";
    } else if (columns.size() > 1) {
        std::printf("cost per step grows as N^b: ");
        for (int t : o.threads) std::printf("b = %.3f (%d threads)  ", growth_exponent(rs, t), t);
        std::printf("\n");
    }
    return 0;
}

} // namespace

void add_bench_command(CLI::App& app, Globals& g) {
    auto* b = app.add_subcommand(
        "bench",
        "Measure simulation speed: particle-steps/s and contacts/s of a column collapse right\n"
        "after the release, for several sizes and thread counts, with the time per stage.\n"
        "  pilelab bench                                 spheres, ~5k/20k/80k grains, 1 and 2 "
        "threads\n"
        "  pilelab bench --grains 20000 --threads 2 --json\n"
        "  pilelab bench --config examples/peer_lammps_a2r.toml --steps 5000   a given packing\n"
        "  pilelab bench --shape voronoi --alpha 2,8     Voronoi sphero-polyhedra, ~2k/10k/40k\n"
        "                                                grains (CPU time, stage breakdown)\n"
        "  pilelab bench --job lab                       the lab's column with the paper's grains\n"
        "                                                (examples/lab_column.toml) from release "
        "to\n"
        "                                                rest: the wall time a user waits\n"
        "  pilelab bench --job lab --t-end 0.1           its first 0.1 s, projected to 0.6 s\n"
        "  pilelab bench --job my_column.toml            any configuration, run to rest, no file\n"
        "Columns are poured once and cached (--cache DIR, default ~/.cache/pilelab); Voronoi\n"
        "columns are built each time (seconds).");
    auto o = std::make_shared<BenchOptions>();
    b->add_option("--shape", o->shape, "grain shape: sphere or voronoi")
        ->capture_default_str()
        ->check(CLI::IsMember({"sphere", "voronoi"}));
    b->add_option("--grains", o->grains,
                  "approximate grain counts (default 5000,20000,80000; voronoi 2000,10000,40000)")
        ->delimiter(',')
        ->check(finite_in(1, max_grains)); // an unsigned count: CLI11 reads -5 as 2^64 - 5
    b->add_option("--threads", o->threads, "thread counts to measure")->delimiter(',');
    b->add_option("--alpha", o->alpha, "aspect ratios H_i/R_i of the columns, e.g. 2,8")
        ->delimiter(',');
    b->add_option("--steps", o->steps, "measured steps per case (default 2000; voronoi 500)")
        ->check(finite_in(0, max_steps));
    b->add_option("--warmup", o->warmup, "steps after the release before measuring")
        ->capture_default_str()
        ->check(finite_in(0, max_steps));
    b->add_option("--warmup-time", o->warmup_s,
                  "voronoi: simulated seconds after the release before measuring (overrides "
                  "--warmup; e.g. 0.05 to measure the flowing column)");
    b->add_option("--cache", o->cache, "folder for the poured columns");
    b->add_option("--config", o->config, "measure the column of this configuration instead");
    b->add_option("--job", o->job,
                  "time one whole run instead: \"lab\" (the lab column) or a configuration file; "
                  "--threads gives its thread count (the largest listed)");
    b->add_option("--t-end", o->t_end_s,
                  "job: stop at this simulated time (s) instead of the run's end, and project")
        ->check(finite_in(1e-6, 1e5)); // as time.t_end_s (CLI::PositiveNumber lets NaN through)
    b->add_option("--project-to", o->project_to_s,
                  "job: simulated time (s) a run stopped before rest is projected to")
        ->capture_default_str()
        ->check(finite_in(1e-6, 1e5));
    b->add_flag("--json", o->json, "print one JSON object");
    b->callback([&g, o] { g.exit_code = bench(*o); });
}

} // namespace pilelab::apps

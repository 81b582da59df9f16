// SPDX-License-Identifier: MIT
// pilelab: from photos of sand piles to calibrated DEM simulations and figures.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>
#include <unistd.h>

#include <omp.h>

#include "apps/commands.h"
#include "apps/config.h"
#include "data/h5.h"
#include "data/version.h"
#include "sim/run.h"
#include "sim/types.h"

namespace pa = pilelab::apps;
using namespace pilelab::apps::exit_codes;

namespace {

/// How OpenMP threads wait between parallel regions decides the speed of a 2-thread run, and
/// both extremes hurt (measured on a 2-core VM, 13k grains, 2 threads): threads that spin
/// without end (OMP_WAIT_POLICY=active, or libgomp's default of 300,000 spins) made a run
/// several times slower as soon as another process wanted a core (44 s against 6.7 s at a load
/// of 8); threads that sleep at once (passive) made it 3x slower on an idle machine (9-10 s
/// against 3.2-3.3 s for 3,000 steps: waking a halted virtual CPU costs tens of microseconds,
/// and a step has five parallel regions). pilelab therefore waits passively after a short spin
/// (GOMP_SPINCOUNT=50000, about 50 microseconds, which covers the gaps between the regions of a
/// step). libgomp reads these variables when it loads, before main, so pilelab re-executes itself
/// once with them unless the user set either (OMP_WAIT_POLICY=active is the right choice on a
/// dedicated machine, passive with GOMP_SPINCOUNT=0 on a crowded one). Only the commands that
/// run the engine do: loading pilelab's ~270 libraries takes ~0.35 s, and `info`, `--help` or
/// `measure-pile` would pay it twice for nothing.
bool runs_the_engine(int argc, char** argv) {
    bool engine = false;
    for (int i = 1; i < argc; ++i) {
        const std::string_view a = argv[i];
        if (a == "-h" || a == "--help" || a == "--version") return false;
        engine = engine || a == "simulate" || a == "demo" || a == "sweep" || a == "bench" ||
                 a == "calibrate";
    }
    return engine;
}

void prefer_short_spin(int argc, char** argv) {
    if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT") ||
        std::getenv("PILELAB_NO_REEXEC") || !runs_the_engine(argc, argv))
        return;
    ::setenv("OMP_WAIT_POLICY", "passive", 0);
    ::setenv("GOMP_SPINCOUNT", "50000", 0);
    ::setenv("PILELAB_NO_REEXEC", "1", 1);
    ::execv("/proc/self/exe", argv); // returns only on failure: run on with the default policy
}

} // namespace

int main(int argc, char** argv) {
    prefer_short_spin(argc, argv);
    pa::Globals g;
    for (int i = 0; i < argc; ++i) g.command_line += (i ? " " : "") + std::string(argv[i]);

    CLI::App app{"pilelab " + std::string(pilelab::version()) +
                 ": DEM column collapses of granular mixtures, from lab photos to calibrated "
                 "simulations.\n\nStart with `pilelab demo`; every command explains itself "
                 "with --help.\nUnits are SI everywhere (m, s, kg)."};
    app.set_version_flag("--version", std::string("pilelab ") + pilelab::version() + " (" +
                                          pilelab::git_revision() + ")");
    app.require_subcommand(1);
    app.fallthrough();
    app.add_option("--threads", g.threads,
                   "OpenMP threads (default: all cores); results do not depend on it")
        ->check(pa::whole_in(0, 4096, "a thread count (0 = all cores)"));
    pa::add_simulate_commands(app, g);
    pa::add_bench_command(app, g);
    pa::add_vision_commands(app, g);
    pa::add_render_command(app, g);
    pa::add_calibrate_command(app, g);
    pa::add_sweep_command(app, g);
    pa::add_analysis_commands(app, g);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help and --version exit 0; every parse error is bad input (CLI11's own codes vary)
        return app.exit(e) == 0 ? exit_ok : exit_bad_input;
    } catch (const pa::ConfigError& e) {
        std::fprintf(stderr, "pilelab: configuration error: %s\n", e.what());
        return exit_bad_input;
    } catch (const pa::InputError& e) {
        std::fprintf(stderr, "pilelab: %s\n", e.what());
        return exit_bad_input;
    } catch (const pilelab::sim::SettingsError& e) {
        std::fprintf(stderr, "pilelab: configuration error: %s\n", e.what());
        return exit_bad_input;
    } catch (const pilelab::data::H5Error& e) {
        std::fprintf(stderr, "pilelab: file error: %s\n", e.what());
        return exit_bad_input;
    } catch (const pilelab::sim::RunFailed& e) {
        std::fprintf(stderr, "pilelab: run failed: %s\n", e.what());
        return exit_run_failed;
    } catch (const pilelab::sim::Interrupted&) {
        std::fprintf(stderr, "pilelab: interrupted\n");
        return exit_interrupted;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "pilelab: run failed: out of memory (see the work estimate; a "
                             "smaller column or more memory)\n");
        return exit_run_failed;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "pilelab: run failed: %s\n", e.what());
        return exit_run_failed;
    }
    return g.exit_code;
}

// SPDX-License-Identifier: MIT
// pilelab: from photos of sand piles to calibrated DEM simulations and figures.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <unistd.h>

#include <omp.h>

#include "apps/commands.h"
#include "apps/config.h"
#include "data/h5.h"
#include "data/version.h"
#include "sim/types.h"

namespace pa = pilelab::apps;

namespace {

/// OpenMP threads that spin at barriers make a 2-thread run several times slower than one
/// thread as soon as another process wants a core (measured: 44 s against 6.7 s for the same
/// run at a load of 8 on 2 cores). libgomp reads OMP_WAIT_POLICY when it loads, before main, so
/// pilelab re-executes itself once with the passive policy unless the user chose one
/// (OMP_WAIT_POLICY=active is the right choice on a dedicated machine).
void prefer_passive_wait(char** argv) {
    if (std::getenv("OMP_WAIT_POLICY") || std::getenv("PILELAB_NO_REEXEC")) return;
    ::setenv("OMP_WAIT_POLICY", "passive", 0);
    ::setenv("PILELAB_NO_REEXEC", "1", 1);
    ::execv("/proc/self/exe", argv); // returns only on failure: run on with the default policy
}

} // namespace

int main(int argc, char** argv) {
    prefer_passive_wait(argv);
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
        ->check(CLI::NonNegativeNumber);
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
        return app.exit(e);
    } catch (const pa::ConfigError& e) {
        std::fprintf(stderr, "pilelab: configuration error: %s\n", e.what());
        return 2;
    } catch (const pa::InputError& e) {
        std::fprintf(stderr, "pilelab: %s\n", e.what());
        return 2;
    } catch (const pilelab::sim::SettingsError& e) {
        std::fprintf(stderr, "pilelab: configuration error: %s\n", e.what());
        return 2;
    } catch (const pilelab::data::H5Error& e) {
        std::fprintf(stderr, "pilelab: file error: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "pilelab: error: %s\n", e.what());
        return 1;
    }
    return g.exit_code;
}

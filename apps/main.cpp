// SPDX-License-Identifier: MIT
// pilelab: from photos of sand piles to calibrated DEM simulations and figures.
#include <cstdio>
#include <exception>

#include <omp.h>

#include "apps/commands.h"
#include "apps/config.h"
#include "data/h5.h"
#include "data/version.h"
#include "sim/types.h"

namespace pa = pilelab::apps;

int main(int argc, char** argv) {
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

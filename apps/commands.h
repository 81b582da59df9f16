// SPDX-License-Identifier: MIT
// The pilelab subcommands. Each add_* registers one or more subcommands on the app; the
// callbacks set `exit_code`. Library code throws; main() turns exceptions into messages.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace pilelab::apps {

/// The exit codes of every pilelab command.
namespace exit_codes {
inline constexpr int exit_ok = 0;
inline constexpr int exit_bad_input = 2;     ///< a file, option or value is wrong; nothing ran
inline constexpr int exit_run_failed = 3;    ///< the input was accepted but the work failed
inline constexpr int exit_interrupted = 130; ///< SIGINT/SIGTERM (a checkpoint was written)
} // namespace exit_codes

/// CLI11 check: a finite number in [lo, hi] (CLI11's own NonNegativeNumber and Range let NaN
/// through, as every comparison with NaN is false).
inline CLI::Validator finite_in(double lo, double hi = HUGE_VAL) {
    return CLI::Validator(
        [lo, hi](std::string& v) {
            char* end = nullptr;
            const double x = std::strtod(v.c_str(), &end);
            if (end == v.c_str() || *end != '\0' || !std::isfinite(x) || x < lo || x > hi)
                return "must be a number in [" + CLI::detail::to_string(lo) + ", " +
                       (std::isfinite(hi) ? CLI::detail::to_string(hi) : std::string("inf")) +
                       "], got " + v;
            return std::string();
        },
        "NUMBER");
}

/// CLI11 check: a whole number in [lo, hi], e.g. a thread count (CLI11's NonNegativeNumber
/// answers -1 with its range printed as 0 to 1.8e308, and 1e9 with "Could not convert").
inline CLI::Validator whole_in(long lo, long hi, const char* what) {
    return CLI::Validator(
        [lo, hi, what](std::string& v) {
            char* end = nullptr;
            errno = 0;
            const long x = std::strtol(v.c_str(), &end, 10);
            if (end == v.c_str() || *end != '\0' || errno == ERANGE || x < lo || x > hi)
                return "expected " + std::string(what) + ", a whole number from " +
                       std::to_string(lo) + " to " + std::to_string(hi) + ", got " + v;
            return std::string();
        },
        "INT");
}

/// Bad input from the user (file, option, value): printed as is, exit code 2.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct Globals {
    int threads = 0; ///< 0 = all cores
    std::string command_line;
    int exit_code = 0;
};

void add_simulate_commands(CLI::App& app, Globals& g); // simulate, demo, info, export
void add_bench_command(CLI::App& app, Globals& g);     // bench
void add_vision_commands(CLI::App& app, Globals& g);   // measure-pile, tilt
void add_render_command(CLI::App& app, Globals& g);    // render
void add_calibrate_command(CLI::App& app, Globals& g); // calibrate
void add_sweep_command(CLI::App& app, Globals& g);     // sweep
void add_analysis_commands(CLI::App& app, Globals& g); // analyze, figures

/// Applies --threads (0 = leave OpenMP's default: all cores).
void apply_threads(const Globals& g);

} // namespace pilelab::apps

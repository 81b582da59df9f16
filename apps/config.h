// SPDX-License-Identifier: MIT
// TOML configuration -> sim::Settings. Strict: an unknown key, a wrong type or a bad value is an
// error naming the key (and the line). `--set key=value` overrides are applied to the TOML
// table first, so the run file echoes exactly what ran.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "apps/toml_reader.h"
#include "data/run_file.h"
#include "sim/scenario.h"
#include "sim/settings.h"

namespace pilelab::apps {

struct Config {
    sim::Settings settings;
    data::InputEcho echo; ///< effective TOML text and flat key = value pairs
};

/// The text of an input file `what` (e.g. "configuration file"): it must be a readable,
/// non-empty regular file, else ConfigError naming it.
std::string read_input_file(const std::string& path, const std::string& what);
/// Checks, before any work, that a run file can be written at `out`: its folder exists and
/// takes a new file, and neither `out` nor its .part/.ckpt companions are folders.
void check_output_file(const std::string& out);

/// Work limits of one run, refused before anything is allocated unless --force.
inline constexpr double max_grains = 2e7;
inline constexpr double max_steps = 1e9;
/// The estimate of a run (sim::estimate_work) as one line, "~15,600 grains (+2,300 fixed), ...".
std::string describe_work(const sim::WorkEstimate& e);
/// Estimates the work of `s`; above max_grains, max_steps or the free memory it throws
/// ConfigError naming `origin` unless `force`. Returns the estimate.
sim::WorkEstimate check_work(const sim::Settings& s, const std::string& origin, bool force);

/// Parses TOML text (`origin` names it in messages) with overrides "key=value".
Config load_config_text(const std::string& text, const std::string& origin,
                        const std::vector<std::string>& overrides = {});
Config load_config_file(const std::string& path, const std::vector<std::string>& overrides = {});

/// Applies one override "section.key=value" (value in TOML syntax; bare words are strings) to
/// a table. Array-of-table entries are addressed as species[2].mu (1-based).
void apply_override(toml::table& t, const std::string& assignment);

/// Settings from a TOML table (keys: the settings table, sim/settings_table.h).
sim::Settings settings_from_toml(const toml::table& t, const std::string& origin);

/// Every key of the settings table as TOML comments ("# section.key = default  (unit) doc"),
/// appended by `pilelab demo --print-config`.
std::string key_reference();

/// The built-in demo: spheres, about 3,000 grains, alpha = 2.
extern const char* const demo_config;
/// [poly] The built-in Voronoi demo: about 140 sphero-polyhedra, a 1:1 mixture, alpha = 2.
extern const char* const demo_voronoi_config;

} // namespace pilelab::apps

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

#include "data/run_file.h"
#include "sim/settings.h"

namespace pilelab::apps {

/// A configuration problem: which key (or file), what was expected. Exit code 2.
class ConfigError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct Config {
    sim::Settings settings;
    data::InputEcho echo; ///< effective TOML text and flat key = value pairs
};

/// Parses TOML text (`origin` names it in messages) with overrides "key=value".
Config load_config_text(const std::string& text, const std::string& origin,
                        const std::vector<std::string>& overrides = {});
Config load_config_file(const std::string& path, const std::vector<std::string>& overrides = {});

/// Applies one override "section.key=value" (value in TOML syntax; bare words are strings) to
/// a table. Array-of-table entries are addressed as species[2].mu (1-based).
void apply_override(toml::table& t, const std::string& assignment);

/// Settings from a TOML table (keys documented in README.md, "Configuration").
/// "a string", "an integer", "a number", ... for error messages about a TOML value.
std::string type_name(const toml::node& n);

sim::Settings settings_from_toml(const toml::table& t, const std::string& origin);

/// The built-in demo: spheres, about 3,000 grains, alpha = 2.
extern const char* const demo_config;
/// [poly] The built-in Voronoi demo: about 140 sphero-polyhedra, a 1:1 mixture, alpha = 2.
extern const char* const demo_voronoi_config;

} // namespace pilelab::apps

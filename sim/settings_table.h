// SPDX-License-Identifier: MIT
// The settings table: every configuration key once, as plain data (name, kind, unit, bounds,
// one line of doc, accessors into Settings). It drives Settings::validate() (finiteness and
// bounds), canonical() (the calibration cache key and sweep case ids), the TOML reader in apps/,
// `pilelab demo --print-config` and the key table of README.md (checked by a test). Defaults
// are those of a default-constructed Settings. Nothing here parses text.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "sim/settings.h"

namespace pilelab::sim {

enum class KeyKind {
    number,   ///< double; NaN only where `unset` names it (e.g. "auto")
    integer,  ///< int
    u64,      ///< std::uint64_t
    boolean,  ///< bool
    string,   ///< std::string
    choice,   ///< an enum (or bool) spelled as one of `options`
    int_list, ///< std::vector<int>
    species,  ///< the [[species]] tables (their keys: species_keys())
    pairs,    ///< friction.mu_ab: explicit unlike friction, a and b species numbers from 1
    alias,    ///< column.aspect_ratio: sets column.height_m = alpha * R_i in the TOML reader
};

/// Whether a key enters canonical() (two runs are the same exactly when these are equal).
enum class CacheKey {
    always,
    if_set,       ///< only when not NaN (column.pour_mu: unset keeps the old key of older caches)
    voronoi,      ///< only for grains.shape = voronoi (no effect on spheres)
    unless_first, ///< a choice only when not its first option (older caches had that one)
    never,        ///< does not change the results (checkpoint interval) or is not a Settings field
};

/// A closed or open interval; numbers outside are refused naming the key.
struct Bounds {
    double lo = 0, hi = 0;
    bool lo_open = false, hi_open = false;
    bool contains(double v) const {
        return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    }
};

template <class Owner>
struct Key {
    const char* name; ///< full key, e.g. "grains.diameter_m" (species keys: "mu")
    KeyKind kind;
    const char* unit; ///< "m", "s", "kg/m^3", "-" (dimensionless), "" (not a number)
    const char* doc;  ///< one line
    Bounds bounds{};  ///< number and integer kinds
    /// number: NaN is allowed and spelled so in TOML ("auto"), or only documented ("-", "rule")
    const char* unset = nullptr;
    bool unset_is_toml = false;              ///< `unset` is also accepted as a TOML string
    std::span<const char* const> options{};  ///< choice: names by enum value
    bool (*applies)(const Owner&) = nullptr; ///< checked only when true (null = always)
    CacheKey cache = CacheKey::always;
    const char* cache_name = nullptr; ///< name in canonical() when not `name`
    // accessors: the one matching `kind` is set
    double& (*num)(Owner&) = nullptr;
    int& (*integer)(Owner&) = nullptr;
    std::uint64_t& (*u64)(Owner&) = nullptr;
    bool& (*boolean)(Owner&) = nullptr;
    std::string& (*string)(Owner&) = nullptr;
    std::vector<int>& (*int_list)(Owner&) = nullptr;
    int (*get_choice)(const Owner&) = nullptr;
    void (*set_choice)(Owner&, int) = nullptr;
};

using SettingKey = Key<Settings>;
using SpeciesKey = Key<SpeciesSettings>;

/// Every key of a configuration, in the order of README.md and canonical().
std::span<const SettingKey> setting_keys();
/// The keys of one [[species]] table.
std::span<const SpeciesKey> species_keys();
/// The key named `name` (full name), or null.
const SettingKey* find_setting(const std::string& name);

/// Bounds of a friction coefficient (species mu, mu_base, friction.mu_ab, tube.mu, ...).
inline constexpr Bounds friction_bounds{0, 10};

/// "(0, 1]", "[0, 10]", ...
std::string to_string(const Bounds& b);
/// The value of a key of `s` as text (numbers %.17g, choices by name, lists as [a, b]);
/// "" for species, pairs and alias keys.
std::string value_text(const SettingKey& k, const Settings& s);
/// The default of a key as documented (a default-constructed Settings; NaN as `unset`).
std::string default_text(const SettingKey& k);

} // namespace pilelab::sim

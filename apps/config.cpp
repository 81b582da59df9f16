// SPDX-License-Identifier: MIT
#include "apps/config.h"

#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <span>
#include <sstream>
#include <unistd.h>

#include "sim/settings_table.h"

namespace pilelab::apps {
namespace {

const toml::table* subtable(const toml::table& t, const std::string& key,
                            const std::string& origin) {
    const toml::node* n = t.get(key);
    if (!n) return nullptr;
    if (!n->is_table())
        throw ConfigError(where(origin, *n) + ": [" + key + "] must be a table, got " +
                          type_name(*n));
    return n->as_table();
}

void flatten(const toml::table& t, const std::string& prefix,
             std::vector<std::pair<std::string, std::string>>& out) {
    for (const auto& [k, v] : t) {
        const std::string key = prefix + std::string(k.str());
        if (auto sub = v.as_table()) {
            flatten(*sub, key + ".", out);
        } else if (auto arr = v.as_array(); arr && !arr->empty() && arr->front().is_table()) {
            for (std::size_t i = 0; i < arr->size(); ++i)
                if (auto e = (*arr)[i].as_table())
                    flatten(*e, key + "[" + std::to_string(i + 1) + "].", out);
        } else {
            std::ostringstream s;
            if (auto str = v.as_string())
                s << str->get();
            else
                v.visit([&](const auto& x) { s << x; });
            out.emplace_back(key, s.str());
        }
    }
}

} // namespace

namespace {

/// Reads one key of the settings table from its section into `o`.
template <class Owner>
void read_key(TomlKeys& sec, const std::string& key, const sim::Key<Owner>& k, Owner& o) {
    using sim::KeyKind;
    constexpr std::int64_t big = std::numeric_limits<int>::max();
    switch (k.kind) {
    case KeyKind::number:
        k.num(o) = sec.number(key, k.num(o), k.unset && k.unset_is_toml ? k.unset : nullptr);
        break;
    case KeyKind::integer:
        k.integer(o) = static_cast<int>(sec.integer(key, k.integer(o), -big - 1, big));
        break;
    case KeyKind::u64:
        k.u64(o) = static_cast<std::uint64_t>(sec.integer(
            key, static_cast<std::int64_t>(k.u64(o)), 0, std::numeric_limits<std::int64_t>::max()));
        break;
    case KeyKind::boolean:
        k.boolean(o) = sec.boolean(key, k.boolean(o));
        break;
    case KeyKind::string:
        k.string(o) = sec.string(key, k.string(o));
        break;
    case KeyKind::choice:
        k.set_choice(o, sec.choice_index(key, k.get_choice(o), k.options));
        break;
    case KeyKind::int_list: {
        std::vector<std::int64_t> def(k.int_list(o).begin(), k.int_list(o).end());
        const auto v = sec.integers(key, def, static_cast<std::int64_t>(k.bounds.lo),
                                    static_cast<std::int64_t>(k.bounds.hi));
        k.int_list(o).assign(v.begin(), v.end());
        break;
    }
    case KeyKind::species:
    case KeyKind::pairs:
    case KeyKind::alias:
        break; // read by settings_from_toml itself
    }
}

void read_species(const toml::table& t, const std::string& origin, sim::Settings& s) {
    const toml::node* n = t.get("species");
    if (!n) return;
    auto arr = n->as_array();
    if (!arr || !arr->is_array_of_tables())
        throw ConfigError(where(origin, *n) + ": species must be given as [[species]] tables");
    if (arr->size() > sim::max_species)
        throw ConfigError(where(origin, *n) + ": species: at most " +
                          std::to_string(sim::max_species) + " [[species]] tables, got " +
                          std::to_string(arr->size()));
    s.grains.species.clear();
    for (std::size_t i = 0; i < arr->size(); ++i) {
        sim::SpeciesSettings sp;
        sp.name = "species" + std::to_string(i + 1);
        TomlKeys ss((*arr)[i].as_table(), "species[" + std::to_string(i + 1) + "].", origin);
        for (const auto& k : sim::species_keys()) read_key(ss, k.name, k, sp);
        ss.finish();
        s.grains.species.push_back(sp);
    }
}

/// friction.mu_ab (1-based species numbers); returns the keys read.
std::set<std::string> read_pairs(const toml::table* ft, TomlKeys& fs, const std::string& origin,
                                 sim::Settings& s) {
    std::set<std::string> pair_keys;
    if (!ft) return pair_keys;
    for (const auto& [k, v] : *ft) {
        const std::string key(k.str());
        if (key.rfind("mu_", 0) != 0) continue;
        const std::string digits = key.substr(3);
        if (digits.size() != 2 || !std::isdigit(static_cast<unsigned char>(digits[0])) ||
            !std::isdigit(static_cast<unsigned char>(digits[1])))
            throw ConfigError(where(origin, v) + ": friction." + key +
                              ": expected mu_ab with two species numbers, e.g. mu_12");
        sim::FrictionPair p;
        p.a = digits[0] - '1';
        p.b = digits[1] - '1';
        p.mu = fs.number(key, p.mu);
        pair_keys.insert(key);
        s.grains.friction_pairs.push_back(p);
    }
    return pair_keys;
}

} // namespace

sim::Settings settings_from_toml(const toml::table& t, const std::string& origin) {
    using namespace sim;
    Settings s;
    // one TomlKeys per [section] of the table, in the order the table first names them
    std::deque<std::pair<std::string, TomlKeys>> sections; // stable references
    sections.emplace_back("", TomlKeys(&t, "", origin));
    auto section_of = [&](const std::string& name) -> TomlKeys& {
        for (auto& [n, sec] : sections)
            if (n == name) return sec;
        sections.emplace_back(name, TomlKeys(subtable(t, name, origin), name + ".", origin));
        return sections.back().second;
    };
    std::set<std::string> pair_keys;
    for (const SettingKey& k : setting_keys()) {
        const std::string full = k.name;
        const auto dot = full.find('.');
        const std::string sec_name = dot == std::string::npos ? "" : full.substr(0, dot);
        const std::string key = dot == std::string::npos ? full : full.substr(dot + 1);
        if (k.kind == KeyKind::species) {
            read_species(t, origin, s);
            continue;
        }
        TomlKeys& sec = section_of(sec_name);
        if (k.kind == KeyKind::pairs) {
            pair_keys = read_pairs(subtable(t, sec_name, origin), sec, origin, s);
        } else if (k.kind == KeyKind::alias) { // column.aspect_ratio
            const double alpha = sec.number(key, sim::unset);
            if (!std::isnan(alpha)) {
                if (sec.has("height_m"))
                    throw ConfigError(origin +
                                      ": column: give either height_m or aspect_ratio, not both");
                if (!k.bounds.contains(alpha))
                    throw ConfigError(origin + ": column.aspect_ratio: must be in " +
                                      to_string(k.bounds) + ", got " + sec.text(key));
                s.column.height_m = alpha * s.column.radius_m;
            }
        } else {
            read_key(sec, key, k, s);
        }
        // [poly] Voronoi grains always stand on the flat base plane (physics.md 2.4)
        if (full == "base.kind") {
            if (s.grains.shape == GrainShape::voronoi && sec.has("kind") &&
                s.base.kind != BaseKind::flat)
                throw ConfigError(origin + ": base.kind: Voronoi grains (grains.shape = "
                                           "\"voronoi\") run on the flat base plane; use \"flat\" "
                                           "or leave it out");
            if (s.grains.shape == GrainShape::voronoi) s.base.kind = BaseKind::flat; // as it runs
        }
    }
    if (subtable(t, "voronoi", origin) && s.grains.shape != GrainShape::voronoi)
        throw ConfigError(origin + ": [voronoi] applies to grains.shape = \"voronoi\" only");
    std::set<std::string> names;
    for (std::size_t i = 1; i < sections.size(); ++i) {
        sections[i].second.finish(sections[i].first == "friction" ? pair_keys
                                                                  : std::set<std::string>{});
        names.insert(sections[i].first);
    }
    names.insert("species");
    sections[0].second.finish(names);
    try {
        s.validate();
    } catch (const SettingsError& e) {
        throw ConfigError(origin + ": " + e.what());
    }
    return s;
}

void apply_override(toml::table& t, const std::string& assignment) {
    const auto eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0)
        throw ConfigError("--set " + assignment +
                          ": expected key=value, e.g. contact.restitution=0.5");
    const std::string key = assignment.substr(0, eq);
    const std::string val = assignment.substr(eq + 1);
    toml::table parsed;
    try {
        parsed = toml::parse("v = " + val);
    } catch (const toml::parse_error&) {
        parsed = toml::table{{"v", val}}; // a bare word is a string
    }
    toml::table* cur = &t;
    std::size_t pos = 0;
    while (true) {
        const std::size_t dot = key.find('.', pos);
        std::string part =
            key.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos);
        if (part.empty()) throw ConfigError("--set " + assignment + ": empty key component");
        if (dot == std::string::npos) {
            cur->insert_or_assign(part, *parsed.get("v"));
            return;
        }
        const auto br = part.find('[');
        if (br != std::string::npos) { // species[2]
            const std::string name = part.substr(0, br);
            const std::string num = part.substr(br + 1);
            // digits and ']' only, and no more than the species table can hold: checked before
            // anything is allocated
            if (num.size() < 2 || num.back() != ']' ||
                num.find_first_not_of("0123456789") != num.size() - 1 || num.size() > 4)
                throw ConfigError("--set " + assignment + ": expected " + name +
                                  "[N] with N a number from 1 to " +
                                  std::to_string(sim::max_species));
            const int idx = std::stoi(num.substr(0, num.size() - 1));
            if (idx < 1)
                throw ConfigError("--set " + assignment + ": array entries are numbered from 1");
            if (idx > static_cast<int>(sim::max_species))
                throw ConfigError("--set " + assignment + ": " + name + "[" + std::to_string(idx) +
                                  "]: at most " + std::to_string(sim::max_species) +
                                  " species are supported");
            toml::array* arr = cur->get_as<toml::array>(name);
            if (!arr && cur->contains(name))
                throw ConfigError("--set " + assignment + ": " + name + " is not a table array");
            const std::size_t have = arr ? arr->size() : 0;
            if (static_cast<std::size_t>(idx) > std::max<std::size_t>(have, 1))
                throw ConfigError("--set " + assignment + ": " + name + "[" + std::to_string(idx) +
                                  "] does not exist: the configuration has " +
                                  std::to_string(have) + " [[" + name +
                                  "]] tables (add the table to the configuration)");
            if (!arr) {
                cur->insert_or_assign(name, toml::array{toml::table{}});
                arr = cur->get_as<toml::array>(name);
            }
            cur = (*arr)[static_cast<std::size_t>(idx - 1)].as_table();
            if (!cur)
                throw ConfigError("--set " + assignment + ": " + name + " is not a table array");
        } else {
            toml::table* next = cur->get_as<toml::table>(part);
            if (!next) {
                if (cur->contains(part))
                    throw ConfigError("--set " + assignment + ": " + part + " is not a section");
                cur->insert_or_assign(part, toml::table{});
                next = cur->get_as<toml::table>(part);
            }
            cur = next;
        }
        pos = dot + 1;
    }
}

Config load_config_text(const std::string& text, const std::string& origin,
                        const std::vector<std::string>& overrides) {
    toml::table t = parse_toml(text, origin);
    for (const auto& o : overrides) apply_override(t, o);
    Config c;
    c.settings = settings_from_toml(t, origin);
    std::ostringstream s;
    s << t;
    c.echo.config_toml = s.str();
    c.echo.text_as_written = text;
    c.echo.overrides = overrides;
    flatten(t, "", c.echo.flat);
    return c;
}

std::string read_input_file(const std::string& path, const std::string& what) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const auto st = fs::status(path, ec);
    if (!fs::exists(st)) throw ConfigError(path + ": no such " + what);
    if (fs::is_directory(st)) throw ConfigError(path + ": is a folder, not a " + what);
    if (!fs::is_regular_file(st)) throw ConfigError(path + ": not a regular file (" + what + ")");
    std::ifstream in(path);
    if (!in) throw ConfigError(path + ": cannot read the " + what);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    if (text.find_first_not_of(" \t\r\n") == std::string::npos)
        throw ConfigError(path + ": the " + what + " is empty");
    return text;
}

void check_output_file(const std::string& out) {
    namespace fs = std::filesystem;
    if (out.empty()) throw ConfigError("-o: the output file name is empty");
    for (const std::string& p : {out, data::part_path(out), data::checkpoint_path(out)})
        if (fs::is_directory(p))
            throw ConfigError(p + ": is a folder; the run file needs a file name (e.g. -o " +
                              (fs::path(out) / "run.h5").string() + ")");
    fs::path dir = fs::path(out).parent_path();
    if (dir.empty()) dir = ".";
    std::error_code ec;
    if (!fs::exists(dir, ec))
        throw ConfigError(out + ": the output folder " + dir.string() + " does not exist");
    if (!fs::is_directory(dir, ec))
        throw ConfigError(out + ": " + dir.string() + " is not a folder");
    // the one honest test of "writable": create a file there (as root, access() says yes to /proc)
    const fs::path probe = dir / (".pilelab-probe-" + std::to_string(::getpid()));
    {
        std::ofstream o(probe);
        if (!o || !(o << "x") || !o.flush()) {
            fs::remove(probe, ec);
            throw ConfigError(out + ": cannot write in the output folder " + dir.string());
        }
    }
    fs::remove(probe, ec);
}

namespace {

/// MemAvailable of /proc/meminfo (B); 0 if unknown.
double available_memory() {
    std::ifstream in("/proc/meminfo");
    std::string key;
    double kb = 0;
    std::string unit;
    while (in >> key >> kb >> unit)
        if (key == "MemAvailable:") return kb * 1024.0;
    return 0;
}

std::string count(double v) {
    char b[32];
    if (v < 1e6)
        std::snprintf(b, sizeof b, "%.0f", v);
    else
        std::snprintf(b, sizeof b, "%.3g", v);
    return b;
}

} // namespace

std::string describe_work(const sim::WorkEstimate& e) {
    if (!e.known) return "work estimate: from the packing file";
    char mem[32];
    std::snprintf(mem, sizeof mem, "%.3g GB", e.bytes / 1e9);
    return "work estimate: ~" + count(e.grains) + " grains (+" + count(e.fixed) + " fixed), ~" +
           mem + " of memory, up to " + count(e.steps) + " collapse steps";
}

sim::WorkEstimate check_work(const sim::Settings& s, const std::string& origin, bool force) {
    sim::WorkEstimate e;
    try {
        e = sim::estimate_work(s);
    } catch (const sim::SettingsError& x) {
        throw ConfigError(origin + ": " + x.what());
    }
    if (force || !e.known) return e;
    const double mem = available_memory();
    std::string why;
    if (!(e.grains + e.fixed <= max_grains))
        why = "more than " + count(max_grains) + " grains";
    else if (!(e.steps <= max_steps))
        why = "more than " + count(max_steps) + " steps (time.t_end_s / time.dt_s)";
    else if (mem > 0 && !(e.bytes <= mem))
        why = "more memory than is free (" + count(mem / 1e9) + " GB)";
    if (!why.empty())
        throw ConfigError(origin + ": refusing a run of " + why + ": " + describe_work(e) +
                          " (column.radius_m, column.height_m, grains.diameter_m; --force runs "
                          "it anyway)");
    return e;
}

Config load_config_file(const std::string& path, const std::vector<std::string>& overrides) {
    return load_config_text(read_input_file(path, "configuration file"), path, overrides);
}

std::string key_reference() {
    std::ostringstream o;
    o << "\n# ---- every key (default, unit, meaning); README.md, \"Configuration\" ----\n";
    auto line = [&](const std::string& key, const std::string& def, const std::string& unit,
                    const std::string& doc) {
        o << "# " << key << " = " << def << (unit.empty() ? "" : "  (" + unit + ")") << "  " << doc
          << "\n";
    };
    for (const auto& k : sim::setting_keys()) {
        if (k.kind == sim::KeyKind::species) {
            for (const auto& sk : sim::species_keys()) {
                static const sim::SpeciesSettings d;
                std::string def;
                if (sk.kind == sim::KeyKind::number) {
                    std::ostringstream v;
                    v << sk.num(const_cast<sim::SpeciesSettings&>(d));
                    def = v.str();
                } else {
                    def = "\"" + sk.string(const_cast<sim::SpeciesSettings&>(d)) + "\"";
                }
                line(std::string("[[species]] ") + sk.name, def, sk.unit, sk.doc);
            }
            continue;
        }
        std::string doc = k.doc;
        if (k.kind == sim::KeyKind::number || k.kind == sim::KeyKind::alias)
            doc += "; in " + sim::to_string(k.bounds);
        line(k.name, sim::default_text(k), k.unit, doc);
    }
    return o.str();
}

const char* const demo_config =
    R"(# pilelab demo: a column of about 3,000 spheres, a 1:1 bi-frictional mixture (the paper's
# Grain#1 glass and Grain#2 sand by number), alpha = H_i / R_i = 2, released at once on a rough
# base (a fixed layer of grains). pilelab render demo.h5 draws them red and yellow, quarter cut.
seed = 1

[grains]
shape = "sphere"
diameter_m = 0.002        # mean diameter d
polydispersity = 0.1      # d uniform in [0.9 d, 1.1 d]

[[species]]
name = "glass"            # Grain#1
number_fraction = 0.5
density_kg_m3 = 2678.0
mu = 0.3                  # grain-grain friction mu_11
mu_base = 0.4             # grain-base friction

[[species]]
name = "sand"             # Grain#2
number_fraction = 0.5
density_kg_m3 = 2664.0
mu = 0.6                  # mu_22; mu_12 by the harmonic-mean rule = 0.4
mu_base = 0.4

[contact]
kn_N_m = "auto"           # 2000 rho g H_i d: largest overlap below 1 % of d
restitution = 0.1

[column]
radius_m = 0.015          # R_i
aspect_ratio = 2.0        # H_i = 2 R_i
packing = "pour"

[base]
kind = "rough"

[time]
t_end_s = 1.0             # at most; the run stops once the flow has halted

[output]
snapshot_interval_s = 0.01
)";

// [poly]
const char* const demo_voronoi_config =
    R"(# pilelab demo (Voronoi): a column of about 140 sphero-polyhedral grains cut from a Voronoi
# tessellation (5 cells per cm, the paper's grain size), a 1:1 bi-frictional mixture,
# alpha = H_i / R_i = 2, released at once on the flat base (Man et al.'s set-up, smaller).
seed = 1

[grains]
shape = "voronoi"
diameter_m = 0.002          # cell size d: 1 / (5 cells per cm)
sphero_radius_over_d = 0.05 # rounding radius R_s = 0.1 mm

[[species]]
name = "glass"
number_fraction = 0.5
density_kg_m3 = 2678.0
mu = 0.3                    # mu_11
mu_base = 0.4               # mu_w

[[species]]
name = "sand"
number_fraction = 0.5
density_kg_m3 = 2664.0
mu = 0.6                    # mu_22 (mu_12 = harmonic mean = 0.4)
mu_base = 0.4

[contact]
kn_N_m = "auto"             # per feature spring: 625 rho g H_i d
restitution = 0.1

[column]
radius_m = 0.006            # R_i
aspect_ratio = 2.0          # H_i = 2 R_i
packing = "voronoi"
solid_fraction = 0.8        # dense: 20 % of the cells removed

[time]
t_end_s = 1.0               # at most; the run stops once the flow has halted

[output]
snapshot_interval_s = 0.01
)";

} // namespace pilelab::apps

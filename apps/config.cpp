// SPDX-License-Identifier: MIT
#include "apps/config.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace pilelab::apps {
namespace {

std::string where(const std::string& origin, const toml::node& n) {
    const auto& s = n.source();
    return s.begin.line ? origin + ":" + std::to_string(s.begin.line) : origin;
}

/// Reads the keys of one table, remembering which were used, so leftovers are reported.
class Section {
public:
    Section(const toml::table* t, std::string prefix, std::string origin)
        : t_(t), prefix_(std::move(prefix)), origin_(std::move(origin)) {}

    const toml::node* get(const std::string& key) {
        used_.insert(key);
        return t_ ? t_->get(key) : nullptr;
    }
    [[noreturn]] void fail(const toml::node& n, const std::string& key, const std::string& what) {
        throw ConfigError(where(origin_, n) + ": " + prefix_ + key + ": " + what);
    }
    void number(const std::string& key, double& out, bool allow_auto = false) {
        const toml::node* n = get(key);
        if (!n) return;
        if (auto v = n->as_floating_point()) {
            out = v->get();
        } else if (auto i = n->as_integer()) {
            out = static_cast<double>(i->get());
        } else if (auto s = n->as_string(); s && allow_auto && s->get() == "auto") {
            out = sim::unset;
        } else {
            fail(*n, key,
                 std::string("expected a number") + (allow_auto ? " or \"auto\"" : "") + ", got " +
                     type_name(*n));
        }
        if (!std::isnan(out) && !std::isfinite(out)) fail(*n, key, "must be finite");
    }
    void integer(const std::string& key, int& out) {
        const toml::node* n = get(key);
        if (!n) return;
        auto i = n->as_integer();
        if (!i) fail(*n, key, "expected an integer, got " + type_name(*n));
        out = static_cast<int>(i->get());
    }
    void u64(const std::string& key, std::uint64_t& out) {
        const toml::node* n = get(key);
        if (!n) return;
        auto i = n->as_integer();
        if (!i || i->get() < 0) fail(*n, key, "expected a non-negative integer");
        out = static_cast<std::uint64_t>(i->get());
    }
    void boolean(const std::string& key, bool& out) {
        const toml::node* n = get(key);
        if (!n) return;
        auto b = n->as_boolean();
        if (!b) fail(*n, key, "expected true or false, got " + type_name(*n));
        out = b->get();
    }
    void string(const std::string& key, std::string& out) {
        const toml::node* n = get(key);
        if (!n) return;
        auto s = n->as_string();
        if (!s) fail(*n, key, "expected a string, got " + type_name(*n));
        out = s->get();
    }
    template <class E>
    void choice(const std::string& key, E& out,
                std::initializer_list<std::pair<const char*, E>> options) {
        const toml::node* n = get(key);
        if (!n) return;
        auto s = n->as_string();
        std::string list;
        for (const auto& o : options) list += std::string(list.empty() ? "" : ", ") + o.first;
        if (!s) fail(*n, key, "expected one of " + list + ", got " + type_name(*n));
        for (const auto& o : options)
            if (s->get() == o.first) {
                out = o.second;
                return;
            }
        fail(*n, key, "expected one of " + list + ", got \"" + s->get() + "\"");
    }
    void int_list(const std::string& key, std::vector<int>& out) {
        const toml::node* n = get(key);
        if (!n) return;
        auto a = n->as_array();
        if (!a) fail(*n, key, "expected an array of integers");
        out.clear();
        for (const auto& e : *a) {
            auto i = e.as_integer();
            if (!i) fail(*n, key, "expected an array of integers");
            out.push_back(static_cast<int>(i->get()));
        }
    }
    /// Every key not read is an error (a typo would otherwise be ignored silently).
    void finish(const std::set<std::string>& extra = {}) {
        if (!t_) return;
        for (const auto& [k, v] : *t_) {
            const std::string key(k.str());
            if (used_.count(key) || extra.count(key)) continue;
            std::string known;
            for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
            throw ConfigError(where(origin_, v) + ": unknown key " + prefix_ + key +
                              (known.empty() ? "" : " (known here: " + known + ")"));
        }
    }
    bool has(const std::string& key) const { return t_ && t_->contains(key); }

private:
    const toml::table* t_;
    std::string prefix_, origin_;
    std::set<std::string> used_;
};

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

sim::Settings settings_from_toml(const toml::table& t, const std::string& origin) {
    using namespace sim;
    Settings s;
    Section top(&t, "", origin);
    top.u64("seed", s.seed);

    // grains
    Section g(subtable(t, "grains", origin), "grains.", origin);
    g.choice("shape", s.grains.shape,
             {{"sphere", GrainShape::sphere}, {"voronoi", GrainShape::voronoi}});
    g.number("diameter_m", s.grains.diameter_m);
    g.number("polydispersity", s.grains.polydispersity);
    g.number("sphero_radius_over_d", s.grains.sphero_radius_over_d);
    g.finish();

    // species
    if (const toml::node* n = t.get("species")) {
        auto arr = n->as_array();
        if (!arr || !arr->is_array_of_tables())
            throw ConfigError(where(origin, *n) + ": species must be given as [[species]] tables");
        s.grains.species.clear();
        for (std::size_t i = 0; i < arr->size(); ++i) {
            SpeciesSettings sp;
            sp.name = "species" + std::to_string(i + 1);
            Section ss((*arr)[i].as_table(), "species[" + std::to_string(i + 1) + "].", origin);
            ss.string("name", sp.name);
            ss.number("number_fraction", sp.number_fraction);
            ss.number("density_kg_m3", sp.density_kg_m3);
            ss.number("mu", sp.mu);
            ss.number("mu_base", sp.mu_base);
            ss.finish();
            s.grains.species.push_back(sp);
        }
    }
    // friction: rule and explicit mu_ab (1-based species numbers)
    if (const toml::table* ft = subtable(t, "friction", origin)) {
        Section fs(ft, "friction.", origin);
        fs.choice("rule", s.grains.friction_rule,
                  {{"harmonic", FrictionRule::harmonic},
                   {"arithmetic", FrictionRule::arithmetic},
                   {"min", FrictionRule::min},
                   {"max", FrictionRule::max}});
        std::set<std::string> pair_keys;
        for (const auto& [k, v] : *ft) {
            const std::string key(k.str());
            if (key.rfind("mu_", 0) != 0) continue;
            const std::string digits = key.substr(3);
            if (digits.size() != 2 || !std::isdigit(static_cast<unsigned char>(digits[0])) ||
                !std::isdigit(static_cast<unsigned char>(digits[1])))
                throw ConfigError(where(origin, v) + ": friction." + key +
                                  ": expected mu_ab with two species numbers, e.g. mu_12");
            FrictionPair p;
            p.a = digits[0] - '1';
            p.b = digits[1] - '1';
            fs.number(key, p.mu);
            pair_keys.insert(key);
            s.grains.friction_pairs.push_back(p);
        }
        fs.finish(pair_keys);
    }

    // contact
    Section c(subtable(t, "contact", origin), "contact.", origin);
    c.number("kn_N_m", s.contact.kn_N_m, true);
    c.number("kt_over_kn", s.contact.kt_over_kn, true);
    c.number("restitution", s.contact.restitution);
    c.choice("damping", s.contact.damping,
             {{"restitution", DampingModel::restitution}, {"gamma", DampingModel::gamma}});
    c.number("gamma_n_per_s", s.contact.gamma_n_per_s);
    c.number("gamma_t_per_s", s.contact.gamma_t_per_s);
    c.number("wall_gamma_n_per_s", s.contact.wall_gamma_n_per_s);
    c.number("wall_gamma_t_per_s", s.contact.wall_gamma_t_per_s);
    std::string lever;
    c.string("lever_arm", lever);
    if (!lever.empty()) {
        if (lever != "contact_point" && lever != "radius")
            throw ConfigError(origin +
                              ": contact.lever_arm: expected \"contact_point\" or "
                              "\"radius\", got \"" +
                              lever + "\"");
        s.contact.lever_arm_full_radius = lever == "radius";
    }
    c.choice("rolling", s.contact.rolling,
             {{"none", RollingModel::none}, {"epsd", RollingModel::epsd}});
    c.number("mu_roll", s.contact.mu_roll);
    c.finish();

    // column
    Section col(subtable(t, "column", origin), "column.", origin);
    col.number("radius_m", s.column.radius_m);
    col.number("height_m", s.column.height_m);
    double alpha = sim::unset;
    col.number("aspect_ratio", alpha);
    if (!std::isnan(alpha)) {
        if (col.has("height_m"))
            throw ConfigError(origin + ": column: give either height_m or aspect_ratio, not both");
        if (!(alpha > 0)) throw ConfigError(origin + ": column.aspect_ratio: must be positive");
        s.column.height_m = alpha * s.column.radius_m;
    }
    col.choice("packing", s.column.packing,
               {{"pour", PackingSource::pour},
                {"file", PackingSource::file},
                {"voronoi", PackingSource::voronoi}});
    col.string("file", s.column.file);
    col.string("file_units", s.column.file_units);
    col.int_list("file_fixed_types", s.column.file_fixed_types);
    col.number("solid_fraction", s.column.solid_fraction);
    col.number("settle_speed_m_s", s.column.settle_speed_m_s);
    col.number("pour_mu", s.column.pour_mu);
    col.finish();

    Section b(subtable(t, "base", origin), "base.", origin);
    b.choice("kind", s.base.kind, {{"rough", BaseKind::rough}, {"flat", BaseKind::flat}});
    // [poly] Voronoi grains always stand on the flat base plane (physics.md 2.4)
    if (s.grains.shape == GrainShape::voronoi && b.has("kind") && s.base.kind != BaseKind::flat)
        throw ConfigError(origin + ": base.kind: Voronoi grains (grains.shape = \"voronoi\") "
                                   "run on the flat base plane; use \"flat\" or leave it out");
    if (s.grains.shape == GrainShape::voronoi) s.base.kind = BaseKind::flat; // as it runs
    b.number("coverage", s.base.coverage);
    b.number("half_width_m", s.base.half_width_m, true);
    b.finish();

    Section tu(subtable(t, "tube", origin), "tube.", origin);
    tu.number("lift_speed_m_s", s.tube.lift_speed_m_s);
    tu.number("mu", s.tube.mu);
    tu.finish();

    Section ti(subtable(t, "time", origin), "time.", origin);
    ti.number("dt_s", s.time.dt_s, true);
    ti.number("t_end_s", s.time.t_end_s);
    ti.boolean("stop_when_halted", s.time.stop_when_halted);
    ti.number("halt_ke_fraction", s.time.halt_ke_fraction);
    ti.number("halt_extra_s", s.time.halt_extra_s);
    ti.number("dt_multiplicity", s.time.dt_multiplicity, true); // [poly]
    ti.finish();

    Section o(subtable(t, "output", origin), "output.", origin);
    o.number("observe_interval_s", s.output.observe_interval_s);
    o.number("snapshot_interval_s", s.output.snapshot_interval_s);
    o.number("checkpoint_interval_wall_s", s.output.checkpoint_interval_wall_s);
    o.finish();

    Section nb(subtable(t, "neighbor", origin), "neighbor.", origin);
    nb.number("skin_over_d", s.neighbor.skin_over_d);
    nb.integer("sort_every", s.neighbor.sort_every);
    nb.number("feature_skin_over_d", s.neighbor.feature_skin_over_d); // [poly]
    nb.number("refresh_fraction", s.neighbor.refresh_fraction);
    nb.finish();

    // [poly] the Voronoi column builder (sim/poly/README.md)
    Section vo(subtable(t, "voronoi", origin), "voronoi.", origin);
    vo.number("jitter_q", s.voronoi.jitter_q);
    vo.choice("removal", s.voronoi.removal,
              {{"target_volume", VoronoiRemoval::target_volume},
               {"bernoulli", VoronoiRemoval::bernoulli}});
    vo.choice("carve", s.voronoi.carve,
              {{"auto", VoronoiCarve::automatic},
               {"centroid", VoronoiCarve::centroid},
               {"inside", VoronoiCarve::inside}});
    vo.choice("mass_model", s.voronoi.mass_model,
              {{"exact", VoronoiMass::exact}, {"cell", VoronoiMass::cell}});
    vo.finish();
    if (subtable(t, "voronoi", origin) && s.grains.shape != GrainShape::voronoi)
        throw ConfigError(origin + ": [voronoi] applies to grains.shape = \"voronoi\" only");

    top.finish({"grains", "species", "friction", "contact", "column", "base", "tube", "time",
                "output", "neighbor", "voronoi"});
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
            const int idx = std::atoi(part.c_str() + br + 1);
            toml::array* arr = cur->get_as<toml::array>(name);
            if (!arr) {
                cur->insert_or_assign(name, toml::array{});
                arr = cur->get_as<toml::array>(name);
            }
            if (idx < 1)
                throw ConfigError("--set " + assignment + ": array entries are numbered from 1");
            while (arr->size() < static_cast<std::size_t>(idx)) arr->push_back(toml::table{});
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
    toml::table t;
    try {
        t = toml::parse(text, origin);
    } catch (const toml::parse_error& e) {
        throw ConfigError(origin + ":" + std::to_string(e.source().begin.line) + ": " +
                          std::string(e.description()));
    }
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

Config load_config_file(const std::string& path, const std::vector<std::string>& overrides) {
    std::ifstream in(path);
    if (!in) throw ConfigError(path + ": cannot read the configuration file");
    std::stringstream ss;
    ss << in.rdbuf();
    return load_config_text(ss.str(), path, overrides);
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
kn_N_m = "auto"             # per feature spring: 2500 rho g H_i d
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

std::string type_name(const toml::node& n) {
    switch (n.type()) {
    case toml::node_type::string:
        return "a string";
    case toml::node_type::integer:
        return "an integer";
    case toml::node_type::floating_point:
        return "a number";
    case toml::node_type::boolean:
        return "a boolean";
    case toml::node_type::array:
        return "an array";
    case toml::node_type::table:
        return "a table";
    default:
        return "a date/time";
    }
}

} // namespace pilelab::apps

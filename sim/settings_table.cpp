// SPDX-License-Identifier: MIT
#include "sim/settings_table.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>

namespace pilelab::sim {
namespace {

// accessors: a field of a section of Settings (or of Settings itself), by member pointers
template <auto Sec, auto Field>
auto& at(Settings& s) {
    return (s.*Sec).*Field;
}
template <auto Field>
auto& top(Settings& s) {
    return s.*Field;
}
template <auto Field>
auto& sp(SpeciesSettings& s) {
    return s.*Field;
}
template <auto Sec, auto Field>
int get_enum(const Settings& s) {
    return static_cast<int>((s.*Sec).*Field);
}
template <auto Sec, auto Field>
void set_enum(Settings& s, int v) {
    using E = std::remove_cvref_t<decltype((s.*Sec).*Field)>;
    (s.*Sec).*Field = static_cast<E>(v);
}
int get_lever(const Settings& s) {
    return s.contact.lever_arm_full_radius ? 1 : 0;
}
void set_lever(Settings& s, int v) {
    s.contact.lever_arm_full_radius = v != 0;
}

bool voronoi(const Settings& s) {
    return s.grains.shape == GrainShape::voronoi;
}
bool voronoi_column(const Settings& s) {
    return s.grains.shape == GrainShape::voronoi || s.column.packing == PackingSource::voronoi;
}
bool not_file(const Settings& s) {
    return s.column.packing != PackingSource::file;
}
bool gamma(const Settings& s) {
    return s.contact.damping == DampingModel::gamma;
}
bool epsd(const Settings& s) {
    return s.contact.rolling == RollingModel::epsd;
}

constexpr double inf = std::numeric_limits<double>::infinity();
constexpr Bounds positive(double hi) {
    return {0, hi, true, false};
}
constexpr Bounds non_negative(double hi) {
    return {0, hi, false, false};
}

// choice names, by enum value
constexpr const char* shape_names[] = {"sphere", "voronoi"};
constexpr const char* rule_names[] = {"harmonic", "arithmetic", "min", "max"};
constexpr const char* damping_names[] = {"restitution", "gamma"};
constexpr const char* lever_names[] = {"contact_point", "radius"};
constexpr const char* rolling_names[] = {"none", "epsd"};
constexpr const char* packing_names[] = {"pour", "file", "voronoi"};
constexpr const char* base_names[] = {"flat", "rough"};
constexpr const char* dt_rule_names[] = {"fixed", "adaptive"};
constexpr const char* removal_names[] = {"target_volume", "bernoulli"};
constexpr const char* carve_names[] = {"auto", "centroid", "inside"};
constexpr const char* mass_names[] = {"exact", "cell"};

using S = Settings;
using K = KeyKind;

// Upper bounds are physical limits far beyond any column this toolkit can run (the work
// estimate before a run refuses large ones); they keep NaN, inf and 1e308 out of the engine.
const SettingKey table[] = {
    {.name = "seed",
     .kind = K::u64,
     .unit = "",
     .doc = "seeds every random choice (packing, species); same seed, same run",
     .u64 = &top<&S::seed>},
    {.name = "grains.shape",
     .kind = K::choice,
     .unit = "",
     .doc = "`sphere` or `voronoi` (sphero-polyhedra)",
     .options = shape_names,
     .get_choice = &get_enum<&S::grains, &GrainSettings::shape>,
     .set_choice = &set_enum<&S::grains, &GrainSettings::shape>},
    {.name = "grains.diameter_m",
     .kind = K::number,
     .unit = "m",
     .doc = "mean sphere diameter d; Voronoi: cell size (1 / cells per m)",
     .bounds = positive(1.0),
     .num = &at<&S::grains, &GrainSettings::diameter_m>},
    {.name = "grains.polydispersity",
     .kind = K::number,
     .unit = "-",
     .doc = "spheres: d uniform in [d(1-p), d(1+p)]",
     .bounds = {0, 1, false, true},
     .num = &at<&S::grains, &GrainSettings::polydispersity>},
    {.name = "grains.sphero_radius_over_d",
     .kind = K::number,
     .unit = "-",
     .doc = "Voronoi: rounding radius R_s / d (Voronoi cells are too thin to erode further)",
     .bounds = {0, 0.12, true, false},
     .applies = &voronoi,
     .num = &at<&S::grains, &GrainSettings::sphero_radius_over_d>},
    {.name = "species",
     .kind = K::species,
     .unit = "",
     .doc = "one [[species]] table per species (keys: species_keys())"},
    {.name = "friction.rule",
     .kind = K::choice,
     .unit = "",
     .doc = "mu_ij of unlike species: harmonic (physics.md), arithmetic, min, max",
     .options = rule_names,
     .get_choice = &get_enum<&S::grains, &GrainSettings::friction_rule>,
     .set_choice = &set_enum<&S::grains, &GrainSettings::friction_rule>},
    {.name = "friction.mu_12",
     .kind = K::pairs,
     .unit = "-",
     .doc = "explicit mu_ij (species numbered from 1)",
     .bounds = friction_bounds,
     .unset = "rule"},
    {.name = "contact.kn_N_m",
     .kind = K::number,
     .unit = "N/m",
     .doc = "normal stiffness; auto = 2000 rho g H_i d for spheres (largest overlap below 1 % of "
            "d), 625 rho g H_i d per feature spring for Voronoi grains (sim/README.md, Stiffness)",
     .bounds = positive(1e15),
     .unset = "auto",
     .unset_is_toml = true,
     .num = &at<&S::contact, &ContactSettings::kn_N_m>},
    {.name = "contact.kt_over_kn",
     .kind = K::number,
     .unit = "-",
     .doc = "K_t / K_n; auto = 2/7 for spheres, 0.5 for polyhedra",
     .bounds = positive(2),
     .unset = "auto",
     .unset_is_toml = true,
     .num = &at<&S::contact, &ContactSettings::kt_over_kn>},
    {.name = "contact.restitution",
     .kind = K::number,
     .unit = "-",
     .doc = "normal restitution e in (0, 1]",
     .bounds = positive(1),
     .num = &at<&S::contact, &ContactSettings::restitution>},
    {.name = "contact.damping",
     .kind = K::choice,
     .unit = "",
     .doc = "`restitution` (physics.md) or `gamma` (LAMMPS gran/hooke/history form)",
     .options = damping_names,
     .get_choice = &get_enum<&S::contact, &ContactSettings::damping>,
     .set_choice = &set_enum<&S::contact, &ContactSettings::damping>},
    {.name = "contact.gamma_n_per_s",
     .kind = K::number,
     .unit = "1/s",
     .doc = "damping = gamma: F = -m_eff gamma v, grain-grain normal",
     .bounds = non_negative(1e12),
     .unset = "-",
     .applies = &gamma,
     .num = &at<&S::contact, &ContactSettings::gamma_n_per_s>},
    {.name = "contact.gamma_t_per_s",
     .kind = K::number,
     .unit = "1/s",
     .doc = "damping = gamma: grain-grain tangential",
     .bounds = non_negative(1e12),
     .unset = "-",
     .applies = &gamma,
     .num = &at<&S::contact, &ContactSettings::gamma_t_per_s>},
    {.name = "contact.wall_gamma_n_per_s",
     .kind = K::number,
     .unit = "1/s",
     .doc = "damping = gamma: grain-wall normal",
     .bounds = non_negative(1e12),
     .unset = "-",
     .applies = &gamma,
     .num = &at<&S::contact, &ContactSettings::wall_gamma_n_per_s>},
    {.name = "contact.wall_gamma_t_per_s",
     .kind = K::number,
     .unit = "1/s",
     .doc = "damping = gamma: grain-wall tangential",
     .bounds = non_negative(1e12),
     .unset = "-",
     .applies = &gamma,
     .num = &at<&S::contact, &ContactSettings::wall_gamma_t_per_s>},
    {.name = "contact.lever_arm",
     .kind = K::choice,
     .unit = "",
     .doc = "sphere lever arms to the contact point (r - delta/2) or `radius` (LAMMPS)",
     .options = lever_names,
     .cache_name = "contact.lever_arm_full_radius",
     .get_choice = &get_lever,
     .set_choice = &set_lever},
    {.name = "contact.rolling",
     .kind = K::choice,
     .unit = "",
     .doc = "`epsd`: elastic-plastic rolling resistance for spheres (Ai et al. 2011)",
     .options = rolling_names,
     .get_choice = &get_enum<&S::contact, &ContactSettings::rolling>,
     .set_choice = &set_enum<&S::contact, &ContactSettings::rolling>},
    {.name = "contact.mu_roll",
     .kind = K::number,
     .unit = "-",
     .doc = "rolling = epsd: torque limit mu_r R* F_n",
     .bounds = friction_bounds,
     .applies = &epsd,
     .num = &at<&S::contact, &ContactSettings::mu_roll>},
    {.name = "column.radius_m",
     .kind = K::number,
     .unit = "m",
     .doc = "tube radius R_i",
     .bounds = positive(100),
     .num = &at<&S::column, &ColumnSettings::radius_m>},
    {.name = "column.height_m",
     .kind = K::number,
     .unit = "m",
     .doc = "fill height H_i",
     .bounds = positive(1000),
     .applies = &not_file,
     .num = &at<&S::column, &ColumnSettings::height_m>},
    {.name = "column.aspect_ratio",
     .kind = K::alias,
     .unit = "-",
     .doc = "alpha = H_i / R_i (instead of column.height_m)",
     .bounds = positive(1e4),
     .unset = "-",
     .cache = CacheKey::never},
    {.name = "column.packing",
     .kind = K::choice,
     .unit = "",
     .doc = "`pour` (fill and settle in the tube), `file` (a given packing), `voronoi`",
     .options = packing_names,
     .get_choice = &get_enum<&S::column, &ColumnSettings::packing>,
     .set_choice = &set_enum<&S::column, &ColumnSettings::packing>},
    {.name = "column.file",
     .kind = K::string,
     .unit = "",
     .doc = "packing = file: a LAMMPS custom dump (id type radius x y z) or a packing .h5",
     .string = &at<&S::column, &ColumnSettings::file>},
    {.name = "column.file_units",
     .kind = K::string,
     .unit = "",
     .doc = "packing = file: `si` or `cgs` (\"\" = from the dump's ITEM: UNITS line)",
     .string = &at<&S::column, &ColumnSettings::file_units>},
    {.name = "column.file_fixed_types",
     .kind = K::int_list,
     .unit = "",
     .doc = "packing = file: atom types that are fixed base grains",
     .bounds = {0, 1e9},
     .cache_name = "column.file_fixed_type",
     .int_list = &at<&S::column, &ColumnSettings::file_fixed_types>},
    {.name = "column.solid_fraction",
     .kind = K::number,
     .unit = "-",
     .doc = "Voronoi: solid fraction after removing cells (dense 0.8, loose 0.55)",
     .bounds = {0.3, 1, true, false},
     .applies = &voronoi_column,
     .num = &at<&S::column, &ColumnSettings::solid_fraction>},
    {.name = "column.settle_speed_m_s",
     .kind = K::number,
     .unit = "m/s",
     .doc = "pour: settling ends when the rms grain speed is below this",
     .bounds = positive(100),
     .num = &at<&S::column, &ColumnSettings::settle_speed_m_s>},
    {.name = "column.pour_mu",
     .kind = K::number,
     .unit = "-",
     .doc = "pour: friction of every contact while filling and settling (unset: the species')",
     .bounds = friction_bounds,
     .unset = "species",
     .cache = CacheKey::if_set,
     .num = &at<&S::column, &ColumnSettings::pour_mu>},
    {.name = "base.kind",
     .kind = K::choice,
     .unit = "",
     .doc = "`rough` (a fixed layer of grains on the plane) or `flat`",
     .options = base_names,
     .get_choice = &get_enum<&S::base, &BaseSettings::kind>,
     .set_choice = &set_enum<&S::base, &BaseSettings::kind>},
    {.name = "base.coverage",
     .kind = K::number,
     .unit = "-",
     .doc = "rough base: area fraction covered (random sequential addition jams near 0.55)",
     .bounds = {0.05, 0.6, true, false},
     .num = &at<&S::base, &BaseSettings::coverage>},
    {.name = "base.half_width_m",
     .kind = K::number,
     .unit = "m",
     .doc = "rough base: extent (auto = R_i (2 + 2.5 sqrt(alpha)))",
     .bounds = positive(1000),
     .unset = "auto",
     .unset_is_toml = true,
     .num = &at<&S::base, &BaseSettings::half_width_m>},
    {.name = "tube.lift_speed_m_s",
     .kind = K::number,
     .unit = "m/s",
     .doc = "0 = tube removed at t = 0; else lifted at this speed",
     .bounds = non_negative(1000),
     .num = &at<&S::tube, &TubeSettings::lift_speed_m_s>},
    {.name = "tube.mu",
     .kind = K::number,
     .unit = "-",
     .doc = "grain-tube friction",
     .bounds = friction_bounds,
     .num = &at<&S::tube, &TubeSettings::mu>},
    {.name = "time.dt_s",
     .kind = K::number,
     .unit = "s",
     .doc = "time step; auto = t_c/20; above t_c/5 is refused with the largest allowed value",
     .bounds = positive(1),
     .unset = "auto",
     .unset_is_toml = true,
     .num = &at<&S::time, &TimeSettings::dt_s>},
    {.name = "time.t_end_s",
     .kind = K::number,
     .unit = "s",
     .doc = "longest simulated time after the release",
     .bounds = positive(1e5),
     .num = &at<&S::time, &TimeSettings::t_end_s>},
    {.name = "time.stop_when_halted",
     .kind = K::boolean,
     .unit = "",
     .doc = "stop once E < halt_ke_fraction E_max after t_max, plus halt_extra_s",
     .boolean = &at<&S::time, &TimeSettings::stop_when_halted>},
    {.name = "time.halt_ke_fraction",
     .kind = K::number,
     .unit = "-",
     .doc = "t_f: the first time after t_max with E below this fraction of E_max",
     .bounds = {0, 1, true, true},
     .num = &at<&S::time, &TimeSettings::halt_ke_fraction>},
    {.name = "time.halt_extra_s",
     .kind = K::number,
     .unit = "s",
     .doc = "keep running this long after t_f before stopping",
     .bounds = non_negative(1e5),
     .num = &at<&S::time, &TimeSettings::halt_extra_s>},
    {.name = "time.dt_multiplicity",
     .kind = K::number,
     .unit = "-",
     .doc = "Voronoi: dt = t_c / (20 sqrt(N)) resolves N coincident feature springs",
     .bounds = {1, 1000},
     .unset = "auto",
     .unset_is_toml = true,
     .applies = &voronoi,
     .cache = CacheKey::voronoi,
     .num = &at<&S::time, &TimeSettings::dt_multiplicity>},
    {.name = "time.dt_rule",
     .kind = K::choice,
     .unit = "",
     .doc = "Voronoi: `fixed` (dt_multiplicity) or `adaptive` (a fraction of the stability "
            "limit of the contacts, every step)",
     .options = dt_rule_names,
     .applies = &voronoi,
     .cache = CacheKey::unless_first,
     .get_choice = &get_enum<&S::time, &TimeSettings::dt_rule>,
     .set_choice = &set_enum<&S::time, &TimeSettings::dt_rule>},
    {.name = "output.observe_interval_s",
     .kind = K::number,
     .unit = "s",
     .doc = "time-series sampling interval (simulated time)",
     .bounds = positive(1e5),
     .num = &at<&S::output, &OutputSettings::observe_interval_s>},
    {.name = "output.snapshot_interval_s",
     .kind = K::number,
     .unit = "s",
     .doc = "snapshot interval (0 = first and last)",
     .bounds = non_negative(1e5),
     .num = &at<&S::output, &OutputSettings::snapshot_interval_s>},
    {.name = "output.checkpoint_interval_wall_s",
     .kind = K::number,
     .unit = "s",
     .doc = "checkpoint every this many wall-clock seconds",
     .bounds = positive(1e7),
     .cache = CacheKey::never,
     .num = &at<&S::output, &OutputSettings::checkpoint_interval_wall_s>},
    {.name = "neighbor.skin_over_d",
     .kind = K::number,
     .unit = "-",
     .doc = "Verlet skin / d",
     .bounds = {0.01, 2, true, false},
     .num = &at<&S::neighbor, &NeighborSettings::skin_over_d>},
    {.name = "neighbor.sort_every",
     .kind = K::integer,
     .unit = "",
     .doc = "re-sort grains along the cells every so many list builds (0 = never)",
     .bounds = {0, 1e9},
     .integer = &at<&S::neighbor, &NeighborSettings::sort_every>},
    {.name = "neighbor.feature_skin_over_d",
     .kind = K::number,
     .unit = "-",
     .doc = "Voronoi: margin of the per-pair feature lists / d (at most neighbor.skin_over_d)",
     .bounds = {0.005, 2, true, false},
     .applies = &voronoi_column,
     .cache = CacheKey::voronoi,
     .num = &at<&S::neighbor, &NeighborSettings::feature_skin_over_d>},
    {.name = "neighbor.refresh_fraction",
     .kind = K::number,
     .unit = "-",
     .doc = "Voronoi: pairs whose relative motion used more than this fraction of the skin get new "
            "lists",
     .bounds = {0, 1, false, true},
     .applies = &voronoi_column,
     .cache = CacheKey::voronoi,
     .num = &at<&S::neighbor, &NeighborSettings::refresh_fraction>},
    {.name = "voronoi.jitter_q",
     .kind = K::number,
     .unit = "-",
     .doc = "Voronoi builder: seed jitter (MechSys q)",
     .bounds = {0, 1},
     .applies = &voronoi_column,
     .cache = CacheKey::voronoi,
     .num = &at<&S::voronoi, &VoronoiSettings::jitter_q>},
    {.name = "voronoi.removal",
     .kind = K::choice,
     .unit = "",
     .doc = "how cells are removed to reach the solid fraction (`bernoulli`: each kept with "
            "probability phi)",
     .options = removal_names,
     .cache = CacheKey::voronoi,
     .get_choice = &get_enum<&S::voronoi, &VoronoiSettings::removal>,
     .set_choice = &set_enum<&S::voronoi, &VoronoiSettings::removal>},
    {.name = "voronoi.carve",
     .kind = K::choice,
     .unit = "",
     .doc = "which cells form the column (`centroid`, `inside`)",
     .options = carve_names,
     .cache = CacheKey::voronoi,
     .get_choice = &get_enum<&S::voronoi, &VoronoiSettings::carve>,
     .set_choice = &set_enum<&S::voronoi, &VoronoiSettings::carve>},
    {.name = "voronoi.mass_model",
     .kind = K::choice,
     .unit = "",
     .doc = "mass of the rounded grain (`exact`) or of the un-eroded cell (`cell`)",
     .options = mass_names,
     .cache = CacheKey::voronoi,
     .get_choice = &get_enum<&S::voronoi, &VoronoiSettings::mass_model>,
     .set_choice = &set_enum<&S::voronoi, &VoronoiSettings::mass_model>},
};

const SpeciesKey species_table[] = {
    {.name = "name",
     .kind = K::string,
     .unit = "",
     .doc = "a name for tables and pictures (default: speciesN)",
     .string = &sp<&SpeciesSettings::name>},
    {.name = "number_fraction",
     .kind = K::number,
     .unit = "-",
     .doc = "share by number (normalised over the species)",
     .bounds = non_negative(1e9),
     .num = &sp<&SpeciesSettings::number_fraction>},
    {.name = "density_kg_m3",
     .kind = K::number,
     .unit = "kg/m^3",
     .doc = "solid density",
     .bounds = positive(1e5),
     .num = &sp<&SpeciesSettings::density_kg_m3>},
    {.name = "mu",
     .kind = K::number,
     .unit = "-",
     .doc = "friction with its own kind (mu_ii)",
     .bounds = friction_bounds,
     .num = &sp<&SpeciesSettings::mu>},
    {.name = "mu_base",
     .kind = K::number,
     .unit = "-",
     .doc = "friction on the base (mu_w)",
     .bounds = friction_bounds,
     .num = &sp<&SpeciesSettings::mu_base>},
};

std::string g_text(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return b;
}

} // namespace

std::span<const SettingKey> setting_keys() {
    return table;
}
std::span<const SpeciesKey> species_keys() {
    return species_table;
}
const SettingKey* find_setting(const std::string& name) {
    for (const auto& k : table)
        if (name == k.name) return &k;
    return nullptr;
}

std::string to_string(const Bounds& b) {
    std::string o(b.lo_open ? "(" : "[");
    o += g_text(b.lo);
    o += ", ";
    o += b.hi == inf ? std::string("inf") : g_text(b.hi);
    o += b.hi_open ? ")" : "]";
    return o;
}

namespace {
std::string quoted(const std::string& v) {
    std::string o(1, '"');
    o += v;
    o += '"';
    return o;
}
} // namespace

std::string value_text(const SettingKey& k, const Settings& s) {
    Settings& m = const_cast<Settings&>(s); // the accessors do not write
    char b[40];
    switch (k.kind) {
    case K::number:
        std::snprintf(b, sizeof b, "%.17g", k.num(m));
        return b;
    case K::integer:
        return std::to_string(k.integer(m));
    case K::u64:
        return std::to_string(k.u64(m));
    case K::boolean:
        return k.boolean(m) ? "true" : "false";
    case K::string:
        return k.string(m);
    case K::choice:
        return k.options[static_cast<std::size_t>(k.get_choice(s))];
    case K::int_list: {
        std::string o = "[";
        for (int v : k.int_list(m)) o += (o.size() > 1 ? ", " : "") + std::to_string(v);
        return o + "]";
    }
    case K::species:
    case K::pairs:
    case K::alias:
        return "";
    }
    return "";
}

std::string default_text(const SettingKey& k) {
    static const Settings d;
    if (k.kind == K::number && std::isnan(k.num(const_cast<Settings&>(d))))
        return !k.unset ? "-" : k.unset_is_toml ? quoted(k.unset) : std::string(k.unset);
    if (k.kind == K::number) return g_text(k.num(const_cast<Settings&>(d)));
    if (k.kind == K::choice || k.kind == K::string) return quoted(value_text(k, d));
    if (k.kind == K::alias || k.kind == K::pairs) return k.unset ? k.unset : "-";
    return value_text(k, d);
}

} // namespace pilelab::sim

// SPDX-License-Identifier: MIT
// Plain settings structs for a column-collapse run. Field names are the TOML keys (section.key),
// units are in the names or beside each field. `Settings::validate()` throws SettingsError naming
// the first bad key. Nothing here parses text: apps/ and data/ fill these structs.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "sim/types.h"

namespace pilelab::sim {

enum class GrainShape { sphere, voronoi };
enum class BaseKind { flat, rough };
/// [poly] How the time step is chosen (sim/time_step.h): fixed = t_c / (20 sqrt(N)) all run;
/// adaptive = a fraction of the velocity-Verlet limit of the contact network, every step.
enum class DtRule { fixed, adaptive };
enum class PackingSource { pour, file, voronoi };
/// How the normal (and tangential) damping is set.
/// restitution: physics.md 2.2, gamma_n from e with the pair's reduced mass, no tangential damping.
/// gamma: LAMMPS gran/hooke/history form, F_damp = -m_eff * gamma * v with fixed gamma_n, gamma_t
///        (per second) and a separate pair for walls; the Coulomb cap then bounds spring + damper.
enum class DampingModel { restitution, gamma };
/// Rolling resistance for spheres. none (default, physics.md 2.2) or epsd: the elastic-plastic
/// spring of Ai et al. (2011, Powder Technol. 206:269), model C without the viscous part
/// (LIGGGHTS "epsd2"): k_r = 2.25 k_n mu_r^2 R*^2, |M_r| <= mu_r R* |F_n|.
enum class RollingModel { none, epsd };
/// Friction between unlike species when not given explicitly.
enum class FrictionRule { harmonic, arithmetic, min, max };

inline constexpr double unset = std::numeric_limits<double>::quiet_NaN();

struct SpeciesSettings {
    std::string name = "grain";
    double number_fraction = 1.0;  ///< share of the grains by number (-); normalised over species
    double density_kg_m3 = 2650.0; ///< solid density (kg/m^3)
    double mu = 0.4;               ///< friction against grains of the same species, mu_ii (-)
    double mu_base = 0.4;          ///< friction against the base, mu_w (-)
};

/// An explicit friction coefficient between two species (0-based indices).
struct FrictionPair {
    int a = 0;
    int b = 1;
    double mu = 0.4; ///< (-)
};

struct GrainSettings {
    GrainShape shape = GrainShape::sphere;
    double diameter_m = 0.002;   ///< mean grain diameter d (m); Voronoi: cell size 1/(cells per m)
    double polydispersity = 0.1; ///< spheres: d uniform in [d(1-p), d(1+p)] (-)
    double sphero_radius_over_d = 0.05; ///< Voronoi: rounding radius R_s / d (-)
    std::vector<SpeciesSettings> species{SpeciesSettings{}};
    FrictionRule friction_rule = FrictionRule::harmonic;
    std::vector<FrictionPair> friction_pairs; ///< explicit mu_ij overriding the rule
};

struct ContactSettings {
    double kn_N_m = unset;     ///< normal stiffness K_n (N/m); unset = automatic (see README)
    double kt_over_kn = unset; ///< K_t / K_n (-); unset = 2/7 for spheres, 0.5 for polyhedra
    double restitution = 0.1;  ///< normal coefficient of restitution e in (0, 1] (-)
    DampingModel damping = DampingModel::restitution;
    double gamma_n_per_s = unset;      ///< damping=gamma: grain-grain gamma_n (1/s)
    double gamma_t_per_s = unset;      ///< damping=gamma: grain-grain gamma_t (1/s)
    double wall_gamma_n_per_s = unset; ///< damping=gamma: grain-wall gamma_n (1/s)
    double wall_gamma_t_per_s = unset; ///< damping=gamma: grain-wall gamma_t (1/s)
    /// Lever arm of sphere contacts: false = to the contact point (r - delta/2, physics.md),
    /// true = the full radius (LAMMPS gran styles).
    bool lever_arm_full_radius = false;
    RollingModel rolling = RollingModel::none;
    double mu_roll = 0.0; ///< rolling friction coefficient mu_r (-), used when rolling = epsd
};

struct ColumnSettings {
    double radius_m = 0.025; ///< tube (column) radius R_i (m)
    double height_m = 0.05;  ///< target fill height H_i above the base (m)
    PackingSource packing = PackingSource::pour;
    std::string file; ///< packing=file: LAMMPS custom dump (id type radius x y z) or .h5 packing
    std::string file_units; ///< packing=file: "si" or "cgs" ("" = taken from ITEM: UNITS)
    std::vector<int> file_fixed_types{2}; ///< packing=file: atom types that are fixed base grains
    double solid_fraction = 0.8;          ///< voronoi: target solid fraction after removal (-)
    double settle_speed_m_s = 1e-3; ///< pour: settling ends when rms speed is below this (m/s)
    /// pour: friction of every grain-grain and grain-base contact while the column is poured
    /// and settled (-); unset = the species' own. A fixed value makes the packing (grains,
    /// positions) independent of the friction of the collapse, e.g. across a calibration.
    double pour_mu = unset;
};

// [poly] Voronoi column builder options (grains.shape = "voronoi"; sim/poly/README.md).
/// How cells are removed to reach column.solid_fraction.
enum class VoronoiRemoval {
    target_volume, ///< seeded random order until the grain volume is closest to the target
    bernoulli,     ///< MechSys: keep each cell with probability column.solid_fraction
};
/// Which cells form the column.
enum class VoronoiCarve {
    automatic, ///< centroid for an instantaneous release, inside for a lifted tube
    centroid,  ///< cell centroid within r < R_i (Man's rule; grains poke out up to ~1 cell)
    inside,    ///< centroid rule and the whole grain within r <= R_i
};
/// Mass properties of a grain.
enum class VoronoiMass {
    exact, ///< the sphero-polyhedron itself
    cell,  ///< the un-eroded Voronoi cell (MechSys; 0.4 % heavier at R_s/d = 0.05)
};
struct VoronoiSettings {
    double jitter_q = 0.0; ///< MechSys q in [0, 1]: 0 = seeds uniform in their lattice cell (-)
    VoronoiRemoval removal = VoronoiRemoval::target_volume;
    VoronoiCarve carve = VoronoiCarve::automatic;
    VoronoiMass mass_model = VoronoiMass::exact;
};

struct BaseSettings {
    BaseKind kind = BaseKind::rough;
    double coverage = 0.5;       ///< rough: area fraction covered by the fixed grains (-)
    double half_width_m = unset; ///< rough: the fixed layer covers |x|,|y| < half_width (m)
};

struct TubeSettings {
    /// Speed at which the tube is lifted (m/s); 0 = removed instantaneously at t = 0.
    double lift_speed_m_s = 0.0;
    double mu = 0.4; ///< grain-tube friction (-)
};

struct TimeSettings {
    double dt_s = unset;            ///< time step (s); unset = t_c / 20
    double t_end_s = 1.0;           ///< longest simulated time after release (s)
    bool stop_when_halted = true;   ///< end early once the flow has stopped (see README: t_f)
    double halt_ke_fraction = 1e-3; ///< t_f: first time after t_max with E < this * E_max (-)
    double halt_extra_s = 0.05;     ///< keep running this long after t_f before stopping (s)
    /// [poly] Number N of coincident feature springs the default time step resolves:
    /// dt = t_c / (20 sqrt(N)), and dt above t_c / (5 sqrt(N)) is refused (-). unset = 4.
    double dt_multiplicity = unset;
    DtRule dt_rule = DtRule::fixed; ///< [poly] fixed or adaptive step (sim/time_step.h)
};

struct OutputSettings {
    double observe_interval_s = 1e-3;  ///< time-series sampling interval (s of simulated time)
    double snapshot_interval_s = 0.01; ///< snapshot interval (s); 0 = initial and final only
    double checkpoint_interval_wall_s = 60.0; ///< checkpoint every this many wall seconds (s)
};

struct NeighborSettings {
    double skin_over_d = 0.2; ///< Verlet skin / mean diameter (-)
    int sort_every = 20;      ///< spatially re-sort the grains every this many list rebuilds
    /// [poly] margin of the per-pair feature lists / d (-); at most skin_over_d
    double feature_skin_over_d = 0.05;
    /// [poly] at a rebuild, grain pairs whose relative motion used more than this fraction of
    /// the feature skin get new feature lists; the others keep theirs (-); 0 = all
    double refresh_fraction = 0.5;
};

/// Species a run can have (the friction table is 16 x 16).
inline constexpr std::size_t max_species = 16;

struct Settings {
    GrainSettings grains;
    ContactSettings contact;
    ColumnSettings column;
    BaseSettings base;
    TubeSettings tube;
    TimeSettings time;
    OutputSettings output;
    NeighborSettings neighbor;
    VoronoiSettings voronoi; ///< [poly]
    std::uint64_t seed = 1;  ///< seeds every random choice of the run (packing, species)

    /// Throws SettingsError naming the first key that is out of range or inconsistent.
    void validate() const;
};

/// Every setting as `key = value` lines in a fixed order with full precision: two settings are
/// the same run exactly when their canonical strings are equal (used as a cache key). Made from
/// the settings table (sim/settings_table.h, CacheKey): a key of the table is in it unless the
/// table says why not.
std::string canonical(const Settings& s);

const char* to_string(GrainShape);
const char* to_string(BaseKind);
const char* to_string(PackingSource);
const char* to_string(DampingModel);
const char* to_string(RollingModel);
const char* to_string(FrictionRule);
const char* to_string(VoronoiRemoval);
const char* to_string(VoronoiCarve);
const char* to_string(VoronoiMass);

} // namespace pilelab::sim

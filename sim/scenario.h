// SPDX-License-Identifier: MIT
// From settings to a ready World: resolved contact parameters (automatic stiffness, time step
// check), the sphere column builder (rough base, lattice insertion, settling inside the tube,
// trimming to H_i) and import of a given packing.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sim/contact_law.h"
#include "sim/poly/voronoi_column.h"
#include "sim/settings.h"
#include "sim/world.h"

namespace pilelab::sim {

/// Grains as a file or a builder gives them (SI). species[i] < 0 means "assign by fraction".
struct Packing {
    std::vector<Vec3> x;
    std::vector<double> r;
    std::vector<std::uint8_t> fixed;
    std::vector<int> species;
    std::string source; ///< where it came from (file name), for provenance
};

/// Grain-size facts a scenario is resolved from.
struct GrainStats {
    double d_mean = 0, d_min = 0, d_max = 0; ///< mobile grains (m)
    double height = 0;                       ///< column height H_i the stiffness is sized for (m)
    double z_ref = 0;                        ///< level heights are measured from (m)
    /// [poly] lightest mobile grain (kg); unset = a sphere of d_min (spheres)
    double m_min = unset;
};

/// Grain statistics of a column to be poured (from the settings).
GrainStats pour_stats(const Settings& s);

/// Resolved parameters of a run (everything derived from Settings, SI).
struct Scenario {
    Settings settings;
    ContactParams contact;
    GrainStats grains;
    double m_min = 0;           ///< lightest mobile grain (kg)
    double t_c = 0;             ///< contact time of the lightest pair (s)
    double dt_max = 0;          ///< largest accepted time step, t_c / 5 (s)
    double plane_z = 0;         ///< the flat base plane (m)
    double z_ref = 0;           ///< level heights are measured from: top of the rough layer (m)
    double base_half_width = 0; ///< rough base extent (m)
    double skin = 0;            ///< Verlet skin (m)
    double keep_gap = 0;        ///< pairs closer than this are always listed (m): cluster gap
    std::string kn_rule;        ///< how K_n was chosen, for the run file
    // [poly] sphero-polyhedra (grains.shape = "voronoi"); t_c above is that of one spring
    double dt_multiplicity = 1; ///< N: dt is sized for N coincident springs, t_c / sqrt(N) (-)
    double feature_skin = 0;    ///< margin of the per-pair feature lists (m)
    /// time.dt_rule = adaptive: every step a fraction of the contacts' stability limit, at
    /// most contact.dt (then t_c / 20) (sim/time_step.h)
    bool adaptive_dt = false;
    double dt_fraction = 0; ///< of the velocity-Verlet limit 2 / omega (-)
};

/// Resolves contact parameters and checks the time step (throws SettingsError with the largest
/// allowed dt when time.dt_s is too large).
Scenario resolve_scenario(const Settings& s, const GrainStats& g);
/// The automatic normal stiffness (N/m): K_n = 2000 rho g H d, which keeps the largest overlap
/// below 1 % of d (calibrated on pilelab runs, see sim/README.md).
double auto_kn(double density, double height, double d_mean);
/// Default half width of the rough base (m): R_i (2 + 2.5 sqrt(alpha)) covers the final pile.
double default_base_half_width(double R_i, double H_i);
/// [poly] kappa of the automatic feature-spring stiffness K_n = kappa rho g H d: 625, the
/// softest of the stiffness study (sim/README.md, "Stiffness") whose run-out stays within its
/// seed scatter of the 4x stiffer former default (largest overlap 1.6-2.3 % of d, R_s = 5 %).
inline constexpr double poly_kn_kappa = 625.0;
/// [poly] The automatic stiffness of one feature spring between sphero-polyhedra (N/m):
/// K_n = poly_kn_kappa rho g H d (scales with H so that the largest overlap / d does not).
double auto_kn_poly(double density, double height, double d);
/// [poly] Default N of time.dt_multiplicity (see sim/README.md, "time step").
inline constexpr double default_dt_multiplicity = 4.0;
/// [poly] time.dt_rule = adaptive: the step's fraction of the velocity-Verlet limit 2 / omega
/// of the contact network's frequency bound (sim/time_step.h; sim/README.md, "Time step").
inline constexpr double adaptive_dt_fraction = 0.5;

/// The work a run will do, estimated from the settings before anything is allocated.
struct WorkEstimate {
    double grains = 0; ///< mobile grains at the peak (pour: inserted before the trim)
    double fixed = 0;  ///< fixed base grains
    double steps = 0;  ///< collapse steps up to time.t_end_s
    double bytes = 0;  ///< peak memory (B)
    bool known = true; ///< false for column.packing = "file" (the file says)
};
/// Resident memory per grain (B) and of the program itself, measured (max RSS, 1 thread):
/// pilelab demo, 7,328 spheres with the base: 140 MB against 130 MB for 20 grains (1.3 kB per
/// grain). Voronoi (the feature lists of a dense packing, ~465 listed feature pairs per grain,
/// fill after the first steps): examples/lab_column.toml at H_i = 12.5, 25, 50 mm, 2 threads,
/// t_end 4 ms: 244, 505, 916 MB for 2,098, 4,165, 8,335 grains (98-126 kB per grain; 633 MB
/// for 8,335 grains before the first step). 110 kB per grain over-estimates small columns by
/// at most the program's 130 MB. (It was 40 kB, from a 1,088-grain demo that had not yet
/// filled its lists.)
inline constexpr double bytes_per_sphere = 1500.0;
inline constexpr double bytes_per_polyhedron = 110000.0;
inline constexpr double bytes_program = 130e6;
/// Throws SettingsError for invalid settings (as resolve_scenario).
WorkEstimate estimate_work(const Settings& s);

/// Progress of a long preparation stage (column filling).
struct PrepProgress {
    std::string stage;   ///< "settling", "trimming", ...
    double sim_time = 0; ///< simulated time in this stage (s)
    double v_rms = 0;    ///< rms grain speed (m/s)
    double target = 0;   ///< speed at which the stage ends (m/s)
    std::size_t grains = 0;
};
struct FillState;
struct PrepControl {
    std::function<void(const PrepProgress&)> progress;
    /// polled every step; true writes a fill checkpoint (if `checkpoint` is set) and aborts
    /// with Interrupted
    std::function<bool()> stop_requested;
    /// Called while the column settles, every `checkpoint_interval_wall_s` of wall time and on a
    /// stop, with the world and the fill's state: resume_sphere_column continues from them to
    /// exactly the column of an uninterrupted fill (may be empty).
    std::function<void(const World&, const FillState&)> checkpoint;
    double checkpoint_interval_wall_s = 60.0;
};
/// Thrown when a stop was requested during preparation.
struct Interrupted : std::runtime_error {
    Interrupted() : std::runtime_error("interrupted") {}
};

/// What the builder did.
struct FillReport {
    std::size_t inserted = 0, grains = 0, fixed = 0;
    double H_i = 0;      ///< final column height above z_ref (m)
    double phi_i = 0;    ///< solid fraction of the column (-)
    double sim_time = 0; ///< simulated settling time (s)
    std::uint64_t steps = 0;
    double wall_s = 0; ///< wall time of building the column (s)
};

/// Random monolayer of fixed spheres resting on the plane (random sequential addition).
Packing make_rough_base(double half_width, double coverage, double d_min, double d_max,
                        double plane_z, std::uint64_t seed);

/// Where a fill (pour) stands; with the world (save_state) it is a checkpoint of the fill.
struct FillState {
    int stage = 0;       ///< 0: settling after the insertion, 1: after the trim, 2: settled
    double stage_t0 = 0; ///< simulated time at which the stage began (s)
    std::uint64_t stage_steps = 0; ///< steps done in the stage
    double t_fall = 0;             ///< free-fall time of the inserted column (s)
    FillReport report;             ///< the insertion's counts and the settling so far
};

/// Fills the tube with spheres, settles them, trims to H_i and settles again. Returns the world
/// at t = 0 with the tube in place (call release_tube before the collapse).
World build_sphere_column(const Scenario& sc, const PrepControl& ctl, FillReport* report);
/// Continues a fill from a checkpoint: `w` is the checkpoint's world (restore_world), `st` its
/// state. Ends with the column build_sphere_column would have built (bitwise).
World resume_sphere_column(const Scenario& sc, World w, const FillState& st, const PrepControl& ctl,
                           FillReport* report);

/// World from a given packing (fixed grains included); species < 0 are assigned by fraction.
World make_world(const Scenario& sc, const Packing& pk);

/// Grain-size statistics of a packing's mobile grains; height from z_ref.
GrainStats packing_stats(const Packing& pk, double z_ref);
/// Level heights are measured from: mean top of the fixed grains, or the plane if none.
double packing_z_ref(const Packing& pk, double plane_z);

/// Removes the tube at t = 0 (lift speed 0) or starts lifting it.
void release_tube(World& w, const Scenario& sc);

/// Column height above z_ref (max z + r of the mobile grains; polyhedra: their highest point)
/// and solid fraction in R_i (grain volume / pi R_i^2 H_i).
double column_height(const World& w, double z_ref);
double solid_fraction(const World& w, double R_i, double H_i);

// ---- [poly] Voronoi sphero-polyhedra (physics.md 2.1, 2.4)

/// The builder settings of a run: grains (cell size d, R_s/d), column (R_i, H_i, phi_i),
/// species (fractions, densities), [voronoi] (jitter, removal, carve, mass model) and the seed.
/// voronoi.carve = "auto" carves by centroid for an instantaneous release and keeps every grain
/// inside r <= R_i for a lifted tube.
poly::VoronoiColumnSettings voronoi_builder_settings(const Settings& s);
/// Grain statistics of a built column: d_mean = the cell size d; d_min, d_max = cube roots of
/// the smallest and largest grain volumes; height = highest grain point above the base;
/// m_min = the lightest grain.
GrainStats voronoi_stats(const Settings& s, const poly::PolyGrains& g);
/// A world of the given grains on the flat base plane, tube in place (every grain mobile).
World make_poly_world(const Scenario& sc, poly::PolyGrains g);

/// A Voronoi column ready for the collapse (no settling: Man releases the carved column at once).
struct VoronoiColumn {
    Scenario sc;
    World world;
    poly::VoronoiColumnReport report;
};
/// Builds the column of the settings, resolves the scenario from its grains and makes the
/// world; call release_tube to start.
VoronoiColumn build_voronoi_column_world(const Settings& s);

/// A column at t = 0 with the tube in place, from any packing source (physics.md 2.4).
struct PreparedColumn {
    Scenario sc;
    World world;
    FillReport fill;
    std::string source; ///< one line on how the column was made (run files, the pre-run line)
};
/// Builds the column of the settings: poured spheres, the `given` packing (column.packing =
/// file; the caller reads the file) or a Voronoi column. Throws SettingsError for bad settings
/// and Interrupted if stopped while filling. Call release_tube to start the collapse.
PreparedColumn prepare_column(const Settings& s, const Packing* given, const PrepControl& ctl);

} // namespace pilelab::sim

// SPDX-License-Identifier: MIT
// The collapse driver: steps a World from the release of the tube until the flow has stopped
// (or t_end), samples observables, hands snapshots and checkpoints to a sink, and reports the
// results of physics.md section 3. The sink is an interface: data/ writes HDF5, tests keep
// things in memory. A checkpoint (RunState) holds everything needed to continue bitwise
// identically.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim/neighbor_list.h"
#include "sim/observables.h"
#include "sim/poly/shape_table.h"
#include "sim/poly_contacts.h"
#include "sim/scenario.h"
#include "sim/world.h"

namespace pilelab::sim {

/// Complete dynamic state of a World, per stable id (canonical: independent of storage order).
struct WorldState {
    double t = 0;
    std::uint64_t steps = 0;
    Tube tube;
    bool lifting = false;
    double lift_rim0 = 0, lift_speed = 0, lift_t0 = 0;
    std::vector<std::uint8_t> mobile; ///< 1 = mobile grain, 0 = fixed
    std::vector<Vec3> x, v, w, f, tq, inertia;
    std::vector<Quat> q;
    std::vector<double> r, m;
    std::vector<std::uint8_t> species;
    std::vector<std::int32_t> shape;
    /// every contact with history: grain pairs, feature springs, grain-wall and vertex-wall
    /// springs, keyed (id_a, id_b, feature) (sim/contact_model.h)
    ContactRecords contacts;
    StepStats stats;         ///< overlap maxima since the last observation
    double omega2_bound = 0; ///< [poly] the contacts' frequency bound at the last force (1/s^2)
    // [poly] sphero-polyhedra: the shapes (null for spheres)
    std::shared_ptr<const poly::ShapeTable> shapes;
    double feature_skin = 0; ///< (m)
};

WorldState save_state(const World& w);
/// Rebuilds a World from a state with the scenario's contact parameters.
World restore_world(const WorldState& s, const Scenario& sc);

/// Results of a run (SI). Definitions: observables.h and sim/README.md.
struct RunResult {
    std::uint64_t n_grains = 0, n_fixed = 0;
    double R_i = 0, H_i = 0, alpha = 0, phi_i = 0, d_mean = 0; ///< Voronoi: H_i = carving height,
                                                               ///< d_mean = cell size
    double R_inf = 0;                ///< mean front radius of the final pile (m)
    std::array<double, 8> radii_8{}; ///< final front radius in the 8 directions (m)
    double R99 = 0, R_cluster = 0;   ///< (m)
    double H_inf = 0;                ///< deposit height at the axis (m)
    double Rr = 0;                   ///< (R_inf - R_i) / R_i (-)
    double E_max = 0;                ///< peak mean kinetic energy per grain (J)
    double t_max = 0;                ///< time of E_max (s)
    double t_f = 0;                  ///< halt time: E < halt_ke_fraction * E_max (s); NaN if never
    double t_f_front = 0;            ///< front halt: r_front stays within d/2 of R_inf after it (s)
    double T_max = 0, T_f = 0;       ///< t / sqrt(R_i / g) (-)
    double V_cone = 0, V_init = 0;   ///< (m^3)
    bool halted = false;             ///< the flow stopped before t_end
    double max_overlap_over_d = 0;   ///< largest grain-grain overlap / d_mean (-)
    double max_wall_overlap_over_d = 0; ///< largest grain-base/tube overlap / d_mean (-)
    // [poly] contact multiplicity (0 for spheres)
    std::uint32_t max_springs = 0;      ///< most touching feature springs of one grain pair
    std::uint32_t max_wall_springs = 0; ///< most touching vertex springs of a grain on a wall
    double springs_per_contact = 0;     ///< final touching springs / touching grain pairs (-)
    double t_c = 0;                     ///< contact time of one spring, lightest pair (s)
    /// dt / (t_c / sqrt(max_springs)): above 0.2 the worst contact was under-resolved (-)
    double dt_over_tc_worst = 0;
    double dt = 0, kn = 0;    ///< dt: the step; adaptive: the mean step t_end / steps (s)
    bool adaptive_dt = false; ///< [poly] time.dt_rule = adaptive
    std::uint64_t steps = 0;
    double t_end = 0;                     ///< simulated time reached (s)
    double wall_s = 0;                    ///< wall time of the collapse (s)
    std::vector<double> contact_fraction; ///< final P_ij
    std::uint64_t neighbor_builds = 0;
    StageTimes stage_times;
    int threads = 1;
};

/// Driver state that a checkpoint carries besides the world.
struct RunState {
    WorldState world;
    std::vector<Observation> series;
    double e_max = 0, t_max = 0, t_f = 0;
    bool t_f_set = false;
    double max_overlap = 0, max_wall_overlap = 0;        ///< over the run so far (m)
    std::uint32_t max_springs = 0, max_wall_springs = 0; ///< [poly] over the run so far
    /// step numbers; adaptive step: observation numbers (the k-th at t = k observe_interval_s)
    std::uint64_t next_observe = 0, next_snapshot = 0;
    int dt_level = 0, dt_hold = 0; ///< [poly] adaptive step: AdaptiveStep's ladder state
    std::uint32_t snapshots = 0;   ///< snapshots written so far
    double wall_s = 0;             ///< wall time spent so far (s)
    double H_i = 0, phi_i = 0;     ///< initial column (m, -)
};

/// A snapshot of the mobile grains, in id order.
struct Snapshot {
    std::uint32_t index = 0;
    double t = 0;
    const std::vector<Vec3>* x = nullptr;
    const std::vector<Quat>* q = nullptr;
    const std::vector<Vec3>* v = nullptr;
    const std::vector<Vec3>* w = nullptr;
};

/// Where and how a run blew up: the first grain (in id order) whose position, velocity, force
/// or torque is not finite after a step.
struct RunFailure {
    std::uint64_t step = 0;  ///< step count when it was found
    double t = 0;            ///< simulated time (s)
    std::uint32_t grain = 0; ///< stable id of the grain
    std::string what;        ///< one line: which quantity, which grain, when
};

/// Thrown by run_collapse after RunSink::fail: the state is not finite (exit code 3 in apps/).
struct RunFailed : std::runtime_error {
    explicit RunFailed(RunFailure f) : std::runtime_error(f.what), failure(std::move(f)) {}
    RunFailure failure;
};

/// Receives what a run produces. Every method may throw to abort the run.
class RunSink {
public:
    virtual ~RunSink() = default;
    virtual void observe(const Observation&) {}
    virtual void snapshot(const Snapshot&) {}
    virtual void checkpoint(const RunState&) {}
    virtual void finish(const RunResult&) {}
    /// The run blew up (the last checkpoint stays as it was: it is the last finite state).
    virtual void fail(const RunFailure&) {}
};

struct RunProgress {
    double t = 0, t_end = 0; ///< simulated time now and at most (s)
    double eta_s = 0;        ///< estimated wall seconds left (s)
    double wall_s = 0;       ///< wall seconds so far (s)
    double ke_mean = 0;      ///< (J)
    double r_front = 0;      ///< (m)
    double fraction = 0;     ///< progress 0..1
    bool halting = false;    ///< the flow has stopped; finishing the extra time
    /// eta_s counts to t_end (the energy does not fall yet): an upper bound of the time left;
    /// otherwise to the halt the kinetic energy's trend predicts (sim/README, "Halting")
    bool eta_to_end = true;
};

struct RunControl {
    std::function<void(const RunProgress&)> progress; ///< called about every 0.25 s of wall time
    std::function<bool()> stop_requested;             ///< polled every step
    double checkpoint_interval_wall_s = 60.0;
    /// run_column: called once with the released column (t = 0) before the collapse starts, e.g.
    /// to open a run file (data::RunFileWriter needs the world at the release).
    std::function<void(const PreparedColumn&)> on_release;
};

enum class RunStatus { finished, interrupted };

/// Runs the collapse. `state` is the state to continue from (a checkpoint) or a fresh state from
/// `begin_run`. Returns interrupted (after writing a checkpoint) when a stop was requested.
/// Throws RunFailed (after RunSink::fail) when a step leaves a non-finite state.
RunStatus run_collapse(World& w, const Scenario& sc, RunState& state, const RunControl& ctl,
                       RunSink& sink, RunResult* result);

/// Fresh driver state for a world at the release (t = 0).
RunState begin_run(const World& w, const Scenario& sc);

/// One column from settings to results, no files: builds the column (pour, or `given` packing
/// when column.packing = file; the caller reads files), releases the tube and runs the collapse.
/// `sink` may be null. Throws SettingsError for bad settings and Interrupted if stopped while
/// filling; a stop during the collapse returns with RunStatus::interrupted in `status`.
RunResult run_column(const Settings& s, const Packing* given = nullptr, const RunControl& ctl = {},
                     RunSink* sink = nullptr, RunStatus* status = nullptr);

/// Simulated time at which a run is expected to end (the progress ETA): t_f + halt_extra_s once
/// halted; after the peak, when the mean kinetic energy has fallen below half its maximum, where
/// its recent exponential trend (a least-squares line through ln E of the samples of the last
/// 0.05 s after t_max) reaches time.halt_ke_fraction E_max, plus halt_extra_s; t_end before that
/// or when the trend does not fall (never beyond t_end, never before t).
double expected_end_time(const RunState& st, const Settings& s, double t, bool halted);

/// Front halt time: first sample after which r_front stays within tol of its final value.
double front_halt_time(const std::vector<Observation>& series, double tol);

} // namespace pilelab::sim

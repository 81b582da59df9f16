// SPDX-License-Identifier: MIT
// The simulation state and one time step. A step is a short list of named stages:
//   kick_drift      first half of velocity Verlet (v += dt/2 a; x += dt v; w += dt/2 alpha)
//   move_walls      tube rim height for a lifting tube
//   broad_phase     rebuild the Verlet list if any grain moved more than the skin allows
//   narrow_phase    pair contacts -> per-pair forces and torques (contact law, history)
//   gather          per-particle sum over its pairs in id order, walls, gravity, and the
//                   second half of velocity Verlet (v += dt/2 a; w += dt/2 alpha)
// Per-pair results go to pair-indexed arrays and are summed per particle in a fixed order, so a
// run gives bitwise the same numbers with any number of OpenMP threads.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/contact_law.h"
#include "sim/neighbor_list.h"
#include "sim/particles.h"
#include "sim/types.h"

namespace pilelab::sim {

class PolyEngine;   // [poly] sim/poly_engine.h
struct PolyHistory; // [poly]

/// The confining tube: a vertical cylinder about the z axis, open at the bottom rim.
struct Tube {
    bool active = false;
    double radius = 0;   ///< inner radius (m)
    double rim_z = 0;    ///< height of the lower rim (m); grains below it are free
    double velocity = 0; ///< upward speed of the tube (m/s), enters the relative velocity
};

/// Counters a step leaves behind (reset by `reset_stats()`); never thrown from the loop.
struct StepStats {
    double max_overlap = 0;       ///< largest grain-grain overlap since the reset (m)
    double max_wall_overlap = 0;  ///< largest grain-wall overlap since the reset (m)
    std::uint64_t non_finite = 0; ///< grains whose x, v, F or T became NaN/inf (run_collapse stops)
    // [poly] contact multiplicity of sphero-polyhedra (0 for spheres)
    std::uint32_t max_springs = 0;      ///< most touching feature springs of one grain pair
    std::uint32_t max_wall_springs = 0; ///< most touching vertex springs of one grain on a wall
};

/// Wall-clock seconds spent in each stage (accumulated).
struct StageTimes {
    double kick_drift = 0, broad_phase = 0, narrow_phase = 0, gather = 0; ///< (s)
    double total() const { return kick_drift + broad_phase + narrow_phase + gather; }
};

/// Energy budget (J).
struct Energy {
    double kinetic_translational = 0, kinetic_rotational = 0, gravitational = 0, elastic = 0;
    double total() const {
        return kinetic_translational + kinetic_rotational + gravitational + elastic;
    }
};

class World {
public:
    World();
    World(Particles particles, const ContactParams& contact, double base_z, double skin,
          double keep_gap);
    // [poly] out of line because of the PolyEngine member
    World(World&&) noexcept;
    World& operator=(World&&) noexcept;
    ~World();

    /// [poly] Makes this a world of sphero-polyhedra (every grain has a shape): the stages then
    /// run the PolyEngine (sim/poly_engine.h). Call before prime().
    void attach_polyhedra(std::unique_ptr<PolyEngine> engine);
    /// [poly] The polyhedra engine, or nullptr for a sphere world.
    const PolyEngine* poly() const { return poly_.get(); }
    PolyEngine* poly() { return poly_.get(); }
    /// [poly] restore_contacts for a world of polyhedra.
    void restore_contacts(const PolyHistory& h, const StepStats& stats);

    /// Advances one time step.
    void step();
    /// Computes forces for the current state (needed once before the first step).
    void prime();

    Particles& particles() { return p_; }
    const Particles& particles() const { return p_; }
    const NeighborList& neighbors() const { return nl_; }
    NeighborList& neighbors() { return nl_; }
    const ContactParams& contact() const { return c_; }
    /// Replaces the friction table (between steps; the pair constants are recomputed).
    void set_friction(const FrictionTable& f) {
        c_.friction = f;
        list_changed_ = true;
    }
    Tube& tube() { return tube_; }
    const Tube& tube() const { return tube_; }
    double base_z() const { return base_z_; }
    double time() const { return t_; }
    void set_time(double t) { t_ = t; }
    std::uint64_t step_count() const { return steps_; }
    void set_step_count(std::uint64_t s) { steps_ = s; }
    double dt() const { return c_.dt; }
    /// Lift the tube at `speed` from time t_start: rim_z(t) = rim0 + speed (t - t_start).
    void set_tube_lift(double rim0, double speed, double t_start);

    const StepStats& stats() const { return stats_; }
    void reset_stats() { stats_ = {}; }
    const StageTimes& stage_times() const { return times_; }
    void reset_stage_times() { times_ = {}; }
    /// Number of touching grain pairs at the last force evaluation.
    std::uint64_t touching_pairs() const;

    /// Energy budget of the mobile grains; elastic = normal springs of touching pairs and walls.
    Energy energy() const;

    /// Removes mobile grains for which `drop(storage index)` is true (between steps).
    template <class F>
    void remove_mobile_if(F drop);

    /// Lift parameters (for checkpoints).
    void lift_parameters(bool& lifting, double& rim0, double& speed, double& t0) const {
        lifting = lifting_;
        rim0 = lift_rim0_;
        speed = lift_speed_;
        t0 = lift_t0_;
    }
    /// Rebuilds the pair list for the current positions and installs contact history and step
    /// statistics from a checkpoint; forces f and tq must already be the checkpoint's.
    void restore_contacts(const std::vector<PairHistory>& pairs, const StepStats& stats);

private:
    void kick_drift();
    void move_walls();
    void broad_phase();
    void narrow_phase();
    void gather();
    template <DampingModel D, bool FullLever, bool Rolling>
    void narrow_phase_impl();
    template <DampingModel D, bool FullLever, bool Rolling>
    void gather_impl();
    void remove_mobile(const std::vector<char>& drop);

    Particles p_;
    NeighborList nl_;
    ContactParams c_;
    Tube tube_;
    double base_z_ = 0;
    double t_ = 0;
    std::uint64_t steps_ = 0;
    double lift_rim0_ = 0, lift_speed_ = 0, lift_t0_ = 0;
    bool lifting_ = false;
    bool rebuild_needed_ = true;
    std::uint64_t rebuilds_since_sort_ = 0;
    int sort_every_ = 20;
    double gravity_ = g_earth;
    double vmax_ = 0;      ///< bound on relative grain speed this step (m/s)
    bool priming_ = false; ///< gather without the half kick

    // per-pair results of narrow_phase (force on first, torque on first and second)
    // Results of narrow_phase. rf_/rt_ (indexed like NeighborList::rev_pair, zero for pairs
    // without force): the force on the first grain of the pair and the torque on the second;
    // row_f_/row_t_: each mobile grain's share as first grain, summed over its row.
    std::vector<Vec3> rf_, rt_, row_f_, row_t_;
    /// Per-pair constants, computed when the list changes.
    struct PairConst {
        double m_eff; ///< reduced mass as contacts see it (kg)
        double c_n;   ///< normal damping coefficient (kg/s)
        double c_t;   ///< tangential damping coefficient, gamma model (kg/s)
        double mu;    ///< friction (-)
    };
    std::vector<PairConst> pair_const_;
    bool list_changed_ = true;
    StepStats stats_;
    StageTimes times_;
    // [poly] the polyhedra engine (null for spheres); it works on the members above
    std::unique_ptr<PolyEngine> poly_;
    friend class PolyEngine;

public:
    void set_sort_every(int n) { sort_every_ = n; }
    /// Gravitational acceleration along -z (m/s^2); g_earth unless a test changes it.
    void set_gravity(double g) { gravity_ = g; }
    double gravity() const { return gravity_; }
};

template <class F>
void World::remove_mobile_if(F drop) {
    std::vector<char> d(p_.size(), 0);
    for (std::size_t i = 0; i < p_.n_mobile; ++i) d[i] = drop(i) ? 1 : 0;
    remove_mobile(d);
}

} // namespace pilelab::sim

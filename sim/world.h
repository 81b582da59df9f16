// SPDX-License-Identifier: MIT
// The simulation state and one time step. A step is a short list of named stages:
//   kick_drift      first half of velocity Verlet (v += dt/2 a; x += dt v; w += dt/2 alpha)
//   move_walls      tube rim height for a lifting tube
//   broad_phase     rebuild the Verlet list if any grain moved more than the skin allows
//   narrow_phase    pair contacts -> per-pair forces and torques (contact law, history)
//   gather          per-particle sum over its pairs in id order, walls, gravity, and the
//                   second half of velocity Verlet (v += dt/2 a; w += dt/2 alpha)
// Each stage runs the world's ContactPipeline (sim/pipeline.h: one per shape kind, spheres or
// sphero-polyhedra), so the stages are the same for every world. Per-pair results go to
// pair-indexed arrays and are summed per particle in a fixed order, so a run gives bitwise the
// same numbers with any number of OpenMP threads.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/contact_law.h"
#include "sim/neighbor_list.h"
#include "sim/particles.h"
#include "sim/pipeline.h"
#include "sim/types.h"

namespace pilelab::sim {

class PolyContacts; // sim/poly_contacts.h

/// Wall-clock seconds spent in each stage (accumulated).
struct StageTimes {
    double kick_drift = 0, broad_phase = 0, narrow_phase = 0, gather = 0; ///< (s)
    double total() const { return kick_drift + broad_phase + narrow_phase + gather; }
};

class World {
public:
    World();
    /// A world of the given grains; spheres until attach_polyhedra gives it that kind.
    World(Particles particles, const ContactParams& contact, double base_z, double skin,
          double keep_gap);
    World(World&&) noexcept;
    World& operator=(World&&) noexcept;
    ~World();

    /// Makes this a world of sphero-polyhedra (every grain has a shape): its contact pipeline
    /// becomes `contacts` (sim/poly_contacts.h). Call before prime().
    void attach_polyhedra(std::unique_ptr<PolyContacts> contacts);
    /// The polyhedron pipeline (shapes, counters, geometric queries), or nullptr for spheres.
    const PolyContacts* poly() const { return poly_; }
    PolyContacts* poly() { return poly_; }

    /// Advances one time step.
    void step();
    /// Computes forces for the current state (needed once before the first step).
    void prime();

    Particles& particles() { return s_.p; }
    const Particles& particles() const { return s_.p; }
    const NeighborList& neighbors() const { return s_.nl; }
    NeighborList& neighbors() { return s_.nl; }
    /// Everything the stages share (read-only: the pipelines' queries take it).
    const StepState& state() const { return s_; }
    const ContactParams& contact() const { return s_.c; }
    /// Replaces the friction table (between steps; the pair constants are recomputed).
    void set_friction(const FrictionTable& f) {
        s_.c.friction = f;
        s_.params_changed = true;
    }
    Tube& tube() { return s_.tube; }
    const Tube& tube() const { return s_.tube; }
    double base_z() const { return s_.base_z; }
    double time() const { return t_; }
    void set_time(double t) { t_ = t; }
    std::uint64_t step_count() const { return steps_; }
    void set_step_count(std::uint64_t s) { steps_ = s; }
    double dt() const { return s_.c.dt; }
    /// The step of the next step() (s): the run's adaptive step sets it before each step.
    void set_dt(double dt) { s_.c.dt = dt; }
    /// [poly] Upper bound of the squared highest frequency of the contact network at the last
    /// force evaluation (1/s^2; sim/time_step.h); 0 for spheres. Set back on a resume.
    double omega2_bound() const { return s_.omega2_bound; }
    void set_omega2_bound(double w2) { s_.omega2_bound = w2; }
    /// Lift the tube at `speed` from time t_start: rim_z(t) = rim0 + speed (t - t_start).
    void set_tube_lift(double rim0, double speed, double t_start);

    const StepStats& stats() const { return s_.stats; }
    void reset_stats() { s_.stats = {}; }
    const StageTimes& stage_times() const { return times_; }
    void reset_stage_times() { times_ = {}; }
    /// Number of touching grain pairs at the last force evaluation.
    std::uint64_t touching_pairs() const { return contacts_->touching_pairs(s_); }

    /// Energy budget of the mobile grains; elastic = normal springs of touching pairs and walls.
    Energy energy() const { return contacts_->energy(s_); }

    /// Removes mobile grains for which `drop(storage index)` is true (between steps; spheres).
    template <class F>
    void remove_mobile_if(F drop);

    /// Lift parameters (for checkpoints).
    void lift_parameters(bool& lifting, double& rim0, double& speed, double& t0) const {
        lifting = lifting_;
        rim0 = lift_rim0_;
        speed = lift_speed_;
        t0 = lift_t0_;
    }
    /// Every contact with history, canonical order (checkpoints).
    ContactRecords contact_history() const { return contacts_->history(s_); }
    /// Rebuilds the lists for the current positions and installs contact history and step
    /// statistics from a checkpoint; forces f and tq must already be the checkpoint's.
    void restore_contacts(const ContactRecords& contacts, const StepStats& stats);

    void set_sort_every(int n) { s_.sort_every = n; }
    /// Gravitational acceleration along -z (m/s^2); g_earth unless a test changes it.
    void set_gravity(double g) { s_.gravity = g; }
    double gravity() const { return s_.gravity; }

private:
    // the stages of a step, the same for every shape kind
    void kick_drift();
    void move_walls();
    void broad_phase();
    void narrow_phase();
    void gather();

    StepState s_;
    std::unique_ptr<ContactPipeline> contacts_; ///< never null: the grains' shape kind
    PolyContacts* poly_ = nullptr;              ///< contacts_ when it is the polyhedron kind
    double t_ = 0;
    std::uint64_t steps_ = 0;
    double lift_rim0_ = 0, lift_speed_ = 0, lift_t0_ = 0;
    bool lifting_ = false;
    StageTimes times_;
};

template <class F>
void World::remove_mobile_if(F drop) {
    std::vector<char> d(s_.p.size(), 0);
    for (std::size_t i = 0; i < s_.p.n_mobile; ++i) d[i] = drop(i) ? 1 : 0;
    contacts_->remove_mobile(s_, d);
}

} // namespace pilelab::sim

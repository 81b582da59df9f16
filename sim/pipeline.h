// SPDX-License-Identifier: MIT
// The contact pipeline of a World, one per shape kind (sim/README.md, "One contact pipeline").
//
// World keeps the state every stage shares (StepState: grains, walls, contact parameters, the
// bounding-sphere pair list, the step's bounds and counters) and runs the same named stages for
// every world; what a stage does for a kind of grain is that kind's ContactPipeline:
//
//   shape kind    pipeline        contact routines (kind x kind)            history owner
//   sphere        SphereContacts  sphere-sphere, sphere-plane, sphere-tube   pair list, grains
//                                 (cylinder above the rim, rim circle below)
//   polyhedron    PolyContacts    polyhedron-polyhedron (feature pairs),     feature lists,
//                                 vertex-plane, vertex-tube, core-rim        vertex stores
//
// Every contact point of both pipelines goes through the one composed ContactLaw
// (contact_model.h), keeps its history in a ContactStore of the schema declared there, and is
// saved and restored as ContactRecords keyed by (id_a, id_b, feature). make_pipeline picks the
// pipeline from the grains' shape kind.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "sim/contact_law.h"
#include "sim/contact_model.h"
#include "sim/neighbor_list.h"
#include "sim/particles.h"
#include "sim/types.h"

namespace pilelab::sim {

namespace poly {
struct ShapeTable;
}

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
    // contact multiplicity of sphero-polyhedra (0 for spheres)
    std::uint32_t max_springs = 0;      ///< most touching feature springs of one grain pair
    std::uint32_t max_wall_springs = 0; ///< most touching vertex springs of one grain on a wall
};

/// Energy budget (J).
struct Energy {
    double kinetic_translational = 0, kinetic_rotational = 0, gravitational = 0, elastic = 0;
    double total() const {
        return kinetic_translational + kinetic_rotational + gravitational + elastic;
    }
};

/// What the stages of a step share.
struct StepState {
    Particles p;
    NeighborList nl; ///< bounding-sphere Verlet list: the broad phase's candidate pairs
    ContactParams c;
    Tube tube;
    double base_z = 0;        ///< the flat base plane z = base_z (m)
    double gravity = g_earth; ///< along -z (m/s^2)
    double vmax = 0;          ///< bound on the relative speed of two surface points this step (m/s)
    bool rebuild_needed = true;
    bool priming = false;       ///< gather without the half kick
    bool params_changed = true; ///< contact parameters changed since the last narrow phase
    /// [poly] upper bound of the squared highest frequency of the contact network at the last
    /// force evaluation (1/s^2; sim/time_step.h); 0 for spheres
    double omega2_bound = 0;
    int sort_every = 20; ///< every n-th list rebuild re-sorts the grains along the cells
    std::uint64_t rebuilds_since_sort = 0;
    StepStats stats;

    /// Rebuilds the pair list (sorting the grains every sort_every-th time) and clears the flag.
    void rebuild_pair_list() {
        const bool sort =
            sort_every > 0 && rebuilds_since_sort % static_cast<std::uint64_t>(sort_every) == 0;
        nl.rebuild(p, sort);
        ++rebuilds_since_sort;
        rebuild_needed = false;
    }
};

/// Kinetic (translational, rotational) and gravitational energy of the mobile grains; the
/// pipelines add their springs' elastic energy (J).
inline Energy body_energy(const StepState& s) {
    const Particles& p = s.p;
    Energy e;
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
        e.kinetic_translational += 0.5 * p.m[i] * p.v[i].squaredNorm();
        const Vec3 wb = p.q[i].conjugate() * p.w[i];
        e.kinetic_rotational += 0.5 * wb.cwiseProduct(wb).dot(p.inertia[i]);
        e.gravitational += p.m[i] * s.gravity * p.x[i].z();
    }
    return e;
}

/// One shape kind's stages and contact history (see the table above).
class ContactPipeline {
public:
    virtual ~ContactPipeline() = default;

    /// Sizes the per-grain state for the grains of s (once, before prime()).
    virtual void attach(StepState& s) = 0;
    /// First half kick and drift; flags a list rebuild when the lists may be incomplete.
    virtual void kick_drift(StepState& s) = 0;
    /// Candidate pairs (and per-pair feature lists) for the current positions.
    virtual void broad_phase(StepState& s) = 0;
    /// Grain-grain contact points -> forces, per pair.
    virtual void narrow_phase(StepState& s) = 0;
    /// Per grain: pair forces in id order, walls, gravity, second half kick.
    virtual void gather(StepState& s) = 0;
    /// Bound on the relative speed of two surface points (m/s).
    virtual double speed_bound(const StepState& s) const = 0;

    /// Every contact with history, canonical order (checkpoints).
    virtual ContactRecords history(const StepState& s) const = 0;
    /// Rebuilds the lists for the current positions and installs the history.
    virtual void restore(StepState& s, const ContactRecords& h) = 0;

    virtual Energy energy(const StepState& s) const = 0;
    /// Grain pairs touching at the last force evaluation.
    virtual std::uint64_t touching_pairs(const StepState& s) const = 0;
    /// Removes mobile grains flagged in drop (storage index; between steps).
    virtual void remove_mobile(StepState& s, const std::vector<char>& drop) = 0;
};

/// The pipeline of the sphere kind.
std::unique_ptr<ContactPipeline> make_sphere_pipeline();

} // namespace pilelab::sim

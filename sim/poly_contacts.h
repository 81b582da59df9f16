// SPDX-License-Identifier: MIT
// The polyhedron kind's contact pipeline (sim/pipeline.h; sim/README.md, "Polyhedra"): what
// World's stages (kick_drift -> move_walls -> broad_phase -> narrow_phase -> gather) do for
// Voronoi sphero-polyhedra; the geometry comes from sim/poly, the law from contact_model.h.
//
//   kick_drift    v += dt/2 a; x += dt v; body angular momentum L += dt/2 R^T T, free rotation
//                 over dt (sim/rigid_rotation.h); rebuild test of the bounding-sphere list
//   broad_phase   every pair's relative path and the rebuild test of its feature list; world
//                 vertices x + R(q) v_body (poly::WorldFeatures::update, never accumulated); at a
//                 rebuild: the bounding-sphere Verlet list (NeighborList) and
//                 the per-grain-pair feature lists (poly::find_feature_pairs, margin = feature
//                 skin) in CSR form, with the spring history carried by (ids, feature_key)
//   narrow_phase  every listed feature pair: poly::eval_feature_pair, then one spring each
//                 (the ContactLaw of sim/contact_model.h); per grain pair the force on the first
//                 grain and the torques on both go to pair-indexed arrays
//   gather        per grain, pairs summed in stable-id order (as for spheres: bitwise identical
//                 on any number of threads), vertex springs on the base plane and the tube,
//                 gravity, second half kick
//
// Relative path. Any point of A moves relative to any point of B by at most |d(t) - d(t0)| +
// chord_A + chord_B (d = x_A - x_B; chord = 2 r sin(dtheta/2) summed over steps, R_i). Each
// grain pair accumulates A_k, this relative path since the last rebuild, updated whenever the
// pair is visited (and computed for every pair at every step by the broad phase, S_k).
//
// Rebuild rule, per pair. A grain pair's feature list is enumerated at the poses of that moment
// with every feature pair whose gap is below s_f (the feature skin); the pair keeps U_k, a lower
// bound of the gap of every feature pair not listed at the last rebuild (U_k = s_f when
// enumerated), and e_k = x_A - x_B then. Since that rebuild the gap of an unlisted feature pair
// fell by at most N_k = |d - e_k| + R_A + R_B (net displacement, rotation chord paths), so the
// list is complete while U_k - N_k exceeds the contact window margin m: what moves together (a
// flowing column) keeps its lists however far it moves, and contacts that rattle in place do not
// use up their skin. When some pair's allowance U_k - N_k falls to m (or a centre moved beyond
// the bounding-sphere list's allowance) the lists are
// rebuilt: the bounding-sphere list entirely, the feature lists only for new pairs and for
// pairs that used more than refresh_fraction * s_f of their allowance; the other pairs keep
// their lists with their bounds. Which lists exist never changes a force: a step's result is
// the same whatever the skins and the refresh rule, bitwise.
//
// Culling. Each listed feature pair keeps g_f + A_k from its last evaluation, g_f a
// lower bound of its surface gap then (the gap, or the bound of eval_feature_pair's early
// rejection). Its gap now is at least that minus A_k(now), so while it exceeds the window
// margin m (+1e-12 m for rounding) the feature pair cannot touch and is skipped without a
// distance evaluation: exactly what the evaluation would have decided. A feature pair at gap g
// is evaluated about once per g / (relative speed dt) steps (grains flowing together hardly
// count), and a grain pair is skipped on the minimum over its list.
//
// Window margin per pair. A spring that had no force at the last step (no history, so its
// previous force is 0) gets a window force only if its gap is below dt/2 times its estimated
// closing speed (sim/contact_law.h), which is bounded by the pair's speed |v_a - v_b| + (|w_a| +
// |w_b|)(r_a + r_b) + dt/2 |a_a - a_b|. Such springs are culled and passed to the law against
// that bound (+1 %) instead of the run's margin (set by the fastest grain): exactly the springs
// the law would give no force. Springs with history keep the run's margin. Right after the
// release of a Voronoi column (shared faces at a gap of ~0) this halves the evaluations.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "sim/pipeline.h"
#include "sim/poly/contact.h"
#include "sim/poly/shape_table.h"
#include "sim/poly/walls.h"
#include "sim/types.h"

namespace pilelab::sim {

struct PolyParams {
    double feature_skin = 0; ///< s_f: margin of the per-pair feature lists (m)
    /// pairs whose relative path used more than this * s_f of their allowance get new lists at
    /// a rebuild (-); 0 = all
    double refresh_fraction = 0.5;
};

/// Counters of the list maintenance (accumulated until reset_counters()).
struct PolyCounters {
    std::uint64_t rebuilds = 0;         ///< list rebuilds
    std::uint64_t enumerated_pairs = 0; ///< grain pairs whose feature list was enumerated
    std::uint64_t kept_pairs = 0;       ///< grain pairs whose feature list was kept
    std::uint64_t listed_features = 0;  ///< feature pairs listed after the last rebuild
    std::uint64_t evaluated = 0;        ///< feature pairs evaluated (narrow phase)
    std::uint64_t springs = 0;          ///< touching feature springs found (narrow phase)
    std::uint64_t inside_hits = 0; ///< vertex-face pairs proven inside their face (no edge tests)
    std::uint64_t steps = 0;       ///< narrow phases
};

/// Wall-clock seconds per engine stage (accumulated until reset_times()).
struct PolyTimes {
    double integrate = 0; ///< kicks, drift, rotation, rebuild test of the bounding spheres
    double features = 0;  ///< world vertices and face planes, per-pair paths and rebuild test
    double neighbor = 0;  ///< bounding-sphere list (incl. spatial sort)
    double lists = 0;     ///< feature-pair enumeration and history carry-over
    double narrow = 0;    ///< feature pairs: distances and spring law
    double gather = 0;    ///< per-grain sums, walls, gravity (the second kick is in integrate)
    double total() const { return integrate + features + neighbor + lists + narrow + gather; }
};

class PolyContacts final : public ContactPipeline {
public:
    PolyContacts(std::shared_ptr<const poly::ShapeTable> shapes, const PolyParams& params);

    const poly::ShapeTable& shapes() const { return *shapes_; }
    std::shared_ptr<const poly::ShapeTable> shared_shapes() const { return shapes_; }
    const PolyParams& params() const { return prm_; }

    /// Sizes the per-grain state for the world's grains (every grain needs a shape).
    void attach(StepState& w) override;

    // ---- stages (World runs them)
    void kick_drift(StepState& w) override;
    void broad_phase(StepState& w) override;
    void narrow_phase(StepState& w) override;
    void gather(StepState& w) override;
    /// 2 max_i (|v_i| + |w_i| r_i): bound on the relative speed of two surface points (m/s).
    double speed_bound(const StepState& w) const override;

    // ---- history (checkpoints): feature springs keyed (id_a, id_b, feature key), vertex
    // springs (id, wall_body(wall), vertex); the tube's rim spring uses vertex 0's slot
    ContactRecords history(const StepState& w) const override;
    /// Rebuilds all lists for the current poses and installs the history.
    void restore(StepState& w, const ContactRecords& h) override;
    /// Voronoi columns are carved before the run, never trimmed in it: throws.
    void remove_mobile(StepState& w, const std::vector<char>& drop) override;

    // ---- measures
    Energy energy(const StepState& w) const override;
    std::uint64_t touching_pairs(const StepState& w) const override;
    /// Touching springs (delta > 0) of neighbour-list pair k at the last narrow phase.
    std::uint32_t pair_springs(std::size_t k) const { return k < ptouch_.size() ? ptouch_[k] : 0; }
    /// True if the surfaces of the grains of neighbour-list pair k are closer than gap (m).
    bool pair_within(const StepState& w, std::size_t k, double gap) const;
    /// Highest point (m), largest distance from the z axis (m) of grain i (storage index).
    double grain_top(std::size_t i) const;
    double grain_radial_extent(std::size_t i) const;
    /// Farthest point of grain i seen from above along the ray from the axis in direction
    /// (c, s) (unit, horizontal), exact for the rounded shape; -inf if the ray misses it (m).
    double grain_ray_reach(std::size_t i, double c, double s) const;
    const poly::WorldFeatures& features() const { return wf_; }

    /// Loops over fewer grains (grain pairs: 8x) than this run on one thread, where an OpenMP
    /// barrier costs more than the work; results never depend on it (default 384).
    void set_parallel_threshold(std::size_t grains) {
        par_grains_ = static_cast<std::ptrdiff_t>(grains);
    }

    /// Per-pair window margins for springs without history (default on; see the culling
    /// note above): off, every spring uses the run's margin. Results never depend on it.
    void set_pair_margins(bool on) { pair_margins_ = on; }

    /// Skip a face's edge tests for a vertex whose projection is proven still inside it
    /// (poly::InsideCache; default on): off, every edge is tested. Results never depend on it.
    void set_inside_cache(bool on) { inside_cache_ = on; }

    const PolyCounters& counters() const { return cnt_; }
    void reset_counters() { cnt_ = {}; }
    const PolyTimes& times() const { return tm_; }
    void reset_times() { tm_ = {}; }

private:
    void rebuild(StepState& w, bool all);
    void clear_old_lists(); ///< no previous lists: every pair starts without history
    void save_old_lists(const StepState& w);
    void old_lists_from_history(const StepState& w, const ContactRecords& h);
    void build_lists(StepState& w, bool all);
    void size_wall_history(const Particles& p);
    template <class Law>
    void narrow_impl(StepState& w);
    /// The feature pairs of grain pair k (grains a, b; list from f0, blocks from kb0) within
    /// reach: buf[0..m) at list slots idx, `touching` of them overlapping.
    struct SpringSet {
        std::size_t k;
        std::uint32_t a, b, f0, kb0;
        const poly::FeaturePair* buf;
        const std::uint32_t* idx;
        const std::uint64_t* order; ///< (feature key << 32 | r), ascending: the summation order
        std::uint32_t m, touching;
    };
    template <class Law>
    double pair_springs(const Particles& p, const LawParams& sp, const FrictionTable& ftab,
                        const SpringSet& set);
    template <class Law>
    void gather_impl(StepState& w);

    std::shared_ptr<const poly::ShapeTable> shapes_;
    PolyParams prm_;
    poly::WorldFeatures wf_;
    double vmax_ = 0; ///< speed_bound at the last kick (m/s)
    std::ptrdiff_t par_grains_ = 384;
    bool pair_margins_ = true;
    bool inside_cache_ = true;

    bool lists_ready_ = false; ///< the lists were built for these grains
    double umin_ = 0;          ///< min_k U_k at the last rebuild (m)
    double dmax_ = 0;          ///< max_i D_i = |x_i - x_i(last rebuild)| + R_i (m)
    std::vector<double> R_;    ///< rotation chord path since the last rebuild (storage order) (m)
    /// sqrt(1/m + r^2 / I_min) per grain, storage order (kg^-1/2; sim/time_step.h), each gather
    std::vector<double> sw_;

    // per neighbour-list pair k
    std::vector<std::uint32_t> fbeg_;   ///< feature list of pair k: [fbeg_[k], fbeg_[k+1])
    std::vector<Vec3> pf_, ta_, tb_;    ///< force on first, torque on first / second (N, N m)
    std::vector<std::uint8_t> pact_;    ///< 1 = a spring of the pair exerted a force
    std::vector<std::uint16_t> ptouch_; ///< touching springs (delta > 0)
    std::vector<double> pnext_;         ///< lower bound of min_f (gap_f + A_k) (m)
    std::vector<double> pA_;            ///< A_k: relative path at the last visit (m)
    std::vector<double> pU_;            ///< U_k: gap bound of unlisted features, last rebuild (m)
    std::vector<Vec3> pE_;              ///< e_k: x_A - x_B at the last rebuild (m)
    std::vector<Vec3> pd0_;             ///< x_A - x_B at the last visit (m)
    std::vector<double> pr0_;           ///< R_A + R_B at the last visit (m)
    // per listed feature pair
    std::vector<std::uint32_t> fkey_; ///< poly::feature_key
    std::vector<double> fnext_;       ///< gap lower bound + A_k at the last check (m)
    std::vector<double> fin_;         ///< vertex-face: inside bound + A_k (poly::InsideCache)
    ContactStore feat_;          ///< spring history (active: 1 = exerted a force at the last step)
    std::uint32_t max_list_ = 0; ///< longest feature list of a pair
    // per block of block_size (8) consecutive feature pairs of one pair's list
    std::vector<std::uint32_t> bbeg_; ///< blocks of pair k: [bbeg_[k], bbeg_[k+1])
    std::vector<double> bmin_;        ///< smallest fnext_ of the block (m)
    std::vector<std::uint8_t> bact_;  ///< 1 = some feature pair of the block has feat_.active set

    // per-vertex wall history, indexed by stable id: vertices of grain id at wbeg_[id] + v
    std::vector<std::uint32_t> wbeg_;
    ContactStore wbase_, wtube_;                  ///< per vertex: on the base plane, on the tube
    std::vector<std::uint8_t> base_on_, tube_on_; ///< per grain: some vertex has history

    // rebuild scratch (kept to avoid allocations)
    std::vector<std::uint32_t> orow_b_, orow_e_, osecond_, ofbeg_, okey_;
    std::vector<double> onext_, oin_;
    std::vector<double> ids_; ///< R_i at the rebuild, by id
    std::vector<double> opA_, opr0_, opU_;
    std::vector<Vec3> opE_;
    std::vector<double> anow_, nnow_; ///< A_k and N_k of the old pair at the rebuild, per new pair
    std::vector<Vec3> opd0_;
    ContactStore ofeat_;
    std::vector<std::int64_t> old_of_new_; ///< old pair of each new pair (-1 none)
    std::vector<std::int32_t> src_;        ///< -1 = copied, else the enumerating thread
    std::vector<std::uint32_t> soff_, scnt_;
    std::vector<std::vector<std::uint32_t>> tkeys_;
    std::vector<std::vector<double>> tgap_;
    std::vector<std::vector<poly::FeaturePair>> tbuf_;
    std::vector<std::vector<std::uint32_t>> tidx_, tcand_;
    std::vector<std::vector<std::uint64_t>> tkord_;
    std::vector<std::vector<std::uint32_t>> tord_, tpos_; ///< a list's gap order and its inverse
    std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> thist_; ///< (key, old slot)
    /// energy(): one pair's (feature key, elastic energy) terms (capacity kept between calls)
    mutable std::vector<std::pair<std::uint32_t, double>> energy_terms_;

    PolyCounters cnt_;
    PolyTimes tm_;
};

} // namespace pilelab::sim

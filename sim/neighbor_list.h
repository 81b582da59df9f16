// SPDX-License-Identifier: MIT
// Broad phase: a cell list of cubic cells feeding a Verlet pair list with a skin. The cells are
// searched as a dense grid (mobile grains counting-sorted into the box of their cells, positions
// copied in cell order, each pair tested once over a half-shell stencil; the fixed grains in a
// grid of their own, searched from the mobile side), or, when that box would hold more than 16
// cells per grain (a grain thrown far away), as a spatial hash of the same cells, so the cost is
// O(N) however far grains roll. Both give the same list. The list holds every pair (a, b) with
// |x_a - x_b| < r_a + r_b + skin at build time, owned by the particle with the smaller stable id
// and sorted by the partner's id. It is rebuilt when any mobile grain has moved more than
// (skin - keep_gap) / 2, so that every pair closer than keep_gap (surface to surface) is always
// listed. Pairs of two fixed grains are never listed.
//
// Determinism: each row and each reverse row is ordered by stable id, so the gather order of
// forces depends neither on the storage order, the thread count nor on when the list was built.
// Contact history is carried across rebuilds by (id, id) and lives in the list's ContactStore.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "sim/contact_model.h"
#include "sim/particles.h"
#include "sim/types.h"

namespace pilelab::sim {

class NeighborList {
public:
    /// skin: Verlet skin (m); keep_gap: surface gap below which a pair is always listed (m).
    void configure(double skin, double keep_gap);

    /// Rebuilds the list. History of touching pairs is carried over. If `sort` is set the grains
    /// are first re-ordered along the cells (better cache use).
    void rebuild(Particles& p, bool sort);

    /// True once any mobile grain moved more than (skin - keep_gap)/2 since the last build.
    bool needs_rebuild(const Particles& p) const;
    /// Positions of the mobile grains at the last build (same storage order as the grains).
    const std::vector<Vec3>& reference_positions() const { return x_ref_; }
    /// Squared displacement beyond which the list must be rebuilt (m^2).
    double rebuild_displacement2() const {
        const double lim = 0.5 * (skin_ - keep_gap_);
        return lim * lim;
    }

    /// History of the pairs with a force at the last step, keyed (id_a, id_b, 0), canonical
    /// order, for checkpoints.
    ContactRecords history(const Particles& p) const;
    /// Installs history (from a checkpoint, pair rows only) for the pairs of the current list.
    void set_history(const Particles& p, const ContactRecords& h);

    std::size_t size() const { return first.size(); }
    double skin() const { return skin_; }
    double keep_gap() const { return keep_gap_; }
    std::uint64_t builds() const { return builds_; }
    /// false forces the hashed cell search that the list falls back to when the grains' box
    /// holds too many cells for a dense grid (tests compare the two; the lists are equal).
    void set_dense_grid(bool on) { dense_allowed_ = on; }
    /// True if the last build searched a dense cell grid (else the hashed cells).
    bool last_build_dense() const { return last_dense_; }

    // Pair arrays (index k = pair). first[k] has the smaller id.
    std::vector<std::uint32_t> first, second;
    /// Contact history of pair k (the list owns its pairs' history). active: 0 = no force at
    /// the last step, 1 = a force but no overlap at the step point (the contact began or ended
    /// within the step), 2 = overlapping. Unused (no force) for sphero-polyhedra, whose
    /// feature springs PolyContacts owns.
    ContactStore contacts;
    // Per-particle rows: pairs [row_begin[i], row_begin[i+1]) have first == i.
    std::vector<std::uint32_t> row_begin;
    // Reverse rows: rev_pair[rev_begin[i] .. rev_begin[i+1]) are the pairs with second == i,
    // ordered by the id of their first particle.
    std::vector<std::uint32_t> rev_begin, rev_pair;
    /// Position of pair k in rev_pair (rev_pair[rev_slot[k]] == k).
    std::vector<std::uint32_t> rev_slot;

private:
    void extract_history(const Particles& p);
    void sort_along_cells(Particles& p);
    /// Grains of one kind (mobile or fixed) counting-sorted into a dense box of cells (the
    /// cells of bin(), floor(x / cell)), positions and radii copied in cell order.
    struct CellGrid {
        std::int64_t x0 = 0, y0 = 0, z0 = 0; ///< packed coordinates of grid cell 0
        std::int64_t nx = 0, ny = 0, nz = 0;
        std::vector<std::uint32_t> start;     ///< grains of cell c: [start[c], start[c + 1])
        std::vector<std::uint32_t> cell;      ///< grid cell of each grain in cell order
        std::vector<double> x, y, z, r;       ///< grains in cell order
        std::vector<std::uint32_t> index, id; ///< storage index and stable id, cell order
    };
    bool fill_grid(CellGrid& g, const Particles& p, std::size_t g0, std::size_t g1, int pad);
    void bin(const Particles& p);
    void build_hash(const Particles& p);
    void build_pairs(const Particles& p);
    bool build_pairs_dense(const Particles& p);
    void build_pairs_hash(const Particles& p);
    void build_reverse(const Particles& p);
    void apply_history(const Particles& p);

    double skin_ = 0, keep_gap_ = 0, cell_ = 0;
    std::uint64_t builds_ = 0;
    std::vector<Vec3> x_ref_;
    // cell binning scratch
    std::vector<std::uint64_t> key_;
    std::vector<std::uint32_t> bucket_begin_, bucket_items_;
    std::uint64_t hash_mask_ = 0;
    // history carried over a rebuild, indexed by id of the first particle
    std::vector<std::uint32_t> hist_begin_;
    ContactRecords hist_;
    // per-thread row buffers
    std::vector<std::vector<std::uint32_t>> thread_pairs_;
    /// per thread: (fixed owner, mobile partner) pairs found from the mobile side
    std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> thread_fixed_;
    std::vector<std::uint32_t> fixed_begin_; ///< scratch: write positions (rows, cells, history)
    // dense grid search
    bool dense_allowed_ = true, last_dense_ = false;
    CellGrid mobile_grid_, fixed_grid_;
    std::vector<std::uint32_t> grid_scratch_;
    /// per thread: (owner, partner) storage indices of the pairs found, in search order
    std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> thread_found_;
};

} // namespace pilelab::sim

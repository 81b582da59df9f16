// SPDX-License-Identifier: MIT
// Narrow phase between two sphero-polyhedra: the touching feature pairs of the summed
// feature-pair model of MechSys (spheropolyhedra.md 3.3): vertex(A)-face(B), face(A)-vertex(B)
// and edge(A)-edge(B), each pair within R_sA + R_sB an independent spring. A vertex-face pair
// uses the exact distance from the vertex to the face polygon, so a projection outside the face
// falls back to the face's edges, as in MechSys. Vertex-vertex and vertex-edge pairs are not
// listed: edge-edge and that fallback already produce them (with multiplicity, see README).
#pragma once

#include <cstdint>

#include "sim/poly/shape_table.h"
#include "sim/types.h"

namespace pilelab::sim::poly {

enum class PairType : std::uint8_t {
    vertex_face = 0, ///< vertex fa of A against face fb of B
    face_vertex = 1, ///< face fa of A against vertex fb of B
    edge_edge = 2,   ///< edge fa of A against edge fb of B
};
const char* to_string(PairType t);

/// One feature pair. Convention of sim/contact_law.h: the normal points from B to A and the
/// force from the contact law acts on A (B receives the opposite).
struct FeaturePair {
    PairType type = PairType::vertex_face;
    std::uint16_t fa = 0, fb = 0; ///< shape-local feature ids in A and B (see PairType)
    double dist = 0;              ///< distance between the two core features (m)
    double delta = 0;             ///< overlap R_sA + R_sB - dist (m); > 0 when touching
    Vec3 pa = Vec3::Zero();       ///< closest point on A's core feature (m)
    Vec3 pb = Vec3::Zero();       ///< closest point on B's core feature (m)
    Vec3 n = Vec3::UnitZ();       ///< unit normal from B to A: (pa - pb)/dist (-)
    Vec3 c = Vec3::Zero();        ///< contact point on the radical plane of the two feature
                                  ///< spheres: pa - n (R_A^2 - R_B^2 + dist^2)/(2 dist) (m)
};

/// Stable 32-bit key of a feature pair for contact history: type (2 bits), fa and fb (15 bits
/// each; shapes have at most 256 features).
inline std::uint32_t feature_key(PairType t, std::uint16_t fa, std::uint16_t fb) {
    return (static_cast<std::uint32_t>(t) << 30) | (static_cast<std::uint32_t>(fa) << 15) | fb;
}
inline std::uint32_t feature_key(const FeaturePair& p) {
    return feature_key(p.type, p.fa, p.fb);
}

/// Optional counters of the narrow phase (add up over calls; not thread-safe: one per thread).
struct NarrowStats {
    std::uint64_t grain_pairs = 0;   ///< calls
    std::uint64_t sphere_culled = 0; ///< rejected by the bounding spheres of the grains
    std::uint64_t slab_culled = 0;   ///< rejected by the slab test along the centre line
    std::uint64_t candidates = 0;    ///< candidate features kept by the per-feature culls
    std::uint64_t vf_box = 0;        ///< vertex-face pairs passing the box test (both ways)
    std::uint64_t ee_box = 0;        ///< edge-edge pairs passing the box test
    std::uint64_t vf_tests = 0;      ///< exact vertex-face distance evaluations (both ways)
    std::uint64_t ee_tests = 0;      ///< exact edge-edge distance evaluations
    std::uint64_t pairs = 0;         ///< feature pairs reported
};

/// Upper bound on the feature pairs of two shapes: nvA nfB + nfA nvB + neA neB.
inline std::size_t max_feature_pairs(const ShapeRecord& a, const ShapeRecord& b) {
    return std::size_t{a.nv} * b.nf + std::size_t{a.nf} * b.nv + std::size_t{a.ne} * b.ne;
}

/// All feature pairs of grains A and B with dist < R_sA + R_sB + margin (margin >= 0 (m), e.g.
/// the Verlet skin to build per-pair feature lists at a rebuild; 0 for the touching pairs).
/// Writes min(count, cap) pairs to out in a fixed order (vertex-face by A vertex then B face,
/// face-vertex by A face then B vertex, edge-edge by A edge then B edge) and returns the count,
/// so count > cap means the buffer was too small. No allocation.
/// Culling: bounding spheres of the grains; then, in a contact frame aligned with the centre
/// line x_A - x_B, the boxes of the two cores (grown by the reach: a slab along the centre line
/// and two across it) and of every vertex, edge and face (a feature whose box misses the other
/// core's box by more than the reach cannot touch it), the vertex distance to the other core's
/// bounding sphere, and per pair the feature boxes and the face plane distance before the exact
/// distance. Boxes bound the features, so no pair within reach is ever culled.
std::size_t find_feature_pairs(const GrainView& a, const GrainView& b, double margin,
                               FeaturePair* out, std::size_t cap, NarrowStats* stats = nullptr);

/// Exact geometry of one feature pair, touching or not: fills `out` and returns
/// dist < R_sA + R_sB.
bool feature_pair_geometry(const GrainView& a, const GrainView& b, PairType type, std::uint16_t fa,
                           std::uint16_t fb, FeaturePair& out);

/// The per-step path for a feature pair listed at a rebuild (find_feature_pairs with the skin
/// as margin): returns whether it touches (dist < R_sA + R_sB) and fills `out` only then.
/// Rejects by the face plane distance (vertex-face) or the edge midpoint spheres (edge-edge)
/// before the exact distance, as MechSys checks its feature spheres before the distance.
/// `margin` >= 0 (m) widens the test to dist < R_sA + R_sB + margin (out.delta is then negative
/// for pairs that do not touch yet): the engine's window-averaged law needs the pairs that may
/// touch within half a step (sim/contact_law.h). If `dist_lower` is given it receives a lower
/// bound of the core distance dist (m): dist itself when computed, else the bound the early
/// rejection used (distance to the face plane, or between the edges' midpoint spheres).
bool eval_feature_pair(const GrainView& a, const GrainView& b, PairType type, std::uint16_t fa,
                       std::uint16_t fb, FeaturePair& out, double margin = 0.0,
                       double* dist_lower = nullptr);

} // namespace pilelab::sim::poly

// SPDX-License-Identifier: MIT
// The shape table: every sphero-polyhedral shape stored once, in its body frame (centre of mass
// at the origin, principal axes along x, y, z), as flat arrays with per-shape offsets; grains
// index it. WorldFeatures is the engine-side cache of world-frame vertices and face planes,
// recomputed from (x, q) every step as x + R(q) v_body (never accumulated).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "sim/poly/mass.h"
#include "sim/poly/polyhedron.h"
#include "sim/types.h"

namespace pilelab::sim::poly {

/// Most vertices, edges or faces one shape may have (the narrow phase keeps per-call candidate
/// lists and boxes of this size on the stack, about 60 kB; Voronoi cores have at most ~60
/// vertices and ~90 edges).
inline constexpr std::size_t max_shape_features = 256;

/// One shape: offsets into the ShapeTable arrays plus its radii and mass properties.
struct ShapeRecord {
    std::uint32_t v0 = 0, e0 = 0, f0 = 0; ///< first vertex, edge and face in the flat arrays
    std::uint16_t nv = 0, ne = 0, nf = 0; ///< counts
    double sphero_radius = 0;             ///< rounding radius R_s (m)
    double core_radius = 0;               ///< max |v| over the body-frame core vertices (m)
    double bound_radius = 0;              ///< core_radius + R_s: bounding sphere about the COM (m)
    double volume = 0;                    ///< grain volume under the table's mass model (m^3)
    Vec3 inertia_per_density = Vec3::Zero(); ///< principal moments / density (m^5)
};

/// Where a shape added from a polyhedron in some frame ended up: the body frame's origin (the
/// centre of mass) and orientation (body -> input frame) in that input frame.
struct PlacedShape {
    std::uint32_t id = 0;
    Vec3 x = Vec3::Zero();
    Quat q = Quat::Identity();
    MassProperties mass; ///< about the centre of mass, in the input frame's axes
};

class ShapeTable {
public:
    /// Adds a shape whose core is already in its body frame. volume (m^3) and principal
    /// moments per unit density (m^5) are stored as given. Returns the shape id.
    std::uint32_t add_body(const ConvexPolyhedron& body_core, double sphero_radius, double volume,
                           const Vec3& inertia_per_density);
    /// Computes the mass properties of core (+) Ball(R_s) under `model` (MassModel::cell uses
    /// `cell` if given, else the core's planes moved out by R_s), moves the core to the principal
    /// body frame and adds it.
    PlacedShape add(const ConvexPolyhedron& core, double sphero_radius, MassModel model,
                    const ConvexPolyhedron* cell = nullptr);

    std::size_t size() const { return shapes.size(); }
    const ShapeRecord& operator[](std::size_t i) const { return shapes[i]; }
    /// The body-frame core of shape i as a polyhedron (for checks, output, rendering).
    ConvexPolyhedron polyhedron(std::size_t i) const;

    // Flat arrays (read-only for users; indices inside a shape are shape-local).
    std::vector<ShapeRecord> shapes;
    std::vector<Vec3> vert;                              ///< body-frame vertices (m)
    std::vector<std::array<std::uint16_t, 2>> edge_vert; ///< edge endpoints (shape-local)
    std::vector<std::array<std::uint16_t, 2>> edge_face; ///< faces left/right of the edge
    std::vector<double> edge_half;                       ///< half length (m): bounding sphere
    std::vector<std::uint32_t> face_loop; ///< start of each face's loop in `loop` (global)
    std::vector<std::uint16_t> face_nv;   ///< loop length of each face
    std::vector<std::uint16_t> loop;      ///< face loops, CCW from outside (shape-local ids)
    /// 1 / length of the loop edge from loop[k] to the next vertex of its face (1/m; 0 for a
    /// zero-length edge): signed distances from the edge lines (distance.h, point_polygon)
    std::vector<double> loop_inv_len;
    std::vector<Vec3> face_normal;                  ///< body-frame outward unit normals (-)
    std::vector<double> face_offset;                ///< body-frame plane offsets h_f (m)
    std::vector<Vec3> face_centre;                  ///< vertex mean of each loop, body frame (m)
    std::vector<double> face_radius;                ///< max |v - face_centre| over the loop (m)
    std::size_t max_nv = 0, max_ne = 0, max_nf = 0; ///< largest counts of any shape
};

/// World-frame geometry of one grain: views into caller-owned arrays (a WorldFeatures cache or
/// buffers filled by pose_features()).
struct GrainView {
    const ShapeTable* table = nullptr;
    const ShapeRecord* shape = nullptr;
    Vec3 x = Vec3::Zero();     ///< centre of mass (m)
    const Vec3* v = nullptr;   ///< world vertices, shape.nv of them (m)
    const Vec3* n = nullptr;   ///< world outward face normals, shape.nf (-)
    const double* h = nullptr; ///< world face offsets n . x on the face (m)
    const Vec3* fc = nullptr;  ///< world face centres (m); null if the cache has none
};

/// Writes the world-frame features of shape `s` at pose (x, q): v = x + R v_b, n = R n_b,
/// h = h_b + n . x, fc = x + R c_b (skipped if fc is null). Arrays must hold shape.nv /
/// shape.nf entries.
void pose_features(const ShapeTable& t, std::uint32_t s, const Vec3& x, const Quat& q, Vec3* v,
                   Vec3* n, double* h, Vec3* fc);

/// Engine-side cache of the world features of many grains.
class WorldFeatures {
public:
    /// Sizes the cache for grains with the given shape ids (< 0: not a polyhedron, no features).
    /// Without face_centres the views have fc = nullptr (the engine never reads them).
    void assign(const ShapeTable& t, std::span<const std::int32_t> shape, bool face_centres = true);
    /// Recomputes every polyhedral grain's features from its pose (OpenMP over grains; results
    /// do not depend on the thread count).
    void update(std::span<const Vec3> x, std::span<const Quat> q);
    /// View of grain g (valid until the next assign()).
    [[gnu::always_inline]] GrainView view(std::size_t g) const {
        GrainView w;
        w.table = t_;
        if (shape_[g] < 0) return w;
        w.shape = &t_->shapes[static_cast<std::size_t>(shape_[g])];
        w.x = x_[g];
        w.v = v_.data() + vbeg_[g];
        w.n = n_.data() + fbeg_[g];
        w.h = h_.data() + fbeg_[g];
        w.fc = fc_.empty() ? nullptr : fc_.data() + fbeg_[g];
        return w;
    }
    /// First vertex and first face of grain g in the flat world arrays.
    std::uint32_t vertex_begin(std::size_t g) const { return vbeg_[g]; }
    std::uint32_t face_begin(std::size_t g) const { return fbeg_[g]; }
    std::size_t size() const { return shape_.size(); }

private:
    const ShapeTable* t_ = nullptr;
    std::vector<std::int32_t> shape_;
    std::vector<std::uint32_t> vbeg_, fbeg_;
    std::vector<Vec3> x_, v_, n_, fc_;
    std::vector<double> h_;
};

} // namespace pilelab::sim::poly

// SPDX-License-Identifier: MIT
// Triangle meshes of sphero-polyhedra (a convex polyhedron dilated by a sphere of radius R):
// every face moved out by R along its normal, a cylinder strip along every edge and a sphere
// patch at every vertex. Normals are the exact surface normals at the mesh vertices, so the
// interpolated shading of a strip with one segment already looks round; more segments are added
// where R covers enough pixels for the silhouette to show the facets.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "data/vtk_export.h"
#include "render/scene_data.h"

namespace pilelab::render {

/// A vertex as the GPU reads it: body-frame position, packed normal, instance index (20 bytes).
struct MeshVertex {
    float position_m[3];    ///< body frame (m)
    std::uint32_t normal;   ///< GL_INT_2_10_10_10_REV, see pack_normal
    std::uint32_t instance; ///< index into the frame's polyhedron instances
};
static_assert(sizeof(MeshVertex) == 20);

struct Mesh {
    std::vector<MeshVertex> vertices;
    std::vector<std::uint32_t> indices; ///< triangles, counter-clockwise seen from outside
    std::size_t triangle_count() const { return indices.size() / 3; }
    void clear() {
        vertices.clear();
        indices.clear();
    }
};

/// Packs a unit vector into signed 10-bit x, y, z (GL_INT_2_10_10_10_REV, normalised).
std::uint32_t pack_normal(const Eigen::Vector3d& n);
Eigen::Vector3d unpack_normal(std::uint32_t packed);

/// The largest angle (rad) one flat segment may span so that a rounded edge of radius
/// `radius_px` (px on screen) deviates from the true surface by at most `tolerance_px`.
double segment_angle_for(double radius_px, double tolerance_px = 0.35);

/// Appends the surface of shape `s` of `table`, each strip segment spanning at most
/// `max_segment_rad` (pi: one segment per edge, the cheapest mesh), tagged with `instance`.
void append_sphero_polyhedron(const ShapeTable& table, std::size_t s, double max_segment_rad,
                              std::uint32_t instance, Mesh& io_mesh);

/// The sharp polyhedron whose faces are those of shape `s` moved out by its sphero-radius (each
/// vertex moved to the intersection of its offset face planes; least squares where more than
/// three faces meet). It contains the rounded grain and differs from it only at edges and
/// corners: the cheap stand-in for shadow casting (about a third of the triangles).
void append_sharp_polyhedron(const ShapeTable& table, std::size_t s, std::uint32_t instance,
                             Mesh& io_mesh);

/// Every shape of `table` as its rounded surface in double precision, for `pilelab export --vtk
/// --rounded` (data::export_vtk): the mesh of append_sphero_polyhedron (strip segments of at
/// most `max_segment_rad`), positions in the body frame and unit normals.
std::vector<data::BodyMesh> rounded_body_meshes(const ShapeTable& table, double max_segment_rad);

/// A run of indices in a mesh's index buffer.
struct IndexRange {
    std::uint32_t first = 0, count = 0;
};

/// The mesh of many grains: grain k of `shape_of_instance` gets instance index k. Each distinct
/// shape is triangulated once and copied for the grains that share it. `sharp` builds
/// append_sharp_polyhedron meshes instead of the rounded ones. `out_ranges` (if given) receives
/// each instance's run of indices (empty for spheres).
void build_instance_meshes(const ShapeTable& table,
                           const std::vector<std::int32_t>& shape_of_instance,
                           double max_segment_rad, Mesh& out_mesh, bool sharp = false,
                           std::vector<IndexRange>* out_ranges = nullptr);

/// Radii about the body origin (the centre of mass) of shape `s` including its sphero-radius:
/// the largest sphere inside the grain (distance to the nearest face plane + R; 0 if the origin
/// is outside the core) and the smallest sphere around it (farthest vertex + R), both in m.
void shape_radii(const ShapeTable& table, std::size_t s, double& inscribed_m, double& bounding_m);

} // namespace pilelab::render

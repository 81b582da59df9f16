// SPDX-License-Identifier: MIT
// Convex polyhedra with explicit topology, the core of a sphero-polyhedral grain: vertices,
// faces as vertex loops ordered counter-clockwise seen from outside (outward unit normal n_f and
// plane offset h_f with n_f . x = h_f on the face), and unique edges with their two faces.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/types.h"

namespace pilelab::sim::poly {

/// An edge v[0] -> v[1]. f[0] is the face whose CCW loop runs v[0] -> v[1], f[1] the face whose
/// loop runs v[1] -> v[0].
struct Edge {
    std::uint32_t v[2] = {0, 0};
    std::uint32_t f[2] = {0, 0};
};

struct ConvexPolyhedron {
    std::vector<Vec3> vertices;            ///< (m)
    std::vector<std::uint32_t> face_begin; ///< loop of face k: loop[face_begin[k], face_begin[k+1])
    std::vector<std::uint32_t> loop;       ///< vertex indices, CCW seen from outside
    std::vector<Vec3> normal;              ///< outward unit normal per face (-)
    std::vector<double> offset;            ///< plane offset h_f, n_f . x = h_f on face f (m)
    std::vector<Edge> edges;

    std::size_t num_vertices() const { return vertices.size(); }
    std::size_t num_faces() const { return normal.size(); }
    std::size_t num_edges() const { return edges.size(); }
    std::uint32_t face_size(std::size_t f) const { return face_begin[f + 1] - face_begin[f]; }
    const std::uint32_t* face_loop(std::size_t f) const { return loop.data() + face_begin[f]; }
};

/// Builds a polyhedron from vertices and face loops: orients each loop outward (tested against the
/// vertex mean, which is interior for a convex body), takes the normal from `normals` when given
/// (e.g. exact cutting planes) or else by Newell's method, sets h_f as the mean of n_f . v over the
/// loop, and derives the unique edges. Throws std::invalid_argument if the loops do not form a
/// closed 2-manifold of genus 0 (every edge in exactly two faces, V - E + F = 2).
ConvexPolyhedron make_polyhedron(std::vector<Vec3> vertices,
                                 const std::vector<std::vector<std::uint32_t>>& loops,
                                 const std::vector<Vec3>* normals = nullptr);

/// Axis-aligned box of half extents `half` (m) centred at the origin.
ConvexPolyhedron make_box(const Vec3& half);
/// Regular tetrahedron of edge length `edge` (m), centroid at the origin.
ConvexPolyhedron make_regular_tetrahedron(double edge);

/// The image x -> R x + t of a polyhedron (R a rotation).
ConvexPolyhedron transformed(const ConvexPolyhedron& p, const Mat3& R, const Vec3& t);
/// Uniform scaling about the origin by s > 0.
ConvexPolyhedron scaled(const ConvexPolyhedron& p, double s);

/// Result of a consistency check.
struct PolyhedronCheck {
    bool ok = true;
    std::string problem;         ///< first problem found ("" if ok)
    double max_plane_error = 0;  ///< max |n_f . v - h_f| over face vertices (m)
    double max_outside = 0;      ///< max n_f . v - h_f over all vertices and faces (m)
    double min_edge_length = 0;  ///< (m)
    double max_normal_error = 0; ///< max deviation of n_f from the loop's Newell normal (-)
};
/// Checks topology (Euler, two faces per edge, loop orientation) and geometry (planarity and
/// convexity within `tol` (m), unit normals, edges longer than min_edge (m), default tol).
PolyhedronCheck check_polyhedron(const ConvexPolyhedron& p, double tol, double min_edge = -1);

/// Exterior dihedral angle phi_e of each edge, the angle between the two face normals (rad);
/// pi minus the interior dihedral angle.
std::vector<double> exterior_angles(const ConvexPolyhedron& p);
/// Surface area (m^2) and total edge length weighted by exterior angle, sum L_e phi_e (m).
double surface_area(const ConvexPolyhedron& p);
double mean_width_term(const ConvexPolyhedron& p);
/// Largest distance of a vertex from the point c (m).
double max_distance(const ConvexPolyhedron& p, const Vec3& c);
/// Mean of the vertices (an interior point of a convex polyhedron) (m).
Vec3 vertex_mean(const ConvexPolyhedron& p);

} // namespace pilelab::sim::poly

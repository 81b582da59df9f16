// SPDX-License-Identifier: MIT
// Analytic walls against sphero-polyhedra, tested at the grain's world vertices (each with the
// rounding radius R_s): the flat base plane and the inside of a cylinder. For a convex grain
// the lowest point (plane) and the point furthest from the axis (cylinder, distance from a line
// is convex) are always at a vertex, so vertex-only tests are exact (spheropolyhedra.md 6.1,
// 6.2). A face or edge lying on the wall gives one contact per vertex, matching the MechSys
// multiplicity of a face on a plate.
#pragma once

#include <cstdint>

#include "sim/poly/shape_table.h"
#include "sim/types.h"

namespace pilelab::sim::poly {

/// A vertex-wall contact. Convention of sim/contact_law.h with the grain as body i: the normal
/// points from the wall into the grain and the force acts on the grain. No default member
/// initializers on purpose: the engine keeps an uninitialised array of max_shape_features of
/// them per grain and step, and the functions below set every field of what they write.
struct WallContact {
    std::uint16_t vertex; ///< shape-local vertex id (stable key for history)
    double delta;         ///< overlap R_s - distance from the vertex to the wall (m)
    Vec3 n;               ///< unit normal, wall -> grain (-)
    Vec3 point;           ///< contact point, the middle of the overlap: v - n (R_s - delta/2)
};

/// Vertices of grain g within R_s + margin (m) of the plane z = z0 (m), normal +z. Writes
/// min(count, cap) contacts and returns the count (vertex order).
std::size_t base_plane_contacts(const GrainView& g, double z0, double margin, WallContact* out,
                                std::size_t cap);

/// Vertices of a grain inside the vertical cylinder x^2 + y^2 = Rc^2 (axis z through the
/// origin) whose distance from the axis plus R_s exceeds Rc - margin. Only vertices with
/// z >= z_min (m) are tested (the lower rim of a lifted tube; -inf for an infinite tube).
/// Normal -rho/|rho| (inward), rho the radial vector of the vertex.
std::size_t cylinder_contacts(const GrainView& g, double Rc, double z_min, double margin,
                              WallContact* out, std::size_t cap);

/// The lower rim of a lifted tube, the circle x^2 + y^2 = Rc^2 at z = z0, against a grain whose
/// centre is below the rim (above it the grain meets the cylinder: cylinder_contacts, as a
/// sphere's centre decides between the tube and its rim). One contact at the closest points of
/// the circle and the core: the core distance f(theta) of the circle point at azimuth theta is
/// minimised by golden section over the arc that the grain's bounding sphere (+ R_s + margin)
/// can reach (the core distance is convex along a line; over a grain the arc departs from its
/// chord by r^2 / 2 Rc, ~2 % of the grain size at R_i/d = 10), to 1e-9 of the arc. Returns 1
/// (the contact, vertex = 0: the rim spring uses the grain's tube history slot of vertex 0) if
/// the distance is below R_s + margin, else 0. Normal from the circle point to the core.
std::size_t rim_contact(const GrainView& g, double Rc, double z0, double margin, WallContact* out);

/// Distance (m) from point p to the core of grain g (0 inside) and the closest core point q.
double point_core_distance(const GrainView& g, const Vec3& p, Vec3& q);

} // namespace pilelab::sim::poly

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

} // namespace pilelab::sim::poly

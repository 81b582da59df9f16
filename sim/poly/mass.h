// SPDX-License-Identifier: MIT
// Mass properties of polyhedra and sphero-polyhedra by exact integrals, principal axes, and the
// body -> world quaternion of a rotation matrix (Shepperd's method).
#pragma once

#include "sim/poly/polyhedron.h"
#include "sim/types.h"

namespace pilelab::sim::poly {

/// Uniform-density mass properties per unit density. Multiply volume by rho for the mass (kg)
/// and inertia by rho for kg m^2.
struct MassProperties {
    double volume = 0;            ///< (m^3)
    Vec3 centroid = Vec3::Zero(); ///< centre of mass (m)
    Mat3 inertia = Mat3::Zero();  ///< inertia tensor about the centroid per unit density (m^5)
};

/// Which body the mass properties describe (see README "Mass properties").
enum class MassModel {
    /// The exact sphero-polyhedron core (+) Ball(R_s): core, face prisms, edge wedges and vertex
    /// sectors, all integrated in closed form. Default.
    exact,
    /// MechSys' convention for Voronoi grains: the polyhedron whose faces are the core's planes
    /// moved out by R_s, i.e. the un-eroded Voronoi cell (dompargen.h AddVoroCell). The dilated
    /// grain is 0.4 % lighter at R_s/d = 0.05.
    cell,
};

const char* to_string(MassModel m);

/// Exact integrals of a closed, outward-oriented polyhedron: sum over signed tetrahedra
/// (origin, a, b, c) of V_t = a.(b x c)/6, first moment V_t (a+b+c)/4 and second moment
/// V_t/20 [a a^T + b b^T + c c^T + s s^T], s = a+b+c (Mirtich 1996, Eberly; spheropolyhedra.md
/// 2.1), evaluated about the vertex mean for accuracy.
MassProperties polyhedron_mass(const ConvexPolyhedron& p);

/// Exact mass properties of the sphero-polyhedron core (+) Ball(R), R >= 0 (m). The Minkowski
/// sum splits into disjoint pieces: the core; one prism F x [0, R] n_f per face; one cylindrical
/// wedge of radius R and angle phi_e per edge; one spherical cone of radius R over each vertex's
/// normal cone (solid angle Omega_v = the vertex's angle defect). The vertex cones use the
/// closed forms int w dOmega = -1/2 sum_e phi_e u_e and
/// int w w^T dOmega = (Omega I - sum_e tan(phi_e/2) (n_e0 + n_e1) u_e^T)/3 over the edges e at
/// the vertex (u_e the unit edge direction away from it), derived with the divergence theorem.
MassProperties sphero_mass(const ConvexPolyhedron& core, double R);

/// Volume of core (+) Ball(R) by the Steiner formula
/// V' + A' R + (R^2/2) sum_e L_e phi_e + (4/3) pi R^3 (spheropolyhedra.md 2.2) (m^3).
double steiner_volume(const ConvexPolyhedron& core, double R);

/// Principal frame of an inertia tensor: moments ascending, axes as the columns of a proper
/// rotation (det = +1) mapping body to world, and the matching unit quaternion (w >= 0).
struct PrincipalFrame {
    Vec3 moments = Vec3::Zero(); ///< (I1 <= I2 <= I3), same unit as the tensor
    Mat3 axes = Mat3::Identity();
    Quat q = Quat::Identity();
};
PrincipalFrame principal_frame(const Mat3& inertia);

/// Unit quaternion of a proper rotation matrix by Shepperd's method (J. Guidance Control 1978):
/// computes whichever of 4w^2, 4x^2, 4y^2, 4z^2 is largest from the diagonal and the others
/// from off-diagonal sums/differences, so it never divides by a small number (the trace formula
/// of MechSys divides by ~0 near 180 degree rotations). Returns w >= 0.
Quat quat_from_rotation(const Mat3& m);

} // namespace pilelab::sim::poly

// SPDX-License-Identifier: MIT
// Rotation of rigid bodies with principal moments: the symmetric splitting of the free rigid
// body of Dullweber, Leimkuhler and McLachlan (J. Chem. Phys. 107:5840, 1997), in the
// quaternion form of Miller et al.'s NO_SQUISH (J. Chem. Phys. 116:8649, 2002).
//
// The kinetic energy H = sum_k L_k^2 / (2 I_k) (L the body-frame angular momentum) is split into
// its three terms. The flow of H_k is an exact rotation about the body axis e_k at the constant
// rate L_k / I_k: the orientation turns by q <- q (x) (cos phi/2, sin phi/2 e_k) and the
// body-frame L by -phi about e_k (Euler's equations dL/dt = L x w with only w_k nonzero). Each
// sub-flow keeps the world-frame angular momentum R(q) L exactly, so the composition
//     x(tau/2) y(tau/2) z(tau) y(tau/2) x(tau/2)
// is symplectic, time-reversible, second order and conserves the world angular momentum to
// rounding; the energy error of a free asymmetric body stays bounded at O((w tau)^2) with no
// drift (tests/sim/test_poly_engine.cpp measures both). With torques, velocity Verlet wraps it:
// half kick L += (tau/2) R(q)^T T, free rotation over tau, new torque, half kick.
// Quaternions are renormalised after every free rotation. q maps body to world.
#pragma once

#include <cmath>

#include "sim/types.h"

namespace pilelab::sim {

/// Exact flow of H_k = L_k^2 / (2 I_k) over time tau (s): turns q and the body-frame angular
/// momentum L (kg m^2/s) about principal axis k (0, 1, 2). I: principal moments (kg m^2).
inline void rotate_about_principal_axis(int k, double tau, const Vec3& I, Vec3& L, Quat& q) {
    const double phi = tau * L[k] / I[k];
    const int a = (k + 1) % 3, b = (k + 2) % 3;
    const double c = std::cos(phi), s = std::sin(phi);
    const double la = L[a], lb = L[b];
    L[a] = c * la + s * lb; // dL_a/dt = w L_b, dL_b/dt = -w L_a
    L[b] = c * lb - s * la;
    const double ch = std::cos(0.5 * phi), sh = std::sin(0.5 * phi);
    Vec3 e = Vec3::Zero();
    e[k] = sh;
    q = q * Quat(ch, e.x(), e.y(), e.z());
}

/// Free rotation of a rigid body over tau (s) by the symmetric splitting above; q is
/// renormalised.
inline void free_rotation(double tau, const Vec3& I, Vec3& L, Quat& q) {
    const double h = 0.5 * tau;
    rotate_about_principal_axis(0, h, I, L, q);
    rotate_about_principal_axis(1, h, I, L, q);
    rotate_about_principal_axis(2, tau, I, L, q);
    rotate_about_principal_axis(1, h, I, L, q);
    rotate_about_principal_axis(0, h, I, L, q);
    q.normalize();
}

/// Body-frame angular momentum from the world-frame angular velocity w (rad/s).
inline Vec3 body_momentum(const Quat& q, const Vec3& I, const Vec3& w_world) {
    return I.cwiseProduct(q.conjugate() * w_world);
}

/// World-frame angular velocity from the body-frame angular momentum.
inline Vec3 world_velocity(const Quat& q, const Vec3& I, const Vec3& L_body) {
    return q * L_body.cwiseQuotient(I);
}

} // namespace pilelab::sim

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

/// sin and cos of x (rad). A DEM step turns a grain by far less than 1/32 rad (200 rad/s over
/// 5 us is 1e-3): there the Taylor series to x^7 and x^8, whose next terms are below 3e-18 of
/// the result (x^8/9! and x^10/10! at x = 1/32), give them to rounding at a few
/// multiplications instead of a libm call (10 per grain and step were 7 % of a flowing Voronoi
/// column's time). Elsewhere libm. tests/sim/test_poly_engine.cpp compares both with libm.
inline void sin_cos(double x, double& s, double& c) {
    if (std::abs(x) <= 0.03125) {
        const double x2 = x * x;
        s = x * (1.0 - x2 * (1.0 / 6) * (1.0 - x2 * (1.0 / 20) * (1.0 - x2 * (1.0 / 42))));
        c = 1.0 -
            x2 * 0.5 * (1.0 - x2 * (1.0 / 12) * (1.0 - x2 * (1.0 / 30) * (1.0 - x2 * (1.0 / 56))));
    } else {
        s = std::sin(x);
        c = std::cos(x);
    }
}

/// Exact flow of H_k = L_k^2 / (2 I_k) over time tau (s): turns q and the body-frame angular
/// momentum L (kg m^2/s) about principal axis k (0, 1, 2). I: principal moments (kg m^2).
inline void rotate_about_principal_axis(int k, double tau, const Vec3& I, Vec3& L, Quat& q) {
    const double phi = tau * L[k] / I[k];
    const int a = (k + 1) % 3, b = (k + 2) % 3;
    double sh = 0, ch = 1; // of the half angle (the quaternion's); the full angle's from them
    sin_cos(0.5 * phi, sh, ch);
    const double c = 1.0 - 2.0 * sh * sh, s = 2.0 * sh * ch;
    const double la = L[a], lb = L[b];
    L[a] = c * la + s * lb; // dL_a/dt = w L_b, dL_b/dt = -w L_a
    L[b] = c * lb - s * la;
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

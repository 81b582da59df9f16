// SPDX-License-Identifier: MIT
// The contact law of one sphero-polyhedral spring (a touching feature pair between two grains,
// or a vertex against a wall): physics.md 2.2 with exactly the sphere functions of
// sim/contact_law.h (window-averaged spring-dashpot with restitution damping, or the LAMMPS
// gamma form; tangential spring with Coulomb cap).
//
// Multiplicity (MechSys summed feature-pair model, sim/poly/README.md): the N springs a grain
// pair has at one time each use the same K_n, K_t and the pair's reduced mass m_e, so the pair
// acts with N K_n normal stiffness, N c_n damping (c_n = 2 zeta sqrt(K_n m_e)), i.e. a damping
// ratio sqrt(N) zeta. The one place where N enters explicitly is the semi-implicit estimate of
// the dashpot velocity at t_{n+1} (dashpot_velocity): the pair's N springs change the relative
// acceleration together, so it is taken with the mass m_e / N. For N = 1 this is the sphere law;
// for N coincident springs it is the sphere law of one spring N K_n, N c_n, whose dashpot stays
// stable (N c_n dt / m_e > 2 makes the explicit dashpot of each spring alone unstable: zeta =
// 0.59 (e = 0.1) and N = 30 reach that at dt = t_c/55). The continuous model is unchanged.
#pragma once

#include <cmath>

#include "sim/contact_law.h"
#include "sim/settings.h"
#include "sim/types.h"

namespace pilelab::sim {

/// Parameters of one kind of spring (grain-grain or grain-wall).
struct SpringParams {
    double kn = 0;   ///< normal stiffness per spring (N/m)
    double kt = 0;   ///< tangential stiffness per spring (N/m)
    double zeta = 0; ///< damping ratio (restitution model) (-)
    double gn = 0;   ///< gamma model: normal damping rate (1/s)
    double gt = 0;   ///< gamma model: tangential damping rate (1/s)
    double dt = 0;   ///< time step (s)
};

/// What the springs of one grain pair (or of one grain on a wall) share within a step: reduced
/// mass, damping coefficient and the dashpot estimate's mass and denominator (computed once per
/// pair; the same bits as computing them per spring).
struct SpringPair {
    double m_eff = 0;    ///< reduced mass (kg)
    double c_n = 0;      ///< restitution model: 2 zeta sqrt(K_n m_e) (kg/s)
    double m_dash = 0;   ///< m_e / n_springs (kg), the mass of the dashpot estimate
    double dash_den = 1; ///< dashpot_denominator(c_n, m_dash, dt) (-)
};

/// The shared part for m_eff (kg) and n_springs >= 1 springs of this pair acting together.
template <DampingModel D>
inline SpringPair spring_pair(const SpringParams& sp, double m_eff, double n_springs) {
    SpringPair q;
    q.m_eff = m_eff;
    if constexpr (D == DampingModel::restitution) {
        q.c_n = damping_coefficient_restitution(sp.kn, m_eff, sp.zeta);
        q.m_dash = m_eff / n_springs;
        q.dash_den = dashpot_denominator(q.c_n, q.m_dash, sp.dt);
    } else {
        (void)n_springs;
    }
    return q;
}

/// Force on body A of one spring (N) with normal n (B -> A), overlap delta (m; < 0 = a gap that
/// may close within the step window), relative velocity vrel of A's surface point against B's
/// (m/s), the pair's shared constants (spring_pair), the pair's relative normal acceleration a_n
/// from the previous forces (m/s^2) and friction mu. io_xi (m) and io_fprev (N) are the spring's
/// history. Returns false, with no force, when the spring does not touch during the step (the
/// caller clears the history).
template <DampingModel D>
[[gnu::always_inline]] inline bool spring_force(const SpringParams& sp, const Vec3& n, double delta,
                                                const Vec3& vrel, const SpringPair& pq, double a_n,
                                                double mu, Vec3& io_xi, double& io_fprev,
                                                Vec3& out_f) {
    const double vn = vrel.dot(n);
    const Vec3 vt = vrel - vn * n;
    double fn;
    Vec3 ft;
    if constexpr (D == DampingModel::restitution) {
        const double v_est =
            dashpot_velocity_over(vn, a_n, sp.kn, delta, io_fprev, pq.m_dash, sp.dt, pq.dash_den);
        const WindowForce wf = normal_force_window(sp.kn, pq.c_n, delta, v_est, sp.dt);
        if (wf.contact_time <= 0) return false;
        fn = wf.fn;
        ft = tangential_force_spec(io_xi, n, vt, wf.contact_time, sp.kt, mu * std::abs(fn));
    } else {
        (void)a_n;
        if (delta <= 0) return false;
        fn = normal_force(sp.kn, delta, pq.m_eff * sp.gn, vn);
        ft =
            tangential_force_gamma(io_xi, n, vt, sp.dt, sp.kt, pq.m_eff * sp.gt, mu * std::abs(fn));
    }
    io_fprev = fn;
    out_f = fn * n + ft;
    return true;
}

} // namespace pilelab::sim

// SPDX-License-Identifier: MIT
// The contact law of physics.md 2.2 as small stateless functions. The engine owns the per-contact
// history (tangential displacement xi, rolling torque) and passes it in and out.
//
// Conventions: n is the unit normal pointing from body j to body i; delta > 0 the overlap;
// v_rel the velocity of i's surface relative to j's at the contact point; the returned force acts
// on i (j receives the opposite).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "sim/settings.h"
#include "sim/types.h"

namespace pilelab::sim {

/// Friction coefficients of a run, resolved from the species settings.
struct FrictionTable {
    int n_species = 1;
    std::array<std::array<double, 16>, 16> mu{}; ///< grain-grain mu_ij (-)
    std::array<double, 16> mu_base{};            ///< grain-base mu_w (-)
    double mu_tube = 0.4;                        ///< grain-tube (-)
};

/// Builds mu_ij from mu_ii and the rule (physics.md 2.2: harmonic mean unless explicit).
FrictionTable make_friction_table(const GrainSettings& g, double mu_tube);
/// The rule itself, exposed for tests and for calib/.
double mix_friction(double mu_a, double mu_b, FrictionRule rule);

/// Resolved contact parameters of a run (SI).
struct ContactParams {
    double kn = 0;   ///< normal stiffness (N/m)
    double kt = 0;   ///< tangential stiffness (N/m)
    double zeta = 0; ///< damping ratio from restitution: -ln e / sqrt(pi^2 + ln^2 e) (-)
    DampingModel damping = DampingModel::restitution;
    double gamma_n = 0, gamma_t = 0, wall_gamma_n = 0, wall_gamma_t = 0; ///< gamma model (1/s)
    bool lever_full_radius = false;
    RollingModel rolling = RollingModel::none;
    double mu_roll = 0; ///< (-)
    double dt = 0;      ///< time step (s)
    FrictionTable friction;
};

/// Damping ratio zeta(e) of a linear spring-dashpot with restitution e (physics.md 2.2).
inline double damping_ratio(double e) {
    const double l = std::log(e);
    return -l / std::sqrt(pi * pi + l * l);
}

/// Contact duration t_c = pi / sqrt(K_n / m_e) of physics.md 2.2 (undamped) (s).
inline double contact_time(double kn, double m_eff) {
    return pi / std::sqrt(kn / m_eff);
}

/// Normal force magnitude along n (N), positive = repulsive:
/// F_n = K_n delta - c_n v_n with c_n the damping coefficient (kg/s) and v_n = v_rel . n.
inline double normal_force(double kn, double delta, double c_n, double vn) {
    return kn * delta - c_n * vn;
}

/// Normal damping coefficient c_n = m_e gamma_n (kg/s) of physics.md 2.2: with the restitution
/// model gamma_n = 2 zeta sqrt(K_n / m_e), so c_n = 2 zeta sqrt(K_n m_e).
inline double damping_coefficient_restitution(double kn, double m_eff, double zeta) {
    return 2.0 * zeta * std::sqrt(kn * m_eff);
}

/// Velocity-Verlet discretisation of the spring-dashpot (restitution model).
///
/// A contact force evaluated at step n+1 acts on the velocities over the window
/// [t_{n+1} - dt/2, t_{n+1} + dt/2] (two half kicks). The spring-dashpot force jumps at the first
/// and last instant of a contact (the dashpot term does not vanish at delta = 0), so taking it at
/// the step point makes the restitution wrong by 10-30 % at dt = t_c/20, depending on where in a
/// step the contact starts and ends. pilelab instead averages the force of physics.md 2.2 exactly
/// over the part of the window in which the (linearly moving) overlap is positive, with the
/// dashpot velocity estimated at t_{n+1} semi-implicitly. Mid-contact this is the usual force;
/// binary impacts then give the configured e within 1 % at dt = t_c/20 (tests/sim/test_impacts).

/// The factor 1 + c dt / 2m of dashpot_velocity (-), for callers that reuse it over the springs
/// of one pair (the same bits as inside dashpot_velocity).
inline double dashpot_denominator(double c_n, double m_eff, double dt) {
    const double h = 0.5 * dt;
    return 1.0 + h * c_n / m_eff;
}

/// Normal velocity v_n (positive = separating) expected at t_{n+1}, from the half-step value,
/// the pair's previous relative normal acceleration a_n and this contact's own change of force:
/// v (1 + c dt / 2m) = v_half + dt/2 (a_n + (K delta - F_prev) / m). In a static contact
/// (a_n = 0, F_prev = K delta) it is v_half; in a binary impact it is the implicit trapezoid.
inline double dashpot_velocity_over(double vn_half, double a_n, double kn, double delta,
                                    double f_prev, double m_eff, double dt, double denominator) {
    const double h = 0.5 * dt;
    const double spring = kn * (delta > 0 ? delta : 0.0);
    return (vn_half + h * (a_n + (spring - f_prev) / m_eff)) / denominator;
}
inline double dashpot_velocity(double vn_half, double a_n, double kn, double delta, double f_prev,
                               double c_n, double m_eff, double dt) {
    return dashpot_velocity_over(vn_half, a_n, kn, delta, f_prev, m_eff, dt,
                                 dashpot_denominator(c_n, m_eff, dt));
}

/// Result of the window average: the force (N, positive = repulsive) and the time within the
/// window during which the bodies overlap (s; 0 = no contact in this step).
struct WindowForce {
    double fn = 0;
    double contact_time = 0;
};

/// Average of F_n = K delta(s) - c_n v_n over s in [-dt/2, dt/2] where delta(s) = delta - v_n s >
/// 0.
inline WindowForce normal_force_window(double kn, double c_n, double delta, double vn, double dt) {
    const double u = -vn; // d delta / dt
    double lo = -0.5 * dt, hi = 0.5 * dt;
    if (u > 0)
        lo = std::max(lo, -delta / u);
    else if (u < 0)
        hi = std::min(hi, -delta / u);
    else if (delta <= 0)
        return {};
    if (hi <= lo) return {};
    const double len = hi - lo;
    const double impulse = kn * (delta * len + 0.5 * u * (hi * hi - lo * lo)) + c_n * u * len;
    return {impulse / dt, len};
}

/// Tangential spring with Coulomb cap (physics.md 2.2). io_xi is the contact's accumulated
/// tangential displacement: it is first turned into the current tangent plane (projected and
/// rescaled to keep its length), then advanced by vt*dt; the force is -K_t xi, capped at
/// mu|F_n|, in which case xi is truncated to length mu|F_n|/K_t. Returns the force on i.
inline Vec3 tangential_force_spec(Vec3& io_xi, const Vec3& n, const Vec3& vt, double dt, double kt,
                                  double cap) {
    const double len2 = io_xi.squaredNorm();
    if (len2 > 0) {
        Vec3 p = io_xi - io_xi.dot(n) * n;
        const double p2 = p.squaredNorm();
        io_xi = p2 > 0 ? Vec3(p * std::sqrt(len2 / p2)) : Vec3::Zero();
    }
    io_xi += vt * dt;
    Vec3 ft = -kt * io_xi;
    const double f2 = ft.squaredNorm();
    if (f2 > cap * cap) {
        const double s = cap / std::sqrt(f2);
        io_xi *= s;
        ft *= s;
    }
    return ft;
}

/// LAMMPS gran/hooke/history tangential law (for like-for-like peer comparisons): xi advanced
/// then projected (not rescaled), F_t = -(K_t xi + c_t vt) capped at mu|F_n| with xi rescaled
/// so that spring + damper sit on the cap.
inline Vec3 tangential_force_gamma(Vec3& io_xi, const Vec3& n, const Vec3& vt, double dt, double kt,
                                   double c_t, double cap) {
    io_xi += vt * dt;
    const bool had = io_xi.squaredNorm() != 0.0;
    io_xi -= io_xi.dot(n) * n;
    Vec3 ft = -(kt * io_xi + c_t * vt);
    const double f2 = ft.squaredNorm();
    if (f2 > cap * cap) {
        if (had) {
            const double s = cap / std::sqrt(f2);
            const Vec3 dv = (c_t / kt) * vt;
            io_xi = s * (io_xi + dv) - dv;
            ft *= s;
        } else {
            ft.setZero();
        }
    }
    return ft;
}

/// Elastic-plastic rolling spring (Ai et al. 2011, model C without damper): io_mr is the
/// contact's rolling torque (on i). k_r = 2.25 K_n mu_r^2 R*^2, |M_r| <= mu_r R* |F_n|.
inline void rolling_torque(Vec3& io_mr, const Vec3& n, const Vec3& w_rel, double dt, double kn,
                           double mu_r, double r_eff, double fn_abs) {
    Vec3 wr = w_rel - w_rel.dot(n) * n;
    const double kr = 2.25 * kn * mu_r * mu_r * r_eff * r_eff;
    io_mr -= kr * dt * wr;
    const double cap = mu_r * r_eff * fn_abs;
    const double m2 = io_mr.squaredNorm();
    if (m2 > cap * cap) io_mr *= cap / std::sqrt(m2);
}

} // namespace pilelab::sim

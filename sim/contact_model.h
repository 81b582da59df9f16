// SPDX-License-Identifier: MIT
// The contact model of physics.md 2.2, composed once for every contact of a run: grain-grain and
// grain-wall, spheres and sphero-polyhedra (sim/README.md, "One contact pipeline").
//
//   ContactLaw<D, Rolling>  normal spring + damping (window-averaged dashpot with restitution
//                           damping, or the LAMMPS gamma form), tangential spring with Coulomb
//                           cap, optional rolling resistance: the functions of contact_law.h
//   history_schema          the per-contact history the sub-models keep, declared once: stores,
//                           checkpoints and the run file's documentation are built from it
//   ContactStore            per-contact history columns of one owner (a pair list, a feature
//                           list, the grains' wall contacts)
//   ContactRecords          every contact with history, keyed by (id_a, id_b, feature) in
//                           canonical order: what a checkpoint holds
//
// Conventions (as contact_law.h): n points from body b to body a, delta > 0 is an overlap,
// vrel is the velocity of a's surface point relative to b's, the force acts on a.
//
// Multiplicity (MechSys summed feature-pair model, sim/poly/README.md): the N springs a grain
// pair has at one time each use the same K_n, K_t and the pair's reduced mass m_e, so the pair
// acts with N K_n normal stiffness, N c_n damping (c_n = 2 zeta sqrt(K_n m_e)), i.e. a damping
// ratio sqrt(N) zeta. The one place where N enters explicitly is the semi-implicit estimate of
// the dashpot velocity at t_{n+1} (dashpot_velocity): the pair's N springs change the relative
// acceleration together, so it is taken with the mass m_e / N. For N = 1 (spheres, one contact
// point) this is exactly the single-contact law; for N coincident springs it is the law of one
// spring N K_n, N c_n, whose dashpot stays stable (N c_n dt / m_e > 2 makes the explicit dashpot
// of each spring alone unstable: zeta = 0.59 (e = 0.1) and N = 30 reach that at dt = t_c/55).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "sim/contact_law.h"
#include "sim/settings.h"
#include "sim/types.h"

namespace pilelab::sim {

// ------------------------------------------------------------------ history schema

/// One field of the per-contact history.
struct HistoryField {
    const char* name; ///< column name (run files: name + "_" + unit suffix)
    const char* unit; ///< SI unit
    const char* file; ///< dataset name in run files
    int width;        ///< doubles per contact
    const char* doc;  ///< one line
};

/// The history every contact of the model keeps, declared once (as LAMMPS's granular sub-models
/// declare size_history): the tangential spring's displacement, the normal sub-model's force of
/// the last step (the window dashpot's velocity estimate needs it) and the rolling sub-model's
/// torque (zero without rolling resistance).
inline constexpr std::array<HistoryField, 3> history_schema{{
    {"xi", "m", "xi_m", 3, "tangential spring displacement"},
    {"fn", "N", "fn_N", 1, "normal force at the last step"},
    {"mr", "N m", "mr_Nm", 3, "rolling-resistance torque on body a"},
}};
/// Doubles of history per contact (sum of the schema's widths).
inline constexpr std::size_t history_width = 7;

/// A contact's identity: two bodies by stable id and the feature pair that touches. Walls are
/// bodies above every grain id (wall_body); sphere contacts have feature 0; sphero-polyhedra
/// use poly::feature_key for grain pairs and the vertex for vertex-wall springs.
struct ContactKey {
    std::uint32_t id_a = 0, id_b = 0, feature = 0;
    friend bool operator<(const ContactKey& a, const ContactKey& b) {
        if (a.id_a != b.id_a) return a.id_a < b.id_a;
        if (a.id_b != b.id_b) return a.id_b < b.id_b;
        return a.feature < b.feature;
    }
    friend bool operator==(const ContactKey&, const ContactKey&) = default;
};

enum class Wall : std::uint32_t { base = 0, tube = 1 };
/// The body id of a wall in a ContactKey.
constexpr std::uint32_t wall_body(Wall w) {
    return 0xfffffff0u + static_cast<std::uint32_t>(w);
}
constexpr bool is_wall_body(std::uint32_t id) {
    return id >= 0xfffffff0u;
}

/// Makes room for n elements with a quarter to spare. vector::assign(n, value) reallocates to
/// exactly n whenever n exceeds the capacity, so a list whose size wanders up and down by a few
/// pairs got fresh (page-faulting) memory at about every other rebuild; call this first.
template <class V>
void reserve_headroom(V& v, std::size_t n) {
    if (v.capacity() < n) v.reserve(n + n / 4);
}

/// Per-contact history columns of one owner, indexed by the owner's contact slot.
struct ContactStore {
    std::vector<Vec3> xi;             ///< tangential displacement (m)
    std::vector<double> fn;           ///< normal force at the last step (N); 0 = none
    std::vector<Vec3> mr;             ///< rolling torque on body a (N m)
    std::vector<std::uint8_t> active; ///< 0 = no force at the last step (owner may use 1, 2)

    std::size_t size() const { return fn.size(); }
    /// n slots without history.
    void assign(std::size_t n) {
        reserve_headroom(xi, n);
        reserve_headroom(fn, n);
        reserve_headroom(mr, n);
        reserve_headroom(active, n);
        xi.assign(n, Vec3::Zero());
        fn.assign(n, 0.0);
        mr.assign(n, Vec3::Zero());
        active.assign(n, 0);
    }
    /// n slots, the first ones kept, new ones without history.
    void resize(std::size_t n) {
        xi.resize(n, Vec3::Zero());
        fn.resize(n, 0.0);
        mr.resize(n, Vec3::Zero());
        active.resize(n, 0);
    }
    /// Zeroes slot k's history values, not its flag (for owners that keep no flag).
    void clear_values(std::size_t k) {
        xi[k].setZero();
        fn[k] = 0.0;
        mr[k].setZero();
    }
    /// True if slot k holds any history (a zero slot is the same as no history).
    bool has_values(std::size_t k) const {
        return fn[k] != 0.0 || xi[k] != Vec3::Zero() || mr[k] != Vec3::Zero();
    }
    /// Forgets slot k's history.
    void clear(std::size_t k) {
        xi[k].setZero();
        fn[k] = 0.0;
        mr[k].setZero();
        active[k] = 0;
    }
    /// Slot k takes slot ko of `o` (history and flag).
    void copy(std::size_t k, const ContactStore& o, std::size_t ko) {
        xi[k] = o.xi[ko];
        fn[k] = o.fn[ko];
        mr[k] = o.mr[ko];
        active[k] = o.active[ko];
    }
    /// Slot k in schema order (history_width doubles).
    void get(std::size_t k, double* out) const {
        out[0] = xi[k].x(), out[1] = xi[k].y(), out[2] = xi[k].z();
        out[3] = fn[k];
        out[4] = mr[k].x(), out[5] = mr[k].y(), out[6] = mr[k].z();
    }
    void set(std::size_t k, const double* in) {
        xi[k] = Vec3(in[0], in[1], in[2]);
        fn[k] = in[3];
        mr[k] = Vec3(in[4], in[5], in[6]);
    }
    /// Applies a permutation: new slot k holds old slot perm[k] (tmp: scratch).
    template <class Perm>
    void permute(const Perm& perm, ContactStore& tmp) {
        tmp = *this;
        for (std::size_t k = 0; k < perm.size(); ++k) copy(k, tmp, perm[k]);
    }
};

/// Every contact with history (a checkpoint's contacts): keys and schema-ordered values.
struct ContactRecords {
    std::vector<ContactKey> keys;
    std::vector<double> values; ///< keys.size() x history_width, schema order

    std::size_t size() const { return keys.size(); }
    void clear() {
        keys.clear();
        values.clear();
    }
    void add(const ContactKey& key, const ContactStore& s, std::size_t k) {
        keys.push_back(key);
        values.resize(values.size() + history_width);
        s.get(k, values.data() + values.size() - history_width);
    }
    /// Row r into slot k of s (flag set to 1: it had a force when saved).
    void put(std::size_t r, ContactStore& s, std::size_t k) const {
        s.set(k, values.data() + r * history_width);
        s.active[k] = 1;
    }
    /// Canonical order: by (id_a, id_b, feature).
    void sort();
};

// ------------------------------------------------------------------ the composed law

/// Parameters of the law for one kind of contact (grain-grain or grain-wall).
struct LawParams {
    double kn = 0;      ///< normal stiffness per contact point (N/m)
    double kt = 0;      ///< tangential stiffness per contact point (N/m)
    double zeta = 0;    ///< damping ratio (restitution model) (-)
    double gn = 0;      ///< gamma model: normal damping rate (1/s)
    double gt = 0;      ///< gamma model: tangential damping rate (1/s)
    double mu_roll = 0; ///< rolling friction (-)
    double dt = 0;      ///< time step (s)
};
/// The grain-grain (wall = false) or grain-wall parameters of a run.
inline LawParams law_params(const ContactParams& c, bool wall) {
    return {c.kn,
            c.kt,
            c.zeta,
            wall ? c.wall_gamma_n : c.gamma_n,
            wall ? c.wall_gamma_t : c.gamma_t,
            c.mu_roll,
            c.dt};
}

/// What the contact points of one body pair share within a step: reduced mass, damping
/// coefficient and the dashpot estimate's mass and denominator.
struct PairShared {
    double m_eff = 0;    ///< reduced mass (kg)
    double c_n = 0;      ///< normal damping coefficient (kg/s)
    double c_t = 0;      ///< gamma model: tangential damping coefficient (kg/s)
    double m_dash = 0;   ///< m_e / n_springs (kg), the mass of the dashpot estimate
    double dash_den = 1; ///< dashpot_denominator(c_n, m_dash, dt) (-)
};

/// Result of one contact point: normal force (N, positive = repulsive) along n and the
/// tangential force (N) on body a.
struct PointForce {
    double fn = 0;
    Vec3 ft; ///< set by ContactLaw::force
    Vec3 total(const Vec3& n) const { return fn * n + ft; }
};

template <DampingModel D, bool Rolling>
struct ContactLaw {
    static constexpr DampingModel damping = D;
    static constexpr bool rolling = Rolling;

    /// The shared part for a pair of reduced mass m_eff (kg) with n_springs >= 1 points
    /// touching together (1 for spheres).
    static PairShared shared(const LawParams& lp, double m_eff, double n_springs) {
        PairShared q;
        q.m_eff = m_eff;
        if constexpr (D == DampingModel::restitution) {
            q.c_n = damping_coefficient_restitution(lp.kn, m_eff, lp.zeta);
            q.m_dash = m_eff / n_springs;
            q.dash_den = dashpot_denominator(q.c_n, q.m_dash, lp.dt);
        } else {
            (void)n_springs;
            q.c_n = m_eff * lp.gn;
            q.c_t = m_eff * lp.gt;
        }
        return q;
    }

    /// Normal, damping and tangential sub-models at one contact point with normal n, overlap
    /// delta (m; < 0 = a gap that may close within the step window), relative velocity vrel,
    /// the pair's relative normal acceleration a_n from the previous forces (m/s^2; restitution
    /// model only) and friction mu. io_xi, io_fn are the point's history. Returns false, with no
    /// force, when the point does not touch during the step (the owner clears its history).
    [[gnu::always_inline]] static bool force(const LawParams& lp, const Vec3& n, double delta,
                                             const Vec3& vrel, const PairShared& pq, double a_n,
                                             double mu, Vec3& io_xi, double& io_fn,
                                             PointForce& out) {
        const double vn = vrel.dot(n);
        const Vec3 vt = vrel - vn * n;
        if constexpr (D == DampingModel::restitution) {
            const double v_est =
                dashpot_velocity_over(vn, a_n, lp.kn, delta, io_fn, pq.m_dash, lp.dt, pq.dash_den);
            const WindowForce wf = normal_force_window(lp.kn, pq.c_n, delta, v_est, lp.dt);
            if (wf.contact_time <= 0) return false;
            out.fn = wf.fn;
            out.ft =
                tangential_force_spec(io_xi, n, vt, wf.contact_time, lp.kt, mu * std::abs(out.fn));
        } else {
            (void)a_n;
            if (delta <= 0) return false;
            out.fn = normal_force(lp.kn, delta, pq.c_n, vn);
            out.ft =
                tangential_force_gamma(io_xi, n, vt, lp.dt, lp.kt, pq.c_t, mu * std::abs(out.fn));
        }
        io_fn = out.fn;
        return true;
    }

    /// Rolling sub-model: advances the torque io_mr (on a) for the relative angular velocity
    /// w_rel, effective radius r_eff (m) and normal force |fn| (N); no-op without rolling.
    [[gnu::always_inline]] static void roll(const LawParams& lp, Vec3& io_mr, const Vec3& n,
                                            const Vec3& w_rel, double r_eff, double fn_abs) {
        if constexpr (Rolling)
            rolling_torque(io_mr, n, w_rel, lp.dt, lp.kn, lp.mu_roll, r_eff, fn_abs);
        else
            (void)lp, (void)io_mr, (void)n, (void)w_rel, (void)r_eff, (void)fn_abs;
    }
};

/// Calls f.template operator()<Law>() with the ContactLaw of the run's damping and rolling
/// models: the one place where the run-time choice becomes a compile-time law.
template <class F>
decltype(auto) with_contact_law(const ContactParams& c, F&& f) {
    const bool roll = c.rolling == RollingModel::epsd;
    if (c.damping == DampingModel::restitution)
        return roll ? f.template operator()<ContactLaw<DampingModel::restitution, true>>()
                    : f.template operator()<ContactLaw<DampingModel::restitution, false>>();
    return roll ? f.template operator()<ContactLaw<DampingModel::gamma, true>>()
                : f.template operator()<ContactLaw<DampingModel::gamma, false>>();
}

} // namespace pilelab::sim

// SPDX-License-Identifier: MIT
#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <omp.h>

#include "sim/parallel.h"
#include "sim/poly_engine.h" // [poly]

namespace pilelab::sim {
namespace {

/// Scoped accumulation of wall time into one stage counter.
class StageTimer {
public:
    explicit StageTimer(double& acc) : acc_(acc), t0_(omp_get_wtime()) {}
    ~StageTimer() { acc_ += omp_get_wtime() - t0_; }
    StageTimer(const StageTimer&) = delete;
    StageTimer& operator=(const StageTimer&) = delete;

private:
    double& acc_;
    double t0_;
};

/// Friction of a pair: the species matrix between grains, the base friction when one of the
/// two is a fixed base grain (it is the base).
inline double pair_friction(const FrictionTable& ft, const Particles& p, std::uint32_t i,
                            std::uint32_t j) {
    if (j >= p.n_mobile) return ft.mu_base[p.species[i]];
    if (i >= p.n_mobile) return ft.mu_base[p.species[j]];
    return ft.mu[p.species[i]][p.species[j]];
}

} // namespace

// [poly] special members out of line (PolyEngine is complete here)
World::World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;
World::~World() = default;

void World::attach_polyhedra(std::unique_ptr<PolyEngine> engine) {
    if (p_.n_mobile != p_.size())
        throw std::invalid_argument("World: a world of polyhedra has no fixed grains");
    poly_ = std::move(engine);
    poly_->attach(*this);
    rebuild_needed_ = true;
}

void World::restore_contacts(const PolyHistory& h, const StepStats& stats) {
    poly_->restore(*this, h);
    stats_ = stats;
    rebuild_needed_ = false;
}

World::World(Particles particles, const ContactParams& contact, double base_z, double skin,
             double keep_gap)
    : p_(std::move(particles)), c_(contact), base_z_(base_z) {
    const bool infinite_fixed = c_.damping == DampingModel::restitution;
    for (std::size_t i = 0; i < p_.size(); ++i) {
        const bool fixed = i >= p_.n_mobile;
        p_.inv_m_contact[i] = fixed && infinite_fixed ? 0.0 : 1.0 / p_.m[i];
        if (fixed) {
            p_.inv_m[i] = 0.0;
            p_.inv_inertia[i].setZero();
            p_.v[i].setZero();
            p_.w[i].setZero();
        }
    }
    p_.rebuild_index_of_id();
    nl_.configure(skin, keep_gap);
}

void World::set_tube_lift(double rim0, double speed, double t_start) {
    lift_rim0_ = rim0;
    lift_speed_ = speed;
    lift_t0_ = t_start;
    lifting_ = true;
    tube_.velocity = speed;
}

void World::restore_contacts(const std::vector<PairHistory>& pairs, const StepStats& stats) {
    nl_.rebuild(p_, false);
    nl_.set_history(p_, pairs);
    list_changed_ = true;
    stats_ = stats;
    rebuild_needed_ = false;
}

void World::prime() {
    rebuild_needed_ = true;
    double v2max = 0;
    for (std::size_t i = 0; i < p_.n_mobile; ++i) v2max = std::max(v2max, p_.v[i].squaredNorm());
    vmax_ = 2.0 * std::sqrt(v2max);
    if (poly_) vmax_ = poly_->speed_bound(*this); // [poly] rotation moves surface points too
    broad_phase();
    narrow_phase();
    priming_ = true;
    gather();
    priming_ = false;
}

void World::step() {
    kick_drift();
    t_ += c_.dt;
    ++steps_;
    move_walls();
    broad_phase();
    narrow_phase();
    gather(); // includes the second half kick
}

void World::kick_drift() {
    StageTimer st(times_.kick_drift);
    // [poly]
    if (poly_) return poly_->kick_drift(*this);
    const double dt = c_.dt, h = 0.5 * c_.dt;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p_.n_mobile);
    const std::vector<Vec3>& x_ref = nl_.reference_positions();
    const bool have_ref = x_ref.size() == p_.n_mobile;
    const double lim2 = nl_.rebuild_displacement2();
    double v2max = 0;
    int moved = 0;
#pragma omp parallel for schedule(static) reduction(max                                            \
                                                    : v2max) reduction(|                           \
                                                                       : moved)                    \
    num_threads(threads_for(p_.n_mobile))
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        p_.v[i] += (h * p_.inv_m[i]) * p_.f[i];
        p_.x[i] += dt * p_.v[i];
        p_.w[i] += h * p_.tq[i].cwiseProduct(p_.inv_inertia[i]);
        v2max = std::max(v2max, p_.v[i].squaredNorm());
        if (have_ref) moved |= static_cast<int>((p_.x[i] - x_ref[i]).squaredNorm() > lim2);
    }
    vmax_ = 2.0 * std::sqrt(v2max); // bound on the relative speed of two grains
    if (moved || !have_ref) rebuild_needed_ = true;
}

void World::move_walls() {
    if (lifting_) tube_.rim_z = lift_rim0_ + lift_speed_ * (t_ - lift_t0_);
}

void World::broad_phase() {
    StageTimer st(times_.broad_phase);
    // [poly]
    if (poly_) return poly_->broad_phase(*this);
    if (!rebuild_needed_) return; // kick_drift flags grains that moved too far
    const bool sort =
        sort_every_ > 0 && rebuilds_since_sort_ % static_cast<std::uint64_t>(sort_every_) == 0;
    nl_.rebuild(p_, sort);
    list_changed_ = true;
    ++rebuilds_since_sort_;
    rebuild_needed_ = false;
}

void World::narrow_phase() {
    StageTimer st(times_.narrow_phase);
    // [poly]
    if (poly_) return poly_->narrow_phase(*this);
    const bool roll = c_.rolling == RollingModel::epsd;
    if (c_.damping == DampingModel::restitution) {
        if (c_.lever_full_radius)
            roll ? narrow_phase_impl<DampingModel::restitution, true, true>()
                 : narrow_phase_impl<DampingModel::restitution, true, false>();
        else
            roll ? narrow_phase_impl<DampingModel::restitution, false, true>()
                 : narrow_phase_impl<DampingModel::restitution, false, false>();
    } else {
        if (c_.lever_full_radius)
            roll ? narrow_phase_impl<DampingModel::gamma, true, true>()
                 : narrow_phase_impl<DampingModel::gamma, true, false>();
        else
            roll ? narrow_phase_impl<DampingModel::gamma, false, true>()
                 : narrow_phase_impl<DampingModel::gamma, false, false>();
    }
}

void World::gather() {
    StageTimer st(times_.gather);
    // [poly]
    if (poly_) return poly_->gather(*this);
    const bool roll = c_.rolling == RollingModel::epsd;
    if (c_.damping == DampingModel::restitution) {
        if (c_.lever_full_radius)
            roll ? gather_impl<DampingModel::restitution, true, true>()
                 : gather_impl<DampingModel::restitution, true, false>();
        else
            roll ? gather_impl<DampingModel::restitution, false, true>()
                 : gather_impl<DampingModel::restitution, false, false>();
    } else {
        if (c_.lever_full_radius)
            roll ? gather_impl<DampingModel::gamma, true, true>()
                 : gather_impl<DampingModel::gamma, true, false>();
        else
            roll ? gather_impl<DampingModel::gamma, false, true>()
                 : gather_impl<DampingModel::gamma, false, false>();
    }
}

template <DampingModel D, bool FullLever, bool Rolling>
void World::narrow_phase_impl() {
    const std::size_t np = nl_.size();
    const std::size_t n_all = p_.size();
    const std::size_t n_mobile = p_.n_mobile;
    const std::uint32_t* row_begin = nl_.row_begin.data();
    const std::uint32_t* second = nl_.second.data();
    const std::uint32_t* rev_slot = nl_.rev_slot.data();
    const double* r = p_.r.data();
    if (list_changed_) { // a new pair list: constants per pair, empty slots
        pair_const_.resize(np);
        rf_.assign(np, Vec3::Zero());
        rt_.assign(np, Vec3::Zero());
        row_f_.resize(n_mobile);
        row_t_.resize(n_mobile);
        const double* inv_mc = p_.inv_m_contact.data();
        const std::ptrdiff_t na = static_cast<std::ptrdiff_t>(n_all);
#pragma omp parallel for schedule(static) num_threads(threads_for(np))
        for (std::ptrdiff_t a = 0; a < na; ++a)
            for (std::uint32_t k = row_begin[a]; k < row_begin[a + 1]; ++k) {
                const std::uint32_t j = second[k];
                PairConst& pc = pair_const_[k];
                pc.m_eff = 1.0 / (inv_mc[a] + inv_mc[j]);
                pc.c_n = D == DampingModel::restitution
                             ? damping_coefficient_restitution(c_.kn, pc.m_eff, c_.zeta)
                             : pc.m_eff * c_.gamma_n;
                pc.c_t = pc.m_eff * c_.gamma_t;
                pc.mu = pair_friction(c_.friction, p_, static_cast<std::uint32_t>(a), j);
            }
        list_changed_ = false;
    }
    std::uint8_t* active = nl_.active.data();
    const double dt = c_.dt, kn = c_.kn, kt = c_.kt, mu_r = c_.mu_roll;
    Vec3* xi = nl_.xi.data();
    Vec3* mr = nl_.mr.data();
    double* fprev = nl_.fn.data();
    const PairConst* pcs = pair_const_.data();
    const Vec3* x = p_.x.data();
    const Vec3* v = p_.v.data();
    const Vec3* w = p_.w.data();
    const Vec3* f = p_.f.data();
    const double* inv_m = p_.inv_m.data();
    Vec3* rf = rf_.data();
    Vec3* rt = rt_.data();
    // restitution model: pairs approaching within this gap may touch during the step's window
    const double margin = D == DampingModel::restitution ? 1.05 * vmax_ * dt : 0.0;
    double max_ov = 0, max_wall_ov = 0;

    // Rows: grain a and its partners of larger id. The share of grain a is summed here (in
    // partner-id order); the partner's share goes to its slot in the partner's reverse row, so
    // gather reads each grain's contacts contiguously. Rows go to the threads in chunks of 256
    // consecutive rows, handed out dynamically: a touching pair costs several times a listed
    // one, and once the pile rests on a rough base the rows of the fixed grains (all touching)
    // made a static split by pair count 1.6x slower. Each row is summed by one thread in a
    // fixed order, so the results do not depend on the schedule.
    const int nt = threads_for(np);
    const std::ptrdiff_t n_rows = static_cast<std::ptrdiff_t>(n_all);
#pragma omp parallel for schedule(dynamic, 256) num_threads(nt) reduction(max : max_ov, max_wall_ov)
    for (std::ptrdiff_t a = 0; a < n_rows; ++a) {
        Vec3 acc_f = Vec3::Zero(), acc_t = Vec3::Zero();
        const Vec3 xa = x[a], va = v[a], wa = w[a];
        const double ra = r[a];
        const bool a_fixed = static_cast<std::size_t>(a) >= n_mobile;
        for (std::uint32_t k = row_begin[a]; k < row_begin[a + 1]; ++k) {
            const std::uint32_t j = second[k];
            const Vec3 d = xa - x[j];
            const double rsq = d.squaredNorm();
            const double rs = ra + r[j];
            const double reach = rs + margin;
            auto none = [&] { // no force: clear the history and the slot (once)
                if (active[k]) {
                    xi[k].setZero();
                    if constexpr (Rolling) mr[k].setZero();
                    fprev[k] = 0.0;
                    rf[rev_slot[k]].setZero();
                    rt[rev_slot[k]].setZero();
                    active[k] = 0;
                }
            };
            if (rsq >= reach * reach) {
                none();
                continue;
            }
            const PairConst& pc = pcs[k];
            const double dist = std::sqrt(rsq);
            const Vec3 nrm = d * (1.0 / dist);
            const double delta = rs - dist;
            const double dpos = delta > 0 ? delta : 0.0;
            const double ai = FullLever ? ra : ra - 0.5 * dpos;
            const double aj = FullLever ? r[j] : r[j] - 0.5 * dpos;
            const Vec3 vrel = va - v[j] + nrm.cross(ai * wa + aj * w[j]);
            const double vn = vrel.dot(nrm);
            const Vec3 vt = vrel - vn * nrm;
            double fn;
            Vec3 ft;
            if constexpr (D == DampingModel::restitution) {
                const double a_n = (inv_m[a] * f[a] - inv_m[j] * f[j]).dot(nrm);
                const double v_est =
                    dashpot_velocity(vn, a_n, kn, delta, fprev[k], pc.c_n, pc.m_eff, dt);
                const WindowForce wf = normal_force_window(kn, pc.c_n, delta, v_est, dt);
                if (wf.contact_time <= 0) {
                    none();
                    continue;
                }
                fn = wf.fn;
                ft = tangential_force_spec(xi[k], nrm, vt, wf.contact_time, kt,
                                           pc.mu * std::abs(fn));
            } else {
                if (delta <= 0) {
                    none();
                    continue;
                }
                fn = normal_force(kn, delta, pc.c_n, vn);
                ft = tangential_force_gamma(xi[k], nrm, vt, dt, kt, pc.c_t, pc.mu * std::abs(fn));
            }
            fprev[k] = fn;
            // force on a; torques (c - x_a) x F = a_a g and (c - x_j) x (-F) = a_j g with
            // g = -(n x F_t), plus the rolling torque
            const Vec3 F = fn * nrm + ft;
            const Vec3 g = -nrm.cross(ft);
            Vec3 ta = ai * g, tj = aj * g;
            if constexpr (Rolling) {
                const double r_eff = ra * r[j] / rs;
                rolling_torque(mr[k], nrm, wa - w[j], dt, kn, mu_r, r_eff, std::abs(fn));
                ta += mr[k];
                tj -= mr[k];
            }
            acc_f += F;
            acc_t += ta;
            const std::uint32_t s = rev_slot[k];
            rf[s] = F;
            rt[s] = tj;
            active[k] = delta > 0 ? 2 : 1;
            if (a_fixed || j >= n_mobile)
                max_wall_ov = std::max(max_wall_ov, dpos);
            else
                max_ov = std::max(max_ov, dpos);
        }
        if (!a_fixed) {
            row_f_[static_cast<std::size_t>(a)] = acc_f;
            row_t_[static_cast<std::size_t>(a)] = acc_t;
        }
    }
    stats_.max_overlap = std::max(stats_.max_overlap, max_ov);
    stats_.max_wall_overlap = std::max(stats_.max_wall_overlap, max_wall_ov);
}

template <DampingModel D, bool FullLever, bool Rolling>
void World::gather_impl() {
    const double dt = c_.dt, kn = c_.kn, kt = c_.kt, zeta = c_.zeta;
    const double wgn = c_.wall_gamma_n, wgt = c_.wall_gamma_t, mu_r = c_.mu_roll;
    const FrictionTable& ftab = c_.friction;
    const double plane = base_z_;
    const Tube tube = tube_;
    const std::uint32_t* rev_begin = nl_.rev_begin.data();
    const double margin = D == DampingModel::restitution ? 1.05 * vmax_ * 0.5 * dt : 0.0;
    const double h = 0.5 * dt;
    const bool kick = !priming_;
    double max_wall_ov = 0;
    std::uint64_t bad = 0;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p_.n_mobile);

    // One grain against one wall: the grain-grain law with an infinitely heavy, moving wall.
    // Returns false (and clears the history) when there is no contact in this step.
    auto wall = [&](std::ptrdiff_t i, const Vec3& nrm, double delta, const Vec3& v_wall, double mu,
                    Vec3& io_xi, Vec3& io_mr, double& io_fprev, const Vec3& f_old, Vec3& io_f,
                    Vec3& io_t) {
        const double ri = p_.r[i];
        const double dpos = delta > 0 ? delta : 0.0;
        const double a = FullLever ? ri : ri - 0.5 * dpos;
        const Vec3 vrel = p_.v[i] + a * nrm.cross(p_.w[i]) - v_wall;
        const double vn = vrel.dot(nrm);
        const Vec3 vt = vrel - vn * nrm;
        const double m_eff = p_.m[i];
        double fn;
        Vec3 ft;
        if constexpr (D == DampingModel::restitution) {
            const double c_n = damping_coefficient_restitution(kn, m_eff, zeta);
            const double a_n = p_.inv_m[i] * f_old.dot(nrm);
            const double v_est = dashpot_velocity(vn, a_n, kn, delta, io_fprev, c_n, m_eff, dt);
            const WindowForce wf = normal_force_window(kn, c_n, delta, v_est, dt);
            if (wf.contact_time <= 0) return false;
            fn = wf.fn;
            ft = tangential_force_spec(io_xi, nrm, vt, wf.contact_time, kt, mu * std::abs(fn));
        } else {
            if (delta <= 0) return false;
            fn = normal_force(kn, delta, m_eff * wgn, vn);
            ft = tangential_force_gamma(io_xi, nrm, vt, dt, kt, m_eff * wgt, mu * std::abs(fn));
        }
        io_fprev = fn;
        io_f += fn * nrm + ft;
        io_t -= a * nrm.cross(ft);
        if constexpr (Rolling) {
            rolling_torque(io_mr, nrm, p_.w[i], dt, kn, mu_r, ri, std::abs(fn));
            io_t += io_mr;
        } else {
            (void)io_mr;
        }
        return true;
    };
    auto clear = [](Vec3& xi, Vec3& mr, double& fp) {
        xi.setZero();
        mr.setZero();
        fp = 0.0;
    };

#pragma omp parallel for schedule(static) reduction(max : max_wall_ov) reduction(+ : bad)        \
    num_threads(threads_for(p_.n_mobile))
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        Vec3 f = Vec3::Zero(), t = Vec3::Zero();
        // pairs in which i is second (partners with smaller ids), then first: id order
        for (std::uint32_t s = rev_begin[i]; s < rev_begin[i + 1]; ++s) {
            f -= rf_[s];
            t += rt_[s];
        }
        f += row_f_[static_cast<std::size_t>(i)];
        t += row_t_[static_cast<std::size_t>(i)];
        const Vec3& x = p_.x[i];
        const Vec3 f_old = p_.f[i];
        const double ri = p_.r[i];
        const std::uint8_t s = p_.species[i];
        // flat base plane z = plane, normal +z
        const double db = ri - (x.z() - plane);
        if (db > -margin && wall(i, Vec3::UnitZ(), db, Vec3::Zero(), ftab.mu_base[s], p_.xi_base[i],
                                 p_.mr_base[i], p_.fn_base[i], f_old, f, t))
            max_wall_ov = std::max(max_wall_ov, db);
        else
            clear(p_.xi_base[i], p_.mr_base[i], p_.fn_base[i]);
        // tube: the inner cylinder above the rim, the rim circle below it
        bool touching_tube = false;
        if (tube.active) {
            const double rho = std::hypot(x.x(), x.y());
            if (rho > 0) {
                const Vec3 u(x.x() / rho, x.y() / rho, 0.0);
                const Vec3 vw(0.0, 0.0, tube.velocity);
                if (x.z() >= tube.rim_z) {
                    const double dc = rho + ri - tube.radius;
                    if (dc > -margin)
                        touching_tube = wall(i, -u, dc, vw, ftab.mu_tube, p_.xi_tube[i],
                                             p_.mr_tube[i], p_.fn_tube[i], f_old, f, t);
                    if (touching_tube) max_wall_ov = std::max(max_wall_ov, dc);
                } else {
                    const Vec3 rim(tube.radius * u.x(), tube.radius * u.y(), tube.rim_z);
                    const Vec3 dv = x - rim;
                    const double dist = dv.norm();
                    if (dist < ri + margin && dist > 0)
                        touching_tube =
                            wall(i, dv / dist, ri - dist, vw, ftab.mu_tube, p_.xi_tube[i],
                                 p_.mr_tube[i], p_.fn_tube[i], f_old, f, t);
                    if (touching_tube) max_wall_ov = std::max(max_wall_ov, ri - dist);
                }
            }
        }
        if (!touching_tube) clear(p_.xi_tube[i], p_.mr_tube[i], p_.fn_tube[i]);
        f.z() -= p_.m[i] * gravity_;
        p_.f[i] = f;
        p_.tq[i] = t;
        // second half kick of velocity Verlet (not when priming the forces)
        if (kick) {
            p_.v[i] += (h * p_.inv_m[i]) * f;
            p_.w[i] += h * t.cwiseProduct(p_.inv_inertia[i]);
        }
        bad += p_.x[i].allFinite() && p_.v[i].allFinite() && f.allFinite() && t.allFinite() ? 0 : 1;
    }
    stats_.max_wall_overlap = std::max(stats_.max_wall_overlap, max_wall_ov);
    stats_.non_finite += bad;
}

std::uint64_t World::touching_pairs() const {
    if (poly_) return poly_->touching_pairs(); // [poly]
    std::uint64_t c = 0;
    for (std::uint8_t t : nl_.active) c += t == 2 ? 1 : 0;
    return c;
}

Energy World::energy() const {
    // [poly]
    if (poly_) return poly_->energy(*this);
    Energy e;
    for (std::size_t i = 0; i < p_.n_mobile; ++i) {
        e.kinetic_translational += 0.5 * p_.m[i] * p_.v[i].squaredNorm();
        const Vec3 wb = p_.q[i].conjugate() * p_.w[i];
        e.kinetic_rotational += 0.5 * wb.cwiseProduct(wb).dot(p_.inertia[i]);
        e.gravitational += p_.m[i] * gravity_ * p_.x[i].z();
        const double db = p_.r[i] - (p_.x[i].z() - base_z_);
        if (db > 0) e.elastic += 0.5 * c_.kn * db * db + 0.5 * c_.kt * p_.xi_base[i].squaredNorm();
        if (tube_.active) {
            const double dc = std::hypot(p_.x[i].x(), p_.x[i].y()) + p_.r[i] - tube_.radius;
            if (dc > 0 && p_.x[i].z() >= tube_.rim_z)
                e.elastic += 0.5 * c_.kn * dc * dc + 0.5 * c_.kt * p_.xi_tube[i].squaredNorm();
        }
    }
    for (std::size_t k = 0; k < nl_.size(); ++k) {
        const std::uint32_t i = nl_.first[k], j = nl_.second[k];
        const double delta = p_.r[i] + p_.r[j] - (p_.x[i] - p_.x[j]).norm();
        if (delta > 0)
            e.elastic += 0.5 * c_.kn * delta * delta + 0.5 * c_.kt * nl_.xi[k].squaredNorm();
    }
    return e;
}

void World::remove_mobile(const std::vector<char>& drop) {
    if (poly_) // [poly] Voronoi columns are carved before the run, never trimmed in it
        throw std::logic_error("World::remove_mobile: not available for polyhedra");
    std::vector<PairHistory> hist = nl_.history(p_);
    const std::size_t n = p_.size();
    // survivors keep their relative id order; ids are renumbered 0..n'-1
    std::vector<std::int64_t> new_id(n, -1);
    std::vector<std::uint32_t> by_id(n);
    for (std::size_t k = 0; k < n; ++k) by_id[p_.id[k]] = static_cast<std::uint32_t>(k);
    std::uint32_t next = 0;
    for (std::size_t id = 0; id < n; ++id)
        if (!drop[by_id[id]]) new_id[id] = next++;
    Particles q;
    q.resize(next);
    std::size_t out = 0;
    auto copy = [&](std::size_t k) {
        q.x[out] = p_.x[k];
        q.v[out] = p_.v[k];
        q.w[out] = p_.w[k];
        q.f[out] = p_.f[k];
        q.tq[out] = p_.tq[k];
        q.r[out] = p_.r[k];
        q.inv_m[out] = p_.inv_m[k];
        q.inv_m_contact[out] = p_.inv_m_contact[k];
        q.inv_inertia[out] = p_.inv_inertia[k];
        q.q[out] = p_.q[k];
        q.species[out] = p_.species[k];
        q.id[out] = static_cast<std::uint32_t>(new_id[p_.id[k]]);
        q.shape[out] = p_.shape[k];
        q.m[out] = p_.m[k];
        q.inertia[out] = p_.inertia[k];
        q.xi_base[out] = p_.xi_base[k];
        q.xi_tube[out] = p_.xi_tube[k];
        q.mr_base[out] = p_.mr_base[k];
        q.mr_tube[out] = p_.mr_tube[k];
        q.fn_base[out] = p_.fn_base[k];
        q.fn_tube[out] = p_.fn_tube[k];
        ++out;
    };
    std::size_t mobile = 0;
    for (std::size_t k = 0; k < p_.n_mobile; ++k)
        if (!drop[k]) {
            copy(k);
            ++mobile;
        }
    for (std::size_t k = p_.n_mobile; k < n; ++k) copy(k);
    q.n_mobile = mobile;
    q.rebuild_index_of_id();
    std::vector<PairHistory> kept;
    for (auto h : hist)
        if (new_id[h.id_a] >= 0 && new_id[h.id_b] >= 0) {
            h.id_a = static_cast<std::uint32_t>(new_id[h.id_a]);
            h.id_b = static_cast<std::uint32_t>(new_id[h.id_b]);
            kept.push_back(h);
        }
    p_ = std::move(q);
    const double skin = nl_.skin(), gap = nl_.keep_gap();
    nl_ = NeighborList{};
    nl_.configure(skin, gap);
    nl_.rebuild(p_, false);
    nl_.set_history(p_, kept);
    list_changed_ = true;
    rebuild_needed_ = false;
}

} // namespace pilelab::sim

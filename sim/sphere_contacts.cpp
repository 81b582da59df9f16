// SPDX-License-Identifier: MIT
// The sphere kind's pipeline (sim/pipeline.h): the Verlet pair list is the broad phase, a sphere
// pair has one contact point, a sphere on a wall one point per wall (the tube: the inner
// cylinder above the rim, the rim circle below it). Every point goes through the ContactLaw.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/parallel.h"
#include "sim/pipeline.h"
#include "sim/sphere_gamma_avx2.h"

namespace pilelab::sim {
namespace {

/// Friction of a pair: the species matrix between grains, the base friction when one of the
/// two is a fixed base grain (it is the base).
inline double pair_friction(const FrictionTable& ft, const Particles& p, std::uint32_t i,
                            std::uint32_t j) {
    if (j >= p.n_mobile) return ft.mu_base[p.species[i]];
    if (i >= p.n_mobile) return ft.mu_base[p.species[j]];
    return ft.mu[p.species[i]][p.species[j]];
}

/// A force and a torque, padded to 32 bytes each (whole AVX2 stores; the pads stay 0).
struct alignas(32) ForceTorque {
    double f[4];
    double t[4];
    Eigen::Map<const Vec3> force() const { return Eigen::Map<const Vec3>(f); }
    Eigen::Map<const Vec3> torque() const { return Eigen::Map<const Vec3>(t); }
    void set(const Vec3& F, const Vec3& T) {
        f[0] = F.x(), f[1] = F.y(), f[2] = F.z(), f[3] = 0.0;
        t[0] = T.x(), t[1] = T.y(), t[2] = T.z(), t[3] = 0.0;
    }
    void clear() { set(Vec3::Zero(), Vec3::Zero()); }
};
static_assert(sizeof(ForceTorque) == 64 && sizeof(Vec3) == 3 * sizeof(double));

class SphereContacts final : public ContactPipeline {
public:
    void attach(StepState&) override {}
    void kick_drift(StepState& s) override;
    void broad_phase(StepState& s) override;
    void narrow_phase(StepState& s) override {
        with_contact_law(s.c, [&]<class Law>() {
            s.c.lever_full_radius ? narrow<Law, true>(s) : narrow<Law, false>(s);
        });
    }
    void gather(StepState& s) override {
        with_contact_law(s.c, [&]<class Law>() {
            s.c.lever_full_radius ? gather_impl<Law, true>(s) : gather_impl<Law, false>(s);
        });
    }
    double speed_bound(const StepState& s) const override {
        double v2max = 0;
        for (std::size_t i = 0; i < s.p.n_mobile; ++i)
            v2max = std::max(v2max, s.p.v[i].squaredNorm());
        return 2.0 * std::sqrt(v2max);
    }
    ContactRecords history(const StepState& s) const override;
    void restore(StepState& s, const ContactRecords& h) override;
    Energy energy(const StepState& s) const override;
    std::uint64_t touching_pairs(const StepState& s) const override {
        std::uint64_t c = 0;
        for (std::uint8_t t : s.nl.contacts.active) c += t == 2 ? 1 : 0;
        return c;
    }
    void remove_mobile(StepState& s, const std::vector<char>& drop) override;

private:
    template <class Law, bool FullLever>
    void narrow(StepState& s);
    template <bool FullLever>
    void narrow_gamma_avx2(StepState& s);
    template <class Law, bool FullLever>
    void gather_impl(StepState& s);

    // Results of narrow_phase. slot_ (indexed like NeighborList::rev_pair, zero for pairs
    // without force): the force on the first grain of the pair and the torque on the second;
    // row_: each grain's share as first grain, summed over its row (read for mobile grains).
    std::vector<ForceTorque> slot_, row_;
    /// The AVX2 path's candidates (pairs that passed the distance test), written from the
    /// block's first pair index on, so each block of rows has its own range.
    std::vector<std::uint32_t> cand_k_;
    /// Per-pair constants, computed when the list or the parameters change.
    struct PairConst {
        double m_eff; ///< reduced mass as contacts see it (kg)
        double c_n;   ///< normal damping coefficient (kg/s)
        double c_t;   ///< tangential damping coefficient, gamma model (kg/s)
        double mu;    ///< friction (-)
    };
    std::vector<PairConst> pair_const_;
    static_assert(sizeof(PairConst) == 4 * sizeof(double)); // the AVX2 kernel's stride
    bool list_changed_ = true;
};

void SphereContacts::kick_drift(StepState& s) {
    Particles& p = s.p;
    const double dt = s.c.dt, h = 0.5 * s.c.dt;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p.n_mobile);
    const std::vector<Vec3>& x_ref = s.nl.reference_positions();
    const bool have_ref = x_ref.size() == p.n_mobile;
    const double lim2 = s.nl.rebuild_displacement2();
    Vec3* x = p.x.data();
    Vec3* v = p.v.data();
    Vec3* w = p.w.data();
    const Vec3* f = p.f.data();
    const Vec3* tq = p.tq.data();
    const double* inv_m = p.inv_m.data();
    const Vec3* inv_i = p.inv_inertia.data();
    const Vec3* xr = x_ref.data();
    double v2max = 0;
    int moved = 0;
#pragma omp parallel for schedule(static) reduction(max                                            \
                                                    : v2max) reduction(|                           \
                                                                       : moved)                    \
    num_threads(threads_for(p.n_mobile))
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        const Vec3 vi = v[i] + (h * inv_m[i]) * f[i];
        const Vec3 xi = x[i] + dt * vi;
        v[i] = vi;
        x[i] = xi;
        w[i] += h * tq[i].cwiseProduct(inv_i[i]);
        v2max = std::max(v2max, vi.squaredNorm());
        if (have_ref) moved |= static_cast<int>((xi - xr[i]).squaredNorm() > lim2);
    }
    s.vmax = 2.0 * std::sqrt(v2max); // bound on the relative speed of two grains
    if (moved || !have_ref) s.rebuild_needed = true;
}

void SphereContacts::broad_phase(StepState& s) {
    if (!s.rebuild_needed) return; // kick_drift flags grains that moved too far
    s.rebuild_pair_list();
    list_changed_ = true;
}

template <class Law, bool FullLever>
void SphereContacts::narrow(StepState& s) {
    constexpr DampingModel D = Law::damping;
    const Particles& p = s.p;
    NeighborList& nl = s.nl;
    const ContactParams& c = s.c;
    const std::size_t np = nl.size();
    const std::size_t n_all = p.size();
    const std::size_t n_mobile = p.n_mobile;
    const std::uint32_t* row_begin = nl.row_begin.data();
    const std::uint32_t* second = nl.second.data();
    const std::uint32_t* rev_slot = nl.rev_slot.data();
    const double* r = p.r.data();
    const LawParams lp = law_params(c, false);
    if (list_changed_ || s.params_changed) { // constants per pair, empty slots
        pair_const_.resize(np);
        reserve_headroom(slot_, np);
        slot_.assign(np, ForceTorque{});
        row_.assign(n_all, ForceTorque{});
        cand_k_.resize(np + 3); // the kernel stores four at a time
        const double* inv_mc = p.inv_m_contact.data();
        const std::ptrdiff_t na = static_cast<std::ptrdiff_t>(n_all);
#pragma omp parallel for schedule(static) num_threads(threads_for(np))
        for (std::ptrdiff_t a = 0; a < na; ++a)
            for (std::uint32_t k = row_begin[a]; k < row_begin[a + 1]; ++k) {
                const std::uint32_t j = second[k];
                PairConst& pc = pair_const_[k];
                const PairShared sh = Law::shared(lp, 1.0 / (inv_mc[a] + inv_mc[j]), 1.0);
                pc.m_eff = sh.m_eff;
                pc.c_n = sh.c_n;
                pc.c_t = sh.c_t;
                pc.mu = pair_friction(c.friction, p, static_cast<std::uint32_t>(a), j);
            }
        list_changed_ = false;
        s.params_changed = false;
    }
    if constexpr (D == DampingModel::gamma && !Law::rolling) {
        static const bool avx2 = sphere_gamma_avx2_available();
        if (avx2 && use_simd()) return narrow_gamma_avx2<FullLever>(s);
    }
    // raw pointers to the pair history: the uint8_t stores below may alias anything, so the
    // vectors' data pointers are not reloaded from the store in the loop
    ContactStore& hist = nl.contacts;
    std::uint8_t* active = hist.active.data();
    Vec3* xi = hist.xi.data();
    Vec3* mr = hist.mr.data();
    double* fprev = hist.fn.data();
    const double dt = c.dt;
    const PairConst* pcs = pair_const_.data();
    const Vec3* x = p.x.data();
    const Vec3* v = p.v.data();
    const Vec3* w = p.w.data();
    const Vec3* f = p.f.data();
    const double* inv_m = p.inv_m.data();
    ForceTorque* slot = slot_.data();
    ForceTorque* row = row_.data();
    // restitution model: pairs approaching within this gap may touch during the step's window
    const double margin = D == DampingModel::restitution ? 1.05 * s.vmax * dt : 0.0;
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
        const bool a_fixed = static_cast<std::size_t>(a) >= n_mobile;
        const std::uint32_t k0 = row_begin[a], k1 = row_begin[a + 1];
        if (k0 == k1) { // an empty row (most fixed grains deep in the base): nothing to load
            if (!a_fixed) row[a].set(acc_f, acc_t);
            continue;
        }
        auto none = [&](std::uint32_t k) { // no force: clear the history and the slot (once)
            if (active[k]) {
                xi[k].setZero();
                if constexpr (Law::rolling) mr[k].setZero();
                fprev[k] = 0.0;
                active[k] = 0;
                slot[rev_slot[k]].clear();
            }
        };
        // the grain's own x, v and w are read where used (from L1): copies held in registers
        // across the row left too few for the contact law, whose spills then went through
        // the stack (callgrind: 9 % fewer stores in this loop, bitwise the same)
        const Vec3& xa = x[a];
        const Vec3& va = v[a];
        const Vec3& wa = w[a];
        const double ra = r[a];
        for (std::uint32_t k = k0; k < k1; ++k) {
            const std::uint32_t j = second[k];
            const Vec3 d = xa - x[j];
            const double rsq = d.squaredNorm();
            const double rs = ra + r[j];
            const double reach = D == DampingModel::restitution ? rs + margin : rs;
            if (rsq >= reach * reach) {
                none(k);
                continue;
            }
            // the contact point: normal, overlap, lever arms along the normal
            const PairConst& pc = pcs[k];
            const double dist = std::sqrt(rsq);
            const Vec3 nrm = d * (1.0 / dist);
            const double delta = rs - dist;
            const double dpos = delta > 0 ? delta : 0.0;
            const double ai = FullLever ? ra : ra - 0.5 * dpos;
            const double aj = FullLever ? r[j] : r[j] - 0.5 * dpos;
            const Vec3 vrel = va - v[j] + nrm.cross(ai * wa + aj * w[j]);
            const PairShared sh{pc.m_eff, pc.c_n, pc.c_t, pc.m_eff,
                                dashpot_denominator(pc.c_n, pc.m_eff, dt)};
            double a_n = 0;
            if constexpr (D == DampingModel::restitution)
                a_n = (inv_m[a] * f[a] - inv_m[j] * f[j]).dot(nrm);
            PointForce pf;
            if (!Law::force(lp, nrm, delta, vrel, sh, a_n, pc.mu, xi[k], fprev[k], pf)) {
                none(k);
                continue;
            }
            // force on a; torques (c - x_a) x F = a_a g and (c - x_j) x (-F) = a_j g with
            // g = -(n x F_t), plus the rolling torque
            const Vec3 F = pf.total(nrm);
            const Vec3 g = -nrm.cross(pf.ft);
            Vec3 ta = ai * g, tj = aj * g;
            if constexpr (Law::rolling) {
                Law::roll(lp, mr[k], nrm, wa - w[j], ra * r[j] / rs, std::abs(pf.fn));
                ta += mr[k];
                tj -= mr[k];
            }
            acc_f += F;
            acc_t += ta;
            slot[rev_slot[k]].set(F, tj);
            active[k] = delta > 0 ? 2 : 1;
            if (a_fixed || j >= n_mobile)
                max_wall_ov = std::max(max_wall_ov, dpos);
            else
                max_ov = std::max(max_ov, dpos);
        }
        if (!a_fixed) row[a].set(acc_f, acc_t);
    }
    s.stats.max_overlap = std::max(s.stats.max_overlap, max_ov);
    s.stats.max_wall_overlap = std::max(s.stats.max_wall_overlap, max_wall_ov);
}

// The gamma law's narrow phase with the AVX2 kernel, per block of 256 rows: the distance test
// lists the candidate pairs, then the law runs on them four at a time across rows, so the
// lanes are full although a row has 1-3 touching pairs. Each row's sum is still taken in
// partner-id order (the kernel adds lane by lane, in candidate order, into the row's record,
// zeroed first), so the results are the scalar path's bits.
template <bool FullLever>
void SphereContacts::narrow_gamma_avx2(StepState& s) {
    const Particles& p = s.p;
    NeighborList& nl = s.nl;
    const ContactParams& c = s.c;
    const std::size_t np = nl.size();
    const std::size_t n_all = p.size();
    const std::size_t n_mobile = p.n_mobile;
    const LawParams lp = law_params(c, false);
    ContactStore& hist = nl.contacts;
    double max_ov = 0, max_wall_ov = 0;
    constexpr std::ptrdiff_t block = 256;
    const std::ptrdiff_t n_blocks = (static_cast<std::ptrdiff_t>(n_all) + block - 1) / block;
    const int nt = threads_for(np);
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt) reduction(max : max_ov, max_wall_ov)
    for (std::ptrdiff_t blk = 0; blk < n_blocks; ++blk) {
        const std::size_t a0 = static_cast<std::size_t>(blk * block);
        GammaBlock b{a0,
                     std::min(n_all, a0 + static_cast<std::size_t>(block)),
                     nl.row_begin.data(),
                     nl.first.data(),
                     nl.second.data(),
                     nl.rev_slot.data(),
                     p.x.data()->data(),
                     p.v.data()->data(),
                     p.w.data()->data(),
                     p.r.data(),
                     &pair_const_.data()->m_eff,
                     hist.xi.data()->data(),
                     hist.fn.data(),
                     hist.active.data(),
                     slot_.data()->f,
                     row_.data()->f,
                     cand_k_.data(),
                     n_mobile,
                     lp.kn,
                     lp.kt,
                     lp.dt,
                     FullLever,
                     max_ov,
                     max_wall_ov};
        sphere_gamma_avx2(b);
        max_ov = b.max_ov;
        max_wall_ov = b.max_wall_ov;
    }
    s.stats.max_overlap = std::max(s.stats.max_overlap, max_ov);
    s.stats.max_wall_overlap = std::max(s.stats.max_wall_overlap, max_wall_ov);
}

template <class Law, bool FullLever>
void SphereContacts::gather_impl(StepState& s) {
    constexpr DampingModel D = Law::damping;
    Particles& p = s.p;
    const ContactParams& c = s.c;
    const double dt = c.dt;
    const LawParams lp = law_params(c, true);
    const FrictionTable& ftab = c.friction;
    const double plane = s.base_z;
    const Tube tube = s.tube;
    const double grav = s.gravity;
    const std::uint32_t* rev_begin = s.nl.rev_begin.data();
    const double margin = D == DampingModel::restitution ? 1.05 * s.vmax * 0.5 * dt : 0.0;
    const double h = 0.5 * dt;
    const bool kick = !s.priming;
    double max_wall_ov = 0;
    std::uint64_t bad = 0;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p.n_mobile);
    // raw pointers: the stores below (doubles, and the wall stores' uint8_t flags, which may
    // alias anything) would otherwise make GCC reload every vector's data pointer
    const Vec3* x = p.x.data();
    Vec3* v = p.v.data();
    Vec3* w = p.w.data();
    Vec3* fo = p.f.data();
    Vec3* to = p.tq.data();
    const double* r = p.r.data();
    const double* m = p.m.data();
    const double* inv_m = p.inv_m.data();
    const Vec3* inv_i = p.inv_inertia.data();
    const std::uint8_t* species = p.species.data();
    const ForceTorque* slot = slot_.data();
    const ForceTorque* row = row_.data();
    // The wall stores' history, as raw columns. Their flag is 1 while a slot may hold values
    // (set with the values, cleared with them; a checkpoint's put sets it), so a grain away
    // from a wall costs one byte load instead of clearing 7 doubles every step.
    struct WallStore {
        Vec3* xi;
        double* fn;
        Vec3* mr;
        std::uint8_t* active;
        explicit WallStore(ContactStore& st)
            : xi(st.xi.data()), fn(st.fn.data()), mr(st.mr.data()), active(st.active.data()) {}
        void clear(std::size_t k) const {
            if (!active[k]) return;
            xi[k].setZero();
            fn[k] = 0.0;
            mr[k].setZero();
            active[k] = 0;
        }
    };
    const WallStore base(p.base_contact), tube_st(p.tube_contact);

    // One grain against one wall (a contact point with normal nrm, overlap delta): the
    // grain-grain law with an infinitely heavy, moving wall. Clears the history (slot i of
    // store) and returns false when there is no contact in this step.
    auto wall = [&](std::ptrdiff_t i, const Vec3& nrm, double delta, const Vec3& v_wall, double mu,
                    const WallStore& store, const Vec3& f_old, Vec3& io_f, Vec3& io_t) {
        const double ri = r[i];
        const double dpos = delta > 0 ? delta : 0.0;
        const double a = FullLever ? ri : ri - 0.5 * dpos;
        const Vec3 vrel = v[i] + a * nrm.cross(w[i]) - v_wall;
        const PairShared sh = Law::shared(lp, m[i], 1.0);
        const double a_n = D == DampingModel::restitution ? inv_m[i] * f_old.dot(nrm) : 0.0;
        PointForce pf;
        const auto k = static_cast<std::size_t>(i);
        if (!Law::force(lp, nrm, delta, vrel, sh, a_n, mu, store.xi[k], store.fn[k], pf)) {
            store.clear(k); // force() writes no history when it returns false
            return false;
        }
        store.active[k] = 1;
        io_f += pf.total(nrm);
        io_t -= a * nrm.cross(pf.ft);
        if constexpr (Law::rolling) {
            Law::roll(lp, store.mr[k], nrm, w[i], ri, std::abs(pf.fn));
            io_t += store.mr[k];
        }
        return true;
    };

    // Grains in chunks of 256: with AVX2 the contact sums of a chunk are taken first, a
    // 256-bit record at a time (sphere_sums_avx2: the same order, the same bits).
    static const bool avx2 = sphere_gamma_avx2_available();
    const bool simd_sums = avx2 && use_simd();
    constexpr std::ptrdiff_t chunk = 256;
    const std::ptrdiff_t n_chunks = (n + chunk - 1) / chunk;
#pragma omp parallel for schedule(static) reduction(max : max_wall_ov) reduction(+ : bad)        \
    num_threads(threads_for(p.n_mobile))
    for (std::ptrdiff_t ch = 0; ch < n_chunks; ++ch) {
        const std::ptrdiff_t i0 = ch * chunk, i1 = std::min(n, i0 + chunk);
        ForceTorque sums[chunk];
        if (simd_sums)
            sphere_sums_avx2(slot->f, row->f, rev_begin, static_cast<std::size_t>(i0),
                             static_cast<std::size_t>(i1), sums->f);
        for (std::ptrdiff_t i = i0; i < i1; ++i) {
            Vec3 f, t;
            if (simd_sums) {
                f = sums[i - i0].force();
                t = sums[i - i0].torque();
            } else {
                f.setZero();
                t.setZero();
                // pairs in which i is second (partners with smaller ids), then first: id order
                for (std::uint32_t sl = rev_begin[i]; sl < rev_begin[i + 1]; ++sl) {
                    f -= slot[sl].force();
                    t += slot[sl].torque();
                }
                f += row[i].force();
                t += row[i].torque();
            }
            const Vec3 xi = x[i];
            const Vec3 f_old = fo[i];
            const double ri = r[i];
            const std::uint8_t sp = species[i];
            // sphere-plane: the flat base z = plane, normal +z
            const double db = ri - (xi.z() - plane);
            if (db > -margin &&
                wall(i, Vec3::UnitZ(), db, Vec3::Zero(), ftab.mu_base[sp], base, f_old, f, t))
                max_wall_ov = std::max(max_wall_ov, db);
            else
                base.clear(static_cast<std::size_t>(i));
            // sphere-tube: the inner cylinder above the rim, the rim circle below it
            bool touching_tube = false;
            if (tube.active) {
                const double rho = std::hypot(xi.x(), xi.y());
                if (rho > 0) {
                    const Vec3 u(xi.x() / rho, xi.y() / rho, 0.0);
                    const Vec3 vw(0.0, 0.0, tube.velocity);
                    if (xi.z() >= tube.rim_z) {
                        const double dc = rho + ri - tube.radius;
                        if (dc > -margin)
                            touching_tube = wall(i, -u, dc, vw, ftab.mu_tube, tube_st, f_old, f, t);
                        if (touching_tube) max_wall_ov = std::max(max_wall_ov, dc);
                    } else {
                        const Vec3 rim(tube.radius * u.x(), tube.radius * u.y(), tube.rim_z);
                        const Vec3 dv = xi - rim;
                        const double dist = dv.norm();
                        if (dist < ri + margin && dist > 0)
                            touching_tube = wall(i, dv / dist, ri - dist, vw, ftab.mu_tube, tube_st,
                                                 f_old, f, t);
                        if (touching_tube) max_wall_ov = std::max(max_wall_ov, ri - dist);
                    }
                }
            }
            if (!touching_tube) tube_st.clear(static_cast<std::size_t>(i));
            f.z() -= m[i] * grav;
            fo[i] = f;
            to[i] = t;
            // second half kick of velocity Verlet (not when priming the forces)
            if (kick) {
                v[i] += (h * inv_m[i]) * f;
                w[i] += h * t.cwiseProduct(inv_i[i]);
            }
            // a - a is +0 for a finite a and NaN for inf or NaN, and NaN survives the sum: the sum
            // is 0 exactly when all twelve numbers are finite
            const Vec3 vi = v[i];
            const Vec3 z = (xi - xi) + (vi - vi) + (f - f) + (t - t);
            bad += z.x() + z.y() + z.z() == 0.0 ? 0 : 1;
        }
    }
    s.stats.max_wall_overlap = std::max(s.stats.max_wall_overlap, max_wall_ov);
    s.stats.non_finite += bad;
}

ContactRecords SphereContacts::history(const StepState& s) const {
    const Particles& p = s.p;
    ContactRecords h = s.nl.history(p);
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
        // a wall slot's flag only says it may hold values: a slot of zeros is no history
        if (p.base_contact.has_values(i))
            h.add({p.id[i], wall_body(Wall::base), 0}, p.base_contact, i);
        if (p.tube_contact.has_values(i))
            h.add({p.id[i], wall_body(Wall::tube), 0}, p.tube_contact, i);
    }
    h.sort();
    return h;
}

void SphereContacts::restore(StepState& s, const ContactRecords& h) {
    Particles& p = s.p;
    p.base_contact.assign(p.size());
    p.tube_contact.assign(p.size());
    for (std::size_t r = 0; r < h.size(); ++r) {
        const ContactKey& k = h.keys[r];
        if (k.id_a >= p.size() || (!is_wall_body(k.id_b) && k.id_b >= p.size()))
            throw std::invalid_argument("checkpoint: a contact names a grain id out of range");
        if (k.id_b == wall_body(Wall::base)) h.put(r, p.base_contact, p.index_of_id[k.id_a]);
        if (k.id_b == wall_body(Wall::tube)) h.put(r, p.tube_contact, p.index_of_id[k.id_a]);
    }
    s.nl.rebuild(p, false);
    s.nl.set_history(p, h);
    list_changed_ = true;
}

Energy SphereContacts::energy(const StepState& s) const {
    const Particles& p = s.p;
    const ContactParams& c = s.c;
    Energy e = body_energy(s);
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
        const double db = p.r[i] - (p.x[i].z() - s.base_z);
        if (db > 0)
            e.elastic += 0.5 * c.kn * db * db + 0.5 * c.kt * p.base_contact.xi[i].squaredNorm();
        if (s.tube.active) {
            const double dc = std::hypot(p.x[i].x(), p.x[i].y()) + p.r[i] - s.tube.radius;
            if (dc > 0 && p.x[i].z() >= s.tube.rim_z)
                e.elastic += 0.5 * c.kn * dc * dc + 0.5 * c.kt * p.tube_contact.xi[i].squaredNorm();
        }
    }
    const NeighborList& nl = s.nl;
    for (std::size_t k = 0; k < nl.size(); ++k) {
        const std::uint32_t i = nl.first[k], j = nl.second[k];
        const double delta = p.r[i] + p.r[j] - (p.x[i] - p.x[j]).norm();
        if (delta > 0)
            e.elastic += 0.5 * c.kn * delta * delta + 0.5 * c.kt * nl.contacts.xi[k].squaredNorm();
    }
    return e;
}

void SphereContacts::remove_mobile(StepState& s, const std::vector<char>& drop) {
    Particles& p0 = s.p;
    ContactRecords hist = s.nl.history(p0);
    const std::size_t n = p0.size();
    // survivors keep their relative id order; ids are renumbered 0..n'-1
    std::vector<std::int64_t> new_id(n, -1);
    std::vector<std::uint32_t> by_id(n);
    for (std::size_t k = 0; k < n; ++k) by_id[p0.id[k]] = static_cast<std::uint32_t>(k);
    std::uint32_t next = 0;
    for (std::size_t id = 0; id < n; ++id)
        if (!drop[by_id[id]]) new_id[id] = next++;
    Particles q;
    q.resize(next);
    std::size_t out = 0;
    auto copy = [&](std::size_t k) {
        q.x[out] = p0.x[k];
        q.v[out] = p0.v[k];
        q.w[out] = p0.w[k];
        q.f[out] = p0.f[k];
        q.tq[out] = p0.tq[k];
        q.r[out] = p0.r[k];
        q.inv_m[out] = p0.inv_m[k];
        q.inv_m_contact[out] = p0.inv_m_contact[k];
        q.inv_inertia[out] = p0.inv_inertia[k];
        q.q[out] = p0.q[k];
        q.species[out] = p0.species[k];
        q.id[out] = static_cast<std::uint32_t>(new_id[p0.id[k]]);
        q.shape[out] = p0.shape[k];
        q.m[out] = p0.m[k];
        q.inertia[out] = p0.inertia[k];
        q.base_contact.copy(out, p0.base_contact, k);
        q.tube_contact.copy(out, p0.tube_contact, k);
        ++out;
    };
    std::size_t mobile = 0;
    for (std::size_t k = 0; k < p0.n_mobile; ++k)
        if (!drop[k]) {
            copy(k);
            ++mobile;
        }
    for (std::size_t k = p0.n_mobile; k < n; ++k) copy(k);
    q.n_mobile = mobile;
    q.rebuild_index_of_id();
    ContactRecords kept;
    for (std::size_t r = 0; r < hist.size(); ++r) {
        const ContactKey& key = hist.keys[r];
        if (new_id[key.id_a] < 0 || new_id[key.id_b] < 0) continue;
        kept.keys.push_back({static_cast<std::uint32_t>(new_id[key.id_a]),
                             static_cast<std::uint32_t>(new_id[key.id_b]), key.feature});
        kept.values.insert(
            kept.values.end(), hist.values.begin() + static_cast<std::ptrdiff_t>(r * history_width),
            hist.values.begin() + static_cast<std::ptrdiff_t>((r + 1) * history_width));
    }
    p0 = std::move(q);
    const double skin = s.nl.skin(), gap = s.nl.keep_gap();
    s.nl = NeighborList{};
    s.nl.configure(skin, gap);
    s.nl.rebuild(p0, false);
    s.nl.set_history(p0, kept);
    list_changed_ = true;
    s.rebuild_needed = false;
}

} // namespace

bool sphere_gamma_avx2_available() {
    return __builtin_cpu_supports("avx2");
}

bool& use_simd() {
    static bool on = true;
    return on;
}

std::unique_ptr<ContactPipeline> make_sphere_pipeline() {
    return std::make_unique<SphereContacts>();
}

} // namespace pilelab::sim

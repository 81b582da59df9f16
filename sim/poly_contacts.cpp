// SPDX-License-Identifier: MIT
#include "sim/poly_contacts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <omp.h>

#include "sim/parallel.h"
#include "sim/poly/eval.h"
#include "sim/rigid_rotation.h"

namespace pilelab::sim {
namespace {

using poly::FeaturePair;
using poly::GrainView;
using poly::PairType;
using poly::WallContact;

inline PairType key_type(std::uint32_t k) {
    return static_cast<PairType>(k >> 30);
}
inline std::uint16_t key_fa(std::uint32_t k) {
    return static_cast<std::uint16_t>((k >> 15) & 0x7fffu);
}
inline std::uint16_t key_fb(std::uint32_t k) {
    return static_cast<std::uint16_t>(k & 0x7fffu);
}

/// Window margin of the grain-grain springs: pairs approaching at up to vmax may touch within
/// half a step on either side (as the sphere narrow phase, 5 % spare) (m).
inline double window_margin(double vmax, double dt) {
    return 1.05 * vmax * dt;
}

/// Window margin of the springs of grains a, b that had no force at the last step (m): such a
/// spring's window force (sim/contact_law.h) is non-zero only if its gap is below dt/2 times the
/// estimated closing speed v_est = (v_n + dt/2 a_n) / (1 + c dt/2m) (f_prev = 0), and
/// |v_n| <= |v_a - v_b| + (|w_a| + |w_b|) (r_a + r_b) at any contact point (within r_a + r_b
/// of both centres), |a_n| <= |a_a - a_b| (the previous forces). 1 % spare for rounding. Slow
/// pairs in a packing of fast grains thus skip the gaps that the run's margin would test.
inline double pair_margin(const Particles& p, std::uint32_t a, std::uint32_t b, double dt) {
    const double h = 0.5 * dt;
    const double v = (p.v[a] - p.v[b]).norm() +
                     (p.w[a].norm() + p.w[b].norm()) * (p.r[a] + p.r[b]) +
                     h * (p.inv_m[a] * p.f[a] - p.inv_m[b] * p.f[b]).norm();
    return 1.01 * h * v;
}

constexpr double inf = std::numeric_limits<double>::infinity();
/// Rounding allowance of the slack test (m): far above the rounding of gaps and displacement
/// bounds of millimetre grains (~1e-19 m), far below any physical length.
constexpr double slack_eps = 1e-12;
/// Feature pairs per block of a pair's list: the narrow phase skips a block whose smallest gap
/// bound cannot reach the window without looking at its feature pairs (one cache line of fnext_).
constexpr std::uint32_t block_shift = 3;
constexpr std::uint32_t block_size = 1u << block_shift;
/// Grain pairs per OpenMP chunk of the narrow phase (chunks start at multiples of it).
constexpr std::ptrdiff_t narrow_chunk = 128;

/// Largest t >= 0 at which the point t (c, s) of the horizontal ray is within R of the
/// segment a-b (2D); -inf if never. The set of such t is an interval (distance to a segment is
/// convex along a line); its far end lies on one of the two end circles or the two offset
/// lines of the segment.
double ray_stadium_reach(double ax, double ay, double bx, double by, double R, double c, double s) {
    double best = -inf;
    auto circle = [&](double px, double py) {
        const double along = px * c + py * s;
        const double perp = -px * s + py * c;
        if (std::abs(perp) < R) best = std::max(best, along + std::sqrt(R * R - perp * perp));
    };
    circle(ax, ay);
    circle(bx, by);
    const double ex = bx - ax, ey = by - ay;
    const double len2 = ex * ex + ey * ey;
    if (len2 > 0) {
        const double len = std::sqrt(len2);
        const double nx = -ey / len, ny = ex / len; // unit normal of the segment
        for (double side : {-R, R}) {
            // point t(c, s) on the offset line a + side n + u e, u in [0, 1]
            const double ox = ax + side * nx, oy = ay + side * ny;
            // solve t c = ox + u ex, t s = oy + u ey  ->  cross products
            const double det = c * (-ey) - s * (-ex); // = -(c ey - s ex)
            if (std::abs(det) < 1e-300) continue;     // ray parallel to the segment
            const double t = (ox * (-ey) - oy * (-ex)) / det;
            const double u = (c * oy - s * ox) / det;
            if (u >= 0 && u <= 1) best = std::max(best, t);
        }
    }
    return best;
}

} // namespace

PolyContacts::PolyContacts(std::shared_ptr<const poly::ShapeTable> shapes, const PolyParams& params)
    : shapes_(std::move(shapes)), prm_(params) {
    if (!shapes_) throw std::invalid_argument("PolyContacts: no shape table");
    if (!(prm_.feature_skin > 0))
        throw std::invalid_argument("PolyContacts: the feature skin must be positive");
}

void PolyContacts::attach(StepState& w) {
    const Particles& p = w.p;
    if (p.n_mobile != p.size())
        throw std::invalid_argument("World: a world of polyhedra has no fixed grains");
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.shape[i] < 0 || static_cast<std::size_t>(p.shape[i]) >= shapes_->size())
            throw std::invalid_argument("PolyContacts: grain without a valid shape");
    size_wall_history(p);
    sw_.assign(p.size(), 0.0);
    wf_.assign(*shapes_, p.shape, false);
    wf_.update(p.x, p.q);
    lists_ready_ = false;
    w.rebuild_needed = true;
}

double PolyContacts::speed_bound(const StepState& w) const {
    const Particles& p = w.p;
    double smax = 0;
    for (std::size_t i = 0; i < p.n_mobile; ++i)
        smax = std::max(smax, p.v[i].norm() + p.w[i].norm() * p.r[i]);
    return 2.0 * smax;
}

// ------------------------------------------------------------------ integration

void PolyContacts::kick_drift(StepState& w) {
    ScopedTimer tt(tm_.integrate);
    Particles& p = w.p;
    const double dt = w.c.dt, h = 0.5 * dt;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p.n_mobile);
    const std::ptrdiff_t par_grains = par_grains_;
    const std::vector<Vec3>& x_nl = w.nl.reference_positions();
    const bool have_ref = x_nl.size() == p.n_mobile && lists_ready_;
    double smax = 0, bmax = 0, dmax = 0;
#pragma omp parallel for schedule(static) reduction(max : smax, bmax, dmax) if (n > par_grains)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        p.v[i] += (h * p.inv_m[i]) * p.f[i];
        p.x[i] += dt * p.v[i];
        const Vec3& I = p.inertia[i];
        const Quat q0 = p.q[i];
        Vec3 L = body_momentum(q0, I, p.w[i]) + h * (q0.conjugate() * p.tq[i]);
        free_rotation(dt, I, L, p.q[i]);
        p.w[i] = world_velocity(p.q[i], I, L);
        smax = std::max(smax, p.v[i].norm() + p.w[i].norm() * p.r[i]);
        if (!R_.empty()) // rotation chord path of the culling, 2 r sin(dtheta/2) per step
            R_[i] += 2.0 * p.r[i] * (q0.conjugate() * p.q[i]).vec().norm();
        if (have_ref) {
            const double b2 = (p.x[i] - x_nl[i]).squaredNorm();
            bmax = std::max(bmax, b2);
            dmax = std::max(dmax, std::sqrt(b2) + R_[i]); // D_i: any point's path since then
        }
    }
    dmax_ = dmax;
    vmax_ = 2.0 * smax;
    w.vmax = vmax_;
    const double m = window_margin(vmax_, dt);
    const double lim_b = 0.5 * (w.nl.skin() - std::max(w.nl.keep_gap(), m));
    if (!have_ref || std::sqrt(bmax) > lim_b) w.rebuild_needed = true;
}

// ------------------------------------------------------------------ lists

void PolyContacts::broad_phase(StepState& w) {
    if (!w.rebuild_needed) {
        ScopedTimer tt(tm_.features);
        // the smallest allowance U_k - N_k of a feature list; N_k <= D_A + D_B (kick_drift)
        // spares the pass over the pairs while no grain moved far (a packing at rest)
        const Particles& p = w.p;
        const NeighborList& nl = w.nl;
        const double m = window_margin(vmax_, w.c.dt) + slack_eps;
        double amin = umin_ - 2.0 * dmax_;
        if (!(amin > m)) {
            const std::ptrdiff_t nn = static_cast<std::ptrdiff_t>(nl.size());
            amin = inf;
#pragma omp parallel for schedule(static) reduction(min : amin) if (nn > 8 * par_grains_)
            for (std::ptrdiff_t kk = 0; kk < nn; ++kk) {
                const auto k = static_cast<std::size_t>(kk);
                const std::uint32_t a = nl.first[k], b = nl.second[k];
                const Vec3 d = p.x[a] - p.x[b];
                amin = std::min(amin, pU_[k] - ((d - pE_[k]).norm() + (R_[a] + R_[b])));
            }
        }
        if (amin > m) {
            wf_.update(p.x, p.q);
            return;
        }
    }
    rebuild(w, !lists_ready_);
}

void PolyContacts::size_wall_history(const Particles& p) {
    const std::size_t n = p.size();
    if (wbeg_.size() == n + 1) return;
    wbeg_.assign(n + 1, 0);
    std::vector<std::uint32_t> nv(n, 0);
    for (std::size_t i = 0; i < n; ++i) nv[p.id[i]] = shapes_->shapes[p.shape[i]].nv;
    for (std::size_t id = 0; id < n; ++id) wbeg_[id + 1] = wbeg_[id] + nv[id];
    const std::size_t nvt = wbeg_[n];
    wbase_.assign(nvt);
    wtube_.assign(nvt);
    base_on_.assign(n, 0);
    tube_on_.assign(n, 0);
}

void PolyContacts::clear_old_lists() {
    ofbeg_.assign(1, 0);
    okey_.clear();
    onext_.clear();
    oin_.clear();
    ofeat_.assign(0);
    osecond_.clear();
}

void PolyContacts::save_old_lists(const StepState& w) {
    const Particles& p = w.p;
    const NeighborList& nl = w.nl;
    const std::size_t n = p.size();
    orow_b_.assign(n, 0);
    orow_e_.assign(n, 0);
    const bool have = fbeg_.size() == nl.size() + 1 && nl.row_begin.size() == n + 1;
    if (!have) {
        clear_old_lists();
        return;
    }
    for (std::size_t a = 0; a < n; ++a) {
        orow_b_[p.id[a]] = nl.row_begin[a];
        orow_e_[p.id[a]] = nl.row_begin[a + 1];
    }
    osecond_.resize(nl.size());
    for (std::size_t k = 0; k < nl.size(); ++k) osecond_[k] = p.id[nl.second[k]];
    ofbeg_.swap(fbeg_);
    okey_.swap(fkey_);
    onext_.swap(fnext_);
    oin_.swap(fin_);
    opA_.swap(pA_);
    opU_.swap(pU_);
    opE_.swap(pE_);
    opd0_.swap(pd0_);
    opr0_.swap(pr0_);
    std::swap(ofeat_, feat_);
}

void PolyContacts::old_lists_from_history(const StepState& w, const ContactRecords& h) {
    const std::size_t n = w.p.size();
    orow_b_.assign(n, 0);
    orow_e_.assign(n, 0);
    clear_old_lists(); // h is in canonical order: grain pairs by ids, then feature keys
    std::size_t rows = 0;
    const ContactKey* prev = nullptr;
    for (std::size_t r = 0; r < h.size(); ++r) {
        const ContactKey& key = h.keys[r];
        if (is_wall_body(key.id_b)) continue;
        if (key.id_a >= n || key.id_b >= n)
            throw std::invalid_argument("PolyContacts::restore: history names a missing grain");
        if (!prev || key.id_a != prev->id_a || key.id_b != prev->id_b) {
            if (prev) ofbeg_.push_back(static_cast<std::uint32_t>(okey_.size()));
            const auto k = static_cast<std::uint32_t>(osecond_.size());
            if (orow_e_[key.id_a] == 0) orow_b_[key.id_a] = k;
            orow_e_[key.id_a] = k + 1;
            osecond_.push_back(key.id_b);
        }
        prev = &key;
        okey_.push_back(key.feature);
        onext_.push_back(-inf); // not used: restore enumerates every pair
        oin_.push_back(-inf);
        ofeat_.resize(rows + 1);
        h.put(r, ofeat_, rows);
        ++rows;
    }
    if (prev) ofbeg_.push_back(static_cast<std::uint32_t>(okey_.size()));
}

void PolyContacts::rebuild(StepState& w, bool all) {
    Particles& p = w.p;
    const std::size_t n = p.size();
    {
        ScopedTimer tt(tm_.lists);
        size_wall_history(p);
        // rotation chord paths by stable id (storage order may change)
        ids_.assign(n, 0.0);
        if (R_.size() == n)
            for (std::size_t i = 0; i < n; ++i) ids_[p.id[i]] = R_[i];
        save_old_lists(w);
    }
    {
        ScopedTimer tt(tm_.neighbor);
        w.rebuild_pair_list();
    }
    {
        ScopedTimer tt(tm_.features);
        wf_.assign(*shapes_, p.shape, false);
        wf_.update(p.x, p.q);
    }
    ScopedTimer tt(tm_.lists);
    R_.assign(n, 0.0); // thresholds are made relative to now below
    build_lists(w, all);
    ++cnt_.rebuilds;
}

void PolyContacts::build_lists(StepState& w, bool all) {
    const Particles& p = w.p;
    const NeighborList& nl = w.nl;
    const std::size_t np = nl.size();
    const int nt = omp_get_max_threads();
    const poly::ShapeTable& T = *shapes_;
    const std::size_t cap = 2 * T.max_nv * T.max_nf + T.max_ne * T.max_ne;
    tkeys_.resize(static_cast<std::size_t>(nt));
    tgap_.resize(static_cast<std::size_t>(nt));
    tord_.resize(static_cast<std::size_t>(nt));
    tpos_.resize(static_cast<std::size_t>(nt));
    thist_.resize(static_cast<std::size_t>(nt));
    tbuf_.resize(static_cast<std::size_t>(nt));
    for (auto& b : tbuf_)
        if (b.size() < cap) b.resize(cap);
    old_of_new_.resize(np);
    anow_.resize(np);
    nnow_.resize(np);
    src_.resize(np);
    soff_.resize(np);
    scnt_.resize(np);
    const double sf = prm_.feature_skin;
    // a kept list must stay complete now (allowance above the window margin) and have used at
    // most refresh_fraction of the skin
    const double keep_min =
        std::max(window_margin(vmax_, w.c.dt) + slack_eps, (1.0 - prm_.refresh_fraction) * sf);
    std::uint64_t enumerated = 0, kept = 0;
    const std::ptrdiff_t nn = static_cast<std::ptrdiff_t>(np);
    const std::ptrdiff_t par_pairs = 8 * par_grains_;

#pragma omp parallel num_threads(nt) reduction(+ : enumerated, kept) if (nn > par_pairs)
    {
        const int t = omp_get_thread_num();
        std::vector<std::uint32_t>& keys = tkeys_[static_cast<std::size_t>(t)];
        std::vector<double>& slack = tgap_[static_cast<std::size_t>(t)];
        FeaturePair* buf = tbuf_[static_cast<std::size_t>(t)].data();
        keys.clear();
        slack.clear();
#pragma omp for schedule(dynamic, 64)
        for (std::ptrdiff_t kk = 0; kk < nn; ++kk) {
            const auto k = static_cast<std::size_t>(kk);
            const std::uint32_t ia = nl.first[k], ib = nl.second[k];
            const std::uint32_t ida = p.id[ia], idb = p.id[ib];
            // the same pair in the old lists (rows by id_a, partners ascending)
            std::int64_t old = -1;
            {
                const std::uint32_t* b = osecond_.data() + orow_b_[ida];
                const std::uint32_t* e = osecond_.data() + orow_e_[ida];
                const std::uint32_t* it = std::lower_bound(b, e, idb);
                if (it != e && *it == idb) old = it - osecond_.data();
            }
            old_of_new_[k] = old;
            double a_now = 0, n_now = 0;
            if (old >= 0 && !all) {
                const auto ok = static_cast<std::size_t>(old);
                const Vec3 dnow = p.x[ia] - p.x[ib];
                // relative path of the pair up to now (culling): at its last visit + since
                a_now = opA_[ok] + (dnow - opd0_[ok]).norm() + (ids_[ida] + ids_[idb] - opr0_[ok]);
                // what its unlisted gaps may have lost since the last rebuild
                n_now = (dnow - opE_[ok]).norm() + (ids_[ida] + ids_[idb]);
            }
            anow_[k] = a_now;
            nnow_[k] = n_now;
            if (old >= 0 && !all && opU_[static_cast<std::size_t>(old)] - n_now > keep_min) {
                src_[k] = -1;
                scnt_[k] = ofbeg_[static_cast<std::size_t>(old) + 1] -
                           ofbeg_[static_cast<std::size_t>(old)];
                ++kept;
                continue;
            }
            const GrainView va = wf_.view(ia), vb = wf_.view(ib);
            // cap >= max_feature_pairs(A, B), so the count never exceeds it
            const std::size_t c = std::min(poly::find_feature_pairs(va, vb, sf, buf, cap), cap);
            src_[k] = t;
            soff_[k] = static_cast<std::uint32_t>(keys.size());
            scnt_[k] = static_cast<std::uint32_t>(c);
            const double reach = va.shape->sphero_radius + vb.shape->sphero_radius;
            for (std::size_t r = 0; r < c; ++r) {
                keys.push_back(poly::feature_key(buf[r]));
                slack.push_back(buf[r].dist - reach); // the gap now (S = 0 after the rebuild)
            }
            ++enumerated;
        }
    }
    cnt_.enumerated_pairs += enumerated;
    cnt_.kept_pairs += kept;

    fbeg_.assign(np + 1, 0);
    bbeg_.assign(np + 1, 0);
    for (std::size_t k = 0; k < np; ++k) {
        fbeg_[k + 1] = fbeg_[k] + scnt_[k];
        bbeg_[k + 1] = bbeg_[k] + (scnt_[k] + block_size - 1) / block_size;
    }
    bmin_.resize(bbeg_[np]);
    bact_.resize(bbeg_[np]);
    const std::size_t nf = fbeg_[np];
    fkey_.resize(nf);
    fnext_.resize(nf);
    fin_.resize(nf);
    feat_.resize(nf);
    pf_.assign(np, Vec3::Zero());
    ta_.assign(np, Vec3::Zero());
    tb_.assign(np, Vec3::Zero());
    pact_.assign(np, 0);
    ptouch_.assign(np, 0);
    pnext_.assign(np, inf);
    pA_.assign(np, 0.0);
    pU_.resize(np);
    pE_.resize(np);
    pd0_.resize(np);
    pr0_.assign(np, 0.0);
    std::uint32_t longest = 0;
#pragma omp parallel for schedule(dynamic, 256) reduction(max : longest) if (nn > par_pairs)
    for (std::ptrdiff_t kk = 0; kk < nn; ++kk) {
        const auto k = static_cast<std::size_t>(kk);
        const std::uint32_t f0 = fbeg_[k], f1 = fbeg_[k + 1];
        longest = std::max(longest, f1 - f0);
        const std::int64_t old = old_of_new_[k];
        const Vec3 dnow = p.x[nl.first[k]] - p.x[nl.second[k]];
        pd0_[k] = dnow; // the pair's culling reference: now, with A = 0 and R = 0
        pE_[k] = dnow;
        std::uint8_t any = 0;
        double ps = inf;
        if (src_[k] < 0) { // kept: copy the list with its history
            const auto ok = static_cast<std::size_t>(old);
            const std::uint32_t o0 = ofbeg_[ok];
            const double a_now = anow_[k];
            pU_[k] = opU_[ok] - nnow_[k]; // unlisted gaps now
            for (std::uint32_t f = f0; f < f1; ++f) {
                const std::uint32_t o = o0 + (f - f0);
                fkey_[f] = okey_[o];
                fnext_[f] = onext_[o] - a_now; // a gap bound now (A = 0 from here)
                fin_[f] = oin_[o] - a_now;     // and the inside bound
                ps = std::min(ps, fnext_[f]);
                feat_.xi[f] = ofeat_.xi[o];
                feat_.fn[f] = ofeat_.fn[o];
                feat_.active[f] = ofeat_.active[o];
                any |= ofeat_.active[o];
            }
        } else { // enumerated: keys from the thread buffer (ascending), history merged by key
            pU_[k] = sf; // every feature pair closer than s_f now is listed
            const std::size_t ts = static_cast<std::size_t>(src_[k]);
            const std::uint32_t* keys = tkeys_[ts].data() + soff_[k];
            const double* slack = tgap_[ts].data() + soff_[k];
            const std::uint32_t c = f1 - f0;
            const auto t = static_cast<std::size_t>(omp_get_thread_num());
            // the list in gap order (ties by key): the touching feature pairs come first and
            // fill the first blocks, the far ones are skipped by whole blocks
            std::vector<std::uint32_t>& ord = tord_[t];
            std::vector<std::uint32_t>& pos = tpos_[t];
            ord.resize(c);
            pos.resize(c);
            for (std::uint32_t r = 0; r < c; ++r) ord[r] = r;
            // ties by position, i.e. by key: the order of a stable sort, without its buffer
            std::sort(ord.begin(), ord.end(), [&](std::uint32_t x, std::uint32_t y) {
                return slack[x] < slack[y] || (slack[x] == slack[y] && x < y);
            });
            for (std::uint32_t r = 0; r < c; ++r) pos[ord[r]] = r;
            // the old list's springs with history, by key (lists are in gap order)
            std::vector<std::pair<std::uint32_t, std::uint32_t>>& hist = thist_[t];
            hist.clear();
            if (old >= 0)
                for (std::uint32_t o = ofbeg_[static_cast<std::size_t>(old)];
                     o < ofbeg_[static_cast<std::size_t>(old) + 1]; ++o)
                    if (ofeat_.active[o]) hist.emplace_back(okey_[o], o);
            std::sort(hist.begin(), hist.end());
            std::size_t h = 0;
            for (std::uint32_t r = 0; r < c; ++r) {
                const std::uint32_t f = f0 + pos[r];
                const std::uint32_t key = keys[r];
                fkey_[f] = key;
                fnext_[f] = slack[r];
                fin_[f] = -inf; // no inside bound yet
                ps = std::min(ps, slack[r]);
                feat_.clear(f);
                while (h < hist.size() && hist[h].first < key) ++h;
                if (h < hist.size() && hist[h].first == key) {
                    const std::uint32_t o = hist[h].second;
                    feat_.xi[f] = ofeat_.xi[o];
                    feat_.fn[f] = ofeat_.fn[o];
                    feat_.active[f] = 1;
                    any = 1;
                }
            }
        }
        pact_[k] = any;
        pnext_[k] = ps;
        for (std::uint32_t j = bbeg_[k]; j < bbeg_[k + 1]; ++j) {
            const std::uint32_t b0 = f0 + (j - bbeg_[k]) * block_size;
            const std::uint32_t b1 = std::min(b0 + block_size, f1);
            double bm = inf;
            std::uint8_t ba = 0;
            for (std::uint32_t f = b0; f < b1; ++f) {
                bm = std::min(bm, fnext_[f]);
                ba |= feat_.active[f];
            }
            bmin_[j] = bm;
            bact_[j] = ba;
        }
    }
    max_list_ = longest;
    cnt_.listed_features = nf;
    umin_ = np > 0 ? *std::min_element(pU_.begin(), pU_.end()) : inf;
    lists_ready_ = true;
}

void PolyContacts::restore(StepState& w, const ContactRecords& h) {
    Particles& p = w.p;
    size_wall_history(p);
    std::fill(wbase_.active.begin(), wbase_.active.end(), 0);
    std::fill(wtube_.active.begin(), wtube_.active.end(), 0);
    std::fill(base_on_.begin(), base_on_.end(), 0);
    std::fill(tube_on_.begin(), tube_on_.end(), 0);
    std::size_t n_pairs = 0;
    for (std::size_t r = 0; r < h.size(); ++r) {
        const ContactKey& e = h.keys[r];
        if (!is_wall_body(e.id_b)) {
            ++n_pairs;
            continue;
        }
        if (e.id_a >= p.size() || wbeg_[e.id_a] + e.feature >= wbeg_[e.id_a + 1] ||
            (e.id_b != wall_body(Wall::base) && e.id_b != wall_body(Wall::tube)))
            throw std::invalid_argument(
                "PolyContacts::restore: wall history names a missing vertex");
        const std::uint32_t v = wbeg_[e.id_a] + e.feature;
        const bool base = e.id_b == wall_body(Wall::base);
        h.put(r, base ? wbase_ : wtube_, v);
        (base ? base_on_ : tube_on_)[e.id_a] = 1;
    }
    // a complete rebuild for the current poses, the pair history standing in for old lists
    const std::size_t n = p.size();
    old_lists_from_history(w, h);
    w.nl.rebuild(p, false);
    wf_.assign(*shapes_, p.shape, false);
    wf_.update(p.x, p.q);
    R_.assign(n, 0.0);
    ids_.assign(n, 0.0);
    build_lists(w, true);
    // every spring with history must be listed (it touched at the checkpoint)
    std::size_t carried = 0;
    for (std::uint8_t a : feat_.active) carried += a;
    if (carried != n_pairs)
        throw std::runtime_error("PolyContacts::restore: " + std::to_string(n_pairs - carried) +
                                 " feature springs of the checkpoint are not listed");
    vmax_ = speed_bound(w);
    w.rebuild_needed = false;
}

ContactRecords PolyContacts::history(const StepState& w) const {
    const Particles& p = w.p;
    const NeighborList& nl = w.nl;
    ContactRecords h;
    for (std::size_t k = 0; k + 1 < fbeg_.size(); ++k) {
        if (!pact_[k]) continue;
        const std::uint32_t ida = p.id[nl.first[k]], idb = p.id[nl.second[k]];
        for (std::uint32_t f = fbeg_[k]; f < fbeg_[k + 1]; ++f)
            if (feat_.active[f]) h.add({ida, idb, fkey_[f]}, feat_, f);
    }
    for (std::size_t id = 0; id + 1 < wbeg_.size(); ++id) {
        const auto gid = static_cast<std::uint32_t>(id);
        for (std::uint32_t v = wbeg_[id]; v < wbeg_[id + 1]; ++v) {
            if (wbase_.active[v]) h.add({gid, wall_body(Wall::base), v - wbeg_[id]}, wbase_, v);
            if (wtube_.active[v]) h.add({gid, wall_body(Wall::tube), v - wbeg_[id]}, wtube_, v);
        }
    }
    h.sort();
    return h;
}

// ------------------------------------------------------------------ forces

// Rolling resistance is a sphere sub-model (validate() refuses it for polyhedra): the feature
// and vertex springs use the law without it, so only the two damping models are compiled here
// (four instantiations of the kernels exceeded GCC's unit growth limit and left the distance
// kernels' vector operations out of line: +5 % instructions per grain-step, callgrind).

void PolyContacts::narrow_phase(StepState& w) {
    ScopedTimer tt(tm_.narrow);
    if (w.c.damping == DampingModel::restitution)
        narrow_impl<ContactLaw<DampingModel::restitution, false>>(w);
    else
        narrow_impl<ContactLaw<DampingModel::gamma, false>>(w);
}

void PolyContacts::gather(StepState& w) {
    if (w.c.damping == DampingModel::restitution)
        gather_impl<ContactLaw<DampingModel::restitution, false>>(w);
    else
        gather_impl<ContactLaw<DampingModel::gamma, false>>(w);
}

template <class Law>
void PolyContacts::narrow_impl(StepState& w) {
    constexpr DampingModel D = Law::damping;
    const Particles& p = w.p;
    const NeighborList& nl = w.nl;
    const ContactParams& c = w.c;
    const std::size_t np = nl.size();
    const int nt = omp_get_max_threads();
    tbuf_.resize(static_cast<std::size_t>(nt));
    tidx_.resize(static_cast<std::size_t>(nt));
    for (auto& b : tbuf_)
        if (b.size() < max_list_) b.resize(max_list_);
    tcand_.resize(static_cast<std::size_t>(nt));
    for (auto& b : tidx_)
        if (b.size() < max_list_) b.resize(max_list_);
    for (auto& b : tcand_)
        if (b.size() < max_list_) b.resize(max_list_);
    tkord_.resize(static_cast<std::size_t>(nt));
    for (auto& b : tkord_)
        if (b.size() < max_list_) b.resize(max_list_);
    const LawParams sp = law_params(c, false);
    const double margin = D == DampingModel::restitution ? window_margin(vmax_, c.dt) : 0.0;
    const FrictionTable& ftab = c.friction;
    double max_ov = 0;
    std::uint32_t max_n = 0;
    std::uint64_t evaluated = 0, springs = 0, inside_hits = 0;
    const std::ptrdiff_t nn = static_cast<std::ptrdiff_t>(np);
    const std::ptrdiff_t par_pairs = 8 * par_grains_;

#pragma omp parallel num_threads(nt) reduction(max : max_ov, max_n)                               \
    reduction(+ : evaluated, springs, inside_hits) if (nn > par_pairs)
    {
        FeaturePair* buf = tbuf_[static_cast<std::size_t>(omp_get_thread_num())].data();
        std::uint32_t* idx = tidx_[static_cast<std::size_t>(omp_get_thread_num())].data();
        std::uint32_t* cand = tcand_[static_cast<std::size_t>(omp_get_thread_num())].data();
        std::uint64_t* kord = tkord_[static_cast<std::size_t>(omp_get_thread_num())].data();
#pragma omp for schedule(dynamic, narrow_chunk)
        for (std::ptrdiff_t kk = 0; kk < nn; ++kk) {
            const auto k = static_cast<std::size_t>(kk);
            const std::uint32_t f0 = fbeg_[k], f1 = fbeg_[k + 1];
            if (kk + 4 < nn) { // the list heads of a pair a few ahead (hides their latency)
                const std::uint32_t fa4 = fbeg_[k + 4];
                __builtin_prefetch(&fnext_[fa4]);
                __builtin_prefetch(&feat_.active[fa4]);
                __builtin_prefetch(&bmin_[bbeg_[k + 4]]);
                __builtin_prefetch(&pnext_[k + 4]);
            }
            // the partner's world features and edge table two pairs ahead, if that pair will be
            // visited (the same test as below; most listed pairs of a packing are skipped). Only
            // within this thread's chunk: another thread may be writing that pair's state.
            if (kk + 2 < nn && (kk + 2) / narrow_chunk == kk / narrow_chunk &&
                fbeg_[k + 2] != fbeg_[k + 3] &&
                pnext_[k + 2] <=
                    pA_[k + 2] +
                        (p.x[nl.first[k + 2]] - p.x[nl.second[k + 2]] - pd0_[k + 2]).norm() +
                        (R_[nl.first[k + 2]] + R_[nl.second[k + 2]] - pr0_[k + 2]) + margin +
                        slack_eps) {
                // lists are in gap order: the candidates are mostly in the first blocks
                const std::uint32_t fe = std::min(fbeg_[k + 3], fbeg_[k + 2] + 4 * block_size);
                for (std::uint32_t f = fbeg_[k + 2]; f < fe; f += 8) __builtin_prefetch(&fnext_[f]);
                for (std::uint32_t f = fbeg_[k + 2]; f < fe; f += 16) __builtin_prefetch(&fkey_[f]);
                const GrainView g2 = wf_.view(nl.second[k + 2]);
                const char* v2 = reinterpret_cast<const char*>(g2.v);
                const char* n2 = reinterpret_cast<const char*>(g2.n);
                const char* e2 = reinterpret_cast<const char*>(&shapes_->edge_vert[g2.shape->e0]);
                for (std::size_t o = 0; o < g2.shape->nv * sizeof(Vec3); o += 64)
                    __builtin_prefetch(v2 + o);
                for (std::size_t o = 0; o < g2.shape->nf * sizeof(Vec3); o += 64)
                    __builtin_prefetch(n2 + o);
                for (std::size_t o = 0; o < g2.shape->ne * 4u; o += 64) __builtin_prefetch(e2 + o);
                const char* h2 = reinterpret_cast<const char*>(&shapes_->edge_half[g2.shape->e0]);
                for (std::size_t o = 0; o < g2.shape->ne * sizeof(double); o += 64)
                    __builtin_prefetch(h2 + o);
            }
            ptouch_[k] = 0;
            if (f0 == f1) continue;
            const std::uint32_t a = nl.first[k], b = nl.second[k];
            const std::uint32_t kb0 = bbeg_[k];
            auto clear_block = [&](std::uint32_t j) { // forget the history of block j
                const std::uint32_t b0 = f0 + (j - kb0) * block_size;
                const std::uint32_t b1 = std::min(b0 + block_size, f1);
                for (std::uint32_t f = b0; f < b1; ++f)
                    if (feat_.active[f]) {
                        feat_.clear(f);
                    }
                bact_[j] = 0;
            };
            auto clear_all = [&] {
                if (!pact_[k]) return;
                for (std::uint32_t j = kb0; j < bbeg_[k + 1]; ++j)
                    if (bact_[j]) clear_block(j);
                pact_[k] = 0;
            };
            // relative path of the pair: A at its last visit + |d - d0| + rotation chords since;
            // gaps now >= (gap + A at the last check) - A: pairs that cannot reach the window
            // are skipped unevaluated
            const Vec3 d = p.x[a] - p.x[b];
            const double s_ab = pA_[k] + (d - pd0_[k]).norm() + (R_[a] + R_[b] - pr0_[k]);
            // springs with history keep the run's window margin; the others can only touch
            // within the step if they close at this pair's speed (pair_margin): their gaps are
            // tested against that, which skips what the law would give no force anyway
            const double m_in = D == DampingModel::restitution && pair_margins_
                                    ? std::min(margin, pair_margin(p, a, b, c.dt))
                                    : margin;
            const double skip = s_ab + margin + slack_eps;  // springs with history
            const double skip_in = s_ab + m_in + slack_eps; // springs without
            if (pnext_[k] > (pact_[k] ? skip : skip_in)) {
                clear_all();
                continue;
            }
            pA_[k] = s_ab; // visited: the reference moves to now
            pd0_[k] = d;
            pr0_[k] = R_[a] + R_[b];
            const double reach = p.r[a] + p.r[b] + margin;
            if (d.squaredNorm() >= reach * reach) { // bounding spheres apart
                clear_all();
                pnext_[k] = std::sqrt(d.squaredNorm()) - p.r[a] - p.r[b] + s_ab;
                continue;
            }
            const GrainView va = wf_.view(a), vb = wf_.view(b);
            const double rs = va.shape->sphero_radius + vb.shape->sphero_radius;
            // 1. geometry of every listed feature pair within reach (+ window margin)
            std::uint32_t m = 0, touching = 0, tested = 0;
            double pn = inf;
            // 1a. the feature pairs that may reach the window: blocks whose smallest bound
            //     cannot are skipped whole (their springs, if any, end); within the others,
            //     no branching on each test (the outcome is data-dependent: mispredicted
            //     branches cost more than the test)
            for (std::uint32_t j = kb0; j < bbeg_[k + 1]; ++j) {
                if (bmin_[j] > (bact_[j] ? skip : skip_in)) {
                    pn = std::min(pn, bmin_[j]);
                    if (bact_[j]) clear_block(j); // had a force, cannot touch now: history ends
                    continue;
                }
                const std::uint32_t b0 = f0 + (j - kb0) * block_size;
                const std::uint32_t b1 = std::min(b0 + block_size, f1);
                double bm = inf;
                for (std::uint32_t f = b0; f < b1; ++f) {
                    const double g = fnext_[f];
                    const bool in = g <= (feat_.active[f] ? skip : skip_in);
                    cand[tested] = f;
                    tested += in ? 1u : 0u;
                    bm = std::min(bm, in ? inf : g);
                    if ((feat_.active[f] != 0) &
                        !in) { // had a force, cannot touch now: history ends
                        feat_.clear(f);
                    }
                }
                pn = std::min(pn, bm);
                bmin_[j] = bm; // the candidates' new bounds are added as they are evaluated
                bact_[j] = 0;  // and their springs as they push
            }
            // their history and keys are scattered through the lists: fetch them ahead of use
            for (std::uint32_t ci = 0; ci < tested; ++ci) {
                __builtin_prefetch(&fkey_[cand[ci]]);
                __builtin_prefetch(&fin_[cand[ci]], 1);
                __builtin_prefetch(&feat_.fn[cand[ci]], 1);
                __builtin_prefetch(&feat_.xi[cand[ci]], 1);
            }
            // 1b. evaluate them; a vertex whose projection is proven still inside the face
            //     (poly::InsideCache, the same result) skips the face's edge tests
            poly::InsideCache ic_a{nullptr, s_ab, 1.0 / p.r[a], inside_cache_, 0};
            poly::InsideCache ic_b{nullptr, s_ab, 1.0 / p.r[b], inside_cache_, 0};
            for (std::uint32_t ci = 0; ci < tested; ++ci) {
                const std::uint32_t f = cand[ci];
                const std::uint32_t key = fkey_[f];
                FeaturePair& fp = buf[m];
                double low = 0;
                ic_a.bound = ic_b.bound = &fin_[f];
                bool near = poly::eval_feature_pair_inline<true>(
                    va, vb, key_type(key), key_fa(key), key_fb(key), fp, margin, low, &ic_a, &ic_b);
                // a spring without history beyond its pair's margin gets no force: not passed
                // on (tested on delta, the law's own number, not on the distance test above)
                near = near && (feat_.active[f] || -fp.delta < m_in);
                const double gn = low - rs + s_ab;
                fnext_[f] = gn;
                pn = std::min(pn, gn);
                double& bm = bmin_[kb0 + ((f - f0) >> block_shift)];
                bm = std::min(bm, gn);
                if (near) {
                    touching += fp.delta > 0 ? 1 : 0;
                    idx[m] = f;
                    kord[m] = (static_cast<std::uint64_t>(key) << 32) | m;
                    ++m;
                } else if (feat_.active[f]) {
                    feat_.clear(f);
                }
            }
            pnext_[k] = pn;
            evaluated += tested;
            inside_hits += ic_a.hits + ic_b.hits;
            if (m == 0) { // nothing within reach: no force (what the loop below would give)
                pf_[k].setZero();
                ta_[k].setZero();
                tb_[k].setZero();
                pact_[k] = 0;
                continue;
            }
            // 2. one spring each, summed in feature-key order (lists are in gap order): the
            //    same sums whatever the order of a list, so no result depends on when it was
            //    built (insertion sort: a few to a few tens of springs)
            for (std::uint32_t r = 1; r < m; ++r) {
                const std::uint64_t x = kord[r];
                std::uint32_t j = r;
                for (; j > 0 && kord[j - 1] > x; --j) kord[j] = kord[j - 1];
                kord[j] = x;
            }
            const SpringSet set{k, a, b, f0, kb0, buf, idx, kord, m, touching};
            max_ov = std::max(max_ov, pair_springs<Law>(p, sp, ftab, set));
            ptouch_[k] = static_cast<std::uint16_t>(std::min<std::uint32_t>(touching, 65535u));
            max_n = std::max(max_n, touching);
            springs += touching;
        }
    }
    w.stats.max_overlap = std::max(w.stats.max_overlap, max_ov);
    w.stats.max_springs = std::max(w.stats.max_springs, max_n);
    cnt_.evaluated += evaluated;
    cnt_.springs += springs;
    cnt_.inside_hits += inside_hits;
    ++cnt_.steps;
}

/// Step 2 of the narrow phase for one grain pair: one spring for each of its feature pairs
/// within reach; all springs of the pair use its reduced mass (MechSys). Writes the pair's force
/// and torques, returns the largest overlap (m). Out of line: it runs once per grain pair with
/// springs, a few times less often than the distance kernels, which GCC inlines only into a
/// short enough narrow_impl (callgrind: +7 % instructions per grain-step with it inlined).
template <class Law>
[[gnu::noinline]] double PolyContacts::pair_springs(const Particles& p, const LawParams& sp,
                                                    const FrictionTable& ftab,
                                                    const SpringSet& set) {
    const std::uint32_t a = set.a, b = set.b, f0 = set.f0, kb0 = set.kb0, m = set.m;
    const std::size_t k = set.k;
    const FeaturePair* buf = set.buf;
    const std::uint32_t* idx = set.idx;
    const std::uint64_t* order = set.order;
    const std::uint32_t touching = set.touching;
    double max_ov = 0;
    const Vec3 &xa = p.x[a], &xb = p.x[b], &vA = p.v[a], &vB = p.v[b];
    const Vec3 &wA = p.w[a], &wB = p.w[b];
    const double m_eff = 1.0 / (p.inv_m_contact[a] + p.inv_m_contact[b]);
    const Vec3 acc = p.inv_m[a] * p.f[a] - p.inv_m[b] * p.f[b];
    const double mu = ftab.mu[p.species[a]][p.species[b]];
    const PairShared pq = Law::shared(sp, m_eff, std::max<double>(touching, 1.0));
    // with r_b = r_a + d (d = x_a - x_b): v_rel = v_a + w_a x r_a - v_b - w_b x r_b
    // = (v_a - v_b - w_b x d) + (w_a - w_b) x r_a, and the torque on b about x_b is
    // -sum r_b x F_s = -T_a - d x F: one cross product per spring for each
    const Vec3 dab = xa - xb;
    const Vec3 v0 = vA - vB - wB.cross(dab), wab = wA - wB;
    Vec3 F = Vec3::Zero(), TA = Vec3::Zero();
    std::uint8_t any = 0;
    for (std::uint32_t i = 0; i < m; ++i) {
        const auto r = static_cast<std::uint32_t>(order[i] & 0xffffffffu);
        const FeaturePair& fp = buf[r];
        const std::uint32_t f = idx[r];
        const Vec3 ra = fp.c - xa;
        const Vec3 vrel = v0 + wab.cross(ra);
        PointForce pt;
        if (!Law::force(sp, fp.n, fp.delta, vrel, pq, acc.dot(fp.n), mu, feat_.xi[f], feat_.fn[f],
                        pt)) {
            feat_.clear(f);
            continue;
        }
        const Vec3 Fs = pt.total(fp.n);
        feat_.active[f] = 1;
        bact_[kb0 + ((f - f0) >> block_shift)] = 1;
        any = 1;
        F += Fs;
        TA += ra.cross(Fs);
        max_ov = std::max(max_ov, fp.delta);
    }
    pf_[k] = F;
    ta_[k] = TA;
    tb_[k] = -TA - dab.cross(F);
    pact_[k] = any;
    return max_ov;
}

template <class Law>
void PolyContacts::gather_impl(StepState& w) {
    constexpr DampingModel D = Law::damping;
    Particles& p = w.p;
    const NeighborList& nl = w.nl;
    const ContactParams& c = w.c;
    const double dt = c.dt, h = 0.5 * dt;
    const LawParams sp = law_params(c, true);
    const FrictionTable& ftab = c.friction;
    const double plane = w.base_z;
    const Tube tube = w.tube;
    const double grav = w.gravity;
    const bool kick = !w.priming;
    const std::uint32_t* row_begin = nl.row_begin.data();
    const std::uint32_t* rev_begin = nl.rev_begin.data();
    const std::uint32_t* rev_pair = nl.rev_pair.data();
    const double wfac = D == DampingModel::restitution ? 1.05 * dt : 0.0;
    double max_wall_ov = 0;
    std::uint32_t max_wn = 0;
    std::uint64_t bad = 0;
    ScopedTimer tt(tm_.gather);
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p.n_mobile);
    const std::ptrdiff_t par_grains = par_grains_;

    // one wall (base = 0, tube = 1) against grain i: vertex springs, history by (id, vertex)
    auto wall = [&](std::size_t i, const GrainView& g, const WallContact* wc, std::size_t nc,
                    const Vec3& v_wall, double mu, Vec3* xi, double* fnv, std::uint8_t* act,
                    std::uint8_t& on, const Vec3& f_old, Vec3& io_f, Vec3& io_t, double& io_ov,
                    std::uint32_t& io_n, std::uint32_t& io_springs) {
        std::uint32_t touching = 0;
        for (std::size_t r = 0; r < nc; ++r) touching += wc[r].delta > 0 ? 1 : 0;
        io_n = std::max(io_n, touching);
        io_springs += touching;
        const PairShared pq = Law::shared(sp, p.m[i], std::max<double>(touching, 1.0));
        bool used[poly::max_shape_features] = {};
        std::uint8_t any = 0;
        for (std::size_t r = 0; r < nc; ++r) {
            const WallContact& ct = wc[r];
            const Vec3 arm = ct.point - g.x;
            const Vec3 vrel = p.v[i] + p.w[i].cross(arm) - v_wall;
            PointForce pt;
            const std::uint16_t vtx = ct.vertex;
            if (!Law::force(sp, ct.n, ct.delta, vrel, pq, p.inv_m[i] * f_old.dot(ct.n), mu, xi[vtx],
                            fnv[vtx], pt))
                continue;
            const Vec3 Fs = pt.total(ct.n);
            used[vtx] = true;
            act[vtx] = 1;
            any = 1;
            io_f += Fs;
            io_t += arm.cross(Fs);
            io_ov = std::max(io_ov, ct.delta);
        }
        if (on) // clear the vertices that had history and did not push now
            for (std::size_t v = 0; v < g.shape->nv; ++v)
                if (act[v] && !used[v]) {
                    xi[v].setZero();
                    fnv[v] = 0.0;
                    act[v] = 0;
                }
        on = any;
    };

    // the stiffness bound of the time step (sim/time_step.h): the largest inverse mass a
    // contact point of each grain can see, translation and rotation together
    double* sw = sw_.data();
#pragma omp parallel for schedule(static) if (n > par_grains)
    for (std::ptrdiff_t i = 0; i < n; ++i) {
        const Vec3& I = p.inertia[i];
        sw[i] = std::sqrt(p.inv_m[i] + p.r[i] * p.r[i] / I.minCoeff());
    }
    const std::uint32_t* first = nl.first.data();
    const std::uint32_t* second = nl.second.data();
    double lam_max = 0;

#pragma omp parallel for schedule(dynamic, 64) reduction(max : max_wall_ov, max_wn, lam_max)    \
    reduction(+ : bad) if (n > par_grains)
    for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
        const auto i = static_cast<std::size_t>(ii);
        Vec3 f = Vec3::Zero(), t = Vec3::Zero();
        std::uint32_t springs = 0; // touching springs of i, grain pairs and walls
        double lam = 0;            // sum over its partners j of n_ij sqrt(w_j)
        // pairs in which i is second (partners with smaller ids), then first: id order
        for (std::uint32_t s = rev_begin[i]; s < rev_begin[i + 1]; ++s) {
            const std::uint32_t k = rev_pair[s];
            if (!pact_[k]) continue;
            f -= pf_[k];
            t += tb_[k];
            springs += ptouch_[k];
            lam += ptouch_[k] * sw[first[k]];
        }
        for (std::uint32_t k = row_begin[i]; k < row_begin[i + 1]; ++k) {
            if (!pact_[k]) continue;
            f += pf_[k];
            t += ta_[k];
            springs += ptouch_[k];
            lam += ptouch_[k] * sw[second[k]];
        }
        const GrainView g = wf_.view(i);
        const std::uint32_t id = p.id[i];
        const std::uint32_t vb = wbeg_[id];
        const Vec3 f_old = p.f[i];
        const std::uint8_t sp_i = p.species[i];
        const double wmargin = wfac * (p.v[i].norm() + p.w[i].norm() * p.r[i]);
        WallContact wc[poly::max_shape_features];
        // flat base plane z = plane, normal +z
        std::size_t nc = poly::base_plane_contacts(g, plane, wmargin, wc, poly::max_shape_features);
        if (nc > 0 || base_on_[id])
            wall(i, g, wc, nc, Vec3::Zero(), ftab.mu_base[sp_i], &wbase_.xi[vb], &wbase_.fn[vb],
                 &wbase_.active[vb], base_on_[id], f_old, f, t, max_wall_ov, max_wn, springs);
        // tube: as for spheres the centre decides, at or above the rim the inner cylinder (every
        // vertex), below it the rim circle (one spring in the slot of vertex 0)
        nc = !tube.active            ? 0
             : g.x.z() >= tube.rim_z ? poly::cylinder_contacts(g, tube.radius, -inf, wmargin, wc,
                                                               poly::max_shape_features)
                                     : poly::rim_contact(g, tube.radius, tube.rim_z, wmargin, wc);
        if (nc > 0 || tube_on_[id])
            wall(i, g, wc, nc, Vec3(0.0, 0.0, tube.velocity), ftab.mu_tube, &wtube_.xi[vb],
                 &wtube_.fn[vb], &wtube_.active[vb], tube_on_[id], f_old, f, t, max_wall_ov, max_wn,
                 springs);
        lam_max = std::max(lam_max, sw[i] * (springs * sw[i] + lam));
        f.z() -= p.m[i] * grav;
        p.f[i] = f;
        p.tq[i] = t;
        // second half kick of velocity Verlet (not when priming the forces)
        if (kick) {
            p.v[i] += (h * p.inv_m[i]) * f;
            const Vec3& I = p.inertia[i];
            const Vec3 L = body_momentum(p.q[i], I, p.w[i]) + h * (p.q[i].conjugate() * t);
            p.w[i] = world_velocity(p.q[i], I, L);
        }
        bad += all_finite(p.x[i]) && p.q[i].coeffs().allFinite() && all_finite(p.v[i]) &&
                       all_finite(f) && all_finite(t)
                   ? 0
                   : 1;
    }
    w.stats.max_wall_overlap = std::max(w.stats.max_wall_overlap, max_wall_ov);
    w.stats.max_wall_springs = std::max(w.stats.max_wall_springs, max_wn);
    w.stats.non_finite += bad;
    w.omega2_bound = c.kn * lam_max;
}

// ------------------------------------------------------------------ measures

void PolyContacts::remove_mobile(StepState&, const std::vector<char>&) {
    throw std::logic_error("World::remove_mobile_if: not available for polyhedra (Voronoi columns "
                           "are carved before the run)");
}

std::uint64_t PolyContacts::touching_pairs(const StepState&) const {
    std::uint64_t c = 0;
    for (std::uint16_t t : ptouch_) c += t > 0 ? 1 : 0;
    return c;
}

Energy PolyContacts::energy(const StepState& w) const {
    const Particles& p = w.p;
    const NeighborList& nl = w.nl;
    const ContactParams& c = w.c;
    Energy e = body_energy(w);
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
        const GrainView g = wf_.view(i);
        const double R = g.shape->sphero_radius;
        const std::uint32_t vb = wbeg_.empty() ? 0 : wbeg_[p.id[i]];
        for (std::size_t v = 0; v < g.shape->nv; ++v) {
            const double db = R - (g.v[v].z() - w.base_z);
            if (db > 0) {
                e.elastic += 0.5 * c.kn * db * db;
                if (!wbeg_.empty()) e.elastic += 0.5 * c.kt * wbase_.xi[vb + v].squaredNorm();
            }
            if (w.tube.active && g.x.z() >= w.tube.rim_z) {
                const double dc = std::hypot(g.v[v].x(), g.v[v].y()) + R - w.tube.radius;
                if (dc > 0) {
                    e.elastic += 0.5 * c.kn * dc * dc;
                    if (!wbeg_.empty()) e.elastic += 0.5 * c.kt * wtube_.xi[vb + v].squaredNorm();
                }
            }
        }
        poly::WallContact rim;
        if (w.tube.active && g.x.z() < w.tube.rim_z &&
            poly::rim_contact(g, w.tube.radius, w.tube.rim_z, 0.0, &rim) && rim.delta > 0) {
            e.elastic += 0.5 * c.kn * rim.delta * rim.delta;
            if (!wbeg_.empty()) e.elastic += 0.5 * c.kt * wtube_.xi[vb].squaredNorm();
        }
    }
    // per pair in feature-key order (lists are in gap order): the same sum for any list
    std::vector<std::pair<std::uint32_t, double>>& terms = energy_terms_;
    for (std::size_t k = 0; k + 1 < fbeg_.size(); ++k) {
        const GrainView va = wf_.view(nl.first[k]), vb = wf_.view(nl.second[k]);
        terms.clear();
        for (std::uint32_t f = fbeg_[k]; f < fbeg_[k + 1]; ++f) {
            FeaturePair fp;
            const std::uint32_t key = fkey_[f];
            if (poly::feature_pair_geometry(va, vb, key_type(key), key_fa(key), key_fb(key), fp))
                terms.emplace_back(key, 0.5 * c.kn * fp.delta * fp.delta +
                                            0.5 * c.kt * feat_.xi[f].squaredNorm());
        }
        std::sort(terms.begin(), terms.end());
        for (const auto& [key, u] : terms) e.elastic += u;
    }
    return e;
}

bool PolyContacts::pair_within(const StepState& w, std::size_t k, double gap) const {
    if (k < ptouch_.size() && ptouch_[k] > 0) return true;
    const NeighborList& nl = w.nl;
    const std::uint32_t a = nl.first[k], b = nl.second[k];
    const Vec3 d = w.p.x[a] - w.p.x[b];
    const double reach = w.p.r[a] + w.p.r[b] + gap;
    if (d.squaredNorm() >= reach * reach) return false;
    const GrainView va = wf_.view(a), vb = wf_.view(b);
    // unlisted feature pairs have gaps >= U_k - N_k(now), listed ones >= their bound - A_k(now)
    const double sab = pA_[k] + (d - pd0_[k]).norm() + (R_[a] + R_[b] - pr0_[k]) + slack_eps;
    const double nab = (d - pE_[k]).norm() + (R_[a] + R_[b]) + slack_eps;
    const bool listed_only = pU_[k] - nab > gap;
    if (pnext_[k] - sab > gap && listed_only) return false;
    if (listed_only) { // only listed pairs can be this close
        const double rs = va.shape->sphero_radius + vb.shape->sphero_radius;
        for (std::uint32_t f = fbeg_[k]; f < fbeg_[k + 1]; ++f) {
            if (fnext_[f] - sab > gap) continue;
            FeaturePair fp;
            const std::uint32_t key = fkey_[f];
            poly::feature_pair_geometry(va, vb, key_type(key), key_fa(key), key_fb(key), fp);
            if (fp.dist - rs < gap) return true;
        }
        return false;
    }
    FeaturePair fp[1];
    return poly::find_feature_pairs(va, vb, gap, fp, 1) > 0;
}

double PolyContacts::grain_top(std::size_t i) const {
    const GrainView g = wf_.view(i);
    double top = -inf;
    for (std::size_t v = 0; v < g.shape->nv; ++v) top = std::max(top, g.v[v].z());
    return top + g.shape->sphero_radius;
}

double PolyContacts::grain_radial_extent(std::size_t i) const {
    const GrainView g = wf_.view(i);
    double r2 = 0;
    for (std::size_t v = 0; v < g.shape->nv; ++v)
        r2 = std::max(r2, g.v[v].x() * g.v[v].x() + g.v[v].y() * g.v[v].y());
    return std::sqrt(r2) + g.shape->sphero_radius;
}

double PolyContacts::grain_ray_reach(std::size_t i, double c, double s) const {
    // the projection of core (+) ball(R_s) on the plane is the projected core dilated by R_s;
    // its boundary lies within R_s of projected edges, and every edge's stadium lies inside it,
    // so the far end of the ray is the largest far end over the edges' stadiums
    const GrainView g = wf_.view(i);
    const poly::ShapeTable& T = *shapes_;
    const poly::ShapeRecord& sh = *g.shape;
    const double R = sh.sphero_radius;
    double best = -inf;
    for (std::size_t e = 0; e < sh.ne; ++e) {
        const auto& ev = T.edge_vert[sh.e0 + e];
        const Vec3 &a = g.v[ev[0]], &b = g.v[ev[1]];
        best = std::max(best, ray_stadium_reach(a.x(), a.y(), b.x(), b.y(), R, c, s));
    }
    return best;
}

} // namespace pilelab::sim

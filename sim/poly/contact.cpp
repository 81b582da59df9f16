// SPDX-License-Identifier: MIT
// Feature-pair enumeration with culling (see contact.h).
#include "sim/poly/contact.h"

#include <cmath>
#include <limits>

#include "sim/poly/distance.h"

namespace pilelab::sim::poly {
namespace {

/// Fills a pair from its closest points. `nf` is the normal used when the core features touch
/// (dist = 0): the face normal for vertex-face pairs, a cross product for edges.
inline void fill(FeaturePair& o, PairType t, std::uint16_t fa, std::uint16_t fb, const Vec3& pa,
                 const Vec3& pb, double d2, double Ra, double Rb, const Vec3& nf) {
    o.type = t;
    o.fa = fa;
    o.fb = fb;
    o.pa = pa;
    o.pb = pb;
    const double d = std::sqrt(d2);
    o.dist = d;
    o.delta = Ra + Rb - d;
    o.n = d > 0 ? Vec3((pa - pb) / d) : nf;
    // Radical plane of the spheres (pa, Ra) and (pb, Rb) (spheropolyhedra.md 4); for features
    // closer than 1e-6 (Ra + Rb) the middle of the overlap, which is its limit for Ra = Rb.
    const double x = d > 1e-6 * (Ra + Rb) ? (Ra * Ra - Rb * Rb + d2) / (2 * d) : Ra - 0.5 * o.delta;
    o.c = pa - x * o.n;
}

/// Normal for touching edge cores: d1 x d2 oriented from B to A, else the centre line.
inline Vec3 edge_fallback_normal(const Vec3& d1, const Vec3& d2, const Vec3& ab) {
    Vec3 n = d1.cross(d2);
    const double l = n.norm();
    if (l > 1e-12 * d1.norm() * d2.norm()) {
        n /= l;
        return n.dot(ab) < 0 ? Vec3(-n) : n;
    }
    const double m = ab.norm();
    return m > 0 ? Vec3(ab / m) : Vec3::UnitZ();
}

} // namespace

const char* to_string(PairType t) {
    switch (t) {
    case PairType::vertex_face:
        return "vertex_face";
    case PairType::face_vertex:
        return "face_vertex";
    case PairType::edge_edge:
        return "edge_edge";
    }
    return "?";
}

bool eval_feature_pair(const GrainView& a, const GrainView& b, PairType type, std::uint16_t fa,
                       std::uint16_t fb, FeaturePair& out) {
    const ShapeTable& T = *a.table;
    const ShapeRecord& sa = *a.shape;
    const ShapeRecord& sb = *b.shape;
    const double Ra = sa.sphero_radius, Rb = sb.sphero_radius;
    Vec3 q = Vec3::Zero();
    double s = 0;
    switch (type) {
    case PairType::vertex_face: {
        const std::size_t g = sb.f0 + fb;
        const Vec3& p = a.v[fa];
        const double d2 = point_polygon(p, b.v, T.loop.data() + T.face_loop[g], T.face_nv[g],
                                        b.n[fb], b.h[fb], q, s);
        fill(out, type, fa, fb, p, q, d2, Ra, Rb, b.n[fb]);
        break;
    }
    case PairType::face_vertex: {
        const std::size_t g = sa.f0 + fa;
        const Vec3& p = b.v[fb];
        const double d2 = point_polygon(p, a.v, T.loop.data() + T.face_loop[g], T.face_nv[g],
                                        a.n[fa], a.h[fa], q, s);
        fill(out, type, fa, fb, q, p, d2, Ra, Rb, Vec3(-a.n[fa]));
        break;
    }
    case PairType::edge_edge: {
        const auto& ea = T.edge_vert[sa.e0 + fa];
        const auto& eb = T.edge_vert[sb.e0 + fb];
        const Vec3 &a0 = a.v[ea[0]], &a1 = a.v[ea[1]], &b0 = b.v[eb[0]], &b1 = b.v[eb[1]];
        Vec3 cp = Vec3::Zero(), cq = Vec3::Zero();
        double ps = 0, pt = 0;
        const double d2 = segment_segment(a0, a1, b0, b1, cp, cq, ps, pt);
        fill(out, type, fa, fb, cp, cq, d2, Ra, Rb,
             edge_fallback_normal(a1 - a0, b1 - b0, a.x - b.x));
        break;
    }
    }
    return out.delta > 0;
}

std::size_t find_feature_pairs(const GrainView& a, const GrainView& b, double margin,
                               FeaturePair* out, std::size_t cap, NarrowStats* st) {
    const ShapeTable& T = *a.table;
    const ShapeRecord& sa = *a.shape;
    const ShapeRecord& sb = *b.shape;
    const double Ra = sa.sphero_radius, Rb = sb.sphero_radius;
    const double reach = Ra + Rb + margin, reach2 = reach * reach;
    if (st) ++st->grain_pairs;

    // 1. bounding spheres of the grains
    const Vec3 ab = a.x - b.x;
    const double D2 = ab.squaredNorm();
    const double rsum = sa.core_radius + sb.core_radius + reach;
    if (D2 >= rsum * rsum) {
        if (st) ++st->sphere_culled;
        return 0;
    }

    // 2. slab along the centre line u: A's projections from below, B's from above
    const double D = std::sqrt(D2);
    const Vec3 u = D > 0 ? Vec3(ab / D) : Vec3::UnitZ();
    double pa[max_shape_features], pb[max_shape_features];
    double loA = std::numeric_limits<double>::infinity();
    double hiB = -loA;
    for (std::size_t i = 0; i < sa.nv; ++i) {
        pa[i] = u.dot(a.v[i] - b.x);
        loA = std::min(loA, pa[i]);
    }
    for (std::size_t j = 0; j < sb.nv; ++j) {
        pb[j] = u.dot(b.v[j] - b.x);
        hiB = std::max(hiB, pb[j]);
    }
    if (loA > hiB + reach) {
        if (st) ++st->slab_culled;
        return 0;
    }
    const double capA = hiB + reach; // A features projecting above cannot reach B
    const double capB = loA - reach; // B features projecting below cannot reach A
    const double rB = sb.core_radius + reach, rA = sa.core_radius + reach;

    // 3. candidate features (within reach of the other core's bounding sphere and of its slab)
    std::uint16_t cva[max_shape_features], cvb[max_shape_features];
    std::uint16_t cfa[max_shape_features], cfb[max_shape_features];
    std::uint16_t cea[max_shape_features], ceb[max_shape_features];
    std::size_t nva = 0, nvb = 0, nfa = 0, nfb = 0, nea = 0, neb = 0;
    for (std::size_t i = 0; i < sa.nv; ++i)
        if (pa[i] <= capA && (a.v[i] - b.x).squaredNorm() <= rB * rB)
            cva[nva++] = static_cast<std::uint16_t>(i);
    for (std::size_t j = 0; j < sb.nv; ++j)
        if (pb[j] >= capB && (b.v[j] - a.x).squaredNorm() <= rA * rA)
            cvb[nvb++] = static_cast<std::uint16_t>(j);
    if (nvb > 0)
        for (std::size_t f = 0; f < sa.nf; ++f) {
            const std::size_t g = sa.f0 + f;
            const std::uint16_t* l = T.loop.data() + T.face_loop[g];
            double lo = pa[l[0]];
            for (std::size_t k = 1; k < T.face_nv[g]; ++k) lo = std::min(lo, pa[l[k]]);
            const double r = T.face_radius[g] + rB;
            if (lo <= capA && (a.fc[f] - b.x).squaredNorm() <= r * r)
                cfa[nfa++] = static_cast<std::uint16_t>(f);
        }
    if (nva > 0)
        for (std::size_t f = 0; f < sb.nf; ++f) {
            const std::size_t g = sb.f0 + f;
            const std::uint16_t* l = T.loop.data() + T.face_loop[g];
            double hi = pb[l[0]];
            for (std::size_t k = 1; k < T.face_nv[g]; ++k) hi = std::max(hi, pb[l[k]]);
            const double r = T.face_radius[g] + rA;
            if (hi >= capB && (b.fc[f] - a.x).squaredNorm() <= r * r)
                cfb[nfb++] = static_cast<std::uint16_t>(f);
        }
    for (std::size_t e = 0; e < sa.ne; ++e) {
        const auto& ev = T.edge_vert[sa.e0 + e];
        if (std::min(pa[ev[0]], pa[ev[1]]) > capA) continue;
        const double r = T.edge_half[sa.e0 + e] + rB;
        if ((0.5 * (a.v[ev[0]] + a.v[ev[1]]) - b.x).squaredNorm() <= r * r)
            cea[nea++] = static_cast<std::uint16_t>(e);
    }
    Vec3 mb[max_shape_features];
    if (nea > 0)
        for (std::size_t e = 0; e < sb.ne; ++e) {
            const auto& ev = T.edge_vert[sb.e0 + e];
            if (std::max(pb[ev[0]], pb[ev[1]]) < capB) continue;
            const double r = T.edge_half[sb.e0 + e] + rA;
            const Vec3 m = 0.5 * (b.v[ev[0]] + b.v[ev[1]]);
            if ((m - a.x).squaredNorm() <= r * r) {
                mb[neb] = m;
                ceb[neb++] = static_cast<std::uint16_t>(e);
            }
        }

    std::size_t count = 0;
    std::uint64_t vf = 0, ee = 0;
    Vec3 q = Vec3::Zero();
    double s = 0;
    // 4a. vertex(A) - face(B)
    for (std::size_t ii = 0; ii < nva; ++ii) {
        const std::uint16_t i = cva[ii];
        const Vec3& p = a.v[i];
        for (std::size_t ff = 0; ff < nfb; ++ff) {
            const std::uint16_t f = cfb[ff];
            const double sd = b.n[f].dot(p) - b.h[f];
            if (sd >= reach || sd <= -reach) continue;
            const std::size_t g = sb.f0 + f;
            const double r = T.face_radius[g] + reach;
            if ((p - b.fc[f]).squaredNorm() > r * r) continue;
            ++vf;
            const double d2 = point_polygon(p, b.v, T.loop.data() + T.face_loop[g], T.face_nv[g],
                                            b.n[f], b.h[f], q, s);
            if (d2 < reach2) {
                if (count < cap)
                    fill(out[count], PairType::vertex_face, i, f, p, q, d2, Ra, Rb, b.n[f]);
                ++count;
            }
        }
    }
    // 4b. face(A) - vertex(B)
    for (std::size_t ff = 0; ff < nfa; ++ff) {
        const std::uint16_t f = cfa[ff];
        const std::size_t g = sa.f0 + f;
        const double r = T.face_radius[g] + reach;
        for (std::size_t jj = 0; jj < nvb; ++jj) {
            const std::uint16_t j = cvb[jj];
            const Vec3& p = b.v[j];
            const double sd = a.n[f].dot(p) - a.h[f];
            if (sd >= reach || sd <= -reach) continue;
            if ((p - a.fc[f]).squaredNorm() > r * r) continue;
            ++vf;
            const double d2 = point_polygon(p, a.v, T.loop.data() + T.face_loop[g], T.face_nv[g],
                                            a.n[f], a.h[f], q, s);
            if (d2 < reach2) {
                if (count < cap)
                    fill(out[count], PairType::face_vertex, f, j, q, p, d2, Ra, Rb, Vec3(-a.n[f]));
                ++count;
            }
        }
    }
    // 4c. edge(A) - edge(B)
    for (std::size_t ii = 0; ii < nea; ++ii) {
        const std::uint16_t e = cea[ii];
        const auto& ev = T.edge_vert[sa.e0 + e];
        const Vec3 &a0 = a.v[ev[0]], &a1 = a.v[ev[1]];
        const Vec3 ma = 0.5 * (a0 + a1);
        const double ha = T.edge_half[sa.e0 + e] + reach;
        for (std::size_t jj = 0; jj < neb; ++jj) {
            const std::uint16_t k = ceb[jj];
            const double r = ha + T.edge_half[sb.e0 + k];
            if ((ma - mb[jj]).squaredNorm() > r * r) continue;
            const auto& fv = T.edge_vert[sb.e0 + k];
            const Vec3 &b0 = b.v[fv[0]], &b1 = b.v[fv[1]];
            Vec3 cp = Vec3::Zero(), cq = Vec3::Zero();
            double ps = 0, pt = 0;
            ++ee;
            const double d2 = segment_segment(a0, a1, b0, b1, cp, cq, ps, pt);
            if (d2 < reach2) {
                if (count < cap)
                    fill(out[count], PairType::edge_edge, e, k, cp, cq, d2, Ra, Rb,
                         edge_fallback_normal(a1 - a0, b1 - b0, ab));
                ++count;
            }
        }
    }
    if (st) {
        st->candidates += nva + nvb + nfa + nfb + nea + neb;
        st->vf_plane += nva * nfb + nfa * nvb;
        st->ee_sphere += nea * neb;
        st->vf_tests += vf;
        st->ee_tests += ee;
        st->pairs += count;
    }
    return count;
}

} // namespace pilelab::sim::poly

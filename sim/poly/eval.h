// SPDX-License-Identifier: MIT
// Inline parts of the narrow phase (contact.h): filling a FeaturePair from closest points and
// the per-step evaluation of one listed feature pair. In a header so that the engine's pair
// loop inlines them (the out-of-line eval_feature_pair in contact.cpp is the same code).
#pragma once

#include <cmath>
#include <type_traits>

#include "sim/poly/contact.h"
#include "sim/poly/distance.h"

namespace pilelab::sim::poly {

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

/// Fills a pair from its closest points. `nf` is the normal used when the core features touch
/// (dist = 0): the face normal for vertex-face pairs, a cross product for edges; it may be a
/// callable returning it (evaluated only then).
template <class NF>
[[gnu::always_inline]] inline void fill(FeaturePair& o, PairType t, std::uint16_t fa, std::uint16_t fb, const Vec3& pa,
                 const Vec3& pb, double d2, double Ra, double Rb, const NF& nf) {
    o.type = t;
    o.fa = fa;
    o.fb = fb;
    o.pa = pa;
    o.pb = pb;
    const double d = std::sqrt(d2);
    o.dist = d;
    o.delta = Ra + Rb - d;
    if (d > 0) {
        o.n = (pa - pb) / d;
    } else if constexpr (std::is_invocable_v<const NF&>) {
        o.n = nf();
    } else {
        o.n = nf;
    }
    // Radical plane of the spheres (pa, Ra) and (pb, Rb) (spheropolyhedra.md 4); for features
    // closer than 1e-6 (Ra + Rb) the middle of the overlap, which is its limit for Ra = Rb.
    const double x = d > 1e-6 * (Ra + Rb) ? (Ra * Ra - Rb * Rb + d2) / (2 * d) : Ra - 0.5 * o.delta;
    o.c = pa - x * o.n;
}

/// eval_feature_pair (contact.h) with the lower bound always returned in `low`.
[[gnu::always_inline]] inline bool eval_feature_pair_inline(const GrainView& a, const GrainView& b, PairType type,
                                     std::uint16_t fa, std::uint16_t fb, FeaturePair& out,
                                     double margin, double& low) {
    const ShapeTable& T = *a.table;
    const ShapeRecord& sa = *a.shape;
    const ShapeRecord& sb = *b.shape;
    const double Ra = sa.sphero_radius, Rb = sb.sphero_radius;
    const double reach = Ra + Rb + margin, reach2 = reach * reach;
    Vec3 q = Vec3::Zero();
    double s = 0;
    switch (type) {
    case PairType::vertex_face: {
        const Vec3& p = a.v[fa];
        const double sd = b.n[fb].dot(p) - b.h[fb];
        if (sd >= reach || sd <= -reach) { // the plane is no farther than the polygon
            low = std::abs(sd);
            return false;
        }
        const std::size_t g = sb.f0 + fb;
        const double d2 = point_polygon(p, b.v, T.loop.data() + T.face_loop[g], T.face_nv[g],
                                        b.n[fb], b.h[fb], q, s);
        low = std::sqrt(d2);
        if (d2 >= reach2) return false;
        fill(out, type, fa, fb, p, q, d2, Ra, Rb, b.n[fb]);
        return true;
    }
    case PairType::face_vertex: {
        const Vec3& p = b.v[fb];
        const double sd = a.n[fa].dot(p) - a.h[fa];
        if (sd >= reach || sd <= -reach) {
            low = std::abs(sd);
            return false;
        }
        const std::size_t g = sa.f0 + fa;
        const double d2 = point_polygon(p, a.v, T.loop.data() + T.face_loop[g], T.face_nv[g],
                                        a.n[fa], a.h[fa], q, s);
        low = std::sqrt(d2);
        if (d2 >= reach2) return false;
        fill(out, type, fa, fb, q, p, d2, Ra, Rb, Vec3(-a.n[fa]));
        return true;
    }
    case PairType::edge_edge: {
        const auto& ea = T.edge_vert[sa.e0 + fa];
        const auto& eb = T.edge_vert[sb.e0 + fb];
        const Vec3 &a0 = a.v[ea[0]], &a1 = a.v[ea[1]], &b0 = b.v[eb[0]], &b1 = b.v[eb[1]];
        const double hh = T.edge_half[sa.e0 + fa] + T.edge_half[sb.e0 + fb];
        const double r = hh + reach;
        const double m2 = (0.5 * (a0 + a1 - b0 - b1)).squaredNorm();
        if (m2 >= r * r) { // points of the edges lie within their half lengths of the midpoints
            low = std::sqrt(m2) - hh;
            return false;
        }
        Vec3 cp = Vec3::Zero(), cq = Vec3::Zero();
        double ps = 0, pt = 0;
        const double d2 = segment_segment(a0, a1, b0, b1, cp, cq, ps, pt);
        low = std::sqrt(d2);
        if (d2 >= reach2) return false;
        fill(out, type, fa, fb, cp, cq, d2, Ra, Rb,
             [&] { return edge_fallback_normal(a1 - a0, b1 - b0, a.x - b.x); });
        return true;
    }
    }
    return false;
}

} // namespace pilelab::sim::poly

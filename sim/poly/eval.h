// SPDX-License-Identifier: MIT
// Inline parts of the narrow phase (contact.h): filling a FeaturePair from closest points and
// the per-step evaluation of one listed feature pair. In a header so that the engine's pair
// loop inlines them (the out-of-line eval_feature_pair in contact.cpp is the same code).
#pragma once

#include <cmath>
#include <limits>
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
[[gnu::always_inline]] inline void fill(FeaturePair& o, PairType t, std::uint16_t fa,
                                        std::uint16_t fb, const Vec3& pa, const Vec3& pb, double d2,
                                        double Ra, double Rb, const NF& nf) {
    o.type = t;
    o.fa = fa;
    o.fb = fb;
    o.pa = pa;
    o.pb = pb;
    const double d = std::sqrt(d2);
    const double inv_d = d > 0 ? 1.0 / d : 0.0; // one division for the normal and the plane
    o.dist = d;
    o.delta = Ra + Rb - d;
    if (d > 0) {
        o.n = (pa - pb) * inv_d;
    } else if constexpr (std::is_invocable_v<const NF&>) {
        o.n = nf();
    } else {
        o.n = nf;
    }
    // Radical plane of the spheres (pa, Ra) and (pb, Rb) (spheropolyhedra.md 4); for features
    // closer than 1e-6 (Ra + Rb) the middle of the overlap, which is its limit for Ra = Rb.
    const double x =
        d > 1e-6 * (Ra + Rb) ? (Ra * Ra - Rb * Rb + d2) * (0.5 * inv_d) : Ra - 0.5 * o.delta;
    o.c = pa - x * o.n;
}

/// Vertex p against face f of grain g: false (with the plane distance as `low`) if the face's
/// plane is beyond the reach, else the squared distance d2 to the polygon and its closest point
/// q, low = sqrt(d2), and whether d2 < reach2.
///
/// With a cache (InsideCache, the engine's narrow phase): `ic->bound` is a lower bound of the
/// projection's margin inside the polygon plus the pair's relative path at the time it was
/// computed (-inf: none). While it exceeds the path now (ic->path) by 1e-12 m, the projection
/// is still inside and the polygon's edge tests are skipped: q = p - sd n, d2 = sd^2, exactly
/// what they would give. After a full test, the bound is renewed. Why the margin falls by at
/// most (1 + |sd| / r) times the path since: the signed distance of p from an edge line is its
/// distance from a plane fixed in the face's grain, so it changes by at most the motion of p
/// relative to the point of that grain where p projected (a point of its face, so of its core),
/// which the pair's relative path bounds, plus |sd| times the turn of the normal, at most the
/// rotation chord path / r (r = the face grain's bounding radius). The bound stored is
/// margin (1 - |sd| / r) + path, below margin / (1 + |sd| / r) + path.
struct InsideCache {
    double* bound = nullptr; ///< per feature pair: margin (1 - |sd| / r) + path then (m)
    double path = 0;         ///< the pair's relative path now (m)
    double inv_r = 0;        ///< 1 / bounding radius of the face's grain (1/m)
    bool on = true;          ///< false: bounds kept but never used (every edge tested)
    std::uint64_t hits = 0;  ///< edge tests skipped
};

template <bool Cached = false>
[[gnu::always_inline]] inline bool
vertex_vs_face(const Vec3& p, const GrainView& g, std::uint16_t f, double reach, double reach2,
               Vec3& q, double& d2, double& low, InsideCache* ic = nullptr) {
    const double sd = g.n[f].dot(p) - g.h[f];
    if (sd >= reach || sd <= -reach) { // the plane is no farther than the polygon
        low = std::abs(sd);
        return false;
    }
    const ShapeTable& T = *g.table;
    const std::size_t gf = g.shape->f0 + f;
    double s = 0;
    if constexpr (Cached) {
        if (ic->on && *ic->bound - ic->path > 1e-12) { // still inside: the edge tests' result
            q = p - sd * g.n[f];
            d2 = sd * sd;
            ++ic->hits;
        } else {
            double inside = 0;
            d2 =
                point_polygon<true>(p, g.v, T.loop.data() + T.face_loop[gf], T.face_nv[gf], g.n[f],
                                    g.h[f], q, s, T.loop_inv_len.data() + T.face_loop[gf], &inside);
            *ic->bound = inside > 0 ? inside * (1.0 - std::abs(sd) * ic->inv_r) + ic->path
                                    : -std::numeric_limits<double>::infinity();
        }
    } else {
        (void)ic;
        d2 = point_polygon(p, g.v, T.loop.data() + T.face_loop[gf], T.face_nv[gf], g.n[f], g.h[f],
                           q, s);
    }
    low = std::sqrt(d2);
    return d2 < reach2;
}

/// eval_feature_pair (contact.h) with the lower bound always returned in `low`; Cached: the
/// vertex-face pairs use the inside cache (vertex_vs_face; that of the face's grain: ic_a for
/// face-vertex pairs, ic_b for vertex-face ones).
template <bool Cached = false>
[[gnu::always_inline]] inline bool
eval_feature_pair_inline(const GrainView& a, const GrainView& b, PairType type, std::uint16_t fa,
                         std::uint16_t fb, FeaturePair& out, double margin, double& low,
                         InsideCache* ic_a = nullptr, InsideCache* ic_b = nullptr) {
    const ShapeTable& T = *a.table;
    const ShapeRecord& sa = *a.shape;
    const ShapeRecord& sb = *b.shape;
    const double Ra = sa.sphero_radius, Rb = sb.sphero_radius;
    const double reach = Ra + Rb + margin, reach2 = reach * reach;
    Vec3 q = Vec3::Zero();
    double d2 = 0;
    switch (type) {
    case PairType::vertex_face: {
        const Vec3& p = a.v[fa];
        if (!vertex_vs_face<Cached>(p, b, fb, reach, reach2, q, d2, low, ic_b)) return false;
        fill(out, type, fa, fb, p, q, d2, Ra, Rb, b.n[fb]);
        return true;
    }
    case PairType::face_vertex: {
        const Vec3& p = b.v[fb];
        if (!vertex_vs_face<Cached>(p, a, fa, reach, reach2, q, d2, low, ic_a)) return false;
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
        d2 = segment_segment(a0, a1, b0, b1, cp, cq, ps, pt);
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

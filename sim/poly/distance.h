// SPDX-License-Identifier: MIT
// Exact distances between the features of polyhedral cores, with closest points
// (spheropolyhedra.md 3.2). All return the squared distance; no allocation, no NaN paths:
// parallel and zero-length edges are detected explicitly.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>

#include "sim/types.h"

namespace pilelab::sim::poly {

/// Vertex - vertex: |p - q|^2.
inline double point_point(const Vec3& p, const Vec3& q) {
    return (p - q).squaredNorm();
}

/// Vertex - edge: closest point q = a + t (b - a), t = clamp((p - a).e / e.e, 0, 1); a
/// zero-length edge gives t = 0.
[[gnu::always_inline]] inline double point_segment(const Vec3& p, const Vec3& a, const Vec3& b,
                                                   Vec3& q, double& t) {
    const Vec3 e = b - a;
    const double ee = e.squaredNorm();
    t = 0;
    if (ee > 0) t = std::clamp((p - a).dot(e) / ee, 0.0, 1.0);
    q = a + t * e;
    return (p - q).squaredNorm();
}

/// Edge - edge: closest points cp = p0 + s (p1 - p0), cq = q0 + t (q1 - q0).
/// Non-parallel edges: the line parameter s* = (b f - c e)/den clamped, then t from s and the
/// re-clamp of Ericson (Real-Time Collision Detection, 5.1.9), which is exact for segments;
/// den = a e - b^2 and the numerator are evaluated as cross products, so edges a few 1e-13 rad
/// from parallel are still exact to rounding. den is tested explicitly (never NaN): below
/// 1e-26 a e (|sin| <= 1e-13) the edges are parallel and the closest pair is taken at the middle
/// of the overlap of their projections (a stable contact point for collinear or side-by-side
/// edges; every overlapping pair is at the same distance) or at the nearest ends.
/// Zero-length edges (a or e <= 1e-24 (a + e)) reduce to point - segment.
[[gnu::always_inline]] inline double segment_segment(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                                     const Vec3& q1, Vec3& cp, Vec3& cq, double& s,
                                                     double& t) {
    const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
    const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
    const double tiny = 1e-24 * (a + e);
    if (a <= tiny && e <= tiny) {
        s = t = 0;
    } else if (a <= tiny) {
        s = 0;
        t = std::clamp(f / e, 0.0, 1.0);
    } else if (e <= tiny) {
        t = 0;
        s = std::clamp(-d1.dot(r) / a, 0.0, 1.0);
    } else {
        const double b = d1.dot(d2), c = d1.dot(r);
        // den = a e - b^2 = |d1 x d2|^2 and the numerator b f - c e = -((r x d2) . (d1 x d2)),
        // both from cross products: no cancellation, so nearly parallel edges stay accurate
        const Vec3 nn = d1.cross(d2);
        const double den = nn.squaredNorm();
        if (den > 1e-26 * a * e) {
            s = std::clamp(-r.cross(d2).dot(nn) / den, 0.0, 1.0);
            t = (b * s + f) / e;
            if (t < 0) {
                t = 0;
                s = std::clamp(-c / a, 0.0, 1.0);
            } else if (t > 1) {
                t = 1;
                s = std::clamp((b - c) / a, 0.0, 1.0);
            }
        } else {
            // parallel (|sin| <= 1e-13): q0, q1 project to s = -c/a and (b - c)/a on the line
            // of the first edge; take the middle of the overlap, or the nearest ends
            const double sa = -c / a, sb = (b - c) / a;
            const double lo = std::max(0.0, std::min(sa, sb)), hi = std::min(1.0, std::max(sa, sb));
            if (lo <= hi)
                s = 0.5 * (lo + hi);
            else
                s = std::min(sa, sb) > 1.0 ? 1.0 : 0.0;
            t = std::clamp((d2.dot(p0 + s * d1 - q0)) / e, 0.0, 1.0);
            s = std::clamp(d1.dot(q0 + t * d2 - p0) / a, 0.0, 1.0);
        }
    }
    cp = p0 + s * d1;
    cq = q0 + t * d2;
    return (cp - cq).squaredNorm();
}

/// Vertex - face: p against the convex planar polygon v[loop[0..m)] (CCW about the unit normal
/// n, plane n . x = h). The projection p^ = p - (n . p - h) n is inside if
/// ((v_{k+1} - v_k) x (p^ - v_k)) . n >= 0 for every k; then q = p^. Otherwise the nearest point
/// is on an edge whose test failed (for a convex polygon the edges that pass cannot hold it),
/// which is the same result as MechSys' minimum over all the face's edges. `s_out` receives the
/// signed plane distance n . p - h.
/// With Slack, `inside` receives min_k of the signed distance of p^ from edge line k (the test
/// value times inv_len[k], 1/edge length): > 0 only if p^ is inside, by that margin (m).
template <bool Slack = false, class Index>
[[gnu::always_inline]] inline double point_polygon(const Vec3& p, const Vec3* v, const Index* loop,
                                                   std::size_t m, const Vec3& n, double h, Vec3& q,
                                                   double& s_out, const double* inv_len = nullptr,
                                                   double* inside = nullptr) {
    const double s = n.dot(p) - h;
    s_out = s;
    const Vec3 ph = p - s * n;
    double best = -1;
    double slack = std::numeric_limits<double>::infinity();
    const Vec3* pa = &v[loop[0]];
    for (std::size_t k = 0; k < m; ++k) {
        const Vec3& a = *pa;
        const Vec3* pb = &v[loop[k + 1 == m ? 0 : k + 1]];
        const Vec3& b = *pb;
        pa = pb;
        const double side = (b - a).cross(ph - a).dot(n);
        if constexpr (Slack) slack = std::min(slack, side * inv_len[k]);
        if (side < 0) {
            Vec3 c = Vec3::Zero();
            double t = 0;
            const double d2 = point_segment(p, a, b, c, t);
            if (best < 0 || d2 < best) {
                best = d2;
                q = c;
            }
        }
    }
    if constexpr (Slack) *inside = best < 0 ? slack : -std::numeric_limits<double>::infinity();
    if (best < 0) {
        q = ph;
        return s * s;
    }
    return best;
}

} // namespace pilelab::sim::poly

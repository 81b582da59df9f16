// SPDX-License-Identifier: MIT
// Feature-pair enumeration with culling (see contact.h).
#include "sim/poly/contact.h"

#include <cmath>
#include <limits>

#include "sim/poly/distance.h"
#include "sim/poly/eval.h"

namespace pilelab::sim::poly {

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

bool feature_pair_geometry(const GrainView& a, const GrainView& b, PairType type, std::uint16_t fa,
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
             [&] { return edge_fallback_normal(a1 - a0, b1 - b0, a.x - b.x); });
        break;
    }
    }
    return out.delta > 0;
}

bool eval_feature_pair(const GrainView& a, const GrainView& b, PairType type, std::uint16_t fa,
                       std::uint16_t fb, FeaturePair& out, double margin, double* dist_lower) {
    double scratch = 0;
    return eval_feature_pair_inline(a, b, type, fa, fb, out, margin,
                                    dist_lower ? *dist_lower : scratch);
}

namespace {

/// Axis-aligned box in the contact frame.
struct Box {
    Vec3 lo, hi;
};

inline bool overlap(const Box& a, const Box& b, double r) {
    return a.lo.x() <= b.hi.x() + r && b.lo.x() <= a.hi.x() + r && a.lo.y() <= b.hi.y() + r &&
           b.lo.y() <= a.hi.y() + r && a.lo.z() <= b.hi.z() + r && b.lo.z() <= a.hi.z() + r;
}

inline bool inside(const Vec3& p, const Box& b, double r) {
    return p.x() >= b.lo.x() - r && p.x() <= b.hi.x() + r && p.y() >= b.lo.y() - r &&
           p.y() <= b.hi.y() + r && p.z() >= b.lo.z() - r && p.z() <= b.hi.z() + r;
}

/// Box of a face loop from the contact-frame vertex coordinates.
inline Box loop_box(const Vec3* c, const std::uint16_t* l, std::size_t m) {
    Box b{c[l[0]], c[l[0]]};
    for (std::size_t k = 1; k < m; ++k) {
        b.lo = b.lo.cwiseMin(c[l[k]]);
        b.hi = b.hi.cwiseMax(c[l[k]]);
    }
    return b;
}

} // namespace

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

    // 2. contact frame: u along the centre line (B to A), e1, e2 across it, origin at x_B.
    //    Vertex coordinates in this frame give a slab along u and boxes for every feature.
    const double D = std::sqrt(D2);
    const Vec3 u = D > 0 ? Vec3(ab / D) : Vec3::UnitZ();
    const Vec3 e1 = (std::abs(u.x()) < 0.6 ? Vec3::UnitX() : Vec3::UnitY()).cross(u).normalized();
    const Vec3 e2 = u.cross(e1);
    Vec3 ca[max_shape_features], cb[max_shape_features];
    Box boxA{Vec3::Constant(1e300), Vec3::Constant(-1e300)}, boxB = boxA;
    for (std::size_t i = 0; i < sa.nv; ++i) {
        const Vec3 r = a.v[i] - b.x;
        ca[i] = Vec3(u.dot(r), e1.dot(r), e2.dot(r));
        boxA.lo = boxA.lo.cwiseMin(ca[i]);
        boxA.hi = boxA.hi.cwiseMax(ca[i]);
    }
    for (std::size_t j = 0; j < sb.nv; ++j) {
        const Vec3 r = b.v[j] - b.x;
        cb[j] = Vec3(u.dot(r), e1.dot(r), e2.dot(r));
        boxB.lo = boxB.lo.cwiseMin(cb[j]);
        boxB.hi = boxB.hi.cwiseMax(cb[j]);
    }
    if (!overlap(boxA, boxB, reach)) { // the cores' boxes are further apart than the reach
        if (st) ++st->slab_culled;
        return 0;
    }
    const Vec3 xa(D, 0, 0); // A's centre in the frame
    const double rB2 = (sb.core_radius + reach) * (sb.core_radius + reach);
    const double rA2 = (sa.core_radius + reach) * (sa.core_radius + reach);

    // 3. candidate features: inside the other core's box and sphere, grown by the reach
    std::uint16_t cva[max_shape_features], cvb[max_shape_features];
    std::uint16_t cfa[max_shape_features], cfb[max_shape_features];
    std::uint16_t cea[max_shape_features], ceb[max_shape_features];
    Box bfa[max_shape_features], bfb[max_shape_features];
    Box bea[max_shape_features], beb[max_shape_features];
    std::size_t nva = 0, nvb = 0, nfa = 0, nfb = 0, nea = 0, neb = 0;
    for (std::size_t i = 0; i < sa.nv; ++i)
        if (inside(ca[i], boxB, reach) && ca[i].squaredNorm() <= rB2)
            cva[nva++] = static_cast<std::uint16_t>(i);
    for (std::size_t j = 0; j < sb.nv; ++j)
        if (inside(cb[j], boxA, reach) && (cb[j] - xa).squaredNorm() <= rA2)
            cvb[nvb++] = static_cast<std::uint16_t>(j);
    if (nvb > 0)
        for (std::size_t f = 0; f < sa.nf; ++f) {
            const std::size_t g = sa.f0 + f;
            const Box bx = loop_box(ca, T.loop.data() + T.face_loop[g], T.face_nv[g]);
            if (!overlap(bx, boxB, reach)) continue;
            bfa[nfa] = bx;
            cfa[nfa++] = static_cast<std::uint16_t>(f);
        }
    if (nva > 0)
        for (std::size_t f = 0; f < sb.nf; ++f) {
            const std::size_t g = sb.f0 + f;
            const Box bx = loop_box(cb, T.loop.data() + T.face_loop[g], T.face_nv[g]);
            if (!overlap(bx, boxA, reach)) continue;
            bfb[nfb] = bx;
            cfb[nfb++] = static_cast<std::uint16_t>(f);
        }
    for (std::size_t e = 0; e < sa.ne; ++e) {
        const auto& ev = T.edge_vert[sa.e0 + e];
        const Box bx{ca[ev[0]].cwiseMin(ca[ev[1]]), ca[ev[0]].cwiseMax(ca[ev[1]])};
        if (!overlap(bx, boxB, reach)) continue;
        bea[nea] = bx;
        cea[nea++] = static_cast<std::uint16_t>(e);
    }
    if (nea > 0)
        for (std::size_t e = 0; e < sb.ne; ++e) {
            const auto& ev = T.edge_vert[sb.e0 + e];
            const Box bx{cb[ev[0]].cwiseMin(cb[ev[1]]), cb[ev[0]].cwiseMax(cb[ev[1]])};
            if (!overlap(bx, boxA, reach)) continue;
            beb[neb] = bx;
            ceb[neb++] = static_cast<std::uint16_t>(e);
        }

    std::size_t count = 0;
    std::uint64_t vf = 0, ee = 0, vfp = 0, eeb = 0;
    Vec3 q = Vec3::Zero();
    double s = 0;
    // 4a. vertex(A) - face(B): face box, face plane, exact distance
    for (std::size_t ii = 0; ii < nva; ++ii) {
        const std::uint16_t i = cva[ii];
        const Vec3& p = a.v[i];
        for (std::size_t ff = 0; ff < nfb; ++ff) {
            if (!inside(ca[i], bfb[ff], reach)) continue;
            const std::uint16_t f = cfb[ff];
            ++vfp;
            const double sd = b.n[f].dot(p) - b.h[f];
            if (sd >= reach || sd <= -reach) continue;
            const std::size_t g = sb.f0 + f;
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
        for (std::size_t jj = 0; jj < nvb; ++jj) {
            const std::uint16_t j = cvb[jj];
            if (!inside(cb[j], bfa[ff], reach)) continue;
            ++vfp;
            const Vec3& p = b.v[j];
            const double sd = a.n[f].dot(p) - a.h[f];
            if (sd >= reach || sd <= -reach) continue;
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
    // 4c. edge(A) - edge(B): edge boxes, exact distance
    for (std::size_t ii = 0; ii < nea; ++ii) {
        const std::uint16_t e = cea[ii];
        const auto& ev = T.edge_vert[sa.e0 + e];
        const Vec3 &a0 = a.v[ev[0]], &a1 = a.v[ev[1]];
        for (std::size_t jj = 0; jj < neb; ++jj) {
            if (!overlap(bea[ii], beb[jj], reach)) continue;
            ++eeb;
            const std::uint16_t k = ceb[jj];
            const auto& fv = T.edge_vert[sb.e0 + k];
            const Vec3 &b0 = b.v[fv[0]], &b1 = b.v[fv[1]];
            Vec3 cp = Vec3::Zero(), cq = Vec3::Zero();
            double ps = 0, pt = 0;
            ++ee;
            const double d2 = segment_segment(a0, a1, b0, b1, cp, cq, ps, pt);
            if (d2 < reach2) {
                if (count < cap)
                    fill(out[count], PairType::edge_edge, e, k, cp, cq, d2, Ra, Rb,
                         [&] { return edge_fallback_normal(a1 - a0, b1 - b0, ab); });
                ++count;
            }
        }
    }
    if (st) {
        st->candidates += nva + nvb + nfa + nfb + nea + neb;
        st->vf_box += vfp;
        st->ee_box += eeb;
        st->vf_tests += vf;
        st->ee_tests += ee;
        st->pairs += count;
    }
    return count;
}

} // namespace pilelab::sim::poly

// SPDX-License-Identifier: MIT
// Helpers shared by the test_poly_*.cpp tests: an independent integration of the mass properties
// of a dilated polyhedron (exact chords along z on an x-y grid), posed grains with owned
// buffers, and a brute-force feature-pair enumeration.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/poly/contact.h"
#include "sim/poly/distance.h"
#include "sim/poly/mass.h"
#include "sim/poly/polyhedron.h"
#include "sim/poly/shape_table.h"

namespace pilelab::sim::poly::test {

/// Distance from x to the convex polyhedron P (0 inside): the minimum over the faces of the
/// point-polygon distance.
inline double dist_to_core(const Vec3& x, const ConvexPolyhedron& P) {
    bool inside = true;
    for (std::size_t f = 0; f < P.num_faces() && inside; ++f)
        inside = P.normal[f].dot(x) <= P.offset[f];
    if (inside) return 0;
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t f = 0; f < P.num_faces(); ++f) {
        Vec3 q = Vec3::Zero();
        double s = 0;
        best = std::min(best, point_polygon(x, P.vertices.data(), P.face_loop(f), P.face_size(f),
                                            P.normal[f], P.offset[f], q, s));
    }
    return std::sqrt(best);
}

/// Mass properties of {x : dist(x, P) <= R} (the inside test of the dilated grain) by the
/// midpoint rule on an x-y grid of spacing h, each grid column integrated exactly along z: the
/// chord [z1, z2] comes from golden-section minimisation of the convex function
/// f(z) = dist - R and bisection of its two roots (to 1e-13 of the extent). The grid is offset
/// by `shift` (a fraction of h) so that it is not aligned with the body.
inline MassProperties chord_integrate(const ConvexPolyhedron& P, double R, double h,
                                      double shift = 0.37) {
    Vec3 lo = P.vertices[0], hi = P.vertices[0];
    for (const Vec3& v : P.vertices) {
        lo = lo.cwiseMin(v);
        hi = hi.cwiseMax(v);
    }
    lo.array() -= R;
    hi.array() += R;
    const double ext = (hi - lo).maxCoeff();
    double V = 0;
    Vec3 M = Vec3::Zero();
    Mat3 S = Mat3::Zero();
    const int nx = static_cast<int>(std::ceil((hi.x() - lo.x()) / h)) + 1;
    const int ny = static_cast<int>(std::ceil((hi.y() - lo.y()) / h)) + 1;
    for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j) {
            const double x = lo.x() + (i + shift) * h, y = lo.y() + (j + shift) * h;
            auto f = [&](double z) { return dist_to_core(Vec3(x, y, z), P) - R; };
            double a = lo.z(), b = hi.z();
            const double g = 0.5 * (std::sqrt(5.0) - 1);
            double c = b - g * (b - a), d = a + g * (b - a), fc = f(c), fd = f(d);
            while (b - a > 1e-13 * ext) {
                if (fc < 0 || fd < 0) break;
                if (fc < fd) {
                    b = d;
                    d = c;
                    fd = fc;
                    c = b - g * (b - a);
                    fc = f(c);
                } else {
                    a = c;
                    c = d;
                    fc = fd;
                    d = a + g * (b - a);
                    fd = f(d);
                }
            }
            double zm;
            if (fc < 0)
                zm = c;
            else if (fd < 0)
                zm = d;
            else
                continue; // the column misses the body
            double u = lo.z(), w = zm;
            while (w - u > 1e-13 * ext) {
                const double mid = 0.5 * (u + w);
                (f(mid) < 0 ? w : u) = mid;
            }
            const double z1 = 0.5 * (u + w);
            u = zm;
            w = hi.z();
            while (w - u > 1e-13 * ext) {
                const double mid = 0.5 * (u + w);
                (f(mid) < 0 ? u : w) = mid;
            }
            const double z2 = 0.5 * (u + w);
            const double A = h * h, L = z2 - z1, Z1 = (z2 * z2 - z1 * z1) / 2,
                         Z2 = (z2 * z2 * z2 - z1 * z1 * z1) / 3;
            V += A * L;
            M += A * Vec3(x * L, y * L, Z1);
            S(0, 0) += A * x * x * L;
            S(1, 1) += A * y * y * L;
            S(2, 2) += A * Z2;
            S(0, 1) += A * x * y * L;
            S(0, 2) += A * x * Z1;
            S(1, 2) += A * y * Z1;
        }
    S(1, 0) = S(0, 1);
    S(2, 0) = S(0, 2);
    S(2, 1) = S(1, 2);
    MassProperties r;
    r.volume = V;
    r.centroid = M / V;
    const Mat3 Sc = S - V * r.centroid * r.centroid.transpose();
    r.inertia = Sc.trace() * Mat3::Identity() - Sc;
    return r;
}

/// A grain at a pose with its own world-feature buffers.
struct PosedGrain {
    std::vector<Vec3> v, n, fc;
    std::vector<double> h;
    GrainView view;
    PosedGrain(const ShapeTable& t, std::uint32_t s, const Vec3& x, const Quat& q)
        : v(t.shapes[s].nv), n(t.shapes[s].nf), fc(t.shapes[s].nf), h(t.shapes[s].nf) {
        pose_features(t, s, x, q, v.data(), n.data(), h.data(), fc.data());
        view.table = &t;
        view.shape = &t.shapes[s];
        view.x = x;
        view.v = v.data();
        view.n = n.data();
        view.h = h.data();
        view.fc = fc.data();
    }
    PosedGrain(const PosedGrain&) = delete;
    PosedGrain& operator=(const PosedGrain&) = delete;
};

/// Every vertex-face, face-vertex and edge-edge pair within reach, without any culling.
inline std::vector<FeaturePair> brute_force_pairs(const GrainView& a, const GrainView& b,
                                                  double margin) {
    std::vector<FeaturePair> out;
    const double reach = a.shape->sphero_radius + b.shape->sphero_radius + margin;
    FeaturePair fp;
    for (std::uint16_t i = 0; i < a.shape->nv; ++i)
        for (std::uint16_t f = 0; f < b.shape->nf; ++f) {
            feature_pair_geometry(a, b, PairType::vertex_face, i, f, fp);
            if (fp.dist < reach) out.push_back(fp);
        }
    for (std::uint16_t f = 0; f < a.shape->nf; ++f)
        for (std::uint16_t j = 0; j < b.shape->nv; ++j) {
            feature_pair_geometry(a, b, PairType::face_vertex, f, j, fp);
            if (fp.dist < reach) out.push_back(fp);
        }
    for (std::uint16_t e = 0; e < a.shape->ne; ++e)
        for (std::uint16_t k = 0; k < b.shape->ne; ++k) {
            feature_pair_geometry(a, b, PairType::edge_edge, e, k, fp);
            if (fp.dist < reach) out.push_back(fp);
        }
    return out;
}

/// Rotation by angle (rad) about axis.
inline Quat axis_angle(double angle, const Vec3& axis) {
    return Quat(Eigen::AngleAxisd(angle, axis.normalized()));
}

} // namespace pilelab::sim::poly::test

// SPDX-License-Identifier: MIT
// Feature distance functions against brute-force sampling of both features. The sampled
// minimum is never below the true one and exceeds it by at most the covering radius of the
// samples: (L1 + L2)/(2N) for two segments sampled at N+1 points each, L/(2N) for one segment,
// (|e1| + |e2|)/N for a triangle sampled on a barycentric grid of step 1/N.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "sim/poly/distance.h"
#include "sim/random.h"

using namespace pilelab::sim;
using namespace pilelab::sim::poly;

namespace {

Vec3 rvec(Rng& rng, double s = 1.0) {
    return Vec3(rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s));
}

double brute_seg_seg(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1, int N) {
    double best = 1e300;
    for (int i = 0; i <= N; ++i) {
        const Vec3 a = p0 + (p1 - p0) * (double(i) / N);
        for (int j = 0; j <= N; ++j)
            best = std::min(best, (a - (q0 + (q1 - q0) * (double(j) / N))).squaredNorm());
    }
    return std::sqrt(best);
}

void check_seg_seg(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1, int N = 600) {
    Vec3 cp = Vec3::Zero(), cq = Vec3::Zero();
    double s = 0, t = 0;
    const double d = std::sqrt(segment_segment(p0, p1, q0, q1, cp, cq, s, t));
    REQUIRE(std::isfinite(d));
    CHECK(s >= 0);
    CHECK(s <= 1);
    CHECK(t >= 0);
    CHECK(t <= 1);
    CHECK((cp - (p0 + s * (p1 - p0))).norm() < 1e-14);
    CHECK((cq - (q0 + t * (q1 - q0))).norm() < 1e-14);
    CHECK(std::abs((cp - cq).norm() - d) < 1e-14);
    const double b = brute_seg_seg(p0, p1, q0, q1, N);
    const double tol = ((p1 - p0).norm() + (q1 - q0).norm()) / (2.0 * N);
    CHECK(d <= b + 1e-12);
    CHECK(b - d <= tol + 1e-12);
}

double brute_point_polygon(const Vec3& p, const std::vector<Vec3>& poly, int N, double& tol) {
    double best = 1e300;
    tol = 0;
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
        const Vec3 e1 = poly[k] - poly[0], e2 = poly[k + 1] - poly[0];
        tol = std::max(tol, (e1.norm() + e2.norm()) / N);
        for (int i = 0; i <= N; ++i)
            for (int j = 0; i + j <= N; ++j)
                best = std::min(
                    best,
                    (p - (poly[0] + e1 * (double(i) / N) + e2 * (double(j) / N))).squaredNorm());
    }
    return std::sqrt(best);
}

} // namespace

TEST_CASE("vertex-vertex and vertex-edge distances", "[sim][poly]") {
    CHECK(point_point(Vec3(1, 2, 3), Vec3(1, 2, 5)) == 4.0);
    Rng rng(1);
    for (int k = 0; k < 40; ++k) {
        const Vec3 p = rvec(rng), a = rvec(rng), b = k % 10 == 0 ? a : rvec(rng);
        Vec3 q = Vec3::Zero();
        double t = 0;
        const double d = std::sqrt(point_segment(p, a, b, q, t));
        CHECK(t >= 0);
        CHECK(t <= 1);
        const int N = 20000;
        double best = 1e300;
        for (int i = 0; i <= N; ++i)
            best = std::min(best, (p - (a + (b - a) * (double(i) / N))).norm());
        CHECK(d <= best + 1e-12);
        CHECK(best - d <= (b - a).norm() / (2.0 * N) + 1e-12);
        CHECK(std::abs((p - q).norm() - d) < 1e-14);
    }
}

TEST_CASE("edge-edge distance: random, parallel, collinear and zero-length edges", "[sim][poly]") {
    Rng rng(2);
    SECTION("random segments") {
        for (int k = 0; k < 30; ++k) check_seg_seg(rvec(rng), rvec(rng), rvec(rng), rvec(rng));
    }
    SECTION("crossing interiors") {
        check_seg_seg(Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(0, -1, 0.1), Vec3(0, 1, 0.1), 2000);
        check_seg_seg(Vec3(-1, 0.2, 0), Vec3(1, -0.3, 0), Vec3(0.1, -1, 0), Vec3(0, 1, 0), 2000);
    }
    SECTION("parallel and anti-parallel, side by side and staggered") {
        const Vec3 d = Vec3(1, 2, -0.5).normalized(), off = Vec3(2, -1, 0).normalized() * 0.3;
        for (double lam : {1.0, -1.0, 0.5, -2.0})
            for (double shift : {0.0, 0.4, 0.99, 1.0, 1.7, -0.6, -3.0}) {
                const Vec3 q0 = off + shift * d;
                check_seg_seg(Vec3::Zero(), d, q0, q0 + lam * d, 1000);
            }
        // the contact point of overlapping parallel edges is the middle of the overlap
        Vec3 cp = Vec3::Zero(), cq = Vec3::Zero();
        double s = 0, t = 0;
        const double d2 = segment_segment(Vec3::Zero(), Vec3(1, 0, 0), Vec3(0.3, 0.2, 0),
                                          Vec3(1.5, 0.2, 0), cp, cq, s, t);
        CHECK(d2 == Approx(0.04).epsilon(1e-14));
        CHECK(s == Approx(0.65).epsilon(1e-14));
        CHECK((cq - cp - Vec3(0, 0.2, 0)).norm() < 1e-14);
    }
    SECTION("collinear overlapping and disjoint") {
        const Vec3 a(0.1, 0.2, 0.3), d(0.5, -0.2, 0.4);
        check_seg_seg(a, a + d, a + 0.3 * d, a + 1.5 * d, 2000);
        check_seg_seg(a, a + d, a + 1.5 * d, a + 2.0 * d, 2000);
        check_seg_seg(a, a + d, a - 0.5 * d, a - 2.0 * d, 2000);
        check_seg_seg(a, a + d, a + 2.0 * d, a + 0.2 * d, 2000); // reversed, overlapping
        Vec3 cp = Vec3::Zero(), cq = Vec3::Zero();
        double s = 0, t = 0;
        CHECK(segment_segment(a, a + d, a + 1.5 * d, a + 2.0 * d, cp, cq, s, t) ==
              Approx(0.25 * d.squaredNorm()).epsilon(1e-13));
        CHECK(segment_segment(a, a + d, a + 0.3 * d, a + 1.5 * d, cp, cq, s, t) < 1e-30);
    }
    SECTION("nearly parallel") {
        const Vec3 d(1, 0, 0);
        for (double ang : {1e-15, 1e-12, 1e-10, 1e-8, 1e-6, 1e-4}) {
            const Vec3 e(std::cos(ang), std::sin(ang), 0);
            check_seg_seg(Vec3::Zero(), d, Vec3(0.2, 0.05, 0.01), Vec3(0.2, 0.05, 0.01) + e, 1000);
        }
    }
    SECTION("zero-length edges") {
        const Vec3 p(0.3, 0.4, -0.2);
        check_seg_seg(p, p, Vec3(-1, 0, 0), Vec3(1, 0, 0), 2000);
        check_seg_seg(Vec3(-1, 0, 0), Vec3(1, 0, 0), p, p, 2000);
        check_seg_seg(p, p, Vec3(0, 0, 0), Vec3(0, 0, 0), 10);
        check_seg_seg(p, p, p, p, 10);
        Vec3 cp = Vec3::Zero(), cq = Vec3::Zero();
        double s = 0, t = 0;
        CHECK(segment_segment(p, p, Vec3(2, 0, 0), Vec3(2, 0, 0), cp, cq, s, t) ==
              Approx((p - Vec3(2, 0, 0)).squaredNorm()).epsilon(1e-14));
    }
}

TEST_CASE("vertex-face distance: inside, outside, behind and on the plane", "[sim][poly]") {
    // a regular pentagon of circumradius 1, rotated and shifted
    Rng rng(3);
    const Mat3 R = Eigen::AngleAxisd(0.7, Vec3(1, -2, 0.5).normalized()).toRotationMatrix();
    const Vec3 c(0.3, -0.1, 0.2);
    std::vector<Vec3> poly;
    for (int k = 0; k < 5; ++k)
        poly.push_back(c + R * Vec3(std::cos(2 * pi * k / 5), std::sin(2 * pi * k / 5), 0));
    const Vec3 n = R * Vec3::UnitZ();
    const double h = n.dot(c);
    const std::uint32_t loop[5] = {0, 1, 2, 3, 4};
    auto check = [&](const Vec3& p) {
        Vec3 q = Vec3::Zero();
        double s = 0;
        const double d = std::sqrt(point_polygon(p, poly.data(), loop, 5, n, h, q, s));
        CHECK(s == Approx(n.dot(p) - h).margin(1e-15));
        CHECK(std::abs((p - q).norm() - d) < 1e-14);
        CHECK(std::abs(n.dot(q) - h) < 1e-14); // q lies in the face plane
        double tol;
        const double b = brute_point_polygon(p, poly, 300, tol);
        CHECK(d <= b + 1e-12);
        CHECK(b - d <= tol + 1e-12);
    };
    for (int k = 0; k < 12; ++k)
        check(c + R * Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-1, 1)));
    for (int k = 0; k < 12; ++k)
        check(c + R * Vec3(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-1, 1)));
    check(c + R * Vec3(2.0, 0.1, 0.0));   // on the plane, outside
    check(c + R * Vec3(0.1, 0.2, 0.0));   // on the plane, inside
    check(c + R * Vec3(1.0, 0.0, 0.3));   // above a vertex
    check(c + R * Vec3(-0.9, 0.0, -0.4)); // behind the plane, projecting outside
    check(c + R * Vec3(0.2, 0.1, -0.4));  // behind the plane, projecting inside
    // inside projection: the distance is the plane distance
    Vec3 q = Vec3::Zero();
    double s = 0;
    const Vec3 p = c + R * Vec3(0.1, -0.2, 0.37);
    CHECK(point_polygon(p, poly.data(), loop, 5, n, h, q, s) == Approx(0.37 * 0.37).epsilon(1e-12));
}

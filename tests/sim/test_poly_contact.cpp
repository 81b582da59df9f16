// SPDX-License-Identifier: MIT
// The feature-pair enumerator on constructed contacts of known MechSys multiplicity, its culling
// against a brute-force enumeration on Voronoi grains, and the analytic walls.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include <catch2/catch.hpp>

#include "sim/poly/contact.h"
#include "sim/poly/shape_table.h"
#include "sim/poly/voronoi_column.h"
#include "sim/poly/walls.h"
#include "sim/random.h"

#include "tests/sim/test_poly_util.h"

using namespace pilelab::sim;
using namespace pilelab::sim::poly;
using test::axis_angle;
using test::PosedGrain;

namespace {

constexpr double Rs = 0.05;  ///< rounding radius of the test boxes
constexpr double gap = 0.06; ///< core separation: delta = 2 Rs - gap = 0.04

/// A box in its own frame as a body-frame shape (the principal frame of a box is its own).
std::uint32_t add_box(ShapeTable& t, const Vec3& half) {
    const ConvexPolyhedron b = make_box(half);
    const MassProperties m = sphero_mass(b, Rs);
    return t.add_body(b, Rs, m.volume, Vec3(m.inertia(0, 0), m.inertia(1, 1), m.inertia(2, 2)));
}

struct Counts {
    int vf = 0, fv = 0, ee = 0;
    int total() const { return vf + fv + ee; }
};

Counts count(const std::vector<FeaturePair>& p) {
    Counts c;
    for (const FeaturePair& f : p) {
        if (f.type == PairType::vertex_face) ++c.vf;
        if (f.type == PairType::face_vertex) ++c.fv;
        if (f.type == PairType::edge_edge) ++c.ee;
    }
    return c;
}

std::vector<FeaturePair> pairs(const PosedGrain& a, const PosedGrain& b, double margin = 0) {
    std::vector<FeaturePair> out(max_feature_pairs(*a.view.shape, *b.view.shape));
    const std::size_t n = find_feature_pairs(a.view, b.view, margin, out.data(), out.size());
    REQUIRE(n <= out.size());
    out.resize(n);
    return out;
}

/// Every pair is at distance `gap` with delta 0.04; the contact point is the midpoint.
void check_all_at_gap(const std::vector<FeaturePair>& ps) {
    for (const FeaturePair& p : ps) {
        CHECK(p.dist == Approx(gap).epsilon(1e-12));
        CHECK(p.delta == Approx(2 * Rs - gap).epsilon(1e-12));
        CHECK(std::abs(p.n.norm() - 1) < 1e-14);
        CHECK((p.c - 0.5 * (p.pa + p.pb)).norm() < 1e-14);
        CHECK((p.pa - p.pb - p.dist * p.n).norm() < 1e-14);
    }
}

} // namespace

TEST_CASE("multiplicity: small cube face-on on a large one gives 4 vertex-face springs",
          "[sim][poly]") {
    ShapeTable t;
    const auto big = add_box(t, Vec3(1, 1, 0.5));
    const auto small = add_box(t, Vec3(0.3, 0.3, 0.3));
    const PosedGrain B(t, big, Vec3::Zero(), Quat::Identity());
    const PosedGrain A(t, small, Vec3(0.1, -0.2, 0.5 + gap + 0.3), Quat::Identity());
    const auto ps = pairs(A, B);
    const Counts c = count(ps);
    CHECK(c.vf == 4);
    CHECK(c.fv == 0);
    CHECK(c.ee == 0);
    check_all_at_gap(ps);
    for (const FeaturePair& p : ps) {
        CHECK((p.n - Vec3::UnitZ()).norm() < 1e-14); // from B (below) to A
        CHECK(p.c.z() == Approx(0.5 + gap / 2).epsilon(1e-14));
        // the listed pair evaluates to the same geometry
        FeaturePair q, r;
        CHECK(eval_feature_pair(A.view, B.view, p.type, p.fa, p.fb, q));
        CHECK((q.c - p.c).norm() < 1e-15);
        CHECK(feature_pair_geometry(A.view, B.view, p.type, p.fa, p.fb, r));
        CHECK(r.dist == q.dist);
    }
}

TEST_CASE("multiplicity: equal cubes face to face, as the MechSys rules count it", "[sim][poly]") {
    ShapeTable t;
    const auto cube = add_box(t, Vec3(0.5, 0.5, 0.5));
    const PosedGrain B(t, cube, Vec3::Zero(), Quat::Identity());
    SECTION("aligned: 4 vertex-face pairs each way on the contact faces, plus the rest") {
        const PosedGrain A(t, cube, Vec3(0, 0, 1 + gap), Quat::Identity());
        const auto ps = pairs(A, B);
        const Counts c = count(ps);
        // Every corner of the contact square is a vertex of both faces. Each of A's 4 lower
        // corners is within reach of B's top face and (by the edge fallback) of B's 2 side faces
        // through that corner: 12 vertex-face; the same from B: 12 face-vertex; edge-edge:
        // 4 coincident + 8 corner-sharing horizontal pairs, 8 + 8 horizontal-vertical and
        // 4 vertical-vertical: 32. All 56 springs sit at distance gap.
        CHECK(c.vf == 12);
        CHECK(c.fv == 12);
        CHECK(c.ee == 32);
        check_all_at_gap(ps);
        int on_top = 0, on_bottom = 0;
        for (const FeaturePair& p : ps) {
            if (p.type == PairType::vertex_face && t.face_normal[p.fb].z() > 0.5) ++on_top;
            if (p.type == PairType::face_vertex && t.face_normal[p.fa].z() < -0.5) ++on_bottom;
        }
        CHECK(on_top == 4);
        CHECK(on_bottom == 4);
    }
    SECTION("offset: one spring per corner of the overlap polygon") {
        const PosedGrain A(t, cube, Vec3(0.3, 0.2, 1 + gap), Quat::Identity());
        const auto ps = pairs(A, B);
        const Counts c = count(ps);
        CHECK(c.vf == 1); // A's corner inside B's top face
        CHECK(c.fv == 1); // B's corner inside A's bottom face
        CHECK(c.ee == 2); // two edge crossings
        check_all_at_gap(ps);
        for (const FeaturePair& p : ps) CHECK((p.n - Vec3::UnitZ()).norm() < 1e-12);
    }
}

TEST_CASE("multiplicity: crossing edges 1, vertex on face 1, vertex on edge 5, vertex on "
          "vertex 15",
          "[sim][poly]") {
    ShapeTable t;
    const auto cube = add_box(t, Vec3(0.5, 0.5, 0.5));
    const auto bar_x = add_box(t, Vec3(2, 0.5, 0.5));
    const auto bar_y = add_box(t, Vec3(0.5, 2, 0.5));
    const auto slab = add_box(t, Vec3(2, 2, 0.5));
    const double h45 = std::sqrt(0.5);      // half diagonal of a unit square
    const double hc = 0.5 * std::sqrt(3.0); // half body diagonal of a unit cube
    const Quat down = Quat::FromTwoVectors(Vec3(1, 1, 1), -Vec3::UnitZ()); // corner down
    const Quat up = Quat::FromTwoVectors(Vec3(1, 1, 1), Vec3::UnitZ());    // corner up
    const Quat ridge_y = axis_angle(pi / 4, Vec3::UnitY());                // top edge along y
    const Quat ridge_x = axis_angle(pi / 4, Vec3::UnitX());                // bottom edge along x
    SECTION("edge crosses edge") {
        const PosedGrain B(t, bar_y, Vec3::Zero(), ridge_y);
        const PosedGrain A(t, bar_x, Vec3(0, 0, 2 * h45 + gap), ridge_x);
        const auto ps = pairs(A, B);
        const Counts c = count(ps);
        CHECK(c.ee == 1);
        CHECK(c.total() == 1);
        check_all_at_gap(ps);
        CHECK((ps.at(0).c - Vec3(0, 0, h45 + gap / 2)).norm() < 1e-12);
    }
    SECTION("vertex on a face") {
        const PosedGrain B(t, slab, Vec3::Zero(), Quat::Identity());
        const PosedGrain A(t, cube, Vec3(0.2, 0.1, 0.5 + gap + hc), down);
        const auto ps = pairs(A, B);
        const Counts c = count(ps);
        CHECK(c.vf == 1);
        CHECK(c.total() == 1);
        check_all_at_gap(ps);
    }
    SECTION("vertex on an edge: 3 edge-edge + 2 vertex-face (edge fallback)") {
        const PosedGrain B(t, bar_y, Vec3::Zero(), ridge_y);
        const PosedGrain A(t, cube, Vec3(0, 0.3, h45 + gap + hc), down);
        const auto ps = pairs(A, B);
        const Counts c = count(ps);
        CHECK(c.ee == 3);
        CHECK(c.vf == 2);
        CHECK(c.total() == 5);
        check_all_at_gap(ps);
    }
    SECTION("vertex on a vertex: 9 edge-edge + 3 + 3 vertex-face") {
        const PosedGrain B(t, cube, Vec3::Zero(), up);
        const PosedGrain A(t, cube, Vec3(0, 0, 2 * hc + gap), down);
        const auto ps = pairs(A, B);
        const Counts c = count(ps);
        CHECK(c.ee == 9);
        CHECK(c.vf == 3);
        CHECK(c.fv == 3);
        check_all_at_gap(ps);
    }
    SECTION("separated grains and a too small buffer") {
        const PosedGrain B(t, cube, Vec3::Zero(), Quat::Identity());
        const PosedGrain A(t, cube, Vec3(0, 0, 1 + 2 * Rs + 1e-9), Quat::Identity());
        FeaturePair buf[4];
        CHECK(find_feature_pairs(A.view, B.view, 0.0, buf, 4) == 0);
        // with a margin the same 56 pairs are listed; only 4 are written
        CHECK(find_feature_pairs(A.view, B.view, 1e-6, buf, 4) == 56);
        const PosedGrain far(t, cube, Vec3(5, 0, 0), Quat::Identity());
        NarrowStats st;
        CHECK(find_feature_pairs(far.view, B.view, 0.0, buf, 4, &st) == 0);
        CHECK(st.sphere_culled == 1);
    }
}

TEST_CASE("culling loses no pair: Voronoi grains against brute-force enumeration", "[sim][poly]") {
    VoronoiColumnSettings s;
    s.radius_m = 0.006;
    s.height_m = 0.006;
    s.solid_fraction = 1.0;
    s.seed = 17;
    const PolyGrains g = build_voronoi_column(s);
    REQUIRE(g.size() > 10);
    const double d = s.cell_size_m, margin = 0.02 * d;
    Rng rng(4);
    int touching = 0, total = 0;
    auto compare = [&](const PosedGrain& A, const PosedGrain& B) {
        const auto fast = pairs(A, B, margin);
        auto slow = test::brute_force_pairs(A.view, B.view, margin);
        REQUIRE(fast.size() == slow.size());
        std::map<std::uint32_t, const FeaturePair*> m;
        for (const FeaturePair& p : slow) m[feature_key(p)] = &p;
        for (const FeaturePair& p : fast) {
            const auto it = m.find(feature_key(p));
            REQUIRE(it != m.end());
            CHECK(std::abs(it->second->dist - p.dist) < 1e-15);
            // the per-step path agrees: touching iff delta > 0, same geometry
            FeaturePair e;
            const bool touch = eval_feature_pair(A.view, B.view, p.type, p.fa, p.fb, e);
            CHECK(touch == (p.delta > 0));
            if (touch) CHECK((e.c - p.c).norm() == 0);
        }
        total += static_cast<int>(fast.size());
        touching += fast.empty() ? 0 : 1;
    };
    // neighbours in the packing (touching at zero overlap, plus the margin)
    for (std::size_t i = 0; i < g.size(); ++i)
        for (std::size_t j = i + 1; j < g.size(); ++j) {
            if ((g.x[i] - g.x[j]).norm() > g.bound_radius[i] + g.bound_radius[j]) continue;
            const PosedGrain A(g.shapes, g.shape[i], g.x[i], g.q[i]);
            const PosedGrain B(g.shapes, g.shape[j], g.x[j], g.q[j]);
            compare(A, B);
        }
    // random relative poses near contact
    for (int k = 0; k < 300; ++k) {
        const std::size_t i = rng.below(g.size()), j = rng.below(g.size());
        const Quat qa =
            axis_angle(rng.uniform(0, 2 * pi), Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), 1));
        const Quat qb =
            axis_angle(rng.uniform(0, 2 * pi), Vec3(1, rng.uniform(-1, 1), rng.uniform(-1, 1)));
        const Vec3 dir =
            Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
        const double sep = rng.uniform(0.55, 1.0) * (g.bound_radius[i] + g.bound_radius[j]);
        const PosedGrain A(g.shapes, g.shape[i], Vec3(0.01, 0.02, 0.03) + sep * dir, qa);
        const PosedGrain B(g.shapes, g.shape[j], Vec3(0.01, 0.02, 0.03), qb);
        compare(A, B);
    }
    std::printf("culling check: %d grain pairs with feature pairs, %d feature pairs\n", touching,
                total);
    CHECK(touching > 50);
    // the engine-side cache gives the same world features as pose_features
    std::vector<std::int32_t> shape(g.shape.begin(), g.shape.end());
    shape[1] = -1; // a sphere in the mix has no features
    WorldFeatures wf;
    wf.assign(g.shapes, shape);
    wf.update(g.x, g.q);
    CHECK(wf.view(1).shape == nullptr);
    for (std::size_t k : {std::size_t{0}, g.size() - 1}) {
        const PosedGrain P(g.shapes, g.shape[k], g.x[k], g.q[k]);
        const GrainView v = wf.view(k);
        REQUIRE(v.shape == P.view.shape);
        for (std::size_t i = 0; i < v.shape->nv; ++i) CHECK(v.v[i] == P.view.v[i]);
        for (std::size_t f = 0; f < v.shape->nf; ++f) {
            CHECK(v.n[f] == P.view.n[f]);
            CHECK(v.h[f] == P.view.h[f]);
            CHECK(v.fc[f] == P.view.fc[f]);
        }
    }
}

TEST_CASE("walls: a cube on the base plane and inside the cylinder", "[sim][poly]") {
    ShapeTable t;
    const auto cube = add_box(t, Vec3(0.5, 0.5, 0.5));
    WallContact wc[16];
    SECTION("face-down on the plane: 4 vertex contacts") {
        const double z0 = 0.2, delta = 0.01;
        const PosedGrain A(t, cube, Vec3(0.3, -0.1, z0 + 0.5 + Rs - delta), Quat::Identity());
        const std::size_t n = base_plane_contacts(A.view, z0, 0.0, wc, 16);
        REQUIRE(n == 4);
        for (std::size_t k = 0; k < n; ++k) {
            CHECK(wc[k].delta == Approx(delta).epsilon(1e-12));
            CHECK((wc[k].n - Vec3::UnitZ()).norm() == 0);
            CHECK(A.view.v[wc[k].vertex].z() < z0 + Rs);
            CHECK(wc[k].point.z() == Approx(z0 - delta / 2).epsilon(1e-12));
        }
        CHECK(base_plane_contacts(A.view, z0 - 2 * delta, 0.0, wc, 16) == 0);
        CHECK(base_plane_contacts(A.view, z0 - 2 * delta, 0.011, wc, 16) == 4);
    }
    SECTION("on an edge: 2 contacts") {
        const Quat q = axis_angle(0.2, Vec3::UnitX());
        const PosedGrain A0(t, cube, Vec3::Zero(), q);
        double zmin = 1e9;
        for (std::size_t i = 0; i < 8; ++i) zmin = std::min(zmin, A0.view.v[i].z());
        const PosedGrain A(t, cube, Vec3(0, 0, -zmin + Rs - 0.005), q);
        CHECK(base_plane_contacts(A.view, 0.0, 0.0, wc, 16) == 2);
    }
    SECTION("face against the cylinder: 4 contacts, inward normals") {
        const double Rc = 3.0, delta = 0.01;
        const double xv = std::sqrt((Rc - Rs + delta) * (Rc - Rs + delta) - 0.25);
        const PosedGrain A(t, cube, Vec3(xv - 0.5, 0, 1.0), Quat::Identity());
        const std::size_t n = cylinder_contacts(A.view, Rc, -1e300, 0.0, wc, 16);
        REQUIRE(n == 4);
        for (std::size_t k = 0; k < n; ++k) {
            const Vec3& v = A.view.v[wc[k].vertex];
            CHECK(wc[k].delta == Approx(delta).epsilon(1e-10));
            const Vec3 radial(v.x(), v.y(), 0);
            CHECK((wc[k].n + radial.normalized()).norm() < 1e-14);
            CHECK(std::hypot(wc[k].point.x(), wc[k].point.y()) ==
                  Approx(Rc + delta / 2).epsilon(1e-12));
        }
        // only the vertices above a lifted rim
        CHECK(cylinder_contacts(A.view, Rc, 1.0, 0.0, wc, 16) == 2);
        // a grain near the axis is culled by its bounding sphere
        const PosedGrain C(t, cube, Vec3(0.1, 0, 1.0), Quat::Identity());
        CHECK(cylinder_contacts(C.view, Rc, -1e300, 0.0, wc, 16) == 0);
    }
}

TEST_CASE("walls: the rim of a lifted tube against a cube below it", "[sim][poly]") {
    ShapeTable t;
    const auto cube = add_box(t, Vec3(0.5, 0.5, 0.5));
    const double Rc = 3.0, z0 = 1.0;
    WallContact wc[1];
    SECTION("a face under the rim: the overlap of the face") {
        const double gap = 0.02; // core face below the circle, within R_s
        const PosedGrain A(t, cube, Vec3(Rc, 0, z0 - 0.5 - gap), Quat::Identity());
        REQUIRE(rim_contact(A.view, Rc, z0, 0.0, wc) == 1);
        CHECK(wc[0].delta == Approx(Rs - gap).epsilon(1e-9));
        CHECK((wc[0].n + Vec3::UnitZ()).norm() < 1e-6); // pushes the grain down
        // beyond R_s no contact, within the margin one
        const PosedGrain B(t, cube, Vec3(Rc, 0, z0 - 0.5 - 0.06), Quat::Identity());
        CHECK(rim_contact(B.view, Rc, z0, 0.0, wc) == 0);
        CHECK(rim_contact(B.view, Rc, z0, 0.02, wc) == 1);
    }
    SECTION("an edge outside and below the rim: the circle's closest point at the edge") {
        const double c = 0.02; // the core's upper inner edge at rho = Rc + c, z = z0 - c
        const double th = 0.3; // any azimuth
        const Vec3 u(std::cos(th), std::sin(th), 0.0);
        const Quat q(Eigen::AngleAxisd(th, Vec3::UnitZ()));
        const PosedGrain A(t, cube, (Rc + 0.5 + c) * u + Vec3(0, 0, z0 - 0.5 - c), q);
        REQUIRE(rim_contact(A.view, Rc, z0, 0.0, wc) == 1);
        CHECK(wc[0].delta == Approx(Rs - std::sqrt(2.0) * c).epsilon(1e-7));
        const Vec3 n = (u - Vec3::UnitZ()).normalized(); // outward and down
        CHECK((wc[0].n - n).norm() < 1e-6);
        // the contact point lies on the line from the rim point along the normal
        const Vec3 rim = Rc * u + Vec3(0, 0, z0);
        CHECK(((wc[0].point - rim).cross(n)).norm() < 1e-6);
    }
    SECTION("far from the rim: nothing") {
        const PosedGrain A(t, cube, Vec3(0.5, 0, z0 - 0.6), Quat::Identity());
        CHECK(rim_contact(A.view, Rc, z0, 0.0, wc) == 0);
    }
}

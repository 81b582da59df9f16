// SPDX-License-Identifier: MIT
// Mass properties, erosion and principal frames of (sphero-)polyhedra against closed forms and
// an independent integration of the dilated grain's inside test.
#include <cmath>
#include <cstdio>

#include <catch2/catch.hpp>

#include "sim/poly/erosion.h"
#include "sim/poly/mass.h"
#include "sim/poly/shape_table.h"
#include "sim/poly/voronoi_column.h"
#include "sim/random.h"

#include "tests/sim/test_poly_util.h"

using namespace pilelab::sim;
using namespace pilelab::sim::poly;

namespace {

Mat3 random_rotation(Rng& rng) {
    const Vec3 axis(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    return test::axis_angle(rng.uniform(0, 2 * pi), axis).toRotationMatrix();
}

/// Largest entry difference relative to the tensor's trace.
double tensor_error(const Mat3& a, const Mat3& b) {
    return (a - b).cwiseAbs().maxCoeff() / a.trace();
}

/// Chord integration at spacings h and h/2; the error of the finer result is bounded by the
/// change between the two (the midpoint rule on the C^1 chord function of a sphero-polyhedron
/// converges at least like h^1.5, so |I - I_{h/2}| <= |I_h - I_{h/2}| / (2^1.5 - 1)), plus a
/// floor of 1e-6 of the value for rounding in the root finding.
struct Reference {
    MassProperties coarse, fine;
    double tol_volume() const { return std::abs(coarse.volume - fine.volume) + 1e-6 * fine.volume; }
    double tol_inertia() const { return tensor_error(fine.inertia, coarse.inertia) + 1e-6; }
};
Reference integrate(const ConvexPolyhedron& P, double R, double h) {
    return {test::chord_integrate(P, R, h), test::chord_integrate(P, R, h / 2, 0.61)};
}

} // namespace

TEST_CASE("unit cube and regular tetrahedron: exact polyhedral integrals", "[sim][poly]") {
    const ConvexPolyhedron cube = make_box(Vec3(0.5, 0.5, 0.5));
    REQUIRE(check_polyhedron(cube, 1e-12).ok);
    MassProperties m = polyhedron_mass(cube);
    CHECK(m.volume == Approx(1.0).epsilon(1e-14));
    CHECK(m.centroid.norm() < 1e-15);
    CHECK((m.inertia - Mat3::Identity() / 6.0).norm() < 1e-14);
    // translated and rotated: same volume and principal moments, centroid moved
    Rng rng(7);
    const Mat3 R = random_rotation(rng);
    m = polyhedron_mass(transformed(cube, R, Vec3(3, -2, 1)));
    CHECK(m.volume == Approx(1.0).epsilon(1e-13));
    CHECK((m.centroid - Vec3(3, -2, 1)).norm() < 1e-13);
    CHECK((m.inertia - Mat3::Identity() / 6.0).norm() < 1e-13);

    const double a = 0.7;
    const ConvexPolyhedron tet = make_regular_tetrahedron(a);
    REQUIRE(check_polyhedron(tet, 1e-12).ok);
    m = polyhedron_mass(tet);
    const double V = a * a * a / (6 * std::sqrt(2.0));
    CHECK(m.volume == Approx(V).epsilon(1e-13));
    CHECK(m.centroid.norm() < 1e-15);
    // a regular tetrahedron is isotropic: I = m a^2 / 20 about any axis through the centroid
    CHECK((m.inertia - V * a * a / 20 * Mat3::Identity()).norm() < 1e-14);
    // with R = 0 the sphero-polyhedron is the polyhedron
    const MassProperties s = sphero_mass(tet, 0.0);
    CHECK(s.volume == Approx(V).epsilon(1e-13));
}

TEST_CASE("rounded cube: Steiner volume in closed form, inertia against integration",
          "[sim][poly]") {
    const double a = 1.0, R = 0.05;
    const ConvexPolyhedron cube = make_box(Vec3(a / 2, a / 2, a / 2));
    const double V = a * a * a + 6 * a * a * R + 3 * pi * a * R * R + 4.0 / 3.0 * pi * R * R * R;
    CHECK(steiner_volume(cube, R) == Approx(V).epsilon(1e-14));
    const MassProperties m = sphero_mass(cube, R);
    CHECK(m.volume == Approx(V).epsilon(1e-14));
    CHECK(m.centroid.norm() < 1e-14);
    // isotropic by symmetry
    CHECK(std::abs(m.inertia(0, 1)) < 1e-14);
    CHECK(m.inertia(0, 0) == Approx(m.inertia(2, 2)).epsilon(1e-13));
    // integrated at a generic orientation (no face parallel to the integration axis)
    Rng rng(5);
    const Mat3 Rot = random_rotation(rng);
    const Reference ref = integrate(transformed(cube, Rot, Vec3(0.1, 0.2, 0.3)), R, 0.01);
    const Mat3 Iw = Rot * m.inertia * Rot.transpose();
    std::printf("rounded cube: V exact %.9f integrated %.9f (tol %.1e); I err %.2e (tol %.1e)\n",
                m.volume, ref.fine.volume, ref.tol_volume(), tensor_error(Iw, ref.fine.inertia),
                ref.tol_inertia());
    CHECK(std::abs(ref.fine.volume - m.volume) <= ref.tol_volume());
    CHECK(tensor_error(Iw, ref.fine.inertia) <= ref.tol_inertia());
    CHECK((ref.fine.centroid - Vec3(0.1, 0.2, 0.3)).norm() < 1e-4);
}

TEST_CASE("rounded tetrahedron at a random pose: exact pieces against integration", "[sim][poly]") {
    Rng rng(11);
    const ConvexPolyhedron tet =
        transformed(make_regular_tetrahedron(1.0), random_rotation(rng), Vec3(0.3, -0.2, 0.1));
    const double R = 0.08;
    const MassProperties m = sphero_mass(tet, R);
    CHECK(m.volume == Approx(steiner_volume(tet, R)).epsilon(1e-13));
    const Reference ref = integrate(tet, R, 0.01);
    std::printf("rounded tetrahedron: V exact %.9f integrated %.9f (tol %.1e), I err %.2e "
                "(tol %.1e), centroid err %.2e\n",
                m.volume, ref.fine.volume, ref.tol_volume(),
                tensor_error(m.inertia, ref.fine.inertia), ref.tol_inertia(),
                (m.centroid - ref.fine.centroid).norm());
    CHECK(std::abs(ref.fine.volume - m.volume) <= ref.tol_volume());
    CHECK(tensor_error(m.inertia, ref.fine.inertia) <= ref.tol_inertia());
    CHECK((m.centroid - ref.fine.centroid).norm() <= 1e-4);
}

TEST_CASE("eroded Voronoi grain: both mass models against integration", "[sim][poly]") {
    VoronoiColumnSettings s;
    s.cell_size_m = 1.0; // lattice units keep the integration tolerances readable
    s.radius_m = 2.0;
    s.height_m = 2.0;
    s.solid_fraction = 1.0;
    s.seed = 5;
    const PolyGrains exact = build_voronoi_column(s);
    s.mass = MassModel::cell;
    const PolyGrains cellm = build_voronoi_column(s);
    REQUIRE(exact.size() > 3);
    REQUIRE(exact.size() == cellm.size());
    for (std::size_t k : {std::size_t{0}, exact.size() / 2}) {
        const ConvexPolyhedron core = exact.shapes.polyhedron(exact.shape[k]);
        const double R = exact.shapes[exact.shape[k]].sphero_radius;
        const MassProperties m = sphero_mass(core, R); // body frame: centroid 0, I diagonal
        CHECK(m.volume == Approx(exact.volume[k]).epsilon(1e-12));
        CHECK(m.centroid.norm() < 1e-12);
        const Vec3 diag(m.inertia(0, 0), m.inertia(1, 1), m.inertia(2, 2));
        CHECK((m.inertia - Mat3(diag.asDiagonal())).norm() < 1e-12 * m.inertia.trace());
        CHECK(diag(0) <= diag(1));
        CHECK(diag(1) <= diag(2));
        const Reference ref = integrate(core, R, 0.01);
        const double dv = (cellm.volume[k] - exact.volume[k]) / cellm.volume[k];
        std::printf("Voronoi grain %zu: V exact %.7f integrated %.7f (tol %.1e), I err %.2e "
                    "(tol %.1e); cell model V %.7f (+%.2f %%)\n",
                    k, m.volume, ref.fine.volume, ref.tol_volume(),
                    tensor_error(m.inertia, ref.fine.inertia), ref.tol_inertia(), cellm.volume[k],
                    100 * dv);
        CHECK(std::abs(ref.fine.volume - m.volume) <= ref.tol_volume());
        CHECK(tensor_error(m.inertia, ref.fine.inertia) <= ref.tol_inertia());
        CHECK(ref.fine.centroid.norm() < 1e-4);
        // the un-eroded cell is heavier than the dilated grain, by < 2 % at R_s/d = 0.05
        CHECK(dv > 0);
        CHECK(dv < 0.02);
    }
}

TEST_CASE("erosion of a cube is a smaller cube, its dilation has the Steiner volume",
          "[sim][poly]") {
    const double a = 1.0, R = 0.1;
    Rng rng(3);
    const Mat3 Rot = random_rotation(rng);
    const Vec3 t(0.4, 7.0, -3.0);
    const ConvexPolyhedron cube = transformed(make_box(Vec3(a / 2, a / 2, a / 2)), Rot, t);
    const ErosionResult e = erode(cube, R);
    REQUIRE(e.status == ErosionStatus::ok);
    CHECK_FALSE(e.used_chebyshev);
    CHECK_FALSE(e.repaired());
    REQUIRE(e.core.num_vertices() == 8);
    REQUIRE(e.core.num_faces() == 6);
    REQUIRE(e.core.num_edges() == 12);
    for (const Vec3& v : e.core.vertices) {
        const Vec3 b = Rot.transpose() * (v - t);
        CHECK(b.cwiseAbs().maxCoeff() == Approx(a / 2 - R).epsilon(1e-12));
        CHECK(b.cwiseAbs().minCoeff() == Approx(a / 2 - R).epsilon(1e-12));
    }
    const double c = a - 2 * R;
    CHECK(polyhedron_mass(e.core).volume == Approx(c * c * c).epsilon(1e-12));
    // the dilated eroded cube = the cube minus its corner and edge deficits
    const double vs = c * c * c + 6 * c * c * R + 3 * pi * c * R * R + 4.0 / 3.0 * pi * R * R * R;
    const double deficit = 12 * c * (R * R - pi * R * R / 4) + 8 * (R * R * R - pi * R * R * R / 6);
    CHECK(steiner_volume(e.core, R) == Approx(vs).epsilon(1e-12));
    CHECK(steiner_volume(e.core, R) == Approx(a * a * a - deficit).epsilon(1e-12));
    CHECK(sphero_mass(e.core, R).volume == Approx(vs).epsilon(1e-12));
}

TEST_CASE("erosion: Chebyshev fallback, too-thin cells and repair of degenerate vertices",
          "[sim][poly]") {
    // Chebyshev centre of a box
    const ConvexPolyhedron box = make_box(Vec3(1.0, 0.3, 2.0));
    const ChebyshevCentre cc = chebyshev_centre(box.normal, box.offset);
    CHECK(cc.radius == Approx(0.3).epsilon(1e-12));
    CHECK(std::abs(cc.centre.y()) < 1e-12);
    // too thin: half thickness 0.04 < R
    const ErosionResult thin = erode(make_box(Vec3(1, 1, 0.04)), 0.05);
    CHECK(thin.status == ErosionStatus::too_thin);
    // a wedge whose centroid lies outside its eroded core: the Chebyshev centre is used
    {
        // thin triangle (inradius 0.144) extruded by 1: the centroid is 0.0997 from two sides
        std::vector<Vec3> v = {Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(0, 0.3, 0),
                               Vec3(0, 0, 1), Vec3(4, 0, 1), Vec3(0, 0.3, 1)};
        const ConvexPolyhedron wedge =
            make_polyhedron(v, {{0, 2, 1}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {0, 3, 5, 2}});
        const ErosionResult e = erode(wedge, 0.12);
        REQUIRE(e.status == ErosionStatus::ok);
        CHECK(e.used_chebyshev);
        CHECK(check_polyhedron(e.core, 1e-9).ok);
    }
    // a cube with a corner cut so that after erosion the cut plane passes within 1e-9 of the
    // eroded corner: voro++ leaves a tiny triangle, which the repair merges away
    const double R = 0.1;
    const ConvexPolyhedron cube = make_box(Vec3(1, 1, 1));
    std::vector<Vec3> n(cube.normal);
    std::vector<double> h(cube.offset);
    n.push_back(Vec3(1, 1, 1).normalized());
    h.push_back(std::sqrt(3.0) * (1 - R) + R - 1e-9);
    const ErosionResult cut = intersect_halfspaces(n, h, Vec3::Zero(), 2.0);
    REQUIRE(cut.status == ErosionStatus::ok);
    CHECK(cut.core.num_faces() == 7);
    ConvexPolyhedron cell = cut.core;
    const ErosionResult e = erode(cell, R);
    REQUIRE(e.status == ErosionStatus::ok);
    std::printf("cut cube: %zu vertices, %d merged, %d faces dropped\n", e.core.num_vertices(),
                e.vertices_merged, e.faces_dropped);
    CHECK(e.repaired());
    CHECK(e.core.num_vertices() == 8);
    CHECK(e.core.num_faces() == 6);
    CHECK(check_polyhedron(e.core, 1e-9).ok);
}

TEST_CASE("quaternion from a rotation matrix: random and near-180-degree rotations",
          "[sim][poly]") {
    Rng rng(42);
    auto check = [](const Mat3& M) {
        const Quat q = quat_from_rotation(M);
        CHECK(std::abs(q.norm() - 1) < 1e-14);
        CHECK(q.w() >= 0);
        CHECK((q.toRotationMatrix() - M).cwiseAbs().maxCoeff() < 1e-13);
    };
    for (int k = 0; k < 200; ++k) check(random_rotation(rng));
    const std::vector<Vec3> axes = {Vec3::UnitX(), Vec3::UnitY(),    Vec3::UnitZ(),
                                    Vec3(1, 1, 1), Vec3(-1, 2, 0.5), Vec3(0, 1, -1)};
    for (const Vec3& ax : axes)
        for (double angle : {pi, pi - 1e-9, pi - 1e-5, pi + 1e-7, 0.0, 1e-9, pi / 2})
            check(test::axis_angle(angle, ax).toRotationMatrix());
    for (int k = 0; k < 50; ++k) {
        const Vec3 ax(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        check(test::axis_angle(pi - rng.uniform(0, 1e-6), ax).toRotationMatrix());
    }
}

TEST_CASE("principal frame: right-handed axes, ascending moments, tensor reproduced",
          "[sim][poly]") {
    Rng rng(9);
    for (int k = 0; k < 100; ++k) {
        const Mat3 R = random_rotation(rng);
        const Vec3 d(rng.uniform(1, 2), rng.uniform(1, 2), rng.uniform(1, 2));
        const Mat3 I = R * d.asDiagonal() * R.transpose();
        const PrincipalFrame fr = principal_frame(I);
        CHECK(fr.axes.determinant() == Approx(1.0).epsilon(1e-12));
        CHECK(fr.moments(0) <= fr.moments(1));
        CHECK(fr.moments(1) <= fr.moments(2));
        CHECK((fr.axes * fr.moments.asDiagonal() * fr.axes.transpose() - I).norm() < 1e-12);
        CHECK((fr.q.toRotationMatrix() - fr.axes).norm() < 1e-12);
    }
    // a body added to the table sits in its principal frame: world = x + R(q) v_body
    const ConvexPolyhedron box = make_box(Vec3(0.3, 0.5, 0.1));
    const Mat3 Rot = random_rotation(rng);
    ShapeTable t;
    const PlacedShape ps = t.add(transformed(box, Rot, Vec3(1, 2, 3)), 0.02, MassModel::exact);
    CHECK((ps.x - Vec3(1, 2, 3)).norm() < 1e-12);
    const ConvexPolyhedron body = t.polyhedron(ps.id);
    const MassProperties mb = sphero_mass(body, 0.02);
    CHECK(mb.centroid.norm() < 1e-12);
    CHECK(std::abs(mb.inertia(0, 1)) + std::abs(mb.inertia(0, 2)) + std::abs(mb.inertia(1, 2)) <
          1e-12);
    for (std::size_t i = 0; i < body.num_vertices(); ++i) {
        const Vec3 w = ps.x + ps.q * body.vertices[i];
        double best = 1e9;
        for (const Vec3& v : box.vertices)
            best = std::min(best, (Rot * v + Vec3(1, 2, 3) - w).norm());
        CHECK(best < 1e-12);
    }
}

TEST_CASE("shape table: the cell mass model of a generic core is its planes moved out by R_s",
          "[sim][poly]") {
    ShapeTable t;
    const double R = 0.05;
    const ConvexPolyhedron core = make_box(Vec3(0.45, 0.45, 0.45)); // the cube of side 1 eroded
    const PlacedShape cell = t.add(core, R, MassModel::cell);
    CHECK(cell.mass.volume == Approx(1.0).epsilon(1e-12));
    CHECK((cell.mass.inertia - Mat3::Identity() / 6.0).norm() < 1e-12);
    CHECK(t[cell.id].volume == Approx(1.0).epsilon(1e-12));
    const PlacedShape ex = t.add(core, R, MassModel::exact);
    CHECK(t[ex.id].volume == Approx(steiner_volume(core, R)).epsilon(1e-14));
    CHECK(t[ex.id].volume < t[cell.id].volume);
    CHECK(t[ex.id].bound_radius == Approx(0.45 * std::sqrt(3.0) + R).epsilon(1e-14));
    CHECK(t.size() == 2);
}

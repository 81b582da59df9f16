// SPDX-License-Identifier: MIT
// Sphero-polyhedron meshes against the exact dilated surface, and the random polyhedra of the
// benchmark against Euler's formula. No GL.
#include <cmath>
#include <map>
#include <random>

#include <catch2/catch.hpp>

#include "render/sphero_mesh.h"
#include "render/synthetic.h"

#include "tests/render/render_fixture.h"

using namespace pilelab::render;

namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 pos(const MeshVertex& v) {
    return {v.position_m[0], v.position_m[1], v.position_m[2]};
}

/// Signed volume enclosed by a triangle mesh (m^3).
double volume(const Mesh& m) {
    double v = 0;
    for (std::size_t t = 0; t < m.indices.size(); t += 3)
        v += pos(m.vertices[m.indices[t]])
                 .dot(pos(m.vertices[m.indices[t + 1]]).cross(pos(m.vertices[m.indices[t + 2]])));
    return v / 6;
}

/// Every undirected edge of the index mesh belongs to exactly two triangles.
bool watertight(const Mesh& m) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> e;
    for (std::size_t t = 0; t < m.indices.size(); t += 3)
        for (int k = 0; k < 3; ++k) {
            std::uint32_t a = m.indices[t + k], b = m.indices[t + (k + 1) % 3];
            if (a > b) std::swap(a, b);
            ++e[{a, b}];
        }
    for (const auto& [k, n] : e)
        if (n != 2) return false;
    return !e.empty();
}

} // namespace

TEST_CASE("rounded box: vertices on the dilated surface, closed, outward, right volume",
          "[render][mesh]") {
    const double a = 0.002, R = 0.0005;
    ShapeTable t;
    test::add_box_shape(t, a, a, a, R);
    for (double seg : {kPi, 0.3, 0.05}) {
        Mesh m;
        append_sphero_polyhedron(t, 0, seg, 7, m);
        INFO("max segment angle " << seg);
        REQUIRE(watertight(m));
        for (const MeshVertex& v : m.vertices) {
            const Vec3 p = pos(v);
            const Vec3 outside = (p.cwiseAbs().array() - a).max(0.0).matrix();
            CHECK(outside.norm() == Approx(R).epsilon(1e-5)); // float positions
            CHECK(v.instance == 7);
            // the stored normal is the surface normal: from the nearest core point outwards
            const Vec3 n = unpack_normal(v.normal);
            const Vec3 q = p.cwiseMax(Vec3::Constant(-a)).cwiseMin(Vec3::Constant(a));
            CHECK((p - q).normalized().dot(n) > 0.99);
        }
        const double exact = 8 * a * a * a + 6 * 4 * a * a * R + 12 * 2 * a * kPi * R * R / 4 +
                             4.0 / 3.0 * kPi * R * R * R;
        const double v = volume(m);
        CHECK(v > 0); // outward winding
        CHECK(v <= exact * (1 + 1e-6));
        // inscribed chords lose volume; fine tessellation converges
        CHECK(v > exact * (seg < 0.1 ? 0.998 : (seg < 1 ? 0.99 : 0.95)));
    }
}

TEST_CASE("finer tolerance means more triangles, none for zero radius strips", "[render][mesh]") {
    ShapeTable t;
    test::add_box_shape(t, 0.001, 0.002, 0.003, 0.0004);
    test::add_box_shape(t, 0.001, 0.002, 0.003, 0.0);
    Mesh coarse, fine, sharp;
    append_sphero_polyhedron(t, 0, kPi, 0, coarse);
    append_sphero_polyhedron(t, 0, 0.2, 0, fine);
    append_sphero_polyhedron(t, 1, 0.2, 0, sharp);
    // a box: 12 face triangles, 12 edges x 2, 8 corners x 1
    CHECK(coarse.triangle_count() == 12 + 24 + 8);
    CHECK(fine.triangle_count() > 4 * coarse.triangle_count());
    CHECK(sharp.triangle_count() == 12);
    CHECK(segment_angle_for(0.2) == Approx(kPi));
    CHECK(segment_angle_for(20) < 0.4);
}

TEST_CASE("sharp polyhedron: faces on the offset planes", "[render][mesh]") {
    const double a = 0.002, R = 0.0003;
    ShapeTable t;
    test::add_box_shape(t, a, a, a, R);
    Mesh m;
    append_sharp_polyhedron(t, 0, 3, m);
    REQUIRE(m.vertices.size() == 8);
    for (const MeshVertex& v : m.vertices)
        CHECK(pos(v).cwiseAbs().maxCoeff() == Approx(a + R).epsilon(1e-5));
    CHECK(volume(m) == Approx(std::pow(2 * (a + R), 3)).epsilon(1e-4));
}

TEST_CASE("normals survive packing to 10 bits", "[render][mesh]") {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> g;
    for (int i = 0; i < 200; ++i) {
        const Vec3 n = Vec3(g(rng), g(rng), g(rng)).normalized();
        CHECK((unpack_normal(pack_normal(n)) - n).norm() < 4e-3);
    }
}

TEST_CASE("random polyhedra: convex, Euler, about 15 faces and 26 vertices", "[render][mesh]") {
    std::mt19937_64 rng(11);
    ShapeTable t;
    double faces = 0, verts = 0;
    for (int i = 0; i < 40; ++i) add_random_polyhedron(rng, 0.001, 0.00005, 15, t);
    REQUIRE_NOTHROW(t.validate("synthetic"));
    for (std::size_t s = 0; s < t.size(); ++s) {
        const std::size_t V = t.vertex_count(s), F = t.face_count(s);
        std::size_t twiceE = 0;
        for (std::uint32_t f = t.face_offset[s]; f < t.face_offset[s + 1]; ++f)
            twiceE += t.face_vertex_offset[f + 1] - t.face_vertex_offset[f];
        CHECK(V + F == twiceE / 2 + 2); // V - E + F = 2
        faces += static_cast<double>(F);
        verts += static_cast<double>(V);
        Mesh m;
        append_sphero_polyhedron(t, s, kPi, 0, m);
        CHECK(watertight(m));
        CHECK(volume(m) > 0);
    }
    CHECK(faces / 40 == Approx(15).margin(1.5));
    CHECK(verts / 40 == Approx(26).margin(3));
}

TEST_CASE("instance meshes: one copy per grain, shared shapes built once", "[render][mesh]") {
    ShapeTable t;
    test::add_box_shape(t, 0.001, 0.001, 0.001, 0.0002);
    test::add_box_shape(t, 0.002, 0.001, 0.001, 0.0002);
    Mesh one, all;
    append_sphero_polyhedron(t, 0, kPi, 0, one);
    build_instance_meshes(t, {0, 1, 0, -1, 0}, kPi, all);
    // three grains of shape 0, one of shape 1 (same topology), none for the sphere
    CHECK(all.vertices.size() == 4 * one.vertices.size());
    CHECK(all.indices.size() == 4 * one.indices.size());
    std::map<std::uint32_t, int> per_instance;
    for (const MeshVertex& v : all.vertices) ++per_instance[v.instance];
    CHECK(per_instance.size() == 4);
    CHECK(per_instance.count(3) == 0);
}

TEST_CASE("rounded body meshes for the VTK export: the render mesh in double precision",
          "[render][mesh]") {
    const double a = 0.002, R = 0.0005;
    ShapeTable t;
    test::add_box_shape(t, a, a, a, R);
    test::add_box_shape(t, a, 2 * a, a, 0.25 * R);
    const auto meshes = rounded_body_meshes(t, 0.3);
    REQUIRE(meshes.size() == 2);
    for (std::size_t s = 0; s < 2; ++s) {
        Mesh m;
        append_sphero_polyhedron(t, s, 0.3, 0, m);
        const auto& b = meshes[s];
        REQUIRE(b.position_m.size() == m.vertices.size());
        REQUIRE(b.normal.size() == m.vertices.size());
        CHECK(b.triangles == m.indices);
        const double Rs = t.sphero_radius_m[s];
        const Vec3 half(a, s ? 2 * a : a, a); // add_box_shape takes half sizes
        for (std::size_t v = 0; v < b.position_m.size(); ++v) {
            // on the dilated box to double precision: distance to the core box is R_s
            const Vec3 p = b.position_m[v];
            const Vec3 out = p - p.cwiseMax(-half).cwiseMin(half); // from the nearest core point
            CHECK(std::abs(out.norm() - Rs) < 1e-12);
            CHECK(std::abs(b.normal[v].norm() - 1) < 1e-12);
            CHECK(b.normal[v].dot(out / out.norm()) > 1 - 1e-9); // outward, along the dilation
            CHECK((p - pos(m.vertices[v])).norm() < 1e-9);       // the float mesh's vertex
        }
    }
}

// SPDX-License-Identifier: MIT
// Topology construction and checks for convex polyhedra.
#include "sim/poly/polyhedron.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace pilelab::sim::poly {
namespace {

/// Newell's normal of a planar loop (not normalised); robust for non-triangular faces.
Vec3 newell(const std::vector<Vec3>& v, const std::uint32_t* l, std::size_t m) {
    Vec3 n = Vec3::Zero();
    for (std::size_t k = 0; k < m; ++k) {
        const Vec3& a = v[l[k]];
        const Vec3& b = v[l[(k + 1) % m]];
        n += a.cross(b);
    }
    return n;
}

void fail(const std::string& what) {
    throw std::invalid_argument("make_polyhedron: " + what);
}

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
    const std::uint32_t lo = std::min(a, b), hi = std::max(a, b);
    return (static_cast<std::uint64_t>(lo) << 32) | hi;
}

} // namespace

ConvexPolyhedron make_polyhedron(std::vector<Vec3> vertices,
                                 const std::vector<std::vector<std::uint32_t>>& loops,
                                 const std::vector<Vec3>* normals) {
    ConvexPolyhedron p;
    p.vertices = std::move(vertices);
    const std::size_t nv = p.vertices.size();
    if (nv < 4) fail("fewer than 4 vertices");
    if (loops.size() < 4) fail("fewer than 4 faces");
    if (normals && normals->size() != loops.size()) fail("one normal per face is required");
    Vec3 mean = Vec3::Zero();
    for (const Vec3& v : p.vertices) mean += v;
    mean /= static_cast<double>(nv);

    p.face_begin.reserve(loops.size() + 1);
    p.face_begin.push_back(0);
    for (std::size_t f = 0; f < loops.size(); ++f) {
        std::vector<std::uint32_t> l = loops[f];
        if (l.size() < 3) fail("face " + std::to_string(f) + " has fewer than 3 vertices");
        for (std::uint32_t i : l)
            if (i >= nv) fail("face " + std::to_string(f) + " names a missing vertex");
        Vec3 nn = newell(p.vertices, l.data(), l.size());
        Vec3 c = Vec3::Zero();
        for (std::uint32_t i : l) c += p.vertices[i];
        c /= static_cast<double>(l.size());
        Vec3 n = normals ? (*normals)[f].normalized() : nn.normalized();
        // Orientation: the outward normal points away from the interior point `mean`.
        if (n.dot(c - mean) < 0) {
            if (normals) fail("face " + std::to_string(f) + ": given normal points inward");
            n = -n;
        }
        if (nn.dot(n) < 0) std::reverse(l.begin(), l.end());
        double h = 0;
        for (std::uint32_t i : l) h += n.dot(p.vertices[i]);
        h /= static_cast<double>(l.size());
        p.loop.insert(p.loop.end(), l.begin(), l.end());
        p.face_begin.push_back(static_cast<std::uint32_t>(p.loop.size()));
        p.normal.push_back(n);
        p.offset.push_back(h);
    }

    // Edges: each directed loop step a -> b; its reverse must appear in exactly one other face.
    std::unordered_map<std::uint64_t, std::uint32_t> index;
    std::vector<std::uint8_t> seen;
    for (std::size_t f = 0; f < p.num_faces(); ++f) {
        const std::uint32_t* l = p.face_loop(f);
        const std::uint32_t m = p.face_size(f);
        for (std::uint32_t k = 0; k < m; ++k) {
            const std::uint32_t a = l[k], b = l[(k + 1) % m];
            if (a == b) fail("face " + std::to_string(f) + " repeats a vertex");
            auto [it, fresh] = index.emplace(edge_key(a, b), static_cast<std::uint32_t>(0));
            if (fresh) {
                it->second = static_cast<std::uint32_t>(p.edges.size());
                Edge e;
                e.v[0] = a;
                e.v[1] = b;
                e.f[0] = static_cast<std::uint32_t>(f);
                e.f[1] = static_cast<std::uint32_t>(f);
                p.edges.push_back(e);
                seen.push_back(1);
            } else {
                Edge& e = p.edges[it->second];
                if (seen[it->second] != 1 || e.v[0] != b || e.v[1] != a)
                    fail("edge " + std::to_string(a) + "-" + std::to_string(b) +
                         " is not shared by exactly two consistently oriented faces");
                e.f[1] = static_cast<std::uint32_t>(f);
                seen[it->second] = 2;
            }
        }
    }
    for (std::uint8_t s : seen)
        if (s != 2) fail("open surface: an edge belongs to one face only");
    std::vector<std::uint8_t> used(nv, 0);
    for (std::uint32_t i : p.loop) used[i] = 1;
    for (std::uint8_t u : used)
        if (!u) fail("a vertex belongs to no face");
    const long euler = static_cast<long>(nv) - static_cast<long>(p.edges.size()) +
                       static_cast<long>(p.num_faces());
    if (euler != 2) fail("Euler characteristic " + std::to_string(euler) + " != 2");
    return p;
}

ConvexPolyhedron make_box(const Vec3& h) {
    std::vector<Vec3> v;
    for (int k = 0; k < 8; ++k)
        v.emplace_back((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(),
                       (k & 4) ? h.z() : -h.z());
    // vertex k has bit 0 = +x, bit 1 = +y, bit 2 = +z; loops CCW from outside
    const std::vector<std::vector<std::uint32_t>> loops = {
        {0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    return make_polyhedron(std::move(v), loops);
}

ConvexPolyhedron make_regular_tetrahedron(double edge) {
    // Alternate corners of a cube of side edge/sqrt(2); centroid at the origin.
    const double s = edge / (2.0 * std::sqrt(2.0));
    std::vector<Vec3> v = {Vec3(s, s, s), Vec3(s, -s, -s), Vec3(-s, s, -s), Vec3(-s, -s, s)};
    const std::vector<std::vector<std::uint32_t>> loops = {
        {0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
    return make_polyhedron(std::move(v), loops);
}

ConvexPolyhedron transformed(const ConvexPolyhedron& p, const Mat3& R, const Vec3& t) {
    ConvexPolyhedron q = p;
    for (Vec3& v : q.vertices) v = R * v + t;
    for (std::size_t f = 0; f < q.num_faces(); ++f) {
        q.normal[f] = R * p.normal[f];
        q.offset[f] = p.offset[f] + q.normal[f].dot(t);
    }
    return q;
}

ConvexPolyhedron scaled(const ConvexPolyhedron& p, double s) {
    ConvexPolyhedron q = p;
    for (Vec3& v : q.vertices) v *= s;
    for (double& h : q.offset) h *= s;
    return q;
}

PolyhedronCheck check_polyhedron(const ConvexPolyhedron& p, double tol, double min_edge) {
    if (min_edge < 0) min_edge = tol;
    PolyhedronCheck c;
    auto problem = [&](const std::string& s) {
        if (c.ok) c.problem = s;
        c.ok = false;
    };
    const std::size_t nv = p.num_vertices(), nf = p.num_faces(), ne = p.num_edges();
    if (nv < 4 || nf < 4 || ne < 6) problem("too few vertices, faces or edges");
    if (static_cast<long>(nv) - static_cast<long>(ne) + static_cast<long>(nf) != 2)
        problem("Euler characteristic != 2");
    if (p.face_begin.size() != nf + 1 || p.offset.size() != nf) problem("inconsistent arrays");
    if (!c.ok) return c;
    c.min_edge_length = std::numeric_limits<double>::infinity();
    for (const Edge& e : p.edges) {
        const double L = (p.vertices[e.v[1]] - p.vertices[e.v[0]]).norm();
        c.min_edge_length = std::min(c.min_edge_length, L);
        if (!(L > min_edge)) problem("zero-length edge");
        if (e.f[0] == e.f[1]) problem("edge with the same face on both sides");
    }
    for (std::size_t f = 0; f < nf; ++f) {
        const Vec3& n = p.normal[f];
        if (std::abs(n.norm() - 1) > 1e-12) problem("normal not of unit length");
        const Vec3 nn = newell(p.vertices, p.face_loop(f), p.face_size(f));
        const double a = nn.norm();
        if (a > 0) c.max_normal_error = std::max(c.max_normal_error, (nn / a - n).norm());
        for (std::uint32_t k = 0; k < p.face_size(f); ++k) {
            const double e = std::abs(n.dot(p.vertices[p.face_loop(f)[k]]) - p.offset[f]);
            c.max_plane_error = std::max(c.max_plane_error, e);
        }
        for (const Vec3& v : p.vertices)
            c.max_outside = std::max(c.max_outside, n.dot(v) - p.offset[f]);
    }
    if (c.max_plane_error > tol) problem("face not planar within tol");
    if (c.max_outside > tol) problem("not convex within tol");
    return c;
}

std::vector<double> exterior_angles(const ConvexPolyhedron& p) {
    std::vector<double> phi(p.num_edges());
    for (std::size_t k = 0; k < p.num_edges(); ++k) {
        const Vec3& a = p.normal[p.edges[k].f[0]];
        const Vec3& b = p.normal[p.edges[k].f[1]];
        phi[k] = std::atan2(a.cross(b).norm(), a.dot(b));
    }
    return phi;
}

double surface_area(const ConvexPolyhedron& p) {
    double A = 0;
    for (std::size_t f = 0; f < p.num_faces(); ++f)
        A += 0.5 * newell(p.vertices, p.face_loop(f), p.face_size(f)).dot(p.normal[f]);
    return A;
}

double mean_width_term(const ConvexPolyhedron& p) {
    const std::vector<double> phi = exterior_angles(p);
    double s = 0;
    for (std::size_t k = 0; k < p.num_edges(); ++k)
        s += (p.vertices[p.edges[k].v[1]] - p.vertices[p.edges[k].v[0]]).norm() * phi[k];
    return s;
}

double max_distance(const ConvexPolyhedron& p, const Vec3& c) {
    double r = 0;
    for (const Vec3& v : p.vertices) r = std::max(r, (v - c).norm());
    return r;
}

Vec3 vertex_mean(const ConvexPolyhedron& p) {
    Vec3 m = Vec3::Zero();
    for (const Vec3& v : p.vertices) m += v;
    return m / static_cast<double>(p.vertices.size());
}

} // namespace pilelab::sim::poly

// SPDX-License-Identifier: MIT
#include "sim/poly/shape_table.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/poly/erosion.h"

namespace pilelab::sim::poly {

std::uint32_t ShapeTable::add_body(const ConvexPolyhedron& p, double sphero_radius, double volume,
                                   const Vec3& inertia_per_density) {
    if (p.num_vertices() > max_shape_features || p.num_edges() > max_shape_features ||
        p.num_faces() > max_shape_features)
        throw std::invalid_argument("ShapeTable: shape has more than 256 vertices, edges or faces");
    if (!(sphero_radius >= 0)) throw std::invalid_argument("ShapeTable: sphero radius < 0");
    ShapeRecord r;
    r.v0 = static_cast<std::uint32_t>(vert.size());
    r.e0 = static_cast<std::uint32_t>(edge_vert.size());
    r.f0 = static_cast<std::uint32_t>(face_normal.size());
    r.nv = static_cast<std::uint16_t>(p.num_vertices());
    r.ne = static_cast<std::uint16_t>(p.num_edges());
    r.nf = static_cast<std::uint16_t>(p.num_faces());
    r.sphero_radius = sphero_radius;
    r.volume = volume;
    r.inertia_per_density = inertia_per_density;
    for (const Vec3& v : p.vertices) {
        vert.push_back(v);
        r.core_radius = std::max(r.core_radius, v.norm());
    }
    r.bound_radius = r.core_radius + sphero_radius;
    for (const Edge& e : p.edges) {
        edge_vert.push_back(
            {static_cast<std::uint16_t>(e.v[0]), static_cast<std::uint16_t>(e.v[1])});
        edge_face.push_back(
            {static_cast<std::uint16_t>(e.f[0]), static_cast<std::uint16_t>(e.f[1])});
        edge_half.push_back(0.5 * (p.vertices[e.v[1]] - p.vertices[e.v[0]]).norm());
    }
    for (std::size_t f = 0; f < p.num_faces(); ++f) {
        face_loop.push_back(static_cast<std::uint32_t>(loop.size()));
        face_nv.push_back(static_cast<std::uint16_t>(p.face_size(f)));
        Vec3 c = Vec3::Zero();
        for (std::uint32_t k = 0; k < p.face_size(f); ++k) {
            loop.push_back(static_cast<std::uint16_t>(p.face_loop(f)[k]));
            c += p.vertices[p.face_loop(f)[k]];
            const std::uint32_t k1 = k + 1 == p.face_size(f) ? 0 : k + 1;
            const double len =
                (p.vertices[p.face_loop(f)[k1]] - p.vertices[p.face_loop(f)[k]]).norm();
            loop_inv_len.push_back(len > 0 ? 1.0 / len : 0.0);
        }
        c /= static_cast<double>(p.face_size(f));
        double rad = 0;
        for (std::uint32_t k = 0; k < p.face_size(f); ++k)
            rad = std::max(rad, (p.vertices[p.face_loop(f)[k]] - c).norm());
        face_normal.push_back(p.normal[f]);
        face_offset.push_back(p.offset[f]);
        face_centre.push_back(c);
        face_radius.push_back(rad);
    }
    max_nv = std::max<std::size_t>(max_nv, r.nv);
    max_ne = std::max<std::size_t>(max_ne, r.ne);
    max_nf = std::max<std::size_t>(max_nf, r.nf);
    shapes.push_back(r);
    return static_cast<std::uint32_t>(shapes.size() - 1);
}

PlacedShape ShapeTable::add(const ConvexPolyhedron& core, double R, MassModel model,
                            const ConvexPolyhedron* cell) {
    PlacedShape out;
    if (model == MassModel::exact) {
        out.mass = sphero_mass(core, R);
    } else if (cell) {
        out.mass = polyhedron_mass(*cell);
    } else {
        std::vector<double> h(core.offset);
        for (double& v : h) v += R;
        const Vec3 c = polyhedron_mass(core).centroid;
        // the dilated planes' polyhedron lies within (circumradius + R)/cos(angle) of c; the
        // factor 4 is a generous bound for any sane cell
        const ErosionResult outer =
            intersect_halfspaces(core.normal, h, c, 4 * (max_distance(core, c) + R));
        if (outer.status != ErosionStatus::ok)
            throw std::invalid_argument("ShapeTable::add: cannot build the dilated cell");
        out.mass = polyhedron_mass(outer.core);
    }
    const PrincipalFrame fr = principal_frame(out.mass.inertia);
    const Mat3 Rt = fr.axes.transpose();
    const ConvexPolyhedron body = transformed(core, Rt, -(Rt * out.mass.centroid));
    out.id = add_body(body, R, out.mass.volume, fr.moments);
    out.x = out.mass.centroid;
    out.q = fr.q;
    return out;
}

ConvexPolyhedron ShapeTable::polyhedron(std::size_t i) const {
    const ShapeRecord& r = shapes[i];
    std::vector<Vec3> v(vert.begin() + r.v0, vert.begin() + r.v0 + r.nv);
    std::vector<std::vector<std::uint32_t>> loops(r.nf);
    std::vector<Vec3> n(r.nf);
    for (std::size_t f = 0; f < r.nf; ++f) {
        const std::size_t g = r.f0 + f;
        for (std::size_t k = 0; k < face_nv[g]; ++k) loops[f].push_back(loop[face_loop[g] + k]);
        n[f] = face_normal[g];
    }
    ConvexPolyhedron p = make_polyhedron(std::move(v), loops, &n);
    for (std::size_t f = 0; f < r.nf; ++f) p.offset[f] = face_offset[r.f0 + f];
    return p;
}

void pose_features(const ShapeTable& t, std::uint32_t s, const Vec3& x, const Quat& q, Vec3* v,
                   Vec3* n, double* h, Vec3* fc) {
    const ShapeRecord& r = t.shapes[s];
    const Mat3 R = q.toRotationMatrix();
    const Vec3* vb = t.vert.data() + r.v0;
    for (std::size_t i = 0; i < r.nv; ++i) v[i] = x + R * vb[i];
    for (std::size_t f = 0; f < r.nf; ++f) {
        const std::size_t g = r.f0 + f;
        n[f] = R * t.face_normal[g];
        h[f] = t.face_offset[g] + n[f].dot(x);
        if (fc) fc[f] = x + R * t.face_centre[g];
    }
}

void WorldFeatures::assign(const ShapeTable& t, std::span<const std::int32_t> shape,
                           bool face_centres) {
    t_ = &t;
    shape_.assign(shape.begin(), shape.end());
    const std::size_t n = shape_.size();
    vbeg_.assign(n + 1, 0);
    fbeg_.assign(n + 1, 0);
    for (std::size_t g = 0; g < n; ++g) {
        const std::int32_t s = shape_[g];
        if (s >= 0 && static_cast<std::size_t>(s) >= t.size())
            throw std::out_of_range("WorldFeatures::assign: shape id out of range");
        vbeg_[g + 1] = vbeg_[g] + (s >= 0 ? t.shapes[static_cast<std::size_t>(s)].nv : 0u);
        fbeg_[g + 1] = fbeg_[g] + (s >= 0 ? t.shapes[static_cast<std::size_t>(s)].nf : 0u);
    }
    x_.assign(n, Vec3::Zero());
    v_.assign(vbeg_[n], Vec3::Zero());
    n_.assign(fbeg_[n], Vec3::Zero());
    if (face_centres)
        fc_.assign(fbeg_[n], Vec3::Zero());
    else
        fc_.clear();
    h_.assign(fbeg_[n], 0.0);
}

void WorldFeatures::update(std::span<const Vec3> x, std::span<const Quat> q) {
    const auto n = static_cast<std::ptrdiff_t>(shape_.size());
    if (x.size() < shape_.size() || q.size() < shape_.size())
        throw std::invalid_argument("WorldFeatures::update: fewer poses than grains");
#pragma omp parallel for schedule(static) if (n > 256) // tiny worlds: a barrier costs more
    for (std::ptrdiff_t g = 0; g < n; ++g) {
        const auto k = static_cast<std::size_t>(g);
        x_[k] = x[k];
        if (shape_[k] < 0) continue;
        pose_features(*t_, static_cast<std::uint32_t>(shape_[k]), x[k], q[k], &v_[vbeg_[k]],
                      &n_[fbeg_[k]], &h_[fbeg_[k]], fc_.empty() ? nullptr : &fc_[fbeg_[k]]);
    }
}

} // namespace pilelab::sim::poly

// SPDX-License-Identifier: MIT
// Sphero-polyhedron triangulation. Per shape: face normals (Newell), the half-edge twin map, then
// face fans, edge strips and vertex patches. Triangle winding is fixed against the surface
// normals, so input faces only need a consistent loop (either orientation is accepted).
#include "render/sphero_mesh.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pilelab::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 slerp_unit(const Vec3& a, const Vec3& b, double t) {
    const double c = std::clamp(a.dot(b), -1.0, 1.0);
    const double th = std::acos(c);
    if (th < 1e-6) return ((1 - t) * a + t * b).normalized();
    const double s = std::sin(th);
    return (std::sin((1 - t) * th) / s * a + std::sin(t * th) / s * b).normalized();
}

/// Builds one shape into `m` (instance 0). All working arrays are members, reused between
/// shapes, so building many shapes allocates almost nothing.
class ShapeBuilder {
public:
    void build(const ShapeTable& t, std::size_t s, double max_seg, Mesh& m);
    /// The last built shape's mesh vertices in double precision (positions m, unit normals).
    const std::vector<Vec3>& positions() const { return pos_; }
    const std::vector<Vec3>& normals() const { return nrm_; }

private:
    std::uint32_t vertex(Mesh& m, const Vec3& p, const Vec3& n) {
        MeshVertex v;
        v.position_m[0] = static_cast<float>(p.x());
        v.position_m[1] = static_cast<float>(p.y());
        v.position_m[2] = static_cast<float>(p.z());
        v.normal = pack_normal(n);
        v.instance = 0;
        m.vertices.push_back(v);
        pos_.push_back(p);
        nrm_.push_back(n);
        return static_cast<std::uint32_t>(m.vertices.size() - 1);
    }
    /// Appends a triangle wound counter-clockwise about its vertex normals.
    void tri(Mesh& m, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
        const Vec3 g = (pos_[b] - pos_[a]).cross(pos_[c] - pos_[a]);
        const Vec3 n = nrm_[a] + nrm_[b] + nrm_[c];
        if (g.dot(n) < 0) std::swap(b, c);
        m.indices.insert(m.indices.end(), {a, b, c});
    }

    std::vector<Vec3> pos_, nrm_;     // of the mesh vertices of this shape
    std::vector<Vec3> fn_;            // face normals
    std::vector<std::uint32_t> slot_; // mesh vertex of each corner (= half-edge start)
    std::vector<std::uint32_t> face_of_, next_of_, twin_;
    std::vector<std::uint32_t> out_off_, out_; // half-edges leaving each shape vertex (CSR)
    std::vector<std::uint32_t> strip_off_, strip_len_, strip_; // per half-edge: verts at start
    std::vector<std::uint32_t> at_a_, at_b_, ring_, ring2_, boundary_;
    std::vector<Vec3> bn_;
    std::vector<char> done_;
};

void ShapeBuilder::build(const ShapeTable& t, std::size_t s, double max_seg, Mesh& m) {
    constexpr std::uint32_t none = ~0u;
    m.clear();
    pos_.clear();
    nrm_.clear();
    fn_.clear();
    slot_.clear();
    const Vec3* V = t.vertices_m.data() + t.vertex_offset[s];
    const std::uint32_t nv = t.vertex_offset[s + 1] - t.vertex_offset[s];
    const std::uint32_t f0 = t.face_offset[s], f1 = t.face_offset[s + 1];
    const std::uint32_t c0 = t.face_vertex_offset[f0];
    const std::uint32_t nc = t.face_vertex_offset[f1] - c0;
    const std::uint32_t* FV = t.face_vertices.data() + c0; // corner k -> shape vertex
    const double R = t.sphero_radius_m[s];
    Vec3 centre = Vec3::Zero();
    for (std::uint32_t i = 0; i < nv; ++i) centre += V[i];
    centre /= nv;

    // corners: face, next corner in the face
    face_of_.resize(nc);
    next_of_.resize(nc);
    for (std::uint32_t f = f0; f < f1; ++f) {
        const std::uint32_t b = t.face_vertex_offset[f] - c0, e = t.face_vertex_offset[f + 1] - c0;
        for (std::uint32_t k = b; k < e; ++k) {
            face_of_[k] = f - f0;
            next_of_[k] = k + 1 < e ? k + 1 : b;
        }
    }
    // face normals (Newell), pointing away from the centre; face corners and fans
    for (std::uint32_t f = f0; f < f1; ++f) {
        Vec3 n = Vec3::Zero(), c = Vec3::Zero();
        const std::uint32_t b = t.face_vertex_offset[f] - c0, e = t.face_vertex_offset[f + 1] - c0;
        for (std::uint32_t k = b; k < e; ++k) {
            const Vec3& p = V[FV[k]];
            const Vec3& q = V[FV[next_of_[k]]];
            n += Vec3((p.y() - q.y()) * (p.z() + q.z()), (p.z() - q.z()) * (p.x() + q.x()),
                      (p.x() - q.x()) * (p.y() + q.y()));
            c += p;
        }
        c /= static_cast<double>(e - b);
        n.normalize();
        if (n.dot(c - centre) < 0) n = -n;
        fn_.push_back(n);
        for (std::uint32_t k = b; k < e; ++k) slot_.push_back(vertex(m, V[FV[k]] + R * n, n));
        for (std::uint32_t k = b + 1; k + 1 < e; ++k) tri(m, slot_[b], slot_[k], slot_[k + 1]);
    }
    if (R <= 0) return;

    // twins: half-edge k runs from FV[k] to FV[next_of_[k]]; its twin leaves FV[next_of_[k]]
    out_off_.assign(nv + 1, 0);
    for (std::uint32_t k = 0; k < nc; ++k) ++out_off_[FV[k] + 1];
    for (std::uint32_t i = 0; i < nv; ++i) out_off_[i + 1] += out_off_[i];
    out_.resize(nc);
    ring_.assign(out_off_.begin(), out_off_.end() - 1); // fill cursors
    for (std::uint32_t k = 0; k < nc; ++k) out_[ring_[FV[k]]++] = k;
    twin_.assign(nc, none);
    for (std::uint32_t k = 0; k < nc; ++k) {
        const std::uint32_t a = FV[k], b = FV[next_of_[k]];
        for (std::uint32_t j = out_off_[b]; j < out_off_[b + 1]; ++j)
            if (FV[next_of_[out_[j]]] == a) twin_[k] = out_[j];
    }
    // edge strips; strip_ holds, per half-edge, the mesh vertices at its start from its face
    // towards the twin's face
    strip_off_.assign(nc, 0);
    strip_len_.assign(nc, 0);
    strip_.clear();
    const bool one_segment = max_seg >= kPi - 1e-9;
    for (std::uint32_t k = 0; k < nc; ++k) {
        const std::uint32_t tw = twin_[k];
        const std::uint32_t a = FV[k], b = FV[next_of_[k]];
        if (tw == none || a > b) continue; // open edge, or done from the other side
        const Vec3& nf = fn_[face_of_[k]];
        const Vec3& ng = fn_[face_of_[tw]];
        int seg = 1;
        if (!one_segment) {
            const double th = std::acos(std::clamp(nf.dot(ng), -1.0, 1.0));
            seg = std::max(1, static_cast<int>(std::ceil(th / max_seg - 1e-9)));
        }
        at_a_.assign(1, slot_[k]);
        at_b_.assign(1, slot_[next_of_[k]]);
        for (int j = 1; j < seg; ++j) {
            const Vec3 n = slerp_unit(nf, ng, static_cast<double>(j) / seg);
            at_a_.push_back(vertex(m, V[a] + R * n, n));
            at_b_.push_back(vertex(m, V[b] + R * n, n));
        }
        at_a_.push_back(slot_[next_of_[tw]]); // a in face g
        at_b_.push_back(slot_[tw]);           // b in face g
        for (int j = 0; j < seg; ++j) {
            tri(m, at_a_[j], at_b_[j], at_b_[j + 1]);
            tri(m, at_a_[j], at_b_[j + 1], at_a_[j + 1]);
        }
        const auto len = static_cast<std::uint32_t>(at_a_.size());
        strip_off_[k] = static_cast<std::uint32_t>(strip_.size());
        strip_len_[k] = len;
        strip_.insert(strip_.end(), at_a_.begin(), at_a_.end());
        strip_off_[tw] = static_cast<std::uint32_t>(strip_.size());
        strip_len_[tw] = len;
        strip_.insert(strip_.end(), at_b_.rbegin(), at_b_.rend());
    }
    // vertex patches: walk the faces around each vertex through the edges leaving it
    done_.assign(nc, 0);
    for (std::uint32_t k0 = 0; k0 < nc; ++k0) {
        if (done_[k0]) continue;
        boundary_.clear();
        std::uint32_t k = k0;
        bool closed = true;
        for (std::uint32_t guard = 0; guard <= nc; ++guard) {
            done_[k] = 1;
            if (strip_len_[k] == 0) {
                closed = false;
                break;
            }
            const std::uint32_t* st = strip_.data() + strip_off_[k];
            boundary_.insert(boundary_.end(), st, st + strip_len_[k] - 1);
            k = next_of_[twin_[k]]; // the half-edge leaving the same vertex in the next face
            if (k == k0) break;
        }
        if (!closed || boundary_.size() < 3) continue;
        const std::size_t B = boundary_.size();
        if (B == 3 && one_segment) {
            tri(m, boundary_[0], boundary_[1], boundary_[2]);
            continue;
        }
        if (one_segment) {
            for (std::size_t i = 1; i + 1 < B; ++i)
                tri(m, boundary_[0], boundary_[i], boundary_[i + 1]);
            continue;
        }
        bn_.clear();
        Vec3 sum = Vec3::Zero();
        for (std::uint32_t v : boundary_) {
            bn_.push_back(nrm_[v]);
            sum += nrm_[v];
        }
        const Vec3 ncen = sum.normalized();
        double radius = 0;
        for (const Vec3& n : bn_)
            radius = std::max(radius, std::acos(std::clamp(n.dot(ncen), -1.0, 1.0)));
        const int rings = std::max(1, static_cast<int>(std::ceil(radius / max_seg - 1e-9)));
        if (rings == 1 && B == 3) {
            tri(m, boundary_[0], boundary_[1], boundary_[2]);
            continue;
        }
        const Vec3 A = V[FV[k0]];
        const std::uint32_t c = vertex(m, A + R * ncen, ncen);
        ring_.assign(B, c);
        for (int r = 1; r <= rings; ++r) {
            if (r == rings) {
                ring2_ = boundary_;
            } else {
                ring2_.clear();
                for (std::size_t i = 0; i < B; ++i) {
                    const Vec3 n = slerp_unit(ncen, bn_[i], static_cast<double>(r) / rings);
                    ring2_.push_back(vertex(m, A + R * n, n));
                }
            }
            for (std::size_t i = 0; i < B; ++i) {
                const std::size_t j = (i + 1) % B;
                if (r == 1) {
                    tri(m, c, ring2_[i], ring2_[j]);
                } else {
                    tri(m, ring_[i], ring2_[i], ring2_[j]);
                    tri(m, ring_[i], ring2_[j], ring_[j]);
                }
            }
            ring_.swap(ring2_);
        }
    }
}

} // namespace

std::uint32_t pack_normal(const Eigen::Vector3d& n) {
    auto q = [](double v) {
        const long i = std::lround(std::clamp(v, -1.0, 1.0) * 511.0);
        return static_cast<std::uint32_t>(i) & 0x3FFu;
    };
    return q(n.x()) | (q(n.y()) << 10) | (q(n.z()) << 20);
}

Eigen::Vector3d unpack_normal(std::uint32_t p) {
    auto s = [](std::uint32_t v) {
        const int i = static_cast<int>(v & 0x3FFu);
        return std::max(-1.0, (i >= 512 ? i - 1024 : i) / 511.0);
    };
    return {s(p), s(p >> 10), s(p >> 20)};
}

double segment_angle_for(double radius_px, double tolerance_px) {
    if (!(radius_px > tolerance_px)) return kPi;
    return std::min(kPi, 2 * std::acos(1 - tolerance_px / radius_px));
}

void append_sphero_polyhedron(const ShapeTable& table, std::size_t s, double max_segment_rad,
                              std::uint32_t instance, Mesh& io) {
    Mesh one;
    ShapeBuilder b;
    b.build(table, s, max_segment_rad, one);
    const auto base = static_cast<std::uint32_t>(io.vertices.size());
    for (MeshVertex v : one.vertices) {
        v.instance = instance;
        io.vertices.push_back(v);
    }
    for (std::uint32_t i : one.indices) io.indices.push_back(base + i);
}

std::vector<data::BodyMesh> rounded_body_meshes(const ShapeTable& table, double max_segment_rad) {
    std::vector<data::BodyMesh> out(table.size());
    Mesh one;
    ShapeBuilder b;
    for (std::size_t s = 0; s < table.size(); ++s) {
        b.build(table, s, max_segment_rad, one);
        out[s].position_m = b.positions();
        out[s].normal = b.normals();
        out[s].triangles = one.indices;
    }
    return out;
}

void append_sharp_polyhedron(const ShapeTable& t, std::size_t s, std::uint32_t instance, Mesh& io) {
    const Vec3* V = t.vertices_m.data() + t.vertex_offset[s];
    const std::uint32_t nv = t.vertex_offset[s + 1] - t.vertex_offset[s];
    const std::uint32_t f0 = t.face_offset[s], f1 = t.face_offset[s + 1];
    const std::uint32_t* FV = t.face_vertices.data();
    const double R = t.sphero_radius_m[s];
    Vec3 centre = Vec3::Zero();
    for (std::uint32_t i = 0; i < nv; ++i) centre += V[i];
    centre /= nv;
    // normal equations N^T N m = N^T 1 per vertex, accumulated over its faces
    std::vector<Eigen::Matrix3d> ata(nv, Eigen::Matrix3d::Zero());
    std::vector<Vec3> atb(nv, Vec3::Zero());
    std::vector<Vec3> fn;
    for (std::uint32_t f = f0; f < f1; ++f) {
        const std::uint32_t b = t.face_vertex_offset[f], e = t.face_vertex_offset[f + 1];
        Vec3 n = Vec3::Zero(), c = Vec3::Zero();
        for (std::uint32_t k = b; k < e; ++k) {
            n += V[FV[k]].cross(V[FV[k + 1 < e ? k + 1 : b]]);
            c += V[FV[k]];
        }
        n.normalize();
        if (n.dot(c / static_cast<double>(e - b) - centre) < 0) n = -n;
        fn.push_back(n);
        for (std::uint32_t k = b; k < e; ++k) {
            ata[FV[k]] += n * n.transpose();
            atb[FV[k]] += n;
        }
    }
    const auto base = static_cast<std::uint32_t>(io.vertices.size());
    for (std::uint32_t i = 0; i < nv; ++i) {
        const Vec3 m = R > 0 ? Vec3(ata[i].ldlt().solve(atb[i])) : Vec3::Zero();
        const Vec3 p = V[i] + R * m;
        MeshVertex v;
        v.position_m[0] = static_cast<float>(p.x());
        v.position_m[1] = static_cast<float>(p.y());
        v.position_m[2] = static_cast<float>(p.z());
        v.normal = pack_normal((p - centre).normalized());
        v.instance = instance;
        io.vertices.push_back(v);
    }
    for (std::uint32_t f = f0; f < f1; ++f) {
        const std::uint32_t b = t.face_vertex_offset[f], e = t.face_vertex_offset[f + 1];
        for (std::uint32_t k = b + 1; k + 1 < e; ++k) {
            std::uint32_t i0 = FV[b], i1 = FV[k], i2 = FV[k + 1];
            if ((V[i1] - V[i0]).cross(V[i2] - V[i0]).dot(fn[f - f0]) < 0) std::swap(i1, i2);
            io.indices.insert(io.indices.end(), {base + i0, base + i1, base + i2});
        }
    }
}

void build_instance_meshes(const ShapeTable& table, const std::vector<std::int32_t>& shape_of,
                           double max_segment_rad, Mesh& out, bool sharp,
                           std::vector<IndexRange>* ranges) {
    out.clear();
    if (ranges) ranges->assign(shape_of.size(), IndexRange{});
    std::vector<std::uint32_t> order(shape_of.size());
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return shape_of[a] < shape_of[b]; });
    ShapeBuilder b;
    Mesh one;
    std::int32_t built = -1;
    for (std::uint32_t inst : order) {
        const std::int32_t s = shape_of[inst];
        if (s < 0) continue;
        if (s != built) {
            if (sharp) {
                one.clear();
                append_sharp_polyhedron(table, static_cast<std::size_t>(s), 0, one);
            } else {
                b.build(table, static_cast<std::size_t>(s), max_segment_rad, one);
            }
            if (built < 0) { // reserve from the first shape: growing 100 MB arrays is slow
                const double n = 1.15 * static_cast<double>(order.size());
                out.vertices.reserve(static_cast<std::size_t>(n * one.vertices.size()));
                out.indices.reserve(static_cast<std::size_t>(n * one.indices.size()));
            }
            built = s;
        }
        const auto base = static_cast<std::uint32_t>(out.vertices.size());
        for (MeshVertex v : one.vertices) {
            v.instance = inst;
            out.vertices.push_back(v);
        }
        if (ranges)
            (*ranges)[inst] = {static_cast<std::uint32_t>(out.indices.size()),
                               static_cast<std::uint32_t>(one.indices.size())};
        for (std::uint32_t i : one.indices) out.indices.push_back(base + i);
    }
}

void shape_radii(const ShapeTable& t, std::size_t s, double& inscribed, double& bounding) {
    const Vec3* V = t.vertices_m.data() + t.vertex_offset[s];
    const std::uint32_t nv = t.vertex_offset[s + 1] - t.vertex_offset[s];
    const std::uint32_t* FV = t.face_vertices.data();
    const double R = t.sphero_radius_m[s];
    double far = 0;
    Vec3 mid = Vec3::Zero();
    for (std::uint32_t i = 0; i < nv; ++i) {
        far = std::max(far, V[i].norm());
        mid += V[i];
    }
    mid /= nv;
    // distance from the origin to each face plane; the origin must be behind every face
    double near = 1e300;
    for (std::uint32_t f = t.face_offset[s]; f < t.face_offset[s + 1]; ++f) {
        const std::uint32_t b = t.face_vertex_offset[f], e = t.face_vertex_offset[f + 1];
        Vec3 n = Vec3::Zero(), c = Vec3::Zero();
        for (std::uint32_t k = b; k < e; ++k) {
            n += V[FV[k]].cross(V[FV[k + 1 < e ? k + 1 : b]]);
            c += V[FV[k]];
        }
        if (n.norm() == 0) continue;
        n.normalize();
        c /= static_cast<double>(e - b);
        if (n.dot(c - mid) < 0) n = -n; // outward
        const double h = n.dot(c);      // signed distance of the plane from the origin
        near = std::min(near, h);
    }
    inscribed = near > 0 && near < 1e300 ? near + R : 0.0;
    bounding = far + R;
}

} // namespace pilelab::render

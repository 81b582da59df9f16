// SPDX-License-Identifier: MIT
// Half-space intersection with voro++ and the repair of its output (see erosion.h).
#include "sim/poly/erosion.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include <Eigen/LU>
#include <voro++/voro++.hh>

#include "sim/poly/mass.h"

namespace pilelab::sim::poly {
namespace {

std::size_t find_root(std::vector<std::size_t>& parent, std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
}

} // namespace

void ErosionSettings::validate() const {
    if (!(merge_tol > 0 && merge_tol < 1e-2))
        throw SettingsError("erosion.merge_tol",
                            "must be in (0, 1e-2) (relative to the cell size)");
    if (!(min_inradius >= 0 && min_inradius < 0.5))
        throw SettingsError("erosion.min_inradius", "must be in [0, 0.5) (relative)");
}

const char* to_string(ErosionStatus s) {
    switch (s) {
    case ErosionStatus::ok:
        return "ok";
    case ErosionStatus::too_thin:
        return "too_thin";
    case ErosionStatus::degenerate:
        return "degenerate";
    }
    return "?";
}

ChebyshevCentre chebyshev_centre(const std::vector<Vec3>& n, const std::vector<double>& h) {
    ChebyshevCentre best;
    best.radius = -std::numeric_limits<double>::infinity();
    const std::size_t m = n.size();
    double scale = 0;
    for (double v : h) scale = std::max(scale, std::abs(v));
    const double tol = 1e-12 * std::max(scale, 1e-300);
    for (std::size_t a = 0; a < m; ++a)
        for (std::size_t b = a + 1; b < m; ++b)
            for (std::size_t c = b + 1; c < m; ++c)
                for (std::size_t d = c + 1; d < m; ++d) {
                    const std::size_t id[4] = {a, b, c, d};
                    Eigen::Matrix4d A;
                    Eigen::Vector4d rhs;
                    for (int k = 0; k < 4; ++k) {
                        A.row(k) << n[id[k]].x(), n[id[k]].y(), n[id[k]].z(), 1.0;
                        rhs(k) = h[id[k]];
                    }
                    Eigen::PartialPivLU<Eigen::Matrix4d> lu(A);
                    if (!(std::abs(lu.determinant()) > 1e-12)) continue;
                    const Eigen::Vector4d s = lu.solve(rhs);
                    if (!(s(3) > best.radius)) continue;
                    const Vec3 x(s(0), s(1), s(2));
                    bool ok = true;
                    for (std::size_t j = 0; j < m && ok; ++j) ok = n[j].dot(x) + s(3) <= h[j] + tol;
                    if (ok) {
                        best.centre = x;
                        best.radius = s(3);
                    }
                }
    return best;
}

ErosionResult intersect_halfspaces(const std::vector<Vec3>& n, const std::vector<double>& h,
                                   const Vec3& c, double extent, const ErosionSettings& s) {
    ErosionResult r;
    r.status = ErosionStatus::degenerate;
    const double L = extent;
    if (!(L > 0) || n.size() != h.size() || n.size() < 4) {
        r.problem = "bad input";
        return r;
    }
    double margin = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < n.size(); ++k) margin = std::min(margin, h[k] - n[k].dot(c));
    r.inradius = margin;
    if (!(margin > 0)) {
        r.status = ErosionStatus::too_thin;
        r.problem = "interior point outside";
        return r;
    }
    // Scaled coordinates y = (x - c)/L: the result lies inside the unit ball, the box is larger.
    voro::voronoicell_neighbor vc;
    const double B = 1.05;
    vc.init(-B, B, -B, B, -B, B);
    for (std::size_t k = 0; k < n.size(); ++k) {
        const double hk = (h[k] - n[k].dot(c)) / L;
        // voro++ keeps y . v < rsq/2 for the vector v: with v = n_k (unit), rsq = 2 h_k.
        if (!vc.nplane(n[k].x(), n[k].y(), n[k].z(), 2.0 * hk, static_cast<int>(k) + 1)) {
            r.problem = "a plane cut removed everything";
            return r;
        }
    }
    std::vector<int> nb, fv;
    std::vector<double> vv;
    vc.neighbors(nb);
    vc.face_vertices(fv);
    vc.vertices(vv);
    for (int id : nb)
        if (id <= 0) { // a face of the initial box survived: not bounded within extent
            r.problem = "unbounded within the extent";
            return r;
        }
    const std::size_t nvert = vv.size() / 3;
    if (nvert < 4) {
        r.problem = "fewer than 4 vertices";
        return r;
    }

    // Merge near-duplicate vertices (union-find on pairs closer than merge_tol).
    std::vector<Vec3> y(nvert);
    for (std::size_t i = 0; i < nvert; ++i) y[i] = Vec3(vv[3 * i], vv[3 * i + 1], vv[3 * i + 2]);
    std::vector<std::size_t> parent(nvert);
    std::iota(parent.begin(), parent.end(), std::size_t{0});
    const double tol2 = s.merge_tol * s.merge_tol;
    for (std::size_t i = 0; i < nvert; ++i)
        for (std::size_t j = i + 1; j < nvert; ++j)
            if ((y[i] - y[j]).squaredNorm() < tol2) {
                const std::size_t a = find_root(parent, i), b = find_root(parent, j);
                if (a != b) parent[std::max(a, b)] = std::min(a, b);
            }
    std::vector<int> newid(nvert, -1);
    std::vector<Vec3> sum(nvert, Vec3::Zero());
    std::vector<int> count(nvert, 0);
    for (std::size_t i = 0; i < nvert; ++i) {
        const std::size_t root = find_root(parent, i);
        sum[root] += y[i];
        ++count[root];
    }
    r.vertices_merged = 0;
    for (std::size_t i = 0; i < nvert; ++i)
        if (find_root(parent, i) != i) ++r.vertices_merged;

    // Face loops through the merge map; drop repeats and faces left with < 3 vertices.
    std::vector<std::vector<std::uint32_t>> loops;
    std::vector<Vec3> normals;
    std::vector<Vec3> verts;
    std::size_t pos = 0;
    for (std::size_t f = 0; f < nb.size(); ++f) {
        const int m = fv[pos];
        std::vector<std::uint32_t> l;
        for (int k = 0; k < m; ++k) {
            const std::size_t root = find_root(parent, static_cast<std::size_t>(fv[pos + 1 + k]));
            if (newid[root] < 0) {
                newid[root] = static_cast<int>(verts.size());
                verts.push_back(c + L * (sum[root] / count[root]));
            }
            const auto id = static_cast<std::uint32_t>(newid[root]);
            if (l.empty() || l.back() != id) l.push_back(id);
        }
        pos += static_cast<std::size_t>(m) + 1;
        while (l.size() > 1 && l.front() == l.back()) l.pop_back();
        if (l.size() < 3) {
            ++r.faces_dropped;
            continue;
        }
        loops.push_back(std::move(l));
        normals.push_back(n[static_cast<std::size_t>(nb[f] - 1)]);
        r.source.push_back(static_cast<std::uint32_t>(nb[f] - 1));
    }
    if (verts.size() < 4 || loops.size() < 4) {
        r.source.clear();
        r.problem = "fewer than 4 vertices or faces after merging";
        return r;
    }
    try {
        r.core = make_polyhedron(std::move(verts), loops, &normals);
    } catch (const std::invalid_argument&) {
        r.source.clear();
        r.problem = "not a closed manifold after merging";
        return r;
    }
    for (std::size_t f = 0; f < r.core.num_faces(); ++f) r.core.offset[f] = h[r.source[f]];
    // merged vertices may leave their planes by up to merge_tol L; edges shorter than merge_tol L
    // were merged away (a short edge above that is exact geometry and is kept)
    const PolyhedronCheck chk =
        check_polyhedron(r.core, 10 * s.merge_tol * L, 0.5 * s.merge_tol * L);
    if (!chk.ok || !(polyhedron_mass(r.core).volume > 0)) {
        r.source.clear();
        r.problem = chk.ok ? "zero volume" : "check failed (planarity or convexity)";
        return r;
    }
    r.status = ErosionStatus::ok;
    return r;
}

ErosionResult erode(const ConvexPolyhedron& cell, double R, const ErosionSettings& s) {
    const Vec3 centroid = polyhedron_mass(cell).centroid;
    const double L = max_distance(cell, centroid);
    std::vector<double> h(cell.offset);
    for (double& v : h) v -= R;
    double margin = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < h.size(); ++k)
        margin = std::min(margin, h[k] - cell.normal[k].dot(centroid));
    Vec3 c = centroid;
    bool cheb = false;
    if (!(margin > s.min_inradius * L)) {
        const ChebyshevCentre cc = chebyshev_centre(cell.normal, h);
        if (!(cc.radius > s.min_inradius * L)) {
            ErosionResult r;
            r.status = ErosionStatus::too_thin;
            r.inradius = cc.radius;
            r.problem = "inradius below R_s + min_inradius L";
            return r;
        }
        c = cc.centre;
        cheb = true;
    }
    // core in cell in Ball(centroid, L), so within L + |c - centroid| of c
    ErosionResult r = intersect_halfspaces(cell.normal, h, c, L + (c - centroid).norm(), s);
    r.used_chebyshev = cheb;
    return r;
}

} // namespace pilelab::sim::poly

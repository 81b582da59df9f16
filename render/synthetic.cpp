// SPDX-License-Identifier: MIT
// Random polyhedra by half-space intersection (brute-force vertex enumeration over plane
// triples: fine for ~15 planes) and lattice piles.
#include "render/synthetic.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Dense>

namespace pilelab::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

Quat random_rotation(std::mt19937_64& rng) {
    std::normal_distribution<double> g;
    Quat q(g(rng), g(rng), g(rng), g(rng));
    q.normalize();
    return q;
}

} // namespace

std::size_t add_random_polyhedron(std::mt19937_64& rng, double radius, double r_s, int n,
                                  ShapeTable& table) {
    std::uniform_real_distribution<double> u(-1, 1);
    const Quat rot = random_rotation(rng);
    std::vector<Vec3> nrm(static_cast<std::size_t>(n));
    std::vector<double> h(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        // Fibonacci sphere, jittered
        const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z);
        const double a = i * kPi * (3 - std::sqrt(5.0));
        Vec3 d(r * std::cos(a) + 0.25 * u(rng), r * std::sin(a) + 0.25 * u(rng), z + 0.25 * u(rng));
        nrm[static_cast<std::size_t>(i)] = rot * d.normalized();
        h[static_cast<std::size_t>(i)] = radius * (1 + 0.12 * u(rng)) - r_s;
    }
    const double eps = 1e-9 * radius;
    std::vector<Vec3> verts;
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
            for (int k = j + 1; k < n; ++k) {
                Eigen::Matrix3d A;
                A.row(0) = nrm[static_cast<std::size_t>(i)];
                A.row(1) = nrm[static_cast<std::size_t>(j)];
                A.row(2) = nrm[static_cast<std::size_t>(k)];
                if (std::abs(A.determinant()) < 1e-6) continue;
                const Vec3 x = A.partialPivLu().solve(Vec3(h[static_cast<std::size_t>(i)],
                                                           h[static_cast<std::size_t>(j)],
                                                           h[static_cast<std::size_t>(k)]));
                bool inside = true;
                for (int m = 0; m < n && inside; ++m)
                    inside = nrm[static_cast<std::size_t>(m)].dot(x) <=
                             h[static_cast<std::size_t>(m)] + 1e3 * eps;
                if (!inside) continue;
                bool dup = false;
                for (const Vec3& v : verts) dup = dup || (v - x).norm() < 1e4 * eps;
                if (!dup) verts.push_back(x);
            }
    std::vector<std::vector<std::uint32_t>> faces;
    for (int i = 0; i < n; ++i) {
        const Vec3& nn = nrm[static_cast<std::size_t>(i)];
        std::vector<std::uint32_t> f;
        Vec3 c = Vec3::Zero();
        for (std::uint32_t v = 0; v < verts.size(); ++v)
            if (std::abs(nn.dot(verts[v]) - h[static_cast<std::size_t>(i)]) < 1e4 * eps) {
                f.push_back(v);
                c += verts[v];
            }
        if (f.size() < 3) continue;
        c /= static_cast<double>(f.size());
        const Vec3 ex = (verts[f[0]] - c).normalized(), ey = nn.cross(ex);
        std::sort(f.begin(), f.end(), [&](std::uint32_t a, std::uint32_t b) {
            const Vec3 pa = verts[a] - c, pb = verts[b] - c;
            return std::atan2(pa.dot(ey), pa.dot(ex)) < std::atan2(pb.dot(ey), pb.dot(ex));
        });
        faces.push_back(std::move(f));
    }
    table.add(verts, faces, r_s);
    return table.size() - 1;
}

void make_synthetic_pile(const SyntheticPile& p, SceneStatic& sc, Frame& fr) {
    std::mt19937_64 rng(p.seed);
    std::uniform_real_distribution<double> u(-1, 1);
    const double d = p.d_m;
    // cone volume with a solid fraction of about 0.55 on the lattice: N d^3 = pi/3 R^2 H
    const double R =
        std::cbrt(3.0 * static_cast<double>(p.grains) * d * d * d / (kPi * p.height_over_radius));
    const double H = p.height_over_radius * R;
    std::vector<Vec3> pts;
    const int m = static_cast<int>(std::ceil(R / d)) + 1;
    for (int iz = 0; iz * d < H; ++iz)
        for (int ix = -m; ix <= m; ++ix)
            for (int iy = -m; iy <= m; ++iy) {
                const Vec3 q(ix * d + 0.15 * d * u(rng), iy * d + 0.15 * d * u(rng),
                             (iz + 0.5) * d + 0.1 * d * u(rng));
                if (std::hypot(q.x(), q.y()) < R * (1 - q.z() / H)) pts.push_back(q);
            }
    std::shuffle(pts.begin(), pts.end(), rng);
    pts.resize(std::min(pts.size(), p.grains));
    sc = SceneStatic{};
    fr = Frame{};
    sc.R_i_m = 0.5 * R;
    sc.source = "synthetic";
    sc.species_names = {"Grain#1", "Grain#2"};
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const double r = 0.5 * d * (0.95 + 0.05 * u(rng));
        sc.radius_m.push_back(p.polyhedra ? 0.6 * d : r);
        sc.species.push_back(static_cast<std::uint8_t>(i & 1));
        if (p.polyhedra) {
            sc.shape.push_back(static_cast<std::int32_t>(
                add_random_polyhedron(rng, 0.5 * d, p.sphero_radius_d * d, p.planes, sc.shapes)));
        } else {
            sc.shape.push_back(-1);
        }
        fr.position_m.push_back(pts[i]);
        fr.orientation.push_back(random_rotation(rng));
    }
    // rough base: one layer of fixed spheres on a jittered lattice
    const double hb = 1.3 * R;
    for (double x = -hb; x <= hb; x += 1.05 * d)
        for (double y = -hb; y <= hb; y += 1.05 * d) {
            sc.fixed_position_m.emplace_back(x + 0.2 * d * u(rng), y + 0.2 * d * u(rng), 0.5 * d);
            sc.fixed_radius_m.push_back(0.5 * d);
        }
    for (auto& p3 : fr.position_m) p3.z() += d;
    sc.plane_z_m = 0;
    sc.z_ref_m = d;
}

} // namespace pilelab::render

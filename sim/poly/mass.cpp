// SPDX-License-Identifier: MIT
// Closed-form mass properties (see mass.h for the formulas).
#include "sim/poly/mass.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace pilelab::sim::poly {
namespace {

/// Raw moments about a reference point: int 1, int x, int x x^T.
struct Moments {
    double v = 0;
    Vec3 m = Vec3::Zero();
    Mat3 s = Mat3::Zero();
    /// Adds a piece given by its moments (v, m, s) about a local origin `o`.
    void add_shifted(double pv, const Vec3& pm, const Mat3& ps, const Vec3& o) {
        v += pv;
        m += pv * o + pm;
        s += pv * o * o.transpose() + o * pm.transpose() + pm * o.transpose() + ps;
    }
};

MassProperties finish(const Moments& mo, const Vec3& ref) {
    MassProperties r;
    r.volume = mo.v;
    const Vec3 c = mo.m / mo.v;
    const Mat3 sc = mo.s - mo.v * c * c.transpose(); // second moment about the centroid
    Mat3 I = sc.trace() * Mat3::Identity() - sc;
    r.inertia = 0.5 * (I + I.transpose());
    r.centroid = ref + c;
    return r;
}

/// Signed-tetrahedra moments of a closed polyhedron, vertices taken relative to ref.
void add_polyhedron(Moments& mo, const ConvexPolyhedron& p, const Vec3& ref) {
    for (std::size_t f = 0; f < p.num_faces(); ++f) {
        const std::uint32_t* l = p.face_loop(f);
        const std::uint32_t m = p.face_size(f);
        const Vec3 a = p.vertices[l[0]] - ref;
        for (std::uint32_t k = 1; k + 1 < m; ++k) {
            const Vec3 b = p.vertices[l[k]] - ref;
            const Vec3 c = p.vertices[l[k + 1]] - ref;
            const double vt = a.dot(b.cross(c)) / 6.0;
            const Vec3 s = a + b + c;
            mo.v += vt;
            mo.m += vt * s / 4.0;
            mo.s += vt / 20.0 *
                    (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
        }
    }
}

} // namespace

const char* to_string(MassModel m) {
    return m == MassModel::exact ? "exact" : "cell";
}

MassProperties polyhedron_mass(const ConvexPolyhedron& p) {
    const Vec3 ref = vertex_mean(p);
    Moments mo;
    add_polyhedron(mo, p, ref);
    return finish(mo, ref);
}

double steiner_volume(const ConvexPolyhedron& core, double R) {
    return polyhedron_mass(core).volume + surface_area(core) * R +
           0.5 * R * R * mean_width_term(core) + 4.0 / 3.0 * pi * R * R * R;
}

MassProperties sphero_mass(const ConvexPolyhedron& p, double R) {
    const Vec3 ref = vertex_mean(p);
    Moments mo;
    add_polyhedron(mo, p, ref);
    if (R <= 0) return finish(mo, ref);
    const double R2 = R * R, R3 = R2 * R, R4 = R3 * R, R5 = R4 * R;

    // Face prisms F x [0, R] n: with polygon moments A, M_F = int p dA, S_F = int p p^T dA,
    // int x = R M_F + R^2/2 A n, int x x^T = R S_F + R^2/2 (M_F n^T + n M_F^T) + R^3/3 A n n^T.
    // Triangle (a, b, c) of area A_t: int p = A_t s/3, int p p^T = A_t/12 (sum v v^T + s s^T).
    for (std::size_t f = 0; f < p.num_faces(); ++f) {
        const std::uint32_t* l = p.face_loop(f);
        const std::uint32_t m = p.face_size(f);
        const Vec3& n = p.normal[f];
        double A = 0;
        Vec3 MF = Vec3::Zero();
        Mat3 SF = Mat3::Zero();
        const Vec3 a = p.vertices[l[0]] - ref;
        for (std::uint32_t k = 1; k + 1 < m; ++k) {
            const Vec3 b = p.vertices[l[k]] - ref;
            const Vec3 c = p.vertices[l[k + 1]] - ref;
            const double At = 0.5 * (b - a).cross(c - a).dot(n);
            const Vec3 s = a + b + c;
            A += At;
            MF += At * s / 3.0;
            SF += At / 12.0 *
                  (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
        }
        mo.v += R * A;
        mo.m += R * MF + 0.5 * R2 * A * n;
        mo.s += R * SF + 0.5 * R2 * (MF * n.transpose() + n * MF.transpose()) +
                R3 / 3.0 * A * n * n.transpose();
    }

    // Edge wedges: x = a + s u + rho (cos t e1 + sin t e2), s in [0, L], rho in [0, R],
    // t in [0, phi], with e1 = n0 and e2 the unit vector perpendicular to u turning towards n1.
    const std::vector<double> phi = exterior_angles(p);
    for (std::size_t k = 0; k < p.num_edges(); ++k) {
        const Edge& e = p.edges[k];
        const double ph = phi[k];
        if (ph <= 0) continue;
        const Vec3 a = p.vertices[e.v[0]] - ref;
        const Vec3 d = p.vertices[e.v[1]] - p.vertices[e.v[0]];
        const double L = d.norm();
        if (L <= 0) continue;
        const Vec3 u = d / L;
        const Vec3 e1 = p.normal[e.f[0]];
        Vec3 e2 = u.cross(e1);
        if (e2.dot(p.normal[e.f[1]]) < 0) e2 = -e2;
        const double sp = std::sin(ph), cp = std::cos(ph), s2 = std::sin(2 * ph);
        const double V = L * ph * R2 / 2;
        const Vec3 ml(L * L / 2 * ph * R2 / 2, L * R3 / 3 * sp, L * R3 / 3 * (1 - cp));
        Mat3 sl;
        sl(0, 0) = L * L * L / 3 * ph * R2 / 2;
        sl(0, 1) = sl(1, 0) = L * L / 2 * R3 / 3 * sp;
        sl(0, 2) = sl(2, 0) = L * L / 2 * R3 / 3 * (1 - cp);
        sl(1, 1) = L * R4 / 4 * (ph / 2 + s2 / 4);
        sl(2, 2) = L * R4 / 4 * (ph / 2 - s2 / 4);
        sl(1, 2) = sl(2, 1) = L * R4 / 4 * (sp * sp / 2);
        Mat3 B;
        B.col(0) = u;
        B.col(1) = e1;
        B.col(2) = e2;
        mo.add_shifted(V, B * ml, B * sl * B.transpose(), a);
    }

    // Vertex cones over the normal cone N_v (spherical polygon, solid angle Omega_v):
    // V = Omega R^3/3, int (x - v) = R^4/4 W1, int (x - v)(x - v)^T = R^5/5 W2, with W1, W2 the
    // closed forms given in mass.h. Omega_v = 2 pi - sum of the face angles at v.
    const std::size_t nv = p.num_vertices();
    std::vector<double> omega(nv, 2 * pi);
    for (std::size_t f = 0; f < p.num_faces(); ++f) {
        const std::uint32_t* l = p.face_loop(f);
        const std::uint32_t m = p.face_size(f);
        for (std::uint32_t k = 0; k < m; ++k) {
            const Vec3& v = p.vertices[l[k]];
            const Vec3 x = p.vertices[l[(k + 1) % m]] - v;
            const Vec3 y = p.vertices[l[(k + m - 1) % m]] - v;
            omega[l[k]] -= std::atan2(x.cross(y).norm(), x.dot(y));
        }
    }
    std::vector<Vec3> w1(nv, Vec3::Zero());
    std::vector<Mat3> w2(nv, Mat3::Zero());
    for (std::size_t k = 0; k < p.num_edges(); ++k) {
        const Edge& e = p.edges[k];
        const Vec3 d = p.vertices[e.v[1]] - p.vertices[e.v[0]];
        const double L = d.norm();
        if (L <= 0) continue;
        const Vec3 u = d / L; // away from v[0]
        const Vec3 t = std::tan(0.5 * phi[k]) * (p.normal[e.f[0]] + p.normal[e.f[1]]);
        w1[e.v[0]] += -0.5 * phi[k] * u;
        w1[e.v[1]] += 0.5 * phi[k] * u;
        w2[e.v[0]] -= t * u.transpose();
        w2[e.v[1]] += t * u.transpose();
    }
    for (std::size_t i = 0; i < nv; ++i) {
        const double om = std::max(omega[i], 0.0);
        Mat3 W2 = (om * Mat3::Identity() + w2[i]) / 3.0;
        W2 = 0.5 * (W2 + W2.transpose());
        mo.add_shifted(om * R3 / 3.0, R4 / 4.0 * w1[i], R5 / 5.0 * W2, p.vertices[i] - ref);
    }
    return finish(mo, ref);
}

PrincipalFrame principal_frame(const Mat3& inertia) {
    Eigen::SelfAdjointEigenSolver<Mat3> es(0.5 * (inertia + inertia.transpose()));
    PrincipalFrame fr;
    fr.moments = es.eigenvalues(); // ascending
    fr.axes = es.eigenvectors();
    // Right-handed frame (MechSys CheckDestroGiro flips an axis for the same purpose).
    if (fr.axes.determinant() < 0) fr.axes.col(2) = -fr.axes.col(2);
    fr.q = quat_from_rotation(fr.axes);
    return fr;
}

Quat quat_from_rotation(const Mat3& m) {
    const double tr = m(0, 0) + m(1, 1) + m(2, 2);
    // 4 q_i^2 for i = w, x, y, z
    const double c[4] = {1 + tr, 1 + 2 * m(0, 0) - tr, 1 + 2 * m(1, 1) - tr, 1 + 2 * m(2, 2) - tr};
    const int k = static_cast<int>(std::max_element(c, c + 4) - c);
    const double s = 2 * std::sqrt(std::max(c[k], 0.0)); // 4 |q_k|
    double w, x, y, z;
    switch (k) {
    case 0:
        w = s / 4;
        x = (m(2, 1) - m(1, 2)) / s;
        y = (m(0, 2) - m(2, 0)) / s;
        z = (m(1, 0) - m(0, 1)) / s;
        break;
    case 1:
        x = s / 4;
        w = (m(2, 1) - m(1, 2)) / s;
        y = (m(0, 1) + m(1, 0)) / s;
        z = (m(0, 2) + m(2, 0)) / s;
        break;
    case 2:
        y = s / 4;
        w = (m(0, 2) - m(2, 0)) / s;
        x = (m(0, 1) + m(1, 0)) / s;
        z = (m(1, 2) + m(2, 1)) / s;
        break;
    default:
        z = s / 4;
        w = (m(1, 0) - m(0, 1)) / s;
        x = (m(0, 2) + m(2, 0)) / s;
        y = (m(1, 2) + m(2, 1)) / s;
        break;
    }
    Quat q(w, x, y, z);
    q.normalize();
    if (q.w() < 0) q.coeffs() = -q.coeffs();
    return q;
}

} // namespace pilelab::sim::poly

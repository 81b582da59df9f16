// SPDX-License-Identifier: MIT
#include "sim/poly/walls.h"

#include <cmath>
#include <limits>

#include "sim/poly/distance.h"

namespace pilelab::sim::poly {

std::size_t base_plane_contacts(const GrainView& g, double z0, double margin, WallContact* out,
                                std::size_t cap) {
    const ShapeRecord& s = *g.shape;
    const double R = s.sphero_radius;
    if (g.x.z() - s.bound_radius >= z0 + margin) return 0; // bounding sphere above the plane
    std::size_t count = 0;
    for (std::size_t i = 0; i < s.nv; ++i) {
        const double delta = R - (g.v[i].z() - z0);
        if (delta > -margin) {
            if (count < cap) {
                WallContact& c = out[count];
                c.vertex = static_cast<std::uint16_t>(i);
                c.delta = delta;
                c.n = Vec3::UnitZ();
                c.point = g.v[i] - (R - 0.5 * delta) * c.n;
            }
            ++count;
        }
    }
    return count;
}

std::size_t cylinder_contacts(const GrainView& g, double Rc, double z_min, double margin,
                              WallContact* out, std::size_t cap) {
    const ShapeRecord& s = *g.shape;
    const double R = s.sphero_radius;
    if (std::hypot(g.x.x(), g.x.y()) + s.bound_radius <= Rc - margin) return 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < s.nv; ++i) {
        const Vec3& v = g.v[i];
        if (v.z() < z_min) continue;
        const double rho = std::hypot(v.x(), v.y());
        const double delta = rho + R - Rc;
        if (delta > -margin) {
            if (count < cap) {
                WallContact& c = out[count];
                c.vertex = static_cast<std::uint16_t>(i);
                c.delta = delta;
                // a vertex on the axis cannot touch a wall of radius Rc > R_s + margin
                c.n = rho > 0 ? Vec3(-v.x() / rho, -v.y() / rho, 0.0) : Vec3(-1.0, 0.0, 0.0);
                c.point = v - (R - 0.5 * delta) * c.n;
            }
            ++count;
        }
    }
    return count;
}

double point_core_distance(const GrainView& g, const Vec3& p, Vec3& q) {
    const ShapeTable& T = *g.table;
    const ShapeRecord& s = *g.shape;
    double best = std::numeric_limits<double>::infinity();
    bool outside = false;
    for (std::size_t f = 0; f < s.nf; ++f) {
        if (g.n[f].dot(p) - g.h[f] <= 0) continue; // p is behind this face's plane
        outside = true;
        const std::size_t k = s.f0 + f;
        Vec3 c = Vec3::Zero();
        double sd = 0;
        const double d2 = point_polygon(p, g.v, T.loop.data() + T.face_loop[k], T.face_nv[k],
                                        g.n[f], g.h[f], c, sd);
        if (d2 < best) {
            best = d2;
            q = c;
        }
    }
    if (!outside) { // inside the convex core: the point itself
        q = p;
        return 0.0;
    }
    return std::sqrt(best);
}

std::size_t rim_contact(const GrainView& g, double Rc, double z0, double margin, WallContact* out) {
    const ShapeRecord& s = *g.shape;
    const double R = s.sphero_radius;
    const double reach = s.bound_radius + R + margin;
    const double rho_g = std::hypot(g.x.x(), g.x.y());
    if (std::abs(g.x.z() - z0) >= reach || std::abs(rho_g - Rc) >= reach) return 0;
    const double th_c = std::atan2(g.x.y(), g.x.x());
    const double half = std::asin(std::min(1.0, reach / Rc));
    auto circle = [&](double th) { return Vec3(Rc * std::cos(th), Rc * std::sin(th), z0); };
    Vec3 q = Vec3::Zero();
    auto f = [&](double th) { return point_core_distance(g, circle(th), q); };
    // golden section on [th_c - half, th_c + half]
    constexpr double ratio = 0.6180339887498949;
    double lo = th_c - half, hi = th_c + half;
    double t1 = hi - ratio * (hi - lo), t2 = lo + ratio * (hi - lo);
    double f1 = f(t1), f2 = f(t2);
    while (hi - lo > 1e-9 * half) {
        if (f1 <= f2) {
            hi = t2;
            t2 = t1;
            f2 = f1;
            t1 = hi - ratio * (hi - lo);
            f1 = f(t1);
        } else {
            lo = t1;
            t1 = t2;
            f1 = f2;
            t2 = lo + ratio * (hi - lo);
            f2 = f(t2);
        }
    }
    const double th = 0.5 * (lo + hi);
    const Vec3 c = circle(th);
    const double dist = point_core_distance(g, c, q);
    const double delta = R - dist;
    if (delta <= -margin) return 0;
    WallContact& w = out[0];
    w.vertex = 0;
    w.delta = delta;
    // from the circle into the grain; a circle point inside the core (delta >= R_s, far beyond
    // the model) pushes along the line from the circle point to the centre
    const Vec3 dir = dist > 0 ? Vec3(q - c) : Vec3(g.x - c);
    w.n = dir.normalized();
    w.point = q - (R - 0.5 * delta) * w.n;
    return 1;
}

} // namespace pilelab::sim::poly

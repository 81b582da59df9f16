// SPDX-License-Identifier: MIT
#include "sim/poly/walls.h"

#include <cmath>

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

} // namespace pilelab::sim::poly

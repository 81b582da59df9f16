// SPDX-License-Identifier: MIT
// Small worlds of sphero-polyhedra built by hand for the engine tests: grains taken from a
// Voronoi column (real, asymmetric shapes) or simple shapes, placed at given poses.
#pragma once

#include <memory>
#include <vector>

#include "sim/contact_law.h"
#include "sim/poly/voronoi_column.h"
#include "sim/poly_contacts.h"
#include "sim/world.h"

namespace pilelab::test {

using sim::Quat;
using sim::Vec3;

struct PolyBody {
    std::uint32_t shape = 0;
    Vec3 x = Vec3::Zero();
    Quat q = Quat::Identity();
    Vec3 v = Vec3::Zero();
    Vec3 w = Vec3::Zero(); ///< world frame (rad/s)
    int species = 0;
};

/// Shapes of a small Voronoi column (d = 2 mm, R_s/d = 0.05): one asymmetric shape per grain.
inline std::shared_ptr<const sim::poly::ShapeTable> voronoi_shapes(std::uint64_t seed = 5) {
    sim::poly::VoronoiColumnSettings vs;
    vs.radius_m = 0.006;
    vs.height_m = 0.006;
    vs.seed = seed;
    sim::poly::PolyGrains g = sim::poly::build_voronoi_column(vs);
    return std::make_shared<const sim::poly::ShapeTable>(std::move(g.shapes));
}

inline double shape_mass(const sim::poly::ShapeTable& t, std::uint32_t s, double rho = 2650) {
    return rho * t[s].volume;
}

/// Contact parameters for polyhedra: K_t = K_n / 2, dt = t_c(K_n, m_min / 2) / dt_div.
inline sim::ContactParams poly_params(double kn, double e, double mu, double m_min,
                                      double dt_div = 40.0) {
    sim::ContactParams c;
    c.kn = kn;
    c.kt = 0.5 * kn;
    c.zeta = sim::damping_ratio(e);
    c.friction.n_species = 2;
    for (auto& row : c.friction.mu) row.fill(mu);
    c.friction.mu_base.fill(mu);
    c.friction.mu_tube = mu;
    c.dt = sim::contact_time(kn, 0.5 * m_min) / dt_div;
    return c;
}

/// A world of the given bodies above the base plane z = plane_z (density 2650 kg/m^3).
inline sim::World make_poly_world(std::shared_ptr<const sim::poly::ShapeTable> t,
                                  const std::vector<PolyBody>& bodies, const sim::ContactParams& c,
                                  double plane_z, double skin = 4e-4, double feature_skin = 3e-4,
                                  double refresh_fraction = 0.5, double rho = 2650) {
    sim::Particles p;
    p.resize(bodies.size());
    p.n_mobile = bodies.size();
    for (std::size_t k = 0; k < bodies.size(); ++k) {
        const PolyBody& b = bodies[k];
        const auto& s = (*t)[b.shape];
        p.x[k] = b.x;
        p.q[k] = b.q;
        p.v[k] = b.v;
        p.w[k] = b.w;
        p.r[k] = s.bound_radius;
        p.m[k] = rho * s.volume;
        p.inv_m[k] = 1.0 / p.m[k];
        p.inertia[k] = rho * s.inertia_per_density;
        p.inv_inertia[k] = p.inertia[k].cwiseInverse();
        p.species[k] = static_cast<std::uint8_t>(b.species);
        p.id[k] = static_cast<std::uint32_t>(k);
        p.shape[k] = static_cast<std::int32_t>(b.shape);
    }
    sim::World w(std::move(p), c, plane_z, skin, 0.2 * skin);
    sim::PolyParams pp;
    pp.feature_skin = feature_skin;
    pp.refresh_fraction = refresh_fraction;
    w.attach_polyhedra(std::make_unique<sim::PolyContacts>(std::move(t), pp));
    return w;
}

/// Rotation taking unit vector a to unit vector b (the shortest one).
inline Quat rotation_onto(const Vec3& a, const Vec3& b) {
    return Quat::FromTwoVectors(a, b);
}

} // namespace pilelab::test

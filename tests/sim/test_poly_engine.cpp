// SPDX-License-Identifier: MIT
// The sphero-polyhedra engine on hand-built worlds: rest on a face, restitution of vertex-first
// impacts, the free asymmetric rigid body (energy and angular momentum of the NO_SQUISH
// splitting), energy conservation with e = 1 and mu = 0, and the observables of polyhedra.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <catch2/catch.hpp>
#include <omp.h>

#include "sim/observables.h"
#include "sim/poly/polyhedron.h"
#include "sim/random.h"
#include "sim/rigid_rotation.h"

#include "poly_fixtures.h"

using namespace pilelab;
using pilelab::test::PolyBody;
using sim::Quat;
using sim::Vec3;

namespace {

/// The body-frame face whose plane is nearest to the centre of mass: resting on it is stable
/// (the minimum of the support function over directions is at a face with the foot of the
/// centre's perpendicular inside it).
std::size_t nearest_face(const sim::poly::ShapeTable& t, std::uint32_t s) {
    const auto& r = t[s];
    std::size_t best = 0;
    for (std::size_t f = 1; f < r.nf; ++f)
        if (t.face_offset[r.f0 + f] < t.face_offset[r.f0 + best]) best = f;
    return best;
}

/// A shape and vertex whose direction from the centre, turned to -z, leaves the vertex lowest
/// by at least `clear` (m) (a clean single-vertex impact through the centre of mass).
std::pair<std::uint32_t, std::size_t> pointed_shape(const sim::poly::ShapeTable& t, double clear) {
    for (std::uint32_t s = 0; s < t.size(); ++s) {
        const auto& r = t[s];
        std::size_t far = 0;
        for (std::size_t v = 1; v < r.nv; ++v)
            if (t.vert[r.v0 + v].norm() > t.vert[r.v0 + far].norm()) far = v;
        const Vec3 u = t.vert[r.v0 + far].normalized();
        double second = 1e300;
        for (std::size_t v = 0; v < r.nv; ++v)
            if (v != far) second = std::min(second, -t.vert[r.v0 + v].dot(u));
        if (t.vert[r.v0 + far].norm() - (-second) > clear) return {s, far};
    }
    FAIL("no shape with a clear lowest vertex");
    return {0, 0};
}

/// Relative tolerance on e of the window-averaged law (as tests/sim/test_impacts.cpp).
double restitution_tolerance(double e) {
    return e < 0.3 ? 0.016 : (e < 0.7 ? 0.004 : 0.0005);
}

Vec3 world_momentum(const sim::Particles& p, std::size_t i) {
    return p.q[i] * p.inertia[i].cwiseProduct(p.q[i].conjugate() * p.w[i]);
}

double kinetic(const sim::Particles& p, std::size_t i) {
    const Vec3 wb = p.q[i].conjugate() * p.w[i];
    return 0.5 * p.m[i] * p.v[i].squaredNorm() + 0.5 * wb.cwiseProduct(wb).dot(p.inertia[i]);
}

/// 12 grains of a small Voronoi column, its packing opened 1.5x (gaps of ~d/2), at random
/// velocities (|v_i| < 0.3 m/s) and spins (|w_i| < 50 rad/s): a gas of polyhedra.
struct Gas {
    std::shared_ptr<const sim::poly::ShapeTable> shapes;
    std::vector<PolyBody> bodies;
    double m_min = 1e300; ///< lightest grain (kg)
};
Gas gas_of_grains(std::uint64_t column_seed, std::uint64_t rng_seed) {
    sim::poly::VoronoiColumnSettings vs;
    vs.radius_m = 0.004;
    vs.height_m = 0.004;
    vs.seed = column_seed;
    sim::poly::PolyGrains g = sim::poly::build_voronoi_column(vs);
    Gas gas;
    gas.shapes = std::make_shared<const sim::poly::ShapeTable>(g.shapes);
    sim::Rng rng(rng_seed);
    for (std::size_t k = 0; k < g.size() && gas.bodies.size() < 12; ++k) {
        PolyBody b;
        b.shape = g.shape[k];
        b.q = g.q[k];
        b.x = 1.5 * g.x[k] + Vec3(0, 0, 1e-3);
        b.v = Vec3(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3));
        b.w = Vec3(rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50));
        gas.bodies.push_back(b);
        gas.m_min = std::min(gas.m_min, test::shape_mass(*gas.shapes, b.shape));
    }
    return gas;
}

} // namespace

TEST_CASE("a grain resting on one face on the base stays at rest", "[sim][poly]") {
    const auto t = test::voronoi_shapes();
    const std::uint32_t s = 3;
    const std::size_t f = nearest_face(*t, s);
    const auto& r = (*t)[s];
    PolyBody b;
    b.shape = s;
    b.q = test::rotation_onto(t->face_normal[r.f0 + f], -Vec3::UnitZ());
    b.x = Vec3(1e-3, -2e-3, t->face_offset[r.f0 + f] + r.sphero_radius); // face on z = 0
    const double m = test::shape_mass(*t, s);
    auto c = test::poly_params(2000, 0.1, 0.4, m);
    sim::World w = test::make_poly_world(t, {b}, c, 0.0);
    w.prime();
    const Vec3 x0 = w.particles().x[0];
    const auto steps = static_cast<int>(std::llround(1.0 / c.dt));
    double max_drift = 0;
    for (int k = 0; k < steps; ++k) {
        w.step();
        max_drift = std::max(max_drift, (w.particles().x[0] - x0).norm());
    }
    INFO("steps " << steps << ", face with " << t->face_nv[r.f0 + f] << " vertices");
    // the weight sinks it by m g / (N K_n) ~ 1e-8 m; the base holds it with its vertex springs
    CHECK(max_drift < 1e-6);
    CHECK(w.particles().v[0].norm() < 1e-6);
    CHECK(w.stats().max_wall_springs == t->face_nv[r.f0 + f]); // one spring per face vertex
    CHECK(w.stats().non_finite == 0);
}

TEST_CASE("a vertex-first drop bounces with the configured restitution", "[sim][poly]") {
    // The vertex farthest from the centre points down, so the impulse passes through the
    // centre of mass: a normal impact of one vertex spring (m_e = m). Tolerance: that of the
    // sphere impacts at t_c/20 (test_impacts.cpp: 1.6 % for e < 0.3, 0.4 % below 0.7, else
    // 0.05 %), here at the engine's default t_c/40.
    const auto t = test::voronoi_shapes();
    const auto [s, vtx] = pointed_shape(*t, 2e-5);
    const auto& r = (*t)[s];
    const Vec3 vb = t->vert[r.v0 + vtx];
    for (double e : {0.1, 0.5, 0.9}) {
        PolyBody b;
        b.shape = s;
        b.q = test::rotation_onto(vb.normalized(), -Vec3::UnitZ());
        b.x = Vec3(0, 0, vb.norm() + r.sphero_radius + 2e-5);
        b.v = Vec3(0, 0, -0.3);
        const double m = test::shape_mass(*t, s);
        auto c = test::poly_params(2000, e, 0.4, m);
        sim::World w = test::make_poly_world(t, {b}, c, 0.0);
        w.set_gravity(0.0);
        w.prime();
        int k = 0;
        while (w.particles().v[0].z() < 0 && k < 100000) {
            w.step();
            ++k;
        }
        for (int j = 0; j < 200; ++j) w.step(); // separate
        const double e_meas = w.particles().v[0].z() / 0.3;
        INFO("e = " << e << ", measured " << e_meas);
        CHECK(std::abs(e_meas / e - 1) < restitution_tolerance(e));
        CHECK(w.particles().w[0].norm() < 1e-9); // no torque: the impulse hit the centre line
        CHECK(w.stats().max_wall_springs == 1);
    }
}

TEST_CASE("a vertex hitting a face head-on bounces with the configured restitution",
          "[sim][poly]") {
    // a Voronoi grain's farthest vertex against the middle of a face of a rounded cube, both
    // centres on the line of impact: one vertex-face spring with the pair's reduced mass
    const auto vt = test::voronoi_shapes();
    auto t = std::make_shared<sim::poly::ShapeTable>(*vt);
    const auto [s, vtx] = pointed_shape(*t, 2e-5);
    const sim::poly::PlacedShape cube =
        t->add(sim::poly::make_box(Vec3::Constant(1e-3)), 1e-4, sim::poly::MassModel::exact);
    const Vec3 vb = t->vert[(*t)[s].v0 + vtx];
    const double ra = (*t)[s].sphero_radius, rc = (*t)[cube.id].sphero_radius;
    for (double e : {0.2, 0.7}) {
        PolyBody a, b;
        a.shape = s;
        a.q = test::rotation_onto(vb.normalized(), -Vec3::UnitZ());
        a.x = Vec3(0, 0, vb.norm() + ra + 1e-3 + rc + 2e-5);
        a.v = Vec3(0, 0, -0.2);
        b.shape = cube.id;
        b.q = cube.q; // body -> the box's own frame: faces along the world axes, centred at 0
        b.x = Vec3::Zero();
        const double m_min = std::min(test::shape_mass(*t, s), test::shape_mass(*t, cube.id));
        auto c = test::poly_params(2000, e, 0.4, m_min);
        sim::World w = test::make_poly_world(t, {a, b}, c, -1.0);
        w.set_gravity(0.0);
        w.prime();
        for (int k = 0; k < 100000; ++k) {
            w.step();
            const auto& p = w.particles();
            const std::size_t ia = p.index_of_id[0], ib = p.index_of_id[1];
            if (p.v[ia].z() - p.v[ib].z() > 0 && w.touching_pairs() == 0) break;
        }
        const auto& p = w.particles();
        const std::size_t ia = p.index_of_id[0], ib = p.index_of_id[1];
        const double e_meas = (p.v[ia].z() - p.v[ib].z()) / 0.2;
        INFO("e = " << e << ", measured " << e_meas);
        CHECK(std::abs(e_meas / e - 1) < restitution_tolerance(e));
        CHECK(w.stats().max_springs == 1);
        // momentum is conserved exactly by the pair force
        CHECK(std::abs(p.m[ia] * p.v[ia].z() + p.m[ib] * p.v[ib].z() - p.m[ia] * -0.2) <
              1e-12 * p.m[ia]);
    }
}

TEST_CASE("the small-angle sine and cosine of the rotation are libm's to rounding", "[sim][poly]") {
    // sim::sin_cos: Taylor series up to |x| = 1/32, libm beyond (the same numbers)
    double worst_s = 0, worst_c = 0;
    for (int k = 0; k <= 4000; ++k) {
        const double x = (k % 2 ? -1.0 : 1.0) * 0.03125 * std::pow(1e-8, k / 4000.0);
        double s = 0, c = 0;
        sim::sin_cos(x, s, c);
        worst_s = std::max(worst_s, std::abs(s - std::sin(x)) / std::abs(std::sin(x)));
        worst_c = std::max(worst_c, std::abs(c - std::cos(x)));
    }
    INFO("largest relative error of sin " << worst_s << ", absolute of cos " << worst_c);
    CHECK(worst_s <= 3.0 * std::numeric_limits<double>::epsilon());
    CHECK(worst_c <= 2.0 * std::numeric_limits<double>::epsilon());
    for (double x : {0.0313, 0.1, -0.5, 2.0, -3.0}) {
        double s = 0, c = 0;
        sim::sin_cos(x, s, c);
        CHECK(std::abs(s - std::sin(x)) <= 2e-16);
        CHECK(std::abs(c - std::cos(x)) <= 2e-16);
    }
}

TEST_CASE("a torque-free asymmetric grain conserves energy and angular momentum", "[sim][poly]") {
    // NO_SQUISH / DLM splitting (sim/rigid_rotation.h): the world angular momentum is kept to
    // rounding, the energy error stays bounded and is second order in dt.
    const auto t = test::voronoi_shapes();
    const std::uint32_t s = 7;
    const Vec3 I = 2650 * (*t)[s].inertia_per_density;
    REQUIRE(I.x() < I.y());
    REQUIRE(I.y() < I.z());
    auto run = [&](double dt, double T) {
        PolyBody b;
        b.shape = s;
        b.q = Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
        b.x = Vec3(0, 0, 1.0);
        b.w = b.q * Vec3(0.3, 20.0, 0.2); // near the intermediate axis: it tumbles
        auto c = test::poly_params(2000, 0.5, 0.4, test::shape_mass(*t, s));
        c.dt = dt;
        sim::World w = test::make_poly_world(t, {b}, c, -1.0);
        w.set_gravity(0.0);
        w.prime();
        const auto& p = w.particles();
        const double e0 = kinetic(p, 0);
        const Vec3 L0 = world_momentum(p, 0);
        double de = 0, dl = 0, dq = 0, flips = 0, last = p.w[0].dot(L0);
        const auto steps = static_cast<long>(std::llround(T / dt));
        for (long k = 0; k < steps; ++k) {
            w.step();
            de = std::max(de, std::abs(kinetic(p, 0) - e0) / e0);
            dl = std::max(dl, (world_momentum(p, 0) - L0).norm() / L0.norm());
            dq = std::max(dq, std::abs(p.q[0].norm() - 1.0));
            // the intermediate axis flips: count sign changes of w_body,y
            const double wy = (p.q[0].conjugate() * p.w[0]).y();
            if (wy * last < 0) ++flips;
            last = wy;
        }
        return std::array<double, 4>{de, dl, dq, flips};
    };
    const double T = 30.0; // ~100 rotation periods at |w| = 20 rad/s
    const auto a = run(1e-3, T), b = run(0.5e-3, T);
    INFO("dt 1e-3: dE/E " << a[0] << ", dL/L " << a[1] << ", flips " << a[3] << "; dt 5e-4: dE/E "
                          << b[0] << ", dL/L " << b[1]);
    CHECK(a[3] >= 4);         // it tumbled (Dzhanibekov flips of the intermediate axis)
    CHECK(a[0] < 3e-4);       // (w dt)^2 = 4e-4: bounded, no drift over 3e4 steps
    CHECK(a[0] / b[0] > 3.0); // second order: halving dt divides the error by ~4
    CHECK(a[0] / b[0] < 5.0);
    // every sub-rotation keeps R(q) L exactly: rounding only, ~1e-15 per step (3e4, 6e4 steps)
    CHECK(a[1] < 1e-10);
    CHECK(b[1] < 1e-10);
    CHECK(a[2] < 1e-14);
}

TEST_CASE("e = 1, mu = 0: the energy of colliding polyhedra does not drift", "[sim][poly]") {
    // With e = 1 (no dashpot) and mu = 0 every feature and vertex spring is the gradient of
    // 1/2 K_n delta^2 (the force along the closest-point normal at the contact point; torques
    // by the envelope theorem), so the energy is conserved up to the integrator's bounded
    // O((omega dt)^2) excursion during contacts. A contact of N coincident springs oscillates
    // sqrt(N) faster than one spring (N = 15 here), so at the default dt = t_c/40 a collision
    // changes the energy by up to ~N (omega dt)^2 of its own: measured 1.8e-5 over this run
    // (0.5e-6 at t_c/80); the tolerance is 5e-5, and the excursion must be second order.
    const Gas gas = gas_of_grains(9, 4);
    const auto& t = gas.shapes;
    const auto& bodies = gas.bodies;
    const double m_min = gas.m_min;
    double excursion[2] = {0, 0};
    for (int run = 0; run < 2; ++run) {
        const double dtd = run == 0 ? 40.0 : 80.0;
        auto c = test::poly_params(2000, 1.0, 0.0, m_min, dtd);
        sim::World w = test::make_poly_world(t, bodies, c, 0.0);
        w.tube().active = true;
        w.tube().radius = 0.009;
        w.tube().rim_z = -1;
        w.prime();
        const double e0 = w.energy().total();
        double last_free = e0, max_dev = 0;
        int free_samples = 0, contacts_seen = 0;
        for (int k = 0; k < int(250 * dtd); ++k) {
            w.step();
            const auto e = w.energy();
            max_dev = std::max(max_dev, std::abs(e.total() - e0) / e0);
            if (e.elastic == 0.0) {
                last_free = e.total();
                ++free_samples;
            } else {
                ++contacts_seen;
            }
        }
        INFO("free samples " << free_samples << ", steps with contacts " << contacts_seen
                             << ", max excursion " << max_dev << ", drift " << (last_free - e0) / e0
                             << ", max springs " << w.stats().max_springs);
        REQUIRE(contacts_seen > 500);
        REQUIRE(free_samples > 100);
        CHECK(std::abs(last_free - e0) / e0 < 5e-5);
        CHECK(max_dev < 1e-3);
        excursion[run] = max_dev;
    }
    CHECK(excursion[1] < excursion[0] / 3); // second order: ~1/4
}

TEST_CASE("a gas of polyhedra collides the same whatever the feature skin", "[sim][poly]") {
    // 12 Voronoi grains flying at up to 0.5 m/s and 90 rad/s, gaps of ~d/2: every contact
    // starts from a feature pair that was not listed when its pair's list was made. The per-pair
    // rebuild rule (sim/poly_contacts.h) must re-enumerate each pair before any unlisted feature
    // pair can touch: a 0.3 mm skin (lists kept for hundreds of steps; with refresh fraction 1
    // kept until their allowance is used up) and a 0.02 mm one (every few steps) give the same
    // run, bitwise.
    const Gas gas = gas_of_grains(11, 7);
    const auto& t = gas.shapes;
    const auto& bodies = gas.bodies;
    const double m_min = gas.m_min;
    auto c = test::poly_params(2000, 0.5, 0.4, m_min);
    std::vector<sim::Particles> end;
    std::vector<std::uint64_t> rebuilds, touched;
    for (const auto& [fskin, refresh] : {std::pair{3e-4, 0.5}, {2e-5, 0.5}, {3e-4, 1.0}}) {
        sim::World w = test::make_poly_world(t, bodies, c, 0.0, 4e-4, fskin, refresh);
        w.tube().active = true;
        w.tube().radius = 0.009;
        w.tube().rim_z = -1;
        w.prime();
        std::uint64_t steps_touching = 0;
        for (int k = 0; k < 12000; ++k) {
            w.step();
            steps_touching += w.touching_pairs() > 0 ? 1 : 0;
        }
        end.push_back(w.particles());
        rebuilds.push_back(w.poly()->counters().rebuilds);
        touched.push_back(steps_touching);
    }
    INFO("rebuilds " << rebuilds[0] << ", " << rebuilds[1] << ", " << rebuilds[2]
                     << ", steps with contacts " << touched[0]);
    REQUIRE(touched[0] > 1000); // many collisions
    CHECK(rebuilds[2] > 5 * rebuilds[0]);
    for (std::size_t r = 1; r < 3; ++r) {
        CHECK(touched[0] == touched[r]);
        bool same = true; // by stable id: the storage order follows the list rebuilds
        for (std::size_t id = 0; id < end[0].size(); ++id) {
            const std::size_t i = end[0].index_of_id[id], j = end[r].index_of_id[id];
            same = same && end[0].x[i] == end[r].x[j] && end[0].v[i] == end[r].v[j] &&
                   end[0].q[i].coeffs() == end[r].q[j].coeffs() && end[0].w[i] == end[r].w[j];
        }
        CHECK(same);
    }
}

TEST_CASE("observables of polyhedra: exact fronts, surface gaps, pairs counted once",
          "[sim][poly]") {
    auto t = std::make_shared<sim::poly::ShapeTable>();
    const double a = 1e-3, Rs = 1e-4; // core half edge, rounding: cubes of edge 2.2 mm
    const sim::poly::PlacedShape cube =
        t->add(sim::poly::make_box(Vec3::Constant(a)), Rs, sim::poly::MassModel::exact);
    const Quat axes = cube.q; // body -> the box's frame: faces along the world axes
    const double side = 2 * (a + Rs);
    // 0 and 1 overlap face to face (4 x 4 springs on the shared face at least), 2 is 0.01 mm
    // from 1 (connected: gap < 0.02 d), 3 is 0.1 mm from 2 (not connected, although the bounding
    // spheres, radius sqrt(3) a + R_s = 1.83 mm, overlap by far)
    std::vector<PolyBody> b(4);
    const double x0 = 0.01;
    const double xs[4] = {x0, x0 + side - 2e-6, x0 + 2 * side - 2e-6 + 1e-5,
                          x0 + 3 * side - 2e-6 + 1e-5 + 1e-4};
    for (int k = 0; k < 4; ++k) {
        b[static_cast<std::size_t>(k)].shape = cube.id;
        b[static_cast<std::size_t>(k)].q = axes;
        b[static_cast<std::size_t>(k)].x = Vec3(xs[k], 0, a + Rs);
        b[static_cast<std::size_t>(k)].species = k % 2;
    }
    auto c = test::poly_params(2000, 0.5, 0.4, test::shape_mass(*t, cube.id));
    sim::World w = test::make_poly_world(t, b, c, 0.0, 2e-3, 1e-3);
    w.prime();
    sim::ObserverConfig oc;
    oc.R_i = 0.005;
    oc.cluster_gap = 4e-5; // 0.02 d for d = 2 mm
    oc.axis_radius = 1e-3;
    oc.n_species = 2;
    sim::Observer obs(oc);
    const sim::Observation o = obs.observe(w);
    CHECK(o.contacts == 1);              // only 0-1 touch, counted once
    CHECK(o.springs >= 4);               // ... with several feature springs
    CHECK(o.n_cluster == 3);             // 0, 1, 2: surface gaps, not bounding spheres
    CHECK(o.contact_fraction[1] == 1.0); // P_12: species 0 and 1
    // front along +x: the far face of cube 2, exact for the rounded shape
    CHECK(o.radii[0] == Approx(xs[2] + a + Rs).epsilon(1e-12));
    // along +y (90 degrees) no grain of the main mass is on the ray (they sit at x >= 8.9 mm)
    CHECK(o.radii[2] == 0.0);
    // the largest distance from the axis: the far corner edge of cube 2, max vertex radius + R_s
    CHECK(o.r_cluster == Approx(std::hypot(xs[2] + a, a) + Rs).epsilon(1e-12));
    // the 45 degree ray y = x misses the row of cubes (|y| <= 1.1 mm where x >= 8.9 mm)
    CHECK(o.radii[1] == 0.0);
}

TEST_CASE("a ray meets a rounded grain where the exact stadium test says", "[sim][poly]") {
    // compare grain_ray_reach with a brute-force march along the ray against the exact
    // distance of a point to the rounded grain (point in the projected shape <=> within R_s of
    // the core's projection: tested with the vertical line through the point)
    const auto t = test::voronoi_shapes();
    sim::Rng rng(8);
    for (int trial = 0; trial < 20; ++trial) {
        PolyBody b;
        b.shape = static_cast<std::uint32_t>(trial);
        b.q = Quat(Eigen::AngleAxisd(rng.uniform(0, 6.28),
                                     Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), 1).normalized()));
        b.x = Vec3(0.006 + rng.uniform(-1e-3, 1e-3), rng.uniform(-1.5e-4, 1.5e-4), 0.01);
        auto c = test::poly_params(2000, 0.5, 0.4, test::shape_mass(*t, b.shape));
        sim::World w = test::make_poly_world(t, {b}, c, 0.0);
        w.prime();
        const sim::PolyContacts& e = *w.poly();
        const double reach = e.grain_ray_reach(0, 1.0, 0.0);
        // brute force: the projected rounded grain contains (s, 0) iff the 2D distance from
        // (s, 0) to the convex hull of the projected vertices is below R_s; sample the far end
        const sim::poly::GrainView g = e.features().view(0);
        const double Rs = g.shape->sphero_radius;
        // 2D convex hull of the projected vertices (monotone chain), then the exact distance
        std::vector<std::array<double, 2>> pts;
        for (std::size_t v = 0; v < g.shape->nv; ++v) pts.push_back({g.v[v].x(), g.v[v].y()});
        std::sort(pts.begin(), pts.end());
        auto cross = [](const std::array<double, 2>& o, const std::array<double, 2>& p1,
                        const std::array<double, 2>& p2) {
            return (p1[0] - o[0]) * (p2[1] - o[1]) - (p1[1] - o[1]) * (p2[0] - o[0]);
        };
        std::vector<std::array<double, 2>> hull;
        for (int pass = 0; pass < 2; ++pass) {
            const std::size_t start = hull.size();
            for (std::size_t k = 0; k < pts.size(); ++k) {
                const auto& q = pass == 0 ? pts[k] : pts[pts.size() - 1 - k];
                while (hull.size() >= start + 2 &&
                       cross(hull[hull.size() - 2], hull.back(), q) <= 0)
                    hull.pop_back();
                hull.push_back(q);
            }
            hull.pop_back();
        }
        auto inside = [&](double sx) {
            bool in = true;
            double d2 = 1e300;
            for (std::size_t k = 0; k < hull.size(); ++k) {
                const auto& a0 = hull[k];
                const auto& a1 = hull[(k + 1) % hull.size()];
                if (cross(a0, a1, {sx, 0.0}) < 0) in = false; // CCW hull: outside this edge
                const double ex = a1[0] - a0[0], ey = a1[1] - a0[1];
                const double u = std::clamp(
                    ((sx - a0[0]) * ex + (0 - a0[1]) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
                const double dx = sx - a0[0] - u * ex, dy = -a0[1] - u * ey;
                d2 = std::min(d2, dx * dx + dy * dy);
            }
            return in || d2 <= Rs * Rs;
        };
        CHECK(inside(reach - 1e-9));
        CHECK_FALSE(inside(reach + 1e-9));
    }
}

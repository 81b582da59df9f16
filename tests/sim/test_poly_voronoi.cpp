// SPDX-License-Identifier: MIT
// The Voronoi column builder: reproducibility, solid fraction, geometry of the column, zero
// overlap at t = 0, species counts and the report.
#include <cmath>
#include <cstdio>
#include <cstring>

#include <catch2/catch.hpp>
#include <omp.h>

#include "sim/poly/contact.h"
#include "sim/poly/voronoi_column.h"

#include "tests/sim/test_poly_util.h"

using namespace pilelab::sim;
using namespace pilelab::sim::poly;
using test::PosedGrain;

namespace {

VoronoiColumnSettings small_column() {
    VoronoiColumnSettings s;
    s.cell_size_m = 0.002;
    s.radius_m = 0.01;  // 5 cells
    s.height_m = 0.012; // 6 cells
    s.seed = 123;
    return s;
}

bool same_bits(const PolyGrains& a, const PolyGrains& b) {
    if (a.size() != b.size() || a.shapes.vert.size() != b.shapes.vert.size()) return false;
    auto eq = [](const auto& u, const auto& v) {
        return u.size() == v.size() &&
               (u.empty() || std::memcmp(u.data(), v.data(), sizeof(u[0]) * u.size()) == 0);
    };
    return eq(a.x, b.x) && eq(a.q, b.q) && eq(a.species, b.species) && eq(a.mass, b.mass) &&
           eq(a.inertia, b.inertia) && eq(a.shapes.vert, b.shapes.vert) &&
           eq(a.shapes.loop, b.shapes.loop) && eq(a.cell, b.cell);
}

/// Largest overlap between any two grains (all pairs within bounding spheres) and the number of
/// touching grain pairs (feature pairs with delta > -1e-9 d).
void overlaps(const PolyGrains& g, double d, double& max_delta, int& touching) {
    max_delta = -1;
    touching = 0;
    std::vector<FeaturePair> buf(4096);
    for (std::size_t i = 0; i < g.size(); ++i)
        for (std::size_t j = i + 1; j < g.size(); ++j) {
            if ((g.x[i] - g.x[j]).norm() > g.bound_radius[i] + g.bound_radius[j]) continue;
            const PosedGrain A(g.shapes, g.shape[i], g.x[i], g.q[i]);
            const PosedGrain B(g.shapes, g.shape[j], g.x[j], g.q[j]);
            const std::size_t n =
                find_feature_pairs(A.view, B.view, 1e-9 * d, buf.data(), buf.size());
            REQUIRE(n <= buf.size());
            for (std::size_t k = 0; k < n; ++k) max_delta = std::max(max_delta, buf[k].delta);
            if (n > 0) ++touching;
        }
}

} // namespace

TEST_CASE("Voronoi column: reproducible for a seed, independent of the thread count",
          "[sim][poly]") {
    const VoronoiColumnSettings s = small_column();
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    const PolyGrains a = build_voronoi_column(s);
    omp_set_num_threads(std::max(2, threads));
    const PolyGrains b = build_voronoi_column(s);
    omp_set_num_threads(threads);
    CHECK(a.size() > 100);
    CHECK(same_bits(a, b));
    VoronoiColumnSettings s2 = s;
    s2.seed = 124;
    CHECK_FALSE(same_bits(a, build_voronoi_column(s2)));
}

TEST_CASE("Voronoi column: geometry, zero overlap at t = 0, species and report", "[sim][poly]") {
    VoronoiColumnSettings s = small_column();
    s.species_fraction = {0.7, 0.3};
    s.species_density = {2678, 2664};
    s.base_z_m = 0.001;
    VoronoiColumnReport r;
    const PolyGrains g = build_voronoi_column(s, &r);
    const double d = s.cell_size_m, Ri = s.radius_m;
    std::printf("small column: seeds %zu computed %zu carved %zu eroded %zu (chebyshev %zu, "
                "repaired %zu) thin %zu degenerate %zu removed %zu grains %zu phi %.4f "
                "(carved %.4f) V_sp/V_cell %.4f F/V/E %.2f/%.2f/%.2f\n",
                r.seeds, r.cells_computed, r.carved, r.eroded, r.chebyshev, r.repaired,
                r.dropped_thin, r.dropped_degenerate, r.removed, r.grains, r.solid_fraction,
                r.phi_carved, r.volume_ratio, r.mean_faces, r.mean_vertices, r.mean_edges);
    REQUIRE(g.size() == r.grains);
    CHECK(r.carved == r.eroded + r.dropped_thin + r.dropped_degenerate);
    CHECK(r.eroded == r.grains + r.removed + r.carved_out_inside);
    CHECK(r.volume_ratio > 0.99);
    CHECK(r.volume_ratio < 1.0);
    CHECK(r.mean_faces == Approx(14.7).epsilon(0.15));
    CHECK(r.mean_vertices == Approx(25.4).epsilon(0.15));
    CHECK(r.mean_edges == Approx(38.1).epsilon(0.15));
    // species: exact counts by number
    REQUIRE(r.species_count.size() == 2);
    CHECK(r.species_count[0] + r.species_count[1] == g.size());
    CHECK(std::abs(static_cast<double>(r.species_count[0]) - 0.7 * g.size()) <= 0.5);
    std::size_t n1 = 0;
    for (std::size_t k = 0; k < g.size(); ++k) n1 += g.species[k] == 1;
    CHECK(n1 == r.species_count[1]);
    // each grain: valid body-frame core, COM at the origin, mass from its species' density
    double lowest = 1e9, vsum = 0;
    for (std::size_t k = 0; k < g.size(); ++k) {
        const ConvexPolyhedron core = g.shapes.polyhedron(g.shape[k]);
        const PolyhedronCheck chk = check_polyhedron(core, 1e-9 * d);
        CHECK(chk.ok);
        const MassProperties m = sphero_mass(core, g.shapes[g.shape[k]].sphero_radius);
        CHECK(m.centroid.norm() < 1e-12 * d);
        CHECK(m.volume == Approx(g.volume[k]).epsilon(1e-12));
        CHECK(g.mass[k] == Approx(s.species_density[g.species[k]] * g.volume[k]).epsilon(1e-14));
        // centroid carving: the centre is inside the column and the grain within R_i + d
        CHECK(std::hypot(g.x[k].x(), g.x[k].y()) < Ri + 1e-3 * d);
        const PosedGrain P(g.shapes, g.shape[k], g.x[k], g.q[k]);
        for (std::size_t i = 0; i < P.view.shape->nv; ++i) {
            const Vec3& v = P.view.v[i];
            CHECK(std::hypot(v.x(), v.y()) + s.sphero_radius_over_d * d < Ri + d);
            lowest = std::min(lowest, v.z() - s.sphero_radius_over_d * d);
        }
        vsum += g.volume[k];
    }
    CHECK(r.max_radial_extent < Ri + d);
    // the lowest grain rests on the base plane
    CHECK(lowest == Approx(s.base_z_m).margin(1e-12));
    CHECK(vsum / (pi * Ri * Ri * s.height_m) == Approx(r.solid_fraction).epsilon(1e-12));
    // neighbouring dilated grains touch at zero overlap
    double max_delta;
    int touching;
    overlaps(g, d, max_delta, touching);
    std::printf("small column: %d touching grain pairs, largest overlap %.3e d\n", touching,
                max_delta / d);
    CHECK(max_delta < 1e-9 * d);
    CHECK(touching > static_cast<int>(g.size()));
}

TEST_CASE("Voronoi column: solid fraction 0.8 and 0.55, removal rules, carve rules",
          "[sim][poly]") {
    VoronoiColumnSettings s = small_column();
    for (double phi : {0.8, 0.55}) {
        s.solid_fraction = phi;
        s.removal = RemovalRule::target_volume;
        VoronoiColumnReport r;
        const PolyGrains g = build_voronoi_column(s, &r);
        double vmax = 0;
        for (double v : g.volume) vmax = std::max(vmax, v);
        const double tol = 0.5 * vmax / r.column_volume; // the closest stopping point
        std::printf("target %.2f: phi %.4f (tol %.4f), %zu grains, %zu removed\n", phi,
                    r.solid_fraction, tol, r.grains, r.removed);
        CHECK(std::abs(r.solid_fraction - phi) <= tol);
        // MechSys Bernoulli keep with f = phi: binomial count, phi ~ f * phi_carved
        s.removal = RemovalRule::bernoulli;
        VoronoiColumnReport rb;
        build_voronoi_column(s, &rb);
        const double n = static_cast<double>(rb.eroded);
        const double sigma = std::sqrt(n * phi * (1 - phi)) / n * rb.phi_carved;
        std::printf("bernoulli %.2f: phi %.4f, expected %.4f +- %.4f\n", phi, rb.solid_fraction,
                    phi * rb.phi_carved, sigma);
        CHECK(std::abs(rb.solid_fraction - phi * rb.phi_carved) < 5 * sigma + 0.01);
    }
    // carve = inside: no grain pokes through r = R_i
    s.solid_fraction = 1.0;
    s.removal = RemovalRule::target_volume;
    s.carve = CarveRule::inside;
    VoronoiColumnReport r;
    build_voronoi_column(s, &r);
    CHECK(r.carved_out_inside > 0);
    CHECK(r.max_radial_extent <= s.radius_m * (1 + 1e-12));
}

TEST_CASE("Voronoi column: settings are validated with the key to change", "[sim][poly]") {
    VoronoiColumnSettings s = small_column();
    s.solid_fraction = 1.5;
    CHECK_THROWS_WITH(build_voronoi_column(s), Catch::Contains("column.solid_fraction"));
    s = small_column();
    s.sphero_radius_over_d = 0.3;
    CHECK_THROWS_WITH(build_voronoi_column(s), Catch::Contains("grains.sphero_radius_over_d"));
    s = small_column();
    s.species_density = {1, 2};
    CHECK_THROWS_WITH(s.validate(), Catch::Contains("species"));
    s = small_column();
    s.erosion.merge_tol = 0;
    CHECK_THROWS_WITH(s.validate(), Catch::Contains("erosion.merge_tol"));
    // mapping from the run settings
    Settings run;
    run.grains.diameter_m = 0.002;
    run.grains.species = {{"glass", 0.5, 2678, 0.2, 0.4}, {"sand", 0.5, 2664, 0.8, 0.4}};
    run.column.solid_fraction = 0.55;
    const VoronoiColumnSettings v = voronoi_column_settings(run);
    CHECK(v.cell_size_m == 0.002);
    CHECK(v.solid_fraction == 0.55);
    CHECK(v.species_density.size() == 2);
    CHECK_NOTHROW(v.validate());
}

TEST_CASE("Voronoi column of the paper: R_i = 2.5 cm, H_i = 5 cm, 5 cells per cm", "[sim][poly]") {
    VoronoiColumnSettings s; // defaults: d = 2 mm, R_s/d = 0.05, R_i = 2.5 cm, H_i = 5 cm
    s.seed = 2024;
    VoronoiColumnReport r;
    const PolyGrains g = build_voronoi_column(s, &r);
    std::printf("paper column: seeds %zu computed %zu carved %zu eroded %zu (chebyshev %zu, "
                "repaired %zu: %zu vertices merged, %zu faces dropped) thin %zu degenerate %zu "
                "removed %zu grains %zu\n  phi %.4f (carved %.4f) V_sp/V_cell %.4f F/V/E "
                "%.2f/%.2f/%.2f max r %.2f mm top %.2f mm; voro++ %.2f s erosion %.2f s total "
                "%.2f s; shortest edge %.2e d, %zu edges < 1e-3 d\n",
                r.seeds, r.cells_computed, r.carved, r.eroded, r.chebyshev, r.repaired,
                r.vertices_merged, r.faces_dropped, r.dropped_thin, r.dropped_degenerate, r.removed,
                r.grains, r.solid_fraction, r.phi_carved, r.volume_ratio, r.mean_faces,
                r.mean_vertices, r.mean_edges, 1e3 * r.max_radial_extent, 1e3 * r.top_z,
                r.seconds_voronoi, r.seconds_erosion, r.seconds_total, r.min_edge_over_d,
                r.short_edges);
    CHECK(r.grains == g.size());
    CHECK(r.dropped_thin + r.dropped_degenerate == 0);
    CHECK(std::abs(r.solid_fraction - 0.8) < 1e-3);
    CHECK(r.max_radial_extent < s.radius_m + s.cell_size_m);
}

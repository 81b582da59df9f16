// SPDX-License-Identifier: MIT
// Micro-benchmarks of the polyhedral geometry layer (hidden: run with
//   build/bin/test_sim "[.poly-bench]" -s
// ). Not part of ctest; numbers go to sim/poly/README.md.
#include <chrono>
#include <cstdio>
#include <vector>

#include <catch2/catch.hpp>
#include <omp.h>

#include "sim/poly/contact.h"
#include "sim/poly/voronoi_column.h"

#include "tests/sim/test_poly_util.h"

using namespace pilelab::sim;
using namespace pilelab::sim::poly;

namespace {

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

} // namespace

TEST_CASE("benchmark: Voronoi column build and narrow phase", "[.poly-bench]") {
    VoronoiColumnSettings s; // the paper column: R_i 2.5 cm, H_i 5 cm, d 2 mm, ~9.8k grains
    s.seed = 99;
    const int threads = omp_get_max_threads();
    VoronoiColumnReport r;
    PolyGrains g;
    for (int nt : {1, threads}) {
        omp_set_num_threads(nt);
        const double t0 = now();
        g = build_voronoi_column(s, &r);
        std::printf("build: %zu grains with %d thread(s): %.3f s (voro++ %.3f s, erosion %.3f "
                    "s)\n",
                    r.grains, nt, now() - t0, r.seconds_voronoi, r.seconds_erosion);
    }
    omp_set_num_threads(threads);

    // compress the packing by 0.2 % about its centre so neighbours overlap by ~0.04 R_s
    const double d = s.cell_size_m;
    std::vector<Vec3> x = g.x;
    const Vec3 c(0, 0, 0.5 * s.height_m);
    for (Vec3& p : x) p = c + 0.998 * (p - c);
    std::vector<std::int32_t> shape(g.shape.begin(), g.shape.end());
    WorldFeatures wf;
    wf.assign(g.shapes, shape);
    const double t_pose = now();
    for (int k = 0; k < 20; ++k) wf.update(x, g.q);
    std::printf("pose update: %.1f ns per grain (%d threads)\n",
                (now() - t_pose) / 20 / static_cast<double>(g.size()) * 1e9, threads);

    const double skin = 0.05 * d;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> cand;
    for (std::size_t i = 0; i < g.size(); ++i)
        for (std::size_t j = i + 1; j < g.size(); ++j)
            if ((x[i] - x[j]).norm() < g.bound_radius[i] + g.bound_radius[j] + skin)
                cand.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
    std::vector<FeaturePair> buf(4096);
    // per-thread-free serial timing of the enumerator
    for (double margin : {0.0, skin}) {
        NarrowStats st;
        std::size_t found = 0;
        const int reps = 5;
        const double t0 = now();
        for (int rep = 0; rep < reps; ++rep)
            for (const auto& [i, j] : cand)
                found +=
                    find_feature_pairs(wf.view(i), wf.view(j), margin, buf.data(), buf.size(), &st);
        const double dt = now() - t0;
        const double np = static_cast<double>(cand.size()) * reps;
        std::printf("find_feature_pairs margin %.2f d: %zu candidate grain pairs, %.0f ns per "
                    "grain pair (%.2e pairs/s), %.1f exact tests per pair (%.2e tests/s), %.2f "
                    "feature pairs per grain pair, %.0f %% culled by spheres+slab\n",
                    margin / d, cand.size(), dt / np * 1e9, np / dt,
                    static_cast<double>(st.vf_tests + st.ee_tests) / np,
                    static_cast<double>(st.vf_tests + st.ee_tests) / dt,
                    static_cast<double>(found) / np,
                    100.0 * static_cast<double>(st.sphere_culled + st.slab_culled) / np);
        const double nc = np - static_cast<double>(st.sphere_culled + st.slab_culled);
        std::printf("  per unculled pair: %.1f candidate features, %.1f vf plane checks, %.1f ee "
                    "sphere checks, %.1f vf + %.1f ee exact tests\n",
                    static_cast<double>(st.candidates) / nc, static_cast<double>(st.vf_plane) / nc,
                    static_cast<double>(st.ee_sphere) / nc, static_cast<double>(st.vf_tests) / nc,
                    static_cast<double>(st.ee_tests) / nc);
    }
    // per-step path: evaluate listed feature pairs (built with the skin)
    struct Listed {
        std::uint32_t i, j;
        PairType t;
        std::uint16_t fa, fb;
    };
    std::vector<Listed> listed;
    for (const auto& [i, j] : cand) {
        const std::size_t n =
            find_feature_pairs(wf.view(i), wf.view(j), skin, buf.data(), buf.size());
        for (std::size_t k = 0; k < n; ++k)
            listed.push_back({i, j, buf[k].type, buf[k].fa, buf[k].fb});
    }
    {
        FeaturePair fp;
        std::size_t touching = 0;
        const int reps = 20;
        const double t0 = now();
        for (int rep = 0; rep < reps; ++rep)
            for (const Listed& l : listed)
                touching += eval_feature_pair(wf.view(l.i), wf.view(l.j), l.t, l.fa, l.fb, fp);
        const double dt = now() - t0;
        const double n = static_cast<double>(listed.size()) * reps;
        std::printf("eval_feature_pair: %zu listed pairs, %.1f ns each (%.2e /s), %.0f %% "
                    "touching\n",
                    listed.size(), dt / n * 1e9, n / dt, 100.0 * static_cast<double>(touching) / n);
    }
    // brute force (no culling) for comparison, on a subset
    {
        const std::size_t m = std::min<std::size_t>(cand.size(), 2000);
        const double t0 = now();
        std::size_t found = 0;
        for (std::size_t k = 0; k < m; ++k)
            found += test::brute_force_pairs(wf.view(cand[k].first), wf.view(cand[k].second), 0.0)
                         .size();
        const double dt = now() - t0;
        std::printf("brute force: %.0f ns per grain pair (%.2f feature pairs per pair)\n",
                    dt / static_cast<double>(m) * 1e9,
                    static_cast<double>(found) / static_cast<double>(m));
    }
}

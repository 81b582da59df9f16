// SPDX-License-Identifier: MIT
// Micro-benchmarks of the polyhedral geometry layer (hidden: run with
//   build/bin/test_sim "[.poly-bench]"
// ). Not part of ctest; numbers go to sim/poly/README.md. Timings are single-threaded for the
// narrow phase.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <vector>

#include <catch2/catch.hpp>
#include <omp.h>

#include "sim/poly/contact.h"
#include "sim/poly/voronoi_column.h"
#include "sim/random.h"

#include "tests/sim/test_poly_util.h"

using namespace pilelab::sim;
using namespace pilelab::sim::poly;

namespace {

/// CPU time of the calling thread (s): on a shared machine this is far steadier than the wall
/// clock for single-threaded timings.
double now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
double wall() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

using PairList = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

/// Times find_feature_pairs over `cand` and prints throughput and multiplicity statistics.
void bench_find(const char* label, const WorldFeatures& wf, const PairList& cand, double margin,
                double d) {
    std::vector<FeaturePair> buf(4096);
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
    const double nc = np - static_cast<double>(st.sphere_culled + st.slab_culled);
    std::printf("%s, margin %.2f d: %zu grain pairs, %.0f ns per grain pair (%.2e pairs/s), "
                "%.1f exact tests per pair (%.2e tests/s), %.0f %% culled early\n",
                label, margin / d, cand.size(), dt / np * 1e9, np / dt,
                static_cast<double>(st.vf_tests + st.ee_tests) / np,
                static_cast<double>(st.vf_tests + st.ee_tests) / dt,
                100.0 * static_cast<double>(st.sphere_culled + st.slab_culled) / np);
    std::printf("  per unculled pair: %.1f candidate features, %.1f vf box hits, %.1f ee "
                "box hits, %.1f vf + %.1f ee exact tests\n",
                static_cast<double>(st.candidates) / nc, static_cast<double>(st.vf_box) / nc,
                static_cast<double>(st.ee_box) / nc, static_cast<double>(st.vf_tests) / nc,
                static_cast<double>(st.ee_tests) / nc);
    // multiplicity of the touching pairs
    std::size_t touching = 0, vf = 0, fv = 0, ee = 0;
    std::vector<std::size_t> hist(8, 0);
    for (const auto& [i, j] : cand) {
        const std::size_t n =
            find_feature_pairs(wf.view(i), wf.view(j), margin, buf.data(), buf.size());
        if (n == 0) continue;
        ++touching;
        for (std::size_t k = 0; k < n; ++k) {
            vf += buf[k].type == PairType::vertex_face;
            fv += buf[k].type == PairType::face_vertex;
            ee += buf[k].type == PairType::edge_edge;
        }
        const std::size_t bin = n <= 1    ? 0
                                : n <= 2  ? 1
                                : n <= 5  ? 2
                                : n <= 10 ? 3
                                : n <= 20 ? 4
                                : n <= 40 ? 5
                                : n <= 80 ? 6
                                          : 7;
        ++hist[bin];
    }
    const double nt = static_cast<double>(std::max<std::size_t>(touching, 1));
    std::printf("  %zu touching grain pairs, springs per touching pair %.1f (vf %.1f fv %.1f ee "
                "%.1f); histogram 1|2|3-5|6-10|11-20|21-40|41-80|>80: ",
                touching, static_cast<double>(vf + fv + ee) / nt, vf / nt, fv / nt, ee / nt);
    for (std::size_t h : hist) std::printf("%zu ", h);
    std::printf("\n");
}

/// Times eval_feature_pair over the pairs listed with `skin` (the per-step path).
void bench_eval(const WorldFeatures& wf, const PairList& cand, double skin) {
    struct Listed {
        std::uint32_t i, j;
        PairType t;
        std::uint16_t fa, fb;
    };
    std::vector<FeaturePair> buf(4096);
    std::vector<Listed> listed;
    for (const auto& [i, j] : cand) {
        const std::size_t n =
            find_feature_pairs(wf.view(i), wf.view(j), skin, buf.data(), buf.size());
        for (std::size_t k = 0; k < n; ++k)
            listed.push_back({i, j, buf[k].type, buf[k].fa, buf[k].fb});
    }
    FeaturePair fp;
    std::size_t touching = 0;
    const int reps = 20;
    const double t0 = now();
    for (int rep = 0; rep < reps; ++rep)
        for (const Listed& l : listed)
            touching += eval_feature_pair(wf.view(l.i), wf.view(l.j), l.t, l.fa, l.fb, fp);
    const double dt = now() - t0;
    const double n = static_cast<double>(listed.size()) * reps;
    std::printf(
        "  eval_feature_pair on the %zu pairs listed with the skin: %.1f ns each (%.2e /s), "
        "%.0f %% touching\n",
        listed.size(), dt / n * 1e9, n / dt, 100.0 * static_cast<double>(touching) / n);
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
        const double t0 = wall();
        g = build_voronoi_column(s, &r);
        std::printf("build: %zu grains with %d thread(s): %.3f s wall (voro++ %.3f s, erosion "
                    "%.3f s)\n",
                    r.grains, nt, wall() - t0, r.seconds_voronoi, r.seconds_erosion);
    }
    omp_set_num_threads(1);
    const double d = s.cell_size_m, Rs = s.sphero_radius_over_d * d, skin = 0.05 * d;
    std::vector<std::int32_t> shape(g.shape.begin(), g.shape.end());

    // A: the packing at t = 0 (face-to-face neighbours), compressed by 0.1 % about its centre
    for (double squeeze : {0.0, 0.001}) {
        std::vector<Vec3> x = g.x;
        const Vec3 c(0, 0, 0.5 * s.height_m);
        for (Vec3& p : x) p = c + (1 - squeeze) * (p - c);
        WorldFeatures wf;
        wf.assign(g.shapes, shape);
        const double t_pose = now();
        for (int k = 0; k < 20; ++k) wf.update(x, g.q);
        if (squeeze == 0)
            std::printf("pose update: %.1f ns per grain (1 thread)\n",
                        (now() - t_pose) / 20 / static_cast<double>(g.size()) * 1e9);
        PairList cand;
        for (std::size_t i = 0; i < g.size(); ++i)
            for (std::size_t j = i + 1; j < g.size(); ++j)
                if ((x[i] - x[j]).norm() < g.bound_radius[i] + g.bound_radius[j] + skin)
                    cand.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
        char label[96];
        std::snprintf(label, sizeof label, "packing squeezed by %.1f %%", 100 * squeeze);
        bench_find(label, wf, cand, squeeze == 0 ? 1e-9 * d : 0.0, d);
        if (squeeze > 0) {
            bench_find(label, wf, cand, skin, d);
            bench_eval(wf, cand, skin);
        }
    }

    // B: random collisions: random grains at random orientations, moved together along a random
    //    direction until the largest overlap is 0.05 R_s (bisection on the separation)
    {
        Rng rng(77);
        const std::size_t npairs = 3000;
        std::vector<std::int32_t> sh(2 * npairs);
        std::vector<Vec3> x(2 * npairs, Vec3::Zero());
        std::vector<Quat> q(2 * npairs);
        for (std::size_t k = 0; k < 2 * npairs; ++k) {
            sh[k] = shape[rng.below(shape.size())];
            q[k] =
                test::axis_angle(rng.uniform(0, 2 * pi),
                                 Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
        }
        std::vector<FeaturePair> buf(4096);
        for (std::size_t k = 0; k < npairs; ++k) {
            const Vec3 dir =
                Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)).normalized();
            const test::PosedGrain B(g.shapes, static_cast<std::uint32_t>(sh[2 * k + 1]),
                                     Vec3::Zero(), q[2 * k + 1]);
            double lo = 0, hi = g.shapes[static_cast<std::size_t>(sh[2 * k])].bound_radius +
                                g.shapes[static_cast<std::size_t>(sh[2 * k + 1])].bound_radius;
            for (int it = 0; it < 40; ++it) { // touching at overlap >= 0.05 R_s <=> sep < sep*
                const double mid = 0.5 * (lo + hi);
                const test::PosedGrain A(g.shapes, static_cast<std::uint32_t>(sh[2 * k]), mid * dir,
                                         q[2 * k]);
                (find_feature_pairs(A.view, B.view, -0.05 * Rs, buf.data(), buf.size()) > 0 ? lo
                                                                                            : hi) =
                    mid;
            }
            x[2 * k] = lo * dir;
        }
        WorldFeatures wf;
        wf.assign(g.shapes, sh);
        wf.update(x, q);
        PairList cand;
        for (std::size_t k = 0; k < npairs; ++k)
            cand.emplace_back(static_cast<std::uint32_t>(2 * k),
                              static_cast<std::uint32_t>(2 * k + 1));
        bench_find("random collisions at overlap 0.05 R_s", wf, cand, 0.0, d);
        bench_find("random collisions at overlap 0.05 R_s", wf, cand, skin, d);
        bench_eval(wf, cand, skin);
        {
            // hot cache: each pair repeated
            const double t1 = now();
            std::size_t n = 0;
            for (std::size_t k = 0; k < 300; ++k)
                for (int rep = 0; rep < 200; ++rep)
                    n += find_feature_pairs(wf.view(cand[k].first), wf.view(cand[k].second), 0.0,
                                            buf.data(), buf.size());
            std::printf("  hot cache: %.0f ns per grain pair (%zu)\n", (now() - t1) / 60000 * 1e9,
                        n);
        }
        const double t0 = now();
        std::size_t found = 0;
        for (std::size_t k = 0; k < 500; ++k)
            found += test::brute_force_pairs(wf.view(cand[k].first), wf.view(cand[k].second), 0.0)
                         .size();
        std::printf("  brute force (no culling): %.0f ns per grain pair\n",
                    (now() - t0) / 500 * 1e9);
    }
    omp_set_num_threads(threads);
}

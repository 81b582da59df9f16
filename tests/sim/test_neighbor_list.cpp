// SPDX-License-Identifier: MIT
// The pair list's two searches (a dense cell grid with a half-shell stencil, and the hashed
// cells it falls back to when the grains' box is too large) build the same list, pair for pair
// and in the same order, on random packings with pairs placed at the cutoff to the last bit.
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "sim/neighbor_list.h"
#include "sim/parallel.h"
#include "sim/random.h"

using namespace pilelab;
using pilelab::sim::Vec3;

namespace {

/// n grains in a box (polydisperse, scrambled ids, the last n_fixed fixed, like a base: the
/// fixed ones in a thin layer at the bottom), plus pairs whose distance is the cutoff
/// r_a + r_b + skin within a few ulps, so that a change in how the distance test rounds
/// changes the list.
sim::Particles packing(std::uint64_t seed, int n, int n_fixed, double skin) {
    sim::Rng rng(seed);
    sim::Particles p;
    p.resize(static_cast<std::size_t>(n));
    const int n_mobile = n - n_fixed;
    for (int k = 0; k < n; ++k) {
        const bool fixed = k >= n_mobile;
        p.x[k] = Vec3(rng.uniform(-0.012, 0.012), rng.uniform(-0.01, 0.01),
                      fixed ? rng.uniform(-0.001, 0.001) : rng.uniform(0, 0.02));
        p.r[k] = rng.uniform(0.8e-3, 1.2e-3);
    }
    // every 5th mobile grain gets a partner (the next grain) at the cutoff distance
    for (int k = 0; k + 1 < n_mobile; k += 5) {
        Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
        d.normalize();
        const double cut = p.r[k] + p.r[k + 1] + skin;
        const double f = 1.0 + 1e-16 * static_cast<double>(static_cast<int>(rng.below(9)) - 4);
        p.x[k + 1] = p.x[k] + f * cut * d;
    }
    // and some mobile grains at the cutoff of a fixed one
    for (int k = 3; n_fixed > 0 && k < n_mobile; k += 23) {
        const int j = n_mobile + static_cast<int>(rng.below(static_cast<std::uint64_t>(n_fixed)));
        Vec3 d(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.2, 1));
        d.normalize();
        p.x[k] = p.x[j] + (p.r[k] + p.r[j] + skin) * d;
    }
    std::vector<std::uint32_t> ids(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) ids[k] = static_cast<std::uint32_t>(k);
    rng.shuffle(ids);
    for (int k = 0; k < n; ++k) p.id[k] = ids[k];
    p.n_mobile = static_cast<std::size_t>(n_mobile);
    p.rebuild_index_of_id();
    return p;
}

struct List {
    std::vector<std::uint32_t> first, second, row_begin, rev_begin, rev_pair;
};

List build(sim::Particles p, double skin, bool dense, bool sort, bool* used_dense) {
    sim::NeighborList nl;
    nl.configure(skin, 0.1 * skin);
    nl.set_dense_grid(dense);
    nl.rebuild(p, sort);
    *used_dense = nl.last_build_dense();
    return {nl.first, nl.second, nl.row_begin, nl.rev_begin, nl.rev_pair};
}

} // namespace

TEST_CASE("the dense-grid search lists the pairs of the hashed search, in its order",
          "[sim][neighbors]") {
    const double skin = 4e-4;
    const std::size_t min_items = sim::parallel_min_items();
    for (int threads = 0; threads < 2; ++threads) {
        sim::parallel_min_items() = threads == 0 ? min_items : 0; // 0: every loop threaded
        for (std::uint64_t seed = 1; seed <= 4; ++seed) {
            const sim::Particles p = packing(seed, 3000, seed == 4 ? 0 : 600, skin);
            for (int sort = 0; sort < 2; ++sort) {
                bool d_dense = false, d_hash = true;
                const List a = build(p, skin, true, sort == 1, &d_dense);
                const List b = build(p, skin, false, sort == 1, &d_hash);
                CHECK(d_dense);
                CHECK_FALSE(d_hash);
                REQUIRE(a.first.size() > 3000);
                CHECK(a.first == b.first);
                CHECK(a.second == b.second);
                CHECK(a.row_begin == b.row_begin);
                CHECK(a.rev_begin == b.rev_begin);
                CHECK(a.rev_pair == b.rev_pair);
            }
        }
    }
    sim::parallel_min_items() = min_items;
}

TEST_CASE("a grain thrown far away makes the list fall back to the hashed cells",
          "[sim][neighbors]") {
    const double skin = 4e-4;
    sim::Particles p = packing(9, 1000, 100, skin);
    p.x[7] = Vec3(30.0, -20.0, 5.0); // 10^4 cells away: a dense grid would need ~10^12 cells
    p.x[8] = p.x[7] + Vec3(p.r[7] + p.r[8] + 0.5 * skin, 0, 0); // and its partner
    bool used = true;
    const List a = build(p, skin, true, false, &used);
    CHECK_FALSE(used);
    bool used_hash = true;
    const List b = build(p, skin, false, false, &used_hash);
    CHECK(a.first == b.first);
    CHECK(a.second == b.second);
    // the far pair is listed
    bool far_pair = false;
    for (std::size_t k = 0; k < a.first.size(); ++k)
        far_pair = far_pair || (a.first[k] == 7 && a.second[k] == 8) ||
                   (a.first[k] == 8 && a.second[k] == 7);
    CHECK(far_pair);
}

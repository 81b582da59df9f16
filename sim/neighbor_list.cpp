// SPDX-License-Identifier: MIT
#include "sim/neighbor_list.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <omp.h>

#include "sim/parallel.h"

namespace pilelab::sim {
namespace {

constexpr std::int64_t key_offset = std::int64_t{1} << 20;
constexpr std::uint64_t key_mask = (std::uint64_t{1} << 21) - 1;

inline std::uint64_t pack(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
    return (static_cast<std::uint64_t>(ix + key_offset) & key_mask) |
           ((static_cast<std::uint64_t>(iy + key_offset) & key_mask) << 21) |
           ((static_cast<std::uint64_t>(iz + key_offset) & key_mask) << 42);
}

inline std::uint64_t mix(std::uint64_t k) { // splitmix64 finaliser
    k ^= k >> 30;
    k *= 0xbf58476d1ce4e5b9ULL;
    k ^= k >> 27;
    k *= 0x94d049bb133111ebULL;
    k ^= k >> 31;
    return k;
}

/// Contiguous block of [0, n) handled by thread t of nt (same split for any caller).
inline std::pair<std::size_t, std::size_t> block(std::size_t n, int t, int nt) {
    return {n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt),
            n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt)};
}

// Orders a short row of partner indices by stable id (insertion sort).
inline void sort_by_id(const Particles& p, std::uint32_t* b, std::uint32_t* e) {
    if (e - b < 2) return;
    for (std::uint32_t* u = b + 1; u < e; ++u) {
        const std::uint32_t v = *u;
        std::uint32_t* w = u;
        while (w > b && p.id[*(w - 1)] > p.id[v]) {
            *w = *(w - 1);
            --w;
        }
        *w = v;
    }
}

} // namespace

void NeighborList::configure(double skin, double keep_gap) {
    skin_ = skin;
    keep_gap_ = keep_gap;
}

bool NeighborList::needs_rebuild(const Particles& p) const {
    if (x_ref_.size() != p.n_mobile || builds_ == 0) return true;
    const double lim = 0.5 * (skin_ - keep_gap_);
    const double lim2 = lim * lim;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p.n_mobile);
    int moved = 0;
#pragma omp parallel for schedule(static) reduction(| : moved) num_threads(threads_for(p.n_mobile))
    for (std::ptrdiff_t i = 0; i < n; ++i)
        moved |= static_cast<int>((p.x[i] - x_ref_[i]).squaredNorm() > lim2);
    return moved != 0;
}

void NeighborList::rebuild(Particles& p, bool sort) {
    extract_history(p);
    double rmax = 0;
    for (double r : p.r) rmax = std::max(rmax, r);
    cell_ = 2.0 * rmax + skin_;
    bin(p);
    if (sort) {
        sort_along_cells(p);
        bin(p);
    }
    build_pairs(p);
    build_reverse(p);
    apply_history(p);
    x_ref_.assign(p.x.begin(), p.x.begin() + static_cast<std::ptrdiff_t>(p.n_mobile));
    ++builds_;
}

void NeighborList::extract_history(const Particles& p) {
    // the records of the touching pairs in canonical order (id_a, id_b): counted by id_a,
    // then scattered; a row holds all the pairs of its id_a in increasing id_b, so this is
    // the order a sort would give
    const std::size_t np = first.size();
    const std::uint8_t* active = contacts.active.data();
    hist_begin_.assign(p.size() + 1, 0);
    for (std::size_t k = 0; k < np; ++k)
        if (active[k]) ++hist_begin_[p.id[first[k]] + 1];
    std::partial_sum(hist_begin_.begin(), hist_begin_.end(), hist_begin_.begin());
    const std::size_t nh = hist_begin_.back();
    hist_.keys.resize(nh);
    hist_.values.resize(nh * history_width);
    fixed_begin_.assign(hist_begin_.begin(), hist_begin_.end() - 1);
    for (std::size_t k = 0; k < np; ++k)
        if (active[k]) {
            const std::uint32_t ida = p.id[first[k]];
            const std::uint32_t r = fixed_begin_[ida]++;
            hist_.keys[r] = {ida, p.id[second[k]], 0};
            contacts.get(k, hist_.values.data() + std::size_t{r} * history_width);
        }
}

void NeighborList::bin(const Particles& p) {
    const std::size_t n = p.size();
    key_.resize(n);
    const double inv = 1.0 / cell_;
    const std::ptrdiff_t nn = static_cast<std::ptrdiff_t>(n);
    std::uint64_t* key = key_.data();
#pragma omp parallel for schedule(static) num_threads(threads_for(n))
    for (std::ptrdiff_t i = 0; i < nn; ++i) {
        const Vec3& x = p.x[i];
        key[i] = pack(static_cast<std::int64_t>(std::floor(x.x() * inv)),
                      static_cast<std::int64_t>(std::floor(x.y() * inv)),
                      static_cast<std::int64_t>(std::floor(x.z() * inv)));
    }
}

void NeighborList::build_hash(const Particles& p) {
    const std::size_t n = p.size();
    std::uint64_t buckets = 64;
    while (buckets < 2 * n) buckets <<= 1;
    hash_mask_ = buckets - 1;
    bucket_begin_.assign(buckets + 1, 0);
    for (std::size_t i = 0; i < n; ++i) ++bucket_begin_[(mix(key_[i]) & hash_mask_) + 1];
    std::partial_sum(bucket_begin_.begin(), bucket_begin_.end(), bucket_begin_.begin());
    bucket_items_.resize(n);
    std::vector<std::uint32_t> fill(bucket_begin_.begin(), bucket_begin_.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
        bucket_items_[fill[mix(key_[i]) & hash_mask_]++] = static_cast<std::uint32_t>(i);
}

void NeighborList::sort_along_cells(Particles& p) {
    // mobile and fixed grains are sorted separately (fixed ones stay after the mobile ones);
    // the fixed base never moves, but its rows are gathered by the grains resting on it
    std::vector<std::uint32_t> perm(p.size());
    std::iota(perm.begin(), perm.end(), 0u);
    auto by_cell = [&](std::uint32_t a, std::uint32_t b) {
        return key_[a] != key_[b] ? key_[a] < key_[b] : p.id[a] < p.id[b];
    };
    const auto mid = perm.begin() + static_cast<std::ptrdiff_t>(p.n_mobile);
    std::sort(perm.begin(), mid, by_cell);
    std::sort(mid, perm.end(), by_cell);
    p.permute(perm);
}

void NeighborList::build_pairs(const Particles& p) {
    last_dense_ = dense_allowed_ && build_pairs_dense(p);
    if (!last_dense_) {
        build_hash(p);
        build_pairs_hash(p);
    }
}

bool NeighborList::fill_grid(CellGrid& g, const Particles& p, std::size_t g0, std::size_t g1,
                             int pad) {
    const std::size_t m = g1 - g0;
    auto cx = [&](std::size_t i) { return static_cast<std::int64_t>(key_[i] & key_mask); };
    auto cy = [&](std::size_t i) { return static_cast<std::int64_t>((key_[i] >> 21) & key_mask); };
    auto cz = [&](std::size_t i) { return static_cast<std::int64_t>((key_[i] >> 42) & key_mask); };
    // the box in packed (offset) coordinates, which order cells as the keys do
    std::int64_t lx = key_mask, ly = key_mask, lz = key_mask, hx = 0, hy = 0, hz = 0;
    for (std::size_t i = g0; i < g1; ++i) {
        lx = std::min(lx, cx(i));
        hx = std::max(hx, cx(i));
        ly = std::min(ly, cy(i));
        hy = std::max(hy, cy(i));
        lz = std::min(lz, cz(i));
        hz = std::max(hz, cz(i));
    }
    if (m == 0) lx = ly = lz = hx = hy = hz = 0;
    g.x0 = lx - pad;
    g.y0 = ly - pad;
    g.z0 = lz - pad;
    g.nx = hx - lx + 1 + 2 * pad;
    g.ny = hy - ly + 1 + 2 * pad;
    g.nz = hz - lz + 1 + 2 * pad;
    // a dense grid only while it has a few cells per grain (a grain thrown far away would
    // make it huge: the hashed cells then)
    const std::int64_t max_cells =
        static_cast<std::int64_t>(std::max<std::size_t>(16 * p.size(), 4096));
    if (g.nx > max_cells || g.nx * g.ny > max_cells || g.nx * g.ny * g.nz > max_cells) return false;
    const std::size_t cells = static_cast<std::size_t>(g.nx * g.ny * g.nz);
    grid_scratch_.resize(m);
    reserve_headroom(g.start, cells + 1);
    g.start.assign(cells + 1, 0);
    for (std::size_t i = g0; i < g1; ++i) {
        const auto c = static_cast<std::uint32_t>(((cz(i) - g.z0) * g.ny + (cy(i) - g.y0)) * g.nx +
                                                  (cx(i) - g.x0));
        grid_scratch_[i - g0] = c;
        ++g.start[c + 1];
    }
    std::partial_sum(g.start.begin(), g.start.end(), g.start.begin());
    g.cell.resize(m);
    g.x.resize(m);
    g.y.resize(m);
    g.z.resize(m);
    g.r.resize(m);
    g.index.resize(m);
    g.id.resize(m);
    // stable scatter: within a cell, storage order (results do not depend on it)
    reserve_headroom(fixed_begin_, cells);
    fixed_begin_.assign(g.start.begin(), g.start.end() - 1);
    for (std::size_t i = g0; i < g1; ++i) {
        const std::uint32_t c = grid_scratch_[i - g0];
        const std::uint32_t s = fixed_begin_[c]++;
        g.cell[s] = c;
        g.x[s] = p.x[i].x();
        g.y[s] = p.x[i].y();
        g.z[s] = p.x[i].z();
        g.r[s] = p.r[i];
        g.index[s] = static_cast<std::uint32_t>(i);
        g.id[s] = p.id[i];
    }
    return true;
}

bool NeighborList::build_pairs_dense(const Particles& p) {
    // Mobile grains in a grid padded by one empty cell on every side: each pair of them is
    // tested once, from the grain whose cell comes first (its own cell after it, then the 13
    // cells ahead: 5 runs of consecutive cells). Fixed grains in their own grid, searched from
    // the mobile side over the 27 cells (fixed-fixed pairs are never listed). The distance test
    // is the hashed search's, symmetric in the two grains, so the set of pairs is the same;
    // each row is then ordered by partner id, so the list is the same.
    const std::size_t n = p.size();
    const std::size_t n_mobile = p.n_mobile;
    if (!fill_grid(mobile_grid_, p, 0, n_mobile, 1)) return false;
    if (!fill_grid(fixed_grid_, p, n_mobile, n, 0)) return false;
    const CellGrid& gm = mobile_grid_;
    const CellGrid& gf = fixed_grid_;
    const int nt = threads_for(n_mobile);
    thread_found_.resize(static_cast<std::size_t>(nt));
    const double skin = skin_;
    const std::int64_t nx = gm.nx, nxy = gm.nx * gm.ny;

#pragma omp parallel num_threads(nt)
    {
        const int t = omp_get_thread_num();
        auto& out = thread_found_[static_cast<std::size_t>(t)];
        out.clear();
        const double* X = gm.x.data();
        const double* Y = gm.y.data();
        const double* Z = gm.z.data();
        const double* R = gm.r.data();
        const std::uint32_t* ID = gm.id.data();
        const std::uint32_t* IX = gm.index.data();
        const std::uint32_t* st = gm.start.data();
        const double* FX = gf.x.data();
        const double* FY = gf.y.data();
        const double* FZ = gf.z.data();
        const double* FR = gf.r.data();
        const std::uint32_t* FID = gf.id.data();
        const std::uint32_t* FIX = gf.index.data();
        const std::uint32_t* fst = gf.start.data();
        const bool have_fixed = n > n_mobile;
        // grains handed out in chunks (those near the base also search the fixed grid); the
        // order in which pairs are found does not matter, each row is sorted below
        const std::ptrdiff_t nm = static_cast<std::ptrdiff_t>(n_mobile);
#pragma omp for schedule(dynamic, 512) nowait
        for (std::ptrdiff_t s = 0; s < nm; ++s) {
            const double xa = X[s], ya = Y[s], za = Z[s], ra = R[s];
            const std::uint32_t ida = ID[s], a = IX[s];
            auto test = [&](std::uint32_t b, std::uint32_t e) {
                for (std::uint32_t u = b; u < e; ++u) {
                    const double dx = xa - X[u], dy = ya - Y[u], dz = za - Z[u];
                    const double cut = ra + R[u] + skin;
                    if ((dx * dx + dy * dy) + dz * dz >= cut * cut) continue;
                    if (ida < ID[u])
                        out.push_back({a, IX[u]});
                    else
                        out.push_back({IX[u], a});
                }
            };
            const std::int64_t c = gm.cell[s];
            test(static_cast<std::uint32_t>(s) + 1, st[c + 2]); // own cell after s, +x
            test(st[c + nx - 1], st[c + nx + 2]);               // +y row
            for (std::int64_t dy = -1; dy <= 1; ++dy) {         // +z layer
                const std::int64_t q = c + nxy + dy * nx;
                test(st[q - 1], st[q + 2]);
            }
            if (!have_fixed) continue;
            // the fixed grains of the 27 cells around (in the fixed grid's coordinates)
            const std::uint64_t ka = key_[a];
            const std::int64_t ax = static_cast<std::int64_t>(ka & key_mask) - gf.x0;
            const std::int64_t ay = static_cast<std::int64_t>((ka >> 21) & key_mask) - gf.y0;
            const std::int64_t az = static_cast<std::int64_t>((ka >> 42) & key_mask) - gf.z0;
            const std::int64_t x0 = std::max<std::int64_t>(ax - 1, 0);
            const std::int64_t x1 = std::min<std::int64_t>(ax + 1, gf.nx - 1);
            const std::int64_t y0 = std::max<std::int64_t>(ay - 1, 0);
            const std::int64_t y1 = std::min<std::int64_t>(ay + 1, gf.ny - 1);
            const std::int64_t z0 = std::max<std::int64_t>(az - 1, 0);
            const std::int64_t z1 = std::min<std::int64_t>(az + 1, gf.nz - 1);
            if (x0 > x1 || y0 > y1 || z0 > z1) continue;
            for (std::int64_t z = z0; z <= z1; ++z)
                for (std::int64_t y = y0; y <= y1; ++y) {
                    const std::int64_t row = (z * gf.ny + y) * gf.nx;
                    for (std::uint32_t u = fst[row + x0]; u < fst[row + x1 + 1]; ++u) {
                        const double dx = xa - FX[u], dy = ya - FY[u], dz = za - FZ[u];
                        const double cut = ra + FR[u] + skin;
                        if ((dx * dx + dy * dy) + dz * dz >= cut * cut) continue;
                        if (ida < FID[u])
                            out.push_back({a, FIX[u]});
                        else
                            out.push_back({FIX[u], a});
                    }
                }
        }
    }
    // rows: counted, scattered (any order), each ordered by partner id
    row_begin.assign(n + 1, 0);
    for (const auto& f : thread_found_)
        for (const auto& [o, b] : f) ++row_begin[o + 1];
    std::partial_sum(row_begin.begin(), row_begin.end(), row_begin.begin());
    const std::size_t np = row_begin[n];
    first.resize(np);
    second.resize(np);
    fixed_begin_.assign(row_begin.begin(), row_begin.end() - 1);
    for (const auto& f : thread_found_)
        for (const auto& [o, b] : f) second[fixed_begin_[o]++] = b;
    const int ntr = threads_for(n);
    const std::ptrdiff_t nn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) num_threads(ntr)
    for (std::ptrdiff_t a = 0; a < nn; ++a) {
        sort_by_id(p, second.data() + row_begin[a], second.data() + row_begin[a + 1]);
        for (std::uint32_t k = row_begin[a]; k < row_begin[a + 1]; ++k)
            first[k] = static_cast<std::uint32_t>(a);
    }
    return true;
}

void NeighborList::build_pairs_hash(const Particles& p) {
    // Only mobile grains are scanned: a pair of a mobile and a fixed grain is found from the
    // mobile side and, when the fixed grain has the smaller id, handed to the fixed grain's row
    // (fixed grains never move, and scanning the base from its own side cost 40 % of a rebuild).
    const std::size_t n = p.size();
    const std::size_t n_mobile = p.n_mobile;
    const int nt = threads_for(n_mobile);
    thread_pairs_.resize(static_cast<std::size_t>(nt));
    thread_fixed_.resize(static_cast<std::size_t>(nt));
    row_begin.assign(n + 1, 0);
    const double skin = skin_;

#pragma omp parallel num_threads(nt)
    {
        const int t = omp_get_thread_num();
        auto [lo, hi] = block(n_mobile, t, nt);
        auto& out = thread_pairs_[static_cast<std::size_t>(t)];
        auto& fixed_out = thread_fixed_[static_cast<std::size_t>(t)];
        out.clear();
        fixed_out.clear();
        for (std::size_t a = lo; a < hi; ++a) {
            const std::size_t row0 = out.size();
            const std::uint64_t ka = key_[a];
            const std::int64_t cx = static_cast<std::int64_t>(ka & key_mask) - key_offset;
            const std::int64_t cy = static_cast<std::int64_t>((ka >> 21) & key_mask) - key_offset;
            const std::int64_t cz = static_cast<std::int64_t>((ka >> 42) & key_mask) - key_offset;
            const std::uint32_t ida = p.id[a];
            const Vec3 xa = p.x[a];
            const double ra = p.r[a];
            for (std::int64_t dz = -1; dz <= 1; ++dz)
                for (std::int64_t dy = -1; dy <= 1; ++dy)
                    for (std::int64_t dx = -1; dx <= 1; ++dx) {
                        const std::uint64_t c = pack(cx + dx, cy + dy, cz + dz);
                        const std::uint64_t b = mix(c) & hash_mask_;
                        for (std::uint32_t s = bucket_begin_[b]; s < bucket_begin_[b + 1]; ++s) {
                            const std::uint32_t j = bucket_items_[s];
                            if (key_[j] != c || j == a) continue;
                            const bool j_fixed = j >= n_mobile;
                            const bool a_owns = p.id[j] > ida;
                            if (!a_owns && !j_fixed) continue; // j's own scan lists it
                            const double cut = ra + p.r[j] + skin;
                            if ((xa - p.x[j]).squaredNorm() >= cut * cut) continue;
                            if (a_owns)
                                out.push_back(j);
                            else
                                fixed_out.push_back({j, static_cast<std::uint32_t>(a)});
                        }
                    }
            sort_by_id(p, out.data() + row0, out.data() + out.size());
            row_begin[a + 1] = static_cast<std::uint32_t>(out.size() - row0);
        }
    }
    // rows of the fixed grains: counted, scattered, each ordered by partner id
    for (const auto& f : thread_fixed_)
        for (const auto& [j, a] : f) ++row_begin[j + 1];
    fixed_begin_.resize(n - n_mobile);
    std::partial_sum(row_begin.begin(), row_begin.end(), row_begin.begin());
    const std::size_t np = row_begin[n];
    first.resize(np);
    second.resize(np);
    {
        // fixed_begin_[j - n_mobile] = write position of fixed row j
        std::uint32_t* fill = fixed_begin_.data();
        for (std::size_t j = n_mobile; j < n; ++j) fill[j - n_mobile] = row_begin[j];
        for (const auto& f : thread_fixed_)
            for (const auto& [j, a] : f) second[fill[j - n_mobile]++] = a;
    }
#pragma omp parallel num_threads(nt)
    {
        const int t = omp_get_thread_num();
        auto [lo, hi] = block(n_mobile, t, nt);
        const auto& out = thread_pairs_[static_cast<std::size_t>(t)];
        std::copy(out.begin(), out.end(), second.begin() + row_begin[lo]);
        for (std::size_t a = lo; a < hi; ++a)
            for (std::uint32_t k = row_begin[a]; k < row_begin[a + 1]; ++k)
                first[k] = static_cast<std::uint32_t>(a);
        auto [flo, fhi] = block(n - n_mobile, t, nt);
        for (std::size_t j = n_mobile + flo; j < n_mobile + fhi; ++j) {
            sort_by_id(p, second.data() + row_begin[j], second.data() + row_begin[j + 1]);
            for (std::uint32_t k = row_begin[j]; k < row_begin[j + 1]; ++k)
                first[k] = static_cast<std::uint32_t>(j);
        }
    }
}

void NeighborList::build_reverse(const Particles& p) {
    const std::size_t n = p.size();
    rev_begin.assign(n + 1, 0);
    for (std::uint32_t j : second) ++rev_begin[j + 1];
    std::partial_sum(rev_begin.begin(), rev_begin.end(), rev_begin.begin());
    rev_pair.resize(second.size());
    fixed_begin_.assign(rev_begin.begin(), rev_begin.end() - 1); // write positions (scratch)
    std::uint32_t* fill = fixed_begin_.data();
    for (std::size_t k = 0; k < second.size(); ++k)
        rev_pair[fill[second[k]]++] = static_cast<std::uint32_t>(k);
    // order each reverse row by the id of the first particle
    const std::ptrdiff_t nn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) num_threads(threads_for(n))
    for (std::ptrdiff_t i = 0; i < nn; ++i) {
        std::uint32_t* b = rev_pair.data() + rev_begin[i];
        std::uint32_t* e = rev_pair.data() + rev_begin[i + 1];
        for (std::uint32_t* u = b + 1; u < e; ++u) {
            const std::uint32_t v = *u;
            std::uint32_t* w = u;
            while (w > b && p.id[first[*(w - 1)]] > p.id[first[v]]) {
                *w = *(w - 1);
                --w;
            }
            *w = v;
        }
    }
    rev_slot.resize(second.size());
    for (std::size_t s = 0; s < rev_pair.size(); ++s)
        rev_slot[rev_pair[s]] = static_cast<std::uint32_t>(s);
}

void NeighborList::apply_history(const Particles& p) {
    const std::size_t np = first.size();
    contacts.assign(np);
    if (hist_.size() == 0) return;
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(p.size());
#pragma omp parallel for schedule(static) num_threads(threads_for(p.size()))
    for (std::ptrdiff_t a = 0; a < n; ++a) {
        const std::uint32_t ida = p.id[a];
        std::uint32_t h = hist_begin_[ida];
        const std::uint32_t he = hist_begin_[ida + 1];
        for (std::uint32_t k = row_begin[a]; k < row_begin[a + 1] && h < he; ++k) {
            const std::uint32_t idb = p.id[second[k]];
            while (h < he && hist_.keys[h].id_b < idb) ++h;
            if (h < he && hist_.keys[h].id_b == idb) {
                hist_.put(h, contacts, k);
                ++h;
            }
        }
    }
}

ContactRecords NeighborList::history(const Particles& p) const {
    ContactRecords h;
    for (std::size_t k = 0; k < first.size(); ++k)
        if (contacts.active[k]) h.add({p.id[first[k]], p.id[second[k]], 0}, contacts, k);
    h.sort();
    return h;
}

void NeighborList::set_history(const Particles& p, const ContactRecords& h) {
    hist_.clear();
    for (std::size_t r = 0; r < h.size(); ++r)
        if (!is_wall_body(h.keys[r].id_b)) {
            hist_.keys.push_back(h.keys[r]);
            hist_.values.insert(hist_.values.end(),
                                h.values.begin() + static_cast<std::ptrdiff_t>(r * history_width),
                                h.values.begin() +
                                    static_cast<std::ptrdiff_t>((r + 1) * history_width));
        }
    hist_.sort();
    hist_begin_.assign(p.size() + 1, 0);
    for (const auto& e : hist_.keys) ++hist_begin_[e.id_a + 1];
    std::partial_sum(hist_begin_.begin(), hist_begin_.end(), hist_begin_.begin());
    apply_history(p);
}

} // namespace pilelab::sim

// SPDX-License-Identifier: MIT
#include "sim/observables.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "sim/poly_contacts.h"

namespace pilelab::sim {

namespace {

/// Cosines and sines of the 8 ray directions (45k degrees, counter-clockwise from +x).
const std::pair<std::array<double, 8>, std::array<double, 8>>& ray_directions() {
    static const auto dirs = [] {
        std::pair<std::array<double, 8>, std::array<double, 8>> d;
        for (std::size_t k = 0; k < 8; ++k) {
            d.first[k] = std::cos(static_cast<double>(k) * pi / 4);
            d.second[k] = std::sin(static_cast<double>(k) * pi / 4);
        }
        return d;
    }();
    return dirs;
}

/// Share of each contact type among `contacts` touching pairs (zeros when there are none).
std::vector<double> fractions(const std::vector<std::uint64_t>& count, std::uint64_t contacts) {
    std::vector<double> f(count.size(), 0.0);
    if (contacts > 0)
        for (std::size_t t = 0; t < count.size(); ++t)
            f[t] = static_cast<double>(count[t]) / static_cast<double>(contacts);
    return f;
}

} // namespace

std::uint32_t Observer::find(std::uint32_t a) {
    while (parent_[a] != a) {
        parent_[a] = parent_[parent_[a]];
        a = parent_[a];
    }
    return a;
}

void Observer::unite(const Particles& p, std::uint32_t a, std::uint32_t b) {
    // union by size; on a tie the root holding the smaller id wins (independent of pair order)
    std::uint32_t ra = find(a), rb = find(b);
    if (ra == rb) return;
    if (size_[ra] < size_[rb] || (size_[ra] == size_[rb] && p.id[ra] > p.id[rb])) std::swap(ra, rb);
    parent_[rb] = ra;
    size_[ra] += size_[rb];
}

Observation Observer::observe(World& w) {
    const Particles& p = w.particles();
    const NeighborList& nl = w.neighbors();
    const std::size_t n = p.n_mobile;
    Observation o;
    o.t = w.time();
    o.max_overlap = w.stats().max_overlap;
    o.max_wall_overlap = w.stats().max_wall_overlap;
    o.max_springs = w.stats().max_springs;
    o.max_wall_springs = w.stats().max_wall_springs;
    w.reset_stats();
    if (n == 0) return o;

    // kinetic energy, summed in id order so the value does not depend on storage order
    double ke_t = 0, ke_r = 0;
    for (std::uint32_t id = 0; id < p.size(); ++id) {
        const std::uint32_t i = p.index_of_id[id];
        if (i >= n) continue;
        ke_t += 0.5 * p.m[i] * p.v[i].squaredNorm();
        const Vec3 wb = p.q[i].conjugate() * p.w[i];
        ke_r += 0.5 * wb.cwiseProduct(wb).dot(p.inertia[i]);
    }
    o.ke_mean = (ke_t + ke_r) / static_cast<double>(n);
    o.ke_rot_mean = ke_r / static_cast<double>(n);
    if (w.poly()) { // [poly]
        observe_poly(w, o);
        return o;
    }

    // clusters and contact types from the pair list (it holds every pair closer than keep_gap)
    reset_clusters(n);
    const int ns = c_.n_species;
    std::vector<std::uint64_t> type_count(static_cast<std::size_t>(ns * (ns + 1) / 2), 0);
    for (std::size_t k = 0; k < nl.size(); ++k) {
        const std::uint32_t a = nl.first[k], b = nl.second[k];
        if (a >= n || b >= n) continue;
        const double gap = (p.x[a] - p.x[b]).norm() - p.r[a] - p.r[b];
        if (gap < 0) {
            ++o.contacts;
            ++type_count[static_cast<std::size_t>(pair_index(p.species[a], p.species[b], ns))];
        }
        if (gap < c_.cluster_gap) {
            unite(p, a, b);
        }
    }
    o.contact_fraction = fractions(type_count, o.contacts);

    const std::uint32_t best = main_cluster(p, n);
    o.n_cluster = size_[best];

    extent_.resize(n);
    const auto& [cs, sn] = ray_directions();
    double h = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
        const Vec3& x = p.x[i];
        const double R = std::hypot(x.x(), x.y());
        const double ri = p.r[i];
        extent_[i] = R + ri;
        if (R < c_.axis_radius) h = std::max(h, x.z() + ri - c_.z_ref);
        if (find(i) != best) continue;
        o.r_cluster = std::max(o.r_cluster, R + ri);
        for (std::size_t k = 0; k < 8; ++k) {
            const double along = x.x() * cs[k] + x.y() * sn[k];
            const double perp = -x.x() * sn[k] + x.y() * cs[k];
            if (std::abs(perp) >= ri) continue;
            const double far = along + std::sqrt(ri * ri - perp * perp);
            o.radii[k] = std::max(o.radii[k], far);
        }
    }
    o.h_axis = h;
    finish_front(o, n);
    return o;
}

void Observer::reset_clusters(std::size_t n) {
    parent_.resize(n);
    size_.assign(n, 1);
    for (std::uint32_t i = 0; i < n; ++i) parent_[i] = i;
}

void Observer::finish_front(Observation& o, std::size_t n) {
    double sum = 0;
    for (double r : o.radii) sum += r;
    o.r_front = sum / 8.0;
    o.r99 = percentile99(n);
}

std::uint32_t Observer::main_cluster(const Particles& p, std::size_t n) {
    // main mass = largest cluster (ties: the one holding the smallest id)
    std::uint32_t best = find(0);
    for (std::uint32_t i = 0; i < n; ++i) {
        const std::uint32_t r = find(i);
        if (size_[r] > size_[best]) best = r;
    }
    std::uint32_t best_min_id = UINT32_MAX;
    for (std::uint32_t i = 0; i < n; ++i) {
        const std::uint32_t r = find(i);
        if (size_[r] == size_[best]) best_min_id = std::min(best_min_id, p.id[i]);
    }
    return find(p.index_of_id[best_min_id]);
}

double Observer::percentile99(std::size_t n) {
    // 99th percentile with linear interpolation between order statistics (numpy's default)
    const double pos = 0.99 * static_cast<double>(n - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    std::nth_element(extent_.begin(), extent_.begin() + static_cast<std::ptrdiff_t>(lo),
                     extent_.end());
    const double v_lo = extent_[lo];
    double v_hi = v_lo;
    if (lo + 1 < n)
        v_hi =
            *std::min_element(extent_.begin() + static_cast<std::ptrdiff_t>(lo) + 1, extent_.end());
    return v_lo + (pos - static_cast<double>(lo)) * (v_hi - v_lo);
}

void Observer::observe_poly(World& w, Observation& o) { // [poly]
    const Particles& p = w.particles();
    const NeighborList& nl = w.neighbors();
    const PolyContacts& e = *w.poly();
    const std::size_t n = p.n_mobile;
    reset_clusters(n);
    const int ns = c_.n_species;
    std::vector<std::uint64_t> type_count(static_cast<std::size_t>(ns * (ns + 1) / 2), 0);
    for (std::size_t k = 0; k < nl.size(); ++k) {
        const std::uint32_t a = nl.first[k], b = nl.second[k];
        const std::uint32_t springs = e.pair_springs(k);
        if (springs > 0) {
            ++o.contacts;
            o.springs += springs;
            ++type_count[static_cast<std::size_t>(pair_index(p.species[a], p.species[b], ns))];
        }
        if (springs > 0 || e.pair_within(w.state(), k, c_.cluster_gap)) {
            unite(p, a, b);
        }
    }
    o.contact_fraction = fractions(type_count, o.contacts);
    const std::uint32_t best = main_cluster(p, n);
    o.n_cluster = size_[best];

    extent_.resize(n);
    const auto& [cs, sn] = ray_directions();
    double h = 0;
    for (std::uint32_t i = 0; i < n; ++i) {
        const Vec3& x = p.x[i];
        const double R = std::hypot(x.x(), x.y());
        const double ri = p.r[i]; // bounding radius: cheap rejections only
        extent_[i] = e.grain_radial_extent(i);
        if (R < c_.axis_radius) h = std::max(h, e.grain_top(i) - c_.z_ref);
        if (find(i) != best) continue;
        o.r_cluster = std::max(o.r_cluster, extent_[i]);
        for (std::size_t k = 0; k < 8; ++k) {
            const double along = x.x() * cs[k] + x.y() * sn[k];
            const double perp = -x.x() * sn[k] + x.y() * cs[k];
            if (std::abs(perp) >= ri || along + ri <= o.radii[k]) continue;
            o.radii[k] = std::max(o.radii[k], e.grain_ray_reach(i, cs[k], sn[k]));
        }
    }
    o.h_axis = h;
    finish_front(o, n);
}

} // namespace pilelab::sim

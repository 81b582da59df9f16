// SPDX-License-Identifier: MIT
// What a run measures (physics.md section 3), computed from a World at one instant.
//
// Definitions (all radii from the tube axis x = y = 0, heights from z_ref):
//  - main mass: the largest cluster of mobile grains connected by surface gaps < cluster_gap
//    (0.02 d, the peers' 0.004 cm); grains that bounced or rolled away are not in it;
//  - front radius r_k, k = 0..7: along the ray at 45k degrees (counter-clockwise from +x), the
//    farthest point of the main mass seen from above (ray against each grain's disc), as a ruler
//    or a photo measures it; r_front = mean of the eight;
//  - R99: the radius R + r_p holding 99 % of all mobile grains; R_cluster: max R + r_p of the
//    main mass (the peers' R_pile);
//  - h_axis: max z + r_p - z_ref of mobile grains with R < axis_radius (0.2 R_i, at least d);
//  - E: (translational + rotational) kinetic energy divided by the number of mobile grains;
//  - P_ij: fraction of touching mobile grain pairs whose species are {i, j}, upper triangle
//    order (11, 12, ..., 1n, 22, ...).
// [poly] Sphero-polyhedra use their rounded shapes instead of the bounding spheres: surface gaps
// between the cores' features (touching = some feature spring with delta > 0; a pair touching
// at several feature pairs counts once in P_ij); the front along a ray is exact for the
// projection seen from above (far end over the stadiums of the projected edges dilated by R_s);
// R99 and R_cluster use each grain's largest distance from the axis (max over its vertices +
// R_s, exact for a convex grain); h_axis uses the highest point (max vertex z + R_s) of grains
// whose centre is within axis_radius. Overlaps are per feature spring.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "sim/world.h"

namespace pilelab::sim {

struct Observation {
    double t = 0;           ///< time after release (s)
    double ke_mean = 0;     ///< mean kinetic energy per grain, translational + rotational (J)
    double ke_rot_mean = 0; ///< rotational part (J)
    std::array<double, 8> radii{};        ///< front radius in the 8 directions (m)
    double r_front = 0;                   ///< mean of radii (m)
    double r99 = 0;                       ///< (m)
    double r_cluster = 0;                 ///< (m)
    double h_axis = 0;                    ///< (m)
    std::uint32_t n_cluster = 0;          ///< grains in the main mass
    std::uint64_t contacts = 0;           ///< touching mobile grain pairs
    std::vector<double> contact_fraction; ///< P_ij, upper triangle (-)
    double max_overlap = 0;      ///< largest grain-grain overlap since the previous sample (m)
    double max_wall_overlap = 0; ///< largest grain-wall / base-grain overlap since then (m)
    // [poly] contact multiplicity of sphero-polyhedra (0 for spheres)
    std::uint64_t springs = 0;          ///< touching feature springs between mobile grains
    std::uint32_t max_springs = 0;      ///< most springs of one grain pair since the last sample
    std::uint32_t max_wall_springs = 0; ///< most vertex springs of a grain on a wall since then
    // the time step at the sample (set by run_collapse)
    double dt = 0; ///< the step (adaptive: the ladder's current rung) (s)
    /// [poly] dt / (2 / omega), omega the contact network's frequency bound (sim/time_step.h):
    /// velocity Verlet is stable below 1 (-)
    double dt_over_limit = 0;
};

struct ObserverConfig {
    double R_i = 0;         ///< column radius (m)
    double z_ref = 0;       ///< height reference (m)
    double cluster_gap = 0; ///< surface gap that connects grains (m)
    double axis_radius = 0; ///< h_axis uses grains closer than this to the axis (m)
    int n_species = 1;
};

class Observer {
public:
    explicit Observer(const ObserverConfig& c) : c_(c) {}
    /// Measures the world now; overlaps come from (and reset) the world's step statistics.
    Observation observe(World& w);
    const ObserverConfig& config() const { return c_; }

private:
    std::uint32_t find(std::uint32_t a);
    void unite(const Particles& p, std::uint32_t a, std::uint32_t b);
    void observe_poly(World& w, Observation& o);      // [poly]
    void reset_clusters(std::size_t n);               ///< every grain its own cluster
    void finish_front(Observation& o, std::size_t n); ///< r_front from the 8 radii, r99
    std::uint32_t main_cluster(const Particles& p, std::size_t n);
    double percentile99(std::size_t n);
    ObserverConfig c_;
    std::vector<std::uint32_t> parent_, size_;
    std::vector<double> extent_;
};

/// Index of species pair (a, b) in the upper-triangle order of Observation::contact_fraction.
inline int pair_index(int a, int b, int n) {
    if (a > b) std::swap(a, b);
    return a * n - a * (a - 1) / 2 + (b - a);
}

} // namespace pilelab::sim

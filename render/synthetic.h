// SPDX-License-Identifier: MIT
// Synthetic scenes for the benchmark and the tests: random convex polyhedra (Voronoi-like: about
// 15 faces and 26 vertices) and piles of spheres or sphero-polyhedra on a jittered lattice.
#pragma once

#include <random>

#include "render/scene_data.h"

namespace pilelab::render {

/// Appends a random convex polyhedron to `io_table`: the intersection of `n_planes` half-spaces
/// whose normals are spread over the sphere (jittered) at distance ~`radius_m` from the centre,
/// moved in by `sphero_radius_m` so the dilated grain keeps the size. Returns the shape index.
std::size_t add_random_polyhedron(std::mt19937_64& rng, double radius_m, double sphero_radius_m,
                                  int n_planes, ShapeTable& io_table);

struct SyntheticPile {
    std::size_t grains = 50000;      ///< number of mobile grains
    double d_m = 0.002;              ///< grain size (m)
    bool polyhedra = false;          ///< sphero-polyhedra (one random shape per grain)
    double sphero_radius_d = 0.05;   ///< sphero-radius / d (-)
    int planes = 15;                 ///< faces per polyhedron
    double height_over_radius = 0.5; ///< pile cone height / base radius (-)
    std::uint64_t seed = 1;
};

/// A conical pile on the plane z = 0 with a rough base of fixed spheres, grains in random order.
void make_synthetic_pile(const SyntheticPile& p, SceneStatic& out_scene, Frame& out_frame);

} // namespace pilelab::render

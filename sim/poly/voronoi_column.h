// SPDX-License-Identifier: MIT
// Voronoi column builder (spheropolyhedra.md 1): jittered-grid seeds, full voro++ cells (a
// container larger than the column, so kept cells never touch its walls), a circular column
// carved by cell centroid, erosion by R_s, random removal to the target solid fraction, species
// by exact counts, and the column shifted so its lowest grain touches the base plane.
#pragma once

#include <cstdint>
#include <vector>

#include "sim/poly/erosion.h"
#include "sim/poly/mass.h"
#include "sim/poly/shape_table.h"
#include "sim/settings.h"
#include "sim/types.h"

namespace pilelab::sim::poly {

/// How cells are removed to reach the solid fraction.
enum class RemovalRule {
    /// Remove cells in a seeded random order until the dilated-grain volume is closest to
    /// solid_fraction * pi R_i^2 H_i (hits the target to within half a grain volume). Default.
    target_volume,
    /// MechSys AddVoroPack: keep each cell independently with probability f = solid_fraction
    /// (binomial count; phi is about f times the fill of the carved cells, 0.996 f at R_s/d 0.05).
    bernoulli,
};
/// Which cells belong to the column.
enum class CarveRule {
    /// Cell centroid inside r < R_i, 0 < z < H_i (Man's column.cpp carves by centre). Default.
    centroid,
    /// Centroid rule and the whole dilated grain inside r <= R_i (no grain pokes through the
    /// tube; for a tube lifted at finite speed).
    inside,
};
const char* to_string(RemovalRule r);
const char* to_string(CarveRule c);

struct VoronoiColumnSettings {
    double cell_size_m = 0.002;         ///< d = 1/(cells per metre) (m); paper: 5 per cm
    double sphero_radius_over_d = 0.05; ///< R_s/d (-)
    double radius_m = 0.025;            ///< column radius R_i (m)
    double height_m = 0.05;             ///< H_i: cells with centroid 0 < z < H_i are carved (m)
    double base_z_m = 0.0; ///< base plane; the column is shifted so its lowest point is here (m)
    double jitter_q = 0.0; ///< MechSys q in [0,1]: seed = corner + q d/2 + (1 - q) d U[0,1) (-)
    double solid_fraction = 0.8; ///< target sum V_grain / (pi R_i^2 H_i) in (0, 1] (-)
    RemovalRule removal = RemovalRule::target_volume;
    CarveRule carve = CarveRule::centroid;
    MassModel mass = MassModel::exact;
    std::vector<double> species_fraction{1.0};   ///< number fractions, normalised (-)
    std::vector<double> species_density{2650.0}; ///< solid density per species (kg/m^3)
    ErosionSettings erosion;
    int margin_cells = 3;   ///< seeds beyond the column on every side (cells)
    std::uint64_t seed = 1; ///< seeds, removal and species each draw from mix_seed(seed, tag)
    /// Throws SettingsError naming the bad key ("voronoi.*").
    void validate() const;
};

/// The builder's settings from a run's settings (grains, column, species, seed).
VoronoiColumnSettings voronoi_column_settings(const Settings& s, double base_z_m = 0.0);

/// What the builder did (counts are cells unless said otherwise).
struct VoronoiColumnReport {
    std::size_t seeds = 0;              ///< seeds in the container
    std::size_t cells_computed = 0;     ///< Voronoi cells computed (seeds near the column)
    std::size_t carved = 0;             ///< cells whose centroid is inside the column
    std::size_t carved_out_inside = 0;  ///< carve = inside: dropped as poking out of r = R_i
    std::size_t eroded = 0;             ///< cells eroded successfully
    std::size_t chebyshev = 0;          ///< cells eroded about their Chebyshev centre
    std::size_t repaired = 0;           ///< eroded cells with merged vertices or collapsed faces
    std::size_t vertices_merged = 0;    ///< total merged vertices
    std::size_t faces_dropped = 0;      ///< total collapsed faces
    std::size_t dropped_thin = 0;       ///< cells too thin to erode
    std::size_t dropped_degenerate = 0; ///< cells or cores without a valid polyhedron
    std::size_t removed = 0;            ///< removed to reach the solid fraction
    std::size_t grains = 0;             ///< grains in the column
    std::vector<std::size_t> species_count; ///< grains per species
    double column_volume = 0;               ///< pi R_i^2 H_i (m^3)
    double phi_carved = 0;     ///< dilated-grain volume of all eroded cells / column volume (-)
    double solid_fraction = 0; ///< achieved phi_i (-)
    double volume_ratio = 0;   ///< mean V_sphero / V_cell (Steiner volume over cell) (-)
    double mean_faces = 0, mean_vertices = 0, mean_edges = 0; ///< per grain, after erosion
    double min_edge_over_d = 0;   ///< shortest core edge of any grain / d (-)
    std::size_t short_edges = 0;  ///< core edges shorter than 1e-3 d (each adds springs, README)
    double max_radial_extent = 0; ///< max over grains of max vertex radius + R_s (m)
    double z_shift = 0;           ///< added to every grain's z to rest the column on the base (m)
    double top_z = 0;             ///< highest grain point after the shift (m)
    double seconds_voronoi = 0, seconds_erosion = 0, seconds_total = 0; ///< wall clock (s)
};

/// Grains ready for the engine (SI): shape table plus per-grain state. Grain k has shape k.
struct PolyGrains {
    ShapeTable shapes;
    std::vector<Vec3> x;               ///< centre of mass (m)
    std::vector<Quat> q;               ///< orientation, body -> world
    std::vector<std::uint32_t> shape;  ///< shape id
    std::vector<std::uint8_t> species; ///< species index
    std::vector<double> volume;        ///< (m^3)
    std::vector<double> mass;          ///< density * volume (kg)
    std::vector<Vec3> inertia;         ///< principal moments (kg m^2)
    std::vector<double> bound_radius;  ///< bounding sphere radius about x (m)
    std::vector<std::uint32_t> cell;   ///< lattice index of the seed (provenance)
    std::size_t size() const { return x.size(); }
};

/// Builds the column. Reproducible: the same settings give bitwise the same grains with any
/// number of OpenMP threads. Throws SettingsError for bad settings.
PolyGrains build_voronoi_column(const VoronoiColumnSettings& s,
                                VoronoiColumnReport* report = nullptr);

} // namespace pilelab::sim::poly

// SPDX-License-Identifier: MIT
// Erosion of a convex cell by the sphero-radius (every face plane moved inward by R_s) with a
// robust half-space intersection (voro++ plane cuts about an interior point), the Chebyshev centre
// fallback, and the repair of degenerate results (spheropolyhedra.md 1.3).
#pragma once

#include <cstdint>
#include <vector>

#include "sim/poly/polyhedron.h"
#include "sim/types.h"

namespace pilelab::sim::poly {

/// Largest ball inside {x : n_k . x <= h_k}: centre and radius (m). radius <= 0 if empty.
struct ChebyshevCentre {
    Vec3 centre = Vec3::Zero();
    double radius = 0;
};
/// Exact LP optimum by vertex enumeration in (x, r): every 4-subset of the constraints
/// n_k . x + r <= h_k is solved and the feasible one with the largest r kept. O(F^5); used only
/// as a fallback (F ~ 15-30).
ChebyshevCentre chebyshev_centre(const std::vector<Vec3>& n, const std::vector<double>& h);

/// Tolerances of the erosion, relative to the cell size L = max |v - c| about the interior point.
struct ErosionSettings {
    double merge_tol = 1e-6;    ///< vertices closer than merge_tol L are merged (-)
    double min_inradius = 1e-3; ///< a core whose inradius is below min_inradius L is dropped (-)
    void validate() const;      ///< throws SettingsError("erosion.*", ...)
};

enum class ErosionStatus {
    ok,
    too_thin,   ///< no interior point with margin: the cell's inradius <= R_s (+ min_inradius L)
    degenerate, ///< fewer than 4 vertices, or no valid closed convex polyhedron after repair
};
const char* to_string(ErosionStatus s);

struct ErosionResult {
    ErosionStatus status = ErosionStatus::ok;
    ConvexPolyhedron core;             ///< the eroded polyhedron (valid if status == ok)
    std::vector<std::uint32_t> source; ///< for each core face, the index of the cell face
    bool used_chebyshev = false;       ///< the centroid was not inside the core
    int vertices_merged = 0;           ///< near-duplicate vertices merged away
    int faces_dropped = 0;             ///< faces that collapsed below 3 distinct vertices
    double inradius = 0;               ///< core inradius lower bound at the interior point (m)
    const char* problem = "";          ///< why the status is not ok (static string)
    bool repaired() const { return vertices_merged > 0 || faces_dropped > 0; }
};

/// The core {x : n_f . x <= h_f - R} of a convex cell (R >= 0, m). The interior point is the
/// cell's centroid if every shifted plane clears it by min_inradius L, else the Chebyshev centre.
/// The planes are cut in voro++ (voronoicell_neighbor::nplane with rsq = 2 (h_f(c) - R), so each
/// core face remembers its cell face and takes its exact normal) in coordinates scaled by 1/L,
/// because voro++'s tolerances are absolute (1e-11).
ErosionResult erode(const ConvexPolyhedron& cell, double R, const ErosionSettings& s = {});

/// Intersection of the half-spaces n_k . x <= h_k about a point `c` strictly inside it, with
/// all vertices within `extent` (m) of c. Same machinery and repair as erode(). Used for the
/// MechSys mass model (the core's planes moved out by R_s).
ErosionResult intersect_halfspaces(const std::vector<Vec3>& n, const std::vector<double>& h,
                                   const Vec3& c, double extent, const ErosionSettings& s = {});

} // namespace pilelab::sim::poly

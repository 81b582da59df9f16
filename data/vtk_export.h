// SPDX-License-Identifier: MIT
// The grains of a run's snapshots as VTK files for ParaView (`pilelab export --vtk`): one
// XML unstructured grid (.vtu) per snapshot and a .pvd time collection. Sphero-polyhedra are
// drawn as their faces (polygons of the core, without the rounding by R_s) or, given meshes of
// their shapes (`--rounded`: render::rounded_body_meshes), as the triangles of the rounded
// surface with point normals; spheres as points with their radius (ParaView: Glyph, scale by
// radius). Cell data: grain id, species, radius.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/types.h"

namespace pilelab::data {

/// The surface of one shape as triangles in its body frame (about the centre of mass).
struct BodyMesh {
    std::vector<sim::Vec3> position_m;    ///< (m)
    std::vector<sim::Vec3> normal;        ///< unit outward surface normal at each position
    std::vector<std::uint32_t> triangles; ///< 3 indices each, counter-clockwise from outside
};

/// Writes DIR/<stem>_NNNN.vtu for the snapshots `which` (empty = all) of run file `run` and
/// DIR/<stem>.pvd listing them with their times; returns the files written. With `meshes` (one
/// per shape of the run file's /static/shapes, in its order) a sphero-polyhedral grain is its
/// posed mesh (triangles, point data `Normals`) instead of its core's face polygons.
std::vector<std::string> export_vtk(const std::string& run, const std::string& dir,
                                    const std::vector<std::size_t>& which,
                                    const std::vector<BodyMesh>* meshes = nullptr);

} // namespace pilelab::data

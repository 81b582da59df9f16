// SPDX-License-Identifier: MIT
// The grains of a run's snapshots as VTK files for ParaView (`pilelab export --vtk`): one
// XML unstructured grid (.vtu) per snapshot and a .pvd time collection. Sphero-polyhedra are
// drawn as their faces (polygons of the core, without the rounding by R_s), spheres as points
// with their radius (ParaView: Glyph, scale by radius). Cell or point data: grain id, species.
#pragma once

#include <string>
#include <vector>

namespace pilelab::data {

/// Writes DIR/<stem>_NNNN.vtu for the snapshots `which` (empty = all) of run file `run` and
/// DIR/<stem>.pvd listing them with their times; returns the files written.
std::vector<std::string> export_vtk(const std::string& run, const std::string& dir,
                                    const std::vector<std::size_t>& which);

} // namespace pilelab::data

// SPDX-License-Identifier: MIT
// pilelab packing files (HDF5): a column's grains without their motion, so a settled column can
// be built once and reused (benchmarks, repeated runs). Layout (SI):
//   /packing/position_m [N,3], /packing/radius_m [N], /packing/fixed [N] (u8), /packing/species
//   [N] (i32, -1 = assign by fraction); attributes format = "pilelab-packing", source, and any
//   numbers the writer adds (H_i_m, phi_i, ...).
#pragma once

#include <map>
#include <string>

#include "sim/scenario.h"

namespace pilelab::data {

void write_packing(const std::string& path, const sim::Packing& pk,
                   const std::map<std::string, double>& numbers = {});
/// Reads a packing file; `numbers` receives its numeric attributes.
sim::Packing read_packing(const std::string& path,
                          std::map<std::string, double>* numbers = nullptr);
/// True if `path` is an HDF5 file (a packing or run file rather than a LAMMPS dump).
bool is_hdf5(const std::string& path);
/// Packing of the grains of a world (mobile and fixed, positions only, species kept).
sim::Packing packing_of(const sim::World& w);

} // namespace pilelab::data

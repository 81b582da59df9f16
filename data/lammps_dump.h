// SPDX-License-Identifier: MIT
// Import of a LAMMPS `custom` dump (plain or gzip-compressed) as a packing, so a peer code's
// settled column runs in pilelab as it is. Columns used: id, radius (or diameter), x, y, z and,
// if present, type (types listed as fixed become fixed base grains). The units come from the
// dump's "ITEM: UNITS" line (dump_modify units yes) or from the caller; "si" and "cgs" are
// understood. The last frame of the file is used; grains are ordered by id.
#pragma once

#include <string>
#include <vector>

#include "sim/scenario.h"

namespace pilelab::data {

struct DumpInfo {
    std::string units;      ///< units the file was read in ("si" or "cgs")
    long long timestep = 0; ///< the frame's timestep
    std::size_t atoms = 0, fixed = 0;
};

/// Reads `path`. units_hint: "si", "cgs" or "" (then the file must say). Throws std::runtime_error
/// naming the file, the line and what was expected.
sim::Packing read_lammps_dump(const std::string& path, const std::string& units_hint,
                              const std::vector<int>& fixed_types, DumpInfo* info = nullptr);

} // namespace pilelab::data

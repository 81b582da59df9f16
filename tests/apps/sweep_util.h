// SPDX-License-Identifier: MIT
// Helpers of the sweep tests (test_sweep.cpp, test_sweep_voronoi.cpp).
#pragma once

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "calib/results_table.h"

namespace pilelab::test {

/// The table's cells without the columns that measure the machine, not the physics (wall time,
/// threads, and neighbour-list rebuilds, which the engine counts from the last start or resume).
inline std::vector<std::vector<std::string>> physics_cells(const std::string& path) {
    const calib::ResultsTable t = calib::read_table(path);
    const auto cells = calib::table_cells(t);
    std::vector<std::size_t> keep;
    for (std::size_t k = 0; k < t.columns.size(); ++k)
        if (t.columns[k] != "wall_s" && t.columns[k] != "threads" &&
            t.columns[k] != "neighbor_builds")
            keep.push_back(k);
    std::vector<std::vector<std::string>> out;
    for (const auto& r : cells) {
        std::vector<std::string> line;
        for (std::size_t k : keep) line.push_back(r[k]);
        out.push_back(line);
    }
    return out;
}

inline bool have_mpirun() {
    return std::system("command -v mpirun > /dev/null 2>&1") == 0;
}

inline std::string read_file(const std::string& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

} // namespace pilelab::test

// SPDX-License-Identifier: MIT
// What every dataset of pilelab's HDF5 files means: one table of (name, unit, description) for
// the run file's datasets and one for the result quantities (the /results attributes, the
// results-table columns, `pilelab info --json`). The writers attach them as `unit` and
// `description` attributes (describe_datasets), data/README.md lists them, and a test checks
// that every dataset a run writes is in the table and every table entry in the README.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace pilelab::data {

class H5File;

struct Doc {
    const char* name;        ///< dataset path (run files) or quantity name (results)
    const char* unit;        ///< SI unit, "-" for a ratio, "1" for a count or an index
    const char* description; ///< one line
};

/// Datasets of run files and checkpoints, by path.
std::span<const Doc> run_file_docs();
/// Result quantities by name (also the results table's case columns).
std::span<const Doc> result_docs();
/// The entry for `name` (results: also P_ij and radius_k), or nullptr.
const Doc* find_doc(std::span<const Doc> docs, const std::string& name);
/// Sets `unit` and `description` on every dataset of f below `group` ("/" = all) that `docs`
/// knows (by path; with `by_leaf`, by the dataset's last path component); returns the paths of
/// the datasets it does not know.
std::vector<std::string> describe_datasets(H5File& f, std::span<const Doc> docs,
                                           const std::string& group = "/", bool by_leaf = false);

} // namespace pilelab::data

// SPDX-License-Identifier: MIT
// Results of one run without its snapshots (an HDF5 file with the /results of a run file and
// the canonical settings that produced it): the unit of the calibration and sweep caches.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/run.h"

namespace pilelab::data {

/// Writes `path` atomically (temporary name + rename).
void write_result_file(const std::string& path, const std::string& canonical_settings,
                       const sim::RunResult& r);
/// Reads a result file; nullopt if it does not exist, is damaged, or was made from other
/// settings (a hash collision or a stale entry).
std::optional<sim::RunResult> read_result_file(const std::string& path,
                                               const std::string& canonical_settings);

/// Writes the /results attributes of a run (shared with the run file).
void write_results(class H5File& f, const std::string& group, const sim::RunResult& r);
/// Reads them back.
sim::RunResult read_results(const class H5File& f, const std::string& group);

/// The scalar results of a finished run, in the order `pilelab info --json` prints them (SI
/// units); the sweep's results table has a column for each, named the same ("halted" is the
/// one flag and comes after them).
const std::vector<std::string>& result_keys();

/// 64-bit FNV-1a hash as 16 hex digits (stable across platforms and runs).
std::string hash_hex(const std::string& text);

} // namespace pilelab::data

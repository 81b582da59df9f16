// SPDX-License-Identifier: MIT
// Runs many columns (sim::run_column) concurrently on the local cores, each case with a fixed
// number of OpenMP threads, and caches every result on disk, keyed by the case's canonical
// settings (sim::canonical) and the pilelab version: a case already computed is read back, so a
// killed calibration or sweep loses only the cases that were running. Results do not depend on
// which worker ran a case or how many run at once (each case is seeded and deterministic).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "sim/run.h"
#include "sim/settings.h"

namespace pilelab::calib {

struct RunnerProgress {
    std::size_t done = 0, total = 0, cached = 0, failed = 0, running = 0;
    double wall_s = 0; ///< wall time since the start (s)
};

struct RunnerOptions {
    int parallel = 0;         ///< cases at once; 0 = one per core (omp_get_num_procs)
    int threads_per_case = 1; ///< OpenMP threads of each case
    std::string cache_dir;    ///< "" = no cache
    std::function<void(const RunnerProgress&)> progress; ///< after each finished case
    std::function<bool()> stop_requested;                ///< polled; running cases are stopped
    /// Packings for column.packing = "file" cases (read by the caller), by case index; may be
    /// empty when no case reads a file.
    std::vector<const sim::Packing*> packings;
};

struct CaseOutcome {
    sim::RunResult result;
    bool ok = false;     ///< finished (computed or from the cache)
    bool cached = false; ///< read from the cache
    std::string error;   ///< why not ok (a settings error, an interruption)
};

std::vector<CaseOutcome> run_cases(const std::vector<sim::Settings>& cases, const RunnerOptions& o);

/// Cache file of one case (in o.cache_dir): <hash of canonical settings + version>.h5.
std::string cache_path(const std::string& cache_dir, const sim::Settings& s);

} // namespace pilelab::calib

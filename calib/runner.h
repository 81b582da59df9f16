// SPDX-License-Identifier: MIT
// Runs many columns (sim::run_column) concurrently on the local cores, each case with a fixed
// number of OpenMP threads, and caches every result on disk, keyed by the case's canonical
// settings (sim::canonical) and the pilelab version: a case already computed is read back, so a
// killed calibration or sweep loses only the cases that were running. Results do not depend on
// which worker ran a case or how many run at once (each case is seeded and deterministic).
//
// Optionally each case writes a full run file (data/run_file.h): a finished run file is read
// back instead of recomputing, an interrupted one (its .ckpt) is resumed bitwise identically.
// Which case a worker takes next can be decided by the caller (MPI dispatch, shards).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "data/run_file.h"
#include "sim/run.h"
#include "sim/settings.h"

namespace pilelab::calib {

struct RunnerProgress {
    std::size_t done = 0, total = 0, cached = 0, failed = 0, running = 0;
    std::size_t interrupted = 0; ///< stopped by stop_requested (neither done nor failed)
    double wall_s = 0;           ///< wall time since the start (s)
};

struct CaseOutcome {
    sim::RunResult result;
    bool ok = false;      ///< finished (computed or from the cache)
    bool cached = false;  ///< read from the cache (or from a finished run file)
    bool resumed = false; ///< continued from the checkpoint of an interrupted run file
    std::string error;    ///< why not ok (a settings error, an interruption)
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

    // ---- run files (optional; empty = none)
    /// Run file of each case ("" = none): written while the case runs (path.part, path.ckpt),
    /// read back when it has finished, resumed from path.ckpt when it was interrupted.
    std::vector<std::string> run_files;
    /// The configuration echo stored in each run file (by case index; may be empty).
    std::vector<data::InputEcho> inputs;
    std::string command_line; ///< provenance of the run files
    /// Checkpoint interval of the run files (s); <= 0 = each case's
    /// output.checkpoint_interval_wall_s.
    double checkpoint_interval_wall_s = 0;

    // ---- scheduling and reporting (optional)
    /// The next case a worker should run, or nullopt when there is none left; called from the
    /// worker threads under a lock. Default: every case once, in order.
    std::function<std::optional<std::size_t>()> next_case;
    /// Called (under a lock) after each case, with its index and outcome.
    std::function<void(std::size_t, const CaseOutcome&)> case_done;
    /// Called (from the worker thread) about every 0.25 s of wall time while a case runs.
    std::function<void(std::size_t, const sim::RunProgress&)> case_progress;
};

/// Runs the cases (all of them, or those next_case hands out; the others stay !ok with error
/// "not run").
std::vector<CaseOutcome> run_cases(const std::vector<sim::Settings>& cases, const RunnerOptions& o);

/// Cache file of one case (in o.cache_dir): <hash of canonical settings + version>.h5.
std::string cache_path(const std::string& cache_dir, const sim::Settings& s);

/// Results of a finished run file; nullopt if it does not exist or is not complete.
std::optional<sim::RunResult> read_finished_run(const std::string& path);

} // namespace pilelab::calib

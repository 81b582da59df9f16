// SPDX-License-Identifier: MIT
// Parameter sweeps: many cases (a base configuration with some keys varied), each one run file
// DIR/cases/<id>.h5, and one results table DIR/results.csv + DIR/results.h5 rebuilt from the
// finished case files. A killed sweep resumes: finished cases are skipped, interrupted ones
// continue from their checkpoint, so no case is lost or counted twice. Cases are split over the
// local cores (calib/runner.h), over shards (--shard i/n: case k belongs to shard k mod n) and
// over MPI ranks (calib/sweep_mpi.h). The case list itself comes from apps/ (TOML parsing).
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "calib/results_table.h"
#include "calib/runner.h"
#include "data/run_file.h"
#include "sim/settings.h"

namespace pilelab::calib {

struct SweepCase {
    std::string id; ///< unique, file-name safe ([A-Za-z0-9._=-])
    sim::Settings settings;
    data::InputEcho input; ///< the effective configuration of the case (stored in its run file)
    std::vector<std::pair<std::string, std::string>> varied; ///< the keys that define it
};

struct SweepProgress {
    std::size_t total = 0;    ///< cases of this process (its shard)
    std::size_t finished = 0; ///< finished (including those found finished at the start)
    std::size_t skipped = 0;  ///< found finished at the start
    std::size_t failed = 0, running = 0;
    double wall_s = 0; ///< since the start (s)
    double eta_s = -1; ///< estimated wall seconds left (s); < 0 = unknown yet
    std::string last;  ///< the case that just finished (or failed)
};

/// In which order a sweep starts its unfinished cases.
enum class CaseOrder {
    longest,  ///< the most expensive first: the cores stay busy to the end (default)
    shortest, ///< the cheapest first: the most finished cases soonest (runs cut short)
    file,     ///< as listed in the sweep file: the user's priorities
};

/// The unfinished cases `todo` (indices into `cases`) sorted in `order` (stable: equal costs
/// keep file order).
void sort_cases(std::vector<std::size_t>& todo, const std::vector<SweepCase>& cases,
                CaseOrder order);

struct SweepOptions {
    std::string dir;          ///< output folder
    int parallel = 0;         ///< cases at once in this process; 0 = one per core
    int threads_per_case = 1; ///< OpenMP threads per case
    int shard_index = 0, shard_count = 1;
    CaseOrder order = CaseOrder::longest;
    std::string command_line;
    double checkpoint_interval_wall_s =
        0; ///< (s); <= 0 = each case's output.checkpoint_interval_wall_s
    std::function<bool()> stop_requested;
    std::function<void(const SweepProgress&)> progress;
    /// Dynamic dispatch (MPI): the next global case index for this process, nullopt = none.
    /// When set, shards are ignored and the table is not rebuilt (the caller does it).
    std::function<std::optional<std::size_t>()> next_case;
    std::function<void(std::size_t, const CaseOutcome&)> case_done;
};

struct SweepSummary {
    std::size_t total = 0, finished = 0, skipped = 0, failed = 0, interrupted = 0;
    std::vector<std::pair<std::string, std::string>> failures; ///< case id, error
    double wall_s = 0;
    std::size_t table_rows = 0; ///< rows of the rebuilt table (all shards)
};

/// DIR/cases/<id>.h5
std::string case_file(const std::string& dir, const std::string& id);

/// DIR/imported.h5: rows of cases finished elsewhere (another machine, an earlier folder),
/// taken from their results table by import_rows. A case with such a row and no finished run
/// file counts as finished: it is not run, and its row (and time series) goes into the table.
std::string imported_file(const std::string& dir);

struct ImportSummary {
    std::size_t imported = 0;         ///< rows now in DIR/imported.h5 for cases of this sweep
    std::size_t added = 0;            ///< of them, new with this import
    std::vector<std::string> unknown; ///< case ids of the table that are not cases here
};

/// Takes the rows of the results table `table` (.csv or .h5; the .h5 keeps the time series
/// the figures need) whose case_id is a case of `cases` into DIR/imported.h5, merged with
/// earlier imports (a row of this table replaces an earlier import of the same case). Case ids
/// name the settings (a hash of them), so an id found there is this case. Throws TableError
/// for a table that cannot be read or has no case_id column.
ImportSummary import_rows(const std::vector<SweepCase>& cases, const std::string& dir,
                          const std::string& table);

/// The rows of DIR/imported.h5 (none if there is no such file), looked up by case id.
class ImportedRows {
public:
    explicit ImportedRows(const std::string& dir);
    /// Case `id`'s imported row, or null if it has none or DIR/cases/<id>.h5 exists (finished
    /// or not, this folder's own run of the case takes precedence).
    const ResultsTable::Row* row(const std::string& id) const;
    /// Its time series, or null.
    const ResultsTable::Series* series(const std::string& id) const;

private:
    std::string dir_;
    ResultsTable table_;
    std::map<std::string, std::size_t> at_;
};

/// Runs the cases of this process and rebuilds the table. Throws std::invalid_argument for
/// duplicate ids or a bad shard.
SweepSummary run_sweep(const std::vector<SweepCase>& cases, const SweepOptions& o);

/// Rebuilds DIR/results.csv and DIR/results.h5 from the finished case files (atomically), in
/// case order; a case without one takes its row from DIR/imported.h5 if it has one there.
/// Returns the number of rows. A case file that exists but is not a readable finished run, or
/// whose time series do not match in length, is left out and, if `problems` is given, named
/// there with the reason ("DIR/cases/ID.h5: ...").
std::size_t rebuild_table(const std::vector<SweepCase>& cases, const std::string& dir,
                          std::vector<std::string>* problems = nullptr);

enum class CaseState { pending, running, interrupted, finished, failed };
const char* to_string(CaseState);

struct CaseStatus {
    std::string id;
    CaseState state = CaseState::pending;
    double t = 0;       ///< simulated time reached by a running/interrupted case (s)
    double wall_s = 0;  ///< wall time of a finished case (s)
    std::string detail; ///< error of a failed case, host:pid of a running one, "imported"
};

/// What is on disk for each case (no locking: a consistent view is not needed).
std::vector<CaseStatus> sweep_status(const std::vector<SweepCase>& cases, const std::string& dir);

/// Relative cost of a case for ETAs: grains x steps ~ R_i^2 H_i sqrt(H_i) / d^3.5.
double case_cost(const sim::Settings& s);

} // namespace pilelab::calib

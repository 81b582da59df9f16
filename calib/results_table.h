// SPDX-License-Identifier: MIT
// The results table of a sweep: one row per finished case, columns named like the keys of
// `pilelab info --json` plus the case parameters (calib/README.md, "Results table"). Written as
// CSV and HDF5 (same columns), always atomically (temporary name + rename), rebuilt from the
// case run files, so it never holds a case twice or a case that did not finish. calib/analysis
// and `pilelab figures` read it back; so can anyone with a CSV reader or h5py.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "sim/run.h"
#include "sim/settings.h"

namespace pilelab::calib {

class TableError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct ResultsTable {
    struct Row {
        std::map<std::string, double> num;      ///< numeric columns (NaN = empty cell)
        std::map<std::string, std::string> str; ///< text columns
        /// A numeric column, NaN if the row has no such value.
        double get(const std::string& column) const;
        std::string text(const std::string& column) const;
    };
    /// A case's time series (from its run file): kept in the HDF5 table so the figures work
    /// without the run files (/results_table/timeseries/<case_id>).
    struct Series {
        std::vector<double> time_s, r_front_m, ke_mean_J;
        std::vector<double> contact_fraction; ///< [T, n_pairs] row-major (P_11, P_12, ...)
        std::size_t n_pairs = 0;
    };
    std::map<std::string, Series> series; ///< by case id; may be empty (CSV tables)
    std::vector<std::string> columns;     ///< in file order
    std::vector<std::string> text_columns;
    std::vector<Row> rows;
    std::string source; ///< the file it was read from

    bool has(const std::string& column) const;
    /// A numeric column over all rows.
    std::vector<double> column(const std::string& name) const;
};

/// Case parameters derived from the settings (mu_11, mu_22, mu_12, mu_w, x_2, phi_target, mu_p,
/// shape, seed, n_species) and the results of its run (the info keys, radius_0..7, P_ij).
ResultsTable::Row make_row(const std::string& case_id, const sim::Settings& s,
                           const sim::RunResult& r);

/// The standard column order for rows of up to `n_species` species.
std::vector<std::string> standard_columns(int n_species);
inline const std::vector<std::string> standard_text_columns = {"case_id", "shape"};

/// Writes `path` (CSV) atomically. Numbers as the shortest text that reads back bitwise.
void write_table_csv(const std::string& path, const ResultsTable& t);
/// Writes the group /results_table of `path` (a new file, atomically; an existing /analysis
/// group is not kept: analyze writes it again).
void write_table_h5(const std::string& path, const ResultsTable& t);
/// Reads a table from CSV or HDF5 (by content: HDF5 files start with the HDF5 signature).
ResultsTable read_table(const std::string& path);

/// Every row as the CSV text of its cells (for comparisons and printing).
std::vector<std::vector<std::string>> table_cells(const ResultsTable& t);

} // namespace pilelab::calib

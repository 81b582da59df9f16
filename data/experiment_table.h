// SPDX-License-Identifier: MIT
// Experiment tables: the lab measurements calib/ fits against, as CSV or HDF5 with the same
// columns (format: data/README.md, "Experiment tables"). A run-out table has one row per pile
// photo (or hand measurement); a tilt table has one row per cart/base pair (mean and sd over
// trials). Files are in SI units (metres) with the unit in each column name. Readers and writers
// validate every row and throw TableError naming the file, the row and the column.
// Plain C++: no sim/ types, no OpenCV.
#pragma once

#include <array>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace pilelab::data {

/// A table that cannot be read or written (message names file, row and column).
class TableError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

inline constexpr double table_nan = std::numeric_limits<double>::quiet_NaN();

/// The grain materials of the lab (physics.md 1): "glass" (Grain#1, species 1), "sand"
/// (Grain#2, species 2) and "mixture" (both, fraction_1 strictly between 0 and 1).
bool is_known_material(const std::string& material);

/// One pile: a tube of radius R_i filled to H_i, lifted, and the deposit measured.
struct RunoutRow {
    std::string id;                ///< unique within a table, e.g. "glass_H50_1"
    std::string material;          ///< glass | sand | mixture
    double fraction_1 = 1.0;       ///< number fraction of species 1 (glass): 1 = glass, 0 = sand
    std::string base_material;     ///< what the pile spread on, e.g. "PMMA" (free text, not empty)
    double R_i_m = table_nan;      ///< tube radius (m)
    double H_i_m = table_nan;      ///< initial column height (m)
    double R_inf_m = table_nan;    ///< final radius, mean of the 8 directions (m)
    double R_inf_sd_m = table_nan; ///< sample sd of the 8 radii (m); NaN = not measured
    /// Radius along 45k degrees counter-clockwise from the photo's +x axis (m); NaN = not measured.
    std::array<double, 8> r_m{table_nan, table_nan, table_nan, table_nan,
                              table_nan, table_nan, table_nan, table_nan};
    double px_per_mm = table_nan; ///< photo resolution on the table plane at the axis (px/mm)
    std::string center_source;    ///< how the axis was found: given | before | sidecar | centroid
    std::string photo;            ///< the photo, as given
    std::string source;           ///< provenance (program and version, or a publication)

    double alpha() const { return H_i_m / R_i_m; }          ///< H_i / R_i (dimensionless)
    double Rr() const { return (R_inf_m - R_i_m) / R_i_m; } ///< relative run-out (dimensionless)
};

/// One tilt-test series: a cart on grain feet of `material` sliding on `base_material`.
struct TiltRow {
    std::string id;
    std::string material;                ///< glass | sand | mixture (the cart's feet)
    std::string base_material;           ///< the plate, e.g. "P400"
    int n_trials = 0;                    ///< number of trials averaged (>= 1)
    double theta_s_deg_mean = table_nan; ///< mean sliding angle (degrees, 0 < theta < 90)
    double theta_s_deg_sd = table_nan;   ///< sample sd over trials (degrees); NaN when n_trials = 1
    double mu_mean = table_nan;          ///< mean of tan(theta_s) over trials (dimensionless)
    double mu_sd = table_nan;            ///< sample sd of tan(theta_s) (dimensionless)
    std::string source;
};

/// Throws TableError("column: problem") for a row that breaks the format's rules.
void validate(const RunoutRow& row);
void validate(const TiltRow& row);

/// Reads a table; `.h5`/`.hdf5` is HDF5, anything else CSV. Validates every row, rejects
/// duplicate ids; throws TableError naming the file, the row and the column.
std::vector<RunoutRow> read_runout_table(const std::string& path);
std::vector<TiltRow> read_tilt_table(const std::string& path);
/// Validates the rows, then writes `path` (CSV or HDF5 by extension, as the readers).
void write_runout_table(const std::string& path, const std::vector<RunoutRow>& rows);
void write_tilt_table(const std::string& path, const std::vector<TiltRow>& rows);

/// A CSV file as text cells: RFC 4180 quoting, lines starting with '#' and blank lines
/// skipped, first remaining line the header. Shared by the table readers and by tools that
/// read small CSV inputs (manifests, protractor readings).
struct CsvTable {
    std::string path;
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows; ///< each as long as the header
    std::vector<int> lines;                     ///< 1-based file line of each row
    /// Index of the column `name`, or -1.
    int column(const std::string& name) const;
};
/// Reads `path`; `has_header = false` makes every line a row (header left empty). Throws
/// TableError for an unreadable file, an unterminated quote or a row of the wrong length.
CsvTable read_csv(const std::string& path, bool has_header = true);
/// Writes a CSV file (cells quoted when needed); `comment` lines are written first with "# ".
void write_csv(const std::string& path, const std::vector<std::string>& header,
               const std::vector<std::vector<std::string>>& rows,
               const std::vector<std::string>& comment = {});

} // namespace pilelab::data

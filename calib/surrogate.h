// SPDX-License-Identifier: MIT
// The fast model of a calibration: the alpha_eff master curve (physics.md section 4). A results
// table of DEM columns (the sweep's `results.csv`, or a small design this module runs itself)
// gives points (alpha_eff, Rr) with alpha_eff = alpha / sqrt(mu_w + beta mu_p); a piecewise
// power law Rr = f(alpha_eff) with one transition is fitted to them (calib/scaling.h). A lab
// point is then predicted from its alpha and glass fraction and the friction values alone,
// in microseconds. beta is either given, or chosen to make the master curve tightest (the
// smallest rms of log Rr about the fit), or a free calibration parameter (the curve is then
// refitted for every beta).
#pragma once

#include <cstdint>
#include <limits>
#include <mutex>
#include <string>
#include <vector>

#include "calib/objective.h"
#include "calib/runner.h"
#include "calib/scaling.h"
#include "sim/run.h"

namespace pilelab::calib {

/// One DEM column of a results table (the columns the master curve needs).
struct MasterCurveRow {
    double alpha = 0, Rr = 0;
    double mu_11 = 0, mu_22 = 0;
    double mu_12 = std::numeric_limits<double>::quiet_NaN(); ///< NaN = harmonic rule
    double mu_w = 0;
    double x_2 = 0; ///< number fraction of species 2 (sand)
    std::string shape;
    double phi_i = std::numeric_limits<double>::quiet_NaN();
    std::uint64_t seed = 0;
};

/// Reads a results table (CSV; header names as `pilelab info --json` keys plus the case
/// parameters): needs alpha, Rr, mu_11, mu_22, mu_w, x_2; uses mu_12 (empty = harmonic rule),
/// shape, phi_i and seed when present; other columns are ignored. Rows whose shape differs
/// from `shape` (when not empty) are skipped, and so are rows with Rr <= 0 (columns that did
/// not spread beyond the tube; counted in `skipped`). Throws data::TableError naming the file,
/// row and column for a missing column, a bad number, alpha <= 0, a fraction outside [0, 1].
std::vector<MasterCurveRow> read_master_curve_table(const std::string& path,
                                                    const std::string& shape = "",
                                                    std::size_t* skipped = nullptr);

/// Columns written by write_results_table (the sweep's names).
std::vector<std::string> results_table_header();
/// One results row of a DEM column: the `pilelab info --json` keys of the result and the
/// case parameters mu_11, mu_22, mu_12, mu_w, x_2, phi_i, shape, seed.
std::vector<std::string> results_table_row(const sim::Settings& s, const sim::RunResult& r);
/// Writes the rows as a results table (CSV) readable by read_master_curve_table.
void write_results_table(const std::string& path, const std::vector<std::vector<std::string>>& rows,
                         const std::string& comment);

/// alpha_eff of a row or a lab point.
double row_alpha_eff(const MasterCurveRow& r, double beta);
double point_alpha_eff(double alpha, double fraction_1, const ParamValues& v);

struct SurrogateOptions {
    /// of the power law: 0, 1 (physics.md: one) or -1 = auto (the lower BIC of 0 and 1; a few
    /// noisy design points rarely justify a transition)
    int transitions = -1;
    /// beta of alpha_eff; NaN = choose the beta that makes the master curve tightest
    double beta = std::numeric_limits<double>::quiet_NaN();
    double beta_lower = 0.25, beta_upper = 8.0; ///< search range when beta is chosen
    int bootstrap = 100;                        ///< resamples for the fit's standard errors
    void validate() const;
};

/// The master curve and how it was made.
class Surrogate {
public:
    Surrogate() = default;
    Surrogate(std::vector<MasterCurveRow> rows, const SurrogateOptions& o, std::string source);

    /// Rr of a lab point (alpha, glass fraction) at the values; the curve is refitted when
    /// v.beta differs from the fitted beta (beta as a free parameter). Thread-safe.
    double predict(double alpha, double fraction_1, const ParamValues& v) const;
    /// The fitted curve Rr = f(alpha_eff) at the surrogate's own beta.
    const PowerLawFit& curve() const { return fit_; }
    double beta() const { return beta_; } ///< fitted or given beta
    bool beta_fitted() const { return beta_chosen_; }
    std::size_t rows() const { return rows_.size(); }
    const std::vector<MasterCurveRow>& table() const { return rows_; }
    const std::string& source() const { return source_; }
    /// Range of alpha_eff covered by the table at the surrogate's beta.
    double alpha_eff_min() const { return aeff_lo_; }
    double alpha_eff_max() const { return aeff_hi_; }

private:
    PowerLawFit fit_at(double beta) const;
    int choose_transitions(double beta) const;
    int transitions_ = 1;
    std::vector<MasterCurveRow> rows_;
    SurrogateOptions opt_;
    std::string source_;
    PowerLawFit fit_;
    double beta_ = 2.0;
    bool beta_chosen_ = false;
    double aeff_lo_ = 0, aeff_hi_ = 0;
    // refit cache for a free beta
    mutable std::mutex mu_;
    mutable double cached_beta_ = std::numeric_limits<double>::quiet_NaN();
    mutable PowerLawFit cached_fit_;
};

/// A small design of DEM columns for the master curve when no results table is given: n
/// columns with friction values drawn by Latin hypercube within the bounds of the free
/// parameters (others fixed), alpha log-uniform over [alpha_min, alpha_max] (stratified), glass
/// fractions cycled over `fractions`. Returns the settings of each column (run them with
/// run_cases: cached like every other DEM evaluation).
struct DesignSpec {
    int points = 16;
    double alpha_min = 0.5, alpha_max = 4.0;
    std::vector<double> fractions{1.0, 0.0}; ///< glass fractions of the design columns
    std::uint64_t seed = 1;
};
std::vector<sim::Settings> design_cases(const DesignSpec& d, const sim::Settings& base,
                                        const ParamValues& fixed,
                                        const std::vector<ParameterSpec>& free, double radius_m);
/// The master-curve rows of finished design cases (failed ones skipped).
std::vector<MasterCurveRow> rows_from_cases(const std::vector<sim::Settings>& cases,
                                            const std::vector<CaseOutcome>& out);

} // namespace pilelab::calib

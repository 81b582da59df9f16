// SPDX-License-Identifier: MIT
// The paper's analysis of a sweep's results table (physics.md 4): the effective aspect ratio of
// each case from the mixture theory, the piecewise power laws with fitted transitions and
// bootstrap uncertainties (run-out and cone volume vs alpha_eff, deposit height vs alpha, halt
// and peak-energy times vs alpha_eff^0.5), a refit of beta by the collapse of all cases onto one
// curve, the test of the phi_i^0.5 packing correction, and the measured contact-type fractions
// against the well-mixed theory.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "calib/results_table.h"
#include "calib/scaling.h"

namespace pilelab::calib {

struct AnalysisOptions {
    double beta = 2.0;      ///< beta of alpha_eff for the fitted laws (physics.md 4)
    int bootstrap = 200;    ///< resamples for the standard errors (laws and beta)
    std::uint64_t seed = 1; ///< bootstrap seed
    bool refit_beta = true;
    double beta_min = 0.05, beta_max = 20.0; ///< search interval of the beta refit
    /// Leave out columns lower than this many mean grain diameters (H_i / d_mean; 0 = keep all):
    /// a column one or two grains high does not flow as a continuum.
    double min_height_d = 0;
};

/// One scaling law fitted to the cases.
struct LawFit {
    std::string name; ///< e.g. "Rr_vs_alpha_eff"
    std::string x, y; ///< what was fitted: y(x)
    int transitions = 1;
    PowerLawFit fit;
    std::string error; ///< why it could not be fitted ("" = fitted)
    std::vector<double> xs, ys;
    std::vector<std::string> ids; ///< case of each point
};

/// Per-case quantities derived from the table.
struct CaseDerived {
    std::string case_id;
    double alpha = 0, x_2 = 0, mu_11 = 0, mu_22 = 0, mu_12 = 0, mu_w = 0, mu_p = 0, phi_i = 0;
    double alpha_eff = 0;     ///< with AnalysisOptions::beta
    double alpha_eff_phi = 0; ///< sqrt(phi_i) alpha_eff
    double Rr = 0, V_ratio = 0, H_ratio = 0, T_max = 0, T_f = 0;
    std::vector<double> P, P_theory; ///< final contact-type fractions and the well-mixed theory
};

struct BetaFit {
    double beta = 0;        ///< minimiser of the collapse rms
    double se = 0;          ///< bootstrap standard error (half the 16-84 % range)
    double lo = 0, hi = 0;  ///< bootstrap 16th and 84th percentiles
    double rms = 0;         ///< rms log residual of the single Rr(alpha_eff) fit at beta
    double rms_default = 0; ///< the same at AnalysisOptions::beta
    int bootstrap = 0;
    bool at_bound = false; ///< the minimum sits at the edge of the search interval
    std::string note;
    std::vector<double> profile_beta, profile_rms; ///< the objective on a grid
};

struct PhiTest {
    double rms_without = 0, rms_with = 0; ///< Rr vs alpha_eff, vs sqrt(phi_i) alpha_eff
    double phi_min = 0, phi_max = 0;
    std::size_t n = 0;
    std::string verdict;
};

struct ContactCheck {
    std::size_t cases = 0;   ///< mixtures compared
    double mean_abs_dev = 0; ///< mean |P_ij - P_ij theory| over cases and pairs
    double max_abs_dev = 0;
    std::string worst_case;
};

struct Analysis {
    AnalysisOptions options;
    std::vector<CaseDerived> cases;
    std::vector<LawFit> laws;
    BetaFit beta;
    PhiTest phi;
    ContactCheck contacts;
    std::vector<std::string> notes; ///< cases left out and why, other remarks
    std::string source;
};

/// Runs the analysis. Throws TableError if the table lacks a required column (named).
Analysis analyze(const ResultsTable& t, const AnalysisOptions& o = {});

/// The rms log residual of a one-transition fit of Rr vs alpha_eff(beta) over the cases (the
/// collapse objective of the beta refit). Cases given by their alpha, mu_w, mu_p and Rr.
double collapse_rms(const std::vector<double>& alpha, const std::vector<double>& mu_w,
                    const std::vector<double>& mu_p, const std::vector<double>& Rr, double beta);

/// Minimises collapse_rms over beta in [lo, hi] (log-spaced scan + golden section).
double fit_beta(const std::vector<double>& alpha, const std::vector<double>& mu_w,
                const std::vector<double>& mu_p, const std::vector<double>& Rr, double lo,
                double hi, bool* at_bound = nullptr);

/// A printable report: the laws table, beta, phi test, contact check.
std::string analysis_text(const Analysis& a);
/// One JSON object with everything in analysis_text (numbers SI / dimensionless).
std::string analysis_json(const Analysis& a);
/// The laws as CSV rows (one row per law; breaks/exponents/prefactors numbered).
void write_analysis_csv(const std::string& path, const Analysis& a);
/// Per-case derived quantities as CSV.
void write_cases_csv(const std::string& path, const Analysis& a);
/// Writes /analysis into an existing results .h5 (atomically: copy, write, rename).
void write_analysis_h5(const std::string& results_h5, const Analysis& a);

} // namespace pilelab::calib

// SPDX-License-Identifier: MIT
// Calibration of DEM friction against lab run-out curves (physics.md section 5), in two
// fidelities:
//  1. surrogate stage: a global NLopt search (default GN_CRS2_LM) on the alpha_eff master curve
//     (calib/surrogate.h), polished with LN_BOBYQA; microseconds per evaluation. Uncertainty:
//     Gauss-Newton curvature of chi^2 (J^T W J + prior precision, J by central differences)
//     and a bootstrap over the data points.
//  2. DEM stage: NLopt (default GN_CRS2_LM, small budget) in a box around the surrogate optimum;
//     each evaluation runs every (point x seed) column concurrently through the cached runner.
//     The estimate is the minimum of chi^2 over a response surface fitted to all DEM
//     evaluations (each point's Rr linear, or quadratic when there are enough evaluations, in
//     the parameters): it averages the DEM noise that makes the best single evaluation a lucky
//     draw. Uncertainty: Gauss-Newton curvature of that chi^2 with the data variance plus the
//     response surface's own prediction variance (which measures the DEM noise).
// NLopt is serial; parallelism is inside an evaluation. A stochastic algorithm is seeded
// (nlopt::srand), the DEM is deterministic and every column is cached, so a rerun after a kill
// retraces the same path with cache hits and continues where it stopped.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "calib/dem_model.h"
#include "calib/objective.h"
#include "calib/surrogate.h"

namespace pilelab::calib {

struct OptimizerSettings {
    std::string algorithm = "GN_CRS2_LM"; ///< NLopt name without the prefix NLOPT_
    int max_evals = 40;                   ///< evaluation budget (the primary stop)
    int population = 0;                   ///< 0 = NLopt's default (CRS2: 10 (n + 1))
    double xtol_rel = 0;                  ///< 0 = off
    double ftol_abs = 0;                  ///< 0 = off
    double stopval = -std::numeric_limits<double>::infinity(); ///< stop when chi^2 <= this
    double max_time_s = 0;                                     ///< 0 = off
    std::uint64_t seed = 1;                                    ///< nlopt::srand
    /// Throws CalibrationError naming `prefix`.key.
    void validate(const std::string& prefix) const;
};

/// The names of the NLopt algorithms usable here (derivative-free, bound-constrained).
std::string nlopt_algorithm_names();

/// The best point an NLopt search evaluated.
struct OptimizerResult {
    std::vector<double> x;
    double f = std::numeric_limits<double>::infinity();
    int evals = 0;
    std::string reason; ///< why it stopped ("evaluation budget used", "stopval reached", ...)
};

/// Minimises f over the box [lo, hi] from x0 (clamped into the box) with the settings'
/// algorithm, budget, stopping rules and seed (nlopt::srand before the search; the local
/// algorithms start with steps of initial_step_fraction (hi - lo)). An exception thrown by f
/// stops the search and is rethrown unchanged. Throws CalibrationError naming `key` when NLopt
/// refuses the settings.
OptimizerResult minimize(const OptimizerSettings& o, const std::string& key,
                         const std::vector<double>& lo, const std::vector<double>& hi,
                         std::vector<double> x0,
                         const std::function<double(const std::vector<double>&)>& f,
                         double initial_step_fraction = 0.25);

struct CalibrationSettings {
    std::vector<ParameterSpec> free; ///< the free parameters
    ParamValues fixed;               ///< values of the other parameters (and the free ones' start)
    std::vector<DataPoint> data;

    bool use_surrogate = true;
    OptimizerSettings surrogate_opt{"GN_CRS2_LM", 4000};
    int bootstrap = 200; ///< surrogate stage: resamples of the data points (0 = none)

    bool use_dem = true;
    DemModel model;
    OptimizerSettings dem_opt{"GN_CRS2_LM", 40};
    /// DEM box: the surrogate optimum +- box_fraction (upper - lower) (clipped to the bounds);
    /// the whole bounds for parameters the surrogate does not know or without a surrogate stage.
    double box_fraction = 0.15;

    void validate() const; ///< throws CalibrationError naming the key
};

/// One objective evaluation.
struct Evaluation {
    std::string stage;     ///< "surrogate" or "dem"
    int index = 0;         ///< 1-based within the stage
    std::vector<double> x; ///< the stage's parameters (StageResult::params)
    double chi2 = 0, chi2_data = 0, chi2_prior = 0;
    std::vector<double> Rr, Rr_sd;        ///< model Rr per data point (NaN: not evaluated); seed sd
    std::size_t computed = 0, cached = 0; ///< DEM columns run / read from the cache
    double wall_s = 0;
};

/// A point estimate with its uncertainty.
struct Estimate {
    std::vector<double> x, sd; ///< sd: 1-sigma; infinite = not identified by the data
    std::vector<std::vector<double>> cov;
    double chi2 = std::numeric_limits<double>::quiet_NaN(); ///< objective at x (model used)
    std::vector<double> Rr;                                 ///< model Rr at x per data point
    std::vector<double> boot_sd; ///< surrogate stage: bootstrap sd (empty if not done)
    int boot_samples = 0;
    std::string method; ///< how x and sd were obtained
    std::vector<std::string> warnings;
};

struct StageResult {
    std::string stage;
    std::vector<Param> params; ///< the parameters this stage varied
    std::vector<double> lower, upper, start;
    std::vector<double> best_x; ///< best evaluated point
    double best_chi2 = std::numeric_limits<double>::infinity();
    int evals = 0;
    std::string stop_reason;
    Estimate estimate;
    double wall_s = 0;
    std::size_t computed = 0, cached = 0;
    /// DEM stage: rms scatter of each fit point's Rr about the response surface (the DEM
    /// noise of a seed-averaged evaluation); NaN where unknown.
    std::vector<double> dem_noise;
};

struct StageProgress {
    std::string stage;
    int eval = 0, max_evals = 0;
    std::size_t cases_done = 0, cases_total = 0; ///< in the running evaluation
    std::size_t computed = 0, cached = 0;        ///< DEM columns so far in the stage
    double wall_s = 0, eta_s = std::numeric_limits<double>::quiet_NaN();
    double best_chi2 = std::numeric_limits<double>::infinity();
};

struct CalibrationHooks {
    std::function<void(const StageProgress&)> progress;
    std::function<bool()> stop_requested;
    std::function<void(const Evaluation&)> evaluated;
    std::function<void(const std::string&)> log; ///< stage messages
};

struct CalibrationResult {
    std::vector<StageResult> stages;
    std::vector<Evaluation> evaluations;
    std::vector<double> x, sd;     ///< every free parameter, in CalibrationSettings::free order
    std::vector<std::string> from; ///< which stage estimated each parameter
    ParamValues values;            ///< every parameter at the estimate
    double chi2 = std::numeric_limits<double>::quiet_NaN();
    std::size_t dem_computed = 0, dem_cached = 0;
    int evals_total() const;
};

/// Runs the stages. `surrogate` may be null (then only the DEM stage runs). Throws
/// CalibrationInterrupted on a stop request and CalibrationError for a failing column or bad
/// settings.
CalibrationResult calibrate(const CalibrationSettings& s, const Surrogate* surrogate,
                            const CalibrationHooks& h = {});

/// Predictions at one parameter point for a set of (alpha, glass fraction) pairs.
struct CurvePoint {
    double alpha = 0, fraction_1 = 1;
    double Rr_dem = std::numeric_limits<double>::quiet_NaN();    ///< mean over seeds
    double Rr_dem_sd = std::numeric_limits<double>::quiet_NaN(); ///< seed scatter
    std::vector<double> Rr_seed;
    double Rr_surrogate = std::numeric_limits<double>::quiet_NaN();
    /// The parameters' uncertainty carried to Rr through the surrogate's sensitivities (NaN
    /// without a surrogate).
    double Rr_param_sd = std::numeric_limits<double>::quiet_NaN();
    sim::RunResult first_seed; ///< the first seed's full result (DEM)
};
std::vector<CurvePoint> predict_curves(const CalibrationSettings& s, const Surrogate* surrogate,
                                       const CalibrationResult& r,
                                       const std::vector<std::pair<double, double>>& points,
                                       bool dem, const CalibrationHooks& h = {},
                                       std::size_t* dem_computed = nullptr,
                                       std::size_t* dem_cached = nullptr);

} // namespace pilelab::calib

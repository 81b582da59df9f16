// SPDX-License-Identifier: MIT
// Piecewise power laws y = c_k x^{b_k} with fitted transition points (physics.md 4: run-out and
// cone volume vs alpha_eff with one transition, deposit height vs alpha with two), fitted as
// continuous piecewise-linear functions in log-log space: log y = a + b_0 l + sum_k (b_k -
// b_{k-1}) max(l - l_k, 0), l = log x. For each set of transitions the coefficients are a linear
// least-squares problem (Eigen); the transitions are found by a grid search over the data and a
// golden-section refinement; each segment needs min_points_per_segment distinct x values.
// Uncertainties by bootstrap (resampling the points): half the 16-84 % range of the replicates.
#pragma once

#include <cstdint>
#include <vector>

namespace pilelab::calib {

struct PowerLawFit {
    std::vector<double> breaks;     ///< transition points x_k (same unit as x), ascending
    std::vector<double> exponents;  ///< b_0 .. b_K, one per segment
    std::vector<double> prefactors; ///< c_k of each segment: y = c_k x^{b_k} there
    double rms_log = 0;             ///< rms residual of log y (natural log)
    std::size_t n = 0;              ///< points used
    // bootstrap standard errors: half the 16-84 % range of the replicates (empty without)
    std::vector<double> breaks_se, exponents_se, prefactors_se;
    int bootstrap = 0; ///< resamples used

    /// y at x.
    double operator()(double x) const;
};

struct PowerLawOptions {
    int transitions = 1;    ///< number of transition points (0, 1 or 2)
    int bootstrap = 200;    ///< resamples for the standard errors (0 = none)
    std::uint64_t seed = 1; ///< bootstrap resampling seed
    int min_points_per_segment = 2;
};

/// Fits y(x) > 0 at x > 0. Throws std::invalid_argument for too few or non-positive points.
PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y,
                          const PowerLawOptions& o = {});

} // namespace pilelab::calib

// SPDX-License-Identifier: MIT
// The calibration problem of physics.md section 5, independent of how Rr is modelled: the
// parameters (mu_11, mu_22, mu_12, mu_w per species, restitution, mu_roll, beta), the lab data
// points (relative run-out Rr with an uncertainty, from a run-out table) and the objective, a
// weighted least squares of Rr plus Gaussian prior penalties (e.g. mu_w from tilt tests).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "data/experiment_table.h"
#include "sim/settings.h"

namespace pilelab::calib {

/// A calibration input that makes no sense (message names the setting or the data row).
class CalibrationError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Parameters a calibration can vary. Species 1 is glass (Grain#1), species 2 sand (Grain#2).
enum class Param {
    mu_11,       ///< glass-glass friction (-)
    mu_22,       ///< sand-sand friction (-)
    mu_12,       ///< glass-sand friction (-); when not free: the friction rule (harmonic)
    mu_w,        ///< base friction of both species (-)
    mu_w_1,      ///< base friction of glass (-)
    mu_w_2,      ///< base friction of sand (-)
    restitution, ///< normal restitution e (-); DEM only (the surrogate does not depend on it)
    mu_roll,     ///< rolling friction (contact.rolling = "epsd"); DEM only
    beta         ///< the weight of mu_p in alpha_eff; surrogate only
};
const char* to_string(Param p);
/// The parameter named `name` ("mu_11", ...), or nothing.
std::optional<Param> param_from_string(const std::string& name);
/// All parameter names, for messages.
std::string param_names();
/// True if the DEM columns depend on p (all but beta).
bool affects_dem(Param p);
/// True if the surrogate (alpha_eff master curve) depends on p.
bool affects_surrogate(Param p);

/// Every parameter's value at one point of the search (free and fixed alike).
struct ParamValues {
    double mu_11 = 0.4, mu_22 = 0.4;
    double mu_12 = std::numeric_limits<double>::quiet_NaN(); ///< NaN = from `rule`
    sim::FrictionRule rule = sim::FrictionRule::harmonic;
    double mu_w_1 = 0.4, mu_w_2 = 0.4;
    double restitution = 0.1, mu_roll = 0.0;
    double beta = 2.0;

    double get(Param p) const;   ///< mu_w: the mean of mu_w_1 and mu_w_2
    void set(Param p, double v); ///< mu_w sets both species
    /// mu_12 in effect: the explicit value, else the rule applied to mu_11 and mu_22.
    double mu_12_effective() const;
};

/// The values a base configuration holds (species 1 and 2, friction rule, explicit mu_12,
/// restitution, mu_roll). Throws CalibrationError unless it has exactly two species.
ParamValues values_from_settings(const sim::Settings& base);
/// Writes the values into settings (species 1 and 2 friction and mu_base, an explicit mu_12
/// pair when mu_12 is finite, restitution, mu_roll).
void apply_values(sim::Settings& s, const ParamValues& v);

/// One free parameter: bounds, start and an optional Gaussian prior.
struct ParameterSpec {
    Param which = Param::mu_11;
    double lower = 0.05, upper = 0.8;
    double start = std::numeric_limits<double>::quiet_NaN();      ///< NaN = middle of the bounds
    double prior_mean = std::numeric_limits<double>::quiet_NaN(); ///< NaN = no prior
    double prior_sd = std::numeric_limits<double>::quiet_NaN();
    std::string prior_source; ///< where the prior came from, for the report

    bool has_prior() const { return std::isfinite(prior_mean) && prior_sd > 0; }
    double start_value() const { return std::isfinite(start) ? start : 0.5 * (lower + upper); }
    /// Throws CalibrationError naming `key` (e.g. "parameters.mu_11").
    void validate(const std::string& key) const;
};

/// A Gaussian prior from a tilt table: the row of `material` on `base_material`; mean and sd
/// of mu (sd floored at `sd_floor`). Throws CalibrationError naming the file when absent.
ParameterSpec tilt_prior(ParameterSpec p, const std::vector<data::TiltRow>& tilt,
                         const std::string& tilt_path, const std::string& material,
                         const std::string& base_material, double sd_floor = 0.005);

/// How the measurement uncertainty of R_inf is set.
enum class SigmaRule {
    sd,         ///< the sample sd of the 8 radii (the pile's own spread), at least the floor
    sd_of_mean, ///< that sd / sqrt(8), at least the floor
    floor       ///< the floor only
};

/// One lab point: Rr at alpha for a mixture of glass fraction fraction_1.
struct DataPoint {
    std::string id, material;
    double fraction_1 = 1; ///< number fraction of glass (species 1)
    double R_i_m = 0, H_i_m = 0;
    double alpha = 0, Rr = 0;
    double sigma_Rr = 0; ///< 1-sigma uncertainty of Rr (-)
    std::string sigma_source;
    bool in_fit = true; ///< false: predicted and compared only (mixtures with mixtures = predict)
};

struct DataOptions {
    double sigma_floor_m = 0.001; ///< smallest uncertainty of R_inf (m)
    SigmaRule sigma = SigmaRule::sd;
    bool fit_mixtures = false;          ///< false: mixtures are predicted, not fitted
    std::vector<std::string> materials; ///< rows of these materials only (empty = all)
    std::string base_material;          ///< rows on this base only (empty = all)
    void validate() const;
};

/// Data points from run-out table rows (in table order). Throws CalibrationError naming the
/// file and row when nothing is left to fit, or a row's uncertainty cannot be set.
std::vector<DataPoint> make_data_points(const std::vector<data::RunoutRow>& rows,
                                        const DataOptions& o, const std::string& path);

/// chi^2 = sum over points in the fit of ((Rr_model - Rr) / sigma)^2 (model NaN = failure).
double data_chi2(const std::vector<DataPoint>& pts, const std::vector<double>& Rr_model);
/// Sum of ((x - mean) / sd)^2 over the free parameters with priors.
double prior_chi2(const std::vector<ParameterSpec>& free, const std::vector<double>& x);
/// Number of points in the fit.
std::size_t fit_points(const std::vector<DataPoint>& pts);

/// Parameter vector -> all values: the fixed values with the free ones replaced.
ParamValues values_at(const ParamValues& fixed, const std::vector<ParameterSpec>& free,
                      const std::vector<double>& x);

} // namespace pilelab::calib

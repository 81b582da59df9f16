// SPDX-License-Identifier: MIT
// The expensive model of a calibration: DEM columns (sim::run_column through calib::run_cases,
// so every column is cached on disk by its canonical settings and a killed calibration resumes
// where it stopped). A lab point (alpha, glass fraction) becomes one column per seed with the
// base configuration's grains, contact law and base, the tube radius of the lab (or a fixed
// model radius for a reduced model) and H_i = alpha R_i; Rr is averaged over the seeds.
#pragma once

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/objective.h"
#include "calib/runner.h"
#include "sim/settings.h"

namespace pilelab::calib {

/// A calibration stopped by the user (Ctrl-C): finished columns are in the cache.
class CalibrationInterrupted : public std::runtime_error {
public:
    CalibrationInterrupted() : std::runtime_error("interrupted") {}
};

struct DemModel {
    sim::Settings base; ///< grains, contact law, base, time; species 1 = glass, 2 = sand
    /// Tube radius of every model column (m); NaN = each lab point's own R_i.
    double radius_m = std::numeric_limits<double>::quiet_NaN();
    int seeds = 2;          ///< columns per point, seeds seed, seed + 1, ...
    std::uint64_t seed = 1; ///< first seed
    RunnerOptions runner;   ///< cache_dir, parallel, threads_per_case (progress: set per call)
    /// Throws CalibrationError naming the key (model.*) for a setting out of range.
    void validate() const;
};

/// The geometry and mixture of one model column.
struct ModelColumn {
    double R_i_m = 0, H_i_m = 0;
    double fraction_1 = 1; ///< glass number fraction
    bool operator==(const ModelColumn&) const = default;
};

/// The model column of a lab point (lab or model radius, H_i = alpha R_i).
ModelColumn model_column(const DemModel& m, const DataPoint& p);

/// Settings of one column: the base with the values, the column's radius, height and fractions.
/// A pure column (fraction 0 or 1) gets the absent species' friction copied from the present
/// one and no explicit mu_12, so its settings (and its cache key) do not depend on parameters
/// that cannot change it.
sim::Settings column_settings(const sim::Settings& base, const ModelColumn& c, const ParamValues& v,
                              std::uint64_t seed);

/// Rr of model columns at one parameter point: mean and sample sd over the seeds.
struct DemPrediction {
    std::vector<double> Rr_mean, Rr_sd; ///< per column (sd NaN for one seed)
    std::vector<std::vector<double>> Rr_seed;
    std::vector<sim::RunResult> first_seed; ///< full results of the first seed, per column
    std::size_t computed = 0, cached = 0;   ///< columns run now / read from the cache
    std::vector<std::string> warnings;      ///< columns that did not halt, large overlaps
};

/// Runs every column x seed concurrently (cached). `progress` and `stop` are passed to
/// run_cases. Throws CalibrationInterrupted when stopped and CalibrationError naming the column
/// when one fails.
DemPrediction predict_dem(const DemModel& m, const std::vector<ModelColumn>& cols,
                          const ParamValues& v,
                          const std::function<void(const RunnerProgress&)>& progress = {},
                          const std::function<bool()>& stop = {});

} // namespace pilelab::calib

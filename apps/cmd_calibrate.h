// SPDX-License-Identifier: MIT
// pilelab calibrate, shared between its two source files: the parsed calibration file (a
// CalibJob) and what a run produced (a CalibOutcome), for the report, the plot and --json.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "calib/calibrate.h"
#include "calib/surrogate.h"
#include "data/experiment_table.h"

namespace pilelab::apps {

struct CalibJob {
    std::string path;    ///< the calibration file
    std::string out_dir; ///< -o or output.dir
    calib::CalibrationSettings settings;

    // [experiment]
    std::string runout_path, tilt_path, base_material;
    double lab_grain_diameter_m = 0.002;
    std::vector<data::RunoutRow> rows;
    std::vector<data::TiltRow> tilt;

    // [model]: the base configuration as TOML (for calibrated.toml) and where it came from
    toml::table base_table;
    std::string base_origin;

    // [surrogate]
    std::string surrogate_table = "design"; ///< "design" or a results table path
    std::string surrogate_shape;
    calib::SurrogateOptions surrogate_options;
    calib::DesignSpec design;

    // [prediction]
    bool predict_dem = true;
    std::vector<double> pred_alphas, pred_fractions;
    double simulate_alpha = std::numeric_limits<double>::quiet_NaN();
    double simulate_fraction = std::numeric_limits<double>::quiet_NaN();

    bool plot = true;
};

/// Reads and checks a calibration file (keys: calib/README.md, "Calibration"); `overrides` are
/// --set key=value. Throws ConfigError naming the file, line and key, InputError for bad data.
CalibJob load_calib_file(const std::string& path, const std::vector<std::string>& overrides);

struct CalibOutcome {
    calib::CalibrationResult result;
    const calib::Surrogate* surrogate = nullptr;
    std::string surrogate_written; ///< design table written, if any
    std::size_t design_computed = 0, design_cached = 0;
    std::size_t prediction_computed = 0, prediction_cached = 0; ///< DEM columns at the estimate
    std::vector<calib::CurvePoint> at_data; ///< model at every data point (alpha, fraction)
    std::vector<calib::CurvePoint> curves;  ///< prediction curves
    std::string calibrated_toml;            ///< path of calibrated.toml
    double wall_s = 0, surrogate_build_s = 0, prediction_s = 0;
    std::vector<std::string> notes;
};

/// Files of a run: report.md, report.json, calibration.png (when plotting), in job.out_dir.
void write_calib_report(const CalibJob& job, const CalibOutcome& out);
void write_calib_plot(const CalibJob& job, const CalibOutcome& out, const std::string& png);
/// The --json summary: best parameters, uncertainties, objective, evaluations, files.
std::string calib_summary_json(const CalibJob& job, const CalibOutcome& out);
/// R_i / d of the lab and of the model (for the report).
double model_ratio(const CalibJob& job);
double lab_ratio(const CalibJob& job);

} // namespace pilelab::apps

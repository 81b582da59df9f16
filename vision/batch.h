// SPDX-License-Identifier: MIT
// Batch measurement: a manifest (CSV, one photo per row) -> PileMeasurements -> the run-out
// experiment table of data/ (metres). Also the small text forms of the scale and axis options
// ("3:40", "7x5:20", "X1,Y1,X2,Y2:MM", "X,Y"), shared by the command line and the manifest.
#pragma once

#include <string>
#include <vector>

#include "data/experiment_table.h"
#include "vision/pile.h"

namespace pilelab::vision {

/// "ID:SIZE_MM" -> marker spec.
ScaleSpec parse_marker_option(const std::string& text);
/// "COLSxROWS:SQUARE_MM" (inner corners) -> checkerboard spec.
ScaleSpec parse_checkerboard_option(const std::string& text);
/// "X1,Y1,X2,Y2:MM" -> known length; with `tube_points`, "X1,Y1,X2,Y2" (ends of a tube
/// diameter, `diameter_mm` apart; their midpoint is the axis).
ScaleSpec parse_length_option(const std::string& text, bool tube_points, double diameter_mm);
/// "X,Y" (px).
cv::Point2d parse_point_option(const std::string& text, const std::string& option);

/// Material column: "glass", "sand", "mixture:F" or a glass:sand ratio ("1:1", "glass:sand=7:3",
/// mass ratio taken as number ratio: equal grain sizes and near-equal densities), or the number
/// fraction of glass in [0, 1]. Sets material (glass|sand|mixture) and fraction_1.
void parse_material(const std::string& text, std::string* material, double* fraction_1);

struct ManifestRow {
    int line = 0;              ///< line in the manifest
    std::string id;            ///< table id (default: the photo's file name without extension)
    std::string material;      ///< glass | sand | mixture
    double fraction_1 = 1;     ///< number fraction of glass
    std::string base_material; ///< default: the --base-material given
    PileSettings settings;     ///< defaults with the row's options applied (paths resolved)
    std::string photo;         ///< path, resolved against the manifest's folder
};

/// Reads a manifest (columns: vision/README.md, "Batch mode"); `defaults` supply every option a
/// row leaves empty. Throws VisionError naming the file, line and column.
std::vector<ManifestRow> read_manifest(const std::string& path, const PileSettings& defaults,
                                       const std::string& default_base_material);

/// The experiment-table row of a measurement (mm -> m). Needs R_i and H_i (> 0).
data::RunoutRow to_runout_row(const PileMeasurement& m, const std::string& id,
                              const std::string& material, double fraction_1,
                              const std::string& base_material, const std::string& source);

} // namespace pilelab::vision

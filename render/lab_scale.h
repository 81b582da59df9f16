// SPDX-License-Identifier: MIT
// The lab view's calibration, written beside each lab PNG as JSON (out.png -> out.json). vision/
// reads this file to measure a rendered pile like a lab photo, so the key names are a contract:
//   view, px_per_mm, center_px [x, y], image_size [w, h], R_i_mm, source, frame, time_s
// Pixel coordinates: origin at the top-left corner, x right, y down, the centre of pixel (i, j)
// at (i, j). World (x, y) in mm maps to (center_px[0] + px_per_mm x, center_px[1] - px_per_mm y).
#pragma once

#include <string>

#include "render/camera.h"
#include "render/overlay.h"

namespace pilelab::render {

struct LabScale {
    double px_per_mm = 0;
    double center_px[2] = {0, 0}; ///< image position of the tube axis (px)
    int image_size[2] = {0, 0};   ///< width, height (px)
    double R_i_mm = 0;            ///< tube radius (mm; NaN if the run file has none)
    double z_ref_mm = 0;          ///< base level (mm)
    std::string source;           ///< run file
    std::size_t frame = 0;        ///< snapshot index
    double time_s = 0;            ///< simulated time (s)
    Rgb background;               ///< plain background colour
    ScaleBar bar;                 ///< the scale marker drawn in the picture
};

/// The scale of a lab-view camera (orthographic, top-down, centred on the axis).
LabScale lab_scale(const Camera& cam);
std::string to_json(const LabScale& s);
/// out.png -> out.json
std::string json_path_for(const std::string& png_path);

} // namespace pilelab::render

// SPDX-License-Identifier: MIT
// The JSON sidecar pilelab's renderer writes next to a top-down picture of a simulated pile:
//   {"view":"lab","px_per_mm":4.0,"center_px":[812.5,640.0],"image_size":[1600,1280],
//    "R_i_mm":23.0, ...}
// center_px is in image pixels (origin top-left, x right, y down); other keys are ignored.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace pilelab::vision {

struct RenderSidecar {
    std::string path;
    std::string view;      ///< must be "lab" (top-down, plain background)
    double px_per_mm = 0;  ///< image resolution on the base plane (px/mm)
    cv::Point2d center_px; ///< column axis in the image (px)
    cv::Size image_size;   ///< size of the picture it describes (px)
    double R_i_mm = 0;     ///< tube radius (mm); 0 when absent
};

/// Reads and checks a sidecar; throws VisionError naming the file and the key.
RenderSidecar read_render_sidecar(const std::string& path);

} // namespace pilelab::vision

// SPDX-License-Identifier: MIT
// 2D annotations drawn on the read-back image with OpenCV: the scale bar and the time label.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "render/camera.h"

namespace pilelab::render {

/// A scale bar in image pixels (x right, y down; pixel centres at integers).
struct ScaleBar {
    double length_m = 0;      ///< world length the bar stands for (m)
    double length_px = 0;     ///< its length on the image (px)
    cv::Point2d p0_px, p1_px; ///< left and right ends
    std::string label;        ///< "10 mm" (perspective: "10 mm at the axis")
};

/// The largest 1-2-5 length (m) not above `target_m`.
double nice_length(double target_m);

/// A bar of about a fifth of the picture width in the bottom-left corner. For a perspective
/// camera its length holds at the depth of the look-at point (the tube axis).
ScaleBar make_scale_bar(const Camera& cam);

/// Draws the bar with end ticks and its label; `bgr` is the ink colour. The backdrop (a
/// translucent box of the opposite brightness) keeps it readable over grains.
void draw_scale_bar(cv::Mat& io_image, const ScaleBar& bar, const cv::Scalar& bgr,
                    bool with_backdrop);
/// Draws "t = 0.120 s" in the top-left corner.
void draw_time_label(cv::Mat& io_image, double time_s, const cv::Scalar& bgr);

} // namespace pilelab::render

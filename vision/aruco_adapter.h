// SPDX-License-Identifier: MIT
// The one place that calls OpenCV's ArUco module. OpenCV 4.6 (Debian 12) has the old API
// (cv::aruco::detectMarkers, drawMarker); 4.7 moved it to objdetect (ArucoDetector,
// generateImageMarker). Porting means changing aruco_adapter.cpp only.
#pragma once

#include <array>
#include <vector>

#include <opencv2/core.hpp>

namespace pilelab::vision {

/// A detected DICT_4X4_50 marker: its id and the outer corners of its black square in image
/// pixels, in the dictionary's order (top-left, top-right, bottom-right, bottom-left of the
/// printed marker), refined to sub-pixel accuracy by OpenCV.
struct MarkerDetection {
    int id = -1;
    std::array<cv::Point2f, 4> corners;
};

/// Detects DICT_4X4_50 markers in an 8-bit grey image.
std::vector<MarkerDetection> detect_aruco_markers(const cv::Mat& gray);

/// The DICT_4X4_50 marker `id` as an 8-bit image of side `side_px` (includes the one-module
/// black border, no white margin).
cv::Mat draw_aruco_marker(int id, int side_px);

/// Number of markers in the dictionary (valid ids are 0 .. count-1).
int aruco_dictionary_size();

} // namespace pilelab::vision

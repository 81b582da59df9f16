// SPDX-License-Identifier: MIT
// Photos as vision/ sees them: a full-resolution 8-bit BGR image plus a downscaled working copy
// (for marker detection and rectification, so a 12-megapixel photo costs what a 4-megapixel
// one does), and VisionError, the exception every bad input becomes.
#pragma once

#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

namespace pilelab::vision {

/// Bad input (unreadable photo, no marker, pile not found, ...). The message names the photo
/// and the problem; pilelab turns it into exit code 2.
class VisionError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Longest side (px) of the working copy of a photo (at most; the reduction is an integer).
inline constexpr int work_max_side_px = 2048;

struct Photo {
    std::string name; ///< as given (used in messages)
    cv::Mat image;    ///< full resolution, 8-bit BGR
    cv::Mat work;     ///< reduced by an integer factor with INTER_AREA (or the same pixels)
    double work_scale =
        1; ///< work px per image px: 1 / factor (pixel centres: (x + 0.5) * s - 0.5)
};

/// Wraps an image (8-bit grey, BGR or BGRA); throws VisionError for an empty or non-8-bit one.
Photo make_photo(const cv::Mat& image, const std::string& name);
/// Reads a photo file; throws VisionError when it is missing, unreadable or empty.
Photo load_photo(const std::string& path);

/// Bilinear sample of a 1-channel 8-bit or float image at (x, y) (px; clamped at the border).
double sample_bilinear(const cv::Mat& m, double x, double y);

} // namespace pilelab::vision

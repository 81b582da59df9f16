// SPDX-License-Identifier: MIT
// From image pixels to millimetres on the table plane. A PlaneMap is a homography (image px ->
// plane mm); it comes from a printed ArUco marker or a checkerboard lying on the table (full
// perspective correction: the camera need not be straight above), from a known length between
// two points the user gives, from a known resolution, or from a renderer's sidecar. Plane
// coordinates keep the image's handedness (X right, Y down as seen on screen), so angles
// measured counter-clockwise on screen are counter-clockwise on the plane too.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vision/photo.h"

namespace pilelab::vision {

/// Where the scale comes from (the options of `pilelab measure-pile`).
struct ScaleSpec {
    enum class Kind { none, px_per_mm, marker, checkerboard, known_length };
    Kind kind = Kind::none;
    double px_per_mm = 0;     ///< px_per_mm: image resolution (px/mm), camera straight above
    int marker_id = 0;        ///< marker: DICT_4X4_50 id (0..49)
    double marker_mm = 0;     ///< marker: side of the printed black square (mm)
    int board_cols = 0;       ///< checkerboard: inner corners along a row
    int board_rows = 0;       ///< checkerboard: inner corners along a column
    double square_mm = 0;     ///< checkerboard: side of one square (mm)
    cv::Point2d p1, p2;       ///< known_length: two points in the photo (px)
    double length_mm = 0;     ///< known_length: their distance on the table (mm)
    bool tube_points = false; ///< known_length: p1, p2 are the ends of a tube diameter

    /// Throws VisionError naming the option when a value is out of range.
    void validate() const;
    /// "marker 3 (40 mm)", "px_per_mm 4.2", ... for messages and tables.
    std::string describe() const;
};

class PlaneMap {
public:
    PlaneMap() = default;
    /// `image_to_plane` maps image px (x right, y down, origin at the top-left pixel's centre)
    /// to plane mm; it is flipped if needed so that it keeps the image's handedness.
    PlaneMap(const cv::Matx33d& image_to_plane, std::string source);

    cv::Point2d to_plane(cv::Point2d px) const;
    cv::Point2d to_image(cv::Point2d mm) const;
    const cv::Matx33d& image_to_plane() const { return to_plane_; }
    const cv::Matx33d& plane_to_image() const { return to_image_; }
    /// Local resolution at an image point: sqrt(|det d(image)/d(plane)|) (px/mm).
    double px_per_mm_at(cv::Point2d px) const;
    /// Plane direction (radians, counter-clockwise as seen on screen, i.e. atan2(-dY, dX)) of
    /// the image's +x axis at image point `px`: the zero of the eight directions.
    double image_x_angle_at(cv::Point2d px) const;
    /// "marker", "checkerboard", "known_length", "px_per_mm", "sidecar".
    const std::string& source() const { return source_; }

    /// Outline of the calibration target on the plane (mm), masked out of the pile search.
    std::vector<cv::Point2d> target_mm;
    /// RMS distance between the target's detected and re-projected corners (px; 0 if none).
    double rms_error_px = 0;

private:
    cv::Matx33d to_plane_ = cv::Matx33d::eye(), to_image_ = cv::Matx33d::eye();
    std::string source_;
};

/// A map for a camera straight above: `px_per_mm` (px/mm), plane origin at the image origin.
PlaneMap uniform_plane_map(double px_per_mm, std::string source);

/// Builds the map of a photo from `spec` (kind != none); throws VisionError naming the photo
/// when the marker or board is not found.
PlaneMap calibrate_plane(const Photo& photo, const ScaleSpec& spec);

} // namespace pilelab::vision

// SPDX-License-Identifier: MIT
// Pile segmentation on a rectified top view (vision/README.md, "Segmentation").
//   otsu  the baseline: grey Otsu threshold + morphology + the component at the axis;
//   flat  Otsu on the log-intensity after dividing out the lighting (a smooth polynomial fitted
//         to the background), which holds under lighting gradients but not shadows;
//   lda   (default) a seeded two-class Fisher discriminant on chromaticity (log R/G, log B/G)
//         and grain texture (top-hats of the log-grey), which shadows and shading do not
//         change, plus the flattened log-intensity only when those two do not separate pile
//         and background; refitted once on its own classification. Where the texture alone
//         separates the classes, bands it puts on the pile's side beyond the discriminant's
//         pile are added (clear beads in one layer on white paper, paper-coloured).
#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace pilelab::vision {

enum class SegmentMethod { otsu, flat, lda };
/// "otsu" | "flat" | "lda"; throws VisionError for another name.
SegmentMethod parse_segment_method(const std::string& name);
std::string to_string(SegmentMethod m);

struct SegmentSettings {
    SegmentMethod method = SegmentMethod::lda;
    double grain_mm = 2.0; ///< typical grain diameter (mm): smoothing and morphology scale
    /// lda: use the shadow-invariant features (chromaticity, texture) alone when they separate
    /// the classes by at least this many pooled standard deviations (d'); below, add the
    /// flattened intensity. 0 = always add it.
    double invariant_only_dprime = 3.5;
    /// lda: where the grain texture alone separates the classes by at least this d', it is a
    /// second classifier: regions at least 1.5 grains wide that it puts on the pile's side are
    /// pile (the outermost clear beads on white paper, which look like the paper in colour and
    /// brightness). 0 = off.
    double texture_dprime = 3.5;
    void validate() const;
};

/// A metric top view of the table plane: view px (u, v) <-> plane mm.
struct TopView {
    cv::Mat bgr;           ///< 8-bit BGR
    cv::Mat footprint;     ///< 255 where the photo sees the plane
    cv::Mat target;        ///< 255 on the calibration target (marker/board), ignored
    double px_per_mm = 1;  ///< view resolution (px/mm)
    cv::Point2d origin_mm; ///< plane point of view pixel (0, 0)
    cv::Point2d to_view(cv::Point2d mm) const { return (mm - origin_mm) * px_per_mm; }
    cv::Point2d to_mm(cv::Point2d v) const { return origin_mm + v * (1.0 / px_per_mm); }
};

struct SegmentResult {
    cv::Mat mask;          ///< 255 = the pile: one component, holes filled
    cv::Point2d seed_view; ///< the point the pile was grown from (view px)
    std::string features;  ///< what separated the classes, e.g. "chroma", "chroma+intensity"
    double dprime = 0;     ///< class separation along the discriminant (lda), else 0
    /// CV_32F, the view's size: the classifier's score in units of the classes' sd, > 0 on
    /// the pile's side (before morphology); per-direction edge contrast is read from it
    cv::Mat score;
    /// lda: the grain texture alone (top-hats of the log-grey, over a grain) along its own
    /// discriminant, in class sd, 0 half-way between table and pile (at -texture_dprime / 2
    /// on the table, +texture_dprime / 2 inside the pile); empty for the other methods
    cv::Mat texture;
    /// the fitted discriminant's score alone, without the texture classifier (the same as
    /// `score` when that is not used): the spur rule of the radii reads it (a spur is narrower
    /// than the regions the texture classifier may add)
    cv::Mat score_fitted;
    double texture_dprime = 0; ///< class separation of the texture alone (lda), else 0
};

/// Otsu's threshold (256 bins between the extremes) of a 1-channel 8-bit or float image where
/// `mask` is set (empty: everywhere); values above it form the upper class.
double otsu_threshold(const cv::Mat& values, const cv::Mat& mask = cv::Mat());

/// Segments the pile. `seed_view` (view px) is a point inside the pile (the tube axis) with
/// `seed_radius_px` the radius of a disk surely inside it; without a seed the pile is the most
/// background-unlike blob. Throws VisionError("pile not found ...") without the photo name.
SegmentResult segment_pile(const TopView& view, std::optional<cv::Point2d> seed_view,
                           double seed_radius_px, const SegmentSettings& s);

} // namespace pilelab::vision

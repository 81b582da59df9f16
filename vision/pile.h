// SPDX-License-Identifier: MIT
// Pile radius from a photo (vision/README.md): scale -> metric top view -> segmentation ->
// eight radii from the tube axis. The eight directions are 45k degrees (k = 0..7)
// counter-clockwise as seen on screen from the photo's +x axis at the axis point; on a tilted
// photo they are measured on the table plane, starting from the plane direction the photo's +x
// axis points along at the axis.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vision/photo.h"
#include "vision/plane_map.h"
#include "vision/segment.h"

namespace pilelab::vision {

struct PileSettings {
    ScaleSpec scale;                      ///< how pixels become mm (or use `sidecar`)
    std::string sidecar;                  ///< renderer sidecar JSON (scale and axis)
    std::optional<cv::Point2d> center_px; ///< tube axis in the photo (px), as given
    std::string before_photo;             ///< photo of the filled tube before the lift
    double R_i_mm = 0;                    ///< tube radius (mm); 0 = not given
    double H_i_mm = 0;                    ///< initial column height (mm); 0 = not given
    SegmentSettings segment;
    double view_px_per_mm = 8.0; ///< resolution of the rectified top view (px/mm)
    double max_radius_mm = 250;  ///< the pile search ends this far from the axis (mm)
    double max_view_mpx = 4.0;   ///< cap on the top view's size (megapixels)
    /// A pile the picture cuts (image border or --max-radius) is refused unless this is set;
    /// then the radii along the cut directions are NaN and R_inf is over the whole ones.
    bool allow_cut = false;
    /// When more than this fraction of the pile's outer band (1.5 grains inside its outline)
    /// has the colour of the table just outside, the edge grains are taken as clear grains
    /// showing the table through them: every radius is unreliable (confidence <= 0.25).
    /// 1 = never.
    double see_through_limit = 0.05;
    /// Below this many photo px per grain at the axis a warning says that an edge of light or
    /// clear grains on a light table can read up to a grain short unflagged (generated lab photos,
    /// 2 mm grains: 3 of 96 at 5 px/mm, 4 of 96 at 8 px/mm, none of 48 at 12-20 px/mm;
    /// vision/README.md). 0 = never.
    double sharp_px_per_grain = 24.0;
    /// Where it is exceeded and the photo has at least `rim_min_px_per_grain` px per grain on
    /// the table (the rims of clear beads are a few tenths of a mm wide), the edge is read from
    /// the beads' dark rims on a view at the photo's own resolution (at most `rim_max_mpx`)
    /// and the radii keep their confidence, except where the edge ends in a notch deeper than
    /// `rim_notch_grains` grains; false: every radius unreliable, as at a lower resolution.
    bool rim_edge = true;
    double rim_max_mpx = 16.0;
    double rim_min_px_per_grain = 16.0;
    double rim_notch_grains = 0.25;
    /// Throws VisionError naming the bad option.
    void validate() const;
};

struct PileMeasurement {
    std::string photo;
    std::array<double, 8> radii_mm{}; ///< r_k, k = 0..7 (mm on the table plane)
    double R_inf_mm = 0;              ///< mean of the eight radii (mm)
    double spread_mm = 0;             ///< their sample standard deviation (mm)
    double Rr = 0;                    ///< (R_inf - R_i)/R_i; NaN without R_i
    double R_i_mm = 0, H_i_mm = 0;    ///< as used (0 = unknown)
    double px_per_mm = 0;             ///< photo resolution on the table at the axis (px/mm)
    cv::Point2d center_px;            ///< tube axis in the photo (px)
    cv::Point2d center_mm;            ///< tube axis on the table plane (mm)
    std::string center_source;        ///< given | before | sidecar | centroid (weaker)
    std::string scale_source;         ///< marker | checkerboard | known_length | ...
    double area_mm2 = 0;              ///< area of the pile's outline (mm^2)
    std::string segmentation;         ///< method and features, e.g. "lda (chroma)"
    double tube_radius_mm = 0;        ///< radius of the tube circle in the before photo
    std::vector<std::string> warnings;
    /// per direction: 0..1 from the edge's contrast (classifier score in class sd, 1 from 4
    /// sd up) and raggedness (pile beyond the first exit); 0 for a cut direction
    std::array<double, 8> confidence{};
    std::array<double, 8> edge_contrast{}; ///< score inside minus outside the edge (class sd)
    std::vector<int> cut_directions;       ///< k whose edge the picture cuts (radius NaN)
    std::vector<std::string> cut_reason;   ///< per cut direction: image border | max radius
    bool touches_border = false;           ///< the outline reaches the picture's edge somewhere
    /// per direction: the fraction of the pile's outer band (1.5 grains) in the sector within
    /// 22.5 deg of it whose pixels have the colour of the table just outside (0 when unknown)
    std::array<double, 8> see_through{};
    double see_through_mean = 0;   ///< over the sectors where it is known
    bool translucent_edge = false; ///< see_through_mean > see_through_limit: radii unreliable
    /// with a see-through edge: the whole directions whose radius was read from the beads'
    /// dark rims on a view at the photo's resolution (`rim_px_per_mm`; 0 when not done)
    std::vector<int> rim_directions;
    double rim_px_per_mm = 0;
    std::array<double, 8> rim_notch_mm{};   ///< depth of the notch the rim edge ends in (mm)
    std::vector<int> unreliable_directions; ///< whole directions with confidence < 0.3
    std::string error;                      ///< why the measurement failed (overlay of a failure)
    // for drawing
    std::vector<cv::Point2d> outline_px;     ///< the pile's outline in the photo (px)
    std::array<cv::Point2d, 8> ray_end_px{}; ///< end of each radius in the photo (px)
    std::vector<cv::Point2d> tube_px;        ///< the tube's circle in the photo (px)
    std::vector<cv::Point2d> target_px;      ///< calibration target outline (px)
};

/// A failed measurement: the message, and what was found up to the failure (for the overlay).
class PileFailure : public VisionError {
public:
    PileFailure(const std::string& what, PileMeasurement m)
        : VisionError(what), partial(std::move(m)) {}
    PileMeasurement partial;
};

/// Measures one photo; throws PileFailure (a VisionError) naming the photo and the problem.
PileMeasurement measure_pile(const Photo& photo, const PileSettings& s);

/// The photo with the outline, the eight radii and their values drawn on it.
cv::Mat annotate(const Photo& photo, const PileMeasurement& m);

/// The tube axis from a photo of the filled tube before the lift: the grain-filled disk is
/// segmented on the top view and a circle fitted to its outline. Returns the centre (mm on the
/// plane of `map`) and sets `radius_mm`.
cv::Point2d find_tube_axis(const Photo& before, const PlaneMap& map, const PileSettings& s,
                           double* radius_mm, std::vector<std::string>* warnings);

} // namespace pilelab::vision

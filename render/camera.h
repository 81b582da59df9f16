// SPDX-License-Identifier: MIT
// Cameras (orthographic or perspective) and automatic framing on the column and the pile. The
// framing uses a percentile of the grains' horizontal distance from the tube axis, so a few
// grains thrown far away do not shrink the picture; for a time lapse the bounds are the maximum
// over all frames, so every frame shares one camera.
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>

#include "render/scene_data.h"
#include "render/settings.h"

namespace pilelab::render {

using Mat4 = Eigen::Matrix4d;

struct Camera {
    Projection projection = Projection::orthographic; ///< resolved: orthographic or perspective
    Vec3 eye_m{0, 0, 1};                              ///< camera position (m)
    Vec3 target_m{0, 0, 0};                           ///< looked-at point (m)
    Vec3 up{0, 1, 0};                                 ///< world direction shown as image up (-)
    double fov_y_rad = 0.5;                           ///< perspective: vertical field of view
    double half_height_m = 0.05;                      ///< orthographic: half the visible height (m)
    double near_m = 0.001, far_m = 10;                ///< clip distances from the eye (m)
    int width_px = 1920, height_px = 1080;

    /// Orthonormal basis: right, up, back (from the target towards the eye).
    void basis(Vec3& right, Vec3& true_up, Vec3& back) const;
    Mat4 view_matrix() const;
    Mat4 projection_matrix() const;
    /// Image position of a world point: x right, y down, origin at the top-left corner, the centre
    /// of pixel (i, j) at (i, j); z is the view depth in front of the eye (m).
    Vec3 project_px(const Vec3& p_m) const;
    /// Pixels per metre for an object at view depth `depth_m` (orthographic: constant).
    double px_per_m(double depth_m) const;
};

/// Where the grains are, for framing. Radii are horizontal distances from the tube axis.
struct SceneBounds {
    double r_max_m = 0;    ///< percentile of (|x, y| + radius) over mobile grains (m)
    double z_min_m = 0;    ///< bottom of the scene: the base plane (m)
    double z_max_m = 0;    ///< percentile of (z + radius) (m)
    double d_median_m = 0; ///< median grain diameter (m)
    double plate_half_m =
        0; ///< half width of the base plate: under the pile and the rough base (m)
    /// Per-frame (radius, top) pairs (m), Pareto-reduced: the pile lies in the union of these
    /// cylinders (a tall column and a wide flat deposit frame tighter than their bounding box).
    std::vector<std::pair<double, double>> profile_m;
    bool empty() const { return !(r_max_m > 0); }
};

/// Accumulates bounds over frames (maximum of the per-frame percentiles).
class BoundsAccumulator {
public:
    BoundsAccumulator(const SceneStatic& scene, double percentile);
    void add(const Frame& f);
    SceneBounds bounds() const;

private:
    const SceneStatic& scene_;
    double pct_;
    double r_max_ = 0, z_max_ = 0;
    std::vector<std::pair<double, double>> profile_;
    std::vector<double> tmp_r_, tmp_z_;
};

/// The camera of a resolved view for the bounds. The lab view centres on the tube axis with image
/// +x = world +x and image up = world +y.
Camera frame_camera(const RenderSettings& resolved_settings, const SceneBounds& b);

/// The key light's direction (towards the light, world frame) for a camera: from the upper left,
/// in front of the picture (lab and top views: nearly overhead).
Vec3 key_light_direction(const Camera& c, View view);
/// The fill light (unshadowed, weak) from the right, so faces turned from the key light still
/// show their shading.
Vec3 fill_light_direction(const Camera& c);

} // namespace pilelab::render

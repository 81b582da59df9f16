// SPDX-License-Identifier: MIT
// Synthetic test data with known truth (vision/README.md, "Test images"):
//  - pile photos: a lobed deposit of textured grains on a textured or coloured table, lighting
//    gradient, vignetting, the pile's soft cast shadow (and optionally a large soft shadow),
//    stray grains, a printed ArUco marker or checkerboard on the table, a camera that may look
//    obliquely, lens blur, sensor noise and JPEG compression; plus the "before" photo of the
//    filled tube. Truth: the eight radii from the tube axis (mm on the table) and the axis pixel.
//  - tilt-test videos: a plate seen from the side, raised at a constant rate, and a cart that
//    slides from a known angle theta_s on (kinetic friction after that). Truth: theta_s.
// Every random choice comes from the std::mt19937_64 passed in.
#pragma once

#include <array>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace pilelab::vision::synth {

enum class Grain { sand, glass, mixture };
enum class Background { paper, card, wood, cloth };
enum class Target { none, marker, checkerboard };

struct PileScene {
    // deposit (table plane, mm; the tube axis is the plane origin, X right, Y down on screen)
    double R_mean_mm = 65;         ///< mean outline radius about the deposit centre (mm)
    double lobes = 0.06;           ///< relative amplitude of the outline's low harmonics
    cv::Point2d deposit_offset_mm; ///< deposit centre minus tube axis (mm)
    double R_i_mm = 23;            ///< tube radius (mm), for the before photo
    Grain grain = Grain::sand;
    double grain_mm = 2.0; ///< mean grain diameter (mm)
    /// glass grains are clear beads: the table shows through them (most at the outline, where
    /// they lie in one layer), with dark refraction rims and highlights
    bool clear_glass = false;
    int stray_grains = 60; ///< grains scattered around the pile
    Background background = Background::paper;
    cv::Scalar card_bgr{150, 95, 45}; ///< colour of Background::card (BGR, 0..255)
    // light
    double light_azimuth_deg = 35; ///< where the light comes from (deg, CCW on screen from +X)
    double light_gradient = 0.25;  ///< relative brightness change over 200 mm
    double shadow = 0.35;          ///< darkening of the pile's cast shadow (0 = none)
    double shadow_length_mm = 12;  ///< reach of the cast shadow beyond the pile (mm)
    double extra_shadow = 0;       ///< darkening of a large soft shadow over the scene (0 = none)
    // camera
    cv::Size image_size{1600, 1200};
    double px_per_mm = 4.5;     ///< resolution at the tube axis (px/mm)
    double tilt_deg = 0;        ///< camera tilt from vertical (deg)
    double azimuth_deg = 0;     ///< direction of the tilt (deg)
    double roll_deg = 0;        ///< camera roll about its optical axis (deg)
    cv::Point2d axis_offset_px; ///< where the axis appears relative to the image centre (px)
    double blur_px = 0.9;       ///< lens blur, Gaussian sigma (px)
    double noise = 3.0;         ///< sensor noise sd (grey levels)
    int jpeg_quality = 92;      ///< JPEG round trip quality (0 = none)
    // calibration target on the table
    Target target = Target::marker;
    int marker_id = 7;
    double marker_mm = 40; ///< side of the black square (mm)
    /// Where the target's centre appears in the photo, as fractions of the image size; a
    /// negative x places it at target_center_mm instead.
    cv::Point2d target_at{0.14, 0.18};
    cv::Point2d target_center_mm{-100, -95}; ///< target centre (mm from the axis)
    double target_rotation_deg = 12;
    int board_cols = 7, board_rows = 5; ///< checkerboard inner corners
    double square_mm = 10;
};

/// The conditions of issue 15 (a lab's top-view photos at 12-20 px/mm).
enum class LabPile { glass_on_white, mixture_on_light, sand_on_light, cut_by_frame };
/// Case `i` of condition `c`: lighting gradient, noise, blur, JPEG quality, paper colour,
/// shadows, roll and scale varied with i; straight above without a target (the scale and the
/// axis are given, as in the issue). `full`: 12-20 px/mm on a photo 300 x 220 mm
/// wide (up to 26 MP); otherwise 5 px/mm on a 240 x 180 mm field (fast tests).
PileScene lab_pile_scene(LabPile c, int i, bool full);

struct PileTruth {
    std::array<double, 8> radii_mm{}; ///< from the tube axis along the eight directions (mm)
    double R_inf_mm = 0;              ///< their mean
    cv::Point2d center_px;            ///< tube axis in the photo (px)
    cv::Point2d centroid_px;          ///< deposit centroid in the photo (px)
    double px_per_mm = 0;             ///< resolution at the axis (px/mm)
    cv::Matx33d plane_to_image;       ///< homography, plane mm -> image px
};

struct SynthPile {
    cv::Mat photo;  ///< 8-bit BGR
    cv::Mat before; ///< the filled tube before the lift (same camera), if asked for
    PileTruth truth;
};

/// Draws a pile photo (and, with `with_before`, the before photo).
SynthPile make_pile_photo(const PileScene& scene, std::mt19937_64& rng, bool with_before = false);

struct TiltScene {
    cv::Size image_size{640, 480};
    double fps = 30;               ///< frames per second
    double px_per_mm = 2.0;        ///< side-view resolution (px/mm)
    cv::Point2d pivot_px{70, 400}; ///< hinge (the plate's lower left corner) in the image (px)
    double plate_length_mm = 270, plate_thickness_mm = 6;
    double theta0_deg = 15;          ///< plate angle in frame 0 (deg)
    double rate_deg_per_frame = 0.4; ///< how fast the plate is raised
    double theta_s_deg = 28;         ///< the cart starts to slide at this angle (truth)
    double mu_k_ratio = 0.8;         ///< kinetic / static friction coefficient
    double cart_length_mm = 45, cart_height_mm = 22;
    double cart_position_mm = 200; ///< cart centre: distance from the hinge along the plate
    int frames_after = 20;         ///< frames drawn after the onset
    double blur_px = 0.7;
    double noise = 2.0;
    bool textured_cart = true;          ///< printed pattern; false: one uniform colour
    cv::Scalar cart_bgr{40, 70, 200};   ///< body colour (BGR)
    cv::Scalar plate_bgr{38, 36, 34};   ///< the plate's side face
    cv::Scalar wall_bgr{170, 185, 195}; ///< the wall behind
    double wall_gradient = 0.15;        ///< relative brightness change across the frame
    bool hinge_right = false;           ///< mirror the scene: the hinge at the lower right
    bool cart_stops = true;             ///< a stop at the lower end; false: it slides away
    int jpeg_quality = 0;               ///< JPEG round trip of every frame (0 = none)
};

struct TiltTruth {
    double theta_s_deg = 0;
    double onset_frame = 0;        ///< fractional frame index of the onset
    std::vector<double> theta_deg; ///< plate angle per frame
    std::vector<double> slide_mm;  ///< cart displacement down the plate per frame (mm)
};

struct SynthTilt {
    std::vector<cv::Mat> frames; ///< 8-bit BGR
    TiltTruth truth;
};

SynthTilt make_tilt_video(const TiltScene& scene, std::mt19937_64& rng);

/// Case `i` of a varied set of lab-like tilt scenes (issue 15): a plain box cart of one of
/// several colours, plates and walls of several colours, theta_s 2-15 deg, raised at 1-2.5
/// deg/s at 30 fps, the hinge left or right, carts that slide off the plate and out of the
/// picture, wall gradients, noise, blur and JPEG. `full_hd`: 1920x1080 frames at ~4.5 px/mm;
/// otherwise 640x360 (for fast tests).
TiltScene lab_tilt_scene(int i, bool full_hd);

/// Writes frames as an MJPG AVI (OpenCV VideoWriter); throws std::runtime_error on failure.
void write_mjpg(const std::vector<cv::Mat>& frames, const std::string& path, double fps);

} // namespace pilelab::vision::synth

// SPDX-License-Identifier: MIT
// Shared helpers of the render tests: tiny scenes with known particles, a writer of minimal run
// files (the data/ layout), one GL context per back end for the whole test process, and pixel
// classification by colour.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "render/camera.h"
#include "render/gl_context.h"
#include "render/scene_data.h"
#include "render/settings.h"

namespace pilelab::render::test {

/// Adds a mobile grain (sphere if shape < 0).
void add_grain(SceneStatic& s, Frame& f, const Vec3& p_m, double r_m, int species, int shape = -1,
               const Quat& q = Quat::Identity());

/// A sphero-box of half sizes (hx, hy, hz) and sphero-radius r_s, appended to `t`.
std::size_t add_box_shape(ShapeTable& t, double hx, double hy, double hz, double r_s);

/// One GL context per back end, created on first use and kept for the test process.
GlContext& shared_context(GlBackend b = GlBackend::osmesa);

/// Small-image settings (defaults otherwise), resolved and validated.
RenderSettings small_settings(View view, int w = 240, int h = 180, Cut cut = Cut::none);

/// Renders one frame with the given settings and camera (BGR copy).
cv::Mat render_frame(const SceneStatic& s, const Frame& f, const RenderSettings& settings,
                     const Camera& cam, bool cull = true);
/// Frames the camera on the frame itself.
Camera camera_for(const SceneStatic& s, const Frame& f, const RenderSettings& settings);

/// Writes a minimal run file with the given frames (positions and orientations per frame).
void write_run_file(const std::string& path, const SceneStatic& s,
                    const std::vector<Frame>& frames);

/// The test's scratch directory (created).
std::string tmp_path(const std::string& name);

// pixel classes (BGR images)
bool is_red(const cv::Vec3b& bgr);
bool is_yellow(const cv::Vec3b& bgr);
bool near_color(const cv::Vec3b& bgr, Rgb c, int tol);
cv::Vec3b at(const cv::Mat& img, double x_px, double y_px);

/// Runs the pilelab executable with `args`; returns its exit code and stderr+stdout in `out`.
int run_pilelab(const std::string& args, std::string& out, const std::string& env = "");

} // namespace pilelab::render::test

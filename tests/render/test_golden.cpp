// SPDX-License-Identifier: MIT
// A golden-image comparison: a fixed scene (a small lattice pile of two species, two sphero-boxes,
// a rough base; quarter cut; iso perspective) rendered and compared with the committed
// golden/iso_quarter.png per pixel (tolerance 12 of 255) with at most 0.5 % of pixels differing.
// The comparison must reject a picture with the cut or the colours broken.
// PILELAB_UPDATE_GOLDEN=1 rewrites the golden image (after a deliberate change of the look).
#include <cmath>
#include <cstdlib>

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/render/render_fixture.h"

using namespace pilelab::render;
namespace t = pilelab::render::test;

namespace {

void golden_scene(SceneStatic& s, Frame& f) {
    s.R_i_m = 0.006;
    const double r = 0.001;
    int k = 0;
    for (int iz = 0; iz < 4; ++iz)
        for (int ix = -5; ix <= 5; ++ix)
            for (int iy = -5; iy <= 5; ++iy, ++k) {
                const double x = 2.05 * r * ix + (iz % 2) * r, y = 2.05 * r * iy + (iz % 2) * r;
                if (x * x + y * y > std::pow(0.0105 - 0.002 * iz, 2)) continue;
                t::add_grain(s, f, Vec3(x, y, r + 1.7 * r * iz), r * (0.92 + 0.04 * (k % 3)),
                             (ix + iy + iz) & 1);
            }
    const double a = 0.0012;
    t::add_box_shape(s.shapes, a, 0.7 * a, 0.7 * a, 0.4 * r);
    t::add_grain(s, f, Vec3(-0.002, -0.003, 0.0085), 0.0022, 0, 0,
                 Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())));
    t::add_grain(s, f, Vec3(0.004, -0.004, 0.0075), 0.0022, 1, 0,
                 Quat(Eigen::AngleAxisd(-0.4, Vec3(0, 1, 1).normalized())));
    for (int ix = -8; ix <= 8; ++ix)
        for (int iy = -8; iy <= 8; ++iy) {
            s.fixed_position_m.emplace_back(1.6 * r * ix, 1.6 * r * iy, -0.2 * r);
            s.fixed_radius_m.push_back(0.8 * r);
        }
}

cv::Mat render_golden(Cut cut, const std::vector<Rgb>& colors) {
    SceneStatic s;
    Frame f;
    golden_scene(s, f);
    RenderSettings st = t::small_settings(View::iso, 320, 240, Cut::quarter);
    const Camera cam = t::camera_for(s, f, st); // the same camera for every variant
    st.cut = cut;
    st.species_colors = colors;
    return t::render_frame(s, f, st, cam);
}

/// Fraction of pixels whose largest channel difference exceeds `tol`.
double differing_fraction(const cv::Mat& a, const cv::Mat& b, int tol) {
    REQUIRE(a.size() == b.size());
    REQUIRE(a.type() == b.type());
    cv::Mat d;
    cv::absdiff(a, b, d);
    std::size_t n = 0;
    for (int j = 0; j < d.rows; ++j)
        for (int i = 0; i < d.cols; ++i) {
            const cv::Vec3b p = d.at<cv::Vec3b>(j, i);
            n += std::max({p[0], p[1], p[2]}) > tol;
        }
    return static_cast<double>(n) / static_cast<double>(d.total());
}

constexpr int kTolerance = 12;
constexpr double kMaxFraction = 0.005;

} // namespace

TEST_CASE("golden image: iso view, quarter cut, two species, sphero-boxes", "[render][golden]") {
    const std::string golden = std::string(PILELAB_GOLDEN_DIR) + "/iso_quarter.png";
    const cv::Mat img = render_golden(Cut::quarter, default_species_colors());
    if (std::getenv("PILELAB_UPDATE_GOLDEN")) {
        REQUIRE(cv::imwrite(golden, img));
        WARN("rewrote " << golden);
    }
    const cv::Mat ref = cv::imread(golden, cv::IMREAD_COLOR);
    REQUIRE_FALSE(ref.empty());
    const double frac = differing_fraction(img, ref, kTolerance);
    INFO("differing pixels: " << 100 * frac << " %");
    CHECK(frac <= kMaxFraction);

    SECTION("the comparison rejects a broken cut") {
        const cv::Mat no_cut = render_golden(Cut::none, default_species_colors());
        CHECK(differing_fraction(no_cut, ref, kTolerance) > 10 * kMaxFraction);
        const cv::Mat half = render_golden(Cut::half, default_species_colors());
        CHECK(differing_fraction(half, ref, kTolerance) > 10 * kMaxFraction);
    }
    SECTION("the comparison rejects swapped colours") {
        auto c = default_species_colors();
        std::swap(c[0], c[1]);
        CHECK(differing_fraction(render_golden(Cut::quarter, c), ref, kTolerance) >
              10 * kMaxFraction);
    }
}

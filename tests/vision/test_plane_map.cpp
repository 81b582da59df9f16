// SPDX-License-Identifier: MIT
// Plane maps: scale and perspective from a marker and a checkerboard against the generator's
// camera, known lengths, handedness and the direction of the image's x axis, sidecars.
#include <catch2/catch.hpp>

#include "vision/sidecar.h"

#include "tests/vision/fixtures.h"

using namespace pilelab::vision;
using namespace pilelab::vision::test;

namespace {

cv::Point2d apply(const cv::Matx33d& H, cv::Point2d p) {
    const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1);
    return {v[0] / v[2], v[1] / v[2]};
}

/// Largest error (mm) of distances between plane points measured through `map`.
double distance_error_mm(const PlaneMap& map, const synth::PileTruth& t) {
    double worst = 0;
    const cv::Point2d pts[] = {{0, 0}, {60, 0}, {0, -60}, {-50, 40}, {45, 45}};
    for (const auto& a : pts)
        for (const auto& b : pts) {
            const double truth = cv::norm(a - b);
            const double meas = cv::norm(map.to_plane(apply(t.plane_to_image, a)) -
                                         map.to_plane(apply(t.plane_to_image, b)));
            worst = std::max(worst, std::abs(meas - truth));
        }
    return worst;
}

} // namespace

TEST_CASE("marker map corrects perspective", "[vision][plane]") {
    synth::PileScene sc = small_scene();
    sc.tilt_deg = 25;
    sc.azimuth_deg = 60;
    sc.roll_deg = 8;
    sc.target_rotation_deg = 33;
    std::mt19937_64 rng(61);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    ScaleSpec spec;
    spec.kind = ScaleSpec::Kind::marker;
    spec.marker_id = sc.marker_id;
    spec.marker_mm = sc.marker_mm;
    const PlaneMap map = calibrate_plane(make_photo(sp.photo, "m"), spec);
    CHECK(map.source() == "marker");
    CHECK(map.px_per_mm_at(sp.truth.center_px) == Approx(sp.truth.px_per_mm).epsilon(0.003));
    CHECK(distance_error_mm(map, sp.truth) < 0.3);
    // the zero direction of the eight radii (the plane direction of the photo's +x axis at the
    // axis): 50 mm along it lands on the same pixel through either map
    const PlaneMap truth(sp.truth.plane_to_image.inv(), "truth");
    auto along = [&](const PlaneMap& pm, double angle_offset) {
        const double phi = pm.image_x_angle_at(sp.truth.center_px) + angle_offset;
        return pm.to_image(pm.to_plane(sp.truth.center_px) +
                           50 * cv::Point2d(std::cos(phi), -std::sin(phi)));
    };
    for (int k = 0; k < 8; ++k) {
        INFO("k = " << k);
        CHECK(cv::norm(along(map, k * CV_PI / 4) - along(truth, k * CV_PI / 4)) < 0.5);
    }
    CHECK(map.target_mm.size() == 4);
}

TEST_CASE("checkerboard map", "[vision][plane]") {
    synth::PileScene sc = small_scene();
    sc.target = synth::Target::checkerboard;
    sc.tilt_deg = 20;
    sc.azimuth_deg = 200;
    std::mt19937_64 rng(62);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    ScaleSpec spec;
    spec.kind = ScaleSpec::Kind::checkerboard;
    spec.board_cols = sc.board_cols;
    spec.board_rows = sc.board_rows;
    spec.square_mm = sc.square_mm;
    const PlaneMap map = calibrate_plane(make_photo(sp.photo, "cb"), spec);
    CHECK(map.source() == "checkerboard");
    CHECK(map.rms_error_px < 0.3);
    CHECK(map.px_per_mm_at(sp.truth.center_px) == Approx(sp.truth.px_per_mm).epsilon(0.004));
    CHECK(distance_error_mm(map, sp.truth) < 0.4);
    spec.board_cols = 8; // wrong pattern
    CHECK_THROWS_WITH(calibrate_plane(make_photo(sp.photo, "cb.jpg"), spec),
                      Catch::Contains("cb.jpg") && Catch::Contains("8x5 inner corners not found"));
}

TEST_CASE("known length, px_per_mm and handedness", "[vision][plane]") {
    const Photo p = make_photo(cv::Mat(600, 800, CV_8UC3, cv::Scalar(128, 128, 128)), "grey");
    ScaleSpec s;
    s.kind = ScaleSpec::Kind::known_length;
    s.p1 = {100, 100};
    s.p2 = {400, 500}; // 500 px apart
    s.length_mm = 125;
    const PlaneMap m = calibrate_plane(p, s);
    CHECK(m.px_per_mm_at({300, 300}) == Approx(4.0));
    CHECK(m.image_x_angle_at({300, 300}) == Approx(0).margin(1e-12));
    // a mirrored homography is flipped back: plane y still points down the screen
    const PlaneMap mirrored(cv::Matx33d(0.25, 0, 0, 0, -0.25, 0, 0, 0, 1), "test");
    const cv::Point2d a = mirrored.to_plane({0, 0}), b = mirrored.to_plane({0, 10});
    CHECK(b.y > a.y);
    s.p1 = {-5, 10};
    CHECK_THROWS_WITH(calibrate_plane(p, s), Catch::Contains("outside"));
    ScaleSpec none;
    CHECK_THROWS_WITH(calibrate_plane(p, none),
                      Catch::Contains("grey") && Catch::Contains("no scale given"));
    ScaleSpec bad;
    bad.kind = ScaleSpec::Kind::marker;
    bad.marker_id = 77;
    bad.marker_mm = 40;
    CHECK_THROWS_WITH(bad.validate(), Catch::Contains("--marker") && Catch::Contains("0..49"));
}

TEST_CASE("render sidecar", "[vision][plane][sidecar]") {
    const std::string p = tmp_path("sidecar.json");
    auto write = [&](const std::string& text) {
        std::ofstream(p) << text;
        return p;
    };
    const RenderSidecar s = read_render_sidecar(
        write(R"({"view":"lab","px_per_mm":3.5,"center_px":[640.5,480.25],"image_size":[1280,960],)"
              R"("R_i_mm":23,"extra":{"nested":[1,2,{"a":null}]},"note":"q\"uoted"})"));
    CHECK(s.px_per_mm == 3.5);
    CHECK(s.center_px == cv::Point2d(640.5, 480.25));
    CHECK(s.image_size == cv::Size(1280, 960));
    CHECK(s.R_i_mm == 23);
    CHECK_THROWS_WITH(read_render_sidecar(write(R"({"view":"cutaway","px_per_mm":3})")),
                      Catch::Contains("\"lab\""));
    CHECK_THROWS_WITH(
        read_render_sidecar(write(R"({"view":"lab","center_px":[1,2],"image_size":[3,4]})")),
        Catch::Contains("px_per_mm"));
    CHECK_THROWS_WITH(read_render_sidecar(write(R"({"view":"lab", "px_per_mm": 3,)")),
                      Catch::Contains("not valid JSON"));
    CHECK_THROWS_WITH(read_render_sidecar(tmp_path("missing.json")),
                      Catch::Contains("cannot open"));
}

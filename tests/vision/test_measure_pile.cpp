// SPDX-License-Identifier: MIT
// measure_pile on generated photos with known truth: R_inf within 1 % and every r_k within
// 1.5 mm (vision/README.md, "Accuracy"), the axis from a before photo, the centroid fallback,
// a rendered-like picture with a sidecar, and the direction convention of the eight radii.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tests/vision/fixtures.h"

using namespace pilelab::vision;
using namespace pilelab::vision::test;

namespace {

struct Case {
    const char* name;
    std::uint64_t seed;
    synth::Grain grain;
    synth::Background background;
    double tilt_deg, roll_deg, shadow, extra_shadow;
    synth::Target target;
};

} // namespace

TEST_CASE("radii within tolerance on generated photos", "[vision][pile][accuracy]") {
    const Case cases[] = {
        {"sand on paper, top-down, cast shadow", 11, synth::Grain::sand, synth::Background::paper,
         0, 0, 0.35, 0, synth::Target::marker},
        {"sand on blue card, camera tilted 20 deg, large soft shadow", 12, synth::Grain::sand,
         synth::Background::card, 20, 5, 0.3, 0.35, synth::Target::marker},
        {"glass on dark textured cloth, tilted 15 deg", 13, synth::Grain::glass,
         synth::Background::cloth, 15, -6, 0.3, 0, synth::Target::marker},
        {"glass on wood grain, tilted 24 deg, rolled", 14, synth::Grain::glass,
         synth::Background::wood, 24, 10, 0.4, 0, synth::Target::marker},
        {"mixture on green card, checkerboard, tilted 18 deg", 15, synth::Grain::mixture,
         synth::Background::card, 18, 0, 0.3, 0.3, synth::Target::checkerboard},
        {"sand on cloth, top-down, strong shadow", 16, synth::Grain::sand, synth::Background::cloth,
         0, 3, 0.45, 0, synth::Target::marker},
    };
    for (const Case& c : cases) {
        SECTION(c.name) {
            synth::PileScene sc = small_scene();
            sc.grain = c.grain;
            sc.background = c.background;
            sc.card_bgr = c.seed == 15 ? cv::Scalar(70, 140, 60) : cv::Scalar(150, 95, 45);
            sc.tilt_deg = c.tilt_deg;
            sc.azimuth_deg = 40.0 * static_cast<double>(c.seed);
            sc.roll_deg = c.roll_deg;
            sc.shadow = c.shadow;
            sc.extra_shadow = c.extra_shadow;
            sc.light_azimuth_deg = 70.0 * static_cast<double>(c.seed);
            sc.deposit_offset_mm = {5, -3};
            sc.target = c.target;
            std::mt19937_64 rng(c.seed);
            const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
            PileSettings s = settings_for(sc);
            s.center_px = sp.truth.center_px;
            const PileMeasurement m = measure_pile(make_photo(sp.photo, c.name), s);
            const Errors e = errors(m, sp.truth);
            INFO(c.name << ": R_inf " << m.R_inf_mm << " mm (truth " << sp.truth.R_inf_mm
                        << "), error " << e.R_inf_pct << " %, max |r_k error| " << e.max_r_mm
                        << " mm, " << m.segmentation);
            CHECK(std::abs(e.R_inf_pct) <= 1.0);
            CHECK(e.max_r_mm <= 1.5);
            CHECK(m.center_source == "given");
            CHECK(m.px_per_mm == Approx(sp.truth.px_per_mm).epsilon(0.005));
            CHECK(m.Rr == Approx((m.R_inf_mm - sc.R_i_mm) / sc.R_i_mm));
            CHECK(m.spread_mm > 0);
        }
    }
}

TEST_CASE("the tube axis from the photo before the lift", "[vision][pile][before]") {
    synth::PileScene sc = small_scene();
    sc.background = synth::Background::card;
    sc.tilt_deg = 12;
    sc.azimuth_deg = 100;
    sc.deposit_offset_mm = {7, 4}; // the deposit is not centred on the axis
    std::mt19937_64 rng(21);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng, true);
    const std::string before = tmp_path("before21.png");
    REQUIRE(cv::imwrite(before, sp.before));
    PileSettings s = settings_for(sc);
    s.before_photo = before;
    const PileMeasurement m = measure_pile(make_photo(sp.photo, "after21"), s);
    CHECK(m.center_source == "before");
    CHECK(cv::norm(m.center_px - sp.truth.center_px) / sp.truth.px_per_mm < 0.5); // mm
    CHECK(m.tube_radius_mm == Approx(sc.R_i_mm).margin(2.0));
    const Errors e = errors(m, sp.truth);
    INFO("R_inf error " << e.R_inf_pct << " %, max |r_k error| " << e.max_r_mm << " mm");
    CHECK(std::abs(e.R_inf_pct) <= 1.0);
    CHECK(e.max_r_mm <= 1.5);
}

TEST_CASE("without an axis the centroid is used, flagged, and is not the axis",
          "[vision][pile][centroid]") {
    synth::PileScene sc = small_scene();
    sc.deposit_offset_mm = {9, -6}; // an off-centre pile: the centroid is 11 mm off the axis
    std::mt19937_64 rng(31);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const Photo photo = make_photo(sp.photo, "offcentre");
    PileSettings s = settings_for(sc);
    const PileMeasurement c = measure_pile(photo, s);
    CHECK(c.center_source == "centroid");
    REQUIRE(!c.warnings.empty());
    CHECK_THAT(c.warnings[0], Catch::Contains("weaker"));
    CHECK(cv::norm(c.center_px - sp.truth.centroid_px) < 0.5 * sp.truth.px_per_mm);
    // radii from the centroid miss the truth (which is taken from the axis) by far more than
    // the tolerance: the accuracy test above would fail with this centre
    CHECK(errors(c, sp.truth).max_r_mm > 3.0);
    s.center_px = sp.truth.center_px;
    const PileMeasurement a = measure_pile(photo, s);
    CHECK(a.center_source == "given");
    CHECK(errors(a, sp.truth).max_r_mm <= 1.5);
}

TEST_CASE("rendered-like picture with a scale sidecar", "[vision][pile][sidecar]") {
    synth::PileScene sc = small_scene();
    sc.background = synth::Background::paper;
    sc.target = synth::Target::none;
    sc.light_gradient = 0;
    sc.shadow = 0;
    sc.stray_grains = 0;
    sc.noise = 1;
    sc.blur_px = 0.5;
    sc.jpeg_quality = 0;
    sc.axis_offset_px = {-40, 25};
    std::mt19937_64 rng(41);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const std::string png = tmp_path("render41.png"), json = tmp_path("render41.json");
    REQUIRE(cv::imwrite(png, sp.photo));
    {
        std::ofstream f(json);
        f << "{\"view\": \"lab\", \"px_per_mm\": " << sc.px_per_mm << ", \"center_px\": ["
          << sp.truth.center_px.x << ", " << sp.truth.center_px.y << "], \"image_size\": ["
          << sp.photo.cols << ", " << sp.photo.rows << "], \"R_i_mm\": 23.0, \"time_s\": 1.5}\n";
    }
    PileSettings s;
    s.sidecar = json;
    const PileMeasurement m = measure_pile(load_photo(png), s);
    CHECK(m.center_source == "sidecar");
    CHECK(m.scale_source == "sidecar");
    CHECK(m.R_i_mm == 23.0);
    CHECK(std::isfinite(m.Rr));
    const Errors e = errors(m, sp.truth);
    INFO("R_inf error " << e.R_inf_pct << " %, max |r_k error| " << e.max_r_mm << " mm");
    CHECK(std::abs(e.R_inf_pct) <= 1.0);
    CHECK(e.max_r_mm <= 1.5);
}

TEST_CASE("r_k runs counter-clockwise on screen from the +x axis", "[vision][pile][directions]") {
    // a textured ellipse, semi-axes 60 and 30 mm, its long axis turned 30 deg counter-clockwise
    // (on screen, y up) from +x: r1 (45 deg) is long, r3 (135 deg) is short
    const double ppm = 4, a = 60, b = 30, rot = 30 * CV_PI / 180;
    cv::Mat img(900, 1200, CV_8UC3, cv::Scalar(225, 228, 230));
    cv::RNG rng(5);
    cv::Mat noise(img.size(), CV_8UC3);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 60);
    cv::Mat mask = cv::Mat::zeros(img.size(), CV_8U);
    const cv::Point2d c(600, 450);
    cv::ellipse(mask, cv::RotatedRect(c, cv::Size2f(2 * a * ppm, 2 * b * ppm), -30), 255,
                cv::FILLED);
    cv::Mat pile(img.size(), CV_8UC3, cv::Scalar(70, 110, 150));
    pile += noise;
    pile.copyTo(img, mask);
    cv::GaussianBlur(img, img, cv::Size(0, 0), 0.8);
    PileSettings s;
    s.scale.kind = ScaleSpec::Kind::px_per_mm;
    s.scale.px_per_mm = ppm;
    s.center_px = c;
    const PileMeasurement m = measure_pile(make_photo(img, "ellipse"), s);
    for (int k = 0; k < 8; ++k) {
        const double phi = k * CV_PI / 4 - rot; // angle from the long axis
        const double r =
            1 / std::sqrt(std::pow(std::cos(phi) / a, 2) + std::pow(std::sin(phi) / b, 2));
        INFO("k = " << k);
        CHECK(m.radii_mm[static_cast<std::size_t>(k)] == Approx(r).margin(0.6));
    }
    CHECK(m.radii_mm[1] > m.radii_mm[3] + 15);
    // the ray ends lie on screen where the convention says: r2 straight up
    CHECK(m.ray_end_px[2].y < c.y - 20 * ppm);
    CHECK(std::abs(m.ray_end_px[2].x - c.x) < 1);
}

TEST_CASE("annotated image shows outline and radii", "[vision][pile][annotate]") {
    synth::PileScene sc = small_scene();
    std::mt19937_64 rng(51);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const Photo photo = make_photo(sp.photo, "annot");
    PileSettings s = settings_for(sc);
    s.center_px = sp.truth.center_px;
    const PileMeasurement m = measure_pile(photo, s);
    const cv::Mat a = annotate(photo, m);
    REQUIRE(a.size() == sp.photo.size());
    CHECK(m.outline_px.size() > 100);
    // the outline is drawn in green at one of its points
    const cv::Point p = m.outline_px[m.outline_px.size() / 3];
    const cv::Vec3b px = a.at<cv::Vec3b>(p);
    CHECK(px[1] > 200);
    CHECK(px[0] < 80);
    CHECK(cv::imwrite(tmp_path("annotated51.png"), a));
}

TEST_CASE("the generated shadows defeat the Otsu baseline", "[vision][pile][baseline]") {
    // the reason for the default method: on a coloured table under a large soft shadow the
    // grey-threshold baseline of the anchors is far off (or finds no pile), lda is not
    synth::PileScene sc = small_scene();
    sc.background = synth::Background::card;
    sc.extra_shadow = 0.35;
    sc.shadow = 0.35;
    sc.tilt_deg = 12;
    std::mt19937_64 rng(91);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const Photo photo = make_photo(sp.photo, "shadowed");
    PileSettings s = settings_for(sc);
    s.center_px = sp.truth.center_px;
    s.segment.method = SegmentMethod::otsu;
    bool otsu_ok = false;
    try {
        const Errors e = errors(measure_pile(photo, s), sp.truth);
        otsu_ok = std::abs(e.R_inf_pct) <= 1.0 && e.max_r_mm <= 1.5;
    } catch (const VisionError&) {
        otsu_ok = false;
    }
    CHECK_FALSE(otsu_ok);
    s.segment.method = SegmentMethod::lda;
    const Errors e = errors(measure_pile(photo, s), sp.truth);
    CHECK(std::abs(e.R_inf_pct) <= 1.0);
    CHECK(e.max_r_mm <= 1.5);
}

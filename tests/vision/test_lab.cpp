// SPDX-License-Identifier: MIT
// Issue 15, what a lab films and photographs: plain box carts at 2-15 deg raised at 1-2.5 deg/s
// (hinge left or right, carts that slide out of the picture), an inclinometer's angle log, clear
// glass on white paper, glass-sand mixtures on light paper, piles cut by the frame. The cases
// come from synth::lab_tilt_scene / lab_pile_scene at reduced size, one clear-glass photo at
// full size (the full-size table is bench_vision lab-tilt / lab-piles, vision/README.md); the
// bounds are those of the issue: theta_s within 0.3 deg, R_inf within 1 %, every r_k within
// 1.5 mm, else a clear refusal.
#include <algorithm>
#include <cmath>

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vision/tilt.h"

#include "tests/vision/fixtures.h"

using namespace pilelab::vision;
using namespace pilelab::vision::test;

namespace {

TiltTrial run_tilt(int i, synth::SynthTilt* out = nullptr, TiltSettings s = {}) {
    const synth::TiltScene sc = synth::lab_tilt_scene(i, false);
    std::mt19937_64 rng(900 + static_cast<unsigned>(i));
    synth::SynthTilt v = synth::make_tilt_video(sc, rng);
    const TiltTrial t = analyse_tilt_frames(v.frames, sc.fps, s, "lab" + std::to_string(i));
    if (out) *out = std::move(v);
    return t;
}

PileSettings lab_settings(const synth::PileScene& sc, const synth::SynthPile& sp) {
    PileSettings s;
    s.scale.kind = ScaleSpec::Kind::px_per_mm; // straight above, resolution and axis given
    s.scale.px_per_mm = sc.px_per_mm;
    s.center_px = sp.truth.center_px;
    s.R_i_mm = sc.R_i_mm;
    s.H_i_mm = 50;
    return s;
}

/// What a photo within the bounds is reported as: every direction with a clear edge; every
/// direction unreliable (the edge shows the table through it, below the resolution at which the
/// beads' rims are read); or the edge read from the rims, every direction reliable.
enum class Expect { clear, flagged, rims };

/// The reduced-size scene `i` of condition `c` at `px_per_mm` (same field, grains and light).
synth::PileScene lab_scene_at(synth::LabPile c, int i, double px_per_mm) {
    synth::PileScene sc = synth::lab_pile_scene(c, i, false);
    const double k = px_per_mm / sc.px_per_mm;
    sc.image_size = cv::Size(static_cast<int>(sc.image_size.width * k),
                             static_cast<int>(sc.image_size.height * k));
    sc.axis_offset_px *= k;
    sc.px_per_mm = px_per_mm;
    return sc;
}

void check_scene(const synth::PileScene& sc, std::mt19937_64 rng, Expect expect,
                 const char* features = nullptr) {
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const PileMeasurement m = measure_pile(make_photo(sp.photo, "lab"), lab_settings(sc, sp));
    const Errors e = errors(m, sp.truth);
    INFO(sc.px_per_mm << " px/mm: R_inf " << m.R_inf_mm << " mm (truth " << sp.truth.R_inf_mm
                      << "), error " << e.R_inf_pct << " %, max |r_k error| " << e.max_r_mm
                      << " mm, " << m.segmentation << ", see-through " << m.see_through_mean);
    CHECK(std::abs(e.R_inf_pct) <= 1.0);
    CHECK(e.max_r_mm <= 1.5);
    CHECK(m.cut_directions.empty());
    CHECK(m.translucent_edge == (expect != Expect::clear));
    if (expect == Expect::flagged) {
        for (double conf : m.confidence) CHECK(conf <= 0.25);
        CHECK(m.unreliable_directions.size() == 8);
        CHECK(m.rim_directions.empty());
    } else {
        for (double conf : m.confidence) CHECK(conf > 0.3); // clear edges are reported as such
        CHECK(m.unreliable_directions.empty());
        CHECK(m.rim_directions.size() == (expect == Expect::rims ? 8u : 0u));
    }
    if (features) CHECK_THAT(m.segmentation, Catch::Contains(features));
    // below 24 px per grain (12 px/mm for 2 mm grains) the photo is said to be coarse
    const bool coarse = m.px_per_mm < 12.0; // the settings' grain: 2 mm
    CHECK(std::any_of(m.warnings.begin(), m.warnings.end(), [](const std::string& w) {
              return w.find("px per grain") != std::string::npos;
          }) == coarse);
}

void check_pile(synth::LabPile c, int i, Expect expect, const char* features = nullptr,
                bool full_size = false) {
    INFO("case " << i);
    check_scene(synth::lab_pile_scene(c, i, full_size),
                std::mt19937_64(3000 + 100 * static_cast<unsigned>(c) + static_cast<unsigned>(i)),
                expect, features);
}

} // namespace

TEST_CASE("plain box carts at low angles and slow tilts", "[vision][tilt][lab]") {
    // 16: 2.4 deg at 1.1 deg/s, hinge left; 11: 4.3 deg at 1.0 deg/s, hinge right, a white cart
    // that slides out of the picture; 22: 5.3 deg, a grey cart between a dark plate and a light
    // wall; 13: 14.0 deg at 1.3 deg/s, hinge right
    for (int i : {16, 11, 22, 13}) {
        const synth::TiltScene sc = synth::lab_tilt_scene(i, false);
        synth::SynthTilt v;
        const TiltTrial t = run_tilt(i, &v);
        INFO("case " << i << ": theta_s " << sc.theta_s_deg << " deg at "
                     << sc.rate_deg_per_frame * sc.fps << " deg/s, measured " << t.theta_s_deg
                     << ", onset frame " << t.onset_frame << " (truth " << v.truth.onset_frame
                     << ")");
        CHECK(std::abs(t.theta_s_deg - sc.theta_s_deg) <= 0.3);
        CHECK(t.theta_threshold_deg >= t.theta_s_deg - 0.05); // an upper bound
        CHECK(t.angle_source == "video");
        for (std::size_t f = 0; f < v.frames.size(); f += 7) // the plate angle, either side
            REQUIRE(std::abs(t.theta_deg[f] - v.truth.theta_deg[f]) < 0.1);
        if (!sc.cart_stops) { // it left the picture: tracked until then, and said so
            REQUIRE(std::isnan(t.slide_px.back()));
            REQUIRE(!t.warnings.empty());
            CHECK_THAT(t.warnings.back(), Catch::Contains("left the picture"));
        }
    }
}

TEST_CASE("an inclinometer's angle log gives the angle", "[vision][tilt][lab][angles]") {
    const int i = 9; // 7.7 deg at 2.2 deg/s, hinge right
    const synth::TiltScene sc = synth::lab_tilt_scene(i, false);
    synth::SynthTilt v;
    run_tilt(i, &v);
    // the phone's clock started 2.5 s before the video; it reads 0.4 deg high (its zero), at
    // 10 Hz, with semicolons and a header as phone apps write them
    const std::string log = tmp_path("angles_lab.csv");
    {
        std::ofstream out(log);
        out << "\"Time (s)\";\"Inclination (deg)\"\n";
        for (int k = 0; k * 0.1 < 2.5 + v.frames.size() / sc.fps; ++k) {
            const double t = k * 0.1, video_t = t - 2.5;
            const double th = sc.theta0_deg + sc.rate_deg_per_frame * sc.fps * video_t;
            out << t << ";" << th + 0.4 << "\n";
        }
    }
    TiltSettings s;
    s.angle_log = log;
    s.angle_log_offset_s = 2.5;
    s.protractor_offset_deg = 0.4;
    const TiltTrial t = run_tilt(i, nullptr, s);
    INFO("from the log " << t.theta_s_deg << ", from the video " << t.theta_video_deg);
    CHECK(t.angle_source == "angle log");
    CHECK(std::abs(t.theta_s_deg - sc.theta_s_deg) <= 0.3);
    CHECK(std::abs(t.theta_video_deg - sc.theta_s_deg) <= 0.5); // the video is not the source
    CHECK(t.warnings.empty());
    // the log must cover the onset, and its lines must be times and angles
    s.angle_log_offset_s = 60;
    CHECK_THROWS_WITH(run_tilt(i, nullptr, s),
                      Catch::Contains("angles_lab.csv") && Catch::Contains("--angle-log-offset"));
    const std::string bad = tmp_path("angles_bad.csv");
    std::ofstream(bad) << "time,angle\n0,1\n0.1,x\n";
    CHECK_THROWS_WITH(read_angle_log(bad), Catch::Contains("angles_bad.csv:3"));
    std::ofstream(bad) << "0,1\n0.2,2\n0.1,3\n";
    CHECK_THROWS_WITH(read_angle_log(bad), Catch::Contains("times must increase"));
    const Run r = run_pilelab("tilt \"" + bad + "x\" --json");
    CHECK(r.code == 2);
}

TEST_CASE("tilt videos that cannot be measured say what was not found",
          "[vision][tilt][lab][bad]") {
    synth::TiltScene sc = synth::lab_tilt_scene(16, false);
    std::mt19937_64 rng(5);
    // motion: the video ends before the slide
    synth::SynthTilt v = synth::make_tilt_video(sc, rng);
    v.frames.resize(static_cast<std::size_t>(v.truth.onset_frame) - 3);
    CHECK_THROWS_WITH(analyse_tilt_frames(v.frames, 30, TiltSettings{}, "still"),
                      Catch::Contains("still: the cart never slides"));
    // cart: a cart the colour of the wall
    sc.cart_bgr = sc.wall_bgr;
    sc.wall_gradient = 0;
    v = synth::make_tilt_video(sc, rng);
    CHECK_THROWS_WITH(analyse_tilt_frames(v.frames, 30, TiltSettings{}, "ghost"),
                      Catch::Contains("ghost: no cart found") &&
                          Catch::Contains("differs from the wall"));
    // plate: a plate as light as the wall
    sc = synth::lab_tilt_scene(16, false);
    sc.plate_bgr = sc.wall_bgr;
    v = synth::make_tilt_video(sc, rng);
    CHECK_THROWS_WITH(analyse_tilt_frames(v.frames, 30, TiltSettings{}, "pale"),
                      Catch::Contains("pale: no plate found") && Catch::Contains("dark bar"));
}

TEST_CASE("clear glass beads on white paper", "[vision][pile][lab]") {
    // at 5 px/mm, measured within the bounds, but reported as unreliable: the outer band shows
    // the paper, and the beads' rims are not resolved (10 px per grain, less than 16)
    for (int i : {0, 1}) check_pile(synth::LabPile::glass_on_white, i, Expect::flagged);
}

TEST_CASE("an edge that shows the table through it: no radius is reported as reliable",
          "[vision][pile][lab]") {
    // Reduced size (5 px/mm), clear beads on light paper: the outermost beads of one layer
    // look like the paper to every classifier, and the outline lies a grain or two inside with
    // a clear edge. These directions were reported at confidence 1.00: glass case 6 r5 3.9 mm
    // short, mixture case 10 r5 2.7 mm short, cut case 22 r1 2.5 mm short.
    struct Case {
        synth::LabPile c;
        int i;
        std::size_t k;
    };
    for (const Case& t :
         {Case{synth::LabPile::glass_on_white, 6, 5}, Case{synth::LabPile::mixture_on_light, 10, 5},
          Case{synth::LabPile::cut_by_frame, 22, 1}}) {
        const synth::PileScene sc = synth::lab_pile_scene(t.c, t.i, false);
        std::mt19937_64 rng(3000 + 100 * static_cast<unsigned>(t.c) + static_cast<unsigned>(t.i));
        const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
        PileSettings s = lab_settings(sc, sp);
        s.allow_cut = t.c == synth::LabPile::cut_by_frame;
        const PileMeasurement m = measure_pile(make_photo(sp.photo, "lab"), s);
        const double err = m.radii_mm[t.k] - sp.truth.radii_mm[t.k];
        INFO("case " << t.i << " r" << t.k << ": error " << err << " mm, confidence "
                     << m.confidence[t.k] << ", see-through " << m.see_through_mean);
        REQUIRE(std::abs(err) > 1.5); // the wrong number this test is about
        CHECK(m.translucent_edge);
        CHECK(m.confidence[t.k] < 0.3);
        CHECK(std::find(m.unreliable_directions.begin(), m.unreliable_directions.end(),
                        static_cast<int>(t.k)) != m.unreliable_directions.end());
        CHECK(std::any_of(m.warnings.begin(), m.warnings.end(), [](const std::string& w) {
            return w.find("show the table through them") != std::string::npos;
        }));
    }
    // sand on the same paper: opaque grains, nothing flagged
    const synth::PileScene sc = synth::lab_pile_scene(synth::LabPile::sand_on_light, 0, false);
    std::mt19937_64 rng(3200);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const PileMeasurement m = measure_pile(make_photo(sp.photo, "sand"), lab_settings(sc, sp));
    CHECK_FALSE(m.translucent_edge);
    CHECK(m.see_through_mean < 0.05);
    CHECK(m.unreliable_directions.empty());
}

TEST_CASE("clear glass on white paper at full size: the edge from the beads' rims",
          "[vision][pile][lab][full]") {
    // Full size (15.7 px/mm, 16.2 MP): the outermost beads lie in one layer and show the paper
    // through them; only their rims and highlights (texture) tell them from the paper. The
    // discriminant with the texture classifier ("texture alone", which made case 4 right at
    // the working resolution) still lost the faintest edge beads here: r4 2.86 mm short, R_inf
    // -1.19 %, every direction capped as unreliable by the see-through flag. Read from the
    // beads' dark rims at the photo's own resolution, the edge is within 0.5 mm everywhere and
    // no direction is flagged.
    check_pile(synth::LabPile::glass_on_white, 9, Expect::rims, "texture alone", true);
}

TEST_CASE("clear glass on white paper at 8 px/mm: the edge from the beads' rims",
          "[vision][pile][lab]") {
    // The reduced-size scene 10 at 8 px/mm (16 px per grain, 2.8 MP): the discriminant's
    // outline lay a row of faint beads inside along r6 (2.79 mm short, R_inf -1.31 %), every
    // radius flagged; from the rims: within 0.6 mm, all reliable.
    check_scene(lab_scene_at(synth::LabPile::glass_on_white, 10, 8.0), std::mt19937_64(3000 + 10),
                Expect::rims);
    // scene 6 at 8 px/mm: a missing bead at the edge leaves a notch between the rims of its
    // neighbours along r5 (1.7 mm short): that direction is flagged, the others are not
    const synth::PileScene sc = lab_scene_at(synth::LabPile::glass_on_white, 6, 8.0);
    std::mt19937_64 rng(3000 + 6);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const PileMeasurement m = measure_pile(make_photo(sp.photo, "notch"), lab_settings(sc, sp));
    INFO("r5 " << m.radii_mm[5] << " mm (truth " << sp.truth.radii_mm[5] << "), notch "
               << m.rim_notch_mm[5] << " mm");
    REQUIRE(m.rim_directions.size() == 8);
    CHECK(m.confidence[5] <= 0.25);
    CHECK(std::find(m.unreliable_directions.begin(), m.unreliable_directions.end(), 5) !=
          m.unreliable_directions.end());
    CHECK(m.unreliable_directions.size() <= 2);
    for (std::size_t k = 0; k < 8; ++k)
        if (m.confidence[k] >= 0.3) CHECK(std::abs(m.radii_mm[k] - sp.truth.radii_mm[k]) <= 1.5);
    CHECK(std::any_of(m.warnings.begin(), m.warnings.end(),
                      [](const std::string& w) { return w.find("notch") != std::string::npos; }));
}

TEST_CASE("glass-sand mixture on light paper", "[vision][pile][lab]") {
    check_pile(synth::LabPile::mixture_on_light, 0, Expect::clear);
    check_pile(synth::LabPile::mixture_on_light, 2, Expect::flagged); // clear beads at the edge
}

TEST_CASE("sand on light paper", "[vision][pile][lab]") {
    check_pile(synth::LabPile::sand_on_light, 0, Expect::clear);
    // a large soft shadow over a quarter of the scene: the table just outside the edge varies
    // so much there that part of the sand's outer band falls within its colour spread, and
    // the photo is flagged although its radii are within the bounds (a false alarm)
    check_pile(synth::LabPile::sand_on_light, 1, Expect::flagged);
}

TEST_CASE("a pile cut by the frame: refused, or measured where whole", "[vision][pile][lab][cut]") {
    const synth::PileScene sc = synth::lab_pile_scene(synth::LabPile::cut_by_frame, 0, false);
    std::mt19937_64 rng(3300);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const Photo photo = make_photo(sp.photo, "cut");
    PileSettings s = lab_settings(sc, sp);
    // the pile runs off the bottom edge: r6 (270 deg) and r7 (315 deg) are cut
    CHECK_THROWS_WITH(measure_pile(photo, s),
                      Catch::Contains("cut: the pile runs out of the photo") &&
                          Catch::Contains("r6 (270 deg)") && Catch::Contains("--allow-cut") &&
                          !Catch::Contains("max-radius"));
    try {
        measure_pile(photo, s);
    } catch (const PileFailure& f) { // what was found comes with the failure, for the overlay
        CHECK(f.partial.outline_px.size() > 20);
        CHECK(f.partial.center_source == "given");
        CHECK_FALSE(annotate(photo, f.partial).empty());
    }
    s.allow_cut = true;
    const PileMeasurement m = measure_pile(photo, s);
    REQUIRE(m.cut_directions == std::vector<int>{6, 7});
    CHECK(m.cut_reason == std::vector<std::string>{"image border", "image border"});
    double truth = 0, worst = 0;
    for (std::size_t k = 0; k < 6; ++k) {
        truth += sp.truth.radii_mm[k] / 6;
        worst = std::max(worst, std::abs(m.radii_mm[k] - sp.truth.radii_mm[k]));
        CHECK(m.confidence[k] > 0.3);
    }
    CHECK(std::isnan(m.radii_mm[6]));
    CHECK(m.confidence[6] == 0);
    CHECK(std::abs(m.R_inf_mm / truth - 1) <= 0.01);
    CHECK(worst <= 1.5);
    CHECK_THAT(m.warnings[0], Catch::Contains("not measured"));
    // a whole pile beyond --max-radius is named as such, not as the image border
    const synth::PileScene whole = synth::lab_pile_scene(synth::LabPile::sand_on_light, 1, false);
    std::mt19937_64 rng2(3201);
    const synth::SynthPile wp = synth::make_pile_photo(whole, rng2);
    PileSettings near = lab_settings(whole, wp);
    near.max_radius_mm = 45;
    CHECK_THROWS_WITH(measure_pile(make_photo(wp.photo, "near"), near),
                      Catch::Contains("farther than --max-radius 45 mm") &&
                          !Catch::Contains("image border"));
}

TEST_CASE("an edge within the filters' reach of the photo's edge counts as cut",
          "[vision][pile][lab][cut]") {
    // the grain-sized feature filters see the black beyond the photo within about a grain of
    // its edge: a direction whose edge lies there is cut, one a few grains away is measured
    const synth::PileScene sc = synth::lab_pile_scene(synth::LabPile::sand_on_light, 0, false);
    std::mt19937_64 rng(3200);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    PileSettings s = lab_settings(sc, sp);
    s.allow_cut = true;
    const PileMeasurement whole = measure_pile(make_photo(sp.photo, "whole"), s);
    REQUIRE(whole.cut_directions.empty());
    const double edge_x = whole.ray_end_px[0].x; // r0 runs along the photo's +x
    for (const double gap_mm : {4.5, 12.0}) {
        const int w = static_cast<int>(std::lround(edge_x + gap_mm * sc.px_per_mm));
        REQUIRE(w < sp.photo.cols);
        const cv::Mat cropped = sp.photo(cv::Rect(0, 0, w, sp.photo.rows)).clone();
        const PileMeasurement m = measure_pile(make_photo(cropped, "cropped"), s);
        const bool r0_cut = std::find(m.cut_directions.begin(), m.cut_directions.end(), 0) !=
                            m.cut_directions.end();
        INFO("gap " << gap_mm << " mm, r0 " << m.radii_mm[0] << " mm, truth "
                    << sp.truth.radii_mm[0]);
        if (gap_mm < 5) {
            CHECK(r0_cut);
            CHECK(std::isnan(m.radii_mm[0]));
        } else {
            CHECK_FALSE(r0_cut);
            CHECK(std::abs(m.radii_mm[0] - sp.truth.radii_mm[0]) <= 1.5);
        }
    }
}

TEST_CASE("measure-pile: the overlay of a failure, --allow-cut in the JSON",
          "[vision][pile][lab][cli]") {
    const synth::PileScene sc = synth::lab_pile_scene(synth::LabPile::cut_by_frame, 0, false);
    std::mt19937_64 rng(3300);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const std::string photo = tmp_path("cut_lab.png"), overlay = tmp_path("cut_lab_overlay.png");
    REQUIRE(cv::imwrite(photo, sp.photo));
    std::filesystem::remove(overlay);
    char center[64];
    std::snprintf(center, sizeof center, "%.2f,%.2f", sp.truth.center_px.x, sp.truth.center_px.y);
    const std::string common = "measure-pile \"" + photo + "\" --px-per-mm " +
                               std::to_string(sc.px_per_mm) + " --center " + center;
    const Run r = run_pilelab(common + " --annotate \"" + overlay + "\"");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("runs out of the photo"));
    CHECK(std::filesystem::exists(overlay));
    const Run j = run_pilelab(common + " --allow-cut --json");
    CHECK(j.code == 0);
    CHECK_THAT(j.out, Catch::Contains("\"cut_directions\": [6, 7]") && Catch::Contains("null") &&
                          Catch::Contains("\"confidence\""));
}

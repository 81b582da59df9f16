// SPDX-License-Identifier: MIT
// Bad input never gives a number: unreadable or empty images, no marker, a pile touching the
// border, no pile, no scale. Through the library and through the pilelab executable (exit 2).
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/vision/fixtures.h"

using namespace pilelab::vision;
using namespace pilelab::vision::test;

TEST_CASE("unreadable, empty and missing photos", "[vision][bad]") {
    const std::string missing = tmp_path("no_such_photo.jpg");
    CHECK_THROWS_WITH(load_photo(missing),
                      Catch::Contains(missing) && Catch::Contains("no such file"));
    const std::string empty = tmp_path("empty.jpg");
    std::ofstream(empty).close();
    CHECK_THROWS_WITH(load_photo(empty), Catch::Contains(empty) && Catch::Contains("empty file"));
    const std::string text = tmp_path("text.jpg");
    std::ofstream(text) << "this is not a JPEG\n";
    CHECK_THROWS_WITH(load_photo(text),
                      Catch::Contains(text) && Catch::Contains("cannot read the image"));
    CHECK_THROWS_WITH(make_photo(cv::Mat(), "blank"),
                      Catch::Contains("blank") && Catch::Contains("empty image"));
    CHECK_THROWS_WITH(make_photo(cv::Mat(10, 10, CV_32FC3), "float"), Catch::Contains("8-bit"));
}

TEST_CASE("no marker, missing scale, bad options", "[vision][bad]") {
    synth::PileScene sc = small_scene();
    sc.target = synth::Target::none;
    std::mt19937_64 rng(71);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const Photo photo = make_photo(sp.photo, "nomarker.jpg");
    PileSettings s;
    s.scale.kind = ScaleSpec::Kind::marker;
    s.scale.marker_id = 7;
    s.scale.marker_mm = 40;
    CHECK_THROWS_WITH(measure_pile(photo, s), Catch::Contains("nomarker.jpg") &&
                                                  Catch::Contains("no ArUco marker with id 7"));
    PileSettings none;
    CHECK_THROWS_WITH(measure_pile(photo, none),
                      Catch::Contains("nomarker.jpg") && Catch::Contains("no scale given"));
    PileSettings neg;
    neg.scale.kind = ScaleSpec::Kind::px_per_mm;
    neg.scale.px_per_mm = -2;
    CHECK_THROWS_WITH(measure_pile(photo, neg), Catch::Contains("--px-per-mm must be > 0"));
    PileSettings outside;
    outside.scale.kind = ScaleSpec::Kind::px_per_mm;
    outside.scale.px_per_mm = 4;
    outside.center_px = cv::Point2d(5000, 100);
    CHECK_THROWS_WITH(measure_pile(photo, outside), Catch::Contains("outside"));
}

TEST_CASE("a pile touching the border is refused", "[vision][bad]") {
    synth::PileScene sc = small_scene();
    sc.axis_offset_px = {470, 0}; // the pile (radius ~ 220 px) runs off the right edge
    sc.target_at = {0.12, 0.15};
    std::mt19937_64 rng(72);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    PileSettings s = settings_for(sc);
    s.center_px = sp.truth.center_px;
    CHECK_THROWS_WITH(measure_pile(make_photo(sp.photo, "cut.jpg"), s),
                      Catch::Contains("cut.jpg") && Catch::Contains("runs out of the photo") &&
                          Catch::Contains("r0 (0 deg)") && Catch::Contains("--allow-cut") &&
                          !Catch::Contains("max-radius"));
    // and the same photo through the centroid fallback
    s.center_px.reset();
    CHECK_THROWS_WITH(measure_pile(make_photo(sp.photo, "cut.jpg"), s),
                      Catch::Contains("runs out of the photo") && Catch::Contains("no tube axis"));
}

TEST_CASE("no pile in the picture", "[vision][bad]") {
    synth::PileScene sc = small_scene();
    sc.R_mean_mm = 1.5; // a few grains, not a pile
    sc.lobes = 0;
    sc.stray_grains = 0;
    std::mt19937_64 rng(73);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    PileSettings s = settings_for(sc);
    s.center_px = sp.truth.center_px;
    CHECK_THROWS_WITH(measure_pile(make_photo(sp.photo, "table.jpg"), s),
                      Catch::Contains("table.jpg") && Catch::Contains("pile not found"));
    s.center_px.reset();
    CHECK_THROWS_WITH(measure_pile(make_photo(sp.photo, "table.jpg"), s),
                      Catch::Contains("table.jpg") && Catch::Contains("pile not found"));
}

TEST_CASE("pilelab measure-pile exits 2 with a message naming the photo", "[vision][bad][cli]") {
    synth::PileScene sc = small_scene();
    sc.target = synth::Target::none;
    std::mt19937_64 rng(74);
    const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
    const std::string photo = tmp_path("cli_nomarker.jpg");
    REQUIRE(cv::imwrite(photo, sp.photo));
    Run r = run_pilelab("measure-pile \"" + photo + "\" --marker 7:40 --json");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains(photo) && Catch::Contains("no ArUco marker"));
    CHECK(r.out.empty()); // never a silent number
    r = run_pilelab("measure-pile \"" + photo + "\" --center 640,480 --json");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("no scale given"));
    r = run_pilelab("measure-pile \"" + tmp_path("absent.jpg") + "\" --px-per-mm 4");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("absent.jpg") && Catch::Contains("no such file"));
    // several photos: every problem is listed, nothing is written
    const std::string table = tmp_path("cli_bad_table.csv");
    std::filesystem::remove(table);
    r = run_pilelab("measure-pile \"" + photo + "\" \"" + tmp_path("absent.jpg") +
                    "\" --marker 7:40 --material sand --R-i 23 --H-i 50 -o \"" + table + "\"");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("cli_nomarker.jpg") && Catch::Contains("absent.jpg") &&
                          Catch::Contains("2 of 2 photos"));
    CHECK(!std::filesystem::exists(table));
}

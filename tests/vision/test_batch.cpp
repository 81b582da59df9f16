// SPDX-License-Identifier: MIT
// Batch mode: option strings, materials, manifests, and a manifest measured by the pilelab
// executable into the run-out table (CSV and HDF5), read back with data/'s reader.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "data/experiment_table.h"
#include "vision/batch.h"

#include "tests/vision/fixtures.h"

using namespace pilelab::vision;
using namespace pilelab::vision::test;

TEST_CASE("option strings and materials", "[vision][batch]") {
    const ScaleSpec m = parse_marker_option("3:40.5");
    CHECK(m.kind == ScaleSpec::Kind::marker);
    CHECK(m.marker_id == 3);
    CHECK(m.marker_mm == 40.5);
    const ScaleSpec c = parse_checkerboard_option("7x5:20");
    CHECK(c.board_cols == 7);
    CHECK(c.board_rows == 5);
    CHECK(c.square_mm == 20);
    const ScaleSpec k = parse_length_option("10,20,110,20:25", false, 0);
    CHECK(k.length_mm == 25);
    CHECK(k.p2 == cv::Point2d(110, 20));
    const ScaleSpec t = parse_length_option("10,20,110,20", true, 46);
    CHECK(t.tube_points);
    CHECK(t.length_mm == 46);
    CHECK_THROWS_WITH(parse_marker_option("3"), Catch::Contains("ID:SIZE_MM"));
    CHECK_THROWS_WITH(parse_length_option("1,2,3:10", false, 0), Catch::Contains("four"));
    CHECK_THROWS_WITH(parse_point_option("1;2", "--center"), Catch::Contains("--center"));
    std::string mat;
    double f = -1;
    parse_material("glass", &mat, &f);
    CHECK((mat == "glass" && f == 1));
    parse_material("sand", &mat, &f);
    CHECK((mat == "sand" && f == 0));
    parse_material("1:1", &mat, &f);
    CHECK((mat == "mixture" && f == 0.5));
    parse_material("glass:sand=7:3", &mat, &f);
    CHECK((mat == "mixture" && f == Approx(0.7)));
    parse_material("0.9", &mat, &f);
    CHECK((mat == "mixture" && f == Approx(0.9)));
    CHECK_THROWS_WITH(parse_material("basalt", &mat, &f), Catch::Contains("unknown"));
    CHECK_THROWS_WITH(parse_material("1.5", &mat, &f), Catch::Contains("[0, 1]"));
}

TEST_CASE("manifest errors name the line and the column", "[vision][batch]") {
    const std::string p = tmp_path("manifest_bad.csv");
    std::ofstream(p)
        << "photo,material,R_i_mm,H_i_mm,marker\na.jpg,sand,23,50,7:40\nb.jpg,sand,23,-5,7:40\n";
    CHECK_THROWS_WITH(read_manifest(p, PileSettings{}, "PMMA"),
                      Catch::Contains("manifest_bad.csv") && Catch::Contains("line 3") &&
                          Catch::Contains("H_i_mm"));
    std::ofstream(p) << "photo,material,R_i_mm,H_i_mm,colour\na.jpg,sand,23,50,red\n";
    CHECK_THROWS_WITH(read_manifest(p, PileSettings{}, "PMMA"),
                      Catch::Contains("unknown column \"colour\""));
    std::ofstream(p) << "photo,material,R_i_mm\na.jpg,sand,23\n";
    CHECK_THROWS_WITH(read_manifest(p, PileSettings{}, "PMMA"),
                      Catch::Contains("missing column H_i_mm"));
    std::ofstream(p) << "photo,material,R_i_mm,H_i_mm,marker,px_per_mm\na.jpg,sand,23,50,7:40,4\n";
    CHECK_THROWS_WITH(read_manifest(p, PileSettings{}, "PMMA"),
                      Catch::Contains("one scale per row"));
    std::ofstream(p) << "photo,material,R_i_mm,H_i_mm\na.jpg,sand,23,50\n";
    CHECK_THROWS_WITH(read_manifest(p, PileSettings{}, "PMMA"), Catch::Contains("no scale given"));
}

TEST_CASE("manifest -> experiment table through pilelab", "[vision][batch][cli]") {
    const std::string dir = tmp_path("batch");
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir + "/photos");
    std::vector<synth::PileTruth> truth;
    const double H[] = {50, 20};
    for (int i = 0; i < 2; ++i) {
        synth::PileScene sc = small_scene();
        sc.grain = i == 0 ? synth::Grain::glass : synth::Grain::mixture;
        sc.background = synth::Background::card;
        sc.tilt_deg = 10.0 * i;
        std::mt19937_64 rng(81 + static_cast<std::uint64_t>(i));
        const synth::SynthPile sp = synth::make_pile_photo(sc, rng);
        REQUIRE(cv::imwrite(dir + "/photos/pile" + std::to_string(i) + ".jpg", sp.photo));
        truth.push_back(sp.truth);
    }
    {
        std::ofstream m(dir + "/manifest.csv");
        m << "# two piles\nphoto,id,material,base_material,R_i_mm,H_i_mm,marker,center\n";
        for (int i = 0; i < 2; ++i)
            m << "photos/pile" << i << ".jpg,pile" << i << "," << (i == 0 ? "glass" : "1:1")
              << ",PMMA,23," << H[i] << ",7:40,\"" << truth[static_cast<std::size_t>(i)].center_px.x
              << "," << truth[static_cast<std::size_t>(i)].center_px.y << "\"\n";
    }
    const Run r = run_pilelab("measure-pile --manifest \"" + dir + "/manifest.csv\" -o \"" + dir +
                              "/experiments.csv\" -o \"" + dir + "/experiments.h5\" --annotate \"" +
                              dir + "/annotated\" --json");
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK_THAT(r.out, Catch::StartsWith("[\n{") && Catch::Contains("\"radii_mm\"") &&
                          Catch::Contains("\"center_source\": \"given\""));
    CHECK(std::filesystem::exists(dir + "/annotated/pile0_annotated.png"));
    const auto csv = pilelab::data::read_runout_table(dir + "/experiments.csv");
    const auto h5 = pilelab::data::read_runout_table(dir + "/experiments.h5");
    REQUIRE(csv.size() == 2);
    REQUIRE(h5.size() == 2);
    for (std::size_t i = 0; i < 2; ++i) {
        CHECK(csv[i].id == "pile" + std::to_string(i));
        CHECK(csv[i].R_inf_m == Approx(h5[i].R_inf_m).epsilon(1e-6));
        CHECK(csv[i].R_inf_m == Approx(truth[i].R_inf_mm / 1000).epsilon(0.01));
        CHECK(csv[i].H_i_m == Approx(H[i] / 1000));
        CHECK(csv[i].R_i_m == Approx(0.023));
        CHECK(csv[i].base_material == "PMMA");
        CHECK(csv[i].center_source == "given");
        CHECK_THAT(csv[i].source, Catch::Contains("measure-pile"));
    }
    CHECK(csv[0].material == "glass");
    CHECK(csv[1].material == "mixture");
    CHECK(csv[1].fraction_1 == 0.5);
}

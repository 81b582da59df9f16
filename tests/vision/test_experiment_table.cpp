// SPDX-License-Identifier: MIT
// Experiment tables (data/experiment_table.h): CSV and HDF5 round trips with the same columns,
// and validation errors that name the file, the row and the column.
#include <cmath>
#include <fstream>

#include <catch2/catch.hpp>

#include "data/experiment_table.h"

#include "tests/vision/fixtures.h"

using namespace pilelab::data;
using pilelab::vision::test::tmp_path;

namespace {

RunoutRow sample_row(const std::string& id, double H_i_m) {
    RunoutRow r;
    r.id = id;
    r.material = "mixture";
    r.fraction_1 = 0.5;
    r.base_material = "PMMA";
    r.R_i_m = 0.023;
    r.H_i_m = H_i_m;
    r.R_inf_m = 0.075;
    r.R_inf_sd_m = 0.0021;
    for (std::size_t k = 0; k < 8; ++k) r.r_m[k] = 0.072 + 0.001 * static_cast<double>(k);
    r.px_per_mm = 4.5;
    r.center_source = "before";
    r.photo = "photos/mix, H50.jpg"; // a comma: quoted in CSV
    r.source = "pilelab test";
    return r;
}

std::string write_text(const std::string& name, const std::string& text) {
    const std::string p = tmp_path(name);
    std::ofstream(p) << text;
    return p;
}

const char* header = "id,material,fraction_1,base_material,R_i_m,H_i_m,R_inf_m\n";

} // namespace

TEST_CASE("run-out table round trip, CSV and HDF5", "[data][table]") {
    std::vector<RunoutRow> rows = {sample_row("mix_H50", 0.05), sample_row("mix_H20", 0.02)};
    rows[1].material = "glass";
    rows[1].fraction_1 = 1;
    rows[1].R_inf_sd_m = table_nan; // not measured
    rows[1].r_m.fill(table_nan);
    rows[1].center_source = "";
    for (const char* ext : {".csv", ".h5"}) {
        const std::string p = tmp_path(std::string("runout") + ext);
        write_runout_table(p, rows);
        const auto back = read_runout_table(p);
        REQUIRE(back.size() == 2);
        CHECK(back[0].id == "mix_H50");
        CHECK(back[0].material == "mixture");
        CHECK(back[0].fraction_1 == 0.5);
        CHECK(back[0].H_i_m == Approx(0.05));
        CHECK(back[0].R_inf_sd_m == Approx(0.0021));
        CHECK(back[0].r_m[7] == Approx(0.079));
        CHECK(back[0].photo == "photos/mix, H50.jpg");
        CHECK(back[0].center_source == "before");
        CHECK(back[0].alpha() == Approx(0.05 / 0.023));
        CHECK(back[0].Rr() == Approx((0.075 - 0.023) / 0.023));
        CHECK(std::isnan(back[1].R_inf_sd_m));
        CHECK(std::isnan(back[1].r_m[0]));
        CHECK(back[1].material == "glass");
    }
}

TEST_CASE("a run-out row with the eight radii but no R_inf_sd_m gets their sample sd",
          "[data][table]") {
    // radii 72 ... 79 mm: mean 75.5 mm, sample sd sqrt(42 / 7) = sqrt(6) mm
    std::string csv = "id,material,fraction_1,base_material,R_i_m,H_i_m,R_inf_m,r0_m,r1_m,r2_m,"
                      "r3_m,r4_m,r5_m,r6_m,r7_m\n"
                      "all8,sand,0,PMMA,0.023,0.05,0.0755";
    auto radii = [&csv](int skip) {
        for (int k = 0; k < 8; ++k) {
            csv += ',';
            if (k != skip) csv += std::to_string(0.072 + 0.001 * k);
        }
        csv += '\n';
    };
    radii(-1);
    csv += "seven,sand,0,PMMA,0.023,0.04,0.0755";
    radii(3);
    const auto rows = read_runout_table(write_text("t_sd8.csv", csv));
    REQUIRE(rows.size() == 2);
    CHECK(rows[0].R_inf_sd_m == Approx(std::sqrt(6.0) * 1e-3).epsilon(1e-9));
    CHECK(std::isnan(rows[1].R_inf_sd_m)); // a radius missing: not measured
}

TEST_CASE("tilt table round trip", "[data][table]") {
    TiltRow r;
    r.id = "glass_PMMA";
    r.material = "glass";
    r.base_material = "PMMA";
    r.n_trials = 5;
    r.theta_s_deg_mean = 4.29;
    r.theta_s_deg_sd = 0.57;
    r.mu_mean = 0.075;
    r.mu_sd = 0.01;
    r.source = "Man et al., published table";
    for (const char* ext : {".csv", ".h5"}) {
        const std::string p = tmp_path(std::string("tilt") + ext);
        write_tilt_table(p, {r});
        const auto back = read_tilt_table(p);
        REQUIRE(back.size() == 1);
        CHECK(back[0].n_trials == 5);
        CHECK(back[0].mu_mean == Approx(0.075));
        CHECK(back[0].theta_s_deg_sd == Approx(0.57));
        CHECK(back[0].source == r.source);
    }
    r.theta_s_deg_mean = 0.075; // radians or degrees mixed up: tan(0.075 deg) != 0.075
    CHECK_THROWS_WITH(write_tilt_table(tmp_path("tilt_bad.csv"), {r}),
                      Catch::Contains("mu_mean") && Catch::Contains("does not match"));
}

TEST_CASE("table errors name the file, the row and the column", "[data][table]") {
    const std::string missing =
        write_text("t_missing.csv", "id,material,fraction_1,R_i_m,H_i_m,R_inf_m\n"
                                    "a,sand,0,0.023,0.05,0.07\n");
    CHECK_THROWS_WITH(read_runout_table(missing),
                      Catch::Contains("t_missing.csv") &&
                          Catch::Contains("missing column base_material"));

    const std::string nanv =
        write_text("t_nan.csv", std::string(header) + "a,sand,0,PMMA,0.023,0.05,0.07\n"
                                                      "b,sand,0,PMMA,0.023,nan,0.07\n");
    CHECK_THROWS_WITH(read_runout_table(nanv),
                      Catch::Contains("t_nan.csv") && Catch::Contains("row 2 (line 3)") &&
                          Catch::Contains("column H_i_m") && Catch::Contains("NaN"));

    const std::string neg = write_text("t_neg.csv", std::string("# a comment line\n") + header +
                                                        "a,sand,0,PMMA,0.023,-0.05,0.07\n");
    CHECK_THROWS_WITH(read_runout_table(neg), Catch::Contains("row 1 (line 3)") &&
                                                  Catch::Contains("column H_i_m") &&
                                                  Catch::Contains("> 0"));

    const std::string zero =
        write_text("t_zero.csv", std::string(header) + "a,sand,0,PMMA,0.023,0,0.07\n");
    CHECK_THROWS_WITH(read_runout_table(zero), Catch::Contains("column H_i_m"));

    const std::string mat =
        write_text("t_mat.csv", std::string(header) + "a,basalt,0,PMMA,0.023,0.05,0.07\n");
    CHECK_THROWS_WITH(read_runout_table(mat), Catch::Contains("t_mat.csv") &&
                                                  Catch::Contains("row 1") &&
                                                  Catch::Contains("column material") &&
                                                  Catch::Contains("unknown material \"basalt\""));

    const std::string frac =
        write_text("t_frac.csv", std::string(header) + "a,glass,0.5,PMMA,0.023,0.05,0.07\n");
    CHECK_THROWS_WITH(read_runout_table(frac), Catch::Contains("column fraction_1"));

    const std::string mm = write_text("t_mm.csv", std::string(header) + "a,sand,0,PMMA,23,50,70\n");
    CHECK_THROWS_WITH(read_runout_table(mm),
                      Catch::Contains("column R_i_m") && Catch::Contains("millimetres"));

    const std::string dup =
        write_text("t_dup.csv", std::string(header) + "a,sand,0,PMMA,0.023,0.05,0.07\n"
                                                      "a,sand,0,PMMA,0.023,0.06,0.08\n");
    CHECK_THROWS_WITH(read_runout_table(dup),
                      Catch::Contains("row 2") && Catch::Contains("duplicate id"));

    const std::string text =
        write_text("t_text.csv", std::string(header) + "a,sand,0,PMMA,0.023,abc,0.07\n");
    CHECK_THROWS_WITH(read_runout_table(text), Catch::Contains("not a number: \"abc\""));

    const std::string ragged =
        write_text("t_ragged.csv", std::string(header) + "a,sand,0,PMMA,0.023\n");
    CHECK_THROWS_WITH(read_runout_table(ragged), Catch::Contains("line 2 has 5 cells"));

    // a minimal hand-made table (required columns only) is fine
    const std::string ok =
        write_text("t_ok.csv", std::string(header) + "a,sand,0,PMMA,0.023,0.05,0.068\n");
    const auto rows = read_runout_table(ok);
    REQUIRE(rows.size() == 1);
    CHECK(std::isnan(rows[0].r_m[3]));
    CHECK(rows[0].Rr() == Approx((0.068 - 0.023) / 0.023));

    // the writer refuses what the reader would refuse
    RunoutRow bad = sample_row("x", -1);
    CHECK_THROWS_WITH(write_runout_table(tmp_path("never.csv"), {bad}),
                      Catch::Contains("never.csv") && Catch::Contains("\"x\"") &&
                          Catch::Contains("column H_i_m"));
    CHECK_THROWS_WITH(read_runout_table(tmp_path("t_absent.csv")), Catch::Contains("cannot open"));
    CHECK_THROWS_WITH(read_runout_table(tmp_path("t_absent.h5")), Catch::Contains("t_absent.h5"));
}

// SPDX-License-Identifier: MIT
// data/experiments/: the published lab values (physics.md section 1) read back through the
// experiment-table readers, every number against the publication, and turned into calibration
// data points with the uncertainty floor (no spread of the radii was published).
#include <cmath>

#include <catch2/catch.hpp>

#include "calib/objective.h"
#include "data/experiment_table.h"

using namespace pilelab;

TEST_CASE("the published run-out and tilt values read back as published", "[calib][data]") {
    const std::string dir = std::string(PILELAB_SOURCE_DIR) + "/data/experiments/";
    const auto runout = data::read_runout_table(dir + "man_runout.csv");
    REQUIRE(runout.size() == 3);
    struct Pub {
        const char* material;
        double fraction_1, R_inf_m;
    };
    const Pub pub[] = {{"glass", 1.0, 0.078}, {"sand", 0.0, 0.068}, {"mixture", 0.5, 0.075}};
    for (std::size_t i = 0; i < 3; ++i) {
        CHECK(runout[i].material == pub[i].material);
        CHECK(runout[i].fraction_1 == pub[i].fraction_1);
        CHECK(runout[i].R_i_m == 0.023);
        CHECK(runout[i].H_i_m == 0.05);
        CHECK(runout[i].R_inf_m == pub[i].R_inf_m);
        CHECK(std::isnan(runout[i].R_inf_sd_m)); // not published
    }
    const auto tilt = data::read_tilt_table(dir + "man_tilt.csv");
    REQUIRE(tilt.size() == 8);
    struct Tilt {
        const char *material, *base;
        double mu, sd;
    };
    const Tilt t[] = {{"glass", "PMMA", 0.075, 0.01},     {"sand", "PMMA", 0.097, 0.006},
                      {"glass", "paper80", 0.058, 0.003}, {"sand", "paper80", 0.177, 0.011},
                      {"glass", "P400", 0.194, 0.007},    {"sand", "P400", 0.246, 0.012},
                      {"glass", "P800", 0.189, 0.004},    {"sand", "P800", 0.224, 0.018}};
    for (std::size_t i = 0; i < 8; ++i) {
        INFO(tilt[i].id);
        CHECK(tilt[i].material == t[i].material);
        CHECK(tilt[i].base_material == t[i].base);
        CHECK(tilt[i].mu_mean == t[i].mu);
        CHECK(tilt[i].mu_sd == t[i].sd);
        // the derived angle is atan(mu) (4 decimals in the file)
        CHECK(tilt[i].theta_s_deg_mean ==
              Approx(std::atan(t[i].mu) * 180 / std::acos(-1.0)).margin(1e-4));
    }

    // as calibration data: the mixture predicted, sigma from the floor (1 mm / R_i)
    calib::DataOptions o;
    const auto pts = calib::make_data_points(runout, o, dir + "man_runout.csv");
    REQUIRE(pts.size() == 3);
    CHECK(pts[0].Rr == Approx((0.078 - 0.023) / 0.023));
    CHECK(pts[0].alpha == Approx(0.05 / 0.023));
    CHECK(pts[0].sigma_Rr == Approx(0.001 / 0.023));
    CHECK(pts[0].in_fit);
    CHECK(pts[1].in_fit);
    CHECK_FALSE(pts[2].in_fit);
    // a prior on the glass base friction from the PMMA tilt rows
    calib::ParameterSpec w;
    w.which = calib::Param::mu_w_1;
    w = calib::tilt_prior(w, tilt, "man_tilt.csv", "glass", "PMMA");
    CHECK(w.prior_mean == 0.075);
    CHECK(w.prior_sd == 0.01);
}

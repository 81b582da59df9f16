// SPDX-License-Identifier: MIT
// The paper's grains through `pilelab calibrate`: a Voronoi model (tiny columns, R_i = 5 mm,
// 2 mm cells) makes its twin table with --twin, and a 2-evaluation DEM calibration on that
// table finishes with an estimate inside the bounds and the mixture predicted. What a table of
// this size can identify is examples/twin's question; this test is about the pipeline.
#include <cmath>
#include <filesystem>

#include <catch2/catch.hpp>

#include "data/experiment_table.h"

#include "calib_cli.h"

using namespace pilelab;
namespace fs = std::filesystem;

namespace {

const char* voronoi_base = R"(seed = 1
[grains]
shape = "voronoi"
diameter_m = 0.002
sphero_radius_over_d = 0.05
[[species]]
name = "glass"
number_fraction = 0.5
density_kg_m3 = 2678.0
mu = 0.3
mu_base = 0.4
[[species]]
name = "sand"
number_fraction = 0.5
density_kg_m3 = 2664.0
mu = 0.3
mu_base = 0.4
[column]
radius_m = 0.005
height_m = 0.005
packing = "voronoi"
solid_fraction = 0.8
[base]
kind = "flat"
[time]
t_end_s = 0.4
halt_extra_s = 0.02
[output]
observe_interval_s = 0.002
snapshot_interval_s = 0
)";

} // namespace

TEST_CASE("a Voronoi model: calibrate --twin writes its table and a 2-evaluation calibration "
          "on it finishes",
          "[calib][twin][voronoi][cli]") {
    const std::string dir = test::calib_tmp("twin_voronoi");
    test::write_file(dir + "/base.toml", voronoi_base);
    test::write_file(dir + "/points.csv",
                     "id,material,fraction_1,base_material,R_i_m,H_i_m,R_inf_m,source\n"
                     "glass,glass,1.0,plate,0.005,0.005,0.01,placeholder\n"
                     "sand,sand,0.0,plate,0.005,0.005,0.01,placeholder\n"
                     "mix,mixture,0.5,plate,0.005,0.005,0.01,placeholder\n");
    test::write_file(dir + "/twin.toml", R"([experiment]
runout = "points.csv"
[model]
config = "base.toml"
seeds = 1
parallel = 2
cache_dir = "truth_cache"
[parameters.mu_11]
)");
    const auto t = test::pilelab(dir, "calibrate twin.toml -q --twin mu_11=0.2,mu_22=0.6 -o truth");
    INFO(t.err);
    REQUIRE(t.code == 0);
    const auto rows = data::read_runout_table(dir + "/truth/twin_runout.csv");
    REQUIRE(rows.size() == 3);
    for (const auto& r : rows) {
        CHECK(std::isfinite(r.Rr()));
        CHECK(r.R_inf_m > 0.005); // the Voronoi columns spread beyond the tube
        CHECK(r.source.find("--twin") != std::string::npos);
    }
    fs::copy_file(dir + "/truth/twin_runout.csv", dir + "/lab.csv");
    test::write_file(dir + "/calib.toml", R"([experiment]
runout = "lab.csv"
mixtures = "predict"
sigma = "sd_of_mean"
sigma_floor_m = 0.0002
grain_diameter_m = 0.002
[model]
config = "base.toml"
radius_m = "lab"
seeds = 1
parallel = 2
cache_dir = "cache"
[parameters.mu_11]
lower = 0.05
upper = 0.8
start = 0.5
[parameters.mu_22]
lower = 0.05
upper = 0.8
start = 0.3
[surrogate]
enabled = false
[dem]
algorithm = "LN_COBYLA"
max_evals = 2
[prediction]
dem = true
alphas = [1.0]
fractions = [0.5]
[output]
plot = false
)");
    const auto c = test::pilelab(dir, "calibrate calib.toml --json -o out");
    INFO(c.err);
    REQUIRE(c.code == 0);
    INFO(c.out);
    const double mu_11 = test::json_number(c.out, "mu_11", "best");
    const double mu_22 = test::json_number(c.out, "mu_22", "best");
    CHECK(mu_11 >= 0.05);
    CHECK(mu_11 <= 0.8);
    CHECK(mu_22 >= 0.05);
    CHECK(mu_22 <= 0.8);
    CHECK(test::json_number(c.out, "dem_evaluations") == 2);
    // 2 evaluations x glass and sand (a local method may move one parameter: a column reused)
    CHECK(test::json_number(c.out, "dem_columns_run") +
              test::json_number(c.out, "dem_columns_cached") ==
          4);
    CHECK(std::isfinite(test::json_number(c.out, "Rr_predicted"))); // the 1:1 pile, by DEM
}

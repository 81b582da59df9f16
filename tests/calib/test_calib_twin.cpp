// SPDX-License-Identifier: MIT
// The twin experiment of `pilelab calibrate`: lab data made with the DEM itself at known
// friction (small poured columns, ~130 grains), calibrated back from a different start through
// the command line. The same calibration is first killed with SIGKILL half-way and run again
// (it must resume from the cache and end with exactly the answer of an uninterrupted run, no
// column lost or run twice), and the uninterrupted run is repeated (every column from the
// cache, the same answer).
//
// What a twin of this size can and cannot show: at R_i/d = 3 the run-out of a sphere column
// hardly depends on the sliding friction. Measured with this configuration at alpha = 2 (seed
// 1, pour_mu = 0.3), Rr at mu = 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.6, 0.8 was 0.96, 0.77,
// 0.78, 0.82, 0.79, 0.86, 0.92, 0.65, 0.96: no trend above the column-to-column scatter (~0.1);
// the same at R_i/d = 4 (Rr 1.06 at mu = 0.05, 0.99 at 0.8, 2 seeds each). So the checks are
// those a calibration must pass however weak the data: it lowers chi^2 from the start, its
// estimate lies within its own stated uncertainty of the truth, and that uncertainty is not
// overconfident (these data cannot pin mu to better than ~0.1: a smaller sd fails); cache and
// resume are exact. Precise recovery is tested on the surrogate (test_calib_surrogate.cpp),
// where the model is smooth.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <thread>

#include <catch2/catch.hpp>

#include "apps/config.h"
#include "calib/calibrate.h"
#include "calib/dem_model.h"
#include "data/experiment_table.h"

#include "calib_cli.h"

using namespace pilelab;
namespace fs = std::filesystem;

namespace {

// Poured sphere columns in a tube of R_i = 4.5 mm, d = 1.5 mm (R_i/d = 3): ~130 grains at
// alpha = 1.5, about a second of CPU time each; the pour uses a fixed friction
// (column.pour_mu), so every column of a seed starts from the same packing whatever the
// friction being calibrated.
const std::string twin_base =
    test::two_species_toml(0.0015, 0.0045, 0.009, "pour_mu = 0.3\n", R"([time]
t_end_s = 0.5
halt_extra_s = 0.02
[output]
observe_interval_s = 0.002
snapshot_interval_s = 0
)");

constexpr double R_i = 0.0045;
constexpr double true_mu_11 = 0.2, true_mu_22 = 0.6;

struct LabPoint {
    const char* id;
    const char* material;
    double fraction_1, alpha;
};
const LabPoint lab_points[] = {
    {"glass", "glass", 1.0, 1.5}, {"sand", "sand", 0.0, 1.5}, {"mix", "mixture", 0.5, 1.5}};

/// The "lab": `pilelab calibrate --twin` runs every point's column at the true friction (its
/// own cache, so the calibration's cache starts empty) and writes the run-out table. Checked
/// against the model itself: predict_dem on the same columns reads them all from that cache
/// (same settings, same key) and gives the table's Rr and radii.
void make_lab_table(const std::string& dir) {
    test::write_file(dir + "/base.toml", twin_base);
    std::string geo = "id,material,fraction_1,base_material,R_i_m,H_i_m,R_inf_m,source\n";
    for (const auto& p : lab_points)
        geo += std::string(p.id) + "," + p.material + "," + std::to_string(p.fraction_1) +
               ",rough,0.0045," + std::to_string(p.alpha * R_i) + ",0.009,placeholder\n";
    test::write_file(dir + "/points.csv", geo);
    test::write_file(dir + "/twin.toml", R"([experiment]
runout = "points.csv"
[model]
config = "base.toml"
seeds = 1
parallel = 2
cache_dir = "truth_cache"
[parameters.mu_11]
)");
    const auto r = test::pilelab(dir, "calibrate twin.toml -q --twin mu_11=0.2,mu_22=0.6 -o truth");
    INFO(r.err);
    REQUIRE(r.code == 0);
    fs::copy_file(dir + "/truth/twin_runout.csv", dir + "/lab.csv");

    calib::DemModel m;
    m.base = apps::load_config_text(twin_base, "twin base").settings;
    m.seeds = 1;
    m.seed = 1;
    m.runner.parallel = 2;
    m.runner.cache_dir = dir + "/truth_cache";
    calib::ParamValues v = calib::values_from_settings(m.base);
    v.mu_11 = true_mu_11;
    v.mu_22 = true_mu_22;
    std::vector<calib::ModelColumn> cols;
    for (const auto& p : lab_points) cols.push_back({R_i, p.alpha * R_i, p.fraction_1});
    const auto d = calib::predict_dem(m, cols, v);
    CHECK(d.computed == 0);
    CHECK(d.cached == cols.size());
    const auto rows = data::read_runout_table(dir + "/lab.csv");
    REQUIRE(rows.size() == cols.size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
        CHECK(rows[i].id == lab_points[i].id);
        CHECK(rows[i].Rr() == Approx(d.Rr_mean[i]).epsilon(1e-8));
        for (int k = 0; k < 8; ++k)
            CHECK(rows[i].r_m[k] == Approx(d.first_seed[i].radii_8[k]).epsilon(1e-8));
        CHECK(rows[i].R_inf_sd_m > 0);
        CHECK(rows[i].source.find("--twin") != std::string::npos);
    }
}

std::string calib_file(int max_evals) {
    return R"([experiment]
runout = "lab.csv"
mixtures = "predict"
sigma = "sd_of_mean"
sigma_floor_m = 0.0002
grain_diameter_m = 0.0015

[model]
config = "base.toml"
radius_m = "lab"
seeds = 1
parallel = 2
cache_dir = "cache"

[parameters.mu_11]
lower = 0.05
upper = 0.8
start = 0.6

[parameters.mu_22]
lower = 0.05
upper = 0.8
start = 0.2

[surrogate]
enabled = false

[dem]
algorithm = "GN_CRS2_LM"
population = 4
seed = 3
max_evals = )" +
           std::to_string(max_evals) +
           R"(

[prediction]
dem = true
alphas = [1.5]
fractions = [0.5]

[output]
plot = false
)";
}

} // namespace

TEST_CASE("twin experiment: DEM-made lab data calibrated back from another start, a killed "
          "calibration resumes exactly, a rerun comes from the cache",
          "[calib][twin][cli][slow]") {
    const int budget = 6; // a linear response surface (3 terms) from 6 evaluations
    // 1. killed half-way, then run again
    const std::string kdir = test::calib_tmp("twin_kill");
    make_lab_table(kdir);
    test::write_file(kdir + "/calib.toml", calib_file(budget));
    const int per_eval = 2; // glass and sand, one seed
    const int kill_after = budget * per_eval / 2;
    const pid_t pid = test::pilelab_background(kdir, "calibrate calib.toml --json -o out");
    REQUIRE(pid > 0);
    int status = 0;
    bool exited = false;
    for (int i = 0; i < 60000 && test::cache_entries(kdir + "/cache") < kill_after; ++i) {
        if (waitpid(pid, &status, WNOHANG) == pid) {
            exited = true;
            break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    INFO(test::read_text(kdir + "/.bg.log"));
    REQUIRE_FALSE(exited); // still running when killed
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    CHECK(WIFSIGNALED(status));
    const int done_before = test::cache_entries(kdir + "/cache");
    CHECK(done_before >= kill_after);
    const auto resumed = test::pilelab(kdir, "calibrate calib.toml --json -o out");
    INFO(resumed.err);
    REQUIRE(resumed.code == 0);

    // 2. the same calibration uninterrupted, in a fresh folder with an empty cache
    const std::string dir = test::calib_tmp("twin");
    for (const char* f : {"lab.csv", "base.toml", "calib.toml"})
        fs::copy_file(kdir + "/" + f, dir + "/" + f);
    const auto t0 = std::chrono::steady_clock::now();
    const auto a = test::pilelab(dir, "calibrate calib.toml --json -o out");
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    INFO(a.err);
    INFO(a.out);
    REQUIRE(a.code == 0);
    const double mu11 = test::json_number(a.out, "mu_11", "best");
    const double mu22 = test::json_number(a.out, "mu_22", "best");
    const double sd11 = test::json_number(a.out, "mu_11", "sd");
    const double sd22 = test::json_number(a.out, "mu_22", "sd");
    const int total = static_cast<int>(test::json_number(a.out, "dem_columns_run"));
    WARN("twin experiment: mu_11 = " << mu11 << " +- " << sd11 << " (true " << true_mu_11
                                     << "), mu_22 = " << mu22 << " +- " << sd22 << " (true "
                                     << true_mu_22 << "); " << budget << " DEM evaluations, "
                                     << total << " columns, " << wall << " s");

    // resume: the killed run's columns were reused, none lost or run twice, and the answer is
    // the uninterrupted one to the last digit
    // (an uninterrupted run has cache hits of its own: CRS2 may ask for a point twice)
    const double own_hits = test::json_number(a.out, "dem_columns_cached");
    CHECK(test::json_number(resumed.out, "dem_columns_cached") == done_before + own_hits);
    CHECK(test::json_number(resumed.out, "dem_columns_run") == total - done_before);
    CHECK(test::json_number(resumed.out, "mu_11", "best") == mu11);
    CHECK(test::json_number(resumed.out, "mu_22", "best") == mu22);
    CHECK(test::json_number(resumed.out, "chi2") == test::json_number(a.out, "chi2"));

    // twin: better than the start, and the truth within 3 stated sd of the estimate
    CHECK(test::json_number(a.out, "dem_evaluations") == budget);
    const std::string evals = test::read_text(dir + "/out/evaluations.csv");
    const auto first = evals.find("\ndem,1,");
    REQUIRE(first != std::string::npos);
    double chi2_start = 0;
    {
        // stage,index,mu_11,mu_22,chi2,...
        std::size_t p = first + 1;
        for (int k = 0; k < 4; ++k) p = evals.find(',', p) + 1;
        chi2_start = std::stod(evals.substr(p));
    }
    CHECK(test::json_number(a.out, "chi2") < chi2_start);
    CHECK(std::abs(mu11 - true_mu_11) < 3 * sd11);
    CHECK(std::abs(mu22 - true_mu_22) < 3 * sd22);
    CHECK(sd11 > 0.05); // not overconfident: Rr moves by less than its scatter over the range
    CHECK(sd22 > 0.05);
    CHECK(mu11 >= 0.05);
    CHECK(mu11 <= 0.8);
    CHECK(mu22 >= 0.05);
    CHECK(mu22 <= 0.8);
    // the mixture is predicted from the pure materials (harmonic mu_12) with the DEM
    CHECK(std::isfinite(test::json_number(a.out, "Rr_predicted", "mixtures")));
    CHECK(test::json_number(a.out, "Rr_measured", "mixtures") > 0);
    for (const char* f :
         {"report.md", "report.json", "evaluations.csv", "predictions.csv", "calibrated.toml"})
        CHECK(fs::exists(dir + "/out/" + f));

    // 3. the same command again: every column from the cache, the same answer
    const auto b = test::pilelab(dir, "calibrate calib.toml --json -o out");
    REQUIRE(b.code == 0);
    CHECK(test::json_number(b.out, "dem_columns_run") == 0);
    // the prediction at the estimate ran columns the first time (the mixture at least), none now
    CHECK(test::json_number(a.out, "prediction_columns_run") >= 1);
    CHECK(test::json_number(b.out, "prediction_columns_run") == 0);
    CHECK(test::json_number(b.out, "prediction_columns_cached") ==
          test::json_number(a.out, "prediction_columns_run") +
              test::json_number(a.out, "prediction_columns_cached"));
    CHECK(test::json_number(b.out, "dem_columns_cached") == total + own_hits);
    CHECK(test::json_number(b.out, "mu_11", "best") == mu11);
    CHECK(test::json_number(b.out, "mu_22", "best") == mu22);
}

namespace {

// The column of examples/twin at R_i/d = 10 (d = 1 mm, R_i = 10 mm), where sphere run-out does
// respond to a low friction: at alpha = 0.5 (about 1,600 grains, 10-20 s of CPU per column) the
// 2-seed mean Rr falls from 0.49 at mu = 0.05 to 0.39 at 0.2 and then flattens (0.35 at 0.6).
const std::string twin10_base =
    test::two_species_toml(0.001, 0.01, 0.005, "pour_mu = 0.3\n", R"([time]
t_end_s = 1.0
halt_extra_s = 0.03
[output]
observe_interval_s = 0.002
snapshot_interval_s = 0
)");

} // namespace

TEST_CASE("twin experiment at R_i/d = 10 recovers a low glass friction",
          "[calib][twin][cli][slow]") {
    // The identical twin (the lab's piles are the model's seeds 1 and 2): lab data from
    // --twin at mu_11 = 0.1, calibrated back from mu_11 = 0.45 over [0.02, 0.6] with 8 DEM
    // evaluations (2 columns each: 2 seeds of one glass pile). The estimate is the minimum of
    // the response surface fitted to the evaluations; between evaluations Rr changes by the
    // DEM's chaotic scatter (~0.01-0.02 for a 2-seed mean) on a slope of ~0.7 per unit mu, so
    // the estimate must come within 0.05 of the truth, and the truth within 3 stated sd.
    // Measured: 0.108 +- 0.040 from 16 columns (~3 min on 2 cores, the suite's longest test;
    // the two-material twin of this column with other packings is examples/twin, ~30 min).
    const std::string dir = test::calib_tmp("twin10");
    test::write_file(dir + "/base.toml", twin10_base);
    test::write_file(dir + "/points.csv",
                     "id,material,fraction_1,base_material,R_i_m,H_i_m,R_inf_m,source\n"
                     "glass_a0.5,glass,1,rough,0.01,0.005,0.014,placeholder\n");
    const std::string model = R"(
[model]
config = "base.toml"
seeds = 2
parallel = 2
)";
    test::write_file(dir + "/twin.toml", "[experiment]\nrunout = \"points.csv\"\n" + model +
                                             "cache_dir = \"truth_cache\"\n[parameters.mu_11]\n");
    const auto t = test::pilelab(dir, "calibrate twin.toml -q --twin mu_11=0.1 -o truth");
    INFO(t.err);
    REQUIRE(t.code == 0);
    test::write_file(dir + "/calib.toml", R"([experiment]
runout = "truth/twin_runout.csv"
sigma = "sd_of_mean"
sigma_floor_m = 0.0002
grain_diameter_m = 0.001
)" + model + R"(cache_dir = "cache"

[parameters.mu_11]
lower = 0.02
upper = 0.6
start = 0.45

[surrogate]
enabled = false

[dem]
algorithm = "GN_CRS2_LM"
population = 4
seed = 1
max_evals = 8

[prediction]
dem = false

[output]
plot = false
)");
    const auto a = test::pilelab(dir, "calibrate calib.toml --json -o out");
    INFO(a.err);
    INFO(a.out);
    REQUIRE(a.code == 0);
    const double mu11 = test::json_number(a.out, "mu_11", "best");
    const double sd11 = test::json_number(a.out, "mu_11", "sd");
    WARN("twin at R_i/d = 10: mu_11 = " << mu11 << " +- " << sd11 << " (true 0.1), "
                                        << test::json_number(a.out, "dem_columns_run")
                                        << " columns");
    CHECK(std::abs(mu11 - 0.1) < 0.05);
    CHECK(std::abs(mu11 - 0.1) < 3 * sd11);
    CHECK(sd11 < 0.1); // the data do constrain a low friction
}

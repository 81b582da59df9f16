// SPDX-License-Identifier: MIT
// pilelab calibrate on bad input: a run-out table with a missing column, a NaN, H_i <= 0 or an
// unknown material, and calibration files with bad keys, all stop before any DEM column runs,
// exit with code 2 and name the file and the column or key. Also the example file it prints.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <sstream>

#include <catch2/catch.hpp>

#include "calib/mixture.h"
#include "sim/contact_law.h"

#include "calib_cli.h"

using namespace pilelab;

namespace {

const char* const good_table =
    "id,material,fraction_1,base_material,R_i_m,H_i_m,R_inf_m,R_inf_sd_m\n"
    "g1,glass,1,PMMA,0.006,0.006,0.0140,0.0004\n"
    "s1,sand,0,PMMA,0.006,0.006,0.0125,0.0004\n";

const std::string base_toml = test::two_species_toml(0.0015, 0.006, 0.006);

const char* const calib_toml = R"([experiment]
runout = "lab.csv"
[model]
config = "base.toml"
[parameters.mu_11]
lower = 0.05
upper = 0.8
[parameters.mu_22]
lower = 0.05
upper = 0.8
[surrogate]
enabled = false
[dem]
max_evals = 4
)";

/// Runs pilelab calibrate on calib_toml (with `extra` appended) and the given table.
test::CliOut calibrate_with(const std::string& name, const std::string& table,
                            const std::string& extra = "", const std::string& args = "") {
    const std::string dir = test::calib_tmp("bad/" + name);
    test::write_file(dir + "/lab.csv", table);
    test::write_file(dir + "/base.toml", base_toml);
    test::write_file(dir + "/calib.toml", std::string(calib_toml) + extra);
    return test::pilelab(dir, "calibrate calib.toml -q -o out " + args);
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
    const auto p = s.find(from);
    REQUIRE(p != std::string::npos);
    return s.replace(p, from.size(), to);
}

} // namespace

TEST_CASE("bad run-out tables stop the calibration with exit code 2, naming file and column",
          "[calib][cli]") {
    struct Bad {
        const char* name;
        std::string table;
        std::vector<std::string> words; ///< all must appear in the message
    };
    const std::string g = good_table;
    const std::vector<Bad> bad = {
        {"missing_column",
         "id,material,fraction_1,base_material,R_i_m,R_inf_m\ng1,glass,1,PMMA,0.006,0.014\n",
         {"lab.csv", "missing column H_i_m"}},
        {"nan", replace(g, "0.0140", "nan"), {"lab.csv", "row 1", "R_inf_m", "NaN"}},
        {"nan_word", replace(g, "0.0125", "NaN"), {"lab.csv", "row 2", "R_inf_m", "NaN"}},
        {"h_zero",
         replace(g, "0.006,0.006,0.0140", "0.006,0,0.0140"),
         {"lab.csv", "row 1", "H_i_m", "> 0"}},
        {"h_negative",
         replace(g, "0.006,0.006,0.0125", "0.006,-0.006,0.0125"),
         {"lab.csv", "row 2", "H_i_m", "> 0"}},
        {"unknown_material",
         replace(g, "s1,sand", "s1,basalt"),
         {"lab.csv", "row 2", "material", "basalt"}},
        {"not_a_number", replace(g, "0.0140", "14mm"), {"lab.csv", "R_inf_m", "14mm"}},
        {"duplicate_id", replace(g, "s1,sand", "g1,sand"), {"lab.csv", "duplicate id"}},
    };
    for (const auto& b : bad) {
        SECTION(b.name) {
            const auto r = calibrate_with(b.name, b.table);
            INFO(r.err);
            CHECK(r.code == 2);
            for (const auto& w : b.words) CHECK(r.err.find(w) != std::string::npos);
            // stopped while reading the input: no output folder, no DEM column
            CHECK_FALSE(
                std::filesystem::exists(std::string(PILELAB_TEST_TMP) + "/bad/" + b.name + "/out"));
        }
    }
}

TEST_CASE("bad calibration files name the key and exit with code 2", "[calib][cli]") {
    struct Bad {
        const char* name;
        std::string text; ///< appended to the calibration file (or a replacement)
        std::vector<std::string> words;
    };
    const std::vector<Bad> bad = {
        {"algorithm", "algorithm = \"GN_NOPE\"\n", {"dem.algorithm", "GN_NOPE", "GN_CRS2_LM"}},
        {"population", "algorithm = \"GN_CRS2_LM\"\npopulation = 2\n", {"dem", "population"}},
        {"budget", "max_time_s = -1\n", {"dem.max_time_s"}},
        {"unknown_key", "max_evalz = 3\n", {"calib.toml", "unknown key dem.max_evalz"}},
        {"unknown_param",
         "[parameters.mu_33]\nlower = 0.1\nupper = 0.5\n",
         {"calib.toml", "parameters.mu_33", "mu_11"}},
        {"bounds",
         "[parameters.restitution]\nlower = 0.5\nupper = 0.2\n",
         {"parameters.restitution"}},
        {"mixtures", "[prediction]\nfractions = [1.5]\n", {"prediction.fractions"}},
    };
    for (const auto& b : bad) {
        SECTION(b.name) {
            const auto r = calibrate_with(b.name, good_table, b.text);
            INFO(r.err);
            CHECK(r.code == 2);
            for (const auto& w : b.words) CHECK(r.err.find(w) != std::string::npos);
        }
    }
    SECTION("missing table file") {
        const std::string dir = test::calib_tmp("bad/missing_file");
        test::write_file(dir + "/base.toml", base_toml);
        test::write_file(dir + "/calib.toml", calib_toml);
        const auto r = test::pilelab(dir, "calibrate calib.toml -q");
        CHECK(r.code == 2);
        CHECK(r.err.find("lab.csv") != std::string::npos);
    }
    SECTION("the printed example parses up to its data files") {
        const std::string dir = test::calib_tmp("bad/example");
        const auto ex = test::pilelab(dir, "calibrate --print-example");
        REQUIRE(ex.code == 0);
        test::write_file(dir + "/calib.toml", ex.out);
        const auto r = test::pilelab(dir, "calibrate calib.toml -q");
        CHECK(r.code == 2);
        CHECK(r.err.find("runout.csv") != std::string::npos); // the first file it needs
    }
}

TEST_CASE("a calibration whose columns exceed the work limits is refused before any work",
          "[calib][cli]") {
    for (const std::string args : {"--set model.radius_m=0.6", "--set model.radius_m=0.6 --twin "
                                                               "mu_11=0.2"}) {
        const auto r = calibrate_with("huge", good_table, "", args);
        INFO(args << ": " << r.err);
        CHECK(r.code == 2);
        CHECK(r.err.find("calib.toml") != std::string::npos);
        CHECK(r.err.find("DEM column of point g1") != std::string::npos);
        CHECK(r.err.find("refusing a run of more than") != std::string::npos);
        CHECK(r.err.find("--force") != std::string::npos);
        CHECK_FALSE(std::filesystem::exists(std::string(PILELAB_TEST_TMP) + "/bad/huge/out"));
    }
}

TEST_CASE("bad --twin values name the item and exit with code 2 before any column runs",
          "[calib][cli][twin]") {
    const std::vector<std::pair<std::string, std::string>> bad = {
        {"mu_33=0.2", "'mu_33=0.2'"},       // not a parameter
        {"beta=2", "'beta=2'"},             // a surrogate parameter, not a DEM one
        {"mu_11=abc", "must be a number"},  // not a number
        {"mu_11=0.2x", "must be a number"}, // trailing characters
        {"mu_11=-0.1", "must be a number >= 0"},
        {"mu_11", "expected NAME=VALUE"},
    };
    for (const auto& [spec, word] : bad) {
        const auto r = calibrate_with("twin", good_table, "", "--twin " + spec);
        INFO(spec << ": " << r.err);
        CHECK(r.code == 2);
        CHECK(r.err.find("--twin") != std::string::npos);
        CHECK(r.err.find(word) != std::string::npos);
        CHECK_FALSE(std::filesystem::exists(std::string(PILELAB_TEST_TMP) + "/bad/twin/out"));
    }
}

TEST_CASE("a surrogate-only calibration on a one-species Voronoi table with tilt priors "
          "recovers the friction and states the mixture's uncertainty",
          "[calib][cli]") {
    // examples/lab_calibration in small: a sweep's table of one species (mu_22 empty, as
    // `pilelab sweep` writes it) on a known master curve Rr = 1.3 alpha_eff^0.9 (beta 2), lab
    // piles made from it at mu_11 = 0.25, mu_22 = 0.55 on the P400 plate of a tilt table
    const std::string dir = test::calib_tmp("lab_surrogate");
    auto law = [](double alpha, double mu_w, double mu_p) {
        return 1.3 * std::pow(calib::effective_aspect_ratio(alpha, mu_w, mu_p, 2.0), 0.9);
    };
    std::ostringstream design; // (string + to_string chains trip GCC 12's -Wrestrict)
    design << "case_id,shape,seed,n_species,mu_11,mu_22,mu_w,x_2,alpha,Rr\n";
    int k = 0;
    for (double a : {1.5, 2.17, 3.0})
        for (double mp : {0.1, 0.3, 0.5, 0.8})
            for (double mw : {0.1, 0.3})
                design << "c" << ++k << ",voronoi,1,1," << mp << ",," << mw << ",0," << a << ","
                       << std::setprecision(17) << law(a, mw, mp) << std::setprecision(6) << "\n";
    test::write_file(dir + "/design.csv", design.str());
    const double R_i = 0.023, H_i = 0.05, alpha = H_i / R_i;
    const double mw1 = 0.194, mw2 = 0.246; // the P400 rows below
    const double mu_12 = sim::mix_friction(0.25, 0.55, sim::FrictionRule::harmonic);
    const double mu_p_mix = 0.25 * 0.25 + 0.25 * 0.55 + 0.5 * mu_12;
    std::ostringstream lab;
    lab << std::setprecision(17)
        << "id,material,fraction_1,base_material,R_i_m,H_i_m,R_inf_m,R_inf_sd_m\n"
        << "g,glass,1,unspecified,0.023,0.05," << R_i * (1 + law(alpha, mw1, 0.25)) << ",\n"
        << "s,sand,0,unspecified,0.023,0.05," << R_i * (1 + law(alpha, mw2, 0.55)) << ",\n"
        << "m,mixture,0.5,unspecified,0.023,0.05,"
        << R_i * (1 + law(alpha, 0.5 * (mw1 + mw2), mu_p_mix)) << ",\n";
    test::write_file(dir + "/lab.csv", lab.str());
    test::write_file(dir + "/tilt.csv",
                     "id,material,base_material,n_trials,theta_s_deg_mean,theta_s_deg_sd,mu_mean,"
                     "mu_sd,source\n"
                     "g4,glass,P400,2,10.979,0.3865,0.194,0.007,test\n"
                     "s4,sand,P400,2,13.8203,0.6483,0.246,0.012,test\n"
                     "gp,glass,PMMA,2,4.2892,0.5698,0.075,0.01,test\n"
                     "sp,sand,PMMA,2,5.5404,0.3406,0.097,0.006,test\n");
    test::write_file(dir + "/base.toml", base_toml);
    test::write_file(dir + "/calib.toml", R"([experiment]
runout = "lab.csv"
tilt = "tilt.csv"
base_material = "P400"
sigma = "floor"
sigma_floor_m = 0.002
[model]
config = "base.toml"
[parameters.mu_11]
lower = 0.05
upper = 0.8
[parameters.mu_22]
lower = 0.05
upper = 0.8
[parameters.mu_w_1]
lower = 0.02
upper = 0.6
prior = "tilt"
[parameters.mu_w_2]
lower = 0.02
upper = 0.6
prior = "tilt"
[surrogate]
table = "design.csv"
shape = "voronoi"
beta = 2.0
transitions = 0
bootstrap = 0
[dem]
enabled = false
[prediction]
dem = false
[output]
plot = false
)");
    const auto c = test::pilelab(dir, "calibrate calib.toml -q --json -o out");
    INFO(c.err);
    REQUIRE(c.code == 0);
    INFO(c.out);
    CHECK(test::json_number(c.out, "mu_11", "best") == Approx(0.25).margin(0.005));
    CHECK(test::json_number(c.out, "mu_22", "best") == Approx(0.55).margin(0.005));
    CHECK(test::json_number(c.out, "mu_w_1", "best") == Approx(0.194).margin(0.002));
    for (const char* p : {"mu_11", "mu_22"}) {
        const double sd = test::json_number(c.out, p, "sd");
        CHECK(std::isfinite(sd));
        CHECK(sd > 0);
        CHECK(sd < 0.3);
    }
    const double rr = test::json_number(c.out, "Rr_predicted", "mixtures");
    CHECK(rr == Approx(law(alpha, 0.5 * (mw1 + mw2), mu_p_mix)).epsilon(0.01));
    const double sd = test::json_number(c.out, "Rr_predicted_sd", "mixtures");
    CHECK(std::isfinite(sd)); // the parameters' uncertainty through the surrogate
    CHECK(sd > 0);
    CHECK(test::json_number(c.out, "R_inf_predicted_m", "mixtures") ==
          Approx(R_i * (1 + rr)).epsilon(1e-9));
    CHECK(test::json_number(c.out, "R_inf_measured_m", "mixtures") ==
          Approx(R_i * (1 + law(alpha, 0.5 * (mw1 + mw2), mu_p_mix))).epsilon(1e-5));
}

// SPDX-License-Identifier: MIT
// The surrogate stage on an exactly known master curve: a results table made from a known
// piecewise power law at a known beta, lab points made from the same law at known friction.
// The calibration must find beta (tightest master curve), the friction values and the mixture
// exactly, quickly, and its Gauss-Newton sd must match the analytic one.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>

#include "calib/calibrate.h"
#include "calib/mixture.h"
#include "calib/surrogate.h"

using namespace pilelab;
namespace fs = std::filesystem;

namespace {

/// Lube-like law: Rr = 1.24 a (a < 1.7), continuous 0.5 power above.
double law(double aeff) {
    const double t = 1.7, c1 = 1.24;
    return aeff < t ? c1 * aeff : c1 * t * std::sqrt(aeff / t);
}

double aeff_of(double alpha, double f1, double mu11, double mu22, double muw, double beta) {
    const double mu12 = 2 * mu11 * mu22 / (mu11 + mu22);
    const double mup = calib::effective_friction({f1, 1 - f1}, {mu11, mu12, mu12, mu22});
    return calib::effective_aspect_ratio(alpha, muw, mup, beta);
}

std::vector<calib::MasterCurveRow> known_table(double beta) {
    std::vector<calib::MasterCurveRow> rows;
    for (double alpha : {0.3, 0.6, 1.0, 1.5, 2.2, 3.0, 4.5, 6.0})
        for (double mu : {0.1, 0.3, 0.6})
            for (double x2 : {0.0, 1.0, 0.5}) {
                calib::MasterCurveRow r;
                r.alpha = alpha;
                r.mu_11 = mu;
                r.mu_22 = 0.8 - mu;
                r.mu_w = 0.4;
                r.x_2 = x2;
                r.Rr = law(aeff_of(alpha, 1 - x2, r.mu_11, r.mu_22, r.mu_w, beta));
                rows.push_back(r);
            }
    return rows;
}

calib::DataPoint point(const std::string& id, double f1, double alpha, double Rr, double sigma) {
    calib::DataPoint p;
    p.id = id;
    p.material = f1 >= 1 ? "glass" : (f1 <= 0 ? "sand" : "mixture");
    p.fraction_1 = f1;
    p.R_i_m = 0.023;
    p.H_i_m = alpha * p.R_i_m;
    p.alpha = alpha;
    p.Rr = Rr;
    p.sigma_Rr = sigma;
    p.in_fit = p.material != "mixture";
    return p;
}

calib::CalibrationSettings surrogate_only(double mu11, double mu22, double muw, double beta) {
    calib::CalibrationSettings s;
    s.model.base.grains.species = {{"glass", 0.5, 2678, 0.4, muw}, {"sand", 0.5, 2664, 0.4, muw}};
    s.fixed = calib::values_from_settings(s.model.base);
    s.use_dem = false;
    s.surrogate_opt.max_evals = 2000;
    s.bootstrap = 50;
    for (double a : {0.5, 1.0, 2.0, 4.0}) {
        char g[32], d[32]; // (GCC 12 warns falsely on "g" + std::to_string(a))
        std::snprintf(g, sizeof g, "glass_%.1f", a);
        std::snprintf(d, sizeof d, "sand_%.1f", a);
        s.data.push_back(point(g, 1, a, law(aeff_of(a, 1, mu11, mu22, muw, beta)), 0.02));
        s.data.push_back(point(d, 0, a, law(aeff_of(a, 0, mu11, mu22, muw, beta)), 0.02));
    }
    s.data.push_back(point("mix", 0.5, 2.0, law(aeff_of(2.0, 0.5, mu11, mu22, muw, beta)), 0.02));
    calib::ParameterSpec p;
    p.which = calib::Param::mu_11;
    p.lower = 0.05;
    p.upper = 0.8;
    p.start = 0.7;
    s.free.push_back(p);
    p.which = calib::Param::mu_22;
    p.start = 0.1;
    s.free.push_back(p);
    return s;
}

} // namespace

TEST_CASE("beta is found as the tightest master curve of a known table", "[calib][surrogate]") {
    calib::SurrogateOptions o; // beta = fit
    const calib::Surrogate sg(known_table(2.0), o, "known");
    CHECK(sg.beta_fitted());
    CHECK(sg.beta() == Approx(2.0).epsilon(1e-3));
    CHECK(sg.curve().rms_log < 1e-3);
    REQUIRE(sg.curve().breaks.size() == 1);
    CHECK(sg.curve().breaks[0] == Approx(1.7).epsilon(1e-3));
    CHECK(sg.curve().exponents[0] == Approx(1.0).margin(1e-3));
    CHECK(sg.curve().exponents[1] == Approx(0.5).margin(1e-3));
    // a given beta is kept, and the wrong beta gives a visibly worse collapse
    calib::SurrogateOptions fixed_beta;
    fixed_beta.beta = 0.5;
    const calib::Surrogate bad(known_table(2.0), fixed_beta, "known");
    CHECK(bad.beta() == 0.5);
    CHECK(bad.curve().rms_log > 10 * sg.curve().rms_log);
}

TEST_CASE("surrogate-only calibration recovers exactly known friction and the mixture",
          "[calib][surrogate]") {
    const double mu11 = 0.2, mu22 = 0.55;
    auto s = surrogate_only(mu11, mu22, 0.4, 2.0);
    calib::SurrogateOptions so;
    so.bootstrap = 0;
    const calib::Surrogate sg(known_table(2.0), so, "known");
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = calib::calibrate(s, &sg);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    WARN("surrogate stage (" << r.evals_total() << " evaluations + " << s.bootstrap
                             << " bootstrap refits): " << wall << " s");
    REQUIRE(r.x.size() == 2);
    CHECK(r.x[0] == Approx(mu11).margin(2e-4));
    CHECK(r.x[1] == Approx(mu22).margin(2e-4));
    CHECK(r.chi2 < 1e-4);
    // the Gauss-Newton sd equals the analytic one for a single linear-looking parameter: with
    // dRr/dmu from the law, sd = 1 / sqrt(sum (dRr/dmu / sigma)^2)
    double F = 0;
    for (const auto& p : s.data)
        if (p.in_fit && p.material == "glass") {
            const double h = 1e-6;
            const double d = (law(aeff_of(p.alpha, 1, mu11 + h, mu22, 0.4, 2.0)) -
                              law(aeff_of(p.alpha, 1, mu11 - h, mu22, 0.4, 2.0))) /
                             (2 * h);
            F += d * d / (p.sigma_Rr * p.sigma_Rr);
        }
    CHECK(r.sd[0] == Approx(1 / std::sqrt(F)).epsilon(0.02));
    REQUIRE(r.stages[0].estimate.boot_samples == s.bootstrap);
    CHECK(r.stages[0].estimate.boot_sd[0] < 1e-3); // exact data: every resample agrees
    // the mixture is predicted (not fitted) from the pure materials through the harmonic rule
    const auto pred = calib::predict_curves(s, &sg, r, {{2.0, 0.5}}, false);
    CHECK(pred[0].Rr_surrogate == Approx(s.data.back().Rr).epsilon(1e-4));
    CHECK(std::isfinite(pred[0].Rr_param_sd));
}

TEST_CASE("a degenerate pair is reported as not identified, a tilt prior fixes it",
          "[calib][surrogate]") {
    // pure glass at any alpha depends on mu_w + beta mu_11 only: freeing mu_w as well leaves a
    // flat valley, which the curvature must show
    auto s = surrogate_only(0.2, 0.55, 0.4, 2.0);
    calib::ParameterSpec w;
    w.which = calib::Param::mu_w;
    w.lower = 0.05;
    w.upper = 0.8;
    s.free.push_back(w);
    s.bootstrap = 0;
    calib::SurrogateOptions so;
    so.beta = 2.0;
    so.bootstrap = 0;
    const calib::Surrogate sg(known_table(2.0), so, "known");
    const auto free_w = calib::calibrate(s, &sg);
    CHECK(std::isinf(free_w.sd[0]));
    CHECK(std::isinf(free_w.sd[2]));
    // a tilt table row gives a Gaussian prior on mu_w: now everything is identified
    data::TiltRow row;
    row.id = "both_PMMA";
    row.material = "mixture";
    row.base_material = "PMMA";
    row.n_trials = 5;
    row.mu_mean = 0.4;
    row.mu_sd = 0.01;
    row.theta_s_deg_mean = std::atan(0.4) * 180 / std::acos(-1.0);
    s.free[2] = calib::tilt_prior(s.free[2], {row}, "tilt.csv", "mixture", "PMMA");
    CHECK(s.free[2].prior_source.find("tilt.csv") != std::string::npos);
    const auto with_prior = calib::calibrate(s, &sg);
    CHECK(with_prior.x[0] == Approx(0.2).margin(2e-3));
    CHECK(with_prior.x[2] == Approx(0.4).margin(2e-3));
    CHECK(std::isfinite(with_prior.sd[0]));
    CHECK(with_prior.sd[2] == Approx(0.01).epsilon(0.05)); // the data add nothing on mu_w alone
    CHECK_THROWS_WITH(calib::tilt_prior(s.free[2], {row}, "tilt.csv", "glass", "P400"),
                      Catch::Contains("no tilt row for glass on base_material P400"));
}

TEST_CASE("beta as a free parameter refits the curve, results tables round-trip",
          "[calib][surrogate]") {
    const std::string dir = std::string(PILELAB_TEST_TMP) + "/surrogate";
    fs::create_directories(dir);
    // a results table in the sweep's column names, read back with the master-curve reader
    sim::Settings s;
    s.grains.species = {{"glass", 1.0, 2678, 0.2, 0.4}, {"sand", 0.0, 2664, 0.2, 0.4}};
    sim::RunResult r;
    r.alpha = 2.0;
    r.Rr = 1.1;
    r.R_i = 0.005;
    std::vector<std::vector<std::string>> rows = {calib::results_table_row(s, r)};
    sim::RunResult flat = r; // a column that did not spread beyond the tube
    flat.Rr = -0.07;
    rows.push_back(calib::results_table_row(s, flat));
    const std::string path = dir + "/results.csv";
    calib::write_results_table(path, rows, "test");
    std::size_t skipped = 0;
    const auto back = calib::read_master_curve_table(path, "", &skipped);
    REQUIRE(back.size() == 1); // the row with Rr <= 0 is left out of the master curve
    CHECK(skipped == 1);
    CHECK(back[0].alpha == 2.0);
    CHECK(back[0].Rr == 1.1);
    CHECK(back[0].mu_11 == 0.2);
    CHECK(back[0].x_2 == 0.0);
    CHECK(back[0].shape == "sphere");
    CHECK_THROWS_WITH(calib::read_master_curve_table(path, "voronoi"),
                      Catch::Contains("no rows of shape voronoi"));

    // a sweep's table of one species leaves mu_22 empty: mu_p is mu_11; with a second species
    // (x_2 > 0) mu_22 is needed
    const std::string one = dir + "/one_species.csv";
    {
        std::ofstream f(one);
        f << "case_id,shape,seed,mu_11,mu_22,mu_w,x_2,alpha,Rr\n"
             "a,voronoi,1,0.3,,0.15,0,2.17,2.1\n";
    }
    const auto single = calib::read_master_curve_table(one, "voronoi");
    REQUIRE(single.size() == 1);
    CHECK(single[0].mu_22 == 0.3);
    CHECK(calib::row_alpha_eff(single[0], 2.0) == Approx(2.17 / std::sqrt(0.15 + 2.0 * 0.3)));
    {
        std::ofstream f(one, std::ios::app);
        f << "b,voronoi,1,0.3,,0.15,0.5,2.17,2.1\n";
    }
    CHECK_THROWS_WITH(calib::read_master_curve_table(one, "voronoi"),
                      Catch::Contains("line 3), column mu_22: missing value"));

    // a free beta: the curve is refitted at that beta, the same as a surrogate made with it
    calib::SurrogateOptions at2, at3;
    at2.beta = 2.0;
    at3.beta = 3.0;
    at2.bootstrap = at3.bootstrap = 0;
    const calib::Surrogate s2(known_table(2.0), at2, "known"), s3(known_table(2.0), at3, "known");
    calib::ParamValues v;
    v.mu_11 = 0.3;
    v.mu_22 = 0.5;
    v.beta = 3.0;
    CHECK(s2.predict(1.5, 0.5, v) == Approx(s3.predict(1.5, 0.5, v)).epsilon(1e-12));
    v.beta = 2.0;
    CHECK(s3.predict(1.5, 0.5, v) == Approx(s2.predict(1.5, 0.5, v)).epsilon(1e-12));
    CHECK(s2.predict(1.5, 0.5, v) ==
          Approx(law(aeff_of(1.5, 0.5, 0.3, 0.5, 0.4, 2.0))).epsilon(2e-3));
}

// SPDX-License-Identifier: MIT
// The sweep analysis on synthetic tables with known laws: the laws and transitions come back,
// the beta refit finds the beta the data were made with (and not the default), the phi_i^0.5
// test tells a packing-dependent law from one that is not; results tables round-trip through
// CSV and HDF5 bitwise.
#include <cmath>
#include <filesystem>

#include <catch2/catch.hpp>

#include "calib/analysis.h"
#include "calib/mixture.h"
#include "sim/random.h"

using namespace pilelab;

namespace {

/// Lube-like run-out law: Rr = 1.24 a (a < 1.7), continuous beyond with exponent 0.5.
double lube(double a) {
    return a < 1.7 ? 1.24 * a : 1.24 * 1.7 * std::pow(a / 1.7, 0.5);
}

/// 3 friction pairs x 3 mixing ratios x 8 heights, Rr from `law(alpha_eff(beta_true), phi)`.
calib::ResultsTable synthetic(double beta_true, double noise, bool phi_law,
                              std::uint64_t seed = 3) {
    calib::ResultsTable t;
    t.columns = calib::standard_columns(2);
    t.text_columns = calib::standard_text_columns;
    t.source = "synthetic";
    sim::Rng rng(seed);
    const double pairs[3][2] = {{0.1, 0.8}, {0.4, 0.1}, {0.8, 0.2}};
    int id = 0;
    for (const auto& mu : pairs)
        for (double x2 : {0.1, 0.3, 0.5})
            for (double alpha : {0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 8.0, 16.0}) {
                calib::ResultsTable::Row r;
                const double mu12 = 2 * mu[0] * mu[1] / (mu[0] + mu[1]);
                const double mp =
                    calib::effective_friction({1 - x2, x2}, {mu[0], mu12, mu12, mu[1]});
                const double phi = (id % 2) ? 0.8 : 0.55; // dense and loose columns
                double a_eff = calib::effective_aspect_ratio(alpha, 0.4, mp, beta_true);
                if (phi_law) a_eff *= std::sqrt(phi);
                const double jitter = std::exp(noise * (2 * rng.uniform() - 1) * std::sqrt(3.0));
                r.str["case_id"] = std::string("c").append(std::to_string(id++));
                r.str["shape"] = "sphere";
                r.num = {{"alpha", alpha},
                         {"mu_11", mu[0]},
                         {"mu_22", mu[1]},
                         {"mu_12", mu12},
                         {"mu_w", 0.4},
                         {"x_2", x2},
                         {"n_species", 2},
                         {"phi_i", phi},
                         {"R_i", 0.01},
                         {"H_i", alpha * 0.01},
                         {"Rr", lube(a_eff) * jitter},
                         {"H_inf", 0.01 * std::min(alpha, 1.0)},
                         {"V_cone", 1e-6 * a_eff},
                         {"V_init", 1e-6},
                         {"T_max", 1.5 * std::sqrt(a_eff) * jitter},
                         {"T_f", 4 * std::sqrt(a_eff) * jitter},
                         {"P_11", (1 - x2) * (1 - x2)},
                         {"P_12", 2 * x2 * (1 - x2)},
                         {"P_22", x2 * x2}};
                t.rows.push_back(r);
            }
    return t;
}

} // namespace

TEST_CASE("the laws come back from a synthetic sweep", "[calib][analysis]") {
    const auto t = synthetic(2.0, 0.02, false);
    calib::AnalysisOptions o;
    o.bootstrap = 40;
    const auto a = calib::analyze(t, o);
    REQUIRE(a.cases.size() == 72);
    const auto& rr = a.laws[0];
    REQUIRE(rr.name == "Rr_vs_alpha_eff");
    REQUIRE(rr.error.empty());
    CHECK(rr.fit.exponents[0] == Approx(1.0).margin(0.06));
    CHECK(rr.fit.exponents[1] == Approx(0.5).margin(0.06));
    CHECK(rr.fit.breaks[0] == Approx(1.7).epsilon(0.2));
    CHECK(rr.fit.exponents_se.size() == 2);
    const auto& tm = a.laws[3];
    REQUIRE(tm.name == "Tmax_vs_sqrt_alpha_eff");
    // T_max = 1.5 (alpha_eff^0.5)^1: one law with exponent 1 on both segments
    CHECK(tm.fit.exponents[0] == Approx(1.0).margin(0.1));
    CHECK(tm.fit.exponents[1] == Approx(1.0).margin(0.1));
    // the contact check sees the theory values it was given
    CHECK(a.contacts.cases == 72);
    CHECK(a.contacts.max_abs_dev < 1e-12);
    CHECK(calib::analysis_text(a).find("Rr_vs_alpha_eff") != std::string::npos);
    CHECK(calib::analysis_json(a).find("\"beta_fit\"") != std::string::npos);
}

TEST_CASE("beta is refitted by the collapse of all cases", "[calib][analysis]") {
    for (double beta_true : {1.0, 4.0}) {
        const auto t = synthetic(beta_true, 0.01, false, 11);
        calib::AnalysisOptions o;
        o.bootstrap = 30;
        const auto a = calib::analyze(t, o);
        INFO("beta_true " << beta_true << ": fit " << a.beta.beta << " +- " << a.beta.se);
        CHECK(a.beta.beta == Approx(beta_true).epsilon(0.15));
        CHECK(a.beta.se > 0);
        CHECK(std::abs(a.beta.beta - beta_true) < 4 * a.beta.se + 0.05 * beta_true);
        CHECK(a.beta.rms < a.beta.rms_default); // the default beta = 2 collapses worse
        CHECK_FALSE(a.beta.at_bound);
    }
    // without friction contrast beta cannot be identified, and the analysis says so
    auto t = synthetic(2.0, 0.01, false);
    for (auto& r : t.rows) {
        r.num["mu_11"] = r.num["mu_22"] = r.num["mu_12"] = 0.4;
        r.num.erase("mu_p");
    }
    const auto a = calib::analyze(t, {});
    CHECK(std::isnan(a.beta.beta));
    CHECK(a.beta.note.find("not identifiable") != std::string::npos);
}

TEST_CASE("the phi_i^0.5 correction test tells the two cases apart", "[calib][analysis]") {
    calib::AnalysisOptions o;
    o.bootstrap = 0;
    o.refit_beta = false;
    const auto with = calib::analyze(synthetic(2.0, 0.01, true), o);
    CHECK(with.phi.rms_with < 0.5 * with.phi.rms_without);
    CHECK(with.phi.verdict.find("improves") != std::string::npos);
    const auto without = calib::analyze(synthetic(2.0, 0.01, false), o);
    CHECK(without.phi.rms_with > 1.5 * without.phi.rms_without);
    CHECK(without.phi.verdict.find("worsens") != std::string::npos);
}

TEST_CASE("columns only a few grains high can be left out", "[calib][analysis]") {
    auto t = synthetic(2.0, 0.01, false);
    for (auto& r : t.rows) r.num["d_mean"] = 0.002; // H_i = alpha 10 mm: alpha 0.5 is 2.5 d
    calib::AnalysisOptions o;
    o.bootstrap = 0;
    o.refit_beta = false;
    CHECK(calib::analyze(t, o).cases.size() == 72);
    o.min_height_d = 3;
    const auto a = calib::analyze(t, o);
    CHECK(a.cases.size() == 63);
    for (const auto& c : a.cases) CHECK(c.alpha >= 1.0);
    REQUIRE(!a.notes.empty());
    CHECK(a.notes[0].find("< 3 d") != std::string::npos);
}

TEST_CASE("a table without the needed columns is refused naming the column", "[calib][analysis]") {
    calib::ResultsTable t;
    t.columns = {"case_id", "alpha"};
    t.source = "t.csv";
    try {
        calib::analyze(t, {});
        FAIL("no error");
    } catch (const calib::TableError& e) {
        CHECK(std::string(e.what()).find("column Rr") != std::string::npos);
    }
}

TEST_CASE("results tables round-trip through CSV and HDF5 bitwise", "[calib][table]") {
    auto t = synthetic(2.0, 0.05, false);
    t.rows[0].num["t_f"] = std::numeric_limits<double>::quiet_NaN(); // never halted
    t.rows[1].num["Rr"] = 0.1 + 0.2;                                 // not a short decimal
    const std::string dir = std::string(PILELAB_TEST_TMP) + "/table";
    std::filesystem::create_directories(dir);
    calib::ResultsTable::Series ts; // a time series kept in the HDF5 table only
    ts.time_s = {0.0, 0.1, 0.2};
    ts.r_front_m = {0.01, 0.02, 0.025};
    ts.ke_mean_J = {0.0, 1e-6, 1e-9};
    ts.contact_fraction = {0.5, 0.4, 0.1, 0.49, 0.42, 0.09, 0.48, 0.42, 0.1};
    ts.n_pairs = 3;
    t.series["c1"] = ts;
    calib::write_table_csv(dir + "/t.csv", t);
    calib::write_table_h5(dir + "/t.h5", t);
    const auto c = calib::read_table(dir + "/t.csv");
    const auto h = calib::read_table(dir + "/t.h5");
    CHECK(calib::table_cells(c) == calib::table_cells(t));
    CHECK(calib::table_cells(h) == calib::table_cells(t));
    CHECK(c.rows[1].get("Rr") == 0.1 + 0.2); // bitwise
    CHECK(std::isnan(h.rows[0].get("t_f")));
    REQUIRE(h.series.count("c1") == 1);
    CHECK(h.series.size() == 1);
    CHECK(h.series.at("c1").r_front_m == ts.r_front_m);
    CHECK(h.series.at("c1").contact_fraction == ts.contact_fraction);
    CHECK(h.series.at("c1").n_pairs == 3);
    CHECK(c.series.empty());
    CHECK(c.columns == t.columns);
    CHECK_THROWS_AS(calib::read_table(dir + "/missing.csv"), calib::TableError);
}

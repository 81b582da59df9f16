// SPDX-License-Identifier: MIT
// The NLopt layer of the calibration (calib::minimize): every selectable algorithm finds the
// minimum of a smooth two-parameter bowl in a box; the evaluation budget, stopval, xtol and the
// time limit stop it; the seed makes stochastic searches repeatable; an exception from the
// objective (a failing DEM column, Ctrl-C) comes out unchanged.
#include <cmath>
#include <stdexcept>

#include <catch2/catch.hpp>

#include "calib/calibrate.h"

using namespace pilelab;

namespace {

const std::vector<double> lo{0.05, 0.05}, hi{0.8, 0.8};

/// A tilted, anisotropic bowl with its minimum 0 at (0.2, 0.55), like chi^2 near its optimum.
double bowl(const std::vector<double>& x) {
    const double a = (x[0] - 0.2) / 0.05, b = (x[1] - 0.55) / 0.08;
    return a * a + b * b + 0.6 * a * b;
}

calib::OptimizerSettings opts(const std::string& algorithm, int budget) {
    calib::OptimizerSettings o;
    o.algorithm = algorithm;
    o.max_evals = budget;
    return o;
}

} // namespace

TEST_CASE("every selectable NLopt algorithm finds the minimum of a bowl", "[calib][nlopt]") {
    // names from the list the calibration file accepts
    std::vector<std::string> names;
    {
        const std::string all = calib::nlopt_algorithm_names();
        std::size_t a = 0;
        while (a < all.size()) {
            const std::size_t b = std::min(all.find(", ", a), all.size());
            names.push_back(all.substr(a, b - a));
            a = b + 2;
        }
    }
    REQUIRE(names.size() >= 10);
    for (const auto& n : names) {
        INFO(n);
        calib::OptimizerSettings o = opts(n, 4000);
        o.xtol_rel = 1e-6;
        REQUIRE_NOTHROW(o.validate("dem"));
        const auto r = calib::minimize(o, "dem", lo, hi, {0.7, 0.1}, bowl);
        INFO(r.reason << ", " << r.evals << " evaluations, f = " << r.f);
        CHECK(r.evals <= 4000);
        // a bowl value of 0.05 is 0.2 sd of the curvature: closer than any DEM noise
        CHECK(r.f < 0.05);
        CHECK(r.x[0] == Approx(0.2).margin(0.02));
        CHECK(r.x[1] == Approx(0.55).margin(0.03));
    }
}

TEST_CASE("budget, stopval, xtol and seed act as documented", "[calib][nlopt]") {
    int calls = 0;
    auto counted = [&](const std::vector<double>& x) {
        ++calls;
        for (std::size_t k = 0; k < x.size(); ++k) {
            CHECK(x[k] >= lo[k]); // never outside the box
            CHECK(x[k] <= hi[k]);
        }
        return bowl(x);
    };
    SECTION("the budget is the largest number of evaluations") {
        const auto r = calib::minimize(opts("GN_CRS2_LM", 25), "dem", lo, hi, {0.7, 0.1}, counted);
        CHECK(calls == 25);
        CHECK(r.evals == 25);
        CHECK(r.reason == "evaluation budget used");
        CHECK(r.f == Approx(bowl(r.x))); // the best point evaluated
    }
    SECTION("the budget holds for CRS2 with a small population too") {
        auto o = opts("GN_CRS2_LM", 10);
        o.population = 6;
        const auto r = calib::minimize(o, "dem", lo, hi, {0.7, 0.1}, counted);
        CHECK(calls == 10);
        CHECK(r.evals == 10);
        CHECK(r.reason == "evaluation budget used");
    }
    SECTION("stopval ends the search once reached") {
        auto o = opts("LN_BOBYQA", 1000);
        o.stopval = 0.5;
        const auto r = calib::minimize(o, "dem", lo, hi, {0.7, 0.1}, counted);
        CHECK(r.reason == "stopval reached");
        CHECK(r.f <= 0.5);
        CHECK(calls < 1000);
    }
    SECTION("xtol_rel converges a local search before the budget") {
        auto o = opts("LN_SBPLX", 5000);
        o.xtol_rel = 1e-4;
        const auto r = calib::minimize(o, "dem", lo, hi, {0.7, 0.1}, counted);
        CHECK(r.reason == "xtol reached");
        CHECK(calls < 5000);
    }
    SECTION("a start outside the box is clamped into it") {
        const auto r = calib::minimize(opts("LN_BOBYQA", 200), "dem", lo, hi, {2.0, -1.0}, counted);
        CHECK(r.f < 0.05);
    }
    SECTION("the seed repeats a stochastic search and another seed changes it") {
        auto trace = [](std::uint64_t seed) {
            std::vector<std::vector<double>> xs;
            auto o = opts("GN_CRS2_LM", 40);
            o.seed = seed;
            calib::minimize(o, "dem", lo, hi, {0.7, 0.1}, [&](const std::vector<double>& x) {
                xs.push_back(x);
                return bowl(x);
            });
            return xs;
        };
        const auto a = trace(7), b = trace(7), c = trace(8);
        CHECK(a == b);
        CHECK(a != c);
    }
}

TEST_CASE("an exception from the objective comes out of the search unchanged", "[calib][nlopt]") {
    int calls = 0;
    auto failing = [&](const std::vector<double>& x) {
        if (++calls == 5) throw calib::CalibrationInterrupted();
        return bowl(x);
    };
    CHECK_THROWS_AS(calib::minimize(opts("GN_CRS2_LM", 100), "dem", lo, hi, {0.7, 0.1}, failing),
                    calib::CalibrationInterrupted);
    CHECK(calls == 5);
    auto bad_column = [](const std::vector<double>&) -> double {
        throw calib::CalibrationError("DEM column failed (R_i = 6 mm): boom");
    };
    CHECK_THROWS_WITH(
        calib::minimize(opts("LN_BOBYQA", 100), "dem", lo, hi, {0.7, 0.1}, bad_column),
        Catch::Contains("DEM column failed"));
    // NLopt's own refusal names the setting
    auto o = opts("GN_CRS2_LM", 100);
    o.population = 2; // CRS2 needs n + 1 = 3
    CHECK_THROWS_WITH(calib::minimize(o, "dem", lo, hi, {0.7, 0.1}, bowl),
                      Catch::Contains("dem") && Catch::Contains("population"));
}

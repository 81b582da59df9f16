// SPDX-License-Identifier: MIT
// The piecewise power-law fitter recovers known laws from noisy synthetic data.
#include <cmath>

#include <catch2/catch.hpp>

#include "calib/scaling.h"
#include "sim/random.h"

using namespace pilelab;

namespace {

/// Lube-like run-out: Rr = 1.24 a (a < 1.7), continuous beyond with exponent 0.5.
double lube(double a) {
    return a < 1.7 ? 1.24 * a : 1.24 * 1.7 * std::pow(a / 1.7, 0.5);
}

} // namespace

TEST_CASE("one transition is recovered with honest uncertainties", "[calib][scaling]") {
    sim::Rng rng(5);
    std::vector<double> x, y;
    for (int k = 0; k < 40; ++k) {
        const double a = 0.3 * std::pow(40.0, k / 39.0); // 0.3 .. 12
        x.push_back(a);
        y.push_back(lube(a) * std::exp(0.03 * (rng.uniform() * 2 - 1) * std::sqrt(3.0))); // 3 %
    }
    calib::PowerLawOptions o;
    o.transitions = 1;
    o.bootstrap = 100;
    const auto f = calib::fit_power_law(x, y, o);
    REQUIRE(f.breaks.size() == 1);
    CHECK(f.exponents[0] == Approx(1.0).margin(0.05));
    CHECK(f.exponents[1] == Approx(0.5).margin(0.05));
    CHECK(f.prefactors[0] == Approx(1.24).epsilon(0.05));
    CHECK(f.breaks[0] == Approx(1.7).epsilon(0.15));
    CHECK(f.rms_log == Approx(0.03).epsilon(0.35));
    REQUIRE(f.exponents_se.size() == 2);
    // the truth lies within 3 standard errors, and the errors are not absurdly small or large
    CHECK(std::abs(f.exponents[1] - 0.5) < 3 * f.exponents_se[1] + 1e-3);
    CHECK(f.exponents_se[1] > 1e-3);
    CHECK(f.exponents_se[1] < 0.1);
    CHECK(f(5.0) == Approx(lube(5.0)).epsilon(0.03));
}

TEST_CASE("two transitions (deposit height vs alpha)", "[calib][scaling]") {
    // rising, flat, rising: y = x^1 below 1, x^0.1 up to 4, x^0.8 beyond (continuous)
    auto law = [](double a) {
        if (a < 1) return a;
        if (a < 4) return std::pow(a, 0.1);
        return std::pow(4.0, 0.1) * std::pow(a / 4, 0.8);
    };
    sim::Rng rng(9);
    std::vector<double> x, y;
    for (int k = 0; k < 60; ++k) {
        const double a = 0.2 * std::pow(100.0, k / 59.0);
        x.push_back(a);
        y.push_back(law(a) * (1 + 0.01 * (rng.uniform() - 0.5)));
    }
    calib::PowerLawOptions o;
    o.transitions = 2;
    o.bootstrap = 0;
    const auto f = calib::fit_power_law(x, y, o);
    REQUIRE(f.breaks.size() == 2);
    CHECK(f.breaks[0] == Approx(1.0).epsilon(0.1));
    CHECK(f.breaks[1] == Approx(4.0).epsilon(0.1));
    CHECK(f.exponents[0] == Approx(1.0).margin(0.03));
    CHECK(f.exponents[1] == Approx(0.1).margin(0.03));
    CHECK(f.exponents[2] == Approx(0.8).margin(0.03));
}

TEST_CASE("bad data is refused", "[calib][scaling]") {
    CHECK_THROWS(calib::fit_power_law({1, 2, 3}, {1, 2, -1}));
    CHECK_THROWS(calib::fit_power_law({1, 2}, {1, 2}));
    CHECK_THROWS(calib::fit_power_law({1, 2, 3, 4}, {1, 2, 3}));
    calib::PowerLawOptions o;
    o.transitions = 0;
    const auto f = calib::fit_power_law({1, 2, 4, 8}, {3, 6, 12, 24}, o);
    CHECK(f.exponents[0] == Approx(1.0));
    CHECK(f.prefactors[0] == Approx(3.0));
}

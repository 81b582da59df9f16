// SPDX-License-Identifier: MIT
// Mixture theory (physics.md 4) against hand values.
#include <cmath>

#include <catch2/catch.hpp>

#include "calib/mixture.h"

using namespace pilelab::calib;

TEST_CASE("well-mixed contact probabilities", "[calib][mixture]") {
    const auto p = contact_probabilities({0.7, 0.3});
    REQUIRE(p.size() == 3);
    CHECK(p[0] == Approx(0.49));
    CHECK(p[1] == Approx(0.42));
    CHECK(p[2] == Approx(0.09));
    CHECK(p[0] + p[1] + p[2] == Approx(1.0));
    const auto q = contact_probabilities({1, 1, 2}); // normalised: 0.25, 0.25, 0.5
    CHECK(q[0] == Approx(0.0625));
    CHECK(q[1] == Approx(0.125)); // 12
    CHECK(q[2] == Approx(0.25));  // 13
    CHECK(q[5] == Approx(0.25));  // 33
    CHECK_THROWS(contact_probabilities({0, 0}));
}

TEST_CASE("effective friction and aspect ratio", "[calib][mixture]") {
    // 1:1 mixture, mu_11 = 0.2, mu_22 = 0.8, harmonic mu_12 = 0.32
    const double mu12 = 2 * 0.2 * 0.8 / 1.0;
    const double mp = effective_friction({0.5, 0.5}, {0.2, mu12, mu12, 0.8});
    CHECK(mp == Approx(0.25 * 0.2 + 0.5 * 0.32 + 0.25 * 0.8));
    // pure species: mu_p = mu_11
    CHECK(effective_friction({1, 0}, {0.3, 0.5, 0.5, 0.7}) == Approx(0.3));
    // alpha_eff = alpha sqrt(1/(mu_w + beta mu_p)): alpha 4, mu_w 0.4, mu_p 0.3, beta 2 -> 4/1
    CHECK(effective_aspect_ratio(4.0, 0.4, 0.3) == Approx(4.0));
    CHECK(effective_aspect_ratio(2.0, 0.4, 0.4, 1.5) == Approx(2.0 / 1.0));
    CHECK(packing_corrected_aspect_ratio(3.0, 0.64) == Approx(2.4));
    CHECK(effective_base_friction({0.5, 0.5}, {0.2, 0.4}) == Approx(0.3));
    CHECK_THROWS(effective_aspect_ratio(1.0, 0.0, 0.0));
}

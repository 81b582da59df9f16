// SPDX-License-Identifier: MIT
// The case runner: concurrent cases give the same results as one at a time, the cache returns
// them without recomputing, and a bad case fails alone with its message.
#include <filesystem>

#include <catch2/catch.hpp>

#include "calib/runner.h"
#include "calib/sweep.h"

using namespace pilelab;

namespace {
sim::Settings small(double mu, std::uint64_t seed) {
    sim::Settings s;
    s.column.radius_m = 0.004;
    s.column.height_m = 0.005;
    s.base.half_width_m = 0.011;
    s.time.t_end_s = 0.25;
    s.grains.species[0].mu = mu;
    s.seed = seed;
    return s;
}
} // namespace

TEST_CASE("cases run concurrently, deterministically, and come back from the cache",
          "[calib][runner]") {
    const std::string dir = std::string(PILELAB_TEST_TMP) + "/runner_cache";
    std::filesystem::remove_all(dir);
    std::vector<sim::Settings> cases = {small(0.2, 1), small(0.6, 1), small(0.2, 2)};
    calib::RunnerOptions o;
    o.parallel = 2;
    o.cache_dir = dir;
    const auto a = calib::run_cases(cases, o);
    for (const auto& c : a) {
        INFO(c.error);
        REQUIRE(c.ok);
        CHECK_FALSE(c.cached);
    }
    CHECK(a[0].result.R_inf != a[1].result.R_inf); // friction matters
    o.parallel = 1;
    const auto b = calib::run_cases(cases, o);
    for (std::size_t k = 0; k < cases.size(); ++k) {
        CHECK(b[k].cached);
        CHECK(b[k].result.R_inf == a[k].result.R_inf);
        CHECK(b[k].result.t_max == a[k].result.t_max);
        CHECK(b[k].result.radii_8 == a[k].result.radii_8);
    }
    // without the cache, one at a time: the same numbers (bitwise)
    calib::RunnerOptions fresh;
    fresh.parallel = 1;
    const auto c = calib::run_cases({cases[1]}, fresh);
    REQUIRE(c[0].ok);
    CHECK(c[0].result.R_inf == a[1].result.R_inf);
    CHECK(c[0].result.H_inf == a[1].result.H_inf);
}

TEST_CASE("cases stopped by a signal are counted as interrupted, not failed", "[calib][runner]") {
    calib::RunnerOptions o;
    o.parallel = 1;
    o.stop_requested = [] { return true; }; // a SIGTERM before the first case
    calib::RunnerProgress last;
    int reports = 0;
    o.progress = [&](const calib::RunnerProgress& p) {
        last = p;
        ++reports;
    };
    const auto r = calib::run_cases({small(0.3, 1), small(0.3, 2)}, o);
    REQUIRE(reports == 2);
    CHECK_FALSE(r[0].ok);
    CHECK(r[0].error == "interrupted");
    CHECK(last.interrupted == 2);
    CHECK(last.failed == 0);
    CHECK(last.done == 0);
}

TEST_CASE("a bad case fails alone", "[calib][runner]") {
    sim::Settings bad = small(0.3, 1);
    bad.contact.restitution = 2.0;
    calib::RunnerOptions o;
    o.parallel = 2;
    const auto r = calib::run_cases({bad, small(0.3, 3)}, o);
    CHECK_FALSE(r[0].ok);
    CHECK(r[0].error.find("contact.restitution") != std::string::npos);
    CHECK(r[1].ok);
}

TEST_CASE("a sweep starts its cases longest first, shortest first or in file order",
          "[calib][sweep]") {
    // costs by height (grains x steps ~ R^2 H^1.5): cases 1 and 3 tie, so stability shows
    const double h[] = {0.01, 0.03, 0.02, 0.03, 0.005};
    std::vector<calib::SweepCase> cases;
    for (double hk : h) {
        calib::SweepCase c;
        c.settings.column.height_m = hk;
        cases.push_back(c);
    }
    auto sorted = [&](calib::CaseOrder o, std::vector<std::size_t> todo) {
        calib::sort_cases(todo, cases, o);
        return todo;
    };
    using V = std::vector<std::size_t>;
    CHECK(sorted(calib::CaseOrder::longest, {0, 1, 2, 3, 4}) == V{1, 3, 2, 0, 4});
    CHECK(sorted(calib::CaseOrder::shortest, {0, 1, 2, 3, 4}) == V{4, 0, 2, 1, 3});
    CHECK(sorted(calib::CaseOrder::file, {3, 0, 4, 2}) == V{0, 2, 3, 4});
    CHECK(sorted(calib::CaseOrder::shortest, {3, 2}) == V{2, 3}); // only the unfinished ones
}

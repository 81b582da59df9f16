// SPDX-License-Identifier: MIT
// The whole chain a lab runs on its photos, applied to a simulated pile: pilelab simulate ->
// pilelab render --view lab (a calibrated top view + its JSON scale) -> pilelab measure-pile.
// The radius measured on the picture must agree with the simulation's own R_inf.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <sys/wait.h>

#include <catch2/catch.hpp>

#include "tests/apps/cli.h"

namespace fs = std::filesystem;

namespace {

std::string dir() {
    return pilelab::test::tmp_dir("lab_view");
}

using pilelab::test::json_number;
using pilelab::test::Out;

Out run(const std::string& args) {
    return pilelab::test::run_pilelab_in(dir(), args);
}

// A low, wide column of 1 mm spheres (about 2,000 grains) on a rough base: the pile is some 30
// grains across, so the grains at its edge weigh little in R_inf.
const char* pile = R"(seed = 7
[grains]
diameter_m = 0.001
[column]
radius_m = 0.010
aspect_ratio = 0.5
[base]
kind = "rough"
[time]
t_end_s = 1.0
[output]
snapshot_interval_s = 0
)";

/// Renders pile.h5 in the lab view (`look_args` added) to stem.png + stem.json and measures the
/// pile on it with pilelab measure-pile; returns R_inf (mm).
double render_and_measure(const std::string& stem, const std::string& look_args) {
    const Out ren = run("render pile.h5 --view lab " + look_args + " -o " + stem + ".png");
    INFO(ren.text);
    REQUIRE(ren.code == 0);
    REQUIRE(fs::exists(dir() + "/" + stem + ".json"));
    const Out m = run("measure-pile " + stem + ".png --scale-json " + stem +
                      ".json --R-i 10 --grain-mm 1 --json");
    INFO(m.text);
    REQUIRE(m.code == 0);
    return json_number(m.text, "R_inf_mm");
}

} // namespace

TEST_CASE("a lab-view render of a simulated pile measures the simulation's R_inf",
          "[apps][vision][render][slow]") {
    std::ofstream(dir() + "/pile.toml") << pile;
    fs::remove(dir() + "/pile.h5");
    const Out sim = run("simulate pile.toml -o pile.h5 --quiet --threads 2");
    INFO(sim.text);
    REQUIRE(sim.code == 0);
    const Out info = run("info pile.h5 --json");
    REQUIRE(info.code == 0);
    const double R_sim_mm = 1e3 * json_number(info.text, "R_inf");

    const double R_photo_mm = render_and_measure("pile_lab", "");
    // The photo sees the outline of the pile, the simulation the farthest grain of the main mass
    // on each ray: they differ by a fraction of a grain at the edge; 3 % is the issue's bound.
    INFO("R_inf: simulation " << R_sim_mm << " mm, measured on the picture " << R_photo_mm
                              << " mm");
    CHECK(std::abs(R_photo_mm - R_sim_mm) <= 0.03 * R_sim_mm);

    // the photo look (glass-bead colours, textured plate, soft light, sensor noise): the same
    // measurement on it, within the same 3 %
    const double R_look_mm = render_and_measure("pile_photo", "--look photo");
    INFO("R_inf: simulation " << R_sim_mm << " mm, measured on the photo look " << R_look_mm
                              << " mm");
    CHECK(std::abs(R_look_mm - R_sim_mm) <= 0.03 * R_sim_mm);
    // --look photo is for the lab view only: exit 2 naming the option
    const Out bad = run("render pile.h5 --view iso --look photo -o pile_iso.png");
    CHECK(bad.code == 2);
    CHECK(bad.text.find("--look") != std::string::npos);
}

// SPDX-License-Identifier: MIT
// Configuration reading: every mistake is an error that names the key (and line), values are
// checked for physical sense, overrides apply, and the echoed configuration reproduces the run.
#include <catch2/catch.hpp>

#include "apps/config.h"

using namespace pilelab;
using apps::ConfigError;
using apps::load_config_text;

namespace {
void fails_with(const std::string& text, const std::string& needle) {
    INFO(text);
    CHECK_THROWS_WITH(load_config_text(text, "c.toml"), Catch::Contains(needle));
}
} // namespace

TEST_CASE("the demo configuration is valid and as documented", "[apps][config]") {
    const apps::Config c = load_config_text(apps::demo_config, "demo");
    CHECK(c.settings.column.radius_m == 0.015);
    CHECK(c.settings.column.height_m == Approx(0.03));
    CHECK(c.settings.grains.shape == sim::GrainShape::sphere);
    CHECK(c.settings.base.kind == sim::BaseKind::rough);
    CHECK(std::isnan(c.settings.contact.kn_N_m));   // "auto"
    REQUIRE(c.settings.grains.species.size() == 2); // a bi-frictional 1:1 mixture
    CHECK(c.settings.grains.species[0].number_fraction == 0.5);
}

TEST_CASE("configuration mistakes name the key", "[apps][config]") {
    fails_with("[contact]\nrestitutoin = 0.5\n", "unknown key contact.restitutoin");
    fails_with("[contakt]\nrestitution = 0.5\n", "unknown key contakt");
    fails_with("[contact]\nrestitution = \"high\"\n", "contact.restitution: expected a number");
    fails_with("[contact]\nrestitution = 1.5\n", "contact.restitution");
    fails_with("[contact]\nrestitution = 0.0\n", "(0, 1]");
    fails_with("[[species]]\nmu = -0.2\n", "species[1].mu");
    fails_with("[[species]]\nmu_base = -1\n", "species[1].mu_base");
    fails_with("[column]\nheight_m = 0\n", "column.height_m");
    fails_with("[column]\nheight_m = -0.01\n", "column.height_m");
    fails_with("[column]\nradius_m = 0.01\nheight_m = 0.02\naspect_ratio = 2\n", "not both");
    fails_with("[grains]\nshape = \"cube\"\n", "grains.shape: expected one of sphere, voronoi");
    fails_with("[grains]\ndiameter_m = 0.002\n[grains]\n", "c.toml"); // TOML syntax error
    fails_with("[friction]\nmu_13 = 0.3\n", "friction.mu_13");
    fails_with("[contact]\ndamping = \"gamma\"\n", "contact.gamma_n_per_s");
    fails_with("seed = -3\n", "seed");
}

TEST_CASE("the line of a bad key is reported", "[apps][config]") {
    CHECK_THROWS_WITH(load_config_text("seed = 1\n\n[contact]\nrestitution = 2\n", "c.toml"),
                      Catch::Contains("c.toml"));
    CHECK_THROWS_WITH(load_config_text("seed = 1\n[contact]\nbogus = 2\n", "c.toml"),
                      Catch::Contains("c.toml:3"));
}

TEST_CASE("overrides and the echo reproduce the settings", "[apps][config]") {
    const apps::Config c =
        load_config_text(apps::demo_config, "demo",
                         {"column.aspect_ratio=4", "contact.restitution=0.5", "species[1].mu=0.25",
                          "seed=9", "base.kind=flat", "friction.rule=min"});
    CHECK(c.settings.column.height_m == Approx(0.06));
    CHECK(c.settings.contact.restitution == 0.5);
    CHECK(c.settings.grains.species[0].mu == 0.25);
    CHECK(c.settings.seed == 9);
    CHECK(c.settings.base.kind == sim::BaseKind::flat);
    CHECK(c.settings.grains.friction_rule == sim::FrictionRule::min);
    // the effective TOML (written into the run file) parses back to the same settings
    const apps::Config back = load_config_text(c.echo.config_toml, "echo");
    CHECK(back.settings.column.height_m == c.settings.column.height_m);
    CHECK(back.settings.contact.restitution == c.settings.contact.restitution);
    CHECK(back.settings.grains.diameter_m == c.settings.grains.diameter_m);
    CHECK(back.settings.grains.species[0].mu == c.settings.grains.species[0].mu);
    CHECK(back.echo.config_toml == c.echo.config_toml);
    bool found = false;
    for (const auto& [k, v] : c.echo.flat)
        if (k == "contact.restitution") found = v == "0.5";
    CHECK(found);
    CHECK_THROWS_AS(load_config_text(apps::demo_config, "demo", {"nonsense"}), ConfigError);
    CHECK_THROWS_WITH(load_config_text(apps::demo_config, "demo", {"contact.typo=1"}),
                      Catch::Contains("contact.typo"));
}

TEST_CASE("mixtures: species, fractions and explicit unlike friction", "[apps][config]") {
    const apps::Config c = load_config_text(R"(
[[species]]
name = "glass"
number_fraction = 0.7
mu = 0.2
[[species]]
name = "sand"
number_fraction = 0.3
mu = 0.8
mu_base = 0.3
[friction]
mu_12 = 0.5
)",
                                            "mix.toml");
    REQUIRE(c.settings.grains.species.size() == 2);
    CHECK(c.settings.grains.species[1].name == "sand");
    CHECK(c.settings.grains.species[1].mu_base == 0.3);
    REQUIRE(c.settings.grains.friction_pairs.size() == 1);
    CHECK(c.settings.grains.friction_pairs[0].a == 0);
    CHECK(c.settings.grains.friction_pairs[0].b == 1);
    CHECK(c.settings.grains.friction_pairs[0].mu == 0.5);
}

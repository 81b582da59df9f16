// SPDX-License-Identifier: MIT
// Configuration reading: every mistake is an error that names the key (and line), values are
// checked for physical sense, overrides apply, and the echoed configuration reproduces the run.
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <catch2/catch.hpp>

#include "apps/config.h"
#include "sim/settings_table.h"

#include "bench/voronoi_bench.h"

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

TEST_CASE("bench --job lab runs examples/lab_column.toml", "[apps][config][poly]") {
    const sim::Settings file =
        apps::load_config_file(std::string(PILELAB_SOURCE_DIR) + "/examples/lab_column.toml")
            .settings;
    const sim::Settings built = bench::lab_column_settings();
    for (const sim::SettingKey& k : sim::setting_keys()) {
        INFO(k.name);
        CHECK(sim::value_text(k, built) == sim::value_text(k, file));
    }
    REQUIRE(built.grains.species.size() == file.grains.species.size());
    for (std::size_t i = 0; i < built.grains.species.size(); ++i)
        for (const sim::SpeciesKey& k : sim::species_keys()) {
            INFO("species " << i << " " << k.name);
            sim::SpeciesSettings a = built.grains.species[i], b = file.grains.species[i];
            if (k.num) CHECK(k.num(a) == k.num(b));
            if (k.string) CHECK(k.string(a) == k.string(b));
        }
}

TEST_CASE("the lab calibration's column is the lab-scale design's column", "[apps][config][poly]") {
    // examples/lab_calibration/column.toml must run what data/lab_voronoi was run with
    // (examples/lab_voronoi.toml [base]), or the surrogate stage fits another model
    const sim::Settings s = apps::load_config_file(std::string(PILELAB_SOURCE_DIR) +
                                                   "/examples/lab_calibration/column.toml")
                                .settings;
    CHECK(s.grains.shape == sim::GrainShape::voronoi);
    CHECK(s.column.packing == sim::PackingSource::voronoi);
    CHECK(s.grains.diameter_m == 0.002);
    CHECK(s.grains.sphero_radius_over_d == 0.05);
    CHECK(s.column.radius_m == 0.023);
    CHECK(s.column.solid_fraction == 0.8);
    CHECK(s.base.kind == sim::BaseKind::flat);
    CHECK(s.contact.restitution == 0.1);
    CHECK(std::isnan(s.contact.kn_N_m)); // the default K_n, as the design
    CHECK(std::isnan(s.time.dt_s));
    CHECK(s.time.t_end_s == 2.0);
    CHECK(s.seed == 1);
    REQUIRE(s.grains.species.size() == 2);
    CHECK(s.grains.species[0].name == "glass");
    CHECK(s.grains.species[1].name == "sand");
}

TEST_CASE("the Voronoi example and demo are valid Voronoi configurations", "[apps][config][poly]") {
    const apps::Config e =
        apps::load_config_file(std::string(PILELAB_SOURCE_DIR) + "/examples/voronoi_column.toml");
    const sim::Settings& s = e.settings;
    CHECK(s.grains.shape == sim::GrainShape::voronoi);
    CHECK(s.column.packing == sim::PackingSource::voronoi);
    CHECK(s.base.kind == sim::BaseKind::flat); // Voronoi grains stand on the plane
    CHECK(s.column.radius_m == 0.008);
    CHECK(s.column.height_m == Approx(0.016));
    CHECK(s.column.solid_fraction == 0.8);
    CHECK(s.grains.sphero_radius_over_d == 0.05);
    REQUIRE(s.grains.species.size() == 2);
    CHECK(s.grains.species[1].mu == 0.6);
    CHECK(s.time.dt_multiplicity == 4);
    CHECK(s.voronoi.removal == sim::VoronoiRemoval::target_volume);
    CHECK(s.voronoi.carve == sim::VoronoiCarve::automatic);
    CHECK(s.voronoi.mass_model == sim::VoronoiMass::exact);
    const apps::Config d = load_config_text(apps::demo_voronoi_config, "demo");
    CHECK(d.settings.grains.shape == sim::GrainShape::voronoi);
    CHECK(d.settings.column.radius_m < s.column.radius_m); // the demo is the smaller column
    CHECK(d.settings.base.kind == sim::BaseKind::flat);
    // Voronoi-only keys are refused where they cannot apply
    fails_with("[grains]\nshape = \"voronoi\"\n[column]\npacking = \"voronoi\"\n[base]\nkind = "
               "\"rough\"\n",
               "base.kind");
    fails_with("[voronoi]\njitter_q = 0.5\n", "[voronoi] applies to grains.shape = \"voronoi\"");
    fails_with("[grains]\nshape = \"voronoi\"\n[column]\npacking = \"voronoi\"\n[voronoi]\n"
               "jitter_q = 2\n",
               "voronoi.jitter_q");
    fails_with("[grains]\nshape = \"voronoi\"\n[column]\npacking = \"voronoi\"\n[time]\n"
               "dt_multiplicity = 0.5\n",
               "time.dt_multiplicity");
}

namespace {

/// The rows of README.md's configuration table: each key with its documented default ("" when
/// a row gives one default for several keys).
std::map<std::string, std::string> readme_keys() {
    std::ifstream in(std::string(PILELAB_SOURCE_DIR) + "/README.md");
    std::string line;
    bool in_table = false;
    std::map<std::string, std::string> out;
    auto split = [](const std::string& s, const std::string& sep) {
        std::vector<std::string> v;
        std::size_t a = 0;
        for (std::size_t b; (b = s.find(sep, a)) != std::string::npos; a = b + sep.size())
            v.push_back(s.substr(a, b - a));
        v.push_back(s.substr(a));
        return v;
    };
    auto trim = [](std::string s) {
        while (!s.empty() && (s.front() == ' ' || s.front() == '`')) s.erase(s.begin());
        while (!s.empty() && (s.back() == ' ' || s.back() == '`')) s.pop_back();
        return s;
    };
    while (std::getline(in, line)) {
        if (line.rfind("| key | default | meaning |", 0) == 0) {
            in_table = true;
            continue;
        }
        if (!in_table) continue;
        if (line.empty() || line[0] != '|') break;
        if (line.rfind("|---", 0) == 0) continue;
        const auto cells = split(line.substr(1), " | ");
        REQUIRE(cells.size() >= 3);
        std::vector<std::string> keys;
        std::string section;
        std::size_t a = 0;
        while ((a = cells[0].find('`', a)) != std::string::npos) {
            const std::size_t b = cells[0].find('`', a + 1);
            std::string tok = cells[0].substr(a + 1, b - a - 1);
            a = b + 1;
            if (tok.rfind("[[species]] ", 0) == 0) {
                for (const auto& k : split(tok.substr(12), ", ")) keys.push_back("species." + k);
                continue;
            }
            if (tok.find('.') != std::string::npos)
                section = tok.substr(0, tok.find('.') + 1);
            else if (!section.empty())
                tok = section + tok;
            keys.push_back(tok);
        }
        const auto defaults = split(cells[1], ", ");
        for (std::size_t k = 0; k < keys.size(); ++k)
            out[keys[k]] = defaults.size() == keys.size() ? trim(defaults[k]) : "";
    }
    return out;
}

bool numeric(const std::string& s, double& v) {
    std::istringstream in(s);
    return static_cast<bool>(in >> v) && in.eof();
}

} // namespace

TEST_CASE("README's key table and the settings table agree", "[apps][config][readme]") {
    const auto readme = readme_keys();
    REQUIRE(readme.size() > 40);
    std::set<std::string> table;
    auto same_default = [&](const std::string& key, const std::string& documented,
                            const std::string& actual) {
        INFO(key << ": README says " << documented << ", the settings table " << actual);
        double a = 0, b = 0;
        if (numeric(documented, a) && numeric(actual, b))
            CHECK(a == Approx(b).epsilon(1e-12));
        else if (!documented.empty() && documented.front() == '"')
            CHECK(documented == actual);
    };
    for (const auto& k : sim::setting_keys()) {
        if (k.kind == sim::KeyKind::species) {
            static const sim::SpeciesSettings d;
            for (const auto& sk : sim::species_keys()) {
                const std::string name = std::string("species.") + sk.name;
                table.insert(name);
                INFO(name);
                REQUIRE(readme.count(name));
                if (sk.kind == sim::KeyKind::number) {
                    std::ostringstream v;
                    v << sk.num(const_cast<sim::SpeciesSettings&>(d));
                    same_default(name, readme.at(name), v.str());
                }
            }
            continue;
        }
        table.insert(k.name);
        INFO(k.name << " is in the settings table but not in README.md");
        REQUIRE(readme.count(k.name));
        same_default(k.name, readme.at(k.name), sim::default_text(k));
    }
    for (const auto& [key, def] : readme) {
        INFO(key << " is in README.md but not in the settings table");
        CHECK(table.count(key));
    }
}

TEST_CASE("demo print-config lists every key, and the listing is valid TOML", "[apps][config]") {
    const std::string ref = apps::key_reference();
    for (const auto& k : sim::setting_keys())
        if (k.kind != sim::KeyKind::species) CHECK(ref.find(k.name) != std::string::npos);
    const apps::Config c = load_config_text(std::string(apps::demo_config) + ref, "demo");
    CHECK(c.settings.column.radius_m == 0.015);
}

// SPDX-License-Identifier: MIT
// The settings table: validate() refuses NaN, inf and out-of-range values of every key it lists,
// canonical() (the calibration cache key and sweep case ids) changes with every key that changes
// a run, and keeps the exact format of older caches (so the shipped study's case ids hold).
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include <catch2/catch.hpp>

#include "sim/settings.h"
#include "sim/settings_table.h"

using namespace pilelab::sim;

namespace {

/// Settings where every key of the table applies (Voronoi keys need a Voronoi column).
Settings applying(bool voronoi) {
    Settings s;
    if (voronoi) {
        s.grains.shape = GrainShape::voronoi;
        s.column.packing = PackingSource::voronoi;
        s.base.kind = BaseKind::flat;
    }
    return s;
}

/// A value inside the key's bounds that differs from `v`.
double other_inside(const Bounds& b, double v) {
    const double mid = b.lo + 0.37 * (b.hi - b.lo);
    return mid != v ? mid : b.lo + 0.61 * (b.hi - b.lo);
}

} // namespace

TEST_CASE("every numeric key refuses NaN, inf and values outside its bounds", "[sim][settings]") {
    int checked = 0;
    for (bool voronoi : {false, true})
        for (const SettingKey& k : setting_keys()) {
            if (k.kind != KeyKind::number) continue;
            Settings s = applying(voronoi);
            if (k.applies && !k.applies(s)) continue;
            INFO(k.name << (voronoi ? " (voronoi)" : ""));
            REQUIRE_NOTHROW(s.validate());
            double& v = k.num(s);
            const double keep = v;
            v = std::numeric_limits<double>::infinity();
            CHECK_THROWS_WITH(s.validate(), Catch::Contains(k.name));
            v = -std::numeric_limits<double>::infinity();
            CHECK_THROWS_WITH(s.validate(), Catch::Contains(k.name));
            if (!k.unset) {
                v = std::numeric_limits<double>::quiet_NaN();
                CHECK_THROWS_WITH(s.validate(), Catch::Contains(k.name));
            }
            v = k.bounds.hi * 10 + 1; // above the bound
            CHECK_THROWS_WITH(s.validate(), Catch::Contains(k.name));
            v = keep;
            ++checked;
        }
    CHECK(checked > 35);
    Settings s;
    s.grains.species[0].density_kg_m3 = 1e308;
    CHECK_THROWS_WITH(s.validate(), Catch::Contains("species[1].density_kg_m3"));
    s = Settings{};
    s.grains.species.resize(17);
    CHECK_THROWS_WITH(s.validate(), Catch::Contains("at most 16 species"));
}

TEST_CASE("canonical changes with every key of a run", "[sim][settings]") {
    // a key missing from the cache key would silently reuse stale cached columns
    for (bool voronoi : {false, true}) {
        const Settings base = applying(voronoi);
        const std::string c0 = canonical(base);
        for (const SettingKey& k : setting_keys()) {
            if (k.cache == CacheKey::never) continue;
            if (k.cache == CacheKey::voronoi && !voronoi) continue;
            Settings s = base;
            INFO(k.name << (voronoi ? " (voronoi)" : ""));
            switch (k.kind) {
            case KeyKind::number: {
                double& v = k.num(s);
                v = other_inside(k.bounds, std::isnan(v) ? -1.0 : v);
                break;
            }
            case KeyKind::integer:
                k.integer(s) += 1;
                break;
            case KeyKind::u64:
                k.u64(s) += 1;
                break;
            case KeyKind::boolean:
                k.boolean(s) = !k.boolean(s);
                break;
            case KeyKind::string:
                k.string(s) += "x";
                break;
            case KeyKind::choice:
                k.set_choice(s, (k.get_choice(s) + 1) % static_cast<int>(k.options.size()));
                break;
            case KeyKind::int_list:
                k.int_list(s).push_back(7);
                break;
            case KeyKind::species:
                s.grains.species[0].mu += 0.1;
                break;
            case KeyKind::pairs:
                s.grains.friction_pairs.push_back({0, 0, 0.3});
                break;
            case KeyKind::alias:
                continue;
            }
            CHECK(canonical(s) != c0);
        }
    }
}

namespace {
/// `text` with the line `from` replaced by `to` (the test fails if `from` is not there).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const auto at = text.find(from + "\n");
    REQUIRE(at != std::string::npos);
    return text.replace(at, from.size() + 1, to + "\n");
}
} // namespace

TEST_CASE("canonical keeps the format of older caches", "[sim][settings]") {
    // the exact text the hand-written canonical() gave before the settings table: cached DEM
    // columns and the case ids of data/reduced_study stay valid
    const std::string a = R"(seed = 1
grains.shape = sphere
grains.diameter_m = 0.002
grains.polydispersity = 0.10000000000000001
grains.sphero_radius_over_d = 0.050000000000000003
species[1] = grain, 1, 2650, 0.40000000000000002, 0.40000000000000002
friction.rule = harmonic
contact.kn_N_m = nan
contact.kt_over_kn = nan
contact.restitution = 0.10000000000000001
contact.damping = restitution
contact.gamma_n_per_s = nan
contact.gamma_t_per_s = nan
contact.wall_gamma_n_per_s = nan
contact.wall_gamma_t_per_s = nan
contact.lever_arm_full_radius = 0
contact.rolling = none
contact.mu_roll = 0
column.radius_m = 0.025000000000000001
column.height_m = 0.050000000000000003
column.packing = pour
column.file = 
column.file_units = 
column.file_fixed_type = 2
column.solid_fraction = 0.80000000000000004
column.settle_speed_m_s = 0.001
base.kind = rough
base.coverage = 0.5
base.half_width_m = nan
tube.lift_speed_m_s = 0
tube.mu = 0.40000000000000002
time.dt_s = nan
time.t_end_s = 1
time.stop_when_halted = 1
time.halt_ke_fraction = 0.001
time.halt_extra_s = 0.050000000000000003
output.observe_interval_s = 0.001
output.snapshot_interval_s = 0.01
neighbor.skin_over_d = 0.20000000000000001
neighbor.sort_every = 20
)";
    CHECK(canonical(Settings{}) == a);
    Settings b;
    b.grains.species.resize(2);
    b.grains.species[1].name = "sand";
    b.grains.species[1].mu = 0.6;
    b.grains.friction_pairs.push_back({0, 1, 0.45});
    b.column.pour_mu = 0.5;
    b.contact.kn_N_m = 1234.5;
    b.contact.lever_arm_full_radius = true;
    b.contact.rolling = RollingModel::epsd;
    b.contact.mu_roll = 0.1;
    b.column.file_fixed_types = {2, 3};
    b.time.stop_when_halted = false;
    b.seed = 7;
    std::string eb = replaced(a, "seed = 1", "seed = 7");
    eb = replaced(eb, "friction.rule = harmonic",
                  "species[2] = sand, 1, 2650, 0.59999999999999998, 0.40000000000000002\n"
                  "friction.rule = harmonic\nfriction.mu_12 = 0.45000000000000001");
    eb = replaced(eb, "contact.kn_N_m = nan", "contact.kn_N_m = 1234.5");
    eb = replaced(eb, "contact.lever_arm_full_radius = 0", "contact.lever_arm_full_radius = 1");
    eb = replaced(eb, "contact.rolling = none", "contact.rolling = epsd");
    eb = replaced(eb, "contact.mu_roll = 0", "contact.mu_roll = 0.10000000000000001");
    eb = replaced(eb, "column.file_fixed_type = 2",
                  "column.file_fixed_type = 2\ncolumn.file_fixed_type = 3");
    eb = replaced(eb, "column.settle_speed_m_s = 0.001",
                  "column.settle_speed_m_s = 0.001\ncolumn.pour_mu = 0.5");
    eb = replaced(eb, "time.stop_when_halted = 1", "time.stop_when_halted = 0");
    CHECK(canonical(b) == eb);
    Settings c;
    c.grains.shape = GrainShape::voronoi;
    c.column.packing = PackingSource::voronoi;
    c.base.kind = BaseKind::flat;
    c.voronoi.carve = VoronoiCarve::inside;
    c.time.dt_multiplicity = 2;
    c.voronoi.removal = VoronoiRemoval::bernoulli;
    c.voronoi.mass_model = VoronoiMass::cell;
    std::string ec = replaced(a, "grains.shape = sphere", "grains.shape = voronoi");
    ec = replaced(ec, "column.packing = pour", "column.packing = voronoi");
    ec = replaced(ec, "base.kind = rough", "base.kind = flat");
    ec += "time.dt_multiplicity = 2\nneighbor.feature_skin_over_d = 0.050000000000000003\n"
          "neighbor.refresh_fraction = 0.5\nvoronoi.jitter_q = 0\nvoronoi.removal = bernoulli\n"
          "voronoi.carve = inside\nvoronoi.mass_model = cell\n";
    CHECK(canonical(c) == ec);
}

TEST_CASE("the settings table names each key once", "[sim][settings]") {
    std::set<std::string> names;
    for (const SettingKey& k : setting_keys()) {
        INFO(k.name);
        CHECK(names.insert(k.name).second);
        CHECK(std::string(k.doc).size() > 5);
        CHECK(find_setting(k.name) == &k);
        if (k.kind == KeyKind::choice) {
            CHECK(k.options.size() >= 2);
            CHECK(k.get_choice);
            CHECK(k.set_choice);
        }
        if (k.kind == KeyKind::number) CHECK(k.num);
    }
    CHECK(find_setting("column.radius") == nullptr);
}

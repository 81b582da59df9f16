// SPDX-License-Identifier: MIT
#include "sim/settings.h"

#include <cmath>
#include <sstream>
#include <type_traits>

#include "sim/settings_table.h"

namespace pilelab::sim {
namespace {

std::string num(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

void require(bool ok, const std::string& key, const std::string& what) {
    if (!ok) throw SettingsError(key, what);
}

void friction(double v, const std::string& key) {
    require(std::isfinite(v) && v >= 0 && v <= 10, key,
            "friction coefficient must be in [0, 10], got " + num(v));
}

} // namespace

namespace {

/// Finiteness everywhere, bounds where the key applies: the part of validate() the table says.
template <class Owner>
void check_keys(std::span<const Key<Owner>> keys, const Owner& o, const Settings& s,
                const std::string& prefix) {
    Owner& m = const_cast<Owner&>(o); // the accessors do not write
    for (const auto& k : keys) {
        const std::string key = prefix + k.name;
        bool applies = true;
        if constexpr (std::is_same_v<Owner, Settings>) applies = !k.applies || k.applies(s);
        if (k.kind == KeyKind::number) {
            const double v = k.num(m);
            if (std::isnan(v) && k.unset) continue;
            if (!std::isfinite(v)) {
                std::string what = "must be a finite number (";
                what += k.unit;
                what += "), got ";
                what += num(v);
                throw SettingsError(key, what);
            }
            if (!applies || k.bounds.contains(v)) continue;
            std::string what = "must be in ";
            what += to_string(k.bounds);
            if (std::string(k.unit) != "-") {
                what += ' ';
                what += k.unit;
            }
            what += ", got ";
            what += num(v);
            throw SettingsError(key, what);
        } else if (k.kind == KeyKind::integer && applies) {
            const double v = k.integer(m);
            require(k.bounds.contains(v), key,
                    "must be an integer in " + to_string(k.bounds) + ", got " + num(v));
        }
    }
}

} // namespace

void Settings::validate() const {
    check_keys(setting_keys(), *this, *this, "");
    require(!grains.species.empty(), "species", "at least one [[species]] is required");
    require(grains.species.size() <= max_species, "species",
            "at most " + std::to_string(max_species) + " species are supported, got " +
                std::to_string(grains.species.size()));
    double total = 0;
    for (std::size_t i = 0; i < grains.species.size(); ++i) {
        check_keys(species_keys(), grains.species[i], *this,
                   "species[" + std::to_string(i + 1) + "].");
        total += grains.species[i].number_fraction;
    }
    require(total > 0, "species.number_fraction", "the number fractions must not all be zero");
    for (const auto& p : grains.friction_pairs) {
        const int n = static_cast<int>(grains.species.size());
        require(p.a >= 0 && p.a < n && p.b >= 0 && p.b < n,
                "friction.mu_" + std::to_string(p.a + 1) + std::to_string(p.b + 1),
                "names a species that does not exist (there are " + std::to_string(n) + ")");
        friction(p.mu, "friction.mu_" + std::to_string(p.a + 1) + std::to_string(p.b + 1));
    }

    // contact: what a key's own bounds cannot say
    if (contact.damping == DampingModel::gamma) {
        const char* keys[] = {"contact.gamma_n_per_s", "contact.gamma_t_per_s",
                              "contact.wall_gamma_n_per_s", "contact.wall_gamma_t_per_s"};
        const double vals[] = {contact.gamma_n_per_s, contact.gamma_t_per_s,
                               contact.wall_gamma_n_per_s, contact.wall_gamma_t_per_s};
        for (int i = 0; i < 4; ++i)
            require(!std::isnan(vals[i]), keys[i], "is required when contact.damping = \"gamma\"");
    }
    if (contact.rolling == RollingModel::epsd) {
        require(grains.shape == GrainShape::sphere, "contact.rolling",
                "rolling resistance is a model for spheres; polyhedra resist rolling by shape");
        require(contact.mu_roll > 0, "contact.mu_roll",
                "must be > 0 when contact.rolling = \"epsd\"");
    }

    // column
    if (column.packing != PackingSource::file) {
        require(column.radius_m > 1.5 * grains.diameter_m, "column.radius_m",
                "must exceed 1.5 grain diameters (" + num(1.5 * grains.diameter_m) + " m), got " +
                    num(column.radius_m));
        require(column.height_m >= grains.diameter_m, "column.height_m",
                "must be at least one grain diameter (" + num(grains.diameter_m) + " m), got " +
                    num(column.height_m));
    } else {
        require(!column.file.empty(), "column.file", "is required when column.packing = \"file\"");
        require(
            column.file_units.empty() || column.file_units == "si" || column.file_units == "cgs",
            "column.file_units", "must be \"si\" or \"cgs\", got \"" + column.file_units + "\"");
    }
    if (column.packing == PackingSource::voronoi || grains.shape == GrainShape::voronoi) {
        require(grains.shape == GrainShape::voronoi && column.packing == PackingSource::voronoi,
                "column.packing",
                "Voronoi grains need column.packing = \"voronoi\" and "
                "grains.shape = \"voronoi\" together");
        require(!(voronoi.carve == VoronoiCarve::centroid && tube.lift_speed_m_s > 0),
                "voronoi.carve",
                "\"centroid\" lets grains poke through the tube wall (up to ~1 cell), which a "
                "lifted tube (tube.lift_speed_m_s > 0) cannot hold: use \"inside\" or \"auto\"");
        require(neighbor.feature_skin_over_d <= neighbor.skin_over_d,
                "neighbor.feature_skin_over_d",
                "must be in (0.005, neighbor.skin_over_d = " + num(neighbor.skin_over_d) +
                    "], got " + num(neighbor.feature_skin_over_d));
    }

    // base
    if (!std::isnan(base.half_width_m))
        require(base.half_width_m > column.radius_m, "base.half_width_m",
                "must be larger than the column radius " + num(column.radius_m) + " m");

    // snapshots are taken at observation steps: a shorter interval would silently mean this one
    require(output.snapshot_interval_s == 0 ||
                output.snapshot_interval_s >= output.observe_interval_s,
            "output.snapshot_interval_s",
            "must be 0 (the first and last only) or at least output.observe_interval_s = " +
                num(output.observe_interval_s) + " s (snapshots are taken at observations), got " +
                num(output.snapshot_interval_s));
}

std::string canonical(const Settings& s) {
    std::ostringstream o;
    o.precision(17);
    Settings& m = const_cast<Settings&>(s); // the accessors do not write
    auto put = [&](const SettingKey& k) {
        const char* name = k.cache_name ? k.cache_name : k.name;
        switch (k.kind) {
        case KeyKind::number:
            o << name << " = " << k.num(m) << "\n";
            break;
        case KeyKind::integer:
            o << name << " = " << k.integer(m) << "\n";
            break;
        case KeyKind::u64:
            o << name << " = " << k.u64(m) << "\n";
            break;
        case KeyKind::boolean:
            o << name << " = " << k.boolean(m) << "\n";
            break;
        case KeyKind::string:
            o << name << " = " << k.string(m) << "\n";
            break;
        case KeyKind::choice:
            if (k.cache_name) // contact.lever_arm: the bool it sets, as older caches have it
                o << name << " = " << k.get_choice(s) << "\n";
            else
                o << name << " = " << k.options[static_cast<std::size_t>(k.get_choice(s))] << "\n";
            break;
        case KeyKind::int_list:
            for (int t : k.int_list(m)) o << name << " = " << t << "\n";
            break;
        case KeyKind::species:
            for (std::size_t i = 0; i < s.grains.species.size(); ++i) {
                const auto& p = s.grains.species[i];
                o << "species[" << i + 1 << "] = " << p.name << ", " << p.number_fraction << ", "
                  << p.density_kg_m3 << ", " << p.mu << ", " << p.mu_base << "\n";
            }
            break;
        case KeyKind::pairs:
            for (const auto& p : s.grains.friction_pairs)
                o << "friction.mu_" << p.a + 1 << p.b + 1 << " = " << p.mu << "\n";
            break;
        case KeyKind::alias:
            break;
        }
    };
    // the format of older caches: every key in table order, then the Voronoi-only keys
    for (const auto& k : setting_keys()) {
        if (k.cache == CacheKey::always) put(k);
        if (k.cache == CacheKey::if_set && !std::isnan(k.num(m))) put(k);
        if (k.cache == CacheKey::unless_first && k.get_choice(s) != 0) put(k);
    }
    if (s.grains.shape == GrainShape::voronoi)
        for (const auto& k : setting_keys())
            if (k.cache == CacheKey::voronoi) put(k);
    return o.str();
}

const char* to_string(GrainShape s) {
    return s == GrainShape::sphere ? "sphere" : "voronoi";
}
const char* to_string(BaseKind b) {
    return b == BaseKind::flat ? "flat" : "rough";
}
const char* to_string(PackingSource p) {
    switch (p) {
    case PackingSource::pour:
        return "pour";
    case PackingSource::file:
        return "file";
    case PackingSource::voronoi:
        return "voronoi";
    }
    return "?";
}
const char* to_string(DampingModel d) {
    return d == DampingModel::restitution ? "restitution" : "gamma";
}
const char* to_string(RollingModel r) {
    return r == RollingModel::none ? "none" : "epsd";
}
const char* to_string(VoronoiRemoval r) {
    return r == VoronoiRemoval::target_volume ? "target_volume" : "bernoulli";
}
const char* to_string(VoronoiCarve c) {
    switch (c) {
    case VoronoiCarve::automatic:
        return "auto";
    case VoronoiCarve::centroid:
        return "centroid";
    case VoronoiCarve::inside:
        return "inside";
    }
    return "?";
}
const char* to_string(VoronoiMass m) {
    return m == VoronoiMass::exact ? "exact" : "cell";
}
const char* to_string(FrictionRule f) {
    switch (f) {
    case FrictionRule::harmonic:
        return "harmonic";
    case FrictionRule::arithmetic:
        return "arithmetic";
    case FrictionRule::min:
        return "min";
    case FrictionRule::max:
        return "max";
    }
    return "?";
}

} // namespace pilelab::sim

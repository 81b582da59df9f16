// SPDX-License-Identifier: MIT
#include "sim/settings.h"

#include <cmath>
#include <sstream>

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

void positive(double v, const std::string& key, const std::string& unit) {
    require(std::isfinite(v) && v > 0, key,
            "must be a positive number (" + unit + "), got " + num(v));
}

void non_negative(double v, const std::string& key, const std::string& unit) {
    require(std::isfinite(v) && v >= 0, key, "must be >= 0 (" + unit + "), got " + num(v));
}

void friction(double v, const std::string& key) {
    require(std::isfinite(v) && v >= 0 && v <= 10, key,
            "friction coefficient must be in [0, 10], got " + num(v));
}

} // namespace

void Settings::validate() const {
    // grains
    positive(grains.diameter_m, "grains.diameter_m", "m");
    require(std::isfinite(grains.polydispersity) && grains.polydispersity >= 0 &&
                grains.polydispersity < 1,
            "grains.polydispersity", "must be in [0, 1), got " + num(grains.polydispersity));
    if (grains.shape == GrainShape::voronoi)
        require(grains.sphero_radius_over_d > 0 && grains.sphero_radius_over_d <= 0.12,
                "grains.sphero_radius_over_d",
                "must be in (0, 0.12] (Voronoi cells are too thin to erode further), got " +
                    num(grains.sphero_radius_over_d));
    require(!grains.species.empty(), "species", "at least one [[species]] is required");
    require(grains.species.size() <= 16, "species", "at most 16 species are supported");
    double total = 0;
    for (std::size_t i = 0; i < grains.species.size(); ++i) {
        const auto& s = grains.species[i];
        const std::string k = "species[" + std::to_string(i + 1) + "].";
        non_negative(s.number_fraction, k + "number_fraction", "-");
        total += s.number_fraction;
        positive(s.density_kg_m3, k + "density_kg_m3", "kg/m^3");
        friction(s.mu, k + "mu");
        friction(s.mu_base, k + "mu_base");
    }
    require(total > 0, "species.number_fraction", "the number fractions must not all be zero");
    for (const auto& p : grains.friction_pairs) {
        const int n = static_cast<int>(grains.species.size());
        require(p.a >= 0 && p.a < n && p.b >= 0 && p.b < n,
                "friction.mu_" + std::to_string(p.a + 1) + std::to_string(p.b + 1),
                "names a species that does not exist (there are " + std::to_string(n) + ")");
        friction(p.mu, "friction.mu_" + std::to_string(p.a + 1) + std::to_string(p.b + 1));
    }

    // contact
    if (!std::isnan(contact.kn_N_m)) positive(contact.kn_N_m, "contact.kn_N_m", "N/m");
    if (!std::isnan(contact.kt_over_kn))
        require(std::isfinite(contact.kt_over_kn) && contact.kt_over_kn > 0 &&
                    contact.kt_over_kn <= 2,
                "contact.kt_over_kn", "must be in (0, 2], got " + num(contact.kt_over_kn));
    require(std::isfinite(contact.restitution) && contact.restitution > 0 &&
                contact.restitution <= 1,
            "contact.restitution", "must be in (0, 1], got " + num(contact.restitution));
    if (contact.damping == DampingModel::gamma) {
        const char* keys[] = {"contact.gamma_n_per_s", "contact.gamma_t_per_s",
                              "contact.wall_gamma_n_per_s", "contact.wall_gamma_t_per_s"};
        const double vals[] = {contact.gamma_n_per_s, contact.gamma_t_per_s,
                               contact.wall_gamma_n_per_s, contact.wall_gamma_t_per_s};
        for (int i = 0; i < 4; ++i) {
            require(!std::isnan(vals[i]), keys[i], "is required when contact.damping = \"gamma\"");
            non_negative(vals[i], keys[i], "1/s");
        }
    }
    if (contact.rolling == RollingModel::epsd) {
        require(grains.shape == GrainShape::sphere, "contact.rolling",
                "rolling resistance is a model for spheres; polyhedra resist rolling by shape");
        friction(contact.mu_roll, "contact.mu_roll");
        require(contact.mu_roll > 0, "contact.mu_roll",
                "must be > 0 when contact.rolling = \"epsd\"");
    }

    // column
    positive(column.radius_m, "column.radius_m", "m");
    if (column.packing != PackingSource::file) {
        positive(column.height_m, "column.height_m", "m");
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
        require(column.solid_fraction > 0.3 && column.solid_fraction <= 1.0,
                "column.solid_fraction",
                "must be in (0.3, 1] for a Voronoi column, got " + num(column.solid_fraction));
        // [poly]
        require(std::isfinite(voronoi.jitter_q) && voronoi.jitter_q >= 0 && voronoi.jitter_q <= 1,
                "voronoi.jitter_q", "must be in [0, 1], got " + num(voronoi.jitter_q));
        require(!(voronoi.carve == VoronoiCarve::centroid && tube.lift_speed_m_s > 0),
                "voronoi.carve",
                "\"centroid\" lets grains poke through the tube wall (up to ~1 cell), which a "
                "lifted tube (tube.lift_speed_m_s > 0) cannot hold: use \"inside\" or \"auto\"");
        require(std::isfinite(neighbor.feature_skin_over_d) &&
                    neighbor.feature_skin_over_d > 0.005 &&
                    neighbor.feature_skin_over_d <= neighbor.skin_over_d,
                "neighbor.feature_skin_over_d",
                "must be in (0.005, neighbor.skin_over_d = " + num(neighbor.skin_over_d) +
                    "], got " + num(neighbor.feature_skin_over_d));
        require(std::isfinite(neighbor.refresh_fraction) && neighbor.refresh_fraction >= 0 &&
                    neighbor.refresh_fraction < 1,
                "neighbor.refresh_fraction",
                "must be in [0, 1), got " + num(neighbor.refresh_fraction));
    }
    if (!std::isnan(time.dt_multiplicity))
        require(std::isfinite(time.dt_multiplicity) && time.dt_multiplicity >= 1 &&
                    time.dt_multiplicity <= 1000,
                "time.dt_multiplicity", "must be in [1, 1000], got " + num(time.dt_multiplicity));
    positive(column.settle_speed_m_s, "column.settle_speed_m_s", "m/s");
    if (!std::isnan(column.pour_mu)) non_negative(column.pour_mu, "column.pour_mu", "-");

    // base
    require(std::isfinite(base.coverage) && base.coverage > 0.05 && base.coverage <= 0.6,
            "base.coverage",
            "must be in (0.05, 0.6] (random sequential addition jams near 0.55), got " +
                num(base.coverage));
    if (!std::isnan(base.half_width_m)) {
        positive(base.half_width_m, "base.half_width_m", "m");
        require(base.half_width_m > column.radius_m, "base.half_width_m",
                "must be larger than the column radius " + num(column.radius_m) + " m");
    }

    // tube
    non_negative(tube.lift_speed_m_s, "tube.lift_speed_m_s", "m/s");
    friction(tube.mu, "tube.mu");

    // time
    if (!std::isnan(time.dt_s)) positive(time.dt_s, "time.dt_s", "s");
    positive(time.t_end_s, "time.t_end_s", "s");
    require(time.halt_ke_fraction > 0 && time.halt_ke_fraction < 1, "time.halt_ke_fraction",
            "must be in (0, 1), got " + num(time.halt_ke_fraction));
    non_negative(time.halt_extra_s, "time.halt_extra_s", "s");

    // output
    positive(output.observe_interval_s, "output.observe_interval_s", "s");
    non_negative(output.snapshot_interval_s, "output.snapshot_interval_s", "s");
    positive(output.checkpoint_interval_wall_s, "output.checkpoint_interval_wall_s", "s");

    // neighbour list
    require(neighbor.skin_over_d > 0.01 && neighbor.skin_over_d <= 2, "neighbor.skin_over_d",
            "must be in (0.01, 2], got " + num(neighbor.skin_over_d));
    require(neighbor.sort_every >= 0, "neighbor.sort_every", "must be >= 0 (0 = never)");
}

std::string canonical(const Settings& s) {
    std::ostringstream o;
    o.precision(17);
    auto kv = [&](const char* k, auto v) { o << k << " = " << v << "\n"; };
    kv("seed", s.seed);
    kv("grains.shape", to_string(s.grains.shape));
    kv("grains.diameter_m", s.grains.diameter_m);
    kv("grains.polydispersity", s.grains.polydispersity);
    kv("grains.sphero_radius_over_d", s.grains.sphero_radius_over_d);
    for (std::size_t i = 0; i < s.grains.species.size(); ++i) {
        const auto& p = s.grains.species[i];
        o << "species[" << i + 1 << "] = " << p.name << ", " << p.number_fraction << ", "
          << p.density_kg_m3 << ", " << p.mu << ", " << p.mu_base << "\n";
    }
    kv("friction.rule", to_string(s.grains.friction_rule));
    for (const auto& p : s.grains.friction_pairs)
        o << "friction.mu_" << p.a + 1 << p.b + 1 << " = " << p.mu << "\n";
    kv("contact.kn_N_m", s.contact.kn_N_m);
    kv("contact.kt_over_kn", s.contact.kt_over_kn);
    kv("contact.restitution", s.contact.restitution);
    kv("contact.damping", to_string(s.contact.damping));
    kv("contact.gamma_n_per_s", s.contact.gamma_n_per_s);
    kv("contact.gamma_t_per_s", s.contact.gamma_t_per_s);
    kv("contact.wall_gamma_n_per_s", s.contact.wall_gamma_n_per_s);
    kv("contact.wall_gamma_t_per_s", s.contact.wall_gamma_t_per_s);
    kv("contact.lever_arm_full_radius", s.contact.lever_arm_full_radius);
    kv("contact.rolling", to_string(s.contact.rolling));
    kv("contact.mu_roll", s.contact.mu_roll);
    kv("column.radius_m", s.column.radius_m);
    kv("column.height_m", s.column.height_m);
    kv("column.packing", to_string(s.column.packing));
    kv("column.file", s.column.file);
    kv("column.file_units", s.column.file_units);
    for (int t : s.column.file_fixed_types) kv("column.file_fixed_type", t);
    kv("column.solid_fraction", s.column.solid_fraction);
    kv("column.settle_speed_m_s", s.column.settle_speed_m_s);
    if (!std::isnan(s.column.pour_mu)) kv("column.pour_mu", s.column.pour_mu);
    kv("base.kind", to_string(s.base.kind));
    kv("base.coverage", s.base.coverage);
    kv("base.half_width_m", s.base.half_width_m);
    kv("tube.lift_speed_m_s", s.tube.lift_speed_m_s);
    kv("tube.mu", s.tube.mu);
    kv("time.dt_s", s.time.dt_s);
    kv("time.t_end_s", s.time.t_end_s);
    kv("time.stop_when_halted", s.time.stop_when_halted);
    kv("time.halt_ke_fraction", s.time.halt_ke_fraction);
    kv("time.halt_extra_s", s.time.halt_extra_s);
    kv("output.observe_interval_s", s.output.observe_interval_s);
    kv("output.snapshot_interval_s", s.output.snapshot_interval_s);
    kv("neighbor.skin_over_d", s.neighbor.skin_over_d);
    kv("neighbor.sort_every", s.neighbor.sort_every);
    if (s.grains.shape == GrainShape::voronoi) { // [poly] (no effect on spheres: keys unchanged)
        kv("time.dt_multiplicity", s.time.dt_multiplicity);
        kv("neighbor.feature_skin_over_d", s.neighbor.feature_skin_over_d);
        kv("neighbor.refresh_fraction", s.neighbor.refresh_fraction);
        kv("voronoi.jitter_q", s.voronoi.jitter_q);
        kv("voronoi.removal", to_string(s.voronoi.removal));
        kv("voronoi.carve", to_string(s.voronoi.carve));
        kv("voronoi.mass_model", to_string(s.voronoi.mass_model));
    }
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

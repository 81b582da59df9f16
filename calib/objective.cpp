// SPDX-License-Identifier: MIT
// Parameters, lab data points and the weighted least-squares objective (calib/objective.h).
#include "calib/objective.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sim/contact_law.h"

namespace pilelab::calib {
namespace {

struct ParamName {
    Param p;
    const char* name;
};
constexpr ParamName param_table[] = {
    {Param::mu_11, "mu_11"},
    {Param::mu_22, "mu_22"},
    {Param::mu_12, "mu_12"},
    {Param::mu_w, "mu_w"},
    {Param::mu_w_1, "mu_w_1"},
    {Param::mu_w_2, "mu_w_2"},
    {Param::restitution, "restitution"},
    {Param::mu_roll, "mu_roll"},
    {Param::beta, "beta"},
};

std::string num(double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}

} // namespace

const char* to_string(Param p) {
    for (const auto& e : param_table)
        if (e.p == p) return e.name;
    return "?";
}

std::optional<Param> param_from_string(const std::string& name) {
    for (const auto& e : param_table)
        if (name == e.name) return e.p;
    return std::nullopt;
}

std::string param_names() {
    std::string s;
    for (const auto& e : param_table) s += (s.empty() ? "" : ", ") + std::string(e.name);
    return s;
}

bool affects_dem(Param p) {
    return p != Param::beta;
}

bool affects_surrogate(Param p) {
    return p != Param::restitution && p != Param::mu_roll;
}

double ParamValues::get(Param p) const {
    switch (p) {
    case Param::mu_11:
        return mu_11;
    case Param::mu_22:
        return mu_22;
    case Param::mu_12:
        return mu_12_effective();
    case Param::mu_w:
        return 0.5 * (mu_w_1 + mu_w_2);
    case Param::mu_w_1:
        return mu_w_1;
    case Param::mu_w_2:
        return mu_w_2;
    case Param::restitution:
        return restitution;
    case Param::mu_roll:
        return mu_roll;
    case Param::beta:
        return beta;
    }
    return std::numeric_limits<double>::quiet_NaN();
}

void ParamValues::set(Param p, double v) {
    switch (p) {
    case Param::mu_11:
        mu_11 = v;
        break;
    case Param::mu_22:
        mu_22 = v;
        break;
    case Param::mu_12:
        mu_12 = v;
        break;
    case Param::mu_w:
        mu_w_1 = mu_w_2 = v;
        break;
    case Param::mu_w_1:
        mu_w_1 = v;
        break;
    case Param::mu_w_2:
        mu_w_2 = v;
        break;
    case Param::restitution:
        restitution = v;
        break;
    case Param::mu_roll:
        mu_roll = v;
        break;
    case Param::beta:
        beta = v;
        break;
    }
}

double ParamValues::mu_12_effective() const {
    return std::isfinite(mu_12) ? mu_12 : sim::mix_friction(mu_11, mu_22, rule);
}

ParamValues values_from_settings(const sim::Settings& base) {
    if (base.grains.species.size() != 2)
        throw CalibrationError(
            "species: the base configuration needs exactly two [[species]] (1 = glass, 2 = "
            "sand), it has " +
            std::to_string(base.grains.species.size()));
    ParamValues v;
    const auto& s1 = base.grains.species[0];
    const auto& s2 = base.grains.species[1];
    v.mu_11 = s1.mu;
    v.mu_22 = s2.mu;
    v.mu_w_1 = s1.mu_base;
    v.mu_w_2 = s2.mu_base;
    v.rule = base.grains.friction_rule;
    for (const auto& p : base.grains.friction_pairs)
        if ((p.a == 0 && p.b == 1) || (p.a == 1 && p.b == 0)) v.mu_12 = p.mu;
    v.restitution = base.contact.restitution;
    v.mu_roll = base.contact.mu_roll;
    return v;
}

void apply_values(sim::Settings& s, const ParamValues& v) {
    auto& sp = s.grains.species;
    if (sp.size() != 2)
        throw CalibrationError("species: the base configuration needs exactly two [[species]]");
    sp[0].mu = v.mu_11;
    sp[1].mu = v.mu_22;
    sp[0].mu_base = v.mu_w_1;
    sp[1].mu_base = v.mu_w_2;
    auto& pairs = s.grains.friction_pairs;
    pairs.erase(std::remove_if(pairs.begin(), pairs.end(),
                               [](const sim::FrictionPair& p) {
                                   return (p.a == 0 && p.b == 1) || (p.a == 1 && p.b == 0);
                               }),
                pairs.end());
    if (std::isfinite(v.mu_12)) pairs.push_back({0, 1, v.mu_12});
    s.grains.friction_rule = v.rule;
    s.contact.restitution = v.restitution;
    s.contact.mu_roll = v.mu_roll;
}

void ParameterSpec::validate(const std::string& key) const {
    auto fail = [&](const std::string& what) { throw CalibrationError(key + ": " + what); };
    if (!std::isfinite(lower) || !std::isfinite(upper))
        fail("lower and upper must be finite numbers (global algorithms need finite bounds)");
    if (!(lower < upper))
        fail("lower (" + num(lower) + ") must be below upper (" + num(upper) + ")");
    const bool mu = which != Param::restitution && which != Param::beta;
    if (mu && lower < 0) fail("friction bounds must be >= 0 (got lower = " + num(lower) + ")");
    if (which == Param::restitution && (lower <= 0 || upper > 1))
        fail("restitution bounds must lie in (0, 1]");
    if (which == Param::beta && lower <= 0) fail("beta bounds must be > 0");
    if (std::isfinite(start) && (start < lower || start > upper))
        fail("start (" + num(start) + ") must lie within [lower, upper] = [" + num(lower) + ", " +
             num(upper) + "]");
    if (std::isfinite(prior_mean) != std::isfinite(prior_sd))
        fail("a prior needs both its mean and its sd");
    if (std::isfinite(prior_sd) && !(prior_sd > 0)) fail("prior sd must be > 0");
}

ParameterSpec tilt_prior(ParameterSpec p, const std::vector<data::TiltRow>& tilt,
                         const std::string& tilt_path, const std::string& material,
                         const std::string& base_material, double sd_floor) {
    std::vector<const data::TiltRow*> hits;
    for (const auto& r : tilt)
        if (r.material == material && r.base_material == base_material) hits.push_back(&r);
    if (hits.empty()) {
        std::string have;
        for (const auto& r : tilt)
            have += (have.empty() ? "" : ", ") + r.material + " on " + r.base_material;
        throw CalibrationError(tilt_path + ": no tilt row for " + material + " on base_material " +
                               base_material + " (the table has: " + have + ")");
    }
    if (hits.size() > 1)
        throw CalibrationError(tilt_path + ": several tilt rows for " + material + " on " +
                               base_material + " (ids " + hits[0]->id + ", " + hits[1]->id +
                               "); keep one");
    const data::TiltRow& r = *hits[0];
    p.prior_mean = r.mu_mean;
    p.prior_sd = std::max(std::isfinite(r.mu_sd) ? r.mu_sd : 0.0, sd_floor);
    p.prior_source = tilt_path + " row " + r.id + " (" + material + " on " + base_material +
                     ": mu = " + num(r.mu_mean) + " +- " + num(p.prior_sd) + ")";
    return p;
}

void DataOptions::validate() const {
    if (!(sigma_floor_m > 0) || !std::isfinite(sigma_floor_m))
        throw CalibrationError("experiment.sigma_floor_m: must be > 0 (got " + num(sigma_floor_m) +
                               ")");
    if (sigma_floor_m > 0.1)
        throw CalibrationError("experiment.sigma_floor_m: must be in metres (got " +
                               num(sigma_floor_m) + ", which looks like millimetres)");
    for (const auto& m : materials)
        if (!data::is_known_material(m))
            throw CalibrationError("experiment.materials: unknown material \"" + m +
                                   "\" (known: glass, sand, mixture)");
}

std::vector<DataPoint> make_data_points(const std::vector<data::RunoutRow>& rows,
                                        const DataOptions& o, const std::string& path) {
    o.validate();
    std::vector<DataPoint> out;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const auto& r = rows[i];
        if (!o.materials.empty() &&
            std::find(o.materials.begin(), o.materials.end(), r.material) == o.materials.end())
            continue;
        if (!o.base_material.empty() && r.base_material != o.base_material) continue;
        DataPoint p;
        p.id = r.id;
        p.material = r.material;
        p.fraction_1 = r.fraction_1;
        p.R_i_m = r.R_i_m;
        p.H_i_m = r.H_i_m;
        p.alpha = r.alpha();
        p.Rr = r.Rr();
        const std::string where = path + ": row " + std::to_string(i + 1) + " (id " + r.id + ")";
        if (!(p.Rr > 0))
            throw CalibrationError(where +
                                   ", column R_inf_m: the pile must spread beyond the "
                                   "tube (R_inf > R_i), got R_inf = " +
                                   num(r.R_inf_m) + " m, R_i = " + num(r.R_i_m) + " m");
        double sd = std::isfinite(r.R_inf_sd_m) ? r.R_inf_sd_m : 0.0;
        std::string src;
        switch (o.sigma) {
        case SigmaRule::sd:
            src = std::isfinite(r.R_inf_sd_m) ? "sd of the 8 radii" : "floor (no sd measured)";
            break;
        case SigmaRule::sd_of_mean:
            sd /= std::sqrt(8.0);
            src = std::isfinite(r.R_inf_sd_m) ? "sd of the 8 radii / sqrt(8)"
                                              : "floor (no sd measured)";
            break;
        case SigmaRule::floor:
            sd = 0;
            src = "floor";
            break;
        }
        if (sd < o.sigma_floor_m) {
            if (src.find("floor") == std::string::npos) src += ", raised to the floor";
            sd = o.sigma_floor_m;
        }
        p.sigma_Rr = sd / r.R_i_m;
        p.sigma_source = src;
        p.in_fit = o.fit_mixtures || r.material != "mixture";
        out.push_back(p);
    }
    if (fit_points(out) == 0)
        throw CalibrationError(path + ": no data point left to fit (materials " +
                               (o.materials.empty() ? std::string("all") : o.materials.front()) +
                               (o.base_material.empty() ? "" : ", base " + o.base_material) +
                               (o.fit_mixtures ? "" : "; mixtures are predicted, not fitted") +
                               ")");
    return out;
}

double data_chi2(const std::vector<DataPoint>& pts, const std::vector<double>& Rr_model) {
    double c = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        if (!pts[i].in_fit) continue;
        if (!std::isfinite(Rr_model[i])) return std::numeric_limits<double>::infinity();
        const double r = (Rr_model[i] - pts[i].Rr) / pts[i].sigma_Rr;
        c += r * r;
    }
    return c;
}

double prior_chi2(const std::vector<ParameterSpec>& free, const std::vector<double>& x) {
    double c = 0;
    for (std::size_t k = 0; k < free.size(); ++k)
        if (free[k].has_prior()) {
            const double r = (x[k] - free[k].prior_mean) / free[k].prior_sd;
            c += r * r;
        }
    return c;
}

std::size_t fit_points(const std::vector<DataPoint>& pts) {
    return static_cast<std::size_t>(
        std::count_if(pts.begin(), pts.end(), [](const DataPoint& p) { return p.in_fit; }));
}

ParamValues values_at(const ParamValues& fixed, const std::vector<ParameterSpec>& free,
                      const std::vector<double>& x) {
    ParamValues v = fixed;
    for (std::size_t k = 0; k < free.size(); ++k) v.set(free[k].which, x[k]);
    return v;
}

} // namespace pilelab::calib

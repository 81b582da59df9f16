// SPDX-License-Identifier: MIT
// The alpha_eff master curve as the calibration's fast model (calib/surrogate.h).
#include "calib/surrogate.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "calib/dem_model.h"
#include "calib/mixture.h"
#include "sim/contact_law.h"
#include "sim/random.h"

namespace pilelab::calib {
namespace {

std::string num(double v, const char* f = "%.6g") {
    if (!std::isfinite(v)) return "";
    char b[40];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

std::string trim(const std::string& s) {
    const auto a = s.find_first_not_of(" \t");
    if (a == std::string::npos) return "";
    return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

/// mu_p of a glass fraction with mu_11, mu_22, mu_12.
double mu_p_of(double fraction_1, double mu_11, double mu_22, double mu_12) {
    return effective_friction({fraction_1, 1.0 - fraction_1}, {mu_11, mu_12, mu_12, mu_22});
}

} // namespace

// ---------------------------------------------------------------- results tables

std::vector<MasterCurveRow>
read_master_curve_table(const std::string& path, const std::string& shape, std::size_t* skipped) {
    if (skipped) *skipped = 0;
    const data::CsvTable t = data::read_csv(path);
    for (const char* need : {"alpha", "Rr", "mu_11", "mu_22", "mu_w", "x_2"})
        if (t.column(need) < 0) {
            std::string have;
            for (const auto& h : t.header) have += (have.empty() ? "" : ", ") + h;
            throw data::TableError(path + ": missing column " + std::string(need) +
                                   " (a results table needs alpha, Rr, mu_11, mu_22, mu_w, x_2; "
                                   "the file has: " +
                                   have + ")");
        }
    std::vector<MasterCurveRow> out;
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
        const auto& cells = t.rows[i];
        const std::string where = path + ": row " + std::to_string(i + 1) + " (line " +
                                  std::to_string(t.lines[i]) + "), column ";
        auto text = [&](const char* name) {
            const int c = t.column(name);
            return c < 0 ? std::string() : trim(cells[static_cast<std::size_t>(c)]);
        };
        auto number = [&](const char* name, bool required) {
            const std::string s = text(name);
            if (s.empty()) {
                if (required) throw data::TableError(where + name + ": missing value");
                return std::nan("");
            }
            double v = 0;
            const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
            if (r.ec != std::errc() || r.ptr != s.data() + s.size())
                throw data::TableError(where + name + ": not a number: \"" + s + "\"");
            if (!std::isfinite(v))
                throw data::TableError(where + name + ": NaN or infinite value (\"" + s + "\")");
            return v;
        };
        MasterCurveRow r;
        r.shape = text("shape");
        if (!shape.empty() && !r.shape.empty() && r.shape != shape) continue;
        r.alpha = number("alpha", true);
        r.Rr = number("Rr", true);
        r.mu_11 = number("mu_11", true);
        r.x_2 = number("x_2", true);
        // one species (a sweep leaves mu_22 empty): mu_p = mu_11, whatever mu_22 would be
        r.mu_22 = number("mu_22", r.x_2 != 0.0);
        if (!std::isfinite(r.mu_22)) r.mu_22 = r.mu_11;
        r.mu_12 = number("mu_12", false);
        r.mu_w = number("mu_w", true);
        r.phi_i = number("phi_i", false);
        const double sd = number("seed", false);
        r.seed = std::isfinite(sd) ? static_cast<std::uint64_t>(std::max(sd, 0.0)) : 0;
        if (!(r.alpha > 0))
            throw data::TableError(where + "alpha: must be > 0 (got " + num(r.alpha) + ")");
        if (!(r.Rr > 0)) { // did not spread beyond the tube: no place on a power law
            if (skipped) ++*skipped;
            continue;
        }
        if (r.x_2 < 0 || r.x_2 > 1)
            throw data::TableError(where + "x_2: must be within [0, 1] (got " + num(r.x_2) + ")");
        for (auto [name, v] :
             {std::pair{"mu_11", r.mu_11}, std::pair{"mu_22", r.mu_22}, std::pair{"mu_w", r.mu_w}})
            if (v < 0) throw data::TableError(where + name + ": must be >= 0 (got " + num(v) + ")");
        out.push_back(r);
    }
    if (out.empty())
        throw data::TableError(path + ": no rows" +
                               (shape.empty() ? std::string() : " of shape " + shape));
    return out;
}

std::vector<std::string> results_table_header() {
    return {"case",  "R_i",   "H_i",   "alpha",  "R_inf",  "Rr",    "H_inf",    "t_max",
            "t_f",   "T_max", "T_f",   "V_cone", "V_init", "phi_i", "n_grains", "halted",
            "mu_11", "mu_22", "mu_12", "mu_w",   "x_2",    "shape", "seed"};
}

std::vector<std::string> results_table_row(const sim::Settings& s, const sim::RunResult& r) {
    const auto& sp = s.grains.species;
    const double total = sp[0].number_fraction + sp[1].number_fraction;
    const double x2 = sp[1].number_fraction / total;
    double mu_12 = sim::mix_friction(sp[0].mu, sp[1].mu, s.grains.friction_rule);
    for (const auto& p : s.grains.friction_pairs)
        if ((p.a == 0 && p.b == 1) || (p.a == 1 && p.b == 0)) mu_12 = p.mu;
    // mu_w of the mixture: number-weighted (one value in the paper)
    const double mu_w =
        (sp[0].mu_base * sp[0].number_fraction + sp[1].mu_base * sp[1].number_fraction) / total;
    const char* g = "%.9g";
    return {"",
            num(r.R_i, g),
            num(r.H_i, g),
            num(r.alpha, g),
            num(r.R_inf, g),
            num(r.Rr, g),
            num(r.H_inf, g),
            num(r.t_max, g),
            num(r.t_f, g),
            num(r.T_max, g),
            num(r.T_f, g),
            num(r.V_cone, g),
            num(r.V_init, g),
            num(r.phi_i, g),
            std::to_string(r.n_grains),
            r.halted ? "1" : "0",
            num(sp[0].mu, g),
            num(sp[1].mu, g),
            num(mu_12, g),
            num(mu_w, g),
            num(x2, g),
            sim::to_string(s.grains.shape),
            std::to_string(s.seed)};
}

void write_results_table(const std::string& path, const std::vector<std::vector<std::string>>& rows,
                         const std::string& comment) {
    std::vector<std::vector<std::string>> numbered = rows;
    for (std::size_t i = 0; i < numbered.size(); ++i)
        if (!numbered[i].empty() && numbered[i][0].empty())
            numbered[i][0] = "design" + std::to_string(i + 1);
    data::write_csv(path, results_table_header(), numbered, {comment});
}

// ---------------------------------------------------------------- alpha_eff

double row_alpha_eff(const MasterCurveRow& r, double beta) {
    const double f1 = 1.0 - r.x_2;
    const double mu_12 = std::isfinite(r.mu_12)
                             ? r.mu_12
                             : sim::mix_friction(r.mu_11, r.mu_22, sim::FrictionRule::harmonic);
    return effective_aspect_ratio(r.alpha, r.mu_w, mu_p_of(f1, r.mu_11, r.mu_22, mu_12), beta);
}

double point_alpha_eff(double alpha, double fraction_1, const ParamValues& v) {
    const double mu_w =
        effective_base_friction({fraction_1, 1.0 - fraction_1}, {v.mu_w_1, v.mu_w_2});
    return effective_aspect_ratio(
        alpha, mu_w, mu_p_of(fraction_1, v.mu_11, v.mu_22, v.mu_12_effective()), v.beta);
}

// ---------------------------------------------------------------- the surrogate

void SurrogateOptions::validate() const {
    if (transitions < -1 || transitions > 1)
        throw CalibrationError("surrogate.transitions: must be 0, 1 or \"auto\", got " +
                               std::to_string(transitions));
    if (std::isfinite(beta) && !(beta > 0))
        throw CalibrationError("surrogate.beta: must be > 0 or \"fit\", got " + num(beta));
    if (!(beta_lower > 0 && beta_lower < beta_upper))
        throw CalibrationError("surrogate.beta_lower/beta_upper: need 0 < lower < upper");
    if (bootstrap < 0) throw CalibrationError("surrogate.bootstrap: must be >= 0");
}

PowerLawFit Surrogate::fit_at(double beta) const {
    std::vector<double> x, y;
    x.reserve(rows_.size());
    y.reserve(rows_.size());
    for (const auto& r : rows_) {
        x.push_back(row_alpha_eff(r, beta));
        y.push_back(r.Rr);
    }
    PowerLawOptions po;
    po.transitions = transitions_;
    po.bootstrap = 0;
    return fit_power_law(x, y, po);
}

int Surrogate::choose_transitions(double beta) const {
    // Bayesian information criterion n ln(RSS/n) + k ln n, k = 2 (one power law) or 4 (two
    // joined at a fitted transition): a transition must pay for its two extra parameters
    std::vector<double> x, y;
    for (const auto& r : rows_) {
        x.push_back(row_alpha_eff(r, beta));
        y.push_back(r.Rr);
    }
    const double n = static_cast<double>(x.size());
    double best = std::numeric_limits<double>::infinity();
    int pick = 0;
    for (int t = 0; t <= 1; ++t) {
        PowerLawOptions po;
        po.transitions = t;
        po.bootstrap = 0;
        try {
            const PowerLawFit f = fit_power_law(x, y, po);
            const double rss = std::max(f.rms_log * f.rms_log * n, 1e-300);
            const double bic = n * std::log(rss / n) + (2.0 + 2.0 * t) * std::log(n);
            if (bic < best - 1e-9) {
                best = bic;
                pick = t;
            }
        } catch (const std::invalid_argument&) { // too few points for a transition
        }
    }
    return pick;
}

Surrogate::Surrogate(std::vector<MasterCurveRow> rows, const SurrogateOptions& o,
                     std::string source)
    : rows_(std::move(rows)), opt_(o), source_(std::move(source)) {
    o.validate();
    const std::size_t need = static_cast<std::size_t>(2 * (std::max(o.transitions, 0) + 1));
    if (rows_.size() < need)
        throw CalibrationError(source_ + ": the master curve needs at least " +
                               std::to_string(need) + " rows, the table has " +
                               std::to_string(rows_.size()));
    try {
        transitions_ = o.transitions >= 0
                           ? o.transitions
                           : choose_transitions(std::isfinite(o.beta) ? o.beta : 2.0);
        if (std::isfinite(o.beta)) {
            beta_ = o.beta;
        } else {
            // golden section on log beta for the tightest master curve (smallest rms of log Rr)
            beta_chosen_ = true;
            const double g = 0.5 * (std::sqrt(5.0) - 1.0);
            double a = std::log(o.beta_lower), b = std::log(o.beta_upper);
            // coarse scan first: the rms need not be unimodal over a wide range
            int best = 0;
            double best_rms = 1e300;
            const int n = 24;
            for (int k = 0; k <= n; ++k) {
                const double lb = a + (b - a) * k / n;
                const double r = fit_at(std::exp(lb)).rms_log;
                if (r < best_rms) {
                    best_rms = r;
                    best = k;
                }
            }
            const double step = (b - a) / n;
            double lo = a + step * std::max(best - 1, 0), hi = a + step * std::min(best + 1, n);
            double c = hi - g * (hi - lo), d = lo + g * (hi - lo);
            double fc = fit_at(std::exp(c)).rms_log, fd = fit_at(std::exp(d)).rms_log;
            for (int it = 0; it < 40 && hi - lo > 1e-5; ++it) {
                if (fc < fd) {
                    hi = d;
                    d = c;
                    fd = fc;
                    c = hi - g * (hi - lo);
                    fc = fit_at(std::exp(c)).rms_log;
                } else {
                    lo = c;
                    c = d;
                    fc = fd;
                    d = lo + g * (hi - lo);
                    fd = fit_at(std::exp(d)).rms_log;
                }
            }
            beta_ = std::exp(fc < fd ? c : d);
            if (o.transitions < 0) transitions_ = choose_transitions(beta_);
        }
        std::vector<double> x, y;
        for (const auto& r : rows_) {
            x.push_back(row_alpha_eff(r, beta_));
            y.push_back(r.Rr);
        }
        PowerLawOptions po;
        po.transitions = transitions_;
        po.bootstrap = o.bootstrap;
        fit_ = fit_power_law(x, y, po);
        aeff_lo_ = *std::min_element(x.begin(), x.end());
        aeff_hi_ = *std::max_element(x.begin(), x.end());
    } catch (const std::invalid_argument& e) {
        throw CalibrationError(source_ + ": cannot fit the master curve: " + e.what());
    }
}

double Surrogate::predict(double alpha, double fraction_1, const ParamValues& v) const {
    const double ae = point_alpha_eff(alpha, fraction_1, v);
    if (std::abs(v.beta - beta_) <= 1e-12 * beta_) return fit_(ae);
    std::lock_guard<std::mutex> l(mu_);
    if (!(cached_beta_ == v.beta)) {
        cached_fit_ = fit_at(v.beta);
        cached_beta_ = v.beta;
    }
    return cached_fit_(ae);
}

// ---------------------------------------------------------------- design

std::vector<sim::Settings> design_cases(const DesignSpec& d, const sim::Settings& base,
                                        const ParamValues& fixed,
                                        const std::vector<ParameterSpec>& free, double radius_m) {
    if (d.points < 4) throw CalibrationError("surrogate.design_points: must be >= 4");
    if (!(d.alpha_min > 0 && d.alpha_min <= d.alpha_max))
        throw CalibrationError("surrogate.design_alpha: need 0 < min <= max");
    if (d.fractions.empty()) throw CalibrationError("surrogate design: no glass fractions");
    sim::Rng rng(sim::mix_seed(d.seed, 0xde51ULL));
    const auto n = static_cast<std::size_t>(d.points);
    // one stratified permutation per free DEM parameter and one for alpha
    auto strata = [&] {
        std::vector<double> u(n);
        std::vector<std::size_t> perm(n);
        for (std::size_t i = 0; i < n; ++i) perm[i] = i;
        rng.shuffle(perm);
        for (std::size_t i = 0; i < n; ++i)
            u[i] = (static_cast<double>(perm[i]) + rng.uniform()) / static_cast<double>(n);
        return u;
    };
    std::vector<std::vector<double>> u;
    for (std::size_t k = 0; k < free.size(); ++k) u.push_back(strata());
    const std::vector<double> ua = strata();
    std::vector<sim::Settings> out;
    for (std::size_t i = 0; i < n; ++i) {
        ParamValues v = fixed;
        for (std::size_t k = 0; k < free.size(); ++k)
            if (affects_dem(free[k].which))
                v.set(free[k].which, free[k].lower + (free[k].upper - free[k].lower) * u[k][i]);
        ModelColumn c;
        const double la = std::log(d.alpha_min), lb = std::log(d.alpha_max);
        c.R_i_m = radius_m;
        c.H_i_m = std::exp(la + (lb - la) * ua[i]) * radius_m;
        c.fraction_1 = d.fractions[i % d.fractions.size()];
        out.push_back(column_settings(base, c, v, d.seed + i));
    }
    return out;
}

std::vector<MasterCurveRow> rows_from_cases(const std::vector<sim::Settings>& cases,
                                            const std::vector<CaseOutcome>& out) {
    std::vector<MasterCurveRow> rows;
    for (std::size_t i = 0; i < cases.size() && i < out.size(); ++i) {
        if (!out[i].ok || !(out[i].result.Rr > 0)) continue;
        const auto& s = cases[i];
        const auto& sp = s.grains.species;
        const double total = sp[0].number_fraction + sp[1].number_fraction;
        MasterCurveRow r;
        r.alpha = out[i].result.alpha;
        r.Rr = out[i].result.Rr;
        r.mu_11 = sp[0].mu;
        r.mu_22 = sp[1].mu;
        r.mu_12 = sim::mix_friction(sp[0].mu, sp[1].mu, s.grains.friction_rule);
        for (const auto& p : s.grains.friction_pairs)
            if ((p.a == 0 && p.b == 1) || (p.a == 1 && p.b == 0)) r.mu_12 = p.mu;
        r.mu_w =
            (sp[0].mu_base * sp[0].number_fraction + sp[1].mu_base * sp[1].number_fraction) / total;
        r.x_2 = sp[1].number_fraction / total;
        r.shape = sim::to_string(s.grains.shape);
        r.phi_i = out[i].result.phi_i;
        r.seed = s.seed;
        rows.push_back(r);
    }
    return rows;
}

} // namespace pilelab::calib

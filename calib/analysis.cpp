// SPDX-License-Identifier: MIT
#include "calib/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <unistd.h>

#include "calib/mixture.h"
#include "data/experiment_table.h"
#include "data/h5.h"
#include "sim/random.h"

namespace pilelab::calib {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

bool positive(double v) {
    return std::isfinite(v) && v > 0;
}

double rms_of_fit(const std::vector<double>& x, const std::vector<double>& y, int transitions) {
    PowerLawOptions po;
    po.transitions = transitions;
    po.bootstrap = 0;
    return fit_power_law(x, y, po).rms_log;
}

double percentile(std::vector<double> v, double q) {
    if (v.empty()) return nan;
    std::sort(v.begin(), v.end());
    const double pos = q * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

std::string fmt(double v, const char* f = "%.4g") {
    if (!std::isfinite(v)) return "-";
    char b[48];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

std::string num17(double v) {
    if (!std::isfinite(v)) return "";
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
}

std::string json_num(double v) {
    if (!std::isfinite(v)) return "null";
    char b[40];
    std::snprintf(b, sizeof b, "%.10g", v);
    return b;
}

std::string json_nums(const std::vector<double>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_num(v[i]);
    return s + "]";
}

std::string json_str(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') o += '\\';
        if (c == '\n') {
            o += "\\n";
            continue;
        }
        o += c;
    }
    return o + "\"";
}

LawFit fit_law(const std::string& name, const std::string& x, const std::string& y, int transitions,
               const std::vector<CaseDerived>& cases, double CaseDerived::*xm,
               double CaseDerived::*ym, double x_power, const AnalysisOptions& o) {
    LawFit l;
    l.name = name;
    l.x = x;
    l.y = y;
    l.transitions = transitions;
    for (const auto& c : cases) {
        const double xv = std::pow(c.*xm, x_power), yv = c.*ym;
        if (!positive(xv) || !positive(yv)) continue;
        l.xs.push_back(xv);
        l.ys.push_back(yv);
        l.ids.push_back(c.case_id);
    }
    PowerLawOptions po;
    po.transitions = transitions;
    po.bootstrap = o.bootstrap;
    po.seed = o.seed;
    try {
        l.fit = fit_power_law(l.xs, l.ys, po);
    } catch (const std::invalid_argument& e) {
        l.error = e.what();
    }
    return l;
}

} // namespace

double collapse_rms(const std::vector<double>& alpha, const std::vector<double>& mu_w,
                    const std::vector<double>& mu_p, const std::vector<double>& Rr, double beta) {
    std::vector<double> x(alpha.size());
    for (std::size_t i = 0; i < alpha.size(); ++i)
        x[i] = effective_aspect_ratio(alpha[i], mu_w[i], mu_p[i], beta);
    return rms_of_fit(x, Rr, 1);
}

double fit_beta(const std::vector<double>& alpha, const std::vector<double>& mu_w,
                const std::vector<double>& mu_p, const std::vector<double>& Rr, double lo,
                double hi, bool* at_bound) {
    const double a = std::log(lo), b = std::log(hi);
    auto f = [&](double lb) { return collapse_rms(alpha, mu_w, mu_p, Rr, std::exp(lb)); };
    const int scan = 25;
    int best = 0;
    double fbest = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= scan; ++k) {
        const double v = f(a + (b - a) * k / scan);
        if (v < fbest) {
            fbest = v;
            best = k;
        }
    }
    const double step = (b - a) / scan;
    double l = a + (best - 1) * step, r = a + (best + 1) * step;
    l = std::max(l, a);
    r = std::min(r, b);
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double c = r - g * (r - l), d = l + g * (r - l), fc = f(c), fd = f(d);
    for (int it = 0; it < 40 && r - l > 1e-6; ++it) {
        if (fc < fd) {
            r = d;
            d = c;
            fd = fc;
            c = r - g * (r - l);
            fc = f(c);
        } else {
            l = c;
            c = d;
            fc = fd;
            d = l + g * (r - l);
            fd = f(d);
        }
    }
    double lb = fc < fd ? c : d;
    if (std::min(fc, fd) > fbest) lb = a + best * step;
    if (at_bound) *at_bound = lb - a < 0.5 * step || b - lb < 0.5 * step;
    return std::exp(lb);
}

Analysis analyze(const ResultsTable& t, const AnalysisOptions& o) {
    Analysis A;
    A.options = o;
    A.source = t.source;
    for (const char* c :
         {"alpha", "Rr", "mu_w", "R_i", "H_inf", "V_cone", "V_init", "T_max", "T_f", "phi_i"})
        if (!t.has(c))
            throw TableError(t.source + ": the results table has no column " + std::string(c) +
                             " (a pilelab sweep table: calib/README.md)");
    const bool have_mu_p = t.has("mu_p");
    if (!have_mu_p && !t.has("mu_11"))
        throw TableError(t.source + ": the results table needs mu_p or mu_11 (and mu_22, mu_12, "
                                    "x_2 for mixtures)");
    // the numbers the analysis uses, and in a row a sweep wrote (it has n_grains) every result
    // a finished case has: a cell that is not a number is a damaged table
    auto require = [&](const ResultsTable::Row& r, const char* col) {
        if (t.has(col) && !std::isfinite(r.get(col)))
            throw TableError(t.source + ": case " + r.text("case_id") + ": column " + col +
                             " is not a number (a damaged table)");
    };
    for (const auto& r : t.rows) {
        for (const char* col : {"alpha", "R_i", "Rr", "H_inf", "V_cone", "V_init"}) require(r, col);
        if (t.has("n_grains") && std::isfinite(r.get("n_grains")))
            for (const char* col : {"R_inf", "R99", "t_max", "H_i"}) require(r, col);
    }
    for (const auto& r : t.rows) {
        CaseDerived c;
        c.case_id = r.text("case_id");
        c.alpha = r.get("alpha");
        c.x_2 = std::isfinite(r.get("x_2")) ? r.get("x_2") : 0.0;
        c.mu_11 = r.get("mu_11");
        c.mu_22 = r.get("mu_22");
        c.mu_12 = r.get("mu_12");
        c.mu_w = r.get("mu_w");
        c.phi_i = r.get("phi_i");
        const int ns = std::isfinite(r.get("n_species")) ? static_cast<int>(r.get("n_species"))
                                                         : (std::isfinite(c.mu_22) ? 2 : 1);
        if (have_mu_p && std::isfinite(r.get("mu_p"))) {
            c.mu_p = r.get("mu_p");
        } else if (ns >= 2) {
            c.mu_p = effective_friction({1 - c.x_2, c.x_2}, {c.mu_11, c.mu_12, c.mu_12, c.mu_22});
        } else {
            c.mu_p = c.mu_11;
        }
        if (!std::isfinite(c.mu_p) || !std::isfinite(c.mu_w) || !positive(c.alpha)) {
            A.notes.push_back("case " + c.case_id + " left out: no alpha, mu_w or mu_p");
            continue;
        }
        if (o.min_height_d > 0 && r.get("H_i") < o.min_height_d * r.get("d_mean")) {
            A.notes.push_back("case " + c.case_id +
                              " left out: H_i = " + fmt(r.get("H_i") / r.get("d_mean"), "%.2g") +
                              " d < " + fmt(o.min_height_d, "%g") + " d");
            continue;
        }
        c.alpha_eff = effective_aspect_ratio(c.alpha, c.mu_w, c.mu_p, o.beta);
        c.alpha_eff_phi =
            positive(c.phi_i) ? packing_corrected_aspect_ratio(c.alpha_eff, c.phi_i) : nan;
        c.Rr = r.get("Rr");
        c.V_ratio = r.get("V_cone") / r.get("V_init");
        c.H_ratio = r.get("H_inf") / r.get("R_i");
        c.T_max = r.get("T_max");
        c.T_f = r.get("T_f");
        // contact types: the table's P_ij columns against the theory for its fractions
        if (ns >= 2) {
            std::vector<double> x(static_cast<std::size_t>(ns), 0.0);
            if (ns == 2) {
                x = {1 - c.x_2, c.x_2};
            } else {
                for (int i = 0; i < ns; ++i)
                    x[static_cast<std::size_t>(i)] = r.get("x_" + std::to_string(i + 1));
            }
            bool ok = true;
            for (double v : x) ok = ok && std::isfinite(v);
            if (ok) {
                c.P_theory = contact_probabilities(x);
                for (int a = 0; a < ns; ++a)
                    for (int b = a; b < ns; ++b)
                        c.P.push_back(r.get("P_" + std::to_string(a + 1) + std::to_string(b + 1)));
            }
        }
        A.cases.push_back(c);
    }
    std::size_t no_tf = 0;
    for (const auto& c : A.cases) no_tf += std::isfinite(c.T_f) ? 0 : 1;
    if (no_tf)
        A.notes.push_back(std::to_string(no_tf) +
                          " case(s) never halted (T_f empty): left out of the T_f law");

    A.laws.push_back(fit_law("Rr_vs_alpha_eff", "alpha_eff", "Rr = (R_inf - R_i)/R_i", 1, A.cases,
                             &CaseDerived::alpha_eff, &CaseDerived::Rr, 1.0, o));
    A.laws.push_back(fit_law("Vratio_vs_alpha_eff", "alpha_eff", "V_cone/V_init", 1, A.cases,
                             &CaseDerived::alpha_eff, &CaseDerived::V_ratio, 1.0, o));
    A.laws.push_back(fit_law("Hratio_vs_alpha", "alpha", "H_inf/R_i", 2, A.cases,
                             &CaseDerived::alpha, &CaseDerived::H_ratio, 1.0, o));
    A.laws.push_back(fit_law("Tmax_vs_sqrt_alpha_eff", "alpha_eff^0.5", "T_max", 1, A.cases,
                             &CaseDerived::alpha_eff, &CaseDerived::T_max, 0.5, o));
    A.laws.push_back(fit_law("Tf_vs_sqrt_alpha_eff", "alpha_eff^0.5", "T_f", 1, A.cases,
                             &CaseDerived::alpha_eff, &CaseDerived::T_f, 0.5, o));

    // beta refit: the collapse of Rr(alpha_eff(beta)) of all cases onto one piecewise law
    std::vector<double> al, mw, mp, rr, phi;
    for (const auto& c : A.cases)
        if (positive(c.Rr)) {
            al.push_back(c.alpha);
            mw.push_back(c.mu_w);
            mp.push_back(c.mu_p);
            rr.push_back(c.Rr);
            phi.push_back(c.phi_i);
        }
    BetaFit& B = A.beta;
    B.beta = B.se = B.lo = B.hi = B.rms = B.rms_default = nan;
    const double mp_lo = mp.empty() ? 0 : *std::min_element(mp.begin(), mp.end());
    const double mp_hi = mp.empty() ? 0 : *std::max_element(mp.begin(), mp.end());
    if (o.refit_beta && rr.size() >= 4) {
        try {
            B.rms_default = collapse_rms(al, mw, mp, rr, o.beta);
            for (int k = 0; k <= 30; ++k) {
                const double b = o.beta_min * std::pow(o.beta_max / o.beta_min, k / 30.0);
                B.profile_beta.push_back(b);
                B.profile_rms.push_back(collapse_rms(al, mw, mp, rr, b));
            }
            if (mp_hi - mp_lo < 1e-9) {
                B.note = "all cases have the same mu_p: beta is not identifiable";
            } else {
                B.beta = fit_beta(al, mw, mp, rr, o.beta_min, o.beta_max, &B.at_bound);
                B.rms = collapse_rms(al, mw, mp, rr, B.beta);
                if (B.at_bound)
                    B.note = "the minimum lies at the edge of the search interval [" +
                             fmt(o.beta_min) + ", " + fmt(o.beta_max) + "]";
                sim::Rng rng(sim::mix_seed(o.seed, 0xbe7aULL));
                std::vector<double> bs;
                const std::size_t n = rr.size();
                std::vector<double> ba(n), bw(n), bp(n), br(n);
                for (int rep = 0; rep < o.bootstrap; ++rep) {
                    for (std::size_t i = 0; i < n; ++i) {
                        const auto j = static_cast<std::size_t>(rng.below(n));
                        ba[i] = al[j];
                        bw[i] = mw[j];
                        bp[i] = mp[j];
                        br[i] = rr[j];
                    }
                    try {
                        bs.push_back(fit_beta(ba, bw, bp, br, o.beta_min, o.beta_max));
                    } catch (const std::invalid_argument&) {
                    }
                }
                B.bootstrap = static_cast<int>(bs.size());
                B.lo = percentile(bs, 0.16);
                B.hi = percentile(bs, 0.84);
                B.se = 0.5 * (B.hi - B.lo); // robust, as in calib/scaling.h
            }
        } catch (const std::invalid_argument& e) {
            B.note = std::string("beta refit impossible: ") + e.what();
        }
    } else if (o.refit_beta) {
        B.note = "too few cases for a beta refit";
    }

    // the phi_i^0.5 correction: does it improve the collapse?
    PhiTest& P = A.phi;
    std::vector<double> xa, xp, yr;
    for (const auto& c : A.cases)
        if (positive(c.Rr) && positive(c.alpha_eff_phi)) {
            xa.push_back(c.alpha_eff);
            xp.push_back(c.alpha_eff_phi);
            yr.push_back(c.Rr);
        }
    P.n = yr.size();
    P.rms_without = P.rms_with = nan;
    if (!xa.empty()) {
        std::vector<double> ph;
        for (const auto& c : A.cases)
            if (positive(c.phi_i)) ph.push_back(c.phi_i);
        P.phi_min = *std::min_element(ph.begin(), ph.end());
        P.phi_max = *std::max_element(ph.begin(), ph.end());
    }
    try {
        P.rms_without = rms_of_fit(xa, yr, 1);
        P.rms_with = rms_of_fit(xp, yr, 1);
        const double gain = (P.rms_without - P.rms_with) / P.rms_without;
        std::string v = gain > 0.05    ? "improves the collapse"
                        : gain < -0.05 ? "worsens the collapse"
                                       : "changes the collapse little";
        v += " (rms " + fmt(P.rms_without) + " -> " + fmt(P.rms_with) + ")";
        if (P.phi_max < 1.1 * P.phi_min)
            v += "; but phi_i only spans [" + fmt(P.phi_min, "%.3f") + ", " +
                 fmt(P.phi_max, "%.3f") + "]: dense and loose columns are needed for a real test";
        P.verdict = v;
    } catch (const std::invalid_argument& e) {
        P.verdict = std::string("not testable: ") + e.what();
    }

    // contact types against the well-mixed theory
    ContactCheck& C = A.contacts;
    double sum = 0;
    std::size_t terms = 0;
    for (const auto& c : A.cases) {
        if (c.P.empty() || c.P.size() != c.P_theory.size()) continue;
        bool any = false;
        for (std::size_t k = 0; k < c.P.size(); ++k) {
            if (!std::isfinite(c.P[k])) continue;
            const double dev = std::abs(c.P[k] - c.P_theory[k]);
            sum += dev;
            ++terms;
            any = true;
            if (dev > C.max_abs_dev) {
                C.max_abs_dev = dev;
                C.worst_case = c.case_id;
            }
        }
        C.cases += any ? 1 : 0;
    }
    C.mean_abs_dev = terms ? sum / static_cast<double>(terms) : nan;
    return A;
}

std::string analysis_text(const Analysis& a) {
    std::ostringstream s;
    s << "pilelab analyze: " << a.cases.size() << " cases from " << a.source
      << ", beta = " << fmt(a.options.beta) << ", " << a.options.bootstrap
      << " bootstrap resamples\n\n";
    s << "  law                      n  segment  prefactor c (+-se)     exponent b (+-se)    "
         "transition x_k (+-se)  rms log\n";
    for (const auto& l : a.laws) {
        if (!l.error.empty()) {
            s << "  " << l.name << ": not fitted: " << l.error << "\n";
            continue;
        }
        const auto& f = l.fit;
        for (std::size_t k = 0; k < f.exponents.size(); ++k) {
            char line[256];
            const std::string c = fmt(f.prefactors[k]) + " +- " +
                                  (f.prefactors_se.empty() ? "-" : fmt(f.prefactors_se[k], "%.2g"));
            const std::string b = fmt(f.exponents[k], "%.3f") + " +- " +
                                  (f.exponents_se.empty() ? "-" : fmt(f.exponents_se[k], "%.2g"));
            std::string br;
            if (k < f.breaks.size())
                br = fmt(f.breaks[k], "%.3g") + " +- " +
                     (f.breaks_se.empty() ? "-" : fmt(f.breaks_se[k], "%.2g"));
            std::snprintf(line, sizeof line, "  %-23s %3s  %7zu  %-22s %-20s %-22s %s\n",
                          k == 0 ? l.name.c_str() : "", k == 0 ? std::to_string(f.n).c_str() : "",
                          k + 1, c.c_str(), b.c_str(), br.c_str(),
                          k == 0 ? fmt(f.rms_log, "%.3f").c_str() : "");
            s << line;
        }
    }
    s << "\n  (y = c_k x^b_k on segment k; x_k the transition from segment k to k+1; x and y:\n";
    for (const auto& l : a.laws) s << "   " << l.name << ": y = " << l.y << ", x = " << l.x << "\n";
    s << "   alpha_eff = alpha (mu_w + beta mu_p)^-1/2, mu_p = sum mu_ij P_ij)\n\n";
    const auto& B = a.beta;
    s << "  beta refit (collapse of Rr vs alpha_eff onto one law): ";
    if (std::isfinite(B.beta))
        s << "beta = " << fmt(B.beta, "%.3g") << " +- " << fmt(B.se, "%.2g")
          << " (16-84 %: " << fmt(B.lo, "%.3g") << " .. " << fmt(B.hi, "%.3g") << ", "
          << B.bootstrap << " resamples); rms log " << fmt(B.rms, "%.4f") << " vs "
          << fmt(B.rms_default, "%.4f") << " at beta = " << fmt(a.options.beta) << "\n";
    else
        s << "not done\n";
    if (!B.note.empty()) s << "    note: " << B.note << "\n";
    s << "  phi_i^0.5 correction: " << a.phi.verdict << " (n = " << a.phi.n << ")\n";
    s << "  contact types vs well-mixed theory: ";
    if (a.contacts.cases)
        s << a.contacts.cases << " mixtures, mean |P_ij - (2 - d_ij) x_i x_j| = "
          << fmt(a.contacts.mean_abs_dev, "%.4f") << ", max " << fmt(a.contacts.max_abs_dev, "%.4f")
          << " (" << a.contacts.worst_case << ")\n";
    else
        s << "no mixtures\n";
    for (const auto& n : a.notes) s << "  note: " << n << "\n";
    return s.str();
}

std::string analysis_json(const Analysis& a) {
    std::ostringstream s;
    s << "{\"source\": " << json_str(a.source) << ", \"beta_used\": " << json_num(a.options.beta)
      << ", \"bootstrap\": " << a.options.bootstrap << ", \"cases\": " << a.cases.size()
      << ", \"laws\": [";
    for (std::size_t i = 0; i < a.laws.size(); ++i) {
        const auto& l = a.laws[i];
        const auto& f = l.fit;
        s << (i ? ", " : "") << "{\"name\": " << json_str(l.name) << ", \"x\": " << json_str(l.x)
          << ", \"y\": " << json_str(l.y) << ", \"transitions\": " << l.transitions;
        if (!l.error.empty()) {
            s << ", \"error\": " << json_str(l.error) << "}";
            continue;
        }
        s << ", \"n\": " << f.n << ", \"rms_log\": " << json_num(f.rms_log)
          << ", \"prefactors\": " << json_nums(f.prefactors)
          << ", \"prefactors_se\": " << json_nums(f.prefactors_se)
          << ", \"exponents\": " << json_nums(f.exponents)
          << ", \"exponents_se\": " << json_nums(f.exponents_se)
          << ", \"breaks\": " << json_nums(f.breaks)
          << ", \"breaks_se\": " << json_nums(f.breaks_se) << ", \"bootstrap\": " << f.bootstrap
          << "}";
    }
    const auto& B = a.beta;
    s << "], \"beta_fit\": {\"beta\": " << json_num(B.beta) << ", \"se\": " << json_num(B.se)
      << ", \"p16\": " << json_num(B.lo) << ", \"p84\": " << json_num(B.hi)
      << ", \"rms_log\": " << json_num(B.rms)
      << ", \"rms_log_at_beta_used\": " << json_num(B.rms_default)
      << ", \"bootstrap\": " << B.bootstrap << ", \"at_bound\": " << (B.at_bound ? "true" : "false")
      << ", \"note\": " << json_str(B.note) << ", \"profile_beta\": " << json_nums(B.profile_beta)
      << ", \"profile_rms_log\": " << json_nums(B.profile_rms) << "}";
    s << ", \"phi_correction\": {\"rms_log_without\": " << json_num(a.phi.rms_without)
      << ", \"rms_log_with\": " << json_num(a.phi.rms_with)
      << ", \"phi_min\": " << json_num(a.phi.phi_min)
      << ", \"phi_max\": " << json_num(a.phi.phi_max) << ", \"n\": " << a.phi.n
      << ", \"verdict\": " << json_str(a.phi.verdict) << "}";
    s << ", \"contact_types\": {\"mixtures\": " << a.contacts.cases
      << ", \"mean_abs_dev\": " << json_num(a.contacts.mean_abs_dev)
      << ", \"max_abs_dev\": " << json_num(a.contacts.max_abs_dev)
      << ", \"worst_case\": " << json_str(a.contacts.worst_case) << "}";
    s << ", \"notes\": [";
    for (std::size_t i = 0; i < a.notes.size(); ++i) s << (i ? ", " : "") << json_str(a.notes[i]);
    s << "]}";
    return s.str();
}

void write_analysis_csv(const std::string& path, const Analysis& a) {
    std::vector<std::string> header = {"law", "x", "y", "n", "transitions", "rms_log"};
    for (int k = 0; k < 3; ++k) {
        const std::string i = std::to_string(k + 1);
        for (const char* q : {"c_", "c_se_", "b_", "b_se_"}) header.push_back(q + i);
    }
    for (int k = 0; k < 2; ++k) {
        const std::string i = std::to_string(k + 1);
        header.push_back("x_" + i);
        header.push_back("x_se_" + i);
    }
    std::vector<std::vector<std::string>> rows;
    for (const auto& l : a.laws) {
        const auto& f = l.fit;
        auto at = [](const std::vector<double>& v, std::size_t k) {
            return k < v.size() ? num17(v[k]) : std::string();
        };
        std::vector<std::string> r = {l.name,
                                      l.x,
                                      l.y,
                                      std::to_string(f.n),
                                      std::to_string(l.transitions),
                                      l.error.empty() ? num17(f.rms_log) : ""};
        for (std::size_t k = 0; k < 3; ++k) {
            r.push_back(at(f.prefactors, k));
            r.push_back(at(f.prefactors_se, k));
            r.push_back(at(f.exponents, k));
            r.push_back(at(f.exponents_se, k));
        }
        for (std::size_t k = 0; k < 2; ++k) {
            r.push_back(at(f.breaks, k));
            r.push_back(at(f.breaks_se, k));
        }
        rows.push_back(r);
    }
    const std::string tmp = path + ".tmp" + std::to_string(::getpid());
    data::write_csv(tmp, header, rows,
                    {"pilelab analyze: piecewise power laws y = c_k x^b_k, transitions x_k, "
                     "bootstrap standard errors (_se); beta = " +
                     fmt(a.options.beta)});
    std::filesystem::rename(tmp, path);
}

void write_cases_csv(const std::string& path, const Analysis& a) {
    std::vector<std::string> header = {
        "case_id", "alpha",       "x_2",         "mu_11",      "mu_22",         "mu_12",
        "mu_w",    "mu_p",        "phi_i",       "alpha_eff",  "alpha_eff_phi", "Rr",
        "V_ratio", "H_ratio",     "T_max",       "T_f",        "P_11",          "P_12",
        "P_22",    "P_11_theory", "P_12_theory", "P_22_theory"};
    std::vector<std::vector<std::string>> rows;
    for (const auto& c : a.cases) {
        std::vector<std::string> r = {
            c.case_id,        num17(c.alpha),     num17(c.x_2),           num17(c.mu_11),
            num17(c.mu_22),   num17(c.mu_12),     num17(c.mu_w),          num17(c.mu_p),
            num17(c.phi_i),   num17(c.alpha_eff), num17(c.alpha_eff_phi), num17(c.Rr),
            num17(c.V_ratio), num17(c.H_ratio),   num17(c.T_max),         num17(c.T_f)};
        for (std::size_t k = 0; k < 3; ++k) r.push_back(k < c.P.size() ? num17(c.P[k]) : "");
        for (std::size_t k = 0; k < 3; ++k)
            r.push_back(k < c.P_theory.size() ? num17(c.P_theory[k]) : "");
        rows.push_back(r);
    }
    const std::string tmp = path + ".tmp" + std::to_string(::getpid());
    data::write_csv(tmp, header, rows,
                    {"pilelab analyze: per-case alpha_eff (beta = " + fmt(a.options.beta) +
                     ") and the quantities of the laws"});
    std::filesystem::rename(tmp, path);
}

void write_analysis_h5(const std::string& results_h5, const Analysis& a) {
    namespace fs = std::filesystem;
    const std::string tmp = results_h5 + ".tmp" + std::to_string(::getpid());
    fs::copy_file(results_h5, tmp, fs::copy_options::overwrite_existing);
    {
        data::H5File f(tmp, data::H5File::Mode::read_write);
        const std::string g = "/analysis";
        f.remove(g);
        f.group(g);
        f.attr(g, "beta_used", a.options.beta);
        f.attr(g, "bootstrap", static_cast<std::int64_t>(a.options.bootstrap));
        f.attr(g, "json", analysis_json(a));
        f.attr(g, "text", analysis_text(a));
        for (const auto& l : a.laws) {
            const std::string lg = g + "/laws/" + l.name;
            f.group(lg);
            f.attr(lg, "x", l.x);
            f.attr(lg, "y", l.y);
            f.attr(lg, "transitions", static_cast<std::int64_t>(l.transitions));
            f.attr(lg, "error", l.error);
            if (!l.error.empty()) continue;
            f.attr(lg, "n", static_cast<std::int64_t>(l.fit.n));
            f.attr(lg, "rms_log", l.fit.rms_log);
            f.attr(lg, "prefactors", l.fit.prefactors);
            f.attr(lg, "exponents", l.fit.exponents);
            f.attr(lg, "breaks", l.fit.breaks);
            // without a bootstrap (--bootstrap 0) the errors are unknown: NaN, one per value
            auto se = [](const std::vector<double>& e, const std::vector<double>& v) {
                return e.empty() ? std::vector<double>(v.size(), std::nan("")) : e;
            };
            f.attr(lg, "prefactors_se", se(l.fit.prefactors_se, l.fit.prefactors));
            f.attr(lg, "exponents_se", se(l.fit.exponents_se, l.fit.exponents));
            f.attr(lg, "breaks_se", se(l.fit.breaks_se, l.fit.breaks));
        }
        const std::string bg = g + "/beta_fit";
        f.group(bg);
        f.attr(bg, "beta", a.beta.beta);
        f.attr(bg, "se", a.beta.se);
        f.attr(bg, "p16", a.beta.lo);
        f.attr(bg, "p84", a.beta.hi);
        f.attr(bg, "rms_log", a.beta.rms);
        f.attr(bg, "rms_log_at_beta_used", a.beta.rms_default);
        f.attr(bg, "note", a.beta.note);
        if (!a.beta.profile_beta.empty()) {
            f.write(bg + "/profile_beta", a.beta.profile_beta);
            f.write(bg + "/profile_rms_log", a.beta.profile_rms);
        }
        const std::string pg = g + "/phi_correction";
        f.group(pg);
        f.attr(pg, "rms_log_without", a.phi.rms_without);
        f.attr(pg, "rms_log_with", a.phi.rms_with);
        f.attr(pg, "phi_min", a.phi.phi_min);
        f.attr(pg, "phi_max", a.phi.phi_max);
        f.attr(pg, "verdict", a.phi.verdict);
        if (!a.cases.empty()) {
            const std::string cg = g + "/cases";
            std::vector<std::string> ids;
            std::vector<double> ae, aep, mp;
            for (const auto& c : a.cases) {
                ids.push_back(c.case_id);
                ae.push_back(c.alpha_eff);
                aep.push_back(c.alpha_eff_phi);
                mp.push_back(c.mu_p);
            }
            f.write_strings(cg + "/case_id", ids);
            f.write(cg + "/alpha_eff", ae);
            f.write(cg + "/alpha_eff_phi", aep);
            f.write(cg + "/mu_p", mp);
        }
    }
    fs::rename(tmp, results_h5);
}

} // namespace pilelab::calib

// SPDX-License-Identifier: MIT
// pilelab analyze | figures: the paper's analysis of a sweep table (calib/analysis.h) and its
// figures (render/plots.h, PLplot), with time series from the sweep's case run files.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <numeric>
#include <set>

#include "apps/commands.h"
#include "calib/analysis.h"
#include "calib/mixture.h"
#include "data/packing_file.h"
#include "data/run_file.h"
#include "render/plots.h"

namespace pilelab::apps {
namespace fs = std::filesystem;
namespace {

using render::LineStyle;
using render::Marker;
using render::PlotPanel;
using render::PlotSeries;

/// A sweep's folder stands for its table (results.h5, else results.csv).
std::string table_path(const std::string& path) {
    std::error_code ec;
    if (!fs::is_directory(path, ec)) return path;
    for (const char* name : {"results.h5", "results.csv"})
        if (fs::exists(fs::path(path) / name, ec)) return (fs::path(path) / name).string();
    throw InputError(path + ": a folder without results.h5 or results.csv (give a sweep's "
                            "folder or its results table)");
}

calib::ResultsTable load_table(const std::string& path) {
    calib::ResultsTable t;
    try {
        t = calib::read_table(path);
    } catch (const calib::TableError& e) {
        throw InputError(e.what());
    } catch (const data::H5Error& e) {
        throw InputError(path + ": not a results table: " + e.what());
    }
    if (t.rows.empty())
        throw InputError(path + ": no rows (a header only: no case of the sweep has finished)");
    return t;
}

calib::Analysis run_analysis(const calib::ResultsTable& t, const calib::AnalysisOptions& o) {
    try {
        return calib::analyze(t, o);
    } catch (const calib::TableError& e) {
        throw InputError(e.what());
    }
}

// ---- styling: colour by friction pair, marker by mixing ratio (Okabe-Ito palette)
const auto& palette = render::okabe_ito;
const auto& markers = render::marker_cycle;

std::string num(double v, const char* f = "%.2g") {
    return render::plot_number(v, f);
}

/// The key of a case without its seed: cases that differ only in the seed share it (the sweep
/// names a case by its varied keys, "alpha=2_mu_11=0.1_seed=3-<hash>"; the hash covers the seed).
std::string seedless_key(const std::string& id) {
    const std::string k = id.substr(0, id.rfind('-'));
    std::string out;
    for (std::size_t at = 0; at <= k.size();) {
        const std::size_t end = std::min(k.find('_', at), k.size());
        const std::string tok = k.substr(at, end - at);
        if (tok.rfind("seed=", 0) != 0) out += (out.empty() ? "" : "_") + tok;
        at = end + 1;
    }
    return out;
}

struct Groups {
    std::vector<std::pair<double, double>> friction; ///< (mu_11, mu_22), in first-seen order
    std::vector<double> mixing;                      ///< x_2 values, ascending
    std::size_t friction_of(const calib::CaseDerived& c) const {
        for (std::size_t k = 0; k < friction.size(); ++k)
            if (friction[k].first == c.mu_11 &&
                (friction[k].second == c.mu_22 ||
                 (std::isnan(friction[k].second) && std::isnan(c.mu_22))))
                return k;
        return 0;
    }
    std::size_t mixing_of(const calib::CaseDerived& c) const {
        return static_cast<std::size_t>(std::find(mixing.begin(), mixing.end(), c.x_2) -
                                        mixing.begin());
    }
};

Groups groups_of(const calib::Analysis& a) {
    Groups g;
    std::set<double> mix;
    for (const auto& c : a.cases) {
        bool seen = false;
        for (const auto& f : g.friction)
            seen = seen || (f.first == c.mu_11 &&
                            (f.second == c.mu_22 || (std::isnan(f.second) && std::isnan(c.mu_22))));
        if (!seen) g.friction.emplace_back(c.mu_11, c.mu_22);
        mix.insert(c.x_2);
    }
    g.mixing.assign(mix.begin(), mix.end());
    return g;
}

std::string friction_label(const std::pair<double, double>& f) {
    if (std::isnan(f.second)) return "#gm = " + num(f.first);
    return "#gm#d11#u = " + num(f.first) + ", #gm#d22#u = " + num(f.second);
}

std::string mixing_label(double x2) {
    // Grain#1 : Grain#2 by number, e.g. 7:3
    const int a = static_cast<int>(std::lround(10 * (1 - x2)));
    const int b = static_cast<int>(std::lround(10 * x2));
    if (std::abs(a / 10.0 - (1 - x2)) < 1e-9 && std::abs(b / 10.0 - x2) < 1e-9) {
        const int d = std::gcd(a, b) > 0 ? std::gcd(a, b) : 1;
        return std::to_string(a / d) + ":" + std::to_string(b / d);
    }
    return "#fix#fr#d2#u = " + num(x2);
}

/// Points of all cases, one series per (friction, mixing) group: colour = friction, marker =
/// mixing ratio; labels only on the first series of each friction and of each mixing ratio.
std::vector<PlotSeries> case_points(const calib::Analysis& a, const Groups& g,
                                    double (*x)(const calib::CaseDerived&),
                                    double (*y)(const calib::CaseDerived&), bool labels) {
    std::vector<PlotSeries> out;
    std::set<std::size_t> fr_labelled, mix_labelled;
    for (std::size_t fi = 0; fi < g.friction.size(); ++fi)
        for (std::size_t mi = 0; mi < g.mixing.size(); ++mi) {
            PlotSeries s;
            s.rgb = palette[fi % 8];
            s.marker = markers[mi % 7];
            // cases that differ only in the seed: their mean with the sample sd as error bar
            std::map<std::string, std::vector<const calib::CaseDerived*>> by_key;
            for (const auto& c : a.cases)
                if (g.friction_of(c) == fi && g.mixing_of(c) == mi)
                    by_key[seedless_key(c.case_id)].push_back(&c);
            bool bars = false;
            for (const auto& [key, cs] : by_key) {
                double sx = 0, sy = 0, syy = 0;
                for (const auto* c : cs) {
                    sx += x(*c);
                    sy += y(*c);
                }
                const double n = static_cast<double>(cs.size());
                for (const auto* c : cs) syy += (y(*c) - sy / n) * (y(*c) - sy / n);
                const double sd = cs.size() > 1 ? std::sqrt(syy / (n - 1)) : 0.0;
                s.x.push_back(sx / n);
                s.y.push_back(sy / n);
                s.y_lo.push_back(sy / n - sd);
                s.y_hi.push_back(sy / n + sd);
                bars = bars || cs.size() > 1;
            }
            if (!bars) {
                s.y_lo.clear();
                s.y_hi.clear();
            }
            if (s.x.empty()) continue;
            out.push_back(s);
        }
    if (!labels) return out;
    // legend entries: one per friction pair (circle) and one per mixing ratio (black)
    for (std::size_t fi = 0; fi < g.friction.size() && g.friction.size() > 1; ++fi) {
        PlotSeries s;
        s.rgb = palette[fi % 8];
        s.marker = Marker::circle;
        s.label = friction_label(g.friction[fi]);
        out.push_back(s);
    }
    for (std::size_t mi = 0; mi < g.mixing.size() && g.mixing.size() > 1; ++mi) {
        PlotSeries s;
        s.rgb = 0x000000;
        s.marker = markers[mi % 7];
        s.hollow = true;
        s.label = mixing_label(g.mixing[mi]);
        out.push_back(s);
    }
    return out;
}

/// A note when the points are means over seeds with their sd as bars ("" when single seeds).
void note_seeds(PlotPanel& p) {
    for (const auto& s : p.series)
        if (!s.y_lo.empty()) {
            p.notes.push_back("points: mean over the seeds of a case, bars: their sd");
            return;
        }
}

PlotSeries fit_line(const calib::LawFit& l, double x_scale = 1.0) {
    PlotSeries s;
    s.marker = Marker::none;
    s.line = LineStyle::solid;
    s.rgb = 0x000000;
    s.line_width_pt = 1.0;
    if (!l.error.empty() || l.xs.empty()) return s;
    const double lo = *std::min_element(l.xs.begin(), l.xs.end());
    const double hi = *std::max_element(l.xs.begin(), l.xs.end());
    for (int k = 0; k <= 120; ++k) {
        const double x = lo * std::pow(hi / lo, k / 120.0);
        s.x.push_back(x * x_scale);
        s.y.push_back(l.fit(x));
    }
    s.label = "fit (below)";
    return s;
}

/// The fitted law written out with its symbols: "fit: y = c x^b, with b = b_k, c = c_k on segment
/// k", the segments, the exponents and prefactors with their bootstrap errors, the transitions.
std::vector<std::string> fit_notes(const calib::LawFit& l, const std::string& xname,
                                   const std::string& yname) {
    if (!l.error.empty()) return {"not fitted: " + l.error};
    const auto& f = l.fit;
    const std::size_t K = f.exponents.size();
    auto se = [](const std::vector<double>& v, std::size_t k) {
        return k < v.size() ? v[k] : std::numeric_limits<double>::quiet_NaN();
    };
    auto sub = [](const char* sym, std::size_t k) {
        return std::string("#fi") + sym + "#fr#d" + std::to_string(k + 1) + "#u";
    };
    // a power of x written as x^b: an x that ends in a power already ("...#u1/2#d") goes in
    // brackets
    const std::string xb = (xname.ends_with("#d") ? "[" + xname + "]" : xname) + "#u#fib#fr#d";
    std::vector<std::string> n;
    if (K == 1) {
        n.push_back("fit: " + yname + " = #fic#fr " + xb);
        n.push_back("#fib#fr = " + render::value_pm(f.exponents[0], se(f.exponents_se, 0)) +
                    ", #fic#fr = " + render::value_pm(f.prefactors[0], se(f.prefactors_se, 0)));
        return n;
    }
    // PLplot cannot subscript inside a superscript: the law is written with b and c, then
    // their values per segment k
    n.push_back("fit: " + yname + " = #fic#fr " + xb +
                ", with #fib#fr = " + "#fib#fr#dk#u, #fic#fr = #fic#fr#dk#u on segment #fik#fr");
    std::string segs = "segments: ";
    for (std::size_t k = 0; k < K; ++k) {
        std::string range;
        if (k == 0)
            range = xname + " < " + sub("x", 0);
        else if (k + 1 == K)
            range = xname + " > " + sub("x", k - 1);
        else
            range = sub("x", k - 1) + " – " + sub("x", k);
        segs += (k ? ", " : "") + std::string("#fik#fr = ") + std::to_string(k + 1) + ": " + range;
    }
    n.push_back(segs);
    std::string b, c;
    for (std::size_t k = 0; k < K; ++k) {
        b += (k ? ", " : "") + sub("b", k) + " = " +
             render::value_pm(f.exponents[k], se(f.exponents_se, k));
        if (k < f.prefactors.size())
            c += (k ? ", " : "") + sub("c", k) + " = " +
                 render::value_pm(f.prefactors[k], se(f.prefactors_se, k));
    }
    n.push_back(b);
    if (!c.empty()) n.push_back(c);
    std::string x;
    for (std::size_t k = 0; k < f.breaks.size(); ++k)
        x += (k ? ", " : "") + sub("x", k) + " = " +
             render::value_pm(f.breaks[k], se(f.breaks_se, k));
    n.push_back("transition" + std::string(f.breaks.size() > 1 ? "s " : " ") + x +
                " (± bootstrap s.e.)");
    return n;
}

/// Lube et al. (2004), axisymmetric collapses of quartz sand and other grains:
/// (R_inf - R_i)/R_i = 1.24 alpha for alpha < 1.7 and 1.6 alpha^(1/2) above (shared/reference/
/// anchors.md: as commonly quoted), over [lo, hi] of alpha = H_i/R_i.
PlotSeries lube_2004(double lo, double hi) {
    PlotSeries s;
    s.marker = Marker::none;
    s.line = LineStyle::dashed;
    s.rgb = 0x555555;
    s.line_width_pt = 0.9;
    for (int k = 0; k <= 120; ++k) {
        const double a = lo * std::pow(hi / lo, k / 120.0);
        s.x.push_back(a);
        s.y.push_back(a < 1.7 ? 1.24 * a : 1.6 * std::sqrt(a));
    }
    s.label = "Lube et al. (2004): 1.24#ga (#ga < 1.7), 1.6#ga#u1/2#d";
    return s;
}

const calib::LawFit* law(const calib::Analysis& a, const std::string& name) {
    for (const auto& l : a.laws)
        if (l.name == name) return &l;
    return nullptr;
}

struct Series {
    std::vector<double> t, r, ke;
    std::vector<std::vector<double>> P; ///< per pair type, over time
};

/// The time series of a case's run file; none when it is missing, InputError when damaged.
std::optional<Series> read_series(const std::string& file) {
    if (!fs::exists(file)) return std::nullopt;
    try {
        data::RunFileReader r(file);
        Series s;
        s.t = r.series("time_s");
        s.r = r.series("r_front_m");
        s.ke = r.series("ke_mean_J");
        const auto cf = r.series("contact_fraction");
        const std::size_t n = s.t.size();
        if (n && cf.size() % n == 0) {
            const std::size_t np = cf.size() / n;
            s.P.assign(np, std::vector<double>(n));
            for (std::size_t i = 0; i < n; ++i)
                for (std::size_t k = 0; k < np; ++k) s.P[k][i] = cf[i * np + k];
        }
        return s;
    } catch (const std::exception& e) {
        const std::string m = e.what(); // the run file's messages start with its name
        throw InputError("a damaged case run file: " +
                         (m.rfind(file, 0) == 0 ? m : file + ": " + m));
    }
}

/// The time series of a case: from its run file when present, else from the table's copy.
std::optional<Series> case_series(const calib::ResultsTable& t, const std::string& cases_dir,
                                  const std::string& id) {
    if (auto s = read_series(cases_dir + "/" + id + ".h5")) return s;
    const auto it = t.series.find(id);
    if (it == t.series.end() || it->second.time_s.empty()) return std::nullopt;
    const auto& ts = it->second;
    Series s;
    s.t = ts.time_s;
    s.r = ts.r_front_m;
    s.ke = ts.ke_mean_J;
    const std::size_t n = s.t.size(), np = ts.n_pairs;
    if (np && ts.contact_fraction.size() == n * np) {
        s.P.assign(np, std::vector<double>(n));
        for (std::size_t i = 0; i < n; ++i)
            for (std::size_t k = 0; k < np; ++k) s.P[k][i] = ts.contact_fraction[i * np + k];
    }
    return s;
}

struct FigureOpts {
    std::string table, out = "figures", cases_dir;
    std::vector<std::string> formats{"png", "pdf"};
    double beta = 2.0;
    double min_height_d = 0;
    std::string style = "auto"; ///< auto, one-column, two-column
};

int figures_main(const FigureOpts& o) {
    const calib::ResultsTable t = load_table(o.table);
    const std::string cases_dir =
        o.cases_dir.empty() ? (fs::path(o.table).parent_path() / "cases").string() : o.cases_dir;
    // a damaged case run file is refused before any work (a missing one is not: the table's
    // copy of its series stands in)
    for (const auto& r : t.rows) read_series(cases_dir + "/" + r.text("case_id") + ".h5");
    calib::AnalysisOptions ao;
    ao.beta = o.beta;
    ao.bootstrap = 100;
    ao.refit_beta = true;
    ao.min_height_d = o.min_height_d;
    const calib::Analysis a = run_analysis(t, ao);
    if (a.cases.empty()) throw InputError(o.table + ": no cases to plot");
    fs::create_directories(o.out);
    const Groups g = groups_of(a);
    std::vector<std::string> written;
    // --style: one column (3.4 in, panels stacked) or two (7 in, panels side by side); auto:
    // one column for single panels, two for figures of several
    auto save = [&](render::Figure f, const std::string& name) {
        const bool one = o.style == "one-column" || (o.style == "auto" && f.panels.size() == 1);
        f.style = one ? render::one_column_style() : render::two_column_style();
        if (one) f.columns = 1;
        if (f.columns >= 3) f.style.panel_aspect = 0.95; // narrow panels: room for the y title
        const auto w = render::save_figure(f, o.out + "/" + name, o.formats);
        written.insert(written.end(), w.begin(), w.end());
    };
    const std::string alpha = "#ga = #fiH#fr#di#u/#fiR#fr#di#u";
    const std::string alpha_eff = "#ga#deff#u";
    const std::string Rr_sym = "#fiR#fr#dr#u";
    const std::string Rr = Rr_sym + " = (#fiR#fr#d∞#u − #fiR#fr#di#u)/#fiR#fr#di#u";

    // (1) front radius and kinetic energy vs time for the heights of one friction and mixture
    {
        std::map<double, std::string> by_alpha; // alpha -> case id of the first group
        for (const auto& c : a.cases)
            if (g.friction_of(c) == 0 && g.mixing_of(c) == 0) by_alpha.emplace(c.alpha, c.case_id);
        PlotPanel pr, pe;
        pr.xlabel = pe.xlabel = "#fit#fr (s)";
        pr.ylabel = "#fir#fr#df#u(#fit#fr)/#fiR#fr#di#u";
        pe.logy = true;
        pr.title = "(a)";
        pe.title = "(b)";
        pe.ylabel = "#fiE#fr(#fit#fr) (#gmJ per grain)";
        std::size_t k = 0;
        for (const auto& [al, id] : by_alpha) {
            const auto s = case_series(t, cases_dir, id);
            if (!s) continue;
            double R_i = 1;
            for (const auto& r : t.rows)
                if (r.text("case_id") == id) R_i = r.get("R_i");
            PlotSeries a1, a2;
            a1.x = a2.x = s->t;
            for (double v : s->r) a1.y.push_back(v / R_i);
            for (double v : s->ke) a2.y.push_back(v * 1e6);
            // colour and marker shape per height (markers on every few samples)
            a1.marker = a2.marker = markers[k % 7];
            a1.marker_scale = a2.marker_scale = 0.7;
            a1.marker_every = a2.marker_every = std::max<int>(1, static_cast<int>(s->t.size() / 6));
            a1.line = a2.line = k < 8 ? LineStyle::solid : LineStyle::dashed;
            a1.rgb = a2.rgb = palette[k % 8];
            ++k;
            a1.label = "#ga = " + num(al, "%.3g");
            pr.series.push_back(a1);
            pe.series.push_back(a2);
        }
        if (!pr.series.empty()) {
            const auto& c0 = *std::find_if(a.cases.begin(), a.cases.end(), [&](const auto& c) {
                return g.friction_of(c) == 0 && g.mixing_of(c) == 0;
            });
            pr.title = "(a) " + friction_label(g.friction[0]) + ", " + mixing_label(c0.x_2);
            pe.legend = false;
            render::Figure f;
            f.panels = {pr, pe};
            f.columns = 2;
            save(f, "front_radius_energy");
        } else {
            std::fprintf(stderr,
                         "pilelab figures: no time series (no run files in %s, none in the "
                         "table): time-series figures skipped (--cases DIR)\n",
                         cases_dir.c_str());
        }
    }
    // (2) run-out vs alpha, one panel per mixing ratio
    {
        render::Figure f;
        f.columns = std::min<int>(3, static_cast<int>(g.mixing.size()));
        for (std::size_t mi = 0; mi < g.mixing.size(); ++mi) {
            PlotPanel p;
            p.logx = p.logy = true;
            p.xlabel = alpha;
            p.ylabel = Rr;
            p.title = "(" + std::string(1, static_cast<char>('a' + mi)) + ") " +
                      mixing_label(g.mixing[mi]);
            for (std::size_t fi = 0; fi < g.friction.size(); ++fi) {
                PlotSeries s;
                s.rgb = palette[fi % 8];
                s.marker = markers[mi % 7];
                s.line = LineStyle::dotted;
                s.line_width_pt = 0.6;
                s.label = friction_label(g.friction[fi]);
                std::vector<std::pair<double, double>> pts;
                for (const auto& c : a.cases)
                    if (g.friction_of(c) == fi && g.mixing_of(c) == mi)
                        pts.emplace_back(c.alpha, c.Rr);
                std::sort(pts.begin(), pts.end());
                for (auto [x, y] : pts) {
                    s.x.push_back(x);
                    s.y.push_back(y);
                }
                if (!s.x.empty()) p.series.push_back(s);
            }
            double lo = 1e300, hi = 0;
            for (const auto& s : p.series)
                for (double x : s.x) lo = std::min(lo, x), hi = std::max(hi, x);
            if (hi > lo && lo > 0) p.series.push_back(lube_2004(lo, hi));
            p.legend = mi == 0;
            p.y_name = Rr_sym;
            f.panels.push_back(p);
        }
        save(f, "runout_vs_alpha");
    }
    // (3) run-out vs alpha_eff, all cases and the fitted law
    if (const auto* l = law(a, "Rr_vs_alpha_eff")) {
        PlotPanel p;
        p.logx = p.logy = true;
        p.xlabel =
            alpha_eff + " = #ga(#gm#dw#u + #gb#gm#dp#u)#u−1/2#d  (#gb = " + num(o.beta) + ")";
        p.ylabel = Rr;
        p.series = case_points(
            a, g, [](const calib::CaseDerived& c) { return c.alpha_eff; },
            [](const calib::CaseDerived& c) { return c.Rr; }, true);
        p.series.push_back(fit_line(*l));
        p.notes = fit_notes(*l, alpha_eff, Rr_sym);
        note_seeds(p);
        p.y_name = Rr_sym;
        render::Figure f;
        f.panels = {p};
        save(f, "runout_vs_alpha_eff");
    }
    // (4) deposit height vs alpha (two transitions)
    if (const auto* l = law(a, "Hratio_vs_alpha")) {
        PlotPanel p;
        p.logx = p.logy = true;
        p.xlabel = alpha;
        p.ylabel = "#fiH#fr#d∞#u/#fiR#fr#di#u";
        p.series = case_points(
            a, g, [](const calib::CaseDerived& c) { return c.alpha; },
            [](const calib::CaseDerived& c) { return c.H_ratio; }, true);
        p.series.push_back(fit_line(*l));
        p.notes = fit_notes(*l, "#ga", "#fiH#fr#d∞#u/#fiR#fr#di#u");
        note_seeds(p);
        render::Figure f;
        f.panels = {p};
        save(f, "deposit_height_vs_alpha");
    }
    // (5) cone volume and its ratio to the initial volume vs alpha_eff
    {
        PlotPanel pv, pr;
        pv.logx = pv.logy = pr.logx = pr.logy = true;
        pv.xlabel = pr.xlabel = alpha_eff;
        pv.ylabel = "#fiV#fr#dcone#u (cm#u3#d)";
        pr.ylabel = "#fiV#fr#dcone#u/#fiV#fr#dinit#u";
        pv.title = "(a)";
        pr.title = "(b)";
        std::vector<double> vol;
        for (const auto& r : t.rows) vol.push_back(r.get("V_cone") * 1e6);
        calib::Analysis av = a; // V_cone itself in the x/y slots of a copy
        for (std::size_t i = 0; i < av.cases.size() && i < vol.size(); ++i)
            av.cases[i].H_ratio = vol[i];
        pv.series = case_points(
            av, g, [](const calib::CaseDerived& c) { return c.alpha_eff; },
            [](const calib::CaseDerived& c) { return c.H_ratio; }, true);
        pr.series = case_points(
            a, g, [](const calib::CaseDerived& c) { return c.alpha_eff; },
            [](const calib::CaseDerived& c) { return c.V_ratio; }, false);
        if (const auto* l = law(a, "Vratio_vs_alpha_eff")) {
            pr.series.push_back(fit_line(*l));
            pr.notes = fit_notes(*l, alpha_eff, "#fiV#fr#dcone#u/#fiV#fr#dinit#u");
        }
        note_seeds(pv);
        note_seeds(pr);
        render::Figure f;
        f.panels = {pv, pr};
        f.columns = 2;
        save(f, "cone_volume_vs_alpha_eff");
    }
    // (6) times of peak energy and of the halt vs alpha_eff^0.5
    {
        PlotPanel pm, pf;
        pm.logx = pm.logy = pf.logx = pf.logy = true;
        pm.xlabel = pf.xlabel = "(" + alpha_eff + ")#u1/2#d";
        pm.ylabel = "#fiT#fr#dmax#u = #fit#fr#dmax#u/(#fiR#fr#di#u/#fig#fr)#u1/2#d";
        pf.ylabel = "#fiT#fr#df#u = #fit#fr#df#u/(#fiR#fr#di#u/#fig#fr)#u1/2#d";
        pm.title = "(a)";
        pf.title = "(b)";
        pm.series = case_points(
            a, g, [](const calib::CaseDerived& c) { return std::sqrt(c.alpha_eff); },
            [](const calib::CaseDerived& c) { return c.T_max; }, true);
        pf.series = case_points(
            a, g, [](const calib::CaseDerived& c) { return std::sqrt(c.alpha_eff); },
            [](const calib::CaseDerived& c) { return c.T_f; }, false);
        if (const auto* l = law(a, "Tmax_vs_sqrt_alpha_eff")) {
            pm.series.push_back(fit_line(*l));
            pm.notes = fit_notes(*l, "(" + alpha_eff + ")#u1/2#d", "#fiT#fr#dmax#u");
        }
        if (const auto* l = law(a, "Tf_vs_sqrt_alpha_eff")) {
            pf.series.push_back(fit_line(*l));
            pf.notes = fit_notes(*l, "(" + alpha_eff + ")#u1/2#d", "#fiT#fr#df#u");
        }
        note_seeds(pm);
        note_seeds(pf);
        render::Figure f;
        f.panels = {pm, pf};
        f.columns = 2;
        save(f, "times_vs_alpha_eff");
    }
    // (7) contact-type fractions P_ij(t) with the well-mixed theory, one panel per mixture
    {
        render::Figure f;
        f.columns = std::min<int>(3, static_cast<int>(g.mixing.size()));
        std::size_t panel = 0;
        for (std::size_t mi = 0; mi < g.mixing.size(); ++mi) {
            // the tallest column of the first friction pair with this mixing ratio
            const calib::CaseDerived* pick = nullptr;
            for (const auto& c : a.cases)
                if (g.mixing_of(c) == mi && g.friction_of(c) == 0 && !c.P_theory.empty() &&
                    (!pick || c.alpha > pick->alpha))
                    pick = &c;
            if (!pick) continue;
            const auto s = case_series(t, cases_dir, pick->case_id);
            if (!s || s->P.size() != pick->P_theory.size()) continue;
            PlotPanel p;
            p.xlabel = "#fit#fr (s)";
            p.ylabel = "#fiP#fr#dij#u";
            p.ymin = 0;
            p.ymax = 1;
            p.title = "(" + std::string(1, static_cast<char>('a' + panel++)) + ") " +
                      mixing_label(g.mixing[mi]) + ", #ga = " + num(pick->alpha, "%.3g");
            const char* names[] = {"#fiP#fr#d11#u", "#fiP#fr#d12#u", "#fiP#fr#d22#u"};
            for (std::size_t k = 0; k < s->P.size(); ++k) {
                PlotSeries m;
                m.x = s->t;
                m.y = s->P[k];
                m.marker = Marker::none;
                m.line = LineStyle::solid;
                m.rgb = palette[k % 8];
                m.label = k < 3 ? names[k] : "#fiP#fr";
                // drop samples without contacts (before the column touches, or airborne grains)
                std::vector<double> xs, ys;
                for (std::size_t i = 0; i < m.x.size(); ++i)
                    if (m.y[i] > 0 || k > 0) {
                        xs.push_back(m.x[i]);
                        ys.push_back(m.y[i]);
                    }
                m.x = xs;
                m.y = ys;
                p.series.push_back(m);
                PlotSeries th;
                th.x = {s->t.front(), s->t.back()};
                th.y = {pick->P_theory[k], pick->P_theory[k]};
                th.marker = Marker::none;
                th.line = LineStyle::dashed;
                th.rgb = palette[k % 8];
                th.line_width_pt = 0.8;
                p.series.push_back(th);
            }
            PlotSeries key;
            key.marker = Marker::none;
            key.line = LineStyle::dashed;
            key.rgb = 0x000000;
            key.line_width_pt = 0.8;
            key.label = "theory (2 − #gd#dij#u) #fix#d#fri#u#fix#d#frj#u";
            p.series.push_back(key);
            p.legend = panel == 1;
            f.panels.push_back(p);
        }
        if (!f.panels.empty()) save(f, "contact_types");
    }
    // (8) the beta refit: collapse rms vs beta
    if (!a.beta.profile_beta.empty()) {
        PlotPanel p;
        p.logx = true;
        p.xlabel = "#gb";
        p.ylabel = "rms log residual of #fiR#fr#dr#u(#ga#deff#u)";
        PlotSeries s;
        s.x = a.beta.profile_beta;
        s.y = a.beta.profile_rms;
        s.marker = Marker::circle;
        s.marker_scale = 0.6;
        s.line = LineStyle::solid;
        s.rgb = palette[0];
        p.series.push_back(s);
        if (std::isfinite(a.beta.beta))
            p.notes = {"best collapse at #gb = " + render::value_pm(a.beta.beta, a.beta.se) +
                       " (bootstrap s.e.)"};
        p.legend = false;
        render::Figure f;
        f.panels = {p};
        save(f, "beta_refit");
    }
    for (const auto& w : written) std::cout << w << "\n";
    std::fprintf(stderr, "pilelab figures: %zu files in %s\n", written.size(), o.out.c_str());
    return 0;
}

struct AnalyzeOpts {
    std::string table, out;
    double beta = 2.0;
    int bootstrap = 200;
    std::uint64_t seed = 1;
    bool json = false;
    double min_height_d = 0;
};

int analyze_main(const AnalyzeOpts& o) {
    const calib::ResultsTable t = load_table(o.table);
    calib::AnalysisOptions ao;
    ao.beta = o.beta;
    ao.bootstrap = o.bootstrap;
    ao.seed = o.seed;
    ao.min_height_d = o.min_height_d;
    const calib::Analysis a = run_analysis(t, ao);
    const std::string dir = o.out.empty() ? fs::path(o.table).parent_path().string() : o.out;
    const std::string d = dir.empty() ? "." : dir;
    fs::create_directories(d);
    calib::write_analysis_csv(d + "/analysis.csv", a);
    calib::write_cases_csv(d + "/analysis_cases.csv", a);
    data::write_text_atomic(d + "/analysis.json", calib::analysis_json(a) + "\n");
    const bool h5 = data::is_hdf5(o.table);
    if (h5) calib::write_analysis_h5(o.table, a);
    if (o.json)
        std::cout << calib::analysis_json(a) << "\n";
    else
        std::cout << calib::analysis_text(a);
    std::fprintf(stderr,
                 "pilelab analyze: wrote %s/analysis.csv, analysis_cases.csv, analysis.json%s\n",
                 d.c_str(), h5 ? (" and /analysis in " + o.table).c_str() : "");
    return 0;
}

} // namespace

void add_analysis_commands(CLI::App& app, Globals& g) {
    auto* an = app.add_subcommand(
        "analyze",
        "Fit the paper's scaling laws to a sweep's results table (physics.md 4).\n"
        "  pilelab analyze DIR/results.h5            table on screen, files beside the table\n"
        "  pilelab analyze results.csv --json --beta 2 --bootstrap 500\n"
        "For each case alpha_eff = alpha (mu_w + beta mu_p)^-1/2 from the mixture theory; fits\n"
        "piecewise power laws with fitted transitions and bootstrap errors: Rr and V_cone/V_init\n"
        "vs alpha_eff (one transition), H_inf/R_i vs alpha (two), T_max and T_f vs alpha_eff^0.5;\n"
        "refits beta by the best collapse of all cases onto one Rr(alpha_eff) law; tests the\n"
        "phi_i^0.5 correction; compares P_ij with (2 - d_ij) x_i x_j. Writes analysis.csv,\n"
        "analysis_cases.csv, analysis.json and (for .h5 tables) the /analysis group.");
    auto ao = std::make_shared<AnalyzeOpts>();
    an->add_option("table", ao->table,
                   "results table (results.h5 or results.csv) or its sweep folder")
        ->required();
    an->add_option("-o,--output", ao->out, "folder for the analysis files (default: the table's)");
    an->add_option("--beta", ao->beta, "beta of alpha_eff for the laws")
        ->capture_default_str()
        ->check(finite_in(1e-12, 1e6));
    an->add_option("--bootstrap", ao->bootstrap, "bootstrap resamples (0 = no uncertainties)")
        ->capture_default_str()
        ->check(whole_in(0, 1000000, "a number of resamples"));
    an->add_option("--seed", ao->seed, "bootstrap seed")->capture_default_str();
    an->add_flag("--json", ao->json, "print one JSON object instead of the table");
    an->add_option("--min-height-d", ao->min_height_d,
                   "leave out columns lower than this many grain diameters (H_i/d_mean)")
        ->capture_default_str()
        ->check(finite_in(0));
    an->callback([&g, ao] {
        apply_threads(g);
        ao->table = table_path(ao->table);
        g.exit_code = analyze_main(*ao);
    });

    auto* fg = app.add_subcommand(
        "figures",
        "Journal-style figures of a sweep (PNG at 300 dpi and PDF, PLplot; --style one-column\n"
        "or two-column sets the printed width, 3.4 or 7 in, text 8-9 pt at that size).\n"
        "  pilelab figures DIR/results.h5 -o figs/ [--format png,pdf,svg]\n"
        "front_radius_energy, runout_vs_alpha, runout_vs_alpha_eff, deposit_height_vs_alpha,\n"
        "cone_volume_vs_alpha_eff, times_vs_alpha_eff, contact_types (P_ij(t) with the theory),\n"
        "beta_refit. Colour = friction pair, marker = mixing ratio. Time series come from the\n"
        "case run files in DIR/cases (--cases to point elsewhere).");
    auto fo = std::make_shared<FigureOpts>();
    fg->add_option("table", fo->table,
                   "results table (results.h5 or results.csv) or its sweep folder")
        ->required();
    fg->add_option("-o,--output", fo->out, "output folder")->capture_default_str();
    fg->add_option("--cases", fo->cases_dir, "folder of the case run files (default: DIR/cases)");
    fg->add_option("--beta", fo->beta, "beta of alpha_eff")
        ->capture_default_str()
        ->check(finite_in(1e-12, 1e6));
    fg->add_option("--min-height-d", fo->min_height_d,
                   "leave out columns lower than this many grain diameters (H_i/d_mean)")
        ->capture_default_str()
        ->check(finite_in(0));
    fg->add_option("--format", fo->formats, "png, pdf, svg")->delimiter(',')->capture_default_str();
    fg->add_option("--style", fo->style,
                   "one-column (3.4 in wide, panels stacked), two-column (7 in) or auto (one "
                   "column for single panels)")
        ->capture_default_str();
    fg->callback([&g, fo] {
        apply_threads(g);
        fo->table = table_path(fo->table);
        for (const auto& f : fo->formats)
            if (f != "png" && f != "pdf" && f != "svg")
                throw InputError("--format " + f + ": expected png, pdf or svg");
        if (fo->style != "auto" && fo->style != "one-column" && fo->style != "two-column")
            throw InputError("--style " + fo->style + ": expected one-column, two-column or auto");
        g.exit_code = figures_main(*fo);
    });
}

} // namespace pilelab::apps

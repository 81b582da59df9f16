// SPDX-License-Identifier: MIT
#include "render/plots.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <stdexcept>

#include <plplot/plstream.h>

namespace pilelab::render {
namespace {

constexpr int scratch = 15;             // colour-map-0 index used for series colours
constexpr double mm_per_pt = 25.4 / 72; // 1 pt in mm

struct Range {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -std::numeric_limits<double>::infinity();
    void add(double v) {
        if (!std::isfinite(v)) return;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    bool ok() const { return lo <= hi; }
};

double tr(double v, bool log) {
    return log ? (v > 0 ? std::log10(v) : std::numeric_limits<double>::quiet_NaN()) : v;
}

/// Axis limits in plot coordinates (log10 for log axes), padded; error bar ends count.
void limits(const PlotPanel& p, bool x, double& lo, double& hi) {
    Range r;
    const bool log = x ? p.logx : p.logy;
    for (const auto& s : p.series) {
        for (double v : x ? s.x : s.y) r.add(tr(v, log));
        if (!x) {
            for (double v : s.y_lo) r.add(tr(v, log));
            for (double v : s.y_hi) r.add(tr(v, log));
        }
    }
    const double given_lo = x ? p.xmin : p.ymin, given_hi = x ? p.xmax : p.ymax;
    if (!r.ok()) {
        r.lo = 0;
        r.hi = 1;
    }
    if (r.hi - r.lo < 1e-12) {
        r.lo -= log ? 0.5 : std::max(0.5 * std::abs(r.lo), 0.5);
        r.hi += log ? 0.5 : std::max(0.5 * std::abs(r.hi), 0.5);
    }
    const double pad = 0.06 * (r.hi - r.lo);
    lo = r.lo - pad;
    hi = r.hi + pad;
    if (std::isfinite(given_lo)) lo = tr(given_lo, log);
    if (std::isfinite(given_hi)) hi = tr(given_hi, log);
}

const char* glyph(Marker m, bool hollow) {
    switch (m) {
    case Marker::circle:
        return hollow ? "○" : "●";
    case Marker::square:
        return hollow ? "□" : "■";
    case Marker::triangle:
        return hollow ? "△" : "▲";
    case Marker::diamond:
        return hollow ? "◇" : "◆";
    case Marker::triangle_down:
        return hollow ? "▽" : "▼";
    case Marker::cross:
        return "×";
    case Marker::plus:
        return "+";
    case Marker::none:
        return "";
    }
    return "";
}

/// PLplot line styles: 1 solid, 2 short dashes, 3 long dashes (dotted = 2 with short marks).
void set_line_style(plstream& pls, LineStyle l, double u) {
    switch (l) {
    case LineStyle::dashed: {
        const PLINT mark = static_cast<PLINT>(2000 * u), space = static_cast<PLINT>(1200 * u);
        pls.styl(1, &mark, &space);
        return;
    }
    case LineStyle::dotted: {
        const PLINT mark = static_cast<PLINT>(350 * u), space = static_cast<PLINT>(700 * u);
        pls.styl(1, &mark, &space);
        return;
    }
    case LineStyle::dash_dot: {
        const PLINT mark[2] = {static_cast<PLINT>(2000 * u), static_cast<PLINT>(350 * u)};
        const PLINT space[2] = {static_cast<PLINT>(800 * u), static_cast<PLINT>(800 * u)};
        pls.styl(2, mark, space);
        return;
    }
    default:
        pls.lsty(1);
    }
}

void set_colour(plstream& pls, std::uint32_t rgb) {
    pls.scol0(scratch, static_cast<int>((rgb >> 16) & 0xff), static_cast<int>((rgb >> 8) & 0xff),
              static_cast<int>(rgb & 0xff));
    pls.col0(scratch);
}

/// Visible width of PLplot text in character widths: escapes (#fi, #d, #ga, ...) take no room,
/// a UTF-8 character counts once, sub- and superscripts count 0.7.
double text_chars(const std::string& s) {
    double n = 0;
    int level = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '#' && i + 1 < s.size()) {
            const char c = s[i + 1];
            if (c == 'd') --level;
            if (c == 'u') ++level;
            i += (c == 'f' || c == 'g') ? 2 : 1;
            if (c == 'g') n += level ? 0.7 : 1.0; // a Greek letter
            continue;
        }
        if ((static_cast<unsigned char>(s[i]) & 0xC0) == 0x80) continue; // UTF-8 continuation
        n += level ? 0.7 : 1.0;
    }
    return n;
}

/// Estimated printed width of PLplot text at `pt` (mm): serif text averages about half an em
/// per character; the estimate errs wide (legend boxes are checked against the data with it).
double text_mm(const std::string& s, double pt) {
    return 0.56 * text_chars(s) * pt * mm_per_pt;
}

/// Drawing state of one page: `u` PLplot millimetres per printed millimetre (the cairo drivers
/// count 72 device units per inch, so a 300-dpi PNG page is 300/72 times larger in PLplot mm);
/// `text_u` the same for text: the driver gives Pango the size in points of 72 device units per
/// inch, and Pango lays text out at 96 per inch, so text comes out 4/3 larger than asked on
/// every cairo page (measured on the PDF: tests/render/test_plots.cpp reads the sizes back).
struct Page {
    plstream& pls;
    const FigureStyle& st;
    double u = 1, text_u = 1;
    double w_mm = 0, h_mm = 0; ///< printed page size
    FigureLayout* lay = nullptr;

    void size(double pt) const { pls.schr(pt * mm_per_pt * text_u, 1.0); }
    void note_text(const std::string& t, double pt, const char* role) const {
        if (lay) lay->texts.push_back({t, pt, role});
    }
    void mtex(const char* side, double disp_mm, double pos, double just, const std::string& t,
              double pt, const char* role) const {
        size(pt);
        pls.mtex(side, disp_mm * u / (pt * mm_per_pt * text_u), pos, just, t.c_str());
        note_text(t, pt, role);
    }
    /// Sets the viewport to a box in printed mm (origin lower left).
    void viewport(const Box& b) const {
        pls.vpor(b.x0 / w_mm, b.x1 / w_mm, b.y0 / h_mm, b.y1 / h_mm);
    }
};

/// The tick labels of an axis: position along the axis (0..1) and PLplot text.
struct Tick {
    double f;
    std::string text;
};

/// Plain-number labels on a log axis (log10 limits lo..hi): decades, and 2 and 5 (and 3 on
/// short axes) between them when the axis spans few decades.
std::vector<Tick> log_ticks(double lo, double hi) {
    const double span = hi - lo;
    std::vector<double> mult = {1};
    if (span < 2.5) mult = {1, 2, 5};
    if (span < 1.2) mult = {1, 2, 3, 5};
    if (span < 0.6) mult = {1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9};
    const int every = std::max(1, static_cast<int>(std::ceil(span / 6.0)));
    std::vector<Tick> out;
    for (int k = static_cast<int>(std::floor(lo)) - 1; k <= static_cast<int>(std::ceil(hi)); ++k)
        for (double m : mult) {
            if (m == 1 && every > 1 && k % every != 0) continue;
            const double v = m * std::pow(10.0, k), lv = std::log10(v);
            if (lv < lo || lv > hi) continue;
            char b[48];
            if (k >= -3 && k <= 3 && span <= 4)
                std::snprintf(b, sizeof b, "%g", v);
            else if (m == 1)
                std::snprintf(b, sizeof b, "10#u%s%d#d", k < 0 ? "−" : "", std::abs(k));
            else
                std::snprintf(b, sizeof b, "%g×10#u%s%d#d", m, k < 0 ? "−" : "", std::abs(k));
            out.push_back({(lv - lo) / span, b});
        }
    return out;
}

/// A round step giving about five intervals over span.
double nice_step(double span) {
    const double raw = span / 5.0, mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double f = raw / mag;
    return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
}

std::vector<Tick> linear_ticks(double lo, double hi, double step) {
    std::vector<Tick> out;
    for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step)
        out.push_back(
            {(v - lo) / (hi - lo), plot_number(std::abs(v) < 1e-9 * step ? 0.0 : v, "%g")});
    return out;
}

/// The limits, ticks and points of a panel in world (plot) coordinates.
struct PanelGeometry {
    double xlo = 0, xhi = 1, ylo = 0, yhi = 1;
    double xstep = 0, ystep = 0;
    std::vector<Tick> xt, yt;
};

PanelGeometry geometry(const PlotPanel& p) {
    PanelGeometry g;
    limits(p, true, g.xlo, g.xhi);
    limits(p, false, g.ylo, g.yhi);
    g.xstep = p.logx ? 0 : nice_step(g.xhi - g.xlo);
    g.ystep = p.logy ? 0 : nice_step(g.yhi - g.ylo);
    g.xt = p.logx ? log_ticks(g.xlo, g.xhi) : linear_ticks(g.xlo, g.xhi, g.xstep);
    g.yt = p.logy ? log_ticks(g.ylo, g.yhi) : linear_ticks(g.ylo, g.yhi, g.ystep);
    return g;
}

/// Where the points of the panel's series land on the page (mm) for axes box `ax`: markers,
/// line vertices and points along the segments every ~0.7 mm (a legend must not cross a line).
std::vector<std::pair<double, double>> page_points(const PlotPanel& p, const PanelGeometry& g,
                                                   const Box& ax) {
    std::vector<std::pair<double, double>> out;
    auto to_mm = [&](double a, double b) {
        return std::make_pair(ax.x0 + (a - g.xlo) / (g.xhi - g.xlo) * (ax.x1 - ax.x0),
                              ax.y0 + (b - g.ylo) / (g.yhi - g.ylo) * (ax.y1 - ax.y0));
    };
    for (const auto& s : p.series) {
        bool have_prev = false;
        std::pair<double, double> prev;
        for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
            const double a = tr(s.x[i], p.logx);
            double b = tr(s.y[i], p.logy);
            if (!std::isfinite(b) && p.logy && std::isfinite(s.y[i])) b = g.ylo; // at the edge
            if (!std::isfinite(a) || !std::isfinite(b)) {
                have_prev = false;
                continue;
            }
            const auto q = to_mm(a, b);
            if (s.line != LineStyle::none && have_prev) {
                const double len = std::hypot(q.first - prev.first, q.second - prev.second);
                const int n = static_cast<int>(len / 0.7);
                for (int k = 1; k < n; ++k) {
                    const double t = static_cast<double>(k) / n;
                    out.emplace_back(prev.first + t * (q.first - prev.first),
                                     prev.second + t * (q.second - prev.second));
                }
            }
            out.push_back(q);
            prev = q;
            have_prev = s.line != LineStyle::none;
            if (i < s.y_lo.size() && i < s.y_hi.size()) // error bars are data too
                for (double e : {s.y_lo[i], s.y_hi[i]}) {
                    const double be = tr(e, p.logy);
                    if (std::isfinite(be)) out.push_back(to_mm(a, be));
                }
        }
    }
    return out;
}

std::vector<const PlotSeries*> legend_items(const PlotPanel& p) {
    std::vector<const PlotSeries*> items;
    if (!p.legend) return items;
    for (const auto& s : p.series)
        if (!s.label.empty()) items.push_back(&s);
    return items;
}

constexpr double legend_sample_mm = 6.0; ///< room for the line/marker sample of an entry

double legend_row_mm(const FigureStyle& st) {
    return 1.5 * st.small_pt * mm_per_pt; // room for a subscript above a superscript
}
double legend_width_mm(const std::vector<const PlotSeries*>& items, const FigureStyle& st) {
    double w = 0;
    for (const auto* s : items) w = std::max(w, text_mm(s->label, st.small_pt));
    return w + legend_sample_mm + 1.5 + 2.0; // sample, gap, padding
}
double legend_height_mm(const std::vector<const PlotSeries*>& items, const FigureStyle& st) {
    return static_cast<double>(items.size()) * legend_row_mm(st) + 1.5;
}

/// Margins (mm) around the axes of a panel: room for tick labels and titles.
struct Margins {
    double left, right, bottom, top;
};

Margins margins(const PlotPanel& p, const PanelGeometry& g, const FigureStyle& st) {
    double ywide = 0;
    for (const auto& t : g.yt) ywide = std::max(ywide, text_mm(t.text, st.small_pt));
    Margins m;
    m.left = 1.2 + ywide + 1.8 + (p.ylabel.empty() ? 0 : 1.45 * st.font_pt * mm_per_pt) + 0.6;
    m.bottom = 1.0 + (p.xlabel.empty() ? 0 : 1.3 * st.font_pt * mm_per_pt) + 1.0 +
               1.2 * st.small_pt * mm_per_pt + 1.2;
    m.top = p.title.empty() ? 2.5 : 2.0 + 1.3 * st.font_pt * mm_per_pt;
    m.right = 2.5;
    return m;
}

/// Points a log y axis cannot show (finite y <= 0 at a finite x).
int off_axis_points(const PlotPanel& p) {
    int n = 0;
    if (!p.logy) return 0;
    for (const auto& s : p.series)
        if (s.marker != Marker::none)
            for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
                n += std::isfinite(tr(s.x[i], p.logx)) && std::isfinite(s.y[i]) && s.y[i] <= 0;
    return n;
}

/// The notes of a panel as drawn: the caller's, and the count of points off a log axis.
std::vector<std::string> panel_notes(const PlotPanel& p) {
    std::vector<std::string> notes = p.notes;
    if (const int n = off_axis_points(p); n > 0) {
        char b[200];
        std::snprintf(b, sizeof b, "%s ≤ 0: %d point%s, open, on the axis", p.y_name.c_str(), n,
                      n == 1 ? "" : "s");
        notes.emplace_back(b);
    }
    return notes;
}

double notes_height_mm(const PlotPanel& p, const FigureStyle& st) {
    const std::size_t n = panel_notes(p).size();
    return n == 0 ? 0.0 : static_cast<double>(n) * legend_row_mm(st) + 2.0;
}

/// Draws a marker glyph at world (x, y).
void marker_at(const Page& pg, const PlotSeries& s, double x, double y, bool hollow) {
    pg.size(0.9 * pg.st.font_pt * s.marker_scale);
    pg.pls.string(1, &x, &y, glyph(s.marker, hollow));
}

int draw_series(const Page& pg, const PlotPanel& p, const PanelGeometry& g, const PlotSeries& s) {
    plstream& pls = pg.pls;
    std::vector<double> x, y, ex, elo, ehi, off_x;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        const double a = tr(s.x[i], p.logx), b = tr(s.y[i], p.logy);
        if (!std::isfinite(a)) continue;
        if (!std::isfinite(b)) {
            if (p.logy && std::isfinite(s.y[i])) off_x.push_back(a); // y <= 0 on a log axis
            continue;
        }
        x.push_back(a);
        y.push_back(b);
        if (i < s.y_lo.size() && i < s.y_hi.size()) {
            double lo = tr(s.y_lo[i], p.logy), hi = tr(s.y_hi[i], p.logy);
            if (!std::isfinite(lo)) lo = g.ylo; // a bar reaching 0 on a log axis: to the edge
            if (std::isfinite(hi)) {
                ex.push_back(a);
                elo.push_back(lo);
                ehi.push_back(hi);
            }
        }
    }
    set_colour(pls, s.rgb);
    if (!ex.empty()) {
        pls.width(0.6 * pg.u);
        pls.lsty(1);
        pls.smin(1.0 * pg.u, 1.0); // error bar caps
        pls.erry(static_cast<PLINT>(ex.size()), ex.data(), elo.data(), ehi.data());
        pls.smin(0.8 * pg.u, 1.0);
    }
    if (s.line != LineStyle::none && x.size() > 1) {
        pls.width(s.line_width_pt * pg.u);
        set_line_style(pls, s.line, pg.u);
        pls.line(static_cast<int>(x.size()), x.data(), y.data());
        pls.lsty(1);
    }
    if (s.marker != Marker::none) {
        const std::size_t every = static_cast<std::size_t>(std::max(1, s.marker_every));
        for (std::size_t i = 0; i < x.size(); i += every) marker_at(pg, s, x[i], y[i], s.hollow);
        // points a log axis cannot show: open markers sitting on the lower edge
        const double edge = g.ylo + 0.012 * (g.yhi - g.ylo);
        for (double a : off_x) marker_at(pg, s, a, edge, true);
    }
    return static_cast<int>(off_x.size());
}

/// Draws the legend with its top-left corner at (x0, y0) mm.
void draw_legend(const Page& pg, const std::vector<const PlotSeries*>& items, const Box& box) {
    plstream& pls = pg.pls;
    pg.viewport(box);
    pls.wind(box.x0, box.x1, box.y0, box.y1); // world = page mm
    const double row = legend_row_mm(pg.st);
    double y = box.y1 - 0.75 - 0.5 * row;
    const double x0 = box.x0 + 1.0;
    for (const auto* s : items) {
        set_colour(pls, s->rgb);
        if (s->line != LineStyle::none) {
            pls.width(s->line_width_pt * pg.u);
            set_line_style(pls, s->line, pg.u);
            pls.join(x0, y, x0 + legend_sample_mm, y);
            pls.lsty(1);
        }
        if (s->marker != Marker::none) {
            double mx = x0 + 0.5 * legend_sample_mm, my = y;
            pg.size(0.9 * pg.st.font_pt * s->marker_scale);
            pls.string(1, &mx, &my, glyph(s->marker, s->hollow));
        }
        pls.col0(1);
        pg.size(pg.st.small_pt);
        pls.ptex(x0 + legend_sample_mm + 1.5, y, 1, 0, 0, s->label.c_str());
        pg.note_text(s->label, pg.st.small_pt, "legend");
        y -= row;
    }
}

/// Where the parts of a panel go. A panel's cell is `w` wide; from its top: the axes part
/// (w x aspect, axes and their labels), then a legend that fits nowhere else, then the notes.
struct PanelPlan {
    Box ax, legend, notes; ///< relative to the cell's top-left corner (y < 0)
    LegendPlace place = LegendPlace::upper_left;
    double height = 0; ///< cell height (mm)
};

PanelPlan plan_panel(const PlotPanel& p, const PanelGeometry& g, double w, const FigureStyle& st) {
    PanelPlan pl;
    const Margins m = margins(p, g, st);
    const double top_h = w * st.panel_aspect;
    pl.ax = Box{m.left, -top_h + m.bottom, w - m.right, -m.top};
    double below = top_h; // depth of the next free row under the axes part
    const auto items = legend_items(p);
    if (!items.empty()) {
        const double lw = legend_width_mm(items, st), lh = legend_height_mm(items, st);
        const Box& ax = pl.ax;
        const double inset = 1.2;
        auto corner = [&](LegendPlace c) {
            const bool left = c == LegendPlace::upper_left || c == LegendPlace::lower_left;
            const bool upper = c == LegendPlace::upper_left || c == LegendPlace::upper_right;
            const double x0 = left ? ax.x0 + inset : ax.x1 - inset - lw;
            const double y1 = upper ? ax.y1 - inset : ax.y0 + inset + lh;
            return Box{x0, y1 - lh, x0 + lw, y1};
        };
        const auto pts = page_points(p, g, ax);
        auto covered = [&](const Box& b) {
            if (b.x0 < ax.x0 || b.x1 > ax.x1 || b.y0 < ax.y0 || b.y1 > ax.y1) return 1 << 20;
            const Box grown{b.x0 - 1.5, b.y0 - 1.5, b.x1 + 1.5, b.y1 + 1.5}; // a visible gap
            int n = 0;
            for (const auto& q : pts) n += grown.contains(q.first, q.second);
            return n;
        };
        pl.place = p.legend_place;
        if (pl.place == LegendPlace::automatic) {
            pl.place = LegendPlace::outside;
            for (LegendPlace c : {LegendPlace::upper_left, LegendPlace::upper_right,
                                  LegendPlace::lower_right, LegendPlace::lower_left})
                if (covered(corner(c)) == 0) {
                    pl.place = c;
                    break;
                }
        }
        // outside: right of the axes if they keep 60 % of their width, else under the axes part
        const double ax_w = ax.x1 - ax.x0;
        if (pl.place == LegendPlace::outside && ax_w - lw - 2.5 >= 0.6 * ax_w) {
            pl.ax.x1 -= lw + 2.5;
            pl.legend = Box{pl.ax.x1 + 1.5, pl.ax.y1 - lh, pl.ax.x1 + 1.5 + lw, pl.ax.y1};
        } else if (pl.place == LegendPlace::outside) {
            pl.legend = Box{2.0, -below - lh, 2.0 + lw, -below};
            below += lh;
        } else {
            pl.legend = corner(pl.place);
        }
    }
    const double nh = notes_height_mm(p, st);
    if (nh > 0) pl.notes = Box{2.0, -below - nh, w - 0.5, -below};
    pl.height = below + nh;
    return pl;
}

Box shifted(const Box& b, double dx, double dy) {
    return b.x0 == b.x1 ? b : Box{b.x0 + dx, b.y0 + dy, b.x1 + dx, b.y1 + dy};
}

void draw_panel(const Page& pg, const PlotPanel& p, const Box& cell) {
    plstream& pls = pg.pls;
    const FigureStyle& st = pg.st;
    const PanelGeometry g = geometry(p);
    const PanelPlan plan = plan_panel(p, g, cell.x1 - cell.x0, st);
    const Box ax = shifted(plan.ax, cell.x0, cell.y1);
    const Box legend = shifted(plan.legend, cell.x0, cell.y1);
    const auto items = legend_items(p);

    pg.viewport(ax);
    pls.wind(g.xlo, g.xhi, g.ylo, g.yhi);
    pls.col0(1);
    pls.width(0.6 * pg.u);
    pls.lsty(1);
    pls.smaj(1.6 * pg.u, 1.0);
    pls.smin(0.8 * pg.u, 1.0);
    const std::string xo = std::string("bcst") + (p.logx ? "l" : "");
    const std::string yo = std::string("bcst") + (p.logy ? "l" : "");
    pls.box(xo.c_str(), g.xstep, 0, yo.c_str(), g.ystep, 0);
    // tick labels just outside the axes, axis titles clear of the widest label
    const double tick_gap = 1.2;
    for (const auto& t : g.xt)
        pg.mtex("b", tick_gap + 0.9 * st.small_pt * mm_per_pt, t.f, 0.5, t.text, st.small_pt,
                "tick");
    double ywide = 0;
    for (const auto& t : g.yt) {
        pg.mtex("lv", tick_gap + 0.35 * st.small_pt * mm_per_pt, t.f, 1.0, t.text, st.small_pt,
                "tick");
        ywide = std::max(ywide, text_mm(t.text, st.small_pt));
    }
    if (!p.xlabel.empty())
        pg.mtex("b", tick_gap + 1.2 * st.small_pt * mm_per_pt + 1.0 + 0.95 * st.font_pt * mm_per_pt,
                0.5, 0.5, p.xlabel, st.font_pt, "xlabel");
    if (!p.ylabel.empty())
        pg.mtex("l", tick_gap + ywide + 1.8 + 0.75 * st.font_pt * mm_per_pt, 0.5, 0.5, p.ylabel,
                st.font_pt, "ylabel");
    if (!p.title.empty())
        pg.mtex("t", 1.2 + 0.3 * st.font_pt * mm_per_pt, 0.0, 0.0, p.title, st.font_pt, "title");
    int off_axis = 0;
    for (const auto& s : p.series) off_axis += draw_series(pg, p, g, s);
    pls.lsty(1);

    // notes: a block under the axes, the width of the panel
    const std::vector<std::string> notes = panel_notes(p);
    const Box notes_box = shifted(plan.notes, cell.x0, cell.y1);
    if (!notes.empty()) {
        const double row = legend_row_mm(st);
        pg.viewport(notes_box);
        pls.wind(notes_box.x0, notes_box.x1, notes_box.y0, notes_box.y1);
        pls.col0(1);
        pg.size(st.small_pt);
        double y = notes_box.y1 - 0.75 - 0.5 * row;
        for (const auto& n : notes) {
            pls.ptex(notes_box.x0, y, 1, 0, 0, n.c_str());
            pg.note_text(n, st.small_pt, "note");
            y -= row;
        }
    }
    if (!items.empty()) draw_legend(pg, items, legend);
    if (pg.lay) {
        FigureLayout::PanelLayout pl;
        pl.axes = ax;
        pl.legend = legend;
        pl.notes = notes_box;
        pl.points = page_points(p, g, ax);
        pl.off_axis = off_axis;
        pg.lay->panels.push_back(std::move(pl));
    }
}

// ---- PNG chunks (pHYs)

std::uint32_t crc32(const unsigned char* p, std::size_t n, std::uint32_t c = 0xffffffffu) {
    static const auto table = [] {
        std::array<std::uint32_t, 256> t{};
        for (std::uint32_t i = 0; i < 256; ++i) {
            std::uint32_t v = i;
            for (int k = 0; k < 8; ++k) v = (v & 1) ? 0xedb88320u ^ (v >> 1) : v >> 1;
            t[i] = v;
        }
        return t;
    }();
    for (std::size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xff] ^ (c >> 8);
    return c;
}

std::uint32_t be32(const unsigned char* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
           std::uint32_t{p[3]};
}
void put_be32(std::string& s, std::uint32_t v) {
    for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

constexpr unsigned char png_signature[8] = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};

std::string read_png(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (d.size() < 8 + 25 || std::memcmp(d.data(), png_signature, 8) != 0)
        throw std::runtime_error(path + ": not a PNG file");
    return d;
}

} // namespace

FigureStyle one_column_style() {
    FigureStyle s;
    s.width_in = 3.4;
    return s;
}
FigureStyle two_column_style() {
    FigureStyle s;
    s.width_in = 7.0;
    return s;
}

std::string plot_number(double v, const char* f) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    std::string t;
    for (const char* c = b; *c; ++c) {
        if (*c == '-')
            t += "−";
        else
            t.push_back(*c);
    }
    return t;
}

std::string value_pm(double v, double se, int digits) {
    if (!std::isfinite(v)) return "n/a";
    if (!(se > 0) || !std::isfinite(se)) {
        char f[16];
        std::snprintf(f, sizeof f, "%%.%dg", digits);
        return plot_number(v, f);
    }
    // one significant figure, two when the first is 1 or 2 (0.13, 0.25, but 0.4)
    int e = static_cast<int>(std::floor(std::log10(se)));
    if (se / std::pow(10.0, e) < 3) --e;
    const double scale = std::pow(10.0, e);
    const double se_r = std::round(se / scale) * scale;
    const double v_r = std::round(v / scale) * scale;
    const int mag = v_r != 0 ? static_cast<int>(std::floor(std::log10(std::abs(v_r)))) : e;
    if (mag >= 4 || mag < -3) { // (a ± b)×10^k with a, b to the same decimals
        const int k = mag;
        const int dec = std::max(0, k - e);
        char f[24];
        std::snprintf(f, sizeof f, "%%.%df", dec);
        const double p = std::pow(10.0, k);
        std::string out = "(";
        out += plot_number(v_r / p, f);
        out += " ± ";
        out += plot_number(se_r / p, f);
        out += ")×10#u";
        out += plot_number(k, "%.0f");
        out += "#d";
        return out;
    }
    const int dec = std::max(0, -e);
    char f[24];
    std::snprintf(f, sizeof f, "%%.%df", dec);
    return plot_number(v_r, f) + " ± " + plot_number(se_r, f);
}

void set_png_dpi(const std::string& path, double dpi) {
    const std::string d = read_png(path);
    const auto* u = reinterpret_cast<const unsigned char*>(d.data());
    std::string out(d.data(), 8);
    std::size_t at = 8;
    bool written = false;
    std::string phys; // length, type, data, crc
    {
        std::string body = "pHYs";
        const auto ppm = static_cast<std::uint32_t>(std::lround(dpi / 0.0254));
        put_be32(body, ppm);
        put_be32(body, ppm);
        body.push_back(1); // unit: metre
        put_be32(phys, 9);
        phys += body;
        put_be32(phys, crc32(reinterpret_cast<const unsigned char*>(body.data()), body.size()) ^
                           0xffffffffu);
    }
    while (at + 12 <= d.size()) {
        const std::uint32_t len = be32(u + at);
        if (at + 12 + len > d.size()) throw std::runtime_error(path + ": truncated PNG chunk");
        const std::string type = d.substr(at + 4, 4);
        const std::size_t next = at + 12 + len;
        if (type == "pHYs") { // replaced
            at = next;
            continue;
        }
        out.append(d, at, next - at);
        if (type == "IHDR" && !written) {
            out += phys;
            written = true;
        }
        at = next;
    }
    if (!written) throw std::runtime_error(path + ": PNG without IHDR");
    std::ofstream o(path, std::ios::binary | std::ios::trunc);
    o.write(out.data(), static_cast<std::streamsize>(out.size()));
    if (!o) throw std::runtime_error("cannot rewrite " + path);
}

double png_dpi(const std::string& path) {
    const std::string d = read_png(path);
    const auto* u = reinterpret_cast<const unsigned char*>(d.data());
    for (std::size_t at = 8; at + 12 <= d.size();) {
        const std::uint32_t len = be32(u + at);
        if (at + 12 + len > d.size()) break;
        if (d.compare(at + 4, 4, "pHYs") == 0 && len == 9) {
            const std::uint32_t crc = crc32(u + at + 4, 4 + len) ^ 0xffffffffu;
            if (crc != be32(u + at + 8 + len) || u[at + 16] != 1) return 0;
            return be32(u + at + 8) * 0.0254;
        }
        if (d.compare(at + 4, 4, "IDAT") == 0) break; // pHYs must come before the image data
        at += 12 + len;
    }
    return 0;
}

std::vector<std::string> save_figure(const Figure& f, const std::string& path,
                                     const std::vector<std::string>& formats,
                                     FigureLayout* layout) {
    if (f.panels.empty()) throw std::invalid_argument("save_figure: a figure without panels");
    const FigureStyle& st = f.style;
    const int cols = std::max(1, std::min<int>(f.columns, static_cast<int>(f.panels.size())));
    const int rows = (static_cast<int>(f.panels.size()) + cols - 1) / cols;
    const double w_mm = st.width_in * 25.4, panel_w = w_mm / cols;
    // row heights: the axes' cell plus the notes block of the row's tallest notes
    std::vector<double> row_h(static_cast<std::size_t>(rows), panel_w * st.panel_aspect);
    for (std::size_t k = 0; k < f.panels.size(); ++k) {
        double& h = row_h[k / static_cast<std::size_t>(cols)];
        h = std::max(h, plan_panel(f.panels[k], geometry(f.panels[k]), panel_w, st).height);
    }
    double h_mm = 0;
    for (double h : row_h) h_mm += h;

    std::vector<std::string> written;
    for (const auto& fmt : formats) {
        const std::string file = path + "." + fmt;
        const std::string dev = fmt == "png"   ? "pngcairo"
                                : fmt == "pdf" ? "pdfcairo"
                                : fmt == "svg" ? "svgcairo"
                                               : "";
        if (dev.empty()) throw std::invalid_argument("unknown figure format " + fmt);
        auto pls = std::make_unique<plstream>();
        pls->sdev(dev.c_str());
        pls->sfnam(file.c_str());
        const int dpi = fmt == "png" ? st.dpi : 72; // vector pages: 72 units per inch (pt)
        const int wpx = static_cast<int>(std::lround(w_mm / 25.4 * dpi));
        const int hpx = static_cast<int>(std::lround(h_mm / 25.4 * dpi));
        pls->spage(dpi, dpi, wpx, hpx, 0, 0);
        pls->scolbg(255, 255, 255);
        pls->scol0(1, 0, 0, 0);
        pls->sfont(PL_FCI_SERIF, PL_FCI_UPRIGHT, PL_FCI_MEDIUM);
        pls->init();
        pls->adv(0);
        pls->vpor(0, 1, 0, 1);
        PLFLT sx0 = 0, sx1 = 0, sy0 = 0, sy1 = 0;
        pls->gspa(sx0, sx1, sy0, sy1); // the page in PLplot mm
        FigureLayout lay;
        lay.width_mm = w_mm;
        lay.height_mm = h_mm;
        const double u = (sx1 - sx0) / w_mm;
        Page pg{*pls, st, u, u * 72.0 / 96.0, w_mm, h_mm, &lay};
        double top = h_mm;
        for (int r = 0; r < rows; ++r) {
            const double rh = row_h[static_cast<std::size_t>(r)];
            for (int c = 0; c < cols; ++c) {
                const std::size_t k = static_cast<std::size_t>(r * cols + c);
                if (k >= f.panels.size()) break;
                const Box cell{c * panel_w, top - rh, (c + 1) * panel_w, top};
                draw_panel(pg, f.panels[k], cell);
            }
            top -= rh;
        }
        pls.reset(); // plend1: closes and writes the file
        if (fmt == "png") set_png_dpi(file, st.dpi);
        written.push_back(file);
        if (layout) *layout = std::move(lay);
    }
    return written;
}

} // namespace pilelab::render

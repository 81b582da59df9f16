// SPDX-License-Identifier: MIT
#include "render/plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include <plplot/plstream.h>

namespace pilelab::render {
namespace {

constexpr int scratch = 15; // colour-map-0 index used for series colours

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

/// Axis limits in plot coordinates (log10 for log axes), padded, rounded to decades on log
/// axes that span more than one.
void limits(const PlotPanel& p, bool x, double& lo, double& hi) {
    Range r;
    for (const auto& s : p.series)
        for (double v : x ? s.x : s.y) r.add(tr(v, x ? p.logx : p.logy));
    const bool log = x ? p.logx : p.logy;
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

int style_code(LineStyle l) {
    switch (l) {
    case LineStyle::dashed:
        return 3;
    case LineStyle::dotted:
        return 2;
    default:
        return 1;
    }
}

void set_colour(plstream& pls, std::uint32_t rgb) {
    pls.scol0(scratch, static_cast<int>((rgb >> 16) & 0xff), static_cast<int>((rgb >> 8) & 0xff),
              static_cast<int>(rgb & 0xff));
    pls.col0(scratch);
}

void draw_series(plstream& pls, const PlotPanel& p, const PlotSeries& s, double base_chr) {
    std::vector<double> x, y;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        const double a = tr(s.x[i], p.logx), b = tr(s.y[i], p.logy);
        if (std::isfinite(a) && std::isfinite(b)) {
            x.push_back(a);
            y.push_back(b);
        }
    }
    if (x.empty()) return;
    set_colour(pls, s.rgb);
    if (s.line != LineStyle::none && x.size() > 1) {
        pls.width(s.line_width);
        pls.lsty(style_code(s.line));
        pls.line(static_cast<int>(x.size()), x.data(), y.data());
        pls.lsty(1);
    }
    if (s.marker != Marker::none) {
        pls.schr(0, base_chr * 0.9 * s.marker_scale);
        pls.string(static_cast<int>(x.size()), x.data(), y.data(), glyph(s.marker, s.hollow));
        pls.schr(0, base_chr);
    }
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

constexpr double vp_left = 0.19, vp_right = 0.96, vp_bottom = 0.19, vp_top = 0.92; ///< subpage
constexpr double vp_right_outside = 0.70; ///< right edge of the axes with the legend outside

/// The width of `chars` characters at the current size, as a fraction of the viewport width.
double chars_to_viewport(plstream& pls, double chars) {
    PLFLT def = 0, ht = 0, sx0 = 0, sx1 = 0, sy0 = 0, sy1 = 0;
    pls.gchr(def, ht);            // character height (mm)
    pls.gspa(sx0, sx1, sy0, sy1); // subpage (mm, in the same units)
    const double vp_mm = (vp_right - vp_left) * (sx1 - sx0);
    return vp_mm > 0 ? chars * 0.8 * ht / vp_mm : 0.3;
}

/// A legend box of the series with labels, drawn in viewport-relative coordinates.
void draw_legend(plstream& pls, const PlotPanel& p, double base_chr, double xlo, double xhi,
                 double ylo, double yhi) {
    std::vector<const PlotSeries*> items;
    for (const auto& s : p.series)
        if (!s.label.empty()) items.push_back(&s);
    if (items.empty() || !p.legend) return;
    const double line_h = 0.075 * base_chr / 0.85;
    pls.schr(0, base_chr * 0.8);
    double widest = 0;
    for (const auto* s : items) widest = std::max(widest, text_chars(s->label));
    const double width = 0.09 + chars_to_viewport(pls, widest);
    if (p.legend_outside) { // a viewport of its own right of the axes (text is clipped to one)
        pls.vpor(vp_right_outside + 0.02, 0.995, vp_bottom, vp_top);
        pls.wind(0, 1, 0, 1);
        xlo = ylo = 0;
        xhi = yhi = 1;
    }
    const double x0 = p.legend_outside ? 0.0 : p.legend_right ? std::max(0.02, 0.97 - width) : 0.04;
    double y0 = p.legend_right ? 0.05 + line_h * (static_cast<double>(items.size()) - 0.5) : 0.94;
    if (std::isfinite(p.legend_top)) y0 = p.legend_top;
    auto wx = [&](double f) { return xlo + f * (xhi - xlo); };
    auto wy = [&](double f) { return ylo + f * (yhi - ylo); };
    for (const auto* s : items) {
        set_colour(pls, s->rgb);
        if (s->line != LineStyle::none) {
            pls.width(s->line_width);
            pls.lsty(style_code(s->line));
            pls.join(wx(x0), wy(y0), wx(x0 + 0.07), wy(y0));
            pls.lsty(1);
        }
        if (s->marker != Marker::none) {
            double mx = wx(x0 + 0.035), my = wy(y0);
            pls.schr(0, base_chr * 0.8 * s->marker_scale);
            pls.string(1, &mx, &my, glyph(s->marker, s->hollow));
            pls.schr(0, base_chr * 0.8);
        }
        pls.col0(1);
        pls.ptex(wx(x0 + 0.09), wy(y0), 1, 0, 0, s->label.c_str());
        y0 -= line_h;
    }
    pls.schr(0, base_chr);
}

/// Plain-number labels on a log axis (log10 limits lo..hi): decades, and 2 and 5 (and 3 on
/// short axes) between them when the axis spans few decades. Returns the widest label's length
/// in characters (for placing the axis title clear of the labels).
int log_labels(plstream& pls, double lo, double hi, bool x) {
    const double span = hi - lo;
    std::vector<double> mult = {1};
    if (span < 2.5) mult = {1, 2, 5};
    if (span < 1.2) mult = {1, 2, 3, 5};
    if (span < 0.6) mult = {1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9};
    const int every = std::max(1, static_cast<int>(std::ceil(span / 6.0)));
    int widest = 1;
    for (int k = static_cast<int>(std::floor(lo)) - 1; k <= static_cast<int>(std::ceil(hi)); ++k)
        for (double m : mult) {
            if (m == 1 && every > 1 && k % every != 0) continue;
            const double v = m * std::pow(10.0, k), lv = std::log10(v);
            if (lv < lo || lv > hi) continue;
            char b[48];
            int chars = 0;
            if (k >= -3 && k <= 3 && span <= 4) {
                chars = std::snprintf(b, sizeof b, "%g", v);
            } else if (m == 1) {
                std::snprintf(b, sizeof b, "10#u%s%d#d", k < 0 ? "−" : "", std::abs(k));
                chars = 3 + 2 * (k < 0) + (std::abs(k) >= 10);
            } else {
                std::snprintf(b, sizeof b, "%g×10#u%s%d#d", m, k < 0 ? "−" : "", std::abs(k));
                chars = 6 + 2 * (k < 0);
            }
            widest = std::max(widest, chars);
            const double f = (lv - lo) / span;
            if (x)
                pls.mtex("b", 1.5, f, 0.5, b);
            else
                pls.mtex("lv", 0.6, f, 1.0, b);
        }
    return widest;
}

/// A round step giving about five intervals over span.
double nice_step(double span) {
    const double raw = span / 5.0, mag = std::pow(10.0, std::floor(std::log10(raw)));
    const double f = raw / mag;
    return (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
}

/// Labels of a linear axis at multiples of `step`; returns the widest label's length.
int linear_labels(plstream& pls, double lo, double hi, double step, bool x) {
    int widest = 1;
    for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) {
        const double shown = std::abs(v) < 1e-9 * step ? 0.0 : v;
        char b[48];
        const int chars = std::snprintf(b, sizeof b, "%g", shown);
        std::string t(b);
        if (!t.empty() && t[0] == '-') t = "−" + t.substr(1);
        widest = std::max(widest, chars);
        const double f = (v - lo) / (hi - lo);
        if (x)
            pls.mtex("b", 1.5, f, 0.5, t.c_str());
        else
            pls.mtex("lv", 0.6, f, 1.0, t.c_str());
    }
    return widest;
}

void draw_panel(plstream& pls, const PlotPanel& p, double base_chr) {
    pls.adv(0);
    pls.schr(0, base_chr);
    pls.vpor(vp_left, p.legend_outside ? vp_right_outside : vp_right, vp_bottom, vp_top);
    double xlo, xhi, ylo, yhi;
    limits(p, true, xlo, xhi);
    limits(p, false, ylo, yhi);
    pls.wind(xlo, xhi, ylo, yhi);
    pls.col0(1);
    pls.width(1.0);
    // ticks from PLplot, labels drawn here: log axes at 1, 2, 5 x 10^k as plain numbers
    // (journal style), linear axes at round steps; the axis titles clear the widest label
    const double xstep = p.logx ? 0 : nice_step(xhi - xlo),
                 ystep = p.logy ? 0 : nice_step(yhi - ylo);
    const std::string xo = std::string("bcst") + (p.logx ? "l" : "");
    const std::string yo = std::string("bcst") + (p.logy ? "l" : "");
    pls.box(xo.c_str(), xstep, 0, yo.c_str(), ystep, 0);
    if (p.logx)
        log_labels(pls, xlo, xhi, true);
    else
        linear_labels(pls, xlo, xhi, xstep, true);
    const int ywide =
        p.logy ? log_labels(pls, ylo, yhi, false) : linear_labels(pls, ylo, yhi, ystep, false);
    pls.mtex("b", 3.4, 0.5, 0.5, p.xlabel.c_str());
    pls.mtex("l", 1.9 + 0.62 * ywide, 0.5, 0.5, p.ylabel.c_str());
    if (!p.title.empty()) pls.mtex("t", 1.2, 0.0, 0.0, p.title.c_str());
    for (const auto& s : p.series) draw_series(pls, p, s, base_chr);
    pls.col0(1);
    pls.schr(0, base_chr * 0.72);
    double ny = 0.05;
    for (auto it = p.notes.rbegin(); it != p.notes.rend(); ++it) {
        pls.ptex(xlo + 0.97 * (xhi - xlo), ylo + ny * (yhi - ylo), 1, 0, 1.0, it->c_str());
        ny += 0.075;
    }
    pls.schr(0, base_chr);
    draw_legend(pls, p, base_chr, xlo, xhi, ylo, yhi); // last: it may switch the viewport
}

} // namespace

std::vector<std::string> save_figure(const Figure& f, const std::string& path,
                                     const std::vector<std::string>& formats) {
    if (f.panels.empty()) throw std::invalid_argument("save_figure: a figure without panels");
    const int cols = std::max(1, std::min<int>(f.columns, static_cast<int>(f.panels.size())));
    const int rows = (static_cast<int>(f.panels.size()) + cols - 1) / cols;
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
        const double w_in = f.panel_width_mm * cols / 25.4, h_in = f.panel_height_mm * rows / 25.4;
        if (fmt == "png")
            pls->spage(300, 300, static_cast<int>(w_in * 300), static_cast<int>(h_in * 300), 0, 0);
        else
            pls->spage(72, 72, static_cast<int>(w_in * 72), static_cast<int>(h_in * 72), 0, 0);
        pls->scolbg(255, 255, 255);
        pls->scol0(1, 0, 0, 0);
        pls->sfont(PL_FCI_SERIF, PL_FCI_UPRIGHT, PL_FCI_MEDIUM);
        pls->star(cols, rows);
        const double base_chr = 0.85;
        for (const auto& p : f.panels) draw_panel(*pls, p, base_chr);
        pls.reset(); // plend1: closes and writes the file
        written.push_back(file);
    }
    return written;
}

} // namespace pilelab::render

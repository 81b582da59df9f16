// SPDX-License-Identifier: MIT
// Journal-style 2-D plots with PLplot (cairo drivers: PNG, PDF, SVG): a Figure of panels, each
// with series of markers or lines, log axes, legends and notes. Plain data in, files out: the
// caller (apps/) decides what to plot; nothing here knows about sweeps or fits.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace pilelab::render {

enum class LineStyle { none, solid, dashed, dotted };
enum class Marker { none, circle, square, triangle, diamond, triangle_down, cross, plus };

struct PlotSeries {
    std::vector<double> x, y;
    std::string label;            ///< legend entry ("" = not in the legend)
    std::uint32_t rgb = 0x000000; ///< colour 0xRRGGBB
    Marker marker = Marker::circle;
    LineStyle line = LineStyle::none;
    double line_width = 1.5; ///< (pt-like PLplot width)
    double marker_scale = 1; ///< relative marker size
    bool hollow = false;     ///< open markers
};

struct PlotPanel {
    std::string xlabel, ylabel; ///< PLplot text: #fi italic, #d/#u sub/superscript, #ga alpha
    std::string title;          ///< panel tag, e.g. "(a)"
    bool logx = false, logy = false;
    double xmin = std::numeric_limits<double>::quiet_NaN(), xmax = xmin, ymin = xmin, ymax = xmin;
    std::vector<PlotSeries> series;
    std::vector<std::string> notes; ///< text lines in the lower right corner
    bool legend = true;
    bool legend_right = false;   ///< legend in the lower right instead of the upper left
    bool legend_outside = false; ///< legend right of the axes (the axes get narrower)
    /// Top of the legend as a fraction of the panel height (NaN = the corner's default).
    double legend_top = std::numeric_limits<double>::quiet_NaN();
};

struct Figure {
    std::vector<PlotPanel> panels;
    int columns = 1;
    double panel_width_mm = 85, panel_height_mm = 65; ///< one journal column per panel
};

/// Writes path + ".png" (300 dpi) and path + ".pdf" (or ".svg"); returns the files written.
/// Throws std::runtime_error if PLplot cannot open a device.
std::vector<std::string> save_figure(const Figure& f, const std::string& path_without_ext,
                                     const std::vector<std::string>& formats = {"png", "pdf"});

} // namespace pilelab::render

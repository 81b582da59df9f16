// SPDX-License-Identifier: MIT
// Journal-style 2-D plots with PLplot (cairo drivers: PNG, PDF, SVG): a Figure of panels, each
// with series of markers or lines (with error bars), log axes, legends and notes. One style for
// every figure (FigureStyle): the page is the printed size (one journal column, 3.4 in, or two,
// 7 in), text is 8-10 pt at that size, the PNG carries its resolution (a pHYs chunk). Legends
// and notes go where they cover no data (a free corner, else a column right of the axes); points
// a log axis cannot show (y <= 0) are drawn as open markers at the axis edge and counted in a
// note. Plain data in, files out: the caller (apps/) decides what to plot; nothing here knows
// about sweeps or fits.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace pilelab::render {

enum class LineStyle { none, solid, dashed, dotted, dash_dot };
enum class Marker { none, circle, square, triangle, diamond, triangle_down, cross, plus };

/// Okabe & Ito's colour-blind-safe palette without its yellow (too light on white), with a
/// mid grey: blue, vermillion, bluish green, reddish purple, orange, sky blue, grey, black.
inline constexpr std::uint32_t okabe_ito[8] = {0x0072B2, 0xD55E00, 0x009E73, 0xCC79A7,
                                               0xE69F00, 0x56B4E9, 0x7F7F7F, 0x000000};
/// Distinct marker shapes, in the order series should use them.
inline constexpr Marker marker_cycle[7] = {Marker::circle,  Marker::square,        Marker::triangle,
                                           Marker::diamond, Marker::triangle_down, Marker::cross,
                                           Marker::plus};

struct PlotSeries {
    std::vector<double> x, y;
    std::vector<double> y_lo, y_hi; ///< error bar ends (same size as y, or empty = no bars)
    std::string label;              ///< legend entry ("" = not in the legend)
    std::uint32_t rgb = 0x000000;   ///< colour 0xRRGGBB
    Marker marker = Marker::circle;
    LineStyle line = LineStyle::none;
    double line_width_pt = 1.0; ///< line width at the printed size (pt)
    double marker_scale = 1;    ///< relative marker size
    bool hollow = false;        ///< open markers
    int marker_every = 1;       ///< on lines: a marker on every n-th point only
};

enum class LegendPlace { automatic, upper_left, upper_right, lower_left, lower_right, outside };

struct PlotPanel {
    std::string xlabel, ylabel; ///< PLplot text: #fi italic, #fr upright, #d/#u sub/sup, #ga alpha
    std::string title;          ///< panel tag, e.g. "(a)"
    bool logx = false, logy = false;
    double xmin = std::numeric_limits<double>::quiet_NaN(), xmax = xmin, ymin = xmin, ymax = xmin;
    std::vector<PlotSeries> series;
    std::vector<std::string> notes; ///< text lines (fitted laws, definitions), placed off the data
    bool legend = true;
    LegendPlace legend_place = LegendPlace::automatic; ///< automatic: a corner free of data
    /// Name of y in the note about points a log axis cannot show, e.g. "#fiR#fr#dr#u".
    std::string y_name = "#fiy#fr";
};

/// One style for all figures: sizes at the printed size.
struct FigureStyle {
    double width_in = 7.0;      ///< printed width of the whole figure (in)
    double panel_aspect = 0.75; ///< panel height / panel width
    double font_pt = 9;         ///< axis titles and panel tags
    double small_pt = 8;        ///< tick labels, legend, notes
    int dpi = 300;              ///< PNG resolution (written into the file)
};
/// Journal widths: one column 3.4 in, two columns 7 in.
FigureStyle one_column_style();
FigureStyle two_column_style();

struct Figure {
    std::vector<PlotPanel> panels;
    int columns = 1;
    FigureStyle style = one_column_style();
};

/// What was drawn where, for checking a figure without looking at it. Boxes in mm on the
/// printed page, origin at the lower-left corner.
struct Box {
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool contains(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
    bool overlaps(const Box& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
};
struct FigureLayout {
    struct Text {
        std::string text; ///< as given (PLplot escapes)
        double size_pt = 0;
        std::string role; ///< xlabel, ylabel, tick, title, legend, note
    };
    struct PanelLayout {
        Box axes, legend, notes;                       ///< an empty legend/notes box has x0 == x1
        std::vector<std::pair<double, double>> points; ///< drawn markers and line vertices (mm)
        int off_axis = 0; ///< points drawn at the axis edge because a log axis cannot show them
    };
    std::vector<Text> texts;
    std::vector<PanelLayout> panels;
    double width_mm = 0, height_mm = 0;
};

/// Writes path + ".png" (style.dpi, with a pHYs chunk) and path + ".pdf" (or ".svg"); returns
/// the files written; fills *layout (of the last format) when given. Throws std::runtime_error
/// if PLplot cannot open a device or the PNG cannot be rewritten.
std::vector<std::string> save_figure(const Figure& f, const std::string& path_without_ext,
                                     const std::vector<std::string>& formats = {"png", "pdf"},
                                     FigureLayout* layout = nullptr);

/// "0.75 ± 0.05": the uncertainty to one significant figure (two when it starts with 1 or 2),
/// the value to the same decimal place; powers of ten outside 1e-3..1e4 as "(1.2 ± 0.3)×10^k"
/// in PLplot text. No uncertainty (NaN or <= 0): the value to `digits` significant figures.
std::string value_pm(double value, double se, int digits = 3);
/// A number in PLplot text with a real minus sign (U+2212), printf format `f`.
std::string plot_number(double v, const char* f = "%.3g");

/// Sets the physical resolution (pHYs, pixels per metre) of a PNG file, replacing an existing
/// pHYs chunk; throws std::runtime_error if the file is not a PNG.
void set_png_dpi(const std::string& png_path, double dpi);
/// The resolution a PNG's pHYs chunk records (dpi, from pixels per metre); 0 if it has none.
double png_dpi(const std::string& png_path);

} // namespace pilelab::render

// SPDX-License-Identifier: MIT
// The figure style read back from the files: text sizes and the page size from the PDF, the
// resolution from the PNG's pHYs chunk, legends and notes off the data (the layout record),
// points a log axis cannot show reported, uncertainties with matching decimals.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "render/plots.h"

#include "tests/render/pdf_text.h"

using namespace pilelab::render;
namespace fs = std::filesystem;

namespace {

std::string tmp(const std::string& name) {
    const fs::path d = fs::path(PILELAB_TEST_TMP) / "plots";
    fs::create_directories(d);
    return (d / name).string();
}

/// A panel of a rising law with text in every role (sub- and superscripts, Greek, italics).
PlotPanel rising_panel(bool markers) {
    PlotPanel p;
    p.logx = p.logy = true;
    p.xlabel = "#ga#deff#u = #ga(#gm#dw#u + #gb#gm#dp#u)#u−1/2#d";
    p.ylabel = "#fiR#fr#dr#u = (#fiR#fr#d∞#u − #fiR#fr#di#u)/#fiR#fr#di#u";
    p.title = "(a)";
    PlotSeries s;
    s.marker = markers ? Marker::circle : Marker::none;
    s.line = markers ? LineStyle::none : LineStyle::solid;
    s.label = "data";
    for (int k = 0; k < 20; ++k) {
        const double x = 0.5 * std::pow(1.25, k);
        s.x.push_back(x);
        s.y.push_back(0.3 * std::pow(x, 0.8));
    }
    p.series.push_back(s);
    p.notes = {"fit: #fiR#fr#dr#u = #fic#fr #ga#deff#u#u#fib#fr#d", "#fib#fr = 0.80 ± 0.05"};
    return p;
}

int count_phys(const std::string& png) {
    std::ifstream in(png, std::ios::binary);
    const std::string d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    int n = 0;
    for (std::size_t at = d.find("pHYs"); at != std::string::npos; at = d.find("pHYs", at + 4)) ++n;
    return n;
}

} // namespace

TEST_CASE("figure text is 8 to 9 pt at the printed size, scripts at 3/4", "[render][plots]") {
    for (const bool two : {false, true}) {
        Figure f;
        f.style = two ? two_column_style() : one_column_style();
        f.panels = {rising_panel(false), rising_panel(false)};
        f.columns = two ? 2 : 1;
        const std::string base = tmp(two ? "style_two" : "style_one");
        const auto files = save_figure(f, base, {"pdf"});
        REQUIRE(files.size() == 1);
        const auto pdf = pilelab::test::read_pdf_text(files[0]);
        INFO("style " << (two ? "two-column" : "one-column"));
        // the page is the printed width: 3.4 in or 7 in (72 pt per inch)
        CHECK(pdf.width_pt == Approx(72 * (two ? 7.0 : 3.4)).margin(1.0));
        REQUIRE(!pdf.sizes_pt.empty());
        std::set<int> tenths;
        for (double s : pdf.sizes_pt) tenths.insert(static_cast<int>(std::lround(10 * s)));
        for (int t : tenths) {
            INFO("a text run at " << t / 10.0 << " pt");
            // body text at 8 (ticks, notes, legend) or 9 pt (titles); PLplot's sub- and
            // superscripts at 0.75 of that
            CHECK((t == 80 || t == 90 || t == 60 || t == 68 || t == 67));
        }
        CHECK(tenths.count(80) == 1);
        CHECK(tenths.count(90) == 1);
        // the notes and the legend are on the page ("fit" is set with an fi ligature, a glyph)
        CHECK(pdf.text.find("= 0.80") != std::string::npos);
        CHECK(pdf.text.find("data") != std::string::npos);
    }
}

TEST_CASE("PNG figures carry their resolution in a pHYs chunk", "[render][plots]") {
    Figure f;
    f.panels = {rising_panel(true)};
    const auto files = save_figure(f, tmp("dpi"), {"png"});
    REQUIRE(files.size() == 1);
    CHECK(png_dpi(files[0]) == Approx(300).margin(0.01));
    CHECK(count_phys(files[0]) == 1);
    const cv::Mat img = cv::imread(files[0], cv::IMREAD_UNCHANGED);
    REQUIRE(!img.empty()); // still a valid PNG (chunk CRCs, order)
    CHECK(img.cols == static_cast<int>(std::lround(3.4 * 300)));
    // rewriting replaces the chunk rather than adding one
    set_png_dpi(files[0], 600);
    CHECK(png_dpi(files[0]) == Approx(600).margin(0.01));
    CHECK(count_phys(files[0]) == 1);
    CHECK(!cv::imread(files[0], cv::IMREAD_UNCHANGED).empty());
    // an OpenCV PNG has no pHYs: 0, then the chunk is added
    const std::string plain = tmp("plain.png");
    REQUIRE(cv::imwrite(plain, cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3))));
    CHECK(png_dpi(plain) == 0);
    set_png_dpi(plain, 150);
    CHECK(png_dpi(plain) == Approx(150).margin(0.05)); // whole pixels per metre
    CHECK(cv::imread(plain).at<cv::Vec3b>(4, 4) == cv::Vec3b(1, 2, 3));
    std::ofstream(tmp("not.png")) << "text";
    CHECK_THROWS(set_png_dpi(tmp("not.png"), 300));
}

TEST_CASE("legends go where no data are, else beside or under the axes", "[render][plots]") {
    // a rising law leaves the upper left and lower right free: the legend goes in one of them
    Figure f;
    f.panels = {rising_panel(true)};
    FigureLayout lay;
    save_figure(f, tmp("legend_free"), {"svg"}, &lay);
    REQUIRE(lay.panels.size() == 1);
    const auto& pl = lay.panels[0];
    REQUIRE(pl.legend.x1 > pl.legend.x0);
    CHECK(pl.axes.contains(pl.legend.x0, pl.legend.y0));
    CHECK(pl.axes.contains(pl.legend.x1, pl.legend.y1));
    for (const auto& q : pl.points) CHECK(!pl.legend.contains(q.first, q.second));
    // notes under the axes, never over them
    REQUIRE(pl.notes.x1 > pl.notes.x0);
    CHECK(!pl.notes.overlaps(pl.axes));

    // data over the whole axes: no free corner, the legend leaves the axes
    PlotPanel full = rising_panel(true);
    full.series[0].x.clear();
    full.series[0].y.clear();
    for (int i = 0; i <= 24; ++i)
        for (int j = 0; j <= 24; ++j) {
            full.series[0].x.push_back(std::pow(10.0, i / 12.0));
            full.series[0].y.push_back(std::pow(10.0, j / 12.0));
        }
    for (const auto& style : {one_column_style(), two_column_style()}) {
        Figure g;
        g.style = style;
        g.panels = {full};
        FigureLayout l2;
        save_figure(g, tmp("legend_full"), {"svg"}, &l2);
        REQUIRE(l2.panels.size() == 1);
        const auto& p2 = l2.panels[0];
        REQUIRE(p2.legend.x1 > p2.legend.x0);
        CHECK(!p2.legend.overlaps(p2.axes));
        CHECK(!p2.legend.overlaps(p2.notes));
        CHECK(p2.legend.x1 <= l2.width_mm);
        CHECK(p2.legend.y0 >= 0);
    }
}

TEST_CASE("points a log axis cannot show are drawn at the edge and counted", "[render][plots]") {
    PlotPanel p;
    p.logy = true;
    p.y_name = "#fiR#fr#dr#u";
    PlotSeries s;
    s.x = {1, 2, 3, 4, 5};
    s.y = {-0.2, 0.0, 0.5, 1.0, 2.0};
    p.series.push_back(s);
    Figure f;
    f.panels = {p};
    FigureLayout lay;
    save_figure(f, tmp("off_axis"), {"pdf"}, &lay);
    REQUIRE(lay.panels.size() == 1);
    CHECK(lay.panels[0].off_axis == 2);
    CHECK(lay.panels[0].points.size() == 5); // drawn, not dropped
    bool noted = false;
    for (const auto& t : lay.texts)
        noted = noted || (t.role == "note" && t.text.find("≤ 0: 2 points") != std::string::npos);
    CHECK(noted);
    const auto pdf = pilelab::test::read_pdf_text(tmp("off_axis.pdf"));
    CHECK(pdf.text.find("2 points, open, on the axis") != std::string::npos);
}

TEST_CASE("uncertainties and values share their last decimal", "[render][plots]") {
    CHECK(value_pm(0.7512, 0.0493) == "0.75 ± 0.05");
    CHECK(value_pm(4.43, 2.12) == "4.4 ± 2.1");
    CHECK(value_pm(1.234, 0.31) == "1.2 ± 0.3");
    CHECK(value_pm(-0.5234, 0.131) == "−0.52 ± 0.13");
    CHECK(value_pm(9.57, 0.29) == "9.57 ± 0.29");
    CHECK(value_pm(12345, 678) == "(1.23 ± 0.07)×10#u4#d");
    CHECK(value_pm(2.0, std::nan("")) == "2");
    CHECK(value_pm(0.123456, 0) == "0.123");
    CHECK(plot_number(-3.5, "%.1f") == "−3.5");
}

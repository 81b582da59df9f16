// SPDX-License-Identifier: MIT
// The lab view through the whole job (run file -> PNG + JSON): a sphere of known radius at a known
// position appears where the JSON predicts, with the predicted size; the JSON has the keys vision/
// reads; time lapses write numbered frames with one camera.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "render/lab_scale.h"
#include "render/photo_look.h"
#include "render/render_job.h"

#include "tests/render/render_fixture.h"

using namespace pilelab::render;
namespace t = pilelab::render::test;
namespace fs = std::filesystem;

namespace {

std::string slurp(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

/// The numbers of a JSON value `key`: a number or a flat array of numbers.
std::vector<double> json_numbers(const std::string& json, const std::string& key) {
    const std::regex re("\"" + key + "\":\\s*(\\[[^\\]]*\\]|[-+0-9.eE]+)");
    std::smatch m;
    if (!std::regex_search(json, m, re)) return {};
    std::string v = m[1].str();
    for (char& c : v)
        if (c == '[' || c == ']' || c == ',') c = ' ';
    std::stringstream in(v);
    std::vector<double> out;
    for (double x; in >> x;) out.push_back(x);
    return out;
}

/// A lab-view picture of the last frame of `run` (png_name under the test folder) and its JSON.
struct LabPicture {
    JobReport rep;
    cv::Mat img;
    std::string json;
};
LabPicture render_lab(const std::string& run, const RenderSettings& st, const std::string& png) {
    OutputTarget out;
    out.path = t::tmp_path(png);
    LabPicture p;
    p.rep = render_run_file(run, FrameSelection{}, out, st);
    p.img = cv::imread(p.rep.images.at(0));
    p.json = slurp(p.rep.sidecars.at(0));
    return p;
}

} // namespace

TEST_CASE("lab view: a sphere of known radius appears where the JSON says", "[render][lab]") {
    SceneStatic s;
    Frame f;
    s.R_i_m = 0.012;
    const Vec3 p(0.007, -0.004, 0.0025); // 7 mm along +x, 4 mm along -y
    const double r = 0.0025;
    t::add_grain(s, f, p, r, 1);                            // yellow, the one we measure
    t::add_grain(s, f, Vec3(-0.012, 0.0, 0.002), 0.002, 0); // red, on the -x side
    s.fixed_position_m = {Vec3(0, 0, -0.001)};              // hidden in the lab view
    s.fixed_radius_m = {0.001};
    f.time_s = 0.25;
    Frame f0 = f;
    f0.time_s = 0;
    f0.position_m[0] = Vec3(0, 0, 0.004);
    const std::string run = t::tmp_path("lab.h5");
    t::write_run_file(run, s, {f0, f});

    RenderSettings st;
    st.view = View::lab;
    st.width_px = 400;
    st.height_px = 300;
    OutputTarget out;
    out.path = t::tmp_path("lab.png");
    FrameSelection sel; // last
    const JobReport rep = render_run_file(run, sel, out, st);
    REQUIRE(rep.images.size() == 1);
    REQUIRE(rep.sidecars.size() == 1);
    CHECK(rep.sidecars[0] == t::tmp_path("lab.json"));

    const std::string json = slurp(rep.sidecars[0]);
    for (const char* key : {"\"view\": \"lab\"", "\"px_per_mm\"", "\"center_px\"", "\"image_size\"",
                            "\"R_i_mm\"", "\"source\"", "\"frame\"", "\"time_s\""})
        CHECK(json.find(key) != std::string::npos);
    const double ppm = json_numbers(json, "px_per_mm").at(0);
    const auto c = json_numbers(json, "center_px");
    const auto size = json_numbers(json, "image_size");
    REQUIRE(c.size() == 2);
    REQUIRE(size.size() == 2);
    CHECK(size[0] == 400);
    CHECK(size[1] == 300);
    CHECK(json_numbers(json, "R_i_mm").at(0) == Approx(12));
    CHECK(json_numbers(json, "frame").at(0) == 1);
    CHECK(json_numbers(json, "time_s").at(0) == Approx(0.25));
    CHECK(ppm > 5);

    const cv::Mat img = cv::imread(rep.images[0], cv::IMREAD_UNCHANGED);
    REQUIRE(img.type() == CV_8UC3);
    REQUIRE(img.cols == 400);
    REQUIRE(img.rows == 300);
    // predicted centre: x right = +x, y down = -y
    const double u = c[0] + ppm * 1000 * p.x(), v = c[1] - ppm * 1000 * p.y();
    CHECK(t::is_yellow(t::at(img, u, v)));
    // measured radius along the row and the column through the predicted centre
    auto extent = [&](int dx, int dy) {
        int k = 0;
        while (t::is_yellow(t::at(img, u + dx * (k + 1), v + dy * (k + 1)))) ++k;
        return k;
    };
    const double r_px = ppm * 1000 * r;
    for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}})
        CHECK(extent(dx, dy) == Approx(r_px).margin(2.0));
    // the other grain is left of the axis (world -x), on the centre row
    CHECK(t::is_red(t::at(img, c[0] - ppm * 12, c[1])));
    // the corner far from both grains is the plain background
    CHECK(t::near_color(t::at(img, 395, 5), st.lab_background, 2));
}

TEST_CASE("time lapse: numbered frames, one camera, lab JSON per frame", "[render][lab]") {
    SceneStatic s;
    Frame f;
    s.R_i_m = 0.005;
    t::add_grain(s, f, Vec3(0, 0, 0.002), 0.002, 0);
    std::vector<Frame> frames;
    for (int k = 0; k < 3; ++k) {
        Frame g = f;
        g.time_s = 0.1 * k;
        g.position_m[0] = Vec3(0.004 * k, 0, 0.002); // moving along +x
        frames.push_back(g);
    }
    const std::string run = t::tmp_path("lapse.h5");
    t::write_run_file(run, s, frames);
    const std::string dir = t::tmp_path("lapse_frames");
    fs::remove_all(dir);
    RenderSettings st;
    st.view = View::lab;
    st.width_px = 160;
    st.height_px = 120;
    OutputTarget out;
    out.path = dir;
    out.directory = true;
    FrameSelection sel;
    sel.kind = FrameSelection::Kind::all;
    const JobReport rep = render_run_file(run, sel, out, st);
    REQUIRE(rep.images.size() == 3);
    double ppm0 = 0;
    for (int k = 0; k < 3; ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "frame_%04d", k);
        const std::string png = (fs::path(dir) / (std::string(name) + ".png")).string();
        CHECK(fs::exists(png));
        const std::string json = slurp((fs::path(dir) / (std::string(name) + ".json")).string());
        const double ppm = json_numbers(json, "px_per_mm").at(0);
        if (k == 0) ppm0 = ppm;
        CHECK(ppm == Approx(ppm0)); // one camera for the whole lapse
        CHECK(json_numbers(json, "frame").at(0) == k);
        const auto c = json_numbers(json, "center_px");
        const cv::Mat img = cv::imread(png);
        CHECK(t::is_red(t::at(img, c[0] + ppm * 4 * k, c[1])));
    }
    if (!find_on_path("ffmpeg").empty()) {
        CHECK(rep.mp4 == (fs::path(dir) / "movie.mp4").string());
        CHECK(fs::file_size(rep.mp4) > 0);
    } else {
        CHECK(rep.note.find("ffmpeg") != std::string::npos);
    }
}

TEST_CASE("run files with sphero-polyhedra: shapes read and drawn", "[render][lab][poly]") {
    SceneStatic s;
    Frame f;
    s.R_i_m = 0.01;
    t::add_box_shape(s.shapes, 0.003, 0.001, 0.001, 0.0005);
    t::add_grain(s, f, Vec3(0.004, 0.004, 0.0015), 0.004, 0, 0);
    t::add_grain(s, f, Vec3(-0.004, -0.004, 0.0015), 0.0015, 1); // a sphere
    const std::string run = t::tmp_path("poly.h5");
    t::write_run_file(run, s, {f});
    RenderSettings st;
    st.view = View::lab;
    st.width_px = 200;
    st.height_px = 200;
    st.lab_px_per_mm = 8;
    const LabPicture pic = render_lab(run, st, "poly.png");
    const cv::Mat& img = pic.img;
    const auto c = json_numbers(pic.json, "center_px");
    // the box is 7 mm long along x (core 6 mm + 2 x 0.5 mm), 3 mm wide
    CHECK(t::is_red(t::at(img, c[0] + 8 * (4 + 3.2), c[1] - 8 * 4)));
    CHECK_FALSE(t::is_red(t::at(img, c[0] + 8 * (4 + 3.8), c[1] - 8 * 4)));
    CHECK_FALSE(t::is_red(t::at(img, c[0] + 8 * 4, c[1] - 8 * (4 + 1.8))));
    CHECK(t::is_yellow(t::at(img, c[0] - 8 * 4, c[1] + 8 * 4)));
    CHECK(pic.rep.mesh_triangles > 12);
}

TEST_CASE("photo look: every grain framed, grains of their own colour, textured noisy plate",
          "[render][lab][photo]") {
    // a small pile of glass (species 0) and sand (species 1) and one grain far out on +x
    SceneStatic s;
    Frame f;
    s.R_i_m = 0.006;
    int k = 0;
    for (int i = -7; i <= 7; ++i)
        for (int j = -7; j <= 7; ++j, ++k)
            t::add_grain(s, f, Vec3(0.002 * i, 0.002 * j, 0.001), 0.001, k % 2);
    const Vec3 far(0.050, 0.0, 0.001); // 50 mm out: 2.5 times the pile's half-diagonal
    t::add_grain(s, f, far, 0.001, 1);
    const std::string run = t::tmp_path("photo.h5");
    t::write_run_file(run, s, {f});

    RenderSettings st;
    st.view = View::lab;
    st.look = Look::photo;
    st.width_px = 960;
    st.height_px = 720;
    const LabPicture pic = render_lab(run, st, "photo.png");
    const cv::Mat& img = pic.img;
    REQUIRE(img.type() == CV_8UC3);
    const std::string& json = pic.json;
    const double ppm = json_numbers(json, "px_per_mm").at(0);
    const auto c = json_numbers(json, "center_px");
    const auto bg = json_numbers(json, "background_rgb");
    REQUIRE(c.size() == 2);

    // nothing clipped: the outlier's disk lies inside the picture, and is drawn (not plate)
    const double u = c[0] + ppm * 1000 * far.x(), v = c[1] - ppm * 1000 * far.y();
    const double r_px = ppm * 1000 * 0.001;
    CHECK(u + r_px < img.cols - 1);
    CHECK(u - r_px > 0);
    const Rgb plate = photo_plate_color();
    const cv::Vec3b g = t::at(img, u, v);
    CHECK(std::abs(int(g[2]) - plate.r) + std::abs(int(g[1]) - plate.g) +
              std::abs(int(g[0]) - plate.b) >
          120);
    // the plain look's 99.5 % framing leaves it out (one grain in 226): the photo frames all
    RenderSettings plain = st;
    plain.look = Look::plain;
    const std::string jp = render_lab(run, plain, "photo_plain.png").json;
    const double ppm_plain = json_numbers(jp, "px_per_mm").at(0);
    CHECK(json_numbers(jp, "center_px").at(0) + ppm_plain * 1000 * (far.x() + 0.001) >
          plain.width_px);

    // glass light grey-green, sand brown-beige, each grain a colour of its own
    auto colour_at = [&](int i, int j) { // mean BGR over the grain's central 3x3 pixels
        cv::Vec3d m(0, 0, 0);
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const cv::Vec3b p = t::at(img, c[0] + ppm * 2 * i + dx, c[1] - ppm * 2 * j + dy);
                m += cv::Vec3d(p[0], p[1], p[2]) / 9.0;
            }
        return m;
    };
    std::vector<cv::Vec3d> sand, glass;
    k = 0;
    for (int i = -7; i <= 7; ++i)
        for (int j = -7; j <= 7; ++j, ++k) (k % 2 ? sand : glass).push_back(colour_at(i, j));
    for (const auto& m : glass) { // light, green a little above red and blue
        CHECK(m[1] > 120);
        CHECK(m[1] >= m[2]);
    }
    double sand_lo = 1e9, sand_hi = 0;
    for (const auto& m : sand) { // brown: red > green > blue
        CHECK(m[2] > m[1]);
        CHECK(m[1] > m[0]);
        sand_lo = std::min(sand_lo, m[2]);
        sand_hi = std::max(sand_hi, m[2]);
    }
    CHECK(sand_hi - sand_lo > 15); // per-grain variation, not one flat colour

    // the plate: its colour on average, textured and noisy (not a flat fill); JSON says so
    REQUIRE(bg.size() == 3);
    CHECK(bg[0] == plate.r);
    const cv::Mat corner = img(cv::Rect(img.cols - 110, 10, 100, 100));
    cv::Scalar mean, sd;
    cv::meanStdDev(corner, mean, sd);
    CHECK(std::abs(mean[1] - plate.g) < 12);
    CHECK(sd[1] > 1.5);
    CHECK(sd[1] < 12);

    // deterministic: the same frame gives the same picture
    const cv::Mat img2 = render_lab(run, st, "photo_again.png").img;
    CHECK(cv::norm(img, img2, cv::NORM_INF) == 0);

    RenderSettings iso = st;
    iso.view = View::iso;
    CHECK_THROWS_AS(iso.validate(), pilelab::sim::SettingsError);
}

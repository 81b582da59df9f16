// SPDX-License-Identifier: MIT
// The lab view through the whole job (run file -> PNG + JSON): a sphere of known radius at a known
// position appears where the JSON predicts, with the predicted size; the JSON has the keys vision/
// reads; time lapses write numbered frames with one camera.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "render/lab_scale.h"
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
    OutputTarget out;
    out.path = t::tmp_path("poly.png");
    const JobReport rep = render_run_file(run, FrameSelection{}, out, st);
    const cv::Mat img = cv::imread(rep.images.at(0));
    const std::string json = slurp(rep.sidecars.at(0));
    const auto c = json_numbers(json, "center_px");
    // the box is 7 mm long along x (core 6 mm + 2 x 0.5 mm), 3 mm wide
    CHECK(t::is_red(t::at(img, c[0] + 8 * (4 + 3.2), c[1] - 8 * 4)));
    CHECK_FALSE(t::is_red(t::at(img, c[0] + 8 * (4 + 3.8), c[1] - 8 * 4)));
    CHECK_FALSE(t::is_red(t::at(img, c[0] + 8 * 4, c[1] - 8 * (4 + 1.8))));
    CHECK(t::is_yellow(t::at(img, c[0] - 8 * 4, c[1] + 8 * 4)));
    CHECK(rep.mesh_triangles > 12);
}

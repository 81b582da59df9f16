// SPDX-License-Identifier: MIT
// Render test helpers (see render_fixture.h).
#include "tests/render/render_fixture.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

#include "data/h5.h"
#include "render/instances.h"
#include "render/renderer.h"
#include "render/run_data.h"

namespace pilelab::render::test {

void add_grain(SceneStatic& s, Frame& f, const Vec3& p, double r, int species, int shape,
               const Quat& q) {
    s.radius_m.push_back(r);
    s.species.push_back(static_cast<std::uint8_t>(species));
    s.shape.push_back(shape);
    f.position_m.push_back(p);
    f.orientation.push_back(q);
}

std::size_t add_box_shape(ShapeTable& t, double hx, double hy, double hz, double r_s) {
    std::vector<Vec3> v = {{-hx, -hy, -hz}, {hx, -hy, -hz}, {hx, hy, -hz}, {-hx, hy, -hz},
                           {-hx, -hy, hz},  {hx, -hy, hz},  {hx, hy, hz},  {-hx, hy, hz}};
    std::vector<std::vector<std::uint32_t>> f = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                 {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
    t.add(v, f, r_s);
    return t.size() - 1;
}

GlContext& shared_context(GlBackend b) {
    static std::unique_ptr<GlContext> ctx[2];
    auto& c = ctx[b == GlBackend::osmesa ? 0 : 1];
    if (!c) c = make_gl_context(b);
    c->make_current();
    return *c;
}

RenderSettings small_settings(View view, int w, int h, Cut cut) {
    RenderSettings s;
    s.width_px = w;
    s.height_px = h;
    s.view = view;
    s.cut = cut;
    s.time_label = false;
    s.scale_bar = false;
    s.validate();
    return resolved(s);
}

Camera camera_for(const SceneStatic& s, const Frame& f, const RenderSettings& settings) {
    BoundsAccumulator acc(s, settings.frame_percentile);
    acc.add(f);
    return frame_camera(settings, acc.bounds());
}

cv::Mat render_frame(const SceneStatic& s, const Frame& f, const RenderSettings& settings,
                     const Camera& cam, bool cull) {
    BoundsAccumulator acc(s, settings.frame_percentile);
    acc.add(f);
    Renderer r(shared_context(settings.gl), settings);
    r.set_occlusion_culling(cull);
    r.set_scene(s, acc.bounds(), cam);
    const InstanceLayout layout(s);
    FrameInstances inst;
    build_instances(s, layout, f, settings, inst);
    return r.render(inst, cam).clone();
}

void write_run_file(const std::string& path, const SceneStatic& s,
                    const std::vector<Frame>& frames) {
    std::filesystem::remove(path);
    data::H5File f(path, data::H5File::Mode::create);
    f.attr("/", "format", std::string("pilelab-run"));
    f.attr("/", "format_version", std::int64_t{1});
    f.attr("/", "status", std::string("complete"));
    const std::size_t n = s.size();
    f.write("/static/grains/radius_m", s.radius_m);
    f.write("/static/grains/species", s.species);
    f.write("/static/grains/shape", s.shape);
    if (!s.fixed_radius_m.empty()) {
        std::vector<double> fx;
        for (const Vec3& p : s.fixed_position_m) fx.insert(fx.end(), {p.x(), p.y(), p.z()});
        f.write("/static/fixed/position_m", fx, {s.fixed_radius_m.size(), 3});
        f.write("/static/fixed/radius_m", s.fixed_radius_m);
    }
    f.write_strings("/static/species/names", {"Grain#1", "Grain#2"});
    if (s.shapes.size()) write_shapes(f, s.shapes);
    std::vector<double> t, x, q;
    for (const Frame& fr : frames) {
        t.push_back(fr.time_s);
        for (const Vec3& p : fr.position_m) x.insert(x.end(), {p.x(), p.y(), p.z()});
        for (const Quat& o : fr.orientation) q.insert(q.end(), {o.w(), o.x(), o.y(), o.z()});
    }
    f.write("/snapshots/time_s", t);
    f.write("/snapshots/position_m", x, {frames.size(), n, 3});
    f.write("/snapshots/orientation_wxyz", q, {frames.size(), n, 4});
    f.attr("/scenario", "R_i_m", std::isfinite(s.R_i_m) ? s.R_i_m : 0.01);
    f.attr("/scenario", "z_ref_m", s.z_ref_m);
    f.attr("/scenario", "plane_z_m", s.plane_z_m);
}

std::string tmp_path(const std::string& name) {
    const std::filesystem::path d = std::filesystem::path(PILELAB_TEST_TMP) / "render";
    std::filesystem::create_directories(d);
    return (d / name).string();
}

bool is_red(const cv::Vec3b& p) {
    const int b = p[0], g = p[1], r = p[2];
    return r > 90 && g < 0.55 * r && b < 0.55 * r;
}

bool is_yellow(const cv::Vec3b& p) {
    const int b = p[0], g = p[1], r = p[2];
    return r > 90 && g > 0.7 * r && b < 0.5 * g;
}

bool near_color(const cv::Vec3b& p, Rgb c, int tol) {
    return std::abs(p[2] - c.r) <= tol && std::abs(p[1] - c.g) <= tol &&
           std::abs(p[0] - c.b) <= tol;
}

cv::Vec3b at(const cv::Mat& img, double x, double y) {
    const int i = static_cast<int>(std::lround(x)), j = static_cast<int>(std::lround(y));
    if (i < 0 || j < 0 || i >= img.cols || j >= img.rows) return {0, 0, 0};
    return img.at<cv::Vec3b>(j, i);
}

int run_pilelab(const std::string& args, std::string& out, const std::string& env) {
    const std::string log = tmp_path("cli_output.txt");
    const std::string cmd = env + (env.empty() ? "" : " ") + std::string(PILELAB_EXE) + " " + args +
                            " > " + log + " 2>&1";
    const int st = std::system(cmd.c_str());
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    out = ss.str();
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

} // namespace pilelab::render::test

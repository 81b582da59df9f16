// SPDX-License-Identifier: MIT
// Pictures of tiny scenes with known particles: colours at the projected centres, the cut
// quadrant empty, depth order, the rounded size of sphero-polyhedra, orientation, both GL back
// ends, occlusion culling that changes nothing, and the softpipe refusal.
#include <cmath>

#include <catch2/catch.hpp>

#include "render/gl_context.h"
#include "render/instances.h"
#include "render/renderer.h"

#include "tests/render/render_fixture.h"

using namespace pilelab::render;
namespace t = pilelab::render::test;

namespace {

/// Four spheres, one per quadrant, species alternating, on the plane z = 0.
void quadrant_scene(SceneStatic& s, Frame& f) {
    s.R_i_m = 0.01;
    const double r = 0.0025, d = 0.005;
    t::add_grain(s, f, Vec3(d, d, r), r, 0);   // x>0, y>0: red
    t::add_grain(s, f, Vec3(-d, d, r), r, 1);  // x<0, y>0: yellow
    t::add_grain(s, f, Vec3(-d, -d, r), r, 0); // red
    t::add_grain(s, f, Vec3(d, -d, r), r, 1);  // yellow
}

} // namespace

TEST_CASE("top view: species colours at the projected centres, background elsewhere",
          "[render][gl]") {
    SceneStatic s;
    Frame f;
    quadrant_scene(s, f);
    const RenderSettings st = t::small_settings(View::top, 240, 180, Cut::none);
    const Camera cam = t::camera_for(s, f, st);
    const cv::Mat img = t::render_frame(s, f, st, cam);
    REQUIRE(img.type() == CV_8UC3);
    REQUIRE(img.cols == 240);
    REQUIRE(img.rows == 180);
    for (std::size_t i = 0; i < s.size(); ++i) {
        const Vec3 p = cam.project_px(f.position_m[i]);
        INFO("grain " << i << " at " << p.transpose());
        if (s.species[i] == 0)
            CHECK(t::is_red(t::at(img, p.x(), p.y())));
        else
            CHECK(t::is_yellow(t::at(img, p.x(), p.y())));
    }
    // between the grains the plate shows: light grey, neither red nor yellow
    const Vec3 mid = cam.project_px(Vec3(0, 0, 0));
    const cv::Vec3b c = t::at(img, mid.x(), mid.y());
    CHECK_FALSE(t::is_red(c));
    CHECK_FALSE(t::is_yellow(c));
    CHECK(std::abs(int(c[0]) - int(c[2])) < 20);
}

TEST_CASE("the cut quadrant is empty (quarter), the y>0 half is empty (half)", "[render][gl]") {
    SceneStatic s;
    Frame f;
    quadrant_scene(s, f);
    for (Cut cut : {Cut::quarter, Cut::half}) {
        const RenderSettings st = t::small_settings(View::top, 240, 180, cut);
        const Camera cam = t::camera_for(s, f, st);
        const cv::Mat img = t::render_frame(s, f, st, cam);
        for (std::size_t i = 0; i < s.size(); ++i) {
            const Vec3 p = cam.project_px(f.position_m[i]);
            const cv::Vec3b c = t::at(img, p.x(), p.y());
            const bool gone = is_cut(cut, f.position_m[i]);
            INFO("cut " << to_string(cut) << ", grain " << i);
            CHECK(gone == !(t::is_red(c) || t::is_yellow(c)));
        }
    }
}

TEST_CASE("depth order: the near sphere hides the far one", "[render][gl]") {
    for (Projection pr : {Projection::orthographic, Projection::perspective}) {
        for (int near_species : {0, 1}) {
            SceneStatic s;
            Frame f;
            s.R_i_m = 0.01;
            // seen from above: the higher sphere is the nearer; the lower one is drawn first
            t::add_grain(s, f, Vec3(0.0005, 0, 0.003), 0.003, 1 - near_species);
            t::add_grain(s, f, Vec3(0, 0, 0.009), 0.0015, near_species);
            RenderSettings st = t::small_settings(View::top, 200, 200, Cut::none);
            st.projection = pr;
            const Camera cam = t::camera_for(s, f, st);
            const cv::Mat img = t::render_frame(s, f, st, cam);
            const Vec3 p = cam.project_px(f.position_m[1]);
            const cv::Vec3b c = t::at(img, p.x(), p.y());
            INFO(to_string(pr) << ", near species " << near_species);
            CHECK((near_species == 0 ? t::is_red(c) : t::is_yellow(c)));
            // beside the small near sphere the far one shows
            const Vec3 q = cam.project_px(Vec3(0.0005 - 0.0028, 0, 0.003));
            const cv::Vec3b e = t::at(img, q.x(), q.y());
            CHECK((near_species == 0 ? t::is_yellow(e) : t::is_red(e)));
        }
    }
}

TEST_CASE("a sphero-box is drawn at its dilated size and orientation", "[render][gl][poly]") {
    SceneStatic s;
    Frame f;
    s.R_i_m = 0.01;
    const double hx = 0.004, hy = 0.0015, hz = 0.0015, R = 0.001;
    t::add_box_shape(s.shapes, hx, hy, hz, R);
    // rotated by 90 degrees about z: the long axis along world y (quaternion w first)
    const Quat q(Eigen::AngleAxisd(3.14159265358979 / 2, Vec3::UnitZ()));
    t::add_grain(s, f, Vec3(0, 0, hz + R), hx + R, 0, 0, q);
    t::add_grain(s, f, Vec3(0.009, 0.009, 0.0015), 0.0015, 1); // a sphere, for framing
    RenderSettings st = t::small_settings(View::lab, 300, 300, Cut::none);
    st.lab_px_per_mm = 12;
    const Camera cam = t::camera_for(s, f, st);
    const cv::Mat img = t::render_frame(s, f, st, cam);
    auto px = [&](double x_mm, double y_mm) {
        const Vec3 p = cam.project_px(Vec3(x_mm / 1000, y_mm / 1000, 0));
        return t::at(img, p.x(), p.y());
    };
    const double long_mm = 1000 * (hx + R), short_mm = 1000 * (hy + R); // 5 and 2.5 mm
    CHECK(t::is_red(px(0, 0)));
    CHECK(t::is_red(px(0, long_mm - 0.25)));       // inside, along y (rotated)
    CHECK_FALSE(t::is_red(px(0, long_mm + 0.25))); // beyond the rounded end
    CHECK(t::is_red(px(short_mm - 0.25, 0)));
    CHECK_FALSE(t::is_red(px(short_mm + 0.25, 0)));
    CHECK_FALSE(t::is_red(px(long_mm - 0.25, 0))); // not along x
    // the rounded corner: the box corner of the core plus R diagonally is outside the grain
    const double c = 1000 * R / std::sqrt(2.0);
    CHECK(t::is_red(px(1000 * hy + 0.6 * c, 1000 * hx + 0.6 * c)));
    CHECK_FALSE(t::is_red(px(1000 * hy + 1.2 * c, 1000 * hx + 1.2 * c)));
    CHECK(t::near_color(px(-7, 7), st.lab_background, 2));
}

TEST_CASE("EGL surfaceless and OSMesa draw the same picture", "[render][gl][egl]") {
    SceneStatic s;
    Frame f;
    quadrant_scene(s, f);
    t::add_grain(s, f, Vec3(0, 0, 0.006), 0.003, 1);
    RenderSettings st = t::small_settings(View::iso, 200, 150, Cut::none);
    const Camera cam = t::camera_for(s, f, st);
    const cv::Mat a = t::render_frame(s, f, st, cam);
    st.gl = GlBackend::egl;
    const cv::Mat b = t::render_frame(s, f, st, cam);
    CHECK(t::shared_context(GlBackend::egl).info().renderer.find("llvmpipe") != std::string::npos);
    cv::Mat diff;
    cv::absdiff(a, b, diff);
    double mx = 0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &mx);
    CHECK(mx <= 2);
}

TEST_CASE("occlusion culling of hidden spheres changes no pixel", "[render][gl][cull]") {
    SceneStatic s;
    Frame f;
    s.R_i_m = 0.01;
    const double r = 0.0005;
    int k = 0;
    for (int iz = 0; iz < 8; ++iz)
        for (int ix = -10; ix <= 10; ++ix)
            for (int iy = -10; iy <= 10; ++iy, ++k)
                if (ix * ix + iy * iy < 100 - 10 * iz)
                    t::add_grain(s, f, Vec3(2.1 * r * ix, 2.1 * r * iy, r + 2.05 * r * iz),
                                 r * (0.9 + 0.1 * ((k * 7) % 3)), k % 2);
    for (View v : {View::iso, View::top}) {
        const RenderSettings st = t::small_settings(v, 320, 240, Cut::quarter);
        const Camera cam = t::camera_for(s, f, st);
        const cv::Mat on = t::render_frame(s, f, st, cam, true);
        const cv::Mat off = t::render_frame(s, f, st, cam, false);
        INFO("view " << to_string(v) << ", " << s.size() << " spheres");
        CHECK(cv::norm(on, off, cv::NORM_INF) == 0);
    }
}

TEST_CASE("occlusion culling of hidden polyhedra: fewer drawn, no pixel changed",
          "[render][gl][cull][poly]") {
    SceneStatic s;
    Frame f;
    s.R_i_m = 0.01;
    // boxes with a large rounding, so their inscribed spheres (the occluders) nearly tile a layer
    const double a = 0.0006, R = 0.5 * a;
    t::add_box_shape(s.shapes, a, a, a, R);
    t::add_box_shape(s.shapes, 1.2 * a, a, a, R);
    int k = 0;
    for (int iz = 0; iz < 6; ++iz)
        for (int ix = -5; ix <= 5; ++ix)
            for (int iy = -5; iy <= 5; ++iy, ++k)
                t::add_grain(s, f,
                             Vec3(2.5 * a * (ix + 0.5 * (iz % 2)), 2.5 * a * (iy + 0.5 * (iz % 2)),
                                  1.5 * a + 3.0 * a * iz),
                             2 * a, k % 2, k % 2,
                             Quat(Eigen::AngleAxisd(0.3 * k, Vec3(1, k % 3, 2).normalized())));
    const RenderSettings st = t::small_settings(View::top, 480, 360, Cut::none);
    const Camera cam = t::camera_for(s, f, st);
    BoundsAccumulator acc(s, st.frame_percentile);
    acc.add(f);
    const InstanceLayout layout(s);
    FrameInstances inst;
    build_instances(s, layout, f, st, inst);
    cv::Mat img[2];
    std::size_t drawn[2] = {0, 0};
    for (int cull = 0; cull < 2; ++cull) {
        Renderer r(t::shared_context(), st);
        r.set_occlusion_culling(cull == 1);
        r.set_scene(s, acc.bounds(), cam);
        img[cull] = r.render(inst, cam).clone();
        drawn[cull] = r.polyhedra_drawn();
    }
    INFO(s.size() << " grains, " << drawn[1] << " drawn after culling");
    CHECK(drawn[0] == s.size());
    // seen from above, most of the six staggered layers are hidden (the test is conservative)
    CHECK(drawn[1] < 3 * s.size() / 4);
    CHECK(drawn[1] > s.size() / 6);
    CHECK(cv::norm(img[0], img[1], cv::NORM_INF) == 0);
}

TEST_CASE("softpipe and other slow rasterisers are refused", "[render][gl]") {
    CHECK(renderer_accepted("llvmpipe (LLVM 15.0.6, 256 bits)"));
    CHECK(renderer_accepted("AMD Radeon RX 6600 (radeonsi, navi23, LLVM 15.0.6)"));
    CHECK_FALSE(renderer_accepted("softpipe"));
    CHECK_FALSE(renderer_accepted("Software Rasterizer"));
    CHECK_FALSE(renderer_accepted(""));
    std::string out;
    const std::string run = t::tmp_path("softpipe.h5");
    SceneStatic s;
    Frame f;
    quadrant_scene(s, f);
    t::write_run_file(run, s, {f});
    const int rc =
        t::run_pilelab("render " + run + " --size 64x48 -o " + t::tmp_path("softpipe.png"), out,
                       "GALLIUM_DRIVER=softpipe");
    CHECK(rc == 3); // the run failed (exit-code convention: README, "Commands")
    CHECK(out.find("softpipe") != std::string::npos);
}

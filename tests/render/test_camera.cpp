// SPDX-License-Identifier: MIT
// Cameras, framing, cuts and settings. No GL.
#include <algorithm>
#include <cmath>

#include <catch2/catch.hpp>

#include "render/camera.h"
#include "render/lab_scale.h"
#include "render/overlay.h"

#include "tests/render/render_fixture.h"

using namespace pilelab::render;

namespace {

/// A pile of grains on a ring of radius R (m) and a column of height H above z = 0.
void ring_scene(SceneStatic& s, Frame& f, double R, double H) {
    for (int k = 0; k < 200; ++k) {
        const double a = 2 * 3.14159265358979 * k / 200;
        test::add_grain(s, f, Vec3(R * std::cos(a), R * std::sin(a), 0.001 + H * (k % 5) / 4),
                        0.001, k % 2);
    }
}

} // namespace

TEST_CASE("lab camera: axis at the image centre, +x right, +y up, known scale",
          "[render][camera][lab]") {
    SceneStatic s;
    Frame f;
    ring_scene(s, f, 0.02, 0.005);
    RenderSettings st = test::small_settings(View::lab, 400, 300);
    st.lab_px_per_mm = 5;
    const Camera cam = test::camera_for(s, f, st);
    const LabScale ls = lab_scale(cam);
    CHECK(ls.px_per_mm == Approx(5));
    CHECK(ls.center_px[0] == Approx(199.5));
    CHECK(ls.center_px[1] == Approx(149.5));
    // a point 10 mm along +x and 4 mm along +y, at any height
    for (double z : {0.0, 0.004}) {
        const Vec3 p = cam.project_px(Vec3(0.010, 0.004, z));
        CHECK(p.x() == Approx(199.5 + 50).margin(1e-6));
        CHECK(p.y() == Approx(149.5 - 20).margin(1e-6));
    }
    // automatic scale: the pile fits with its margin
    st.lab_px_per_mm = 0;
    const Camera c2 = test::camera_for(s, f, st);
    const double ppm = lab_scale(c2).px_per_mm;
    // r_max = R + radius = 21 mm; plus the free band for measure-pile: 6 grain diameters
    // (6 x 10 mm), held within 15-50 % of r_max
    const double band_mm = std::clamp(6 * 10.0, 0.15 * 21, 0.5 * 21);
    CHECK(ppm * ((20 + 1) * st.margin + band_mm) == Approx(150).epsilon(1e-6));
}

TEST_CASE("framing: every point of the pile's bounding cylinder is in the picture",
          "[render][camera]") {
    SceneStatic s;
    Frame f;
    ring_scene(s, f, 0.03, 0.02);
    BoundsAccumulator acc(s, 99.5);
    acc.add(f);
    const SceneBounds b = acc.bounds();
    for (View v : {View::iso, View::top, View::side, View::lab}) {
        for (Projection pr : {Projection::orthographic, Projection::perspective}) {
            if (v == View::lab && pr == Projection::perspective) continue;
            RenderSettings st;
            st.view = v;
            st.projection = pr;
            st.width_px = 320;
            st.height_px = 200;
            st = resolved(st);
            const Camera c = frame_camera(st, b);
            double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
            for (int k = 0; k < 64; ++k) {
                const double a = 2 * 3.14159265358979 * k / 64;
                for (double z : {b.z_min_m, b.z_max_m}) {
                    const Vec3 p =
                        c.project_px(Vec3(b.r_max_m * std::cos(a), b.r_max_m * std::sin(a), z));
                    xmin = std::min(xmin, p.x());
                    xmax = std::max(xmax, p.x());
                    ymin = std::min(ymin, p.y());
                    ymax = std::max(ymax, p.y());
                    CHECK(p.z() > c.near_m);
                    CHECK(p.z() < c.far_m);
                }
            }
            INFO("view " << to_string(v) << " " << to_string(pr));
            CHECK(xmin >= -0.5);
            CHECK(ymin >= -0.5);
            CHECK(xmax <= 319.5);
            CHECK(ymax <= 199.5);
            // and it is not lost in the middle: one extent fills most of its side
            // (the lab view leaves a band of up to r_max / 2 around the pile for measure-pile)
            CHECK(std::max((xmax - xmin) / 320, (ymax - ymin) / 200) >
                  (v == View::lab ? 0.6 : 0.75));
        }
    }
}

TEST_CASE("framing ignores far outliers (percentile of the radius)", "[render][camera]") {
    SceneStatic s;
    Frame f;
    ring_scene(s, f, 0.01, 0.002);
    test::add_grain(s, f, Vec3(1.0, 0, 0.001), 0.001, 0); // one grain thrown 1 m away
    BoundsAccumulator acc(s, 99.5);
    acc.add(f);
    CHECK(acc.bounds().r_max_m == Approx(0.011).margin(1e-9));
    BoundsAccumulator all(s, 100);
    all.add(f);
    CHECK(all.bounds().r_max_m == Approx(1.001));
}

TEST_CASE("time lapse bounds are the maximum over frames", "[render][camera]") {
    SceneStatic s;
    Frame f0, f1;
    ring_scene(s, f0, 0.01, 0.03); // a tall column
    Frame tmp;
    SceneStatic s1;
    ring_scene(s1, f1, 0.04, 0.002); // a wide, flat pile
    BoundsAccumulator acc(s, 99.5);
    acc.add(f0);
    acc.add(f1);
    const SceneBounds b = acc.bounds();
    CHECK(b.r_max_m == Approx(0.041));
    CHECK(b.z_max_m == Approx(0.032));
}

TEST_CASE("cuts: quarter removes x>0 and y>0, half removes y>0", "[render][cut]") {
    CHECK(is_cut(Cut::quarter, Vec3(1, 1, 0)));
    CHECK_FALSE(is_cut(Cut::quarter, Vec3(1, -1, 0)));
    CHECK_FALSE(is_cut(Cut::quarter, Vec3(-1, 1, 0)));
    CHECK_FALSE(is_cut(Cut::quarter, Vec3(-1, -1, 0)));
    CHECK(is_cut(Cut::half, Vec3(-1, 1, 0)));
    CHECK_FALSE(is_cut(Cut::half, Vec3(1, -1, 0)));
    CHECK_FALSE(is_cut(Cut::none, Vec3(1, 1, 0)));
    RenderSettings s;
    s.view = View::iso;
    CHECK(resolved(s).cut == Cut::quarter);
    s.view = View::side;
    CHECK(resolved(s).cut == Cut::half);
    s.view = View::lab;
    CHECK(resolved(s).cut == Cut::none);
    CHECK(resolved(s).base_grains == BaseGrains::hide);
}

TEST_CASE("settings name the bad option", "[render][settings]") {
    auto fails_with = [](RenderSettings s, const std::string& key) {
        try {
            s.validate();
        } catch (const pilelab::sim::SettingsError& e) {
            return e.key() == key;
        }
        return false;
    };
    RenderSettings s;
    CHECK_NOTHROW(s.validate());
    s.width_px = 4;
    CHECK(fails_with(s, "--size"));
    s = RenderSettings{};
    s.species_colors.clear();
    CHECK(fails_with(s, "--colors"));
    s = RenderSettings{};
    s.view = View::custom;
    s.custom_dir = Vec3(0, 0, 1);
    s.custom_up = Vec3(0, 0, 2);
    CHECK(fails_with(s, "--camera-up"));
    s = RenderSettings{};
    s.view = View::lab;
    s.projection = Projection::perspective;
    CHECK(fails_with(s, "--projection"));
}

TEST_CASE("scale bar: 1-2-5 lengths of about a fifth of the width", "[render][overlay]") {
    CHECK(nice_length(0.0123) == Approx(0.01));
    CHECK(nice_length(0.0049) == Approx(0.002));
    CHECK(nice_length(0.06) == Approx(0.05));
    Camera c;
    c.projection = Projection::orthographic;
    c.width_px = 1000;
    c.height_px = 500;
    c.half_height_m = 0.025; // 10 px/mm, 100 mm wide
    const ScaleBar b = make_scale_bar(c);
    CHECK(b.length_m == Approx(0.02));
    CHECK(b.length_px == Approx(200));
    CHECK(b.p1_px.x - b.p0_px.x == Approx(200));
    CHECK(b.label == "20 mm");
}

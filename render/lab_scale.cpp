// SPDX-License-Identifier: MIT
// Lab-view scale and its JSON sidecar.
#include "render/lab_scale.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "data/json.h"

namespace pilelab::render {
namespace {

std::string num(double v) {
    if (!std::isfinite(v)) return "null";
    char b[40];
    std::snprintf(b, sizeof b, "%.10g", v);
    return b;
}

using data::Json;
std::string quote(const std::string& s) {
    return Json::quote(s);
}

} // namespace

LabScale lab_scale(const Camera& cam) {
    LabScale s;
    s.px_per_mm = cam.px_per_m(1.0) / 1000;
    const Vec3 c = cam.project_px(Vec3(0, 0, cam.target_m.z()));
    s.center_px[0] = c.x();
    s.center_px[1] = c.y();
    s.image_size[0] = cam.width_px;
    s.image_size[1] = cam.height_px;
    s.bar = make_scale_bar(cam);
    return s;
}

std::string to_json(const LabScale& s) {
    std::ostringstream j;
    auto pair = [](const std::string& a, const std::string& b) {
        std::ostringstream o;
        o << "[" << a << ", " << b << "]";
        return o.str();
    };
    const auto& bg = s.background;
    j << "{\n"
      << "  \"view\": \"lab\",\n"
      << "  \"px_per_mm\": " << num(s.px_per_mm) << ",\n"
      << "  \"center_px\": " << pair(num(s.center_px[0]), num(s.center_px[1])) << ",\n"
      << "  \"image_size\": "
      << pair(std::to_string(s.image_size[0]), std::to_string(s.image_size[1])) << ",\n"
      << "  \"R_i_mm\": " << num(s.R_i_mm) << ",\n"
      << "  \"source\": " << quote(s.source) << ",\n"
      << "  \"frame\": " << s.frame << ",\n"
      << "  \"time_s\": " << num(s.time_s) << ",\n"
      << "  \"z_ref_mm\": " << num(s.z_ref_mm) << ",\n"
      << "  \"projection\": \"orthographic, top-down\",\n"
      << "  \"axes\": \"image +x = world +x, image up = world +y; x_px = center_px[0] + "
         "px_per_mm * x_mm, y_px = center_px[1] - px_per_mm * y_mm\",\n"
      << "  \"pixel_convention\": \"origin top-left, x right, y down, pixel (i, j) centred at "
         "(i, j)\",\n"
      << "  \"background_rgb\": [" << int{bg.r} << ", " << int{bg.g} << ", " << int{bg.b} << "],\n"
      << "  \"scale_bar\": {\"length_mm\": " << num(1000 * s.bar.length_m)
      << ", \"p0_px\": " << pair(num(s.bar.p0_px.x), num(s.bar.p0_px.y))
      << ", \"p1_px\": " << pair(num(s.bar.p1_px.x), num(s.bar.p1_px.y)) << "}\n"
      << "}\n";
    return j.str();
}

std::string json_path_for(const std::string& png) {
    return std::filesystem::path(png).replace_extension(".json").string();
}

} // namespace pilelab::render

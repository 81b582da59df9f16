// SPDX-License-Identifier: MIT
// GLSL 3.30 core sources of the render passes (shaders.cpp): sphere impostors, sphero-polyhedron
// meshes, their shadow-map variants, screen-space ambient occlusion, lighting and the final
// anti-aliasing pass that also flips the image to top-row-first.
#pragma once

#include <string>

namespace pilelab::render::shaders {

std::string sphere_vs();
std::string proxy_vs();
std::string proxy_fs(bool write_depth);
std::string hiz_fs();
std::string sphere_fs();
std::string poly_vs();
std::string poly_fs(bool shadow_pass);
std::string fullscreen_vs();
std::string ao_fs();
std::string composite_fs(bool ambient_occlusion, bool shadows);
std::string present_fs(int mode);

} // namespace pilelab::render::shaders

// SPDX-License-Identifier: MIT
// The back-end independent part of the GL context: function loading and the renderer check.
#include "render/gl_context.h"

#include <algorithm>
#include <cctype>

namespace pilelab::render {

std::unique_ptr<GlContext> make_osmesa_context(); // gl_context_osmesa.cpp
std::unique_ptr<GlContext> make_egl_context();    // gl_context_egl.cpp

const char* to_string(GlBackend b) {
    return b == GlBackend::osmesa ? "osmesa" : "egl";
}

bool renderer_accepted(const std::string& gl_renderer) {
    std::string r = gl_renderer;
    std::transform(r.begin(), r.end(), r.begin(), [](unsigned char c) { return std::tolower(c); });
    if (r.find("llvmpipe") != std::string::npos) return true;
    for (const char* slow : {"softpipe", "swrast", "software", "lavapipe"})
        if (r.find(slow) != std::string::npos) return false;
    return !r.empty();
}

void GlContext::init_api(GlApi::ProcLoader loader) {
    gl_.load(loader);
    auto str = [&](GLenum e) {
        const GLubyte* s = gl_.GetString(e);
        return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
    };
    info_.renderer = str(GL_RENDERER);
    info_.version = str(GL_VERSION);
    info_.vendor = str(GL_VENDOR);
    info_.glsl = str(GL_SHADING_LANGUAGE_VERSION);
    if (!renderer_accepted(info_.renderer))
        throw GlError("the OpenGL renderer is \"" + info_.renderer +
                      "\", which is too slow for pilelab render; use Mesa's llvmpipe (unset "
                      "GALLIUM_DRIVER or set GALLIUM_DRIVER=llvmpipe) or a hardware driver");
}

std::unique_ptr<GlContext> make_gl_context(GlBackend backend) {
    return backend == GlBackend::osmesa ? make_osmesa_context() : make_egl_context();
}

} // namespace pilelab::render

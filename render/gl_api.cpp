// SPDX-License-Identifier: MIT
// Loading the GL function table through a context's GetProcAddress.
#include "render/gl_api.h"

#include <cstdio>

namespace pilelab::render {

void GlApi::load(ProcLoader get_proc) {
#define PILELAB_GL_LOAD(type, name)                                                                \
    name = reinterpret_cast<type>(get_proc("gl" #name));                                           \
    if (!name) throw GlError("OpenGL function gl" #name " is not available from the context");
    PILELAB_GL_FUNCTIONS(PILELAB_GL_LOAD)
#undef PILELAB_GL_LOAD
}

void GlApi::check(const char* where) const {
    const GLenum e = GetError();
    if (e == GL_NO_ERROR) return;
    char b[32];
    std::snprintf(b, sizeof b, "0x%04x", static_cast<unsigned>(e));
    throw GlError(std::string(where) + ": OpenGL error " + b);
}

} // namespace pilelab::render

// SPDX-License-Identifier: MIT
// RAII owners for GL objects (buffers, textures, vertex arrays, framebuffers, programs), bound to
// the GlApi table of the context that made them. They must be destroyed while that context is
// current; the Renderer owns them and is destroyed before its context.
#pragma once

#include <string>
#include <utility>

#include "render/gl_api.h"

namespace pilelab::render {

/// A GL name plus the function that deletes it.
template <class Deleter>
class GlName {
public:
    GlName() = default;
    GlName(const GlApi* gl, GLuint id) : gl_(gl), id_(id) {}
    ~GlName() { reset(); }
    GlName(GlName&& o) noexcept : gl_(o.gl_), id_(std::exchange(o.id_, 0)) {}
    GlName& operator=(GlName&& o) noexcept {
        if (this != &o) {
            reset();
            gl_ = o.gl_;
            id_ = std::exchange(o.id_, 0);
        }
        return *this;
    }
    GlName(const GlName&) = delete;
    GlName& operator=(const GlName&) = delete;
    GLuint id() const { return id_; }
    explicit operator bool() const { return id_ != 0; }
    void reset() {
        if (id_ && gl_) Deleter{}(*gl_, id_);
        id_ = 0;
    }

private:
    const GlApi* gl_ = nullptr;
    GLuint id_ = 0;
};

struct DeleteBuffer {
    void operator()(const GlApi& gl, GLuint id) const { gl.DeleteBuffers(1, &id); }
};
struct DeleteTexture {
    void operator()(const GlApi& gl, GLuint id) const { gl.DeleteTextures(1, &id); }
};
struct DeleteVertexArray {
    void operator()(const GlApi& gl, GLuint id) const { gl.DeleteVertexArrays(1, &id); }
};
struct DeleteFramebuffer {
    void operator()(const GlApi& gl, GLuint id) const { gl.DeleteFramebuffers(1, &id); }
};
struct DeleteProgram {
    void operator()(const GlApi& gl, GLuint id) const { gl.DeleteProgram(id); }
};

using GlBuffer = GlName<DeleteBuffer>;
using GlTexture = GlName<DeleteTexture>;
using GlVertexArray = GlName<DeleteVertexArray>;
using GlFramebuffer = GlName<DeleteFramebuffer>;
using GlProgram = GlName<DeleteProgram>;

GlBuffer make_buffer(const GlApi& gl);
GlVertexArray make_vertex_array(const GlApi& gl);
/// A 2D texture of `internal_format` with nearest or linear filtering, clamped to the edge.
GlTexture make_texture_2d(const GlApi& gl, int width_px, int height_px, GLenum internal_format,
                          GLenum format, GLenum type, bool linear);
/// Compiles and links a program; `name` appears in the error message with the GLSL log.
GlProgram make_program(const GlApi& gl, const std::string& name, const std::string& vertex_src,
                       const std::string& fragment_src);

/// An FBO with up to three colour attachments and an optional depth texture.
struct FramebufferSpec {
    int width_px = 0, height_px = 0;
    GLuint color[3] = {0, 0, 0}; ///< textures (0 = unused)
    GLuint depth = 0;            ///< depth texture (0 = none)
};
GlFramebuffer make_framebuffer(const GlApi& gl, const FramebufferSpec& spec, const char* name);

} // namespace pilelab::render

// SPDX-License-Identifier: MIT
// Creation of GL objects with error checks (shader logs, FBO completeness).
#include "render/gl_objects.h"

#include <vector>

namespace pilelab::render {

GlBuffer make_buffer(const GlApi& gl) {
    GLuint id = 0;
    gl.GenBuffers(1, &id);
    return GlBuffer(&gl, id);
}

GlVertexArray make_vertex_array(const GlApi& gl) {
    GLuint id = 0;
    gl.GenVertexArrays(1, &id);
    return GlVertexArray(&gl, id);
}

GlTexture make_texture_2d(const GlApi& gl, int width_px, int height_px, GLenum internal_format,
                          GLenum format, GLenum type, bool linear) {
    GLuint id = 0;
    gl.GenTextures(1, &id);
    GlTexture t(&gl, id);
    gl.BindTexture(GL_TEXTURE_2D, id);
    gl.TexImage2D(GL_TEXTURE_2D, 0, static_cast<GLint>(internal_format), width_px, height_px, 0,
                  format, type, nullptr);
    const GLint f = linear ? GL_LINEAR : GL_NEAREST;
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, f);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, f);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    gl.BindTexture(GL_TEXTURE_2D, 0);
    gl.check("creating a texture");
    return t;
}

namespace {

GLuint compile(const GlApi& gl, GLenum kind, const std::string& src, const std::string& name) {
    const GLuint s = gl.CreateShader(kind);
    const char* p = src.c_str();
    gl.ShaderSource(s, 1, &p, nullptr);
    gl.CompileShader(s);
    GLint ok = 0;
    gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        GLint n = 0;
        gl.GetShaderiv(s, GL_INFO_LOG_LENGTH, &n);
        std::vector<char> log(static_cast<std::size_t>(n) + 1, '\0');
        gl.GetShaderInfoLog(s, n, nullptr, log.data());
        gl.DeleteShader(s);
        throw GlError("shader " + name + (kind == GL_VERTEX_SHADER ? " (vertex)" : " (fragment)") +
                      " does not compile:\n" + log.data());
    }
    return s;
}

} // namespace

GlProgram make_program(const GlApi& gl, const std::string& name, const std::string& vertex_src,
                       const std::string& fragment_src) {
    const GLuint vs = compile(gl, GL_VERTEX_SHADER, vertex_src, name);
    GLuint fs = 0;
    try {
        fs = compile(gl, GL_FRAGMENT_SHADER, fragment_src, name);
    } catch (...) {
        gl.DeleteShader(vs);
        throw;
    }
    GlProgram prog(&gl, gl.CreateProgram());
    gl.AttachShader(prog.id(), vs);
    gl.AttachShader(prog.id(), fs);
    gl.LinkProgram(prog.id());
    gl.DeleteShader(vs);
    gl.DeleteShader(fs);
    GLint ok = 0;
    gl.GetProgramiv(prog.id(), GL_LINK_STATUS, &ok);
    if (!ok) {
        GLint n = 0;
        gl.GetProgramiv(prog.id(), GL_INFO_LOG_LENGTH, &n);
        std::vector<char> log(static_cast<std::size_t>(n) + 1, '\0');
        gl.GetProgramInfoLog(prog.id(), n, nullptr, log.data());
        throw GlError("shader program " + name + " does not link:\n" + log.data());
    }
    return prog;
}

GlFramebuffer make_framebuffer(const GlApi& gl, const FramebufferSpec& spec, const char* name) {
    GLuint id = 0;
    gl.GenFramebuffers(1, &id);
    GlFramebuffer fb(&gl, id);
    gl.BindFramebuffer(GL_FRAMEBUFFER, id);
    GLenum bufs[3];
    int n = 0;
    for (int i = 0; i < 3; ++i) {
        if (!spec.color[i]) continue;
        gl.FramebufferTexture2D(GL_FRAMEBUFFER, static_cast<GLenum>(GL_COLOR_ATTACHMENT0 + i),
                                GL_TEXTURE_2D, spec.color[i], 0);
        bufs[n++] = static_cast<GLenum>(GL_COLOR_ATTACHMENT0 + i);
    }
    if (spec.depth)
        gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, spec.depth, 0);
    if (n > 0) {
        gl.DrawBuffers(n, bufs);
    } else {
        const GLenum none = GL_NONE;
        gl.DrawBuffers(1, &none);
        gl.ReadBuffer(GL_NONE);
    }
    const GLenum st = gl.CheckFramebufferStatus(GL_FRAMEBUFFER);
    gl.BindFramebuffer(GL_FRAMEBUFFER, 0);
    if (st != GL_FRAMEBUFFER_COMPLETE)
        throw GlError(std::string("framebuffer ") + name + " (" + std::to_string(spec.width_px) +
                      "x" + std::to_string(spec.height_px) + ") is incomplete");
    return fb;
}

} // namespace pilelab::render

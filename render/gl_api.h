// SPDX-License-Identifier: MIT
// The OpenGL 3.3 core functions the renderer calls, loaded through the context's
// GetProcAddress into a table. No code calls a gl* symbol directly: OSMesa and EGL (libglvnd)
// both export gl* entry points with different dispatch, so linking them into one process and
// calling the symbols would pick one of them at link time. The table makes the back end a run-time
// choice.
#pragma once

#include <stdexcept>
#include <string>

#include <GL/glcorearb.h>

namespace pilelab::render {

// GL 1.1 entry points under our own names: <GL/gl.h> (pulled in by <GL/osmesa.h>) defines
// GL_VERSION_1_1, which makes glcorearb.h skip their PFN typedefs.
using PfnDrawArrays = void(APIENTRYP)(GLenum mode, GLint first, GLsizei count);
using PfnDrawElements = void(APIENTRYP)(GLenum mode, GLsizei count, GLenum type,
                                        const void* indices);
using PfnGenTextures = void(APIENTRYP)(GLsizei n, GLuint* textures);
using PfnBindTexture = void(APIENTRYP)(GLenum target, GLuint texture);
using PfnDeleteTextures = void(APIENTRYP)(GLsizei n, const GLuint* textures);

/// A GL or context failure (no llvmpipe, a shader that does not compile, an incomplete FBO).
class GlError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// X(type, name): every entry the renderer uses.
#define PILELAB_GL_FUNCTIONS(X)                                                                    \
    X(PFNGLGETSTRINGPROC, GetString)                                                               \
    X(PFNGLGETINTEGERVPROC, GetIntegerv)                                                           \
    X(PFNGLGETERRORPROC, GetError)                                                                 \
    X(PFNGLVIEWPORTPROC, Viewport)                                                                 \
    X(PFNGLCLEARCOLORPROC, ClearColor)                                                             \
    X(PFNGLCLEARDEPTHPROC, ClearDepth)                                                             \
    X(PFNGLCLEARPROC, Clear)                                                                       \
    X(PFNGLENABLEPROC, Enable)                                                                     \
    X(PFNGLDISABLEPROC, Disable)                                                                   \
    X(PFNGLDEPTHFUNCPROC, DepthFunc)                                                               \
    X(PFNGLDEPTHMASKPROC, DepthMask)                                                               \
    X(PFNGLCOLORMASKPROC, ColorMask)                                                               \
    X(PFNGLCULLFACEPROC, CullFace)                                                                 \
    X(PFNGLPIXELSTOREIPROC, PixelStorei)                                                           \
    X(PFNGLREADPIXELSPROC, ReadPixels)                                                             \
    X(PFNGLREADBUFFERPROC, ReadBuffer)                                                             \
    X(PFNGLFINISHPROC, Finish)                                                                     \
    X(PfnDrawArrays, DrawArrays)                                                                   \
    X(PFNGLDRAWARRAYSINSTANCEDPROC, DrawArraysInstanced)                                           \
    X(PfnDrawElements, DrawElements)                                                               \
    X(PFNGLMULTIDRAWELEMENTSPROC, MultiDrawElements)                                               \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                                                   \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                                                   \
    X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                                             \
    X(PFNGLGENBUFFERSPROC, GenBuffers)                                                             \
    X(PFNGLBINDBUFFERPROC, BindBuffer)                                                             \
    X(PFNGLBUFFERDATAPROC, BufferData)                                                             \
    X(PFNGLBUFFERSUBDATAPROC, BufferSubData)                                                       \
    X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                                                       \
    X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)                                           \
    X(PFNGLVERTEXATTRIBIPOINTERPROC, VertexAttribIPointer)                                         \
    X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)                                   \
    X(PFNGLVERTEXATTRIBDIVISORPROC, VertexAttribDivisor)                                           \
    X(PFNGLCREATESHADERPROC, CreateShader)                                                         \
    X(PFNGLSHADERSOURCEPROC, ShaderSource)                                                         \
    X(PFNGLCOMPILESHADERPROC, CompileShader)                                                       \
    X(PFNGLGETSHADERIVPROC, GetShaderiv)                                                           \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                                                 \
    X(PFNGLDELETESHADERPROC, DeleteShader)                                                         \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram)                                                       \
    X(PFNGLATTACHSHADERPROC, AttachShader)                                                         \
    X(PFNGLLINKPROGRAMPROC, LinkProgram)                                                           \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                                                         \
    X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                                               \
    X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                                                       \
    X(PFNGLUSEPROGRAMPROC, UseProgram)                                                             \
    X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                                             \
    X(PFNGLUNIFORM1IPROC, Uniform1i)                                                               \
    X(PFNGLUNIFORM1FPROC, Uniform1f)                                                               \
    X(PFNGLUNIFORM2FPROC, Uniform2f)                                                               \
    X(PFNGLUNIFORM2IPROC, Uniform2i)                                                               \
    X(PFNGLUNIFORM3FPROC, Uniform3f)                                                               \
    X(PFNGLUNIFORM4FPROC, Uniform4f)                                                               \
    X(PFNGLUNIFORM3FVPROC, Uniform3fv)                                                             \
    X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)                                                 \
    X(PfnGenTextures, GenTextures)                                                                 \
    X(PfnBindTexture, BindTexture)                                                                 \
    X(PFNGLTEXIMAGE2DPROC, TexImage2D)                                                             \
    X(PFNGLTEXPARAMETERIPROC, TexParameteri)                                                       \
    X(PFNGLTEXBUFFERPROC, TexBuffer)                                                               \
    X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                                                       \
    X(PfnDeleteTextures, DeleteTextures)                                                           \
    X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                                                   \
    X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                                                   \
    X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)                                         \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)                                     \
    X(PFNGLDRAWBUFFERSPROC, DrawBuffers)                                                           \
    X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)

/// The function table. Members are named after the GL function without its "gl" prefix.
struct GlApi {
#define PILELAB_GL_MEMBER(type, name) type name = nullptr;
    PILELAB_GL_FUNCTIONS(PILELAB_GL_MEMBER)
#undef PILELAB_GL_MEMBER

    /// Resolves every entry with `get_proc`; throws GlError naming the first missing one.
    using ProcLoader = void* (*)(const char* name);
    void load(ProcLoader get_proc);
    /// Throws GlError("<where>: GL error 0x...") if glGetError reports one.
    void check(const char* where) const;
};

} // namespace pilelab::render

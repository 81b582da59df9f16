// SPDX-License-Identifier: MIT
// The EGL back end: Mesa's surfaceless platform (EGL_MESA_platform_surfaceless), no window
// system and no surface; the context is made current with EGL_NO_SURFACE.
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <memory>
#include <string>

#include "render/gl_context.h"

namespace pilelab::render {
namespace {

void* egl_proc(const char* name) {
    return reinterpret_cast<void*>(eglGetProcAddress(name));
}

std::string egl_error(const char* what) {
    char b[16];
    std::snprintf(b, sizeof b, "0x%04x", static_cast<unsigned>(eglGetError()));
    return std::string("EGL: ") + what + " failed (error " + b + ")";
}

class EglContext final : public GlContext {
public:
    EglContext() {
        dpy_ = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (dpy_ == EGL_NO_DISPLAY)
            throw GlError(egl_error("eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA)") +
                          "; is libegl-mesa0 installed? try --gl osmesa");
        if (!eglInitialize(dpy_, nullptr, nullptr)) throw GlError(egl_error("eglInitialize"));
        if (!eglBindAPI(EGL_OPENGL_API)) throw GlError(egl_error("eglBindAPI(EGL_OPENGL_API)"));
        const EGLint cfg_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                      EGL_OPENGL_BIT, EGL_NONE};
        EGLConfig cfg = nullptr;
        EGLint n = 0;
        if (!eglChooseConfig(dpy_, cfg_attribs, &cfg, 1, &n) || n < 1) cfg = nullptr;
        const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      3,
                                      EGL_CONTEXT_MINOR_VERSION,
                                      3,
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                      EGL_NONE};
        ctx_ = eglCreateContext(dpy_, cfg, EGL_NO_CONTEXT, ctx_attribs);
        if (ctx_ == EGL_NO_CONTEXT) throw GlError(egl_error("eglCreateContext (GL 3.3 core)"));
        make_current();
        init_api(&egl_proc);
    }
    ~EglContext() override {
        if (dpy_ != EGL_NO_DISPLAY) {
            eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            if (ctx_ != EGL_NO_CONTEXT) eglDestroyContext(dpy_, ctx_);
            eglTerminate(dpy_);
        }
    }
    GlBackend backend() const override { return GlBackend::egl; }
    void make_current() override {
        if (!eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_))
            throw GlError(egl_error("eglMakeCurrent (surfaceless)"));
    }

private:
    EGLDisplay dpy_ = EGL_NO_DISPLAY;
    EGLContext ctx_ = EGL_NO_CONTEXT;
};

} // namespace

std::unique_ptr<GlContext> make_egl_context() {
    return std::make_unique<EglContext>();
}

} // namespace pilelab::render

// SPDX-License-Identifier: MIT
// The OSMesa back end: a GL core context whose window buffer is a tiny dummy (the renderer
// draws into its own FBOs).
#include <array>
#include <memory>

#include <GL/osmesa.h>

#include "render/gl_context.h"

namespace pilelab::render {
namespace {

void* osmesa_proc(const char* name) {
    return reinterpret_cast<void*>(OSMesaGetProcAddress(name));
}

class OsMesaContext final : public GlContext {
public:
    OsMesaContext() {
        const int attribs[] = {OSMESA_FORMAT,
                               OSMESA_RGBA,
                               OSMESA_DEPTH_BITS,
                               0,
                               OSMESA_PROFILE,
                               OSMESA_CORE_PROFILE,
                               OSMESA_CONTEXT_MAJOR_VERSION,
                               3,
                               OSMESA_CONTEXT_MINOR_VERSION,
                               3,
                               0};
        ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
        if (!ctx_)
            throw GlError("OSMesa: cannot create a GL 3.3 core context (is libosmesa6 from Mesa "
                          "with llvmpipe installed? try --gl egl)");
        make_current();
        init_api(&osmesa_proc);
    }
    ~OsMesaContext() override {
        if (ctx_) OSMesaDestroyContext(ctx_);
    }
    GlBackend backend() const override { return GlBackend::osmesa; }
    void make_current() override {
        if (!OSMesaMakeCurrent(ctx_, dummy_.data(), GL_UNSIGNED_BYTE, 4, 4))
            throw GlError("OSMesa: OSMesaMakeCurrent failed");
    }

private:
    OSMesaContext ctx_ = nullptr;
    std::array<unsigned char, 4 * 4 * 4> dummy_{};
};

} // namespace

std::unique_ptr<GlContext> make_osmesa_context() {
    return std::make_unique<OsMesaContext>();
}

} // namespace pilelab::render

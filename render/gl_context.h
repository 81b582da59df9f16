// SPDX-License-Identifier: MIT
// A headless OpenGL context behind a small interface: OSMesa, or EGL on Mesa's surfaceless
// platform (the successor: upstream Mesa has removed OSMesa). Both give GL 3.3+ core on
// llvmpipe; the renderer draws into its own framebuffer objects, so the context needs no window
// surface. Creating a context refuses softpipe and other slow software rasterisers.
#pragma once

#include <memory>
#include <string>

#include "render/gl_api.h"

namespace pilelab::render {

enum class GlBackend { osmesa, egl };
const char* to_string(GlBackend b);

/// What the context reports about itself (GL_RENDERER etc.).
struct GlInfo {
    std::string renderer, version, vendor, glsl;
};

class GlContext {
public:
    virtual ~GlContext() = default;
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    virtual GlBackend backend() const = 0;
    /// Makes this context current on the calling thread.
    virtual void make_current() = 0;
    const GlApi& gl() const { return gl_; }
    const GlInfo& info() const { return info_; }

protected:
    GlContext() = default;
    /// Loads the table and fills info_; throws GlError for softpipe and unknown software
    /// rasterisers (GL_RENDERER must contain "llvmpipe" or name a hardware driver).
    void init_api(GlApi::ProcLoader loader);

private:
    GlApi gl_;
    GlInfo info_;
};

/// Creates a current, headless GL 3.3+ core context. Throws GlError with the reason.
std::unique_ptr<GlContext> make_gl_context(GlBackend backend);

/// True if GL_RENDERER names a rasteriser pilelab accepts (llvmpipe or hardware; not softpipe,
/// swrast or the D3D12/Zink software fallbacks).
bool renderer_accepted(const std::string& gl_renderer);

} // namespace pilelab::render

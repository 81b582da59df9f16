// SPDX-License-Identifier: MIT
// The GL renderer: a deferred pipeline into framebuffer objects.
//   1. shadow map from the key light: polyhedron meshes and light-facing octagons for spheres
//   2. sphere proxies (inscribed octagons, early depth test) at half resolution, and a
//      max-depth pyramid of them, which culls hidden spheres before the exact impostor pass
//   3. geometry pass into the G-buffer (albedo, normal + material, depth): polyhedron meshes and
//      exact sphere impostors (ray-sphere intersection, gl_FragDepth)
//   4. screen-space ambient occlusion at half resolution
//   5. lighting (ambient and fill x AO, key light x shadow, specular)
//   6. present: an edge blend (FXAA's subpixel step) or a 2x2 supersampling average, flipped to
//   top-row-first, read back.
// Static geometry (polyhedron meshes, fixed base grains, base plate) is uploaded once by
// set_scene(); a frame uploads only its instance arrays. GPU buffers and the readback image are
// reused between frames.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "render/camera.h"
#include "render/gl_context.h"
#include "render/gl_objects.h"
#include "render/instances.h"
#include "render/scene_data.h"
#include "render/settings.h"
#include "render/sphero_mesh.h"

namespace pilelab::render {

/// Wall times of the last render() call (s).
struct RenderTimes {
    double upload_s = 0;   ///< instance buffers
    double draw_s = 0;     ///< all GL passes until glFinish
    double readback_s = 0; ///< glReadPixels and conversion to BGR
    double total_s = 0;
};

class Renderer {
public:
    /// `settings` must be resolved and valid; the context must stay alive and current.
    Renderer(GlContext& ctx, const RenderSettings& settings);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    /// Uploads the static geometry. Polyhedra are tessellated finely enough for `camera` (which
    /// must then be the camera of the following frames, or one at least as far away).
    void set_scene(const SceneStatic& scene, const SceneBounds& bounds, const Camera& camera);
    /// Draws one frame. The returned image (CV_8UC3, BGR, top row first) stays valid until the
    /// next call; callers may draw annotations on it.
    cv::Mat& render(const FrameInstances& instances, const Camera& camera);

    const RenderTimes& last_times() const { return times_; }
    /// Occlusion culling of hidden grains (on by default; off only to test that it changes
    /// nothing in the picture).
    void set_occlusion_culling(bool on) { cull_ = on; }
    /// Polyhedron instances drawn in the last frame (after culling and the cut).
    std::size_t polyhedra_drawn() const { return poly_drawn_; }
    std::size_t mesh_triangles() const { return mesh_indices_ / 3; }
    const GlInfo& gl_info() const { return ctx_.info(); }

private:
    struct Programs;
    void make_targets();
    void upload_instances(const FrameInstances& inst);
    /// A buffer texture (GL_TEXTURE_BUFFER) whose storage grows as needed.
    struct TexBuffer {
        GlBuffer buf;
        GlTexture tex;
        std::size_t capacity_bytes = 0;
    };
    void make_tex_buffer(TexBuffer& t, GLenum format);
    void upload(TexBuffer& t, const void* data, std::size_t bytes);
    void ensure_quad_indices(std::size_t spheres);
    /// Draws `n` spheres of the buffers bound as u_xyzr / u_rgba as quads (2 triangles each).
    void draw_quads(std::size_t n);
    void bind_spheres(bool fixed, GLuint program);
    void draw_mesh(bool shadow_pass, const Mat4& view, const Mat4& proj);
    void draw_proxies(bool shadow_pass, bool ortho, const Mat4& view, const Mat4& proj);
    void draw_spheres(bool ortho, const Mat4& view, const Mat4& proj, bool cull);
    void build_hiz();
    /// Reads a coarse pyramid level back and collects the index runs of the polyhedra whose
    /// bounding sphere is not hidden (or off screen) into draw_first_ / draw_count_.
    void cull_polyhedra(const Camera& cam, const Mat4& view, const Mat4& proj);

    GlContext& ctx_;
    const GlApi& gl_;
    RenderSettings s_;
    int rw_ = 0, rh_ = 0; ///< internal render size (2x for ssaa2)
    int shadow_px_ = 0;

    std::unique_ptr<Programs> prog_;
    GlTexture albedo_, normal_, depth_, ao_, lit_, final_, shadow_, hiz_, proxy_depth_;
    GlFramebuffer gbuf_fb_, ao_fb_, lit_fb_, final_fb_, shadow_fb_, proxy_fb_;
    std::vector<GlFramebuffer> hiz_fbs_; ///< one per pyramid level
    std::vector<std::pair<int, int>> hiz_sizes_;
    GlVertexArray empty_vao_, quad_vao_, mesh_vao_, sharp_vao_;
    GlBuffer mesh_vbo_, mesh_ibo_, sharp_vbo_, sharp_ibo_, inst_buf_, quad_ibo_;
    GlTexture inst_tex_;
    TexBuffer sph_xyzr_, sph_rgba_, fix_xyzr_, fix_rgba_, poly_proxy_;

    // polyhedron culling: per instance index run, radii, and this frame's proxies and draw list
    std::vector<IndexRange> poly_ranges_;
    IndexRange plate_range_;
    std::vector<float> poly_r_in_, poly_r_bound_;
    std::vector<std::uint32_t> poly_order_; ///< instances by position in the index buffer
    std::vector<char> poly_cut_;            ///< this frame: cut away
    std::vector<SphereInstance> poly_xyzr_; ///< proxy disks (inscribed radius; 0 = cut away)
    std::vector<float> hiz_cpu_;
    std::vector<GLsizei> draw_count_;
    std::vector<const void*> draw_first_;
    std::size_t poly_drawn_ = 0;
    bool poly_culled_ = false;

    std::size_t quad_capacity_ = 0, sphere_count_ = 0, fixed_count_ = 0;
    std::size_t mesh_indices_ = 0, sharp_indices_ = 0, poly_count_ = 0, inst_capacity_ = 0;
    SceneBounds bounds_;
    bool have_scene_ = false;
    bool cull_ = true;
    cv::Mat readback_, image_;
    RenderTimes times_;
};

} // namespace pilelab::render

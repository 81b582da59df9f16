// SPDX-License-Identifier: MIT
// The deferred GL pipeline (see renderer.h for the passes).
#include "render/renderer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <time.h>

#include <opencv2/imgproc.hpp>

#include "render/shaders.h"
#include "render/sphero_mesh.h"

namespace pilelab::render {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

void set_mat4(const GlApi& gl, GLuint p, const char* name, const Mat4& m) {
    const Eigen::Matrix4f f = m.cast<float>();
    gl.UniformMatrix4fv(gl.GetUniformLocation(p, name), 1, GL_FALSE, f.data());
}
void set_int(const GlApi& gl, GLuint p, const char* name, int v) {
    gl.Uniform1i(gl.GetUniformLocation(p, name), v);
}
void set_float(const GlApi& gl, GLuint p, const char* name, double v) {
    gl.Uniform1f(gl.GetUniformLocation(p, name), static_cast<float>(v));
}
void set_vec2(const GlApi& gl, GLuint p, const char* name, double x, double y) {
    gl.Uniform2f(gl.GetUniformLocation(p, name), static_cast<float>(x), static_cast<float>(y));
}
void set_vec3(const GlApi& gl, GLuint p, const char* name, const Vec3& v) {
    gl.Uniform3f(gl.GetUniformLocation(p, name), static_cast<float>(v.x()),
                 static_cast<float>(v.y()), static_cast<float>(v.z()));
}
Vec3 rgb01(Rgb c) {
    return Vec3(c.r, c.g, c.b) / 255.0;
}

/// A box of half width `half_m` whose top face is at z = `top_m`, as a shape with R = 0.
ShapeTable plate_shape(double half_m, double top_m, double thickness_m) {
    const double h = half_m, z1 = top_m, z0 = top_m - thickness_m;
    std::vector<Vec3> v = {{-h, -h, z0}, {h, -h, z0}, {h, h, z0}, {-h, h, z0},
                           {-h, -h, z1}, {h, -h, z1}, {h, h, z1}, {-h, h, z1}};
    std::vector<std::vector<std::uint32_t>> f = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                 {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
    ShapeTable t;
    t.add(v, f, 0.0);
    return t;
}

} // namespace

struct Renderer::Programs {
    GlProgram sphere, proxy_shadow, proxy_hiz, hiz, poly, poly_shadow, ao, composite, present;
};

Renderer::Renderer(GlContext& ctx, const RenderSettings& s) : ctx_(ctx), gl_(ctx.gl()), s_(s) {
    ctx_.make_current();
    const int f = s_.antialias == Antialias::ssaa2 ? 2 : 1;
    rw_ = f * s_.width_px;
    rh_ = f * s_.height_px;
    shadow_px_ = std::clamp(static_cast<int>(0.75 * std::max(rw_, rh_)), 1024, 4096);
    prog_ = std::make_unique<Programs>();
    namespace sh = shaders;
    prog_->sphere = make_program(gl_, "sphere", sh::sphere_vs(), sh::sphere_fs());
    prog_->proxy_shadow = make_program(gl_, "proxy_shadow", sh::proxy_vs(), sh::proxy_fs(false));
    prog_->proxy_hiz = make_program(gl_, "proxy_hiz", sh::proxy_vs(), sh::proxy_fs(true));
    prog_->hiz = make_program(gl_, "hiz", sh::fullscreen_vs(), sh::hiz_fs());
    prog_->poly = make_program(gl_, "poly", sh::poly_vs(), sh::poly_fs(false));
    prog_->poly_shadow = make_program(gl_, "poly_shadow", sh::poly_vs(), sh::poly_fs(true));
    prog_->ao = make_program(gl_, "ao", sh::fullscreen_vs(), sh::ao_fs());
    prog_->composite = make_program(gl_, "composite", sh::fullscreen_vs(),
                                    sh::composite_fs(s_.ambient_occlusion, s_.shadows));
    const int mode =
        s_.antialias == Antialias::ssaa2 ? 2 : (s_.antialias == Antialias::edge ? 1 : 0);
    prog_->present = make_program(gl_, "present", sh::fullscreen_vs(), sh::present_fs(mode));
    make_targets();

    empty_vao_ = make_vertex_array(gl_);
    mesh_vbo_ = make_buffer(gl_);
    mesh_ibo_ = make_buffer(gl_);
    inst_buf_ = make_buffer(gl_);
    quad_ibo_ = make_buffer(gl_);
    quad_vao_ = make_vertex_array(gl_);
    gl_.BindVertexArray(quad_vao_.id());
    gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, quad_ibo_.id());
    gl_.BindVertexArray(0);
    make_tex_buffer(sph_xyzr_, GL_RGBA32F);
    make_tex_buffer(sph_rgba_, GL_R32UI);
    make_tex_buffer(fix_xyzr_, GL_RGBA32F);
    make_tex_buffer(fix_rgba_, GL_R32UI);
    make_tex_buffer(poly_proxy_, GL_RGBA32F);
    sharp_vbo_ = make_buffer(gl_);
    sharp_ibo_ = make_buffer(gl_);
    auto mesh_layout = [&](GlVertexArray& vao, const GlBuffer& vbo, const GlBuffer& ibo) {
        vao = make_vertex_array(gl_);
        gl_.BindVertexArray(vao.id());
        gl_.BindBuffer(GL_ARRAY_BUFFER, vbo.id());
        gl_.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(MeshVertex), nullptr);
        gl_.VertexAttribPointer(1, 4, GL_INT_2_10_10_10_REV, GL_TRUE, sizeof(MeshVertex),
                                reinterpret_cast<void*>(12));
        gl_.VertexAttribIPointer(2, 1, GL_UNSIGNED_INT, sizeof(MeshVertex),
                                 reinterpret_cast<void*>(16));
        for (GLuint a = 0; a < 3; ++a) gl_.EnableVertexAttribArray(a);
        gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo.id());
        gl_.BindVertexArray(0);
    };
    mesh_layout(mesh_vao_, mesh_vbo_, mesh_ibo_);
    mesh_layout(sharp_vao_, sharp_vbo_, sharp_ibo_);
    GLuint t = 0;
    gl_.GenTextures(1, &t);
    inst_tex_ = GlTexture(&gl_, t);
    gl_.BindBuffer(GL_TEXTURE_BUFFER, inst_buf_.id());
    gl_.BufferData(GL_TEXTURE_BUFFER, sizeof(PolyInstance), nullptr, GL_DYNAMIC_DRAW);
    gl_.BindTexture(GL_TEXTURE_BUFFER, inst_tex_.id());
    gl_.TexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32UI, inst_buf_.id());
    gl_.BindTexture(GL_TEXTURE_BUFFER, 0);
    gl_.check("creating the renderer");

    readback_.create(s_.height_px, s_.width_px, CV_8UC4);
    image_.create(s_.height_px, s_.width_px, CV_8UC3);
}

Renderer::~Renderer() {
    ctx_.make_current();
}

void Renderer::make_targets() {
    albedo_ = make_texture_2d(gl_, rw_, rh_, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, false);
    normal_ =
        make_texture_2d(gl_, rw_, rh_, GL_RGB10_A2, GL_RGBA, GL_UNSIGNED_INT_2_10_10_10_REV, false);
    depth_ =
        make_texture_2d(gl_, rw_, rh_, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, false);
    FramebufferSpec g{rw_, rh_, {albedo_.id(), normal_.id(), 0}, depth_.id()};
    gbuf_fb_ = make_framebuffer(gl_, g, "G-buffer");

    const int aw = s_.ambient_occlusion ? std::max(1, rw_ / 2) : 1;
    const int ah = s_.ambient_occlusion ? std::max(1, rh_ / 2) : 1;
    ao_ = make_texture_2d(gl_, aw, ah, GL_R8, GL_RED, GL_UNSIGNED_BYTE, true);
    ao_fb_ = make_framebuffer(gl_, {aw, ah, {ao_.id(), 0, 0}, 0}, "AO");

    lit_ = make_texture_2d(gl_, rw_, rh_, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, true);
    lit_fb_ = make_framebuffer(gl_, {rw_, rh_, {lit_.id(), 0, 0}, 0}, "lighting");
    final_ =
        make_texture_2d(gl_, s_.width_px, s_.height_px, GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, false);
    final_fb_ =
        make_framebuffer(gl_, {s_.width_px, s_.height_px, {final_.id(), 0, 0}, 0}, "output");

    const int sp = s_.shadows ? shadow_px_ : 1;
    shadow_ =
        make_texture_2d(gl_, sp, sp, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, true);
    gl_.BindTexture(GL_TEXTURE_2D, shadow_.id());
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    gl_.BindTexture(GL_TEXTURE_2D, 0);
    shadow_fb_ = make_framebuffer(gl_, {sp, sp, {0, 0, 0}, shadow_.id()}, "shadow map");

    // max-depth pyramid: level l covers 2^(l+1) x 2^(l+1) pixels
    GLuint t = 0;
    gl_.GenTextures(1, &t);
    hiz_ = GlTexture(&gl_, t);
    gl_.BindTexture(GL_TEXTURE_2D, t);
    for (int w = std::max(1, rw_ / 2), h = std::max(1, rh_ / 2);;) {
        const int l = static_cast<int>(hiz_sizes_.size());
        gl_.TexImage2D(GL_TEXTURE_2D, l, GL_R32F, w, h, 0, GL_RED, GL_FLOAT, nullptr);
        hiz_sizes_.emplace_back(w, h);
        if ((w == 1 && h == 1) || l == 11) break;
        w = std::max(1, w / 2);
        h = std::max(1, h / 2);
    }
    const int levels = static_cast<int>(hiz_sizes_.size());
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, levels - 1);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST_MIPMAP_NEAREST);
    gl_.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    for (int l = 0; l < levels; ++l) {
        GLuint fb = 0;
        gl_.GenFramebuffers(1, &fb);
        hiz_fbs_.emplace_back(&gl_, fb);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, fb);
        gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t, l);
        if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
            throw GlError("framebuffer of depth-pyramid level " + std::to_string(l) +
                          " is incomplete");
    }
    // level 0 is drawn directly: the proxies at half resolution, with their own depth buffer
    const int pw = hiz_sizes_[0].first, ph = hiz_sizes_[0].second;
    proxy_depth_ =
        make_texture_2d(gl_, pw, ph, GL_DEPTH_COMPONENT32F, GL_DEPTH_COMPONENT, GL_FLOAT, false);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, hiz_fbs_[0].id());
    gl_.FramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, proxy_depth_.id(),
                             0);
    if (gl_.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw GlError("framebuffer of the sphere proxies is incomplete");
    gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl_.BindTexture(GL_TEXTURE_2D, 0);
    gl_.check("creating render targets");
}

void Renderer::set_scene(const SceneStatic& scene, const SceneBounds& bounds, const Camera& cam) {
    ctx_.make_current();
    static const bool profile = std::getenv("PILELAB_RENDER_PROFILE") != nullptr;
    auto t = Clock::now();
    auto mark = [&](const char* what) {
        if (!profile) return;
        gl_.Finish();
        std::fprintf(stderr, "  set_scene %-14s %.4f s\n", what, seconds_since(t));
        t = Clock::now();
    };
    bounds_ = bounds;
    // polyhedron meshes, tessellated for the largest on-screen sphero-radius
    const InstanceLayout layout(scene);
    double rs_max = 0;
    for (double r : scene.shapes.sphero_radius_m) rs_max = std::max(rs_max, r);
    const double size = std::max(bounds.r_max_m, bounds.z_max_m - bounds.z_min_m);
    const double nearest = std::max(cam.near_m, (cam.eye_m - cam.target_m).norm() - size);
    const double seg = segment_angle_for(rs_max * cam.px_per_m(nearest));
    Mesh mesh;
    build_instance_meshes(scene.shapes, layout.poly_shape, seg, mesh, false, &poly_ranges_);
    poly_count_ = layout.poly_shape.size();
    plate_range_ = {static_cast<std::uint32_t>(mesh.indices.size()), 0};
    if (s_.view != View::lab) {
        const ShapeTable plate =
            plate_shape(bounds.plate_half_m, bounds.z_min_m, 0.03 * bounds.plate_half_m);
        append_sphero_polyhedron(plate, 0, 3.2, static_cast<std::uint32_t>(poly_count_), mesh);
    }
    plate_range_.count = static_cast<std::uint32_t>(mesh.indices.size()) - plate_range_.first;
    poly_order_.resize(poly_count_);
    for (std::size_t k = 0; k < poly_count_; ++k) poly_order_[k] = static_cast<std::uint32_t>(k);
    std::sort(poly_order_.begin(), poly_order_.end(), [&](std::uint32_t a, std::uint32_t b) {
        return poly_ranges_[a].first < poly_ranges_[b].first;
    });
    poly_r_in_.resize(poly_count_);
    poly_r_bound_.resize(poly_count_);
    for (std::size_t k = 0; k < poly_count_; ++k) {
        double ri = 0, rb = 0;
        shape_radii(scene.shapes, static_cast<std::size_t>(layout.poly_shape[k]), ri, rb);
        poly_r_in_[k] = static_cast<float>(ri);
        poly_r_bound_[k] = static_cast<float>(rb);
    }
    auto upload_mesh = [&](const Mesh& m, const GlBuffer& vbo, const GlBuffer& ibo) {
        gl_.BindBuffer(GL_ARRAY_BUFFER, vbo.id());
        gl_.BufferData(GL_ARRAY_BUFFER,
                       static_cast<GLsizeiptr>(m.vertices.size() * sizeof(MeshVertex)),
                       m.vertices.data(), GL_STATIC_DRAW);
        gl_.BindBuffer(GL_ARRAY_BUFFER, 0);
        gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo.id());
        gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                       static_cast<GLsizeiptr>(m.indices.size() * sizeof(std::uint32_t)),
                       m.indices.data(), GL_STATIC_DRAW);
        gl_.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, 0);
    };
    mark("rounded mesh");
    mesh_indices_ = mesh.indices.size();
    upload_mesh(mesh, mesh_vbo_, mesh_ibo_);
    mark("upload");
    // the shadow casters: sharp polyhedra (the plate casts nothing worth a shadow)
    sharp_indices_ = 0;
    if (s_.shadows && poly_count_) {
        mesh.clear();
        build_instance_meshes(scene.shapes, layout.poly_shape, seg, mesh, true);
        sharp_indices_ = mesh.indices.size();
        upload_mesh(mesh, sharp_vbo_, sharp_ibo_);
        mark("sharp mesh");
    }
    // instance texture buffer: polyhedra + the plate
    inst_capacity_ = poly_count_ + 1;
    gl_.BindBuffer(GL_TEXTURE_BUFFER, inst_buf_.id());
    gl_.BufferData(GL_TEXTURE_BUFFER,
                   static_cast<GLsizeiptr>(inst_capacity_ * sizeof(PolyInstance)), nullptr,
                   GL_DYNAMIC_DRAW);
    PolyInstance plate{};
    const float one = 1.0f;
    std::memcpy(&plate.quat[0], &one, sizeof one);
    plate.rgba = pack_rgba(s_.plate_color, material_plate);
    gl_.BufferSubData(GL_TEXTURE_BUFFER, static_cast<GLintptr>(poly_count_ * sizeof(PolyInstance)),
                      sizeof(PolyInstance), &plate);
    // fixed base grains
    const SphereArrays fixed = s_.base_grains == BaseGrains::show
                                   ? fixed_instances(scene, s_.fixed_color)
                                   : SphereArrays{};
    fixed_count_ = fixed.size();
    upload(fix_xyzr_, fixed.xyzr.data(), fixed.xyzr.size() * sizeof(SphereInstance));
    upload(fix_rgba_, fixed.rgba.data(), fixed.rgba.size() * sizeof(std::uint32_t));
    ensure_quad_indices(std::max(fixed_count_, scene.size()));
    gl_.check("uploading the scene");
    have_scene_ = true;
}

void Renderer::make_tex_buffer(TexBuffer& t, GLenum format) {
    t.buf = make_buffer(gl_);
    GLuint id = 0;
    gl_.GenTextures(1, &id);
    t.tex = GlTexture(&gl_, id);
    t.capacity_bytes = 16;
    gl_.BindBuffer(GL_TEXTURE_BUFFER, t.buf.id());
    gl_.BufferData(GL_TEXTURE_BUFFER, 16, nullptr, GL_DYNAMIC_DRAW);
    gl_.BindTexture(GL_TEXTURE_BUFFER, id);
    gl_.TexBuffer(GL_TEXTURE_BUFFER, format, t.buf.id());
    gl_.BindTexture(GL_TEXTURE_BUFFER, 0);
    gl_.BindBuffer(GL_TEXTURE_BUFFER, 0);
}

void Renderer::upload(TexBuffer& t, const void* data, std::size_t bytes) {
    if (bytes == 0) return;
    gl_.BindBuffer(GL_TEXTURE_BUFFER, t.buf.id());
    if (bytes > t.capacity_bytes) {
        t.capacity_bytes = bytes;
        gl_.BufferData(GL_TEXTURE_BUFFER, static_cast<GLsizeiptr>(bytes), nullptr, GL_DYNAMIC_DRAW);
    }
    gl_.BufferSubData(GL_TEXTURE_BUFFER, 0, static_cast<GLsizeiptr>(bytes), data);
    gl_.BindBuffer(GL_TEXTURE_BUFFER, 0);
}

void Renderer::ensure_quad_indices(std::size_t n) {
    if (n <= quad_capacity_) return;
    std::vector<std::uint32_t> idx;
    idx.reserve(6 * n);
    for (std::uint32_t k = 0; k < n; ++k)
        idx.insert(idx.end(), {4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 2, 4 * k + 1, 4 * k + 3});
    gl_.BindVertexArray(quad_vao_.id());
    gl_.BufferData(GL_ELEMENT_ARRAY_BUFFER,
                   static_cast<GLsizeiptr>(idx.size() * sizeof(std::uint32_t)), idx.data(),
                   GL_STATIC_DRAW);
    gl_.BindVertexArray(0);
    quad_capacity_ = n;
}

void Renderer::upload_instances(const FrameInstances& inst) {
    if (inst.poly.size() != poly_count_)
        throw GlError("render: frame has " + std::to_string(inst.poly.size()) +
                      " polyhedron instances, the scene " + std::to_string(poly_count_));
    sphere_count_ = inst.spheres.size();
    ensure_quad_indices(sphere_count_);
    upload(sph_xyzr_, inst.spheres.xyzr.data(), sphere_count_ * sizeof(SphereInstance));
    upload(sph_rgba_, inst.spheres.rgba.data(), sphere_count_ * sizeof(std::uint32_t));
    if (poly_count_) {
        gl_.BindBuffer(GL_TEXTURE_BUFFER, inst_buf_.id());
        gl_.BufferSubData(GL_TEXTURE_BUFFER, 0,
                          static_cast<GLsizeiptr>(poly_count_ * sizeof(PolyInstance)),
                          inst.poly.data());
        gl_.BindBuffer(GL_TEXTURE_BUFFER, 0);
        // proxies: the inscribed sphere's disk (none for grains cut away)
        poly_xyzr_.resize(poly_count_);
        poly_cut_.resize(poly_count_);
        for (std::size_t k = 0; k < poly_count_; ++k) {
            const PolyInstance& q = inst.poly[k];
            SphereInstance& p = poly_xyzr_[k];
            std::memcpy(&p.x, &q.pos[0], sizeof(float));
            std::memcpy(&p.y, &q.pos[1], sizeof(float));
            std::memcpy(&p.z, &q.pos[2], sizeof(float));
            poly_cut_[k] = (q.rgba >> 24) == 0;
            p.r = poly_cut_[k] ? 0.0f : poly_r_in_[k];
        }
        upload(poly_proxy_, poly_xyzr_.data(), poly_count_ * sizeof(SphereInstance));
    }
}

void Renderer::bind_spheres(bool fixed, GLuint p) {
    set_int(gl_, p, "u_xyzr", 8);
    set_int(gl_, p, "u_rgba", 9);
    gl_.ActiveTexture(GL_TEXTURE8);
    gl_.BindTexture(GL_TEXTURE_BUFFER, (fixed ? fix_xyzr_ : sph_xyzr_).tex.id());
    gl_.ActiveTexture(GL_TEXTURE9);
    gl_.BindTexture(GL_TEXTURE_BUFFER, (fixed ? fix_rgba_ : sph_rgba_).tex.id());
}

void Renderer::draw_quads(std::size_t n) {
    if (n == 0) return;
    gl_.BindVertexArray(quad_vao_.id());
    gl_.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(6 * n), GL_UNSIGNED_INT, nullptr);
    gl_.BindVertexArray(0);
}

void Renderer::draw_mesh(bool shadow, const Mat4& view, const Mat4& proj) {
    const std::size_t n = shadow ? sharp_indices_ : mesh_indices_;
    if (!n) return;
    const GLuint p = shadow ? prog_->poly_shadow.id() : prog_->poly.id();
    gl_.UseProgram(p);
    set_mat4(gl_, p, "u_view", view);
    set_mat4(gl_, p, "u_proj", proj);
    set_int(gl_, p, "u_inst", 5);
    gl_.ActiveTexture(GL_TEXTURE5);
    gl_.BindTexture(GL_TEXTURE_BUFFER, inst_tex_.id());
    gl_.Enable(GL_CULL_FACE);
    gl_.BindVertexArray(shadow ? sharp_vao_.id() : mesh_vao_.id());
    if (!shadow && poly_culled_) {
        if (!draw_count_.empty())
            gl_.MultiDrawElements(GL_TRIANGLES, draw_count_.data(), GL_UNSIGNED_INT,
                                  draw_first_.data(), static_cast<GLsizei>(draw_count_.size()));
    } else {
        gl_.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(n), GL_UNSIGNED_INT, nullptr);
    }
    gl_.Disable(GL_CULL_FACE);
    gl_.BindVertexArray(0);
}

void Renderer::draw_proxies(bool shadow, bool ortho, const Mat4& view, const Mat4& proj) {
    const GLuint p = shadow ? prog_->proxy_shadow.id() : prog_->proxy_hiz.id();
    gl_.UseProgram(p);
    set_mat4(gl_, p, "u_view", view);
    set_mat4(gl_, p, "u_proj", proj);
    set_int(gl_, p, "u_ortho", ortho ? 1 : 0);
    // shadow: the sphere's disk; HiZ: the disk shrunk by 0.8 px (see proxy_vs)
    set_float(gl_, p, "u_scale", 1.0);
    set_float(gl_, p, "u_shrink_px", shadow ? 0.0 : 0.8);
    set_float(gl_, p, "u_half_height_px", shadow ? 0.5 * shadow_px_ : 0.5 * hiz_sizes_[0].second);
    bind_spheres(false, p);
    draw_quads(sphere_count_);
    bind_spheres(true, p);
    draw_quads(fixed_count_);
    if (!shadow && poly_count_) { // polyhedra occlude through their inscribed spheres
        gl_.ActiveTexture(GL_TEXTURE8);
        gl_.BindTexture(GL_TEXTURE_BUFFER, poly_proxy_.tex.id());
        draw_quads(poly_count_);
    }
}

void Renderer::draw_spheres(bool ortho, const Mat4& view, const Mat4& proj, bool cull) {
    const GLuint p = prog_->sphere.id();
    gl_.UseProgram(p);
    set_mat4(gl_, p, "u_view", view);
    set_mat4(gl_, p, "u_proj", proj);
    set_int(gl_, p, "u_ortho", ortho ? 1 : 0);
    set_int(gl_, p, "u_cull", cull ? 1 : 0);
    set_int(gl_, p, "u_hiz", 6);
    set_int(gl_, p, "u_hiz_levels", static_cast<int>(hiz_sizes_.size()));
    for (std::size_t l = 0; l < hiz_sizes_.size(); ++l) {
        const std::string name = "u_hiz_size[" + std::to_string(l) + "]";
        gl_.Uniform2i(gl_.GetUniformLocation(p, name.c_str()), hiz_sizes_[l].first,
                      hiz_sizes_[l].second);
    }
    set_vec2(gl_, p, "u_viewport", rw_, rh_);
    gl_.ActiveTexture(GL_TEXTURE6);
    gl_.BindTexture(GL_TEXTURE_2D, hiz_.id());
    bind_spheres(false, p);
    draw_quads(sphere_count_);
    bind_spheres(true, p);
    draw_quads(fixed_count_);
    gl_.ActiveTexture(GL_TEXTURE6);
    gl_.BindTexture(GL_TEXTURE_2D, 0);
}

void Renderer::cull_polyhedra(const Camera& cam, const Mat4& view, const Mat4& proj) {
    // a level of about 8 px per texel: a grain covers a few texels
    const int level = std::min<int>(2, static_cast<int>(hiz_sizes_.size()) - 1);
    const int tw = hiz_sizes_[static_cast<std::size_t>(level)].first;
    const int th = hiz_sizes_[static_cast<std::size_t>(level)].second;
    hiz_cpu_.resize(static_cast<std::size_t>(tw) * static_cast<std::size_t>(th));
    gl_.BindFramebuffer(GL_FRAMEBUFFER, hiz_fbs_[static_cast<std::size_t>(level)].id());
    gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl_.PixelStorei(GL_PACK_ALIGNMENT, 4);
    gl_.ReadPixels(0, 0, tw, th, GL_RED, GL_FLOAT, hiz_cpu_.data());
    const double texel = static_cast<double>(1 << (level + 1)); // px per texel
    auto depth01 = [&](double z_view) {
        const double zc = proj(2, 2) * z_view + proj(2, 3), wc = proj(3, 2) * z_view + proj(3, 3);
        return 0.5 * zc / wc + 0.5;
    };
    auto visible = [&](const Vec3& c, double r) {
        // conservative screen rectangle: the projected corners of the sphere's bounding cube
        double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
        for (int i = 0; i < 8; ++i) {
            const Vec3 q = c + r * Vec3(i & 1 ? 1 : -1, i & 2 ? 1 : -1, i & 4 ? 1 : -1);
            const Eigen::Vector4d h = proj * q.homogeneous();
            if (h.w() <= 0) return true;
            x0 = std::min(x0, h.x() / h.w());
            x1 = std::max(x1, h.x() / h.w());
            y0 = std::min(y0, h.y() / h.w());
            y1 = std::max(y1, h.y() / h.w());
        }
        if (x1 < -1 || x0 > 1 || y1 < -1 || y0 > 1) return false; // off screen
        const double zf = c.z() + r;
        if (zf > -cam.near_m) return true; // reaches the near plane
        auto tx = [&](double ndc, double size_px, int lim) {
            const double px = std::clamp((ndc * 0.5 + 0.5) * size_px, 0.0, size_px - 1);
            return std::min(lim - 1, static_cast<int>(px / texel));
        };
        const int a = tx(x0, rw_, tw), b = tx(x1, rw_, tw);
        const int e = tx(y0, rh_, th), f = tx(y1, rh_, th);
        if (b - a > 16 || f - e > 16) return true;
        float zmax = 0;
        for (int j = e; j <= f; ++j)
            for (int i = a; i <= b; ++i)
                zmax = std::max(zmax, hiz_cpu_[static_cast<std::size_t>(j) * tw + i]);
        return depth01(zf) <= zmax;
    };
    draw_count_.clear();
    draw_first_.clear();
    poly_drawn_ = 0;
    auto push = [&](IndexRange rg) {
        if (rg.count == 0) return;
        const auto* first = reinterpret_cast<const char*>(std::uintptr_t{rg.first} * 4);
        // merge with the previous run when contiguous (fewer draws)
        if (!draw_first_.empty() &&
            static_cast<const char*>(draw_first_.back()) + std::size_t(draw_count_.back()) * 4 ==
                first) {
            draw_count_.back() += static_cast<GLsizei>(rg.count);
            return;
        }
        draw_first_.push_back(first);
        draw_count_.push_back(static_cast<GLsizei>(rg.count));
    };
    // grains in the order of the index buffer, so that runs merge
    for (std::uint32_t k : poly_order_) {
        if (poly_cut_[k]) continue;
        const SphereInstance& p = poly_xyzr_[k];
        const Vec3 c = (view * Eigen::Vector4d(p.x, p.y, p.z, 1)).head<3>();
        if (!visible(c, poly_r_bound_[k])) continue;
        push(poly_ranges_[k]);
        ++poly_drawn_;
    }
    push(plate_range_);
}

void Renderer::build_hiz() {
    const GLuint p = prog_->hiz.id();
    gl_.UseProgram(p);
    set_int(gl_, p, "u_src", 7);
    gl_.ActiveTexture(GL_TEXTURE7);
    gl_.BindVertexArray(empty_vao_.id());
    gl_.BindTexture(GL_TEXTURE_2D, hiz_.id());
    for (std::size_t l = 1; l < hiz_sizes_.size(); ++l) {
        set_int(gl_, p, "u_src_level", static_cast<int>(l) - 1);
        gl_.BindFramebuffer(GL_FRAMEBUFFER, hiz_fbs_[l].id());
        gl_.Viewport(0, 0, hiz_sizes_[l].first, hiz_sizes_[l].second);
        gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    }
    gl_.BindTexture(GL_TEXTURE_2D, 0);
    gl_.BindVertexArray(0);
}

cv::Mat& Renderer::render(const FrameInstances& inst, const Camera& cam_in) {
    if (!have_scene_) throw GlError("render: set_scene() must come before render()");
    ctx_.make_current();
    const auto t0 = Clock::now();
    Camera cam = cam_in;
    cam.width_px = rw_;
    cam.height_px = rh_;
    upload_instances(inst);
    const auto t1 = Clock::now();
    // PILELAB_RENDER_PROFILE=1: finish and time every pass (slower; for tuning)
    static const bool profile = std::getenv("PILELAB_RENDER_PROFILE") != nullptr;
    auto tp = Clock::now();
    auto cpu = [] {
        timespec ts{};
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
        return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
    };
    double cp = profile ? cpu() : 0;
    auto mark = [&](const char* pass) {
        if (!profile) return;
        gl_.Finish();
        const double c = cpu();
        std::fprintf(stderr, "  %-10s wall %.4f s  cpu %.4f s\n", pass, seconds_since(tp), c - cp);
        tp = Clock::now();
        cp = c;
    };

    const Mat4 view = cam.view_matrix(), proj = cam.projection_matrix();
    const Vec3 L = key_light_direction(cam, s_.view);
    gl_.Enable(GL_DEPTH_TEST);
    gl_.DepthFunc(GL_LESS);
    gl_.DepthMask(GL_TRUE);
    gl_.CullFace(GL_BACK);

    // 1. shadow map: orthographic from the light, around the pile
    const bool ortho = cam.projection == Projection::orthographic;
    Mat4 view_to_light = Mat4::Identity();
    double texel_m = 0;
    if (s_.shadows) {
        const Vec3 c(0, 0, 0.5 * (bounds_.z_min_m + bounds_.z_max_m));
        const double h = 0.5 * (bounds_.z_max_m - bounds_.z_min_m);
        // shadows matter near the pile: cover the plate, but at most 2.5 r_max (beyond: lit)
        const double half = std::min(bounds_.plate_half_m, 2.5 * bounds_.r_max_m);
        const double rad = std::sqrt(2 * half * half + h * h);
        Camera lc;
        lc.projection = Projection::orthographic;
        lc.width_px = lc.height_px = shadow_px_;
        lc.target_m = c;
        lc.eye_m = c + L * (2 * rad);
        lc.up = std::abs(L.z()) < 0.95 ? Vec3(0, 0, 1) : Vec3(0, 1, 0);
        lc.half_height_m = rad;
        lc.near_m = rad * 0.5;
        lc.far_m = rad * 3.5;
        const Mat4 lv = lc.view_matrix(), lp = lc.projection_matrix();
        gl_.BindFramebuffer(GL_FRAMEBUFFER, shadow_fb_.id());
        gl_.Viewport(0, 0, shadow_px_, shadow_px_);
        gl_.ClearDepth(1.0);
        gl_.Clear(GL_DEPTH_BUFFER_BIT);
        draw_mesh(true, lv, lp);
        draw_proxies(true, true, lv, lp);
        view_to_light = lp * lv * view.inverse();
        texel_m = 2 * rad / shadow_px_;
    }

    mark("shadow");
    // 2. sphere proxies at half resolution (HiZ level 0), then the rest of the pyramid
    const bool cull = cull_ && (sphere_count_ + fixed_count_ + poly_count_) > 0;
    poly_culled_ = false;
    poly_drawn_ = poly_count_;
    if (cull) {
        gl_.BindFramebuffer(GL_FRAMEBUFFER, hiz_fbs_[0].id());
        gl_.Viewport(0, 0, hiz_sizes_[0].first, hiz_sizes_[0].second);
        gl_.ClearColor(1, 1, 1, 1);
        gl_.ClearDepth(1.0);
        gl_.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        draw_proxies(false, ortho, view, proj);
        mark("proxies");
        gl_.Disable(GL_DEPTH_TEST);
        build_hiz();
        gl_.Enable(GL_DEPTH_TEST);
        if (poly_count_) {
            cull_polyhedra(cam, view, proj);
            poly_culled_ = true;
        }
    }
    gl_.BindFramebuffer(GL_FRAMEBUFFER, gbuf_fb_.id());
    gl_.Viewport(0, 0, rw_, rh_);
    gl_.ClearColor(0, 0, 0, 0);
    gl_.ClearDepth(1.0);
    gl_.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

    mark("hiz");
    // 3. G-buffer: meshes and exact impostors
    draw_mesh(false, view, proj);
    mark("mesh");
    draw_spheres(ortho, view, proj, cull);
    mark("spheres");
    gl_.Disable(GL_DEPTH_TEST);
    gl_.BindVertexArray(empty_vao_.id());

    const Mat4 inv_proj = proj.inverse();
    auto bind_tex = [&](int unit, GLuint tex) {
        gl_.ActiveTexture(static_cast<GLenum>(GL_TEXTURE0 + unit));
        gl_.BindTexture(GL_TEXTURE_2D, tex);
    };
    bind_tex(0, albedo_.id());
    bind_tex(1, normal_.id());
    bind_tex(2, depth_.id());
    bind_tex(3, ao_.id());
    bind_tex(4, shadow_.id());

    // 4. ambient occlusion (half resolution)
    if (s_.ambient_occlusion) {
        const GLuint p = prog_->ao.id();
        gl_.BindFramebuffer(GL_FRAMEBUFFER, ao_fb_.id());
        gl_.Viewport(0, 0, std::max(1, rw_ / 2), std::max(1, rh_ / 2));
        gl_.ClearColor(1, 1, 1, 1);
        gl_.Clear(GL_COLOR_BUFFER_BIT);
        gl_.UseProgram(p);
        set_int(gl_, p, "u_depth", 2);
        set_int(gl_, p, "u_normal", 1);
        set_mat4(gl_, p, "u_inv_proj", inv_proj);
        set_vec2(gl_, p, "u_size", rw_, rh_);
        set_float(gl_, p, "u_radius_m", s_.ao_radius_d * bounds_.d_median_m);
        set_float(gl_, p, "u_px_per_m", cam.px_per_m(1.0));
        set_int(gl_, p, "u_ortho", ortho ? 1 : 0);
        gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    }

    mark("ao");
    // 5. lighting
    {
        const GLuint p = prog_->composite.id();
        gl_.BindFramebuffer(GL_FRAMEBUFFER, lit_fb_.id());
        gl_.Viewport(0, 0, rw_, rh_);
        const Vec3 bg = rgb01(s_.view == View::lab ? s_.lab_background : s_.background);
        gl_.ClearColor(static_cast<float>(bg.x()), static_cast<float>(bg.y()),
                       static_cast<float>(bg.z()), 1);
        gl_.Clear(GL_COLOR_BUFFER_BIT);
        gl_.UseProgram(p);
        set_int(gl_, p, "u_albedo", 0);
        set_int(gl_, p, "u_normal", 1);
        set_int(gl_, p, "u_depth", 2);
        set_int(gl_, p, "u_ao", 3);
        set_int(gl_, p, "u_shadow", 4);
        set_mat4(gl_, p, "u_inv_proj", inv_proj);
        set_mat4(gl_, p, "u_view_to_light", view_to_light);
        set_vec2(gl_, p, "u_size", rw_, rh_);
        const Eigen::Matrix3d R = view.block<3, 3>(0, 0);
        set_vec3(gl_, p, "u_light", R * L);
        set_vec3(gl_, p, "u_fill", R * fill_light_direction(cam));
        set_vec3(gl_, p, "u_up", R * Vec3(0, 0, 1));
        set_int(gl_, p, "u_ortho", ortho ? 1 : 0);
        set_float(gl_, p, "u_shadow_offset_m", 1.5 * texel_m);
        set_float(gl_, p, "u_shadow_texel", 0.75 / shadow_px_);
        gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    }

    mark("lighting");
    // 6. present: anti-aliasing and flip to top-row-first
    {
        const GLuint p = prog_->present.id();
        bind_tex(0, lit_.id());
        gl_.BindFramebuffer(GL_FRAMEBUFFER, final_fb_.id());
        gl_.Viewport(0, 0, s_.width_px, s_.height_px);
        gl_.UseProgram(p);
        set_int(gl_, p, "u_color", 0);
        set_vec2(gl_, p, "u_dst_size", s_.width_px, s_.height_px);
        gl_.DrawArrays(GL_TRIANGLES, 0, 3);
    }
    gl_.Finish();
    mark("present");
    gl_.check("rendering a frame");
    const auto t2 = Clock::now();

    gl_.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl_.PixelStorei(GL_PACK_ALIGNMENT, 4);
    gl_.ReadPixels(0, 0, s_.width_px, s_.height_px, GL_BGRA, GL_UNSIGNED_BYTE, readback_.data);
    gl_.BindFramebuffer(GL_FRAMEBUFFER, 0);
    gl_.BindVertexArray(0);
    gl_.UseProgram(0);
    gl_.check("reading the image back");
    cv::cvtColor(readback_, image_, cv::COLOR_BGRA2BGR);
    times_.upload_s = std::chrono::duration<double>(t1 - t0).count();
    times_.draw_s = std::chrono::duration<double>(t2 - t1).count();
    times_.readback_s = seconds_since(t2);
    times_.total_s = seconds_since(t0);
    return image_;
}

} // namespace pilelab::render

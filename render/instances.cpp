// SPDX-License-Identifier: MIT
// Building instance arrays: colours by species, the cut on the CPU.
#include "render/instances.h"

#include <bit>

#include "render/photo_look.h"

namespace pilelab::render {

std::uint32_t pack_rgba(Rgb c, std::uint8_t a) {
    return std::uint32_t{c.r} | (std::uint32_t{c.g} << 8) | (std::uint32_t{c.b} << 16) |
           (std::uint32_t{a} << 24);
}

InstanceLayout::InstanceLayout(const SceneStatic& s) : poly_index(s.size(), -1) {
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s.shape[i] < 0) continue;
        poly_index[i] = static_cast<std::int32_t>(poly_shape.size());
        poly_shape.push_back(s.shape[i]);
    }
}

void build_instances(const SceneStatic& scene, const InstanceLayout& layout, const Frame& f,
                     const RenderSettings& s, FrameInstances& out) {
    out.spheres.clear();
    out.poly.resize(layout.poly_shape.size());
    out.cut_count = 0;
    const auto& colors = s.species_colors;
    for (std::size_t i = 0; i < scene.size(); ++i) {
        const Vec3& p = f.position_m[i];
        const bool cut = is_cut(s.cut, p);
        out.cut_count += cut;
        const Rgb base = colors[scene.species[i] % colors.size()];
        const Rgb col = s.look == Look::photo ? photo_grain_color(base, scene.species[i], i) : base;
        const std::int32_t k = layout.poly_index[i];
        if (k < 0) {
            if (!cut) {
                out.spheres.xyzr.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()),
                                            static_cast<float>(p.z()),
                                            static_cast<float>(scene.radius_m[i])});
                out.spheres.rgba.push_back(pack_rgba(col, material_grain));
            }
            continue;
        }
        PolyInstance& q = out.poly[static_cast<std::size_t>(k)];
        const Quat& o = f.orientation[i];
        const float v[8] = {static_cast<float>(p.x()), static_cast<float>(p.y()),
                            static_cast<float>(p.z()), 0.f,
                            static_cast<float>(o.w()), static_cast<float>(o.x()),
                            static_cast<float>(o.y()), static_cast<float>(o.z())};
        for (int c = 0; c < 3; ++c) q.pos[c] = std::bit_cast<std::uint32_t>(v[c]);
        for (int c = 0; c < 4; ++c) q.quat[c] = std::bit_cast<std::uint32_t>(v[4 + c]);
        q.rgba = pack_rgba(col, cut ? 0 : material_grain);
    }
}

SphereArrays fixed_instances(const SceneStatic& scene, Rgb color) {
    SphereArrays v;
    for (std::size_t i = 0; i < scene.fixed_radius_m.size(); ++i) {
        const Vec3& p = scene.fixed_position_m[i];
        v.xyzr.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()),
                          static_cast<float>(p.z()), static_cast<float>(scene.fixed_radius_m[i])});
        v.rgba.push_back(pack_rgba(color, material_grain));
    }
    return v;
}

} // namespace pilelab::render

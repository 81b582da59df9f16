// SPDX-License-Identifier: MIT
// Per-frame GPU instance data built on the CPU: sphere impostors (only the grains that survive
// the cut) and sphero-polyhedron instances (all of them, with a "hidden" flag for cut grains so
// the static meshes keep their instance indices). Buffers are reused from frame to frame.
#pragma once

#include <cstdint>
#include <vector>

#include "render/scene_data.h"
#include "render/settings.h"

namespace pilelab::render {

/// A sphere impostor: centre (m) and radius (m), one RGBA32F texel; its colour (RGBA8, alpha =
/// material) is kept in a parallel array.
struct SphereInstance {
    float x, y, z, r;
};
static_assert(sizeof(SphereInstance) == 16);

/// Spheres as the GPU reads them (two texture buffers).
struct SphereArrays {
    std::vector<SphereInstance> xyzr;
    std::vector<std::uint32_t> rgba;
    std::size_t size() const { return xyzr.size(); }
    void clear() {
        xyzr.clear();
        rgba.clear();
    }
};

/// A polyhedron instance: two RGBA32UI texels, (x, y, z as float bits, rgba) and the
/// orientation (w, x, y, z as float bits). rgba alpha 0 = hidden (cut away).
struct PolyInstance {
    std::uint32_t pos[3];
    std::uint32_t rgba;
    std::uint32_t quat[4];
};
static_assert(sizeof(PolyInstance) == 32);

/// Material codes carried in the alpha byte.
inline constexpr std::uint8_t material_grain = 255;
inline constexpr std::uint8_t material_plate = 128;

std::uint32_t pack_rgba(Rgb c, std::uint8_t a);

/// Which mobile grains are polyhedra, and their index among the polyhedron instances.
struct InstanceLayout {
    std::vector<std::int32_t> poly_index; ///< [N] -1 for spheres
    std::vector<std::int32_t> poly_shape; ///< [P] shape of each polyhedron instance
    explicit InstanceLayout(const SceneStatic& s);
};

struct FrameInstances {
    SphereArrays spheres;           ///< mobile sphere grains that are drawn
    std::vector<PolyInstance> poly; ///< [P] every polyhedron instance
    std::size_t cut_count = 0;      ///< grains removed by the cut
};

/// Fills `out` for frame `f` with the (resolved) settings' cut and colours.
void build_instances(const SceneStatic& scene, const InstanceLayout& layout, const Frame& f,
                     const RenderSettings& resolved_settings, FrameInstances& out);

/// The fixed base grains as sphere instances (static).
SphereArrays fixed_instances(const SceneStatic& scene, Rgb color);

} // namespace pilelab::render

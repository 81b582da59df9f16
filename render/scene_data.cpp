// SPDX-License-Identifier: MIT
// Consistency checks of the scene data.
#include "render/scene_data.h"

#include "render/settings.h"

namespace pilelab::render {

void ShapeTable::add(const std::vector<Vec3>& v, const std::vector<std::vector<std::uint32_t>>& f,
                     double r_s) {
    vertices_m.insert(vertices_m.end(), v.begin(), v.end());
    vertex_offset.push_back(static_cast<std::uint32_t>(vertices_m.size()));
    for (const auto& face : f) {
        face_vertices.insert(face_vertices.end(), face.begin(), face.end());
        face_vertex_offset.push_back(static_cast<std::uint32_t>(face_vertices.size()));
    }
    face_offset.push_back(static_cast<std::uint32_t>(face_vertex_offset.size() - 1));
    sphero_radius_m.push_back(r_s);
}

void ShapeTable::validate(const std::string& source) const {
    auto bad = [&](const std::string& what) {
        throw InputError(source + ": /static/shapes: " + what);
    };
    const std::size_t S = sphero_radius_m.size();
    if (vertex_offset.size() != S + 1 || face_offset.size() != S + 1)
        bad("vertex_offset and face_offset must have one entry more than sphero_radius_m");
    if (vertex_offset.front() != 0 || vertex_offset.back() != vertices_m.size())
        bad("vertex_offset does not span vertices_m");
    if (face_offset.front() != 0 || face_offset.back() + 1 != face_vertex_offset.size())
        bad("face_offset does not span face_vertex_offset");
    if (face_vertex_offset.front() != 0 || face_vertex_offset.back() != face_vertices.size())
        bad("face_vertex_offset does not span face_vertices");
    for (std::size_t s = 0; s < S; ++s) {
        if (vertex_offset[s + 1] < vertex_offset[s] + 4 || face_offset[s + 1] < face_offset[s] + 4)
            bad("shape " + std::to_string(s) + " has fewer than 4 vertices or faces");
        if (!(sphero_radius_m[s] >= 0)) bad("negative sphero_radius_m");
        const std::uint32_t nv = vertex_offset[s + 1] - vertex_offset[s];
        for (std::uint32_t f = face_offset[s]; f < face_offset[s + 1]; ++f) {
            if (face_vertex_offset[f + 1] < face_vertex_offset[f] + 3)
                bad("a face of shape " + std::to_string(s) + " has fewer than 3 vertices");
            for (std::uint32_t k = face_vertex_offset[f]; k < face_vertex_offset[f + 1]; ++k)
                if (face_vertices[k] >= nv)
                    bad("shape " + std::to_string(s) + " has a face vertex index out of range");
        }
    }
}

void SceneStatic::validate() const {
    const std::size_t n = radius_m.size();
    if (species.size() != n || shape.size() != n)
        throw InputError(source + ": /static/grains: radius_m, species and shape differ in length");
    if (fixed_position_m.size() != fixed_radius_m.size())
        throw InputError(source + ": /static/fixed: position_m and radius_m differ in length");
    for (std::int32_t s : shape)
        if (s < -1 || (s >= 0 && static_cast<std::size_t>(s) >= shapes.size()))
            throw InputError(source + ": /static/grains/shape holds " + std::to_string(s) +
                             " but the file has " + std::to_string(shapes.size()) + " shapes");
    shapes.validate(source);
}

} // namespace pilelab::render

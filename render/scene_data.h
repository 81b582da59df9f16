// SPDX-License-Identifier: MIT
// The data the renderer draws, independent of where it came from (a run file, a test, the
// benchmark): the static description of the grains (radii, species, shapes, the fixed base) and
// one frame of positions and orientations.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "sim/types.h"

namespace pilelab::render {

using sim::Quat;
using sim::Vec3;

/// Convex polyhedra in compressed-row form, as stored in /static/shapes of a run file. A grain's
/// surface is its polyhedron dilated by the shape's sphero-radius.
struct ShapeTable {
    std::vector<std::uint32_t> vertex_offset{0};      ///< [S+1] into vertices_m
    std::vector<Vec3> vertices_m;                     ///< body frame, about the centre of mass (m)
    std::vector<std::uint32_t> face_offset{0};        ///< [S+1] into the face list
    std::vector<std::uint32_t> face_vertex_offset{0}; ///< [F+1] into face_vertices
    std::vector<std::uint32_t> face_vertices; ///< shape-local vertex indices, CCW from outside
    std::vector<double> sphero_radius_m;      ///< [S] dilation radius (m)

    std::size_t size() const { return sphero_radius_m.size(); }
    std::size_t vertex_count(std::size_t s) const {
        return vertex_offset[s + 1] - vertex_offset[s];
    }
    std::size_t face_count(std::size_t s) const { return face_offset[s + 1] - face_offset[s]; }
    /// Appends a shape; faces hold shape-local vertex indices, counter-clockwise from outside.
    void add(const std::vector<Vec3>& vertices_m,
             const std::vector<std::vector<std::uint32_t>>& faces, double sphero_radius_m);
    /// Throws InputError naming `source` if offsets or indices are inconsistent.
    void validate(const std::string& source) const;
};

/// What does not change during a run.
struct SceneStatic {
    std::vector<double> radius_m;       ///< [N] mobile grains: radius, or bounding radius (m)
    std::vector<std::uint8_t> species;  ///< [N] species index
    std::vector<std::int32_t> shape;    ///< [N] -1 = sphere, else index into `shapes`
    ShapeTable shapes;                  ///< sphero-polyhedra (empty for sphere runs)
    std::vector<Vec3> fixed_position_m; ///< [F] fixed rough-base spheres (m)
    std::vector<double> fixed_radius_m; ///< [F] (m)
    std::vector<std::string> species_names;
    double R_i_m = std::numeric_limits<double>::quiet_NaN(); ///< tube radius (m)
    double z_ref_m = 0;                                      ///< base level (m)
    double plane_z_m = 0;                                    ///< flat base plane (m)
    std::string source;                                      ///< run file, for messages

    std::size_t size() const { return radius_m.size(); }
    /// Throws InputError if the arrays do not match in length or a shape index is out of range.
    void validate() const;
};

/// One snapshot of the mobile grains.
struct Frame {
    std::size_t index = 0;         ///< snapshot index in the run file
    double time_s = 0;             ///< simulated time (s)
    std::vector<Vec3> position_m;  ///< [N] centre of mass (m)
    std::vector<Quat> orientation; ///< [N] body -> world (unit quaternions)
};

} // namespace pilelab::render

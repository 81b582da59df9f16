// SPDX-License-Identifier: MIT
// RunData: static scene and snapshots of a run file.
#include "render/run_data.h"

#include <filesystem>

#include "render/settings.h"

namespace pilelab::render {

RunData::RunData(const std::string& path) : path_(path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        throw InputError("run file not found: " + path);
    data::h5_quiet();
    try {
        reader_ = std::make_unique<data::RunFileReader>(path);
        reader_->validate();
    } catch (const data::H5Error& e) {
        throw InputError(std::string("cannot read run file: ") + e.what());
    }
    data::RunFileReader& r = *reader_;
    data::H5File& f = r.file();
    SceneStatic& s = scene_;
    s.source = path;
    s.radius_m = r.grain_radii();
    s.species = r.grain_species();
    s.shape = f.exists("/static/grains/shape") ? f.read<std::int32_t>("/static/grains/shape")
                                               : std::vector<std::int32_t>(s.radius_m.size(), -1);
    if (f.exists("/static/fixed/radius_m")) {
        s.fixed_radius_m = r.fixed_radii();
        if (!s.fixed_radius_m.empty()) s.fixed_position_m = r.fixed_positions();
    }
    if (f.exists("/static/species/names")) s.species_names = r.species_names();
    if (f.has_attr("/scenario", "R_i_m")) s.R_i_m = f.attr_double("/scenario", "R_i_m");
    if (f.has_attr("/scenario", "z_ref_m")) s.z_ref_m = f.attr_double("/scenario", "z_ref_m");
    if (f.has_attr("/scenario", "plane_z_m")) s.plane_z_m = f.attr_double("/scenario", "plane_z_m");
    s.shapes = read_shapes(f);
    s.validate();
    if (r.snapshot_count() > 0) times_ = r.snapshot_times();
}

void RunData::load_frame(std::size_t k, Frame& io) const {
    if (k >= frame_count())
        throw InputError("--frame " + std::to_string(k) + ": out of range, " + path_ + " has " +
                         std::to_string(frame_count()) + " snapshots" +
                         (frame_count() ? " (0.." + std::to_string(frame_count() - 1) + ")" : ""));
    io.index = k;
    io.time_s = times_[k];
    io.position_m = reader_->snapshot_positions(k);
    io.orientation = reader_->snapshot_orientations(k);
    if (io.position_m.size() != scene_.size() || io.orientation.size() != scene_.size())
        throw InputError(path_ + ": snapshot " + std::to_string(k) + " holds " +
                         std::to_string(io.position_m.size()) + " grains, /static/grains has " +
                         std::to_string(scene_.size()));
}

ShapeTable read_shapes(data::H5File& f) {
    ShapeTable t;
    if (!f.exists("/static/shapes/sphero_radius_m")) return t;
    const std::string G = "/static/shapes/";
    t.vertex_offset = f.read<std::uint32_t>(G + "vertex_offset");
    const auto v = f.read<double>(G + "vertices_m");
    t.vertices_m.resize(v.size() / 3);
    for (std::size_t i = 0; i < t.vertices_m.size(); ++i)
        t.vertices_m[i] = Vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    t.face_offset = f.read<std::uint32_t>(G + "face_offset");
    t.face_vertex_offset = f.read<std::uint32_t>(G + "face_vertex_offset");
    t.face_vertices = f.read<std::uint32_t>(G + "face_vertices");
    t.sphero_radius_m = f.read<double>(G + "sphero_radius_m");
    return t;
}

void write_shapes(data::H5File& f, const ShapeTable& t) {
    const std::string G = "/static/shapes/";
    std::vector<double> v;
    v.reserve(3 * t.vertices_m.size());
    for (const Vec3& p : t.vertices_m) v.insert(v.end(), {p.x(), p.y(), p.z()});
    f.write(G + "vertex_offset", t.vertex_offset);
    f.write(G + "vertices_m", v, {t.vertices_m.size(), 3});
    f.write(G + "face_offset", t.face_offset);
    f.write(G + "face_vertex_offset", t.face_vertex_offset);
    f.write(G + "face_vertices", t.face_vertices);
    f.write(G + "sphero_radius_m", t.sphero_radius_m);
}

} // namespace pilelab::render

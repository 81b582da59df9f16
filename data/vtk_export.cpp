// SPDX-License-Identifier: MIT
#include "data/vtk_export.h"

#include <filesystem>
#include <sstream>

#include "data/h5.h"
#include "data/run_file.h"
#include "sim/poly/shape_table.h"

namespace pilelab::data {
namespace fs = std::filesystem;

namespace {

std::string numbered(std::size_t k) {
    std::string s = std::to_string(k);
    s.insert(0, s.size() < 4 ? 4 - s.size() : 0, '0');
    return s;
}

/// One snapshot as a VTK unstructured grid (ASCII XML).
std::string vtu(const RunFileReader& r, std::size_t k, const std::vector<BodyMesh>* meshes) {
    const auto x = r.snapshot_positions(k);
    const auto q = r.snapshot_orientations(k);
    const auto species = r.grain_species();
    const auto shape = r.grain_shapes();
    const auto radius = r.grain_radii();
    const auto table = r.shapes();
    if (meshes && table && meshes->size() != table->shapes.size())
        throw H5Error("export --vtk: " + std::to_string(meshes->size()) + " meshes for " +
                      std::to_string(table->shapes.size()) + " shapes");
    std::ostringstream pts, nrm, conn, offs, types, gid, spc, rad;
    pts.precision(9);
    nrm.precision(6);
    rad.precision(9);
    std::size_t n_points = 0, n_cells = 0, offset = 0;
    // a cell's offset, type and data, after its connectivity
    auto end_cell = [&](std::size_t n_vertices, int type, std::size_t grain, double r_m) {
        offset += n_vertices;
        offs << offset << '\n';
        types << type << '\n';
        gid << grain << '\n';
        spc << int(species[grain]) << '\n';
        rad << r_m << '\n';
        ++n_cells;
    };
    for (std::size_t i = 0; i < x.size(); ++i) {
        if (!table || shape[i] < 0) { // a sphere: one point (VTK_VERTEX)
            pts << x[i].x() << ' ' << x[i].y() << ' ' << x[i].z() << '\n';
            if (meshes) nrm << "0 0 1\n"; // a point: no surface
            conn << n_points << '\n';
            end_cell(1, 1, i, radius[i]);
            ++n_points;
            continue;
        }
        const sim::poly::ShapeRecord& s = table->shapes[static_cast<std::size_t>(shape[i])];
        if (meshes) { // the rounded surface: its triangles (VTK_TRIANGLE), posed
            const BodyMesh& bm = (*meshes)[static_cast<std::size_t>(shape[i])];
            for (std::size_t v = 0; v < bm.position_m.size(); ++v) {
                const sim::Vec3 w = x[i] + q[i] * bm.position_m[v];
                const sim::Vec3 nv = q[i] * bm.normal[v];
                pts << w.x() << ' ' << w.y() << ' ' << w.z() << '\n';
                nrm << nv.x() << ' ' << nv.y() << ' ' << nv.z() << '\n';
            }
            for (std::size_t t = 0; t + 2 < bm.triangles.size(); t += 3) {
                conn << n_points + bm.triangles[t] << ' ' << n_points + bm.triangles[t + 1] << ' '
                     << n_points + bm.triangles[t + 2] << '\n';
                end_cell(3, 5, i, s.bound_radius); // VTK_TRIANGLE
            }
            n_points += bm.position_m.size();
            continue;
        }
        for (std::uint32_t v = 0; v < s.nv; ++v) {
            const sim::Vec3 w = x[i] + q[i] * table->vert[s.v0 + v];
            pts << w.x() << ' ' << w.y() << ' ' << w.z() << '\n';
        }
        for (std::uint32_t f = 0; f < s.nf; ++f) { // each face a polygon (VTK_POLYGON)
            const std::uint32_t l0 = table->face_loop[s.f0 + f], nl = table->face_nv[s.f0 + f];
            for (std::uint32_t c = 0; c < nl; ++c) conn << n_points + table->loop[l0 + c] << ' ';
            conn << '\n';
            end_cell(nl, 7, i, s.bound_radius);
        }
        n_points += s.nv;
    }
    std::ostringstream o;
    o << "<?xml version=\"1.0\"?>\n"
      << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
      << " <UnstructuredGrid>\n  <Piece NumberOfPoints=\"" << n_points << "\" NumberOfCells=\""
      << n_cells << "\">\n"
      << "   <Points>\n    <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n"
      << pts.str() << "    </DataArray>\n   </Points>\n";
    if (meshes)
        o << "   <PointData Normals=\"Normals\">\n    <DataArray type=\"Float64\" "
             "Name=\"Normals\" NumberOfComponents=\"3\" format=\"ascii\">\n"
          << nrm.str() << "    </DataArray>\n   </PointData>\n";
    o << "   <Cells>\n"
      << "    <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n"
      << conn.str() << "    </DataArray>\n"
      << "    <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n"
      << offs.str() << "    </DataArray>\n"
      << "    <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n"
      << types.str() << "    </DataArray>\n   </Cells>\n   <CellData Scalars=\"species\">\n"
      << "    <DataArray type=\"Int64\" Name=\"grain\" format=\"ascii\">\n"
      << gid.str() << "    </DataArray>\n"
      << "    <DataArray type=\"Int32\" Name=\"species\" format=\"ascii\">\n"
      << spc.str() << "    </DataArray>\n"
      << "    <DataArray type=\"Float64\" Name=\"radius_m\" format=\"ascii\">\n"
      << rad.str() << "    </DataArray>\n   </CellData>\n  </Piece>\n </UnstructuredGrid>\n"
      << "</VTKFile>\n";
    return o.str();
}

} // namespace

std::vector<std::string> export_vtk(const std::string& run, const std::string& dir,
                                    const std::vector<std::size_t>& which,
                                    const std::vector<BodyMesh>* meshes) {
    const RunFileReader r(run);
    r.validate();
    const auto times = r.snapshot_times();
    std::vector<std::size_t> ks = which;
    if (ks.empty())
        for (std::size_t k = 0; k < times.size(); ++k) ks.push_back(k);
    for (std::size_t k : ks)
        if (k >= times.size())
            throw H5Error(run + ": snapshot " + std::to_string(k) +
                          " does not exist (the file has " + std::to_string(times.size()) +
                          ", numbered from 0)");
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir)) throw H5Error(dir + ": cannot create the output folder");
    const std::string stem = fs::path(run).stem().string();
    std::vector<std::string> written;
    std::ostringstream pvd;
    pvd.precision(9);
    pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n "
           "<Collection>\n";
    for (std::size_t k : ks) {
        const std::string name = stem + "_" + numbered(k) + ".vtu";
        write_text_atomic((fs::path(dir) / name).string(), vtu(r, k, meshes));
        written.push_back((fs::path(dir) / name).string());
        pvd << "  <DataSet timestep=\"" << times[k] << "\" file=\"" << name << "\"/>\n";
    }
    pvd << " </Collection>\n</VTKFile>\n";
    const std::string pvd_path = (fs::path(dir) / (stem + ".pvd")).string();
    write_text_atomic(pvd_path, pvd.str());
    written.push_back(pvd_path);
    return written;
}

} // namespace pilelab::data

// SPDX-License-Identifier: MIT
// Run files of sphero-polyhedra: the shapes in the layout renderers read (and exact enough to
// continue a run), and a Voronoi run interrupted and resumed from its checkpoint ends bitwise
// equal to an uninterrupted one (the feature-spring and vertex-spring history travel through
// the file).
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>

#include <catch2/catch.hpp>

#include "data/docs.h"
#include "data/h5.h"
#include "data/run_file.h"
#include "data/vtk_export.h"
#include "sim/poly_contacts.h"

#include "small_column.h"

using namespace pilelab;
namespace fs = std::filesystem;

namespace {

using test::tmp;

sim::Settings voronoi_settings() {
    sim::Settings s;
    s.grains.shape = sim::GrainShape::voronoi;
    s.column.packing = sim::PackingSource::voronoi;
    s.column.radius_m = 0.005;
    s.column.height_m = 0.008;
    s.grains.species = {{"glass", 0.5, 2678, 0.3, 0.4}, {"sand", 0.5, 2664, 0.6, 0.4}};
    s.time.t_end_s = 0.03;
    s.time.stop_when_halted = false;
    s.output.snapshot_interval_s = 0.01;
    s.seed = 23;
    return s;
}

data::RunHeader header(const sim::Scenario& sc) {
    return test::test_header(sc, 23, "voronoi");
}

sim::RunStatus run(sim::VoronoiColumn& c, const std::string& out, std::uint64_t stop_after,
                   sim::RunResult* r) {
    data::RunFileWriter writer(out, header(c.sc), c.world);
    sim::RunState st = sim::begin_run(c.world, c.sc);
    sim::RunControl ctl;
    std::uint64_t polls = 0;
    ctl.stop_requested = [&] { return stop_after > 0 && ++polls > stop_after; };
    return sim::run_collapse(c.world, c.sc, st, ctl, writer, r);
}

sim::VoronoiColumn prepared(bool adaptive = false) {
    sim::Settings s = voronoi_settings();
    if (adaptive) s.time.dt_rule = sim::DtRule::adaptive;
    sim::VoronoiColumn c = sim::build_voronoi_column_world(s);
    sim::release_tube(c.world, c.sc);
    return c;
}

} // namespace

TEST_CASE("a Voronoi run file holds the shapes as renderers read them", "[data][poly]") {
    sim::VoronoiColumn c = prepared();
    c.sc.settings.time.t_end_s = 0.002;
    const std::string out = tmp("voronoi_shapes.h5");
    sim::RunResult r;
    REQUIRE(run(c, out, 0, &r) == sim::RunStatus::finished);
    data::RunFileReader rd(out);
    data::H5File& f = rd.file();
    const sim::poly::ShapeTable& t = c.world.poly()->shapes();
    const auto voff = f.read<std::uint32_t>("/static/shapes/vertex_offset");
    std::vector<hsize_t> vd;
    const auto verts = f.read<double>("/static/shapes/vertices_m", &vd);
    const auto foff = f.read<std::uint32_t>("/static/shapes/face_offset");
    const auto fvoff = f.read<std::uint32_t>("/static/shapes/face_vertex_offset");
    const auto fv = f.read<std::uint32_t>("/static/shapes/face_vertices");
    const auto rs = f.read<double>("/static/shapes/sphero_radius_m");
    REQUIRE(voff.size() == t.size() + 1);
    REQUIRE(foff.size() == t.size() + 1);
    REQUIRE(vd == std::vector<hsize_t>{voff.back(), 3});
    REQUIRE(fvoff.size() == foff.back() + 1);
    REQUIRE(rs.size() == t.size());
    // every face: local indices, CCW seen from outside (Newell normal along the outward side)
    std::size_t bad = 0;
    for (std::size_t s = 0; s < t.size(); ++s) {
        CHECK(rs[s] == t[s].sphero_radius);
        sim::Vec3 centre = sim::Vec3::Zero();
        for (std::uint32_t v = voff[s]; v < voff[s + 1]; ++v)
            centre += sim::Vec3(verts[3 * v], verts[3 * v + 1], verts[3 * v + 2]);
        centre /= static_cast<double>(voff[s + 1] - voff[s]);
        for (std::uint32_t fc = foff[s]; fc < foff[s + 1]; ++fc) {
            sim::Vec3 n = sim::Vec3::Zero(), c0 = sim::Vec3::Zero();
            const std::uint32_t m = fvoff[fc + 1] - fvoff[fc];
            for (std::uint32_t j = 0; j < m; ++j) {
                const std::uint32_t a = fv[fvoff[fc] + j], b = fv[fvoff[fc] + (j + 1) % m];
                if (a >= voff[s + 1] - voff[s]) ++bad;
                const sim::Vec3 pa(verts[3 * (voff[s] + a)], verts[3 * (voff[s] + a) + 1],
                                   verts[3 * (voff[s] + a) + 2]);
                const sim::Vec3 pb(verts[3 * (voff[s] + b)], verts[3 * (voff[s] + b) + 1],
                                   verts[3 * (voff[s] + b) + 2]);
                n += pa.cross(pb);
                c0 += pa;
            }
            if (n.dot(c0 / m - centre) <= 0) ++bad;
        }
    }
    CHECK(bad == 0);
    // shapes of the grains, and centres near the origin of their body frames
    const auto gs = rd.grain_shapes();
    REQUIRE(gs.size() == c.world.particles().n_mobile);
    for (std::int32_t s : gs) CHECK((s >= 0 && static_cast<std::size_t>(s) < t.size()));
    // the table read back is the one that ran, bitwise
    const auto back = rd.shapes();
    REQUIRE(back);
    REQUIRE(back->size() == t.size());
    CHECK(back->vert == t.vert);
    CHECK(back->edge_vert == t.edge_vert);
    CHECK(back->edge_face == t.edge_face);
    CHECK(back->edge_half == t.edge_half);
    CHECK(back->loop == t.loop);
    CHECK(back->face_normal == t.face_normal);
    CHECK(back->face_offset == t.face_offset);
    CHECK(back->face_centre == t.face_centre);
    CHECK(back->face_radius == t.face_radius);
    bool records = true;
    for (std::size_t s = 0; s < t.size(); ++s)
        records = records && (*back)[s].bound_radius == t[s].bound_radius &&
                  (*back)[s].volume == t[s].volume &&
                  (*back)[s].inertia_per_density == t[s].inertia_per_density;
    CHECK(records);
    CHECK(rd.results().at("max_springs") == r.max_springs);
}

TEST_CASE("a resumed Voronoi run equals an uninterrupted one", "[data][poly][resume]") {
    // with the fixed step and with the adaptive one (its ladder and bound travel through the
    // checkpoint)
    const bool adaptive = GENERATE(false, true);
    CAPTURE(adaptive);
    sim::VoronoiColumn a = prepared(adaptive);
    sim::RunResult ra;
    REQUIRE(run(a, tmp("voronoi_full.h5"), 0, &ra) == sim::RunStatus::finished);
    const sim::WorldState fa = sim::save_state(a.world);

    sim::VoronoiColumn b = prepared(adaptive);
    const std::string out = tmp("voronoi_stopped.h5");
    sim::RunResult unused;
    // stopped mid-way (an odd step, between two observations), whatever the run's length
    REQUIRE(ra.steps > 100);
    REQUIRE(run(b, out, ra.steps / 2 | 1u, &unused) == sim::RunStatus::interrupted);
    REQUIRE(fs::exists(out + ".ckpt"));
    sim::RunState st;
    std::string warning;
    data::RunFileWriter writer = data::RunFileWriter::resume(out, st, &warning);
    CHECK(warning.empty());
    REQUIRE(st.world.shapes);
    std::size_t feature_springs = 0, vertex_springs = 0;
    for (const sim::ContactKey& k : st.world.contacts.keys)
        ++(sim::is_wall_body(k.id_b) ? vertex_springs : feature_springs);
    CHECK(feature_springs > 0); // feature springs in the checkpoint
    CHECK(vertex_springs > 0);  // vertex springs on the base
    // the scenario is resolved again from the file, as `pilelab simulate --resume` does
    const sim::Scenario sc =
        sim::resolve_scenario(b.sc.settings, data::RunFileReader(out + ".ckpt").grain_stats());
    CHECK(sc.contact.dt == b.sc.contact.dt);
    CHECK(sc.contact.kn == b.sc.contact.kn);
    sim::World w = sim::restore_world(st.world, sc);
    sim::RunResult rb;
    REQUIRE(sim::run_collapse(w, sc, st, {}, writer, &rb) == sim::RunStatus::finished);
    CHECK(ra.R_inf == rb.R_inf);
    CHECK(ra.radii_8 == rb.radii_8);
    CHECK(ra.R99 == rb.R99);
    CHECK(ra.H_inf == rb.H_inf);
    CHECK(ra.E_max == rb.E_max);
    CHECK(ra.steps == rb.steps);
    CHECK(ra.max_overlap_over_d == rb.max_overlap_over_d);
    CHECK(ra.max_springs == rb.max_springs);
    CHECK(ra.contact_fraction == rb.contact_fraction);
    CHECK(ra.dt == rb.dt);
    CHECK(ra.t_end == rb.t_end);
    const sim::WorldState fb = sim::save_state(w);
    REQUIRE(fa.x.size() == fb.x.size());
    bool same = true;
    for (std::size_t i = 0; i < fa.x.size(); ++i)
        same = same && fa.x[i] == fb.x[i] && fa.q[i].coeffs() == fb.q[i].coeffs() &&
               fa.w[i] == fb.w[i] && fa.v[i] == fb.v[i];
    CHECK(same);
    CHECK(fa.contacts.keys == fb.contacts.keys);
    CHECK(fa.contacts.values == fb.contacts.values);
    CHECK(data::RunFileReader(out).snapshot_count() ==
          data::RunFileReader(std::string(PILELAB_TEST_TMP) + "/voronoi_full.h5").snapshot_count());
}

TEST_CASE("every dataset of a run file carries a unit and a description, all in data/README",
          "[data][docs]") {
    // a Voronoi run (it has every dataset a sphere run has, plus the shapes and feature springs)
    // and its checkpoint, stopped half-way so that the checkpoint exists
    sim::VoronoiColumn c = prepared();
    c.sc.settings.time.t_end_s = 0.004;
    c.sc.settings.output.checkpoint_interval_wall_s = 0;
    const std::string out = tmp("voronoi_docs.h5");
    REQUIRE(run(c, out, 0, nullptr) == sim::RunStatus::finished);
    sim::VoronoiColumn c2 = prepared();
    const std::string cut = tmp("voronoi_docs_cut.h5");
    REQUIRE(run(c2, cut, 3, nullptr) == sim::RunStatus::interrupted);
    std::string readme;
    {
        std::ifstream in(std::string(PILELAB_SOURCE_DIR) + "/data/README.md");
        readme.assign(std::istreambuf_iterator<char>(in), {});
    }
    for (const std::string& path : {out, cut + ".ckpt", cut + ".part"}) {
        INFO(path);
        data::H5File f(path, data::H5File::Mode::read_write);
        // describe_datasets reports what the table does not know: nothing
        CHECK(data::describe_datasets(f, data::run_file_docs()).empty());
        for (const data::Doc& d : data::run_file_docs()) {
            if (!f.exists(d.name)) continue; // sphere-only or optional datasets
            INFO(d.name);
            CHECK(f.attr_string(d.name, "unit") == d.unit);
            CHECK(f.attr_string(d.name, "description") == d.description);
        }
    }
    // data/README lists every dataset of the table and every result quantity
    for (const data::Doc& d : data::run_file_docs()) {
        INFO(d.name);
        CHECK(readme.find("| `" + std::string(d.name) + "` | " + d.unit + " | " + d.description +
                          " |") != std::string::npos);
    }
    for (const data::Doc& d : data::result_docs()) {
        INFO(d.name);
        CHECK(readme.find("| `" + std::string(d.name) + "` | " + d.unit + " | " + d.description +
                          " |") != std::string::npos);
    }
    // the configuration is a scalar string: the text itself (h5py: f[...][()])
    data::H5File f(out, data::H5File::Mode::read);
    CHECK(f.dims("/input/config_toml").empty());
}

TEST_CASE("export --vtk: every Voronoi grain as its posed faces, one file per snapshot",
          "[data][vtk]") {
    sim::VoronoiColumn c = prepared();
    c.sc.settings.time.t_end_s = 0.004;
    const std::string out = tmp("voronoi_vtk.h5");
    REQUIRE(run(c, out, 0, nullptr) == sim::RunStatus::finished);
    const data::RunFileReader r(out);
    const std::size_t S = r.snapshot_count();
    const std::string dir = std::string(PILELAB_TEST_TMP) + "/voronoi_vtk";
    fs::remove_all(dir);
    const auto files = data::export_vtk(out, dir, {S - 1});
    REQUIRE(files.size() == 2); // one .vtu and the .pvd
    std::string xml;
    {
        std::ifstream in(files[0]);
        xml.assign(std::istreambuf_iterator<char>(in), {});
    }
    // the counts: every face of every grain a polygon over the grain's own vertices
    const auto table = r.shapes();
    const auto shape = r.grain_shapes();
    std::size_t nv = 0, nf = 0;
    for (std::int32_t s : shape) {
        nv += table->shapes[static_cast<std::size_t>(s)].nv;
        nf += table->shapes[static_cast<std::size_t>(s)].nf;
    }
    std::smatch m;
    REQUIRE(std::regex_search(xml, m,
                              std::regex(R"re(NumberOfPoints="(\d+)" NumberOfCells="(\d+)")re")));
    CHECK(std::stoul(m[1]) == nv);
    CHECK(std::stoul(m[2]) == nf);
    // the first point is the first grain's first vertex, posed: x + q v
    const auto x = r.snapshot_positions(S - 1);
    const auto q = r.snapshot_orientations(S - 1);
    const sim::Vec3 v0 =
        x[0] + q[0] * table->vert[table->shapes[static_cast<std::size_t>(shape[0])].v0];
    const std::size_t p = xml.find("format=\"ascii\">\n") + 16;
    std::istringstream first(xml.substr(p, 200));
    sim::Vec3 got;
    first >> got.x() >> got.y() >> got.z();
    CHECK((got - v0).norm() < 1e-10); // 9 significant digits of millimetres
    // a missing snapshot is refused with the count
    CHECK_THROWS_WITH(data::export_vtk(out, dir, {S}),
                      Catch::Contains("does not exist (the file has " + std::to_string(S)));

    // with meshes (--rounded): each grain is its shape's mesh, posed, with rotated normals
    std::vector<data::BodyMesh> meshes(table->shapes.size());
    for (std::size_t s = 0; s < meshes.size(); ++s) { // a stand-in mesh: two triangles per shape
        const auto& rec = table->shapes[s];
        for (std::uint32_t v = 0; v < 4; ++v) {
            meshes[s].position_m.push_back(table->vert[rec.v0 + v]);
            meshes[s].normal.push_back(table->vert[rec.v0 + v].normalized());
        }
        meshes[s].triangles = {0, 1, 2, 0, 2, 3};
    }
    const auto rounded = data::export_vtk(out, dir + "_rounded", {S - 1}, &meshes);
    std::string rx;
    {
        std::ifstream in(rounded[0]);
        rx.assign(std::istreambuf_iterator<char>(in), {});
    }
    REQUIRE(std::regex_search(rx, m,
                              std::regex(R"re(NumberOfPoints="(\d+)" NumberOfCells="(\d+)")re")));
    CHECK(std::stoul(m[1]) == 4 * shape.size());
    CHECK(std::stoul(m[2]) == 2 * shape.size());
    CHECK(rx.find("<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n5\n5\n") !=
          std::string::npos); // VTK_TRIANGLE
    const std::size_t pn = rx.find("Name=\"Normals\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    REQUIRE(pn != std::string::npos);
    std::istringstream nin(rx.substr(pn + 54, 200));
    sim::Vec3 n0;
    nin >> n0.x() >> n0.y() >> n0.z();
    CHECK((n0 - q[0] * meshes[static_cast<std::size_t>(shape[0])].normal[0]).norm() < 1e-5);
    const std::size_t pp = rx.find("format=\"ascii\">\n") + 16;
    std::istringstream rin(rx.substr(pp, 200));
    rin >> got.x() >> got.y() >> got.z();
    CHECK((got - v0).norm() < 1e-10);
    // meshes that do not match the file's shapes are refused
    meshes.pop_back();
    CHECK_THROWS_WITH(data::export_vtk(out, dir + "_rounded", {S - 1}, &meshes),
                      Catch::Contains("meshes for"));
}

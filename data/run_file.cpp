// SPDX-License-Identifier: MIT
#include "data/run_file.h"

#include <cmath>
#include <cstdio>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unistd.h>

#include <omp.h>

#include "data/docs.h"
#include "data/result_file.h"
#include "data/version.h"
#include "sim/poly/polyhedron.h"
#include "sim/poly_contacts.h"
#include "sim/time_step.h"

namespace pilelab::data {
namespace fs = std::filesystem;
using sim::Quat;
using sim::Vec3;

namespace {

std::vector<double> flat(const std::vector<Vec3>& v) {
    std::vector<double> out(3 * v.size());
    for (std::size_t k = 0; k < v.size(); ++k)
        for (int c = 0; c < 3; ++c) out[3 * k + static_cast<std::size_t>(c)] = v[k][c];
    return out;
}

std::vector<double> flat(const std::vector<Quat>& v) {
    std::vector<double> out(4 * v.size());
    for (std::size_t k = 0; k < v.size(); ++k) {
        out[4 * k] = v[k].w();
        out[4 * k + 1] = v[k].x();
        out[4 * k + 2] = v[k].y();
        out[4 * k + 3] = v[k].z();
    }
    return out;
}

std::vector<Vec3> vec3s(const std::vector<double>& v) {
    std::vector<Vec3> out(v.size() / 3);
    for (std::size_t k = 0; k < out.size(); ++k)
        out[k] = Vec3(v[3 * k], v[3 * k + 1], v[3 * k + 2]);
    return out;
}

std::vector<Quat> quats(const std::vector<double>& v) {
    std::vector<Quat> out(v.size() / 4);
    for (std::size_t k = 0; k < out.size(); ++k)
        out[k] = Quat(v[4 * k], v[4 * k + 1], v[4 * k + 2], v[4 * k + 3]);
    return out;
}

/// A dataset that must hold exactly rows * cols values (a damaged or foreign file must never be
/// read past its end); the error names the object and what the header says.
template <class T>
std::vector<T> read_exact(const H5File& f, const std::string& dset, std::size_t rows,
                          std::size_t cols, const char* what) {
    if (!f.exists(dset)) throw H5Error(f.path() + ":" + dset + ": missing");
    std::size_t size = 1; // from the dataset's shape, before reading what it claims
    for (const auto d : f.dims(dset)) size *= static_cast<std::size_t>(d);
    if (size != rows * cols)
        throw H5Error(f.path() + ":" + dset + ": " + std::to_string(size) + " values, expected " +
                      std::to_string(rows * cols) + " (" + std::to_string(rows) + " " + what +
                      (cols > 1 ? " x " + std::to_string(cols) : std::string()) + ")");
    return f.read<T>(dset);
}

void require_finite(const H5File& f, const std::string& dset, const std::vector<double>& v) {
    for (std::size_t k = 0; k < v.size(); ++k)
        if (!std::isfinite(v[k]))
            throw H5Error(f.path() + ":" + dset + ": value " + std::to_string(k) +
                          " is not finite (a damaged file)");
}

void require_positive(const H5File& f, const std::string& dset, const std::vector<double>& v) {
    for (std::size_t k = 0; k < v.size(); ++k)
        if (!(std::isfinite(v[k]) && v[k] > 0))
            throw H5Error(f.path() + ":" + dset + ": value " + std::to_string(k) +
                          " is not a positive number (a damaged file)");
}

/// Number of [[species]] the run had (/static/species/names).
std::size_t species_count(const H5File& f) {
    if (!f.exists("/static/species/names")) return sim::max_species;
    return f.read_strings("/static/species/names").size();
}

void require_species(const H5File& f, const std::string& dset, const std::vector<std::uint8_t>& v) {
    const std::size_t ns = species_count(f);
    for (std::size_t k = 0; k < v.size(); ++k)
        if (v[k] >= ns)
            throw H5Error(f.path() + ":" + dset + ": grain " + std::to_string(k) + " has species " +
                          std::to_string(v[k]) + ", the run has " + std::to_string(ns));
}

/// Grains of a run file as its header says: mobile (/static/grains) or fixed (/static/fixed),
/// counted by their ids (files without ids, e.g. written by a test fixture: by their radii).
std::size_t header_grains(const H5File& f, const char* group) {
    for (const char* set : {"/id", "/radius_m"}) {
        const std::string d = std::string(group) + set;
        if (!f.exists(d)) continue;
        const auto dims = f.dims(d);
        if (dims.size() != 1) throw H5Error(f.path() + ":" + d + ": expected a list");
        return dims[0];
    }
    if (std::string(group) == "/static/fixed") return 0; // a run without fixed grains
    throw H5Error(f.path() + ":" + group + "/id: missing (not a complete run file)");
}

hsize_t hs(std::size_t n) {
    return static_cast<hsize_t>(n);
}

void fsync_path(const std::string& p) {
    const int fd = ::open(p.c_str(), O_RDONLY);
    if (fd >= 0) {
        ::fsync(fd);
        ::close(fd);
    }
}

void atomic_rename(const std::string& from, const std::string& to) {
    fsync_path(from);
    if (std::rename(from.c_str(), to.c_str()) != 0)
        throw H5Error("cannot rename " + from + " to " + to);
    fsync_path(fs::path(to).parent_path().empty() ? "." : fs::path(to).parent_path().string());
}

// [poly] The shape table of a polyhedral world (data/README layout in run_file.h). The first six
// datasets are what renderers need; the last four make the table exact for resumes.
void write_shapes(H5File& f, const sim::poly::ShapeTable& t) {
    const std::string S = "/static/shapes/";
    std::vector<std::uint32_t> voff{0}, foff{0}, fvoff{0}, fv;
    std::vector<double> verts, rs, normals, planes, vol, inertia;
    for (std::size_t k = 0; k < t.size(); ++k) {
        const sim::poly::ShapeRecord& r = t[k];
        for (std::size_t v = 0; v < r.nv; ++v)
            for (int c = 0; c < 3; ++c) verts.push_back(t.vert[r.v0 + v][c]);
        voff.push_back(voff.back() + r.nv);
        for (std::size_t fc = 0; fc < r.nf; ++fc) {
            const std::size_t g = r.f0 + fc;
            for (std::size_t j = 0; j < t.face_nv[g]; ++j) fv.push_back(t.loop[t.face_loop[g] + j]);
            fvoff.push_back(static_cast<std::uint32_t>(fv.size()));
            for (int c = 0; c < 3; ++c) normals.push_back(t.face_normal[g][c]);
            planes.push_back(t.face_offset[g]);
        }
        foff.push_back(foff.back() + r.nf);
        rs.push_back(r.sphero_radius);
        vol.push_back(r.volume);
        for (int c = 0; c < 3; ++c) inertia.push_back(r.inertia_per_density[c]);
    }
    f.write(S + "vertex_offset", voff);
    f.write(S + "vertices_m", verts, {hs(voff.back()), 3});
    f.write(S + "face_offset", foff);
    f.write(S + "face_vertex_offset", fvoff);
    f.write(S + "face_vertices", fv);
    f.write(S + "sphero_radius_m", rs);
    f.write(S + "face_normal", normals, {hs(foff.back()), 3});
    f.write(S + "face_plane_offset_m", planes);
    f.write(S + "volume_m3", vol);
    f.write(S + "inertia_per_density_m5", inertia, {hs(t.size()), 3});
    f.attr("/static/shapes", "frame",
           std::string("body frame: centre of mass at the origin, "
                       "principal axes; world = x + R(q) v"));
}

std::shared_ptr<const sim::poly::ShapeTable> read_shapes(const H5File& f) {
    const std::string S = "/static/shapes/";
    if (!f.exists("/static/shapes/vertex_offset")) return nullptr;
    const auto voff = f.read<std::uint32_t>(S + "vertex_offset");
    const auto verts = f.read<double>(S + "vertices_m");
    const auto foff = f.read<std::uint32_t>(S + "face_offset");
    const auto fvoff = f.read<std::uint32_t>(S + "face_vertex_offset");
    const auto fv = f.read<std::uint32_t>(S + "face_vertices");
    const auto rs = f.read<double>(S + "sphero_radius_m");
    const auto normals = f.read<double>(S + "face_normal");
    const auto planes = f.read<double>(S + "face_plane_offset_m");
    const auto vol = f.read<double>(S + "volume_m3");
    const auto inertia = f.read<double>(S + "inertia_per_density_m5");
    const std::size_t ns = rs.size();
    if (voff.size() != ns + 1 || foff.size() != ns + 1 || vol.size() != ns ||
        inertia.size() != 3 * ns || fvoff.size() != foff.back() + 1 ||
        normals.size() != 3 * foff.back() || planes.size() != foff.back() ||
        verts.size() != 3 * std::size_t{voff.back()} || fv.size() != fvoff.back())
        throw H5Error(f.path() + ": /static/shapes: inconsistent sizes");
    // offsets rise, and every face names vertices of its own shape
    bool ok = voff.front() == 0 && foff.front() == 0 && fvoff.front() == 0;
    for (std::size_t k = 0; ok && k < ns; ++k) {
        ok = voff[k] <= voff[k + 1] && foff[k] <= foff[k + 1];
        for (std::uint32_t fc = foff[k]; ok && fc < foff[k + 1]; ++fc) {
            ok = fvoff[fc] <= fvoff[fc + 1];
            for (std::uint32_t j = fvoff[fc]; ok && j < fvoff[fc + 1]; ++j)
                ok = fv[j] < voff[k + 1] - voff[k];
        }
    }
    require_finite(f, S + "vertices_m", verts);
    require_finite(f, S + "face_normal", normals);
    require_finite(f, S + "face_plane_offset_m", planes);
    for (std::size_t k = 0; k < rs.size(); ++k)
        if (!(std::isfinite(rs[k]) && rs[k] >= 0))
            throw H5Error(f.path() + ":" + S + "sphero_radius_m: value " + std::to_string(k) +
                          " is not a non-negative number (a damaged file)");
    require_positive(f, S + "volume_m3", vol);
    require_positive(f, S + "inertia_per_density_m5", inertia);
    if (!ok) throw H5Error(f.path() + ": /static/shapes: offsets or face vertices out of range");
    auto t = std::make_shared<sim::poly::ShapeTable>();
    for (std::size_t k = 0; k < ns; ++k) {
        std::vector<Vec3> v;
        for (std::uint32_t j = voff[k]; j < voff[k + 1]; ++j)
            v.emplace_back(verts[3 * j], verts[3 * j + 1], verts[3 * j + 2]);
        std::vector<std::vector<std::uint32_t>> loops;
        std::vector<Vec3> n;
        std::vector<double> h;
        for (std::uint32_t fc = foff[k]; fc < foff[k + 1]; ++fc) {
            loops.emplace_back(fv.begin() + fvoff[fc], fv.begin() + fvoff[fc + 1]);
            n.emplace_back(normals[3 * fc], normals[3 * fc + 1], normals[3 * fc + 2]);
            h.push_back(planes[fc]);
        }
        sim::poly::ConvexPolyhedron p = sim::poly::make_polyhedron(std::move(v), loops, &n);
        p.normal = n; // exactly as stored (make_polyhedron renormalises them)
        p.offset = h;
        t->add_body(p, rs[k], vol[k], Vec3(inertia[3 * k], inertia[3 * k + 1], inertia[3 * k + 2]));
    }
    return t;
}

/// 2: the checkpoint's contacts in one store (/checkpoint/contacts, sim/contact_model.h)
constexpr std::int64_t run_format_version = 2;

void write_header(H5File& f, const RunHeader& h, const sim::World& w0) {
    const sim::Scenario& sc = *h.scenario;
    f.attr("/", "format", std::string("pilelab-run"));
    f.attr("/", "format_version", run_format_version);
    f.attr("/", "status", std::string("running"));
    f.attr("/", "units", std::string("SI: m, s, kg, J, N"));
    f.write_string("/input/config_toml", h.input.config_toml);
    if (!h.input.text_as_written.empty())
        f.write_string("/input/config_as_written", h.input.text_as_written);
    if (!h.input.overrides.empty()) f.write_strings("/input/overrides", h.input.overrides);
    for (const auto& [k, v] : h.input.flat) f.attr("/input", k, v);
    const auto& pv = h.provenance;
    f.attr("/provenance", "pilelab_version", pv.version);
    f.attr("/provenance", "git_revision", pv.git_revision);
    f.attr("/provenance", "command_line", pv.command_line);
    f.attr("/provenance", "host", pv.host);
    f.attr("/provenance", "started_utc", pv.started_utc);
    f.attr("/provenance", "seed", static_cast<std::int64_t>(pv.seed));
    f.attr("/provenance", "threads", static_cast<std::int64_t>(pv.threads));
    f.attr("/provenance", "resumes", std::int64_t{0});

    const auto& c = sc.contact;
    const std::string S = "/scenario";
    f.attr(S, "kn_N_m", c.kn);
    f.attr(S, "kt_N_m", c.kt);
    f.attr(S, "zeta", c.zeta);
    f.attr(S, "restitution", sc.settings.contact.restitution);
    f.attr(S, "damping", std::string(sim::to_string(c.damping)));
    f.attr(S, "dt_s", c.dt);
    f.attr(S, "t_c_s", sc.t_c);
    f.attr(S, "dt_max_s", sc.dt_max);
    f.attr(S, "kn_rule", sc.kn_rule);
    f.attr(S, "d_mean_m", sc.grains.d_mean);
    f.attr(S, "d_min_m", sc.grains.d_min);
    f.attr(S, "d_max_m", sc.grains.d_max);
    f.attr(S, "height_m", sc.grains.height);
    f.attr(S, "z_ref_m", sc.z_ref);
    f.attr(S, "plane_z_m", sc.plane_z);
    f.attr(S, "skin_m", sc.skin);
    f.attr(S, "keep_gap_m", sc.keep_gap);
    f.attr(S, "base_half_width_m", sc.base_half_width);
    f.attr(S, "R_i_m", sc.settings.column.radius_m);
    f.attr(S, "packing_source", h.packing_source);
    f.attr(S, "fill_inserted", static_cast<std::int64_t>(h.fill.inserted));
    f.attr(S, "fill_steps", static_cast<std::int64_t>(h.fill.steps));
    f.attr(S, "fill_sim_time_s", h.fill.sim_time);
    f.attr(S, "fill_wall_s", h.fill.wall_s);
    if (!std::isnan(sc.grains.m_min)) f.attr(S, "m_min_kg", sc.grains.m_min); // [poly]
    f.attr(S, "dt_multiplicity", sc.dt_multiplicity);
    f.attr(S, "feature_skin_m", sc.feature_skin);
    f.attr(S, "grain_shape", std::string(sim::to_string(sc.settings.grains.shape)));
    if (const sim::PolyContacts* e = w0.poly()) write_shapes(f, e->shapes());

    // static data: mobile grains in id order, fixed grains in id order
    const sim::Particles& p = w0.particles();
    std::vector<std::uint32_t> gid, fid;
    std::vector<double> gr, gm, fr;
    std::vector<std::uint8_t> gs;
    std::vector<std::int32_t> gsh;
    std::vector<Vec3> fx;
    for (std::uint32_t id = 0; id < p.size(); ++id) {
        const std::uint32_t i = p.index_of_id[id];
        if (i < p.n_mobile) {
            gid.push_back(id);
            gr.push_back(p.r[i]);
            gm.push_back(p.m[i]);
            gs.push_back(p.species[i]);
            gsh.push_back(p.shape[i]);
        } else {
            fid.push_back(id);
            fx.push_back(p.x[i]);
            fr.push_back(p.r[i]);
        }
    }
    f.write("/static/grains/id", gid);
    f.write("/static/grains/radius_m", gr);
    f.write("/static/grains/mass_kg", gm);
    f.write("/static/grains/species", gs);
    f.write("/static/grains/shape", gsh);
    f.write("/static/fixed/id", fid);
    f.write("/static/fixed/position_m", flat(fx), {hs(fx.size()), 3});
    f.write("/static/fixed/radius_m", fr);
    const auto& sp = sc.settings.grains.species;
    std::vector<std::string> names;
    std::vector<double> dens, mub, mu;
    for (const auto& s : sp) {
        names.push_back(s.name);
        dens.push_back(s.density_kg_m3);
    }
    for (std::size_t a = 0; a < sp.size(); ++a) {
        mub.push_back(c.friction.mu_base[a]);
        for (std::size_t b = 0; b < sp.size(); ++b) mu.push_back(c.friction.mu[a][b]);
    }
    f.write_strings("/static/species/names", names);
    f.write("/static/species/density_kg_m3", dens);
    f.write("/static/species/mu", mu, {hs(sp.size()), hs(sp.size())});
    f.write("/static/species/mu_base", mub);
    f.attr("/static/species", "mu_tube", c.friction.mu_tube);
}

void create_snapshot_sets(H5File& f, std::size_t n) {
    f.create_growing<double>("/snapshots/time_s", {}, 64);
    f.create_growing<double>("/snapshots/position_m", {hs(n), 3}, 1);
    f.create_growing<double>("/snapshots/orientation_wxyz", {hs(n), 4}, 1);
    f.create_growing<double>("/snapshots/velocity_m_s", {hs(n), 3}, 1);
    f.create_growing<double>("/snapshots/angular_velocity_rad_s", {hs(n), 3}, 1);
}

const char* snapshot_sets[] = {"/snapshots/time_s", "/snapshots/position_m",
                               "/snapshots/orientation_wxyz", "/snapshots/velocity_m_s",
                               "/snapshots/angular_velocity_rad_s"};

void write_series(H5File& f, const std::vector<sim::Observation>& s) {
    const std::size_t n = s.size();
    const std::size_t np = n ? s[0].contact_fraction.size() : 0;
    std::vector<double> t, ke, ker, rf, r99, rc, h, mo, mwo, radii, cf, dts, dtl;
    std::vector<std::uint64_t> ncl, con, spr, mspr, mwspr;
    for (const auto& o : s) {
        dts.push_back(o.dt);
        dtl.push_back(o.dt_over_limit);
        spr.push_back(o.springs);
        mspr.push_back(o.max_springs);
        mwspr.push_back(o.max_wall_springs);
        t.push_back(o.t);
        ke.push_back(o.ke_mean);
        ker.push_back(o.ke_rot_mean);
        rf.push_back(o.r_front);
        r99.push_back(o.r99);
        rc.push_back(o.r_cluster);
        h.push_back(o.h_axis);
        mo.push_back(o.max_overlap);
        mwo.push_back(o.max_wall_overlap);
        radii.insert(radii.end(), o.radii.begin(), o.radii.end());
        cf.insert(cf.end(), o.contact_fraction.begin(), o.contact_fraction.end());
        ncl.push_back(o.n_cluster);
        con.push_back(o.contacts);
    }
    const std::string T = "/timeseries/";
    f.write(T + "time_s", t);
    f.write(T + "ke_mean_J", ke);
    f.write(T + "ke_rot_mean_J", ker);
    f.write(T + "r_front_m", rf);
    f.write(T + "radii_8_m", radii, {hs(n), 8});
    f.write(T + "r99_m", r99);
    f.write(T + "r_cluster_m", rc);
    f.write(T + "h_axis_m", h);
    f.write(T + "max_overlap_m", mo);
    f.write(T + "max_wall_overlap_m", mwo);
    f.write(T + "n_cluster", ncl);
    f.write(T + "contacts", con);
    f.write(T + "contact_fraction", cf, {hs(n), hs(np)});
    f.write(T + "springs", spr); // [poly] touching feature springs (0 for spheres)
    f.write(T + "max_springs", mspr);
    f.write(T + "max_wall_springs", mwspr);
    f.write(T + "dt_s", dts);
    f.write(T + "dt_over_limit", dtl);
}

std::vector<sim::Observation> read_series(const H5File& f, std::size_t n) {
    const std::string T = "/timeseries/";
    if (!f.exists(T + "time_s")) throw H5Error(f.path() + ":" + T + "time_s: missing");
    const std::size_t rows = f.dims(T + "time_s")[0];
    if (rows < n) throw H5Error(f.path() + ": time series shorter than the checkpoint says");
    // every column has the rows of time_s (a short one would be read past its end)
    auto col = [&](const char* name, std::size_t cols = 1) {
        return read_exact<double>(f, T + name, rows, cols, "time-series rows");
    };
    auto t = col("time_s");
    auto ke = col("ke_mean_J");
    auto ker = col("ke_rot_mean_J");
    auto rf = col("r_front_m");
    auto radii = col("radii_8_m", 8);
    auto r99 = col("r99_m");
    auto rc = col("r_cluster_m");
    auto h = col("h_axis_m");
    auto mo = col("max_overlap_m");
    auto mwo = col("max_wall_overlap_m");
    auto ucol = [&](const char* name) {
        return read_exact<std::uint64_t>(f, T + name, rows, 1, "time-series rows");
    };
    auto ncl = ucol("n_cluster");
    auto con = ucol("contacts");
    if (!f.exists(T + "contact_fraction"))
        throw H5Error(f.path() + ":" + T + "contact_fraction: missing");
    const auto cd = f.dims(T + "contact_fraction");
    const std::size_t np = cd.size() == 2 ? cd[1] : 0;
    auto cf = read_exact<double>(f, T + "contact_fraction", rows, np, "time-series rows");
    std::vector<std::uint64_t> spr(t.size(), 0), mspr(t.size(), 0), mwspr(t.size(), 0);
    if (f.exists(T + "springs")) { // [poly]
        spr = ucol("springs");
        mspr = ucol("max_springs");
        mwspr = ucol("max_wall_springs");
    }
    // older files have no time-step columns (0)
    std::vector<double> dts(t.size(), 0.0), dtl(t.size(), 0.0);
    if (f.exists(T + "dt_s")) {
        dts = col("dt_s");
        dtl = col("dt_over_limit");
    }
    std::vector<sim::Observation> s(n);
    for (std::size_t k = 0; k < n; ++k) {
        auto& o = s[k];
        o.dt = dts[k];
        o.dt_over_limit = dtl[k];
        o.t = t[k];
        o.ke_mean = ke[k];
        o.ke_rot_mean = ker[k];
        o.r_front = rf[k];
        for (std::size_t d = 0; d < 8; ++d) o.radii[d] = radii[8 * k + d];
        o.r99 = r99[k];
        o.r_cluster = rc[k];
        o.h_axis = h[k];
        o.max_overlap = mo[k];
        o.max_wall_overlap = mwo[k];
        o.n_cluster = static_cast<std::uint32_t>(ncl[k]);
        o.contacts = con[k];
        o.springs = spr[k];
        o.max_springs = static_cast<std::uint32_t>(mspr[k]);
        o.max_wall_springs = static_cast<std::uint32_t>(mwspr[k]);
        o.contact_fraction.assign(cf.begin() + static_cast<std::ptrdiff_t>(np * k),
                                  cf.begin() + static_cast<std::ptrdiff_t>(np * (k + 1)));
    }
    return s;
}

/// The contact store of a checkpoint through its schema (sim/contact_model.h): the keys
/// (id_a, id_b, feature) and one dataset per history field, [contacts, width].
void write_contacts(H5File& f, const std::string& g, const sim::ContactRecords& r) {
    const std::size_t nc = r.size();
    std::vector<std::uint32_t> keys(3 * nc);
    for (std::size_t k = 0; k < nc; ++k) {
        keys[3 * k] = r.keys[k].id_a;
        keys[3 * k + 1] = r.keys[k].id_b;
        keys[3 * k + 2] = r.keys[k].feature;
    }
    f.write(g + "/key", keys, {hs(nc), 3});
    std::size_t col = 0;
    for (const sim::HistoryField& h : sim::history_schema) {
        const auto w = static_cast<std::size_t>(h.width);
        std::vector<double> v(nc * w);
        for (std::size_t k = 0; k < nc; ++k)
            for (std::size_t c = 0; c < w; ++c)
                v[k * w + c] = r.values[k * sim::history_width + col + c];
        f.write(g + "/" + h.file, v, {hs(nc), hs(w)});
        col += w;
    }
}

sim::ContactRecords read_contacts(const H5File& f, const std::string& g, std::size_t n_grains) {
    if (!f.exists(g + "/key"))
        throw H5Error(f.path() + ":" + g +
                      "/key: missing (a checkpoint of pilelab before the "
                      "contact store of format 2 cannot be resumed)");
    const std::size_t nc = f.dims(g + "/key")[0];
    const auto keys = read_exact<std::uint32_t>(f, g + "/key", nc, 3, "contacts");
    sim::ContactRecords r;
    r.keys.resize(nc);
    for (std::size_t k = 0; k < nc; ++k) {
        r.keys[k] = {keys[3 * k], keys[3 * k + 1], keys[3 * k + 2]};
        const bool wall_ok = r.keys[k].id_b == sim::wall_body(sim::Wall::base) ||
                             r.keys[k].id_b == sim::wall_body(sim::Wall::tube);
        if (r.keys[k].id_a >= n_grains || (r.keys[k].id_b >= n_grains && !wall_ok) ||
            (!wall_ok && r.keys[k].id_a >= r.keys[k].id_b))
            throw H5Error(f.path() + ":" + g + "/key: contact " + std::to_string(k) +
                          " names grains " + std::to_string(r.keys[k].id_a) + ", " +
                          std::to_string(r.keys[k].id_b) + " (" + std::to_string(n_grains) +
                          " grains; id_a < id_b or a wall)");
    }
    r.values.assign(nc * sim::history_width, 0.0);
    std::size_t col = 0;
    for (const sim::HistoryField& h : sim::history_schema) {
        const auto w = static_cast<std::size_t>(h.width);
        const auto v = read_exact<double>(f, g + "/" + h.file, nc, w, "contacts");
        require_finite(f, g + "/" + h.file, v);
        for (std::size_t k = 0; k < nc; ++k)
            for (std::size_t c = 0; c < w; ++c)
                r.values[k * sim::history_width + col + c] = v[k * w + c];
        col += w;
    }
    r.sort();
    return r;
}

void write_state(H5File& f, const sim::RunState& st) {
    const std::string C = "/checkpoint";
    f.remove(C);
    const sim::WorldState& w = st.world;
    f.attr(C, "t_s", w.t);
    f.attr(C, "steps", static_cast<std::int64_t>(w.steps));
    f.attr(C, "tube_active", static_cast<std::int64_t>(w.tube.active));
    f.attr(C, "tube_radius_m", w.tube.radius);
    f.attr(C, "tube_rim_z_m", w.tube.rim_z);
    f.attr(C, "tube_velocity_m_s", w.tube.velocity);
    f.attr(C, "lifting", static_cast<std::int64_t>(w.lifting));
    f.attr(C, "lift_rim0_m", w.lift_rim0);
    f.attr(C, "lift_speed_m_s", w.lift_speed);
    f.attr(C, "lift_t0_s", w.lift_t0);
    f.attr(C, "stats_max_overlap_m", w.stats.max_overlap);
    f.attr(C, "stats_max_wall_overlap_m", w.stats.max_wall_overlap);
    f.attr(C, "stats_non_finite", static_cast<std::int64_t>(w.stats.non_finite));
    f.attr(C, "stats_max_springs", static_cast<std::int64_t>(w.stats.max_springs));
    f.attr(C, "stats_max_wall_springs", static_cast<std::int64_t>(w.stats.max_wall_springs));
    f.attr(C, "max_springs", static_cast<std::int64_t>(st.max_springs));
    f.attr(C, "max_wall_springs", static_cast<std::int64_t>(st.max_wall_springs));
    f.attr(C, "e_max_J", st.e_max);
    f.attr(C, "t_max_s", st.t_max);
    f.attr(C, "t_f_s", st.t_f);
    f.attr(C, "t_f_set", static_cast<std::int64_t>(st.t_f_set));
    f.attr(C, "max_overlap_m", st.max_overlap);
    f.attr(C, "max_wall_overlap_m", st.max_wall_overlap);
    f.attr(C, "next_observe", static_cast<std::int64_t>(st.next_observe));
    f.attr(C, "next_snapshot", static_cast<std::int64_t>(st.next_snapshot));
    f.attr(C, "omega2_bound_per_s2", w.omega2_bound); // [poly] the adaptive step's state
    f.attr(C, "dt_level", static_cast<std::int64_t>(st.dt_level));
    f.attr(C, "dt_hold", static_cast<std::int64_t>(st.dt_hold));
    f.attr(C, "snapshots", static_cast<std::int64_t>(st.snapshots));
    f.attr(C, "wall_s", st.wall_s);
    f.attr(C, "H_i_m", st.H_i);
    f.attr(C, "phi_i", st.phi_i);
    f.attr(C, "n_series", static_cast<std::int64_t>(st.series.size()));
    const std::size_t n = w.x.size();
    f.write(C + "/mobile", w.mobile);
    const std::pair<const char*, const std::vector<Vec3>*> v3[] = {
        {"/x_m", &w.x}, {"/v_m_s", &w.v},  {"/w_rad_s", &w.w},
        {"/f_N", &w.f}, {"/tq_Nm", &w.tq}, {"/inertia_kg_m2", &w.inertia}};
    for (const auto& [name, a] : v3) f.write(C + name, flat(*a), {hs(n), 3});
    f.write(C + "/q_wxyz", flat(w.q), {hs(n), 4});
    f.write(C + "/r_m", w.r);
    f.write(C + "/m_kg", w.m);
    f.write(C + "/species", w.species);
    f.write(C + "/shape", w.shape);
    write_contacts(f, C + "/contacts", w.contacts);
    if (w.shapes) { // [poly]
        f.attr(C, "feature_skin_m", w.feature_skin);
    }
    write_series(f, st.series);
    describe_datasets(f, run_file_docs());
}

sim::RunState read_state(const H5File& f) {
    const std::string C = "/checkpoint";
    if (!f.exists(C)) throw H5Error(f.path() + ": holds no checkpoint");
    // the scalars, checked as they are read: counters not negative, times, lengths and
    // energies finite (and not negative where they are sizes), t_f finite once it is set
    auto bad = [&](const char* name, const std::string& want) {
        return H5Error(f.path() + ":" + C + "@" + name + ": expected " + want +
                       " (a damaged file)");
    };
    auto count = [&](const char* name) {
        const std::int64_t v = f.attr_int(C, name);
        if (v < 0) throw bad(name, "a count >= 0");
        return static_cast<std::uint64_t>(v);
    };
    auto finite = [&](const char* name) {
        const double v = f.attr_double(C, name);
        if (!std::isfinite(v)) throw bad(name, "a finite number");
        return v;
    };
    auto size = [&](const char* name) {
        const double v = f.attr_double(C, name);
        if (!(std::isfinite(v) && v >= 0))
            throw bad(name, "a finite number >= 0, got " + std::to_string(v));
        return v;
    };
    sim::RunState st;
    sim::WorldState& w = st.world;
    w.t = size("t_s");
    w.steps = count("steps");
    w.tube.active = f.attr_int(C, "tube_active") != 0;
    w.tube.radius = size("tube_radius_m");
    if (!(w.tube.radius > 0)) throw bad("tube_radius_m", "a radius > 0");
    w.tube.rim_z = finite("tube_rim_z_m");
    w.tube.velocity = finite("tube_velocity_m_s");
    w.lifting = f.attr_int(C, "lifting") != 0;
    w.lift_rim0 = finite("lift_rim0_m");
    w.lift_speed = finite("lift_speed_m_s");
    w.lift_t0 = finite("lift_t0_s");
    w.stats.max_overlap = size("stats_max_overlap_m");
    w.stats.max_wall_overlap = size("stats_max_wall_overlap_m");
    w.stats.non_finite = count("stats_non_finite");
    if (f.has_attr(C, "stats_max_springs")) { // [poly]
        w.stats.max_springs = static_cast<std::uint32_t>(f.attr_int(C, "stats_max_springs"));
        w.stats.max_wall_springs =
            static_cast<std::uint32_t>(f.attr_int(C, "stats_max_wall_springs"));
        st.max_springs = static_cast<std::uint32_t>(f.attr_int(C, "max_springs"));
        st.max_wall_springs = static_cast<std::uint32_t>(f.attr_int(C, "max_wall_springs"));
    }
    st.e_max = size("e_max_J");
    st.t_max = size("t_max_s");
    st.t_f = f.attr_double(C, "t_f_s");
    st.t_f_set = f.attr_int(C, "t_f_set") != 0;
    if (st.t_f_set && !std::isfinite(st.t_f))
        throw bad("t_f_s", "a finite halt time (t_f_set is 1)");
    st.max_overlap = size("max_overlap_m");
    st.max_wall_overlap = size("max_wall_overlap_m");
    st.next_observe = count("next_observe");
    st.next_snapshot = count("next_snapshot");
    if (f.has_attr(C, "dt_level")) { // [poly] the adaptive step's state (older files: fixed)
        w.omega2_bound = size("omega2_bound_per_s2");
        const std::uint64_t level = count("dt_level"), hold = count("dt_hold");
        if (level > sim::AdaptiveStep::max_level)
            throw bad("dt_level", "a rung <= " + std::to_string(sim::AdaptiveStep::max_level));
        if (hold > sim::AdaptiveStep::hold_steps)
            throw bad("dt_hold", "a count <= " + std::to_string(sim::AdaptiveStep::hold_steps));
        st.dt_level = static_cast<int>(level);
        st.dt_hold = static_cast<int>(hold);
    }
    const std::uint64_t snapshots = count("snapshots");
    if (snapshots > w.steps + 1)
        throw bad("snapshots",
                  "at most one snapshot per step (steps = " + std::to_string(w.steps) + ")");
    st.snapshots = static_cast<std::uint32_t>(snapshots);
    st.wall_s = size("wall_s");
    st.H_i = size("H_i_m");
    st.phi_i = size("phi_i");
    const auto n_series = static_cast<std::size_t>(count("n_series"));
    // every per-grain array has the grains of the header (mobile + fixed)
    const std::size_t n = header_grains(f, "/static/grains") + header_grains(f, "/static/fixed");
    w.mobile = read_exact<std::uint8_t>(f, C + "/mobile", n, 1, "grains");
    const std::pair<const char*, std::vector<Vec3>*> v3[] = {
        {"/x_m", &w.x}, {"/v_m_s", &w.v},  {"/w_rad_s", &w.w},
        {"/f_N", &w.f}, {"/tq_Nm", &w.tq}, {"/inertia_kg_m2", &w.inertia}};
    for (const auto& [name, a] : v3) {
        const auto v = read_exact<double>(f, C + name, n, 3, "grains");
        require_finite(f, C + name, v);
        *a = vec3s(v);
    }
    const auto q = read_exact<double>(f, C + "/q_wxyz", n, 4, "grains");
    require_finite(f, C + "/q_wxyz", q);
    w.q = quats(q);
    for (std::size_t k = 0; k < n; ++k) // the engine keeps every orientation a unit quaternion
        if (const double norm = w.q[k].norm(); !(std::abs(norm - 1.0) < 1e-6))
            throw H5Error(f.path() + ":" + C + "/q_wxyz: grain " + std::to_string(k) +
                          " has an orientation of norm " + std::to_string(norm) +
                          ", not a unit quaternion (a damaged file)");
    w.r = read_exact<double>(f, C + "/r_m", n, 1, "grains");
    require_positive(f, C + "/r_m", w.r);
    w.m = read_exact<double>(f, C + "/m_kg", n, 1, "grains");
    require_positive(f, C + "/m_kg", w.m);
    for (std::size_t k = 0; k < n; ++k)
        if (w.mobile[k] && !(w.inertia[k].minCoeff() > 0))
            throw H5Error(f.path() + ":" + C + "/inertia_kg_m2: grain " + std::to_string(k) +
                          " has no positive moment of inertia (a damaged file)");
    w.species = read_exact<std::uint8_t>(f, C + "/species", n, 1, "grains");
    require_species(f, C + "/species", w.species);
    w.shape = read_exact<std::int32_t>(f, C + "/shape", n, 1, "grains");
    w.contacts = read_contacts(f, C + "/contacts", n);
    w.shapes = read_shapes(f); // [poly]
    if (!w.shapes)
        for (std::size_t k = 0; k < n; ++k)
            if (w.shape[k] != -1)
                throw H5Error(f.path() + ":" + C + "/shape: grain " + std::to_string(k) +
                              " is not a sphere, but the file has no /static/shapes");
    if (w.shapes) {
        const std::size_t ns = w.shapes->size();
        for (std::size_t k = 0; k < n; ++k)
            if (w.shape[k] < -1 || w.shape[k] >= static_cast<std::int32_t>(ns))
                throw H5Error(f.path() + ":" + C + "/shape: grain " + std::to_string(k) +
                              " has shape " + std::to_string(w.shape[k]) + ", the file has " +
                              std::to_string(ns));
        w.feature_skin = f.attr_double(C, "feature_skin_m");
    }
    st.series = read_series(f, n_series);
    return st;
}

void copy_group(const H5File& from, H5File& to, const char* g) {
    if (!from.exists(g)) return;
    to.remove(g);
    if (H5Ocopy(from.id(), g, to.id(), g, H5P_DEFAULT, H5P_DEFAULT) < 0)
        throw H5Error(to.path() + ": cannot copy " + g + " from " + from.path());
}

void copy_header(const H5File& from, H5File& to) {
    for (const char* g : {"/input", "/provenance", "/scenario", "/static"}) copy_group(from, to, g);
    to.attr("/", "format", std::string("pilelab-run"));
    to.attr("/", "format_version", run_format_version);
    to.attr("/", "units", std::string("SI: m, s, kg, J, N"));
}

/// The snapshots' per-step views for XDMF readers: /xdmf/sNNNN/<name> is row NNNN of
/// /snapshots/<name> as an HDF5 virtual dataset (no data copied). ParaView's Xdmf3 readers do
/// not read XDMF hyperslabs of the snapshot arrays (0 points, "unrecognized array type"), but
/// read these plain datasets; the XDMF 2 reader reads both.
std::string snapshot_view(std::size_t s, std::size_t n_snapshots, const std::string& name) {
    const std::size_t width = std::max<std::size_t>(4, std::to_string(n_snapshots).size());
    std::string k = std::to_string(s);
    return "/xdmf/s" + std::string(width - std::min(width, k.size()), '0') + k + "/" + name;
}

void write_snapshot_views(H5File& f) {
    if (!f.exists("/snapshots/time_s")) return;
    const std::size_t S = f.dims("/snapshots/time_s")[0];
    for (const char* name : {"position_m", "velocity_m_s", "orientation_wxyz"}) {
        const std::string src = std::string("/snapshots/") + name;
        if (!f.exists(src)) continue;
        for (std::size_t s = 0; s < S; ++s) f.write_row_view(snapshot_view(s, S, name), src, s);
    }
}

} // namespace

std::string utc_now() {
    std::time_t t = std::time(nullptr);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
    return buf;
}

Provenance current_provenance(const std::string& command_line, std::uint64_t seed) {
    Provenance p;
    p.version = pilelab::version();
    p.git_revision = pilelab::git_revision();
    p.command_line = command_line;
    char host[256] = {0};
    ::gethostname(host, sizeof host - 1);
    p.host = host;
    p.started_utc = utc_now();
    p.seed = seed;
    p.threads = omp_get_max_threads();
    return p;
}

std::string xdmf_path(const std::string& out) {
    fs::path p(out);
    return (p.parent_path() / (p.stem().string() + ".xdmf")).string();
}

void write_text_atomic(const std::string& path, const std::string& content) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
        if (!o) throw H5Error("cannot write " + tmp);
        o << content;
        if (!o) throw H5Error("cannot write " + tmp);
    }
    atomic_rename(tmp, path);
}

RunFileWriter::RunFileWriter(std::string path) : path_(std::move(path)) {}

RunFileWriter::RunFileWriter(std::string path, const RunHeader& header, const sim::World& w0)
    : path_(std::move(path)) {
    std::error_code ec;
    fs::remove(checkpoint_path(), ec);
    part_.emplace(part_path(), H5File::Mode::create);
    write_header(*part_, header, w0);
    n_grains_ = w0.particles().n_mobile;
    create_snapshot_sets(*part_, n_grains_);
    describe_datasets(*part_, run_file_docs());
    part_->flush();
}

RunFileWriter::RunFileWriter(RunFileWriter&& o) noexcept
    : path_(std::move(o.path_)), part_(std::move(o.part_)), n_grains_(o.n_grains_) {
    o.part_.reset();
}

RunFileWriter::~RunFileWriter() {
    try {
        if (part_) part_->flush();
    } catch (...) {
    }
}

RunFileWriter RunFileWriter::resume(std::string path, sim::RunState& state, std::string* warning) {
    const std::string ck = path + ".ckpt";
    if (!fs::exists(ck)) {
        if (fs::exists(path)) throw H5Error(path + " has finished; there is nothing to resume");
        throw H5Error(ck + " does not exist: the run was stopped before its first checkpoint "
                           "(start it again)");
    }
    H5File ckf(ck, H5File::Mode::read);
    state = read_state(ckf);
    RunFileWriter w(path);
    const std::string part = path + ".part";
    bool ok = false;
    try {
        if (fs::exists(part)) {
            w.part_.emplace(part, H5File::Mode::read_write);
            const auto rows = w.part_->dims("/snapshots/time_s")[0];
            for (const char* s : snapshot_sets) w.part_->truncate(s, state.snapshots);
            // the checkpoint's state and series, rewritten now as the next checkpoint would: a
            // kill while they were written can leave objects HDF5 opens but cannot delete, and
            // the run would fail at its first checkpoint instead of recreating the file here
            write_state(*w.part_, state);
            w.part_->flush();
            if (rows < state.snapshots && warning)
                *warning = part + " held fewer snapshots than the checkpoint; " +
                           std::to_string(state.snapshots - rows) + " are missing";
            ok = true;
        }
    } catch (const H5Error&) {
        ok = false;
    }
    if (!ok) {
        w.part_.reset();
        w.part_.emplace(part, H5File::Mode::create);
        copy_header(ckf, *w.part_);
        std::size_t n = w.part_->dims("/static/grains/id")[0];
        create_snapshot_sets(*w.part_, n);
        describe_datasets(*w.part_, run_file_docs());
        if (warning)
            *warning = part + " was missing or damaged and was recreated from " + ck +
                       "; snapshots before the checkpoint are lost (results are complete)";
    }
    w.n_grains_ = w.part_->dims("/static/grains/id")[0];
    w.part_->attr("/", "status", std::string("running"));
    const auto resumes = w.part_->attr_int("/provenance", "resumes");
    w.part_->attr("/provenance", "resumes", resumes + 1);
    w.part_->attr("/provenance", "resumed_utc", utc_now());
    w.part_->flush();
    return w;
}

void RunFileWriter::snapshot(const sim::Snapshot& s) {
    H5File& f = *part_;
    f.append("/snapshots/time_s", std::vector<double>{s.t}, 1);
    f.append("/snapshots/position_m", flat(*s.x), 1);
    f.append("/snapshots/orientation_wxyz", flat(*s.q), 1);
    f.append("/snapshots/velocity_m_s", flat(*s.v), 1);
    f.append("/snapshots/angular_velocity_rad_s", flat(*s.w), 1);
    f.flush();
}

void RunFileWriter::checkpoint(const sim::RunState& st) {
    write_state(*part_, st);
    part_->flush();
    const std::string tmp = checkpoint_path() + ".tmp";
    {
        H5File c(tmp, H5File::Mode::create);
        copy_header(*part_, c);
        c.attr("/", "status", std::string("checkpoint"));
        write_state(c, st);
    }
    atomic_rename(tmp, checkpoint_path());
}

void RunFileWriter::finish(const sim::RunResult& r) {
    H5File& f = *part_;
    write_results(f, "/results", r);
    const double fill_wall = f.has_attr("/scenario", "fill_wall_s")
                                 ? f.attr_double("/scenario", "fill_wall_s")
                                 : std::numeric_limits<double>::quiet_NaN(); // older files
    f.attr("/results", "fill_wall_s", fill_wall);
    f.attr("/results", "total_wall_s", fill_wall + r.wall_s);
    std::string units;
    for (const Doc& d : result_docs())
        units += std::string(d.name) + " [" + d.unit + "]: " + d.description + "\n";
    f.attr("/results", "units", units);
    write_snapshot_views(f);
    describe_datasets(f, run_file_docs());
    f.attr("/provenance", "finished_utc", utc_now());
    f.attr("/", "status", std::string("complete"));
    f.close();
    part_.reset();
    atomic_rename(part_path(), path_);
    std::error_code ec;
    fs::remove(checkpoint_path(), ec);
    write_xdmf(path_, xdmf_path(path_));
}

void RunFileWriter::fail(const sim::RunFailure& fl) {
    if (!part_) return;
    H5File& f = *part_;
    f.attr("/", "status", std::string("failed"));
    f.attr("/", "failure", fl.what);
    f.attr("/", "failure_step", static_cast<std::int64_t>(fl.step));
    f.attr("/", "failure_t_s", fl.t);
    f.attr("/", "failure_grain_id", static_cast<std::int64_t>(fl.grain));
    f.attr("/provenance", "failed_utc", utc_now());
    f.close();
    part_.reset();
}

void write_fill_checkpoint(const std::string& path, const std::string& config_toml,
                           const std::vector<std::string>& species_names,
                           const sim::WorldState& world, const sim::FillState& fill) {
    const std::string tmp = path + ".tmp";
    {
        H5File f(tmp, H5File::Mode::create);
        f.attr("/", "format", std::string("pilelab-fill"));
        f.attr("/", "format_version", std::int64_t{1});
        f.attr("/", "status", std::string("filling"));
        f.write_string("/input/config_toml", config_toml);
        // the header read_state checks the checkpoint against: grain ids and species
        std::vector<std::uint32_t> gid, fid;
        for (std::uint32_t id = 0; id < world.mobile.size(); ++id)
            (world.mobile[id] ? gid : fid).push_back(id);
        f.write("/static/grains/id", gid);
        f.write("/static/fixed/id", fid);
        f.write_strings("/static/species/names", species_names);
        const std::string F = "/fill";
        f.attr(F, "stage", static_cast<std::int64_t>(fill.stage));
        f.attr(F, "stage_t0_s", fill.stage_t0);
        f.attr(F, "stage_steps", static_cast<std::int64_t>(fill.stage_steps));
        f.attr(F, "t_fall_s", fill.t_fall);
        f.attr(F, "inserted", static_cast<std::int64_t>(fill.report.inserted));
        f.attr(F, "sim_time_s", fill.report.sim_time);
        f.attr(F, "steps", static_cast<std::int64_t>(fill.report.steps));
        sim::RunState st;
        st.world = world;
        write_state(f, st);
    }
    atomic_rename(tmp, path);
}

FillCheckpoint read_fill_checkpoint(const std::string& path) {
    H5File f(path, H5File::Mode::read);
    if (!f.has_attr("/", "format") || f.attr_string("/", "format") != "pilelab-fill")
        throw H5Error(path + ": not a pilelab fill checkpoint (no format = \"pilelab-fill\")");
    FillCheckpoint c;
    c.config_toml = f.read_string("/input/config_toml");
    const std::string F = "/fill";
    c.fill.stage = static_cast<int>(f.attr_int(F, "stage"));
    c.fill.stage_t0 = f.attr_double(F, "stage_t0_s");
    c.fill.stage_steps = static_cast<std::uint64_t>(f.attr_int(F, "stage_steps"));
    c.fill.t_fall = f.attr_double(F, "t_fall_s");
    c.fill.report.inserted = static_cast<std::size_t>(f.attr_int(F, "inserted"));
    c.fill.report.sim_time = f.attr_double(F, "sim_time_s");
    c.fill.report.steps = static_cast<std::uint64_t>(f.attr_int(F, "steps"));
    if (c.fill.stage < 0 || c.fill.stage > 2 || !std::isfinite(c.fill.stage_t0) ||
        !std::isfinite(c.fill.t_fall))
        throw H5Error(path + ":/fill: stage, stage_t0_s or t_fall_s out of range");
    c.world = read_state(f).world;
    return c;
}

// ---------------------------------------------------------------- reader

RunFileReader::RunFileReader(const std::string& path) : f_(path, H5File::Mode::read) {
    if (!f_.has_attr("/", "format") || f_.attr_string("/", "format") != "pilelab-run")
        throw H5Error(path + ": not a pilelab run file (no format = \"pilelab-run\" attribute)");
}

void RunFileReader::validate() const {
    if (f_.exists("/static/species/names")) species_names();
    const std::size_t n = grain_radii().size();
    grain_species();
    // the engine's shape table (reads and checks it); render's fixtures write only the faces
    if (f_.exists("/static/grains/shape") && f_.exists("/static/shapes/face_normal"))
        grain_shapes();
    if (f_.exists("/static/fixed/id") || f_.exists("/static/fixed/radius_m")) {
        fixed_radii();
        fixed_positions();
    }
    const std::size_t S = snapshot_count();
    if (S == 0) return;
    const auto t = snapshot_times();
    require_finite(f_, "/snapshots/time_s", t);
    for (std::size_t k = 1; k < S; ++k)
        if (t[k] < t[k - 1])
            throw H5Error(f_.path() + ":/snapshots/time_s: snapshot " + std::to_string(k) +
                          " is earlier than the one before (a damaged file)");
    const std::pair<const char*, std::size_t> sets[] = {{"/snapshots/position_m", 3},
                                                        {"/snapshots/orientation_wxyz", 4},
                                                        {"/snapshots/velocity_m_s", 3},
                                                        {"/snapshots/angular_velocity_rad_s", 3}};
    for (const auto& [dset, cols] : sets) {
        if (!f_.exists(dset)) {
            if (std::string(dset) == "/snapshots/position_m")
                throw H5Error(f_.path() + ":" + dset + ": missing");
            continue;
        }
        const auto d = f_.dims(dset);
        // a run in progress may have written a snapshot's time before its rows
        const bool rows_ok = d.size() == 3 && (d[0] == S || (d[0] < S && status() != "complete"));
        if (!rows_ok || d[1] != n || d[2] != cols)
            throw H5Error(f_.path() + ":" + dset + ": shape does not match " + std::to_string(S) +
                          " snapshots x " + std::to_string(n) + " grains x " +
                          std::to_string(cols) + " (a damaged file)");
    }
}

std::string RunFileReader::status() const {
    return f_.attr_string("/", "status");
}

std::string RunFileReader::config_toml() const {
    return f_.read_string("/input/config_toml");
}

std::map<std::string, double> RunFileReader::results() const {
    if (!f_.exists("/results"))
        throw H5Error(f_.path() + ": has no results (status " + status() + ")");
    std::map<std::string, double> m;
    for (const auto& n : f_.attr_names("/results")) {
        if (n == "radii_8" || n == "contact_fraction" || n == "units") continue; // not numbers
        H5Id o(H5Oopen(f_.id(), "/results", H5P_DEFAULT));
        H5Id a(H5Aopen(o.get(), n.c_str(), H5P_DEFAULT));
        H5Id t(H5Aget_type(a.get()));
        m[n] = H5Tget_class(t.get()) == H5T_INTEGER
                   ? static_cast<double>(f_.attr_int("/results", n))
                   : f_.attr_double("/results", n);
    }
    for (const std::string& k : result_keys()) {
        if (!m.count(k))
            throw H5Error(f_.path() + ":/results: attribute " + k + " missing (a damaged file)");
        // only the halt times are NaN by definition (a run that never halted)
        if (!std::isfinite(m[k]) && k != "t_f" && k != "t_f_front" && k != "T_f")
            throw H5Error(f_.path() + ":/results@" + k + ": not a finite number (a damaged file)");
    }
    if (!m.count("halted"))
        throw H5Error(f_.path() + ":/results: attribute halted missing (a damaged file)");
    return m;
}

std::vector<double> RunFileReader::radii_8() const {
    auto v = f_.attr_doubles("/results", "radii_8");
    if (v.size() != 8)
        throw H5Error(f_.path() + ":/results: radii_8 has " + std::to_string(v.size()) +
                      " values, expected 8");
    require_finite(f_, "/results@radii_8", v);
    return v;
}

std::map<std::string, std::string> RunFileReader::provenance() const {
    std::map<std::string, std::string> m;
    for (const auto& n : f_.attr_names("/provenance")) {
        H5Id o(H5Oopen(f_.id(), "/provenance", H5P_DEFAULT));
        H5Id a(H5Aopen(o.get(), n.c_str(), H5P_DEFAULT));
        H5Id t(H5Aget_type(a.get()));
        m[n] = H5Tget_class(t.get()) == H5T_STRING ? f_.attr_string("/provenance", n)
                                                   : std::to_string(f_.attr_int("/provenance", n));
    }
    return m;
}

std::map<std::string, double> RunFileReader::scenario_numbers() const {
    std::map<std::string, double> m;
    for (const auto& n : f_.attr_names("/scenario")) {
        H5Id o(H5Oopen(f_.id(), "/scenario", H5P_DEFAULT));
        H5Id a(H5Aopen(o.get(), n.c_str(), H5P_DEFAULT));
        H5Id t(H5Aget_type(a.get()));
        const auto cls = H5Tget_class(t.get());
        if (cls == H5T_FLOAT) m[n] = f_.attr_double("/scenario", n);
        if (cls == H5T_INTEGER) m[n] = static_cast<double>(f_.attr_int("/scenario", n));
    }
    return m;
}

sim::GrainStats RunFileReader::grain_stats() const {
    sim::GrainStats g;
    g.d_mean = f_.attr_double("/scenario", "d_mean_m");
    g.d_min = f_.attr_double("/scenario", "d_min_m");
    g.d_max = f_.attr_double("/scenario", "d_max_m");
    g.height = f_.attr_double("/scenario", "height_m");
    g.z_ref = f_.attr_double("/scenario", "z_ref_m");
    if (f_.has_attr("/scenario", "m_min_kg")) g.m_min = f_.attr_double("/scenario", "m_min_kg");
    for (double v : {g.d_mean, g.d_min, g.d_max, g.height})
        if (!(std::isfinite(v) && v > 0))
            throw H5Error(f_.path() + ":/scenario: grain statistics (d_mean_m, d_min_m, d_max_m, "
                                      "height_m) must be positive numbers (a damaged file)");
    if (!std::isfinite(g.z_ref)) throw H5Error(f_.path() + ":/scenario: z_ref_m is not finite");
    return g;
}

std::size_t RunFileReader::snapshot_count() const {
    return f_.exists("/snapshots/time_s") ? f_.dims("/snapshots/time_s")[0] : 0;
}

std::vector<double> RunFileReader::snapshot_times() const {
    return f_.read<double>("/snapshots/time_s");
}

std::vector<Vec3> RunFileReader::snapshot_positions(std::size_t k) const {
    return vec3s(snapshot_row("/snapshots/position_m", k, 3));
}

std::vector<Quat> RunFileReader::snapshot_orientations(std::size_t k) const {
    return quats(snapshot_row("/snapshots/orientation_wxyz", k, 4));
}

std::vector<double> RunFileReader::snapshot_row(const std::string& dset, std::size_t k,
                                                std::size_t cols) const {
    if (k >= snapshot_count())
        throw H5Error(f_.path() + ": snapshot " + std::to_string(k) + " out of range (file has " +
                      std::to_string(snapshot_count()) + ")");
    const std::size_t n = header_grains(f_, "/static/grains");
    if (!f_.exists(dset)) throw H5Error(f_.path() + ":" + dset + ": missing");
    const auto d = f_.dims(dset);
    if (d.size() != 3 || d[0] <= k || d[1] != n || d[2] != cols)
        throw H5Error(f_.path() + ":" + dset + ": shape does not match " + std::to_string(n) +
                      " grains x " + std::to_string(cols) + " for snapshot " + std::to_string(k));
    auto v = f_.read_rows<double>(dset, k, 1);
    require_finite(f_, dset, v);
    return v;
}

std::shared_ptr<const sim::poly::ShapeTable> RunFileReader::shapes() const {
    return read_shapes(f_);
}
std::vector<std::int32_t> RunFileReader::grain_shapes() const {
    const std::size_t n = header_grains(f_, "/static/grains");
    auto v = read_exact<std::int32_t>(f_, "/static/grains/shape", n, 1, "grains");
    const auto sh = read_shapes(f_);
    const auto ns = static_cast<std::int32_t>(sh ? sh->size() : 0);
    for (std::size_t k = 0; k < n; ++k)
        if (v[k] < -1 || v[k] >= ns)
            throw H5Error(f_.path() + ":/static/grains/shape: grain " + std::to_string(k) +
                          " has shape " + std::to_string(v[k]) + ", the file has " +
                          std::to_string(ns));
    return v;
}

std::vector<double> RunFileReader::grain_radii() const {
    const std::size_t n = header_grains(f_, "/static/grains");
    auto v = read_exact<double>(f_, "/static/grains/radius_m", n, 1, "grains");
    require_positive(f_, "/static/grains/radius_m", v);
    return v;
}
std::vector<std::uint8_t> RunFileReader::grain_species() const {
    const std::size_t n = header_grains(f_, "/static/grains");
    auto v = read_exact<std::uint8_t>(f_, "/static/grains/species", n, 1, "grains");
    require_species(f_, "/static/grains/species", v);
    return v;
}
std::vector<Vec3> RunFileReader::fixed_positions() const {
    const std::size_t n = header_grains(f_, "/static/fixed");
    auto v = read_exact<double>(f_, "/static/fixed/position_m", n, 3, "fixed grains");
    require_finite(f_, "/static/fixed/position_m", v);
    return vec3s(v);
}
std::vector<double> RunFileReader::fixed_radii() const {
    const std::size_t n = header_grains(f_, "/static/fixed");
    auto v = read_exact<double>(f_, "/static/fixed/radius_m", n, 1, "fixed grains");
    require_positive(f_, "/static/fixed/radius_m", v);
    return v;
}
std::vector<std::string> RunFileReader::species_names() const {
    auto v = f_.read_strings("/static/species/names");
    if (v.empty() || v.size() > sim::max_species)
        throw H5Error(f_.path() + ":/static/species/names: " + std::to_string(v.size()) +
                      " species (1 to " + std::to_string(sim::max_species) + " expected)");
    return v;
}
std::vector<double> RunFileReader::series(const std::string& name) const {
    // every column has the rows of time_s (contact_fraction: times its pair kinds)
    const std::string T = "/timeseries/";
    if (!f_.exists(T + "time_s")) throw H5Error(f_.path() + ":" + T + "time_s: missing");
    const std::size_t rows = f_.dims(T + "time_s")[0];
    const auto d = f_.exists(T + name) ? f_.dims(T + name) : std::vector<hsize_t>{};
    const std::size_t cols = d.size() > 1 ? static_cast<std::size_t>(d[1]) : 1;
    return read_exact<double>(f_, T + name, rows, cols, "time-series rows");
}
sim::RunState RunFileReader::checkpoint() const {
    return read_state(f_);
}

void write_xdmf(const std::string& h5_path, const std::string& xdmf_out) {
    RunFileReader r(h5_path);
    const auto times = r.snapshot_times();
    const std::size_t n = r.grain_radii().size();
    const std::size_t nf = r.fixed_radii().size();
    const std::size_t S = times.size();
    const std::string h5 = fs::path(h5_path).filename().string();
    // the species attribute says which number is which species (ParaView shows the name)
    std::string species = "species";
    {
        H5File f(h5_path, H5File::Mode::read);
        if (f.exists("/static/species/names")) {
            const auto names = f.read_strings("/static/species/names");
            species += " (";
            for (std::size_t k = 0; k < names.size(); ++k)
                species += (k ? ", " : "") + std::to_string(k) + " = " + names[k];
            species += ")";
        }
        for (std::size_t s = 0; s < S; ++s)
            if (!f.exists(snapshot_view(s, S, "position_m")))
                throw H5Error(h5_path + ": no /xdmf snapshot views (a file of an older pilelab)");
    }
    auto item = [&](std::size_t rows, int cols, const char* type, int precision,
                    const std::string& set) {
        std::ostringstream o;
        o << "      <DataItem Dimensions=\"" << rows;
        if (cols > 1) o << " " << cols;
        o << "\" NumberType=\"" << type << "\" Precision=\"" << precision << "\" Format=\"HDF\">"
          << h5 << ":" << set << "</DataItem>\n";
        return o.str();
    };
    std::ostringstream x;
    x << "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      << "<Xdmf Version=\"2.0\">\n <Domain>\n"
      << "  <Grid Name=\"grains\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
    for (std::size_t s = 0; s < S; ++s) {
        const std::string view = snapshot_view(s, S, "");
        x << "   <Grid Name=\"" << view.substr(6, view.size() - 7) << "\" GridType=\"Uniform\">\n"
          << "    <Time Value=\"" << times[s] << "\" />\n"
          << "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n << "\" />\n"
          << "    <Geometry GeometryType=\"XYZ\">\n"
          << item(n, 3, "Float", 8, snapshot_view(s, S, "position_m")) << "    </Geometry>\n"
          << "    <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n"
          << item(n, 1, "Float", 8, "/static/grains/radius_m") << "    </Attribute>\n"
          << "    <Attribute Name=\"" << species << "\" AttributeType=\"Scalar\" Center=\"Node\">\n"
          << item(n, 1, "UChar", 1, "/static/grains/species") << "    </Attribute>\n"
          << "    <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n"
          << item(n, 3, "Float", 8, snapshot_view(s, S, "velocity_m_s"))
          << "    </Attribute>\n   </Grid>\n";
    }
    x << "  </Grid>\n";
    if (nf > 0)
        x << "  <Grid Name=\"base\" GridType=\"Uniform\">\n"
          << "   <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << nf << "\" />\n"
          << "   <Geometry GeometryType=\"XYZ\">\n"
          << item(nf, 3, "Float", 8, "/static/fixed/position_m") << "   </Geometry>\n"
          << "   <Attribute Name=\"radius\" AttributeType=\"Scalar\" Center=\"Node\">\n"
          << item(nf, 1, "Float", 8, "/static/fixed/radius_m") << "   </Attribute>\n  </Grid>\n";
    x << " </Domain>\n</Xdmf>\n";
    write_text_atomic(xdmf_out, x.str());
}

} // namespace pilelab::data

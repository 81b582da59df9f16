// SPDX-License-Identifier: MIT
// Voronoi column builder (see voronoi_column.h). All geometry is done in lattice units (cell
// size 1, as MechSys does), because voro++'s tolerances are absolute; results are scaled to SI
// at the end.
#include "sim/poly/voronoi_column.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <voro++/voro++.hh>

#include "sim/random.h"

namespace pilelab::sim::poly {
namespace {

constexpr std::uint64_t tag_seeds = 0x90e05eedULL;
constexpr std::uint64_t tag_removal = 0x90e0de1eULL;
constexpr std::uint64_t tag_species = 0x90e05becULL;

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string num(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

void require(bool ok, const std::string& key, const std::string& what) {
    if (!ok) throw SettingsError(key, what);
}

/// One computed Voronoi cell in absolute lattice coordinates.
struct Cell {
    bool computed = false; ///< voro++ returned a cell
    bool ok = false;       ///< a valid closed polyhedron
    bool wall = false;     ///< has a face on the container wall (not a full cell)
    ConvexPolyhedron poly;
    Vec3 centroid = Vec3::Zero();
    double volume = 0;
};

/// Erosion and mass properties of one carved cell (lattice units, per unit density).
struct Grain {
    ErosionResult erosion;
    ConvexPolyhedron body; ///< core in the body frame
    Vec3 com = Vec3::Zero();
    Quat q = Quat::Identity();
    double volume = 0;
    Vec3 moments = Vec3::Zero();
    double cell_volume = 0;
    double steiner = 0;    ///< sphero-polyhedron volume
    double max_radial = 0; ///< max vertex distance from the axis + R_s
    double min_z = 0;      ///< lowest point of the dilated grain
};

/// Cell k of the container as a polyhedron with exact bisector planes.
Cell extract_cell(voro::voronoicell_neighbor& c, int id, const std::vector<Vec3>& seed) {
    Cell out;
    std::vector<int> nb, fv;
    std::vector<double> vv;
    c.neighbors(nb);
    c.face_vertices(fv);
    c.vertices(vv);
    const Vec3& s = seed[static_cast<std::size_t>(id)];
    double cx, cy, cz;
    c.centroid(cx, cy, cz);
    out.computed = true;
    out.centroid = s + Vec3(cx, cy, cz);
    std::vector<Vec3> verts(vv.size() / 3);
    for (std::size_t i = 0; i < verts.size(); ++i)
        verts[i] = s + Vec3(vv[3 * i], vv[3 * i + 1], vv[3 * i + 2]);
    std::vector<std::vector<std::uint32_t>> loops(nb.size());
    std::vector<Vec3> normals(nb.size());
    std::vector<double> offsets(nb.size());
    std::size_t pos = 0;
    for (std::size_t f = 0; f < nb.size(); ++f) {
        const int m = fv[pos];
        for (int k = 0; k < m; ++k)
            loops[f].push_back(
                static_cast<std::uint32_t>(fv[pos + 1 + static_cast<std::size_t>(k)]));
        pos += static_cast<std::size_t>(m) + 1;
        if (nb[f] < 0) {
            out.wall = true;
            return out;
        }
        // the bisector plane of seeds s and t: n = (t - s)/|t - s|, n . x = n . (s + t)/2
        const Vec3& t = seed[static_cast<std::size_t>(nb[f])];
        normals[f] = (t - s).normalized();
        offsets[f] = normals[f].dot(0.5 * (s + t));
    }
    try {
        out.poly = make_polyhedron(std::move(verts), loops, &normals);
    } catch (const std::invalid_argument&) {
        return out;
    }
    out.poly.offset = offsets;
    const MassProperties mp = polyhedron_mass(out.poly);
    out.centroid = mp.centroid;
    out.volume = mp.volume;
    out.ok = mp.volume > 0;
    return out;
}

Grain erode_cell(const Cell& cell, double Rs, const VoronoiColumnSettings& s) {
    Grain g;
    g.erosion = erode(cell.poly, Rs, s.erosion);
    if (g.erosion.status != ErosionStatus::ok) return g;
    const ConvexPolyhedron& core = g.erosion.core;
    const MassProperties mp =
        s.mass == MassModel::exact ? sphero_mass(core, Rs) : polyhedron_mass(cell.poly);
    const PrincipalFrame fr = principal_frame(mp.inertia);
    const Mat3 Rt = fr.axes.transpose();
    g.body = transformed(core, Rt, -(Rt * mp.centroid));
    g.com = mp.centroid;
    g.q = fr.q;
    g.volume = mp.volume;
    g.moments = fr.moments;
    g.cell_volume = cell.volume;
    g.steiner = steiner_volume(core, Rs);
    g.min_z = std::numeric_limits<double>::infinity();
    for (const Vec3& v : core.vertices) {
        g.max_radial = std::max(g.max_radial, std::hypot(v.x(), v.y()) + Rs);
        g.min_z = std::min(g.min_z, v.z() - Rs);
    }
    return g;
}

/// Exact counts per species by largest remainder (ties to the lower index).
std::vector<std::size_t> species_counts(std::size_t n, const std::vector<double>& w) {
    double total = 0;
    for (double x : w) total += x;
    std::vector<std::size_t> c(w.size());
    std::vector<std::pair<double, std::size_t>> rem;
    std::size_t used = 0;
    for (std::size_t k = 0; k < w.size(); ++k) {
        const double exact = static_cast<double>(n) * w[k] / total;
        c[k] = static_cast<std::size_t>(std::floor(exact));
        used += c[k];
        rem.emplace_back(-(exact - static_cast<double>(c[k])), k);
    }
    std::sort(rem.begin(), rem.end());
    for (std::size_t i = 0; used < n; ++i, ++used) ++c[rem[i % rem.size()].second];
    return c;
}

} // namespace

const char* to_string(RemovalRule r) {
    return r == RemovalRule::target_volume ? "target_volume" : "bernoulli";
}
const char* to_string(CarveRule c) {
    return c == CarveRule::centroid ? "centroid" : "inside";
}

void VoronoiColumnSettings::validate() const {
    require(std::isfinite(cell_size_m) && cell_size_m > 0, "grains.diameter_m",
            "Voronoi cell size must be positive (m), got " + num(cell_size_m));
    require(sphero_radius_over_d > 0 && sphero_radius_over_d <= 0.12, "grains.sphero_radius_over_d",
            "must be in (0, 0.12], got " + num(sphero_radius_over_d));
    require(std::isfinite(radius_m) && radius_m >= cell_size_m, "column.radius_m",
            "must be at least one cell size (m), got " + num(radius_m));
    require(std::isfinite(height_m) && height_m >= cell_size_m, "column.height_m",
            "must be at least one cell size (m), got " + num(height_m));
    require(radius_m / cell_size_m <= 2000 && height_m / cell_size_m <= 20000, "grains.diameter_m",
            "too many cells for the column (R_i/d <= 2000, H_i/d <= 20000)");
    require(std::isfinite(base_z_m), "voronoi.base_z_m", "must be finite (m)");
    require(jitter_q >= 0 && jitter_q <= 1, "voronoi.jitter_q",
            "must be in [0, 1], got " + num(jitter_q));
    require(solid_fraction > 0 && solid_fraction <= 1, "column.solid_fraction",
            "must be in (0, 1], got " + num(solid_fraction));
    require(!species_fraction.empty() && species_fraction.size() <= 255, "species",
            "between 1 and 255 species are required");
    require(species_density.size() == species_fraction.size(), "species",
            "one density per species is required");
    double total = 0;
    for (std::size_t k = 0; k < species_fraction.size(); ++k) {
        const std::string key = "species[" + std::to_string(k + 1) + "].";
        require(std::isfinite(species_fraction[k]) && species_fraction[k] >= 0,
                key + "number_fraction", "must be >= 0, got " + num(species_fraction[k]));
        require(std::isfinite(species_density[k]) && species_density[k] > 0, key + "density_kg_m3",
                "must be positive (kg/m^3), got " + num(species_density[k]));
        total += species_fraction[k];
    }
    require(total > 0, "species.number_fraction", "the number fractions must not all be zero");
    require(margin_cells >= 2 && margin_cells <= 10, "voronoi.margin_cells",
            "must be in [2, 10] (cells), got " + std::to_string(margin_cells));
    erosion.validate();
}

VoronoiColumnSettings voronoi_column_settings(const Settings& s, double base_z_m) {
    VoronoiColumnSettings v;
    v.cell_size_m = s.grains.diameter_m;
    v.sphero_radius_over_d = s.grains.sphero_radius_over_d;
    v.radius_m = s.column.radius_m;
    v.height_m = s.column.height_m;
    v.solid_fraction = s.column.solid_fraction;
    v.base_z_m = base_z_m;
    v.species_fraction.clear();
    v.species_density.clear();
    for (const SpeciesSettings& sp : s.grains.species) {
        v.species_fraction.push_back(sp.number_fraction);
        v.species_density.push_back(sp.density_kg_m3);
    }
    v.seed = s.seed;
    return v;
}

PolyGrains build_voronoi_column(const VoronoiColumnSettings& s, VoronoiColumnReport* report) {
    s.validate();
    const auto t_start = std::chrono::steady_clock::now();
    VoronoiColumnReport rep;
    const double d = s.cell_size_m;
    const double Rs = s.sphero_radius_over_d; // lattice units from here on
    const double Rc = s.radius_m / d, Hc = s.height_m / d;
    const int m = s.margin_cells;
    const int nr = static_cast<int>(std::ceil(Rc));
    const int nx = 2 * (nr + m), nz = static_cast<int>(std::ceil(Hc)) + 2 * m;
    const int x0 = -nr - m, z0 = -m;

    // 1. jittered-grid seeds, one per lattice cell, in lattice order
    std::vector<Vec3> seed;
    seed.reserve(static_cast<std::size_t>(nx) * nx * nz);
    {
        Rng rng(mix_seed(s.seed, tag_seeds));
        const double q = s.jitter_q;
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < nx; ++j)
                for (int i = 0; i < nx; ++i) {
                    const double ux = rng.uniform(), uy = rng.uniform(), uz = rng.uniform();
                    seed.emplace_back(x0 + i + 0.5 * q + (1 - q) * ux,
                                      x0 + j + 0.5 * q + (1 - q) * uy,
                                      z0 + k + 0.5 * q + (1 - q) * uz);
                }
    }
    rep.seeds = seed.size();

    // 2. full Voronoi cells of the seeds near the column (a centroid is within ~1.3 cells of
    //    its seed; the container margin keeps those cells off its walls)
    const auto t_voro = std::chrono::steady_clock::now();
    std::vector<Cell> cells(seed.size());
    {
        const int bx = std::max(1, static_cast<int>(nx / 1.7));
        const int bz = std::max(1, static_cast<int>(nz / 1.7));
        voro::container con(x0, x0 + nx, x0, x0 + nx, z0, z0 + nz, bx, bx, bz, false, false, false,
                            8);
        for (std::size_t k = 0; k < seed.size(); ++k)
            con.put(static_cast<int>(k), seed[k].x(), seed[k].y(), seed[k].z());
        const double reach = 2.5;
        voro::c_loop_all cl(con);
        voro::voronoicell_neighbor c;
        if (cl.start()) do {
                const int id = cl.pid();
                const Vec3& p = seed[static_cast<std::size_t>(id)];
                if (std::hypot(p.x(), p.y()) > Rc + reach || p.z() < -reach || p.z() > Hc + reach)
                    continue;
                ++rep.cells_computed;
                if (con.compute_cell(c, cl))
                    cells[static_cast<std::size_t>(id)] = extract_cell(c, id, seed);
            } while (cl.inc());
    }
    rep.seconds_voronoi = seconds_since(t_voro);

    // 3. carve by centroid
    std::vector<std::uint32_t> carved;
    for (std::size_t k = 0; k < cells.size(); ++k) {
        const Cell& c = cells[k];
        if (!c.computed) continue;
        const Vec3& g = c.centroid;
        if (!(std::hypot(g.x(), g.y()) < Rc && g.z() > 0 && g.z() < Hc)) continue;
        ++rep.carved;
        if (c.wall)
            throw std::logic_error("build_voronoi_column: a carved cell touches the container "
                                   "wall; increase voronoi.margin_cells");
        if (!c.ok) {
            ++rep.dropped_degenerate;
            continue;
        }
        carved.push_back(static_cast<std::uint32_t>(k));
    }

    // 4. erosion and mass properties, per cell (independent of the thread count)
    const auto t_ero = std::chrono::steady_clock::now();
    std::vector<Grain> grains(carved.size());
    const auto nc = static_cast<std::ptrdiff_t>(carved.size());
#pragma omp parallel for schedule(dynamic, 16)
    for (std::ptrdiff_t k = 0; k < nc; ++k)
        grains[static_cast<std::size_t>(k)] =
            erode_cell(cells[carved[static_cast<std::size_t>(k)]], Rs, s);
    rep.seconds_erosion = seconds_since(t_ero);

    std::vector<std::size_t> ok; // indices into carved/grains
    double v_all = 0, ratio = 0;
    for (std::size_t k = 0; k < grains.size(); ++k) {
        const Grain& g = grains[k];
        const ErosionResult& e = g.erosion;
        if (e.status == ErosionStatus::too_thin) {
            ++rep.dropped_thin;
            continue;
        }
        if (e.status != ErosionStatus::ok) {
            ++rep.dropped_degenerate;
            continue;
        }
        ++rep.eroded;
        if (e.used_chebyshev) ++rep.chebyshev;
        if (e.repaired()) ++rep.repaired;
        rep.vertices_merged += static_cast<std::size_t>(e.vertices_merged);
        rep.faces_dropped += static_cast<std::size_t>(e.faces_dropped);
        ratio += g.steiner / g.cell_volume;
        if (s.carve == CarveRule::inside && g.max_radial > Rc) {
            ++rep.carved_out_inside;
            continue;
        }
        v_all += g.volume;
        ok.push_back(k);
    }
    if (rep.eroded > 0) rep.volume_ratio = ratio / static_cast<double>(rep.eroded);
    const double v_col = pi * Rc * Rc * Hc;
    rep.phi_carved = v_all / v_col;

    // 5. random removal to the target solid fraction
    std::vector<std::uint8_t> keep(ok.size(), 1);
    {
        Rng rng(mix_seed(s.seed, tag_removal));
        const double target = s.solid_fraction * v_col;
        if (s.removal == RemovalRule::bernoulli) {
            for (std::size_t i = 0; i < ok.size(); ++i) keep[i] = rng.uniform() < s.solid_fraction;
        } else {
            std::vector<std::size_t> order(ok.size());
            for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
            rng.shuffle(order);
            double v = v_all;
            for (std::size_t i : order) {
                const double vi = grains[ok[i]].volume;
                if (v - vi >= target) {
                    keep[i] = 0;
                    v -= vi;
                } else {
                    if (std::abs(v - vi - target) < std::abs(v - target)) keep[i] = 0;
                    break;
                }
            }
        }
    }
    std::vector<std::size_t> kept;
    for (std::size_t i = 0; i < ok.size(); ++i)
        if (keep[i]) kept.push_back(ok[i]);
    rep.removed = ok.size() - kept.size();

    // 6. species by exact counts, shuffled
    const std::vector<std::size_t> counts = species_counts(kept.size(), s.species_fraction);
    std::vector<std::uint8_t> species;
    for (std::size_t k = 0; k < counts.size(); ++k)
        species.insert(species.end(), counts[k], static_cast<std::uint8_t>(k));
    {
        Rng rng(mix_seed(s.seed, tag_species));
        rng.shuffle(species);
    }
    rep.species_count = counts;

    // 7. rest the lowest grain on the base plane
    double zmin = std::numeric_limits<double>::infinity();
    for (std::size_t k : kept) zmin = std::min(zmin, grains[k].min_z);
    const double shift = kept.empty() ? 0.0 : s.base_z_m / d - zmin;

    // 8. SI output
    PolyGrains out;
    const double d3 = d * d * d, d5 = d3 * d * d;
    double v_kept = 0, sf = 0, sv = 0, se = 0, top = -std::numeric_limits<double>::infinity();
    double min_edge = std::numeric_limits<double>::infinity();
    for (std::size_t n = 0; n < kept.size(); ++n) {
        const Grain& g = grains[kept[n]];
        const std::uint32_t id =
            out.shapes.add_body(scaled(g.body, d), Rs * d, g.volume * d3, g.moments * d5);
        const double rho = s.species_density[species[n]];
        Vec3 x = g.com;
        x.z() += shift;
        out.x.push_back(x * d);
        out.q.push_back(g.q);
        out.shape.push_back(id);
        out.species.push_back(species[n]);
        out.volume.push_back(g.volume * d3);
        out.mass.push_back(rho * g.volume * d3);
        out.inertia.push_back(rho * g.moments * d5);
        out.bound_radius.push_back(out.shapes[id].bound_radius);
        out.cell.push_back(carved[kept[n]]);
        v_kept += g.volume;
        for (const Edge& e : g.body.edges) {
            const double L = (g.body.vertices[e.v[1]] - g.body.vertices[e.v[0]]).norm();
            min_edge = std::min(min_edge, L);
            if (L < 1e-3) ++rep.short_edges;
        }
        sf += static_cast<double>(g.body.num_faces());
        sv += static_cast<double>(g.body.num_vertices());
        se += static_cast<double>(g.body.num_edges());
        rep.max_radial_extent = std::max(rep.max_radial_extent, g.max_radial * d);
        for (const Vec3& v : g.erosion.core.vertices) top = std::max(top, (v.z() + shift + Rs) * d);
    }
    rep.grains = kept.size();
    rep.column_volume = v_col * d3;
    rep.solid_fraction = v_kept / v_col;
    if (!kept.empty()) {
        const double nk = static_cast<double>(kept.size());
        rep.mean_faces = sf / nk;
        rep.mean_vertices = sv / nk;
        rep.mean_edges = se / nk;
        rep.top_z = top;
        rep.min_edge_over_d = min_edge;
    }
    rep.z_shift = shift * d;
    rep.seconds_total = seconds_since(t_start);
    if (report) *report = rep;
    return out;
}

} // namespace pilelab::sim::poly

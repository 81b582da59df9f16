// SPDX-License-Identifier: MIT
#include "data/docs.h"

#include <string>
#include <vector>

#include <hdf5.h>

#include "data/h5.h"
#include "sim/contact_model.h"

namespace pilelab::data {
namespace {

// Species are numbered 0, 1, ... in files (index into /static/species/names; species 0 is the
// configuration's first [[species]], the paper's Grain#1), as in `--set species[0].mu`.
const Doc run_docs[] = {
    {"/input/config_toml", "-", "the effective configuration (the file and every --set), TOML"},
    {"/input/config_as_written", "-", "the configuration file's text as the user wrote it"},
    {"/input/overrides", "-", "the --set assignments applied to it, in order"},
    {"/static/grains/id", "1", "stable id of each mobile grain (0-based)"},
    {"/static/grains/radius_m", "m", "sphere radius; polyhedra: bounding radius incl. R_s"},
    {"/static/grains/mass_kg", "kg", "grain mass"},
    {"/static/grains/species", "1",
     "species index, 0-based into /static/species/names (0 = Grain#1)"},
    {"/static/grains/shape", "1", "row of /static/shapes (-1 = sphere)"},
    {"/static/fixed/id", "1", "stable id of each fixed base grain"},
    {"/static/fixed/position_m", "m", "centre of each fixed base grain [F,3]"},
    {"/static/fixed/radius_m", "m", "radius of each fixed base grain"},
    {"/static/species/names", "-", "species names, index = species number (0 = Grain#1)"},
    {"/static/species/density_kg_m3", "kg/m^3", "solid density per species"},
    {"/static/species/mu", "-", "grain-grain friction mu_ij between species [S,S]"},
    {"/static/species/mu_base", "-", "grain-base friction mu_w per species"},
    {"/static/shapes/vertex_offset", "1", "first row of each shape in vertices_m [shapes+1]"},
    {"/static/shapes/vertices_m", "m", "core vertices of all shapes, body frame [V,3]"},
    {"/static/shapes/face_offset", "1", "first face of each shape [shapes+1]"},
    {"/static/shapes/face_vertex_offset", "1", "first entry of each face in face_vertices"},
    {"/static/shapes/face_vertices", "1", "face loops (shape-local vertex ids, CCW outside)"},
    {"/static/shapes/sphero_radius_m", "m", "rounding radius R_s per shape"},
    {"/static/shapes/face_normal", "-", "outward unit face normals, body frame [faces,3]"},
    {"/static/shapes/face_plane_offset_m", "m", "face plane offsets n . x, body frame"},
    {"/static/shapes/volume_m3", "m^3", "volume of the rounded grain per shape"},
    {"/static/shapes/inertia_per_density_m5", "m^5",
     "principal moments of inertia / density per shape [shapes,3]"},
    {"/snapshots/time_s", "s", "time of each snapshot after the release [K]"},
    {"/snapshots/position_m", "m", "centre of mass of each mobile grain, id order [K,N,3]"},
    {"/snapshots/orientation_wxyz", "-", "unit quaternion body -> world (w,x,y,z) [K,N,4]"},
    {"/snapshots/velocity_m_s", "m/s", "velocity of each mobile grain [K,N,3]"},
    {"/snapshots/angular_velocity_rad_s", "rad/s", "angular velocity, world frame [K,N,3]"},
    {"/timeseries/time_s", "s", "time of each sample after the release [T]"},
    {"/timeseries/ke_mean_J", "J", "translational kinetic energy per mobile grain (mean)"},
    {"/timeseries/ke_rot_mean_J", "J", "rotational kinetic energy per mobile grain (mean)"},
    {"/timeseries/r_front_m", "m", "front radius: mean of the 8 directions"},
    {"/timeseries/radii_8_m", "m", "front radius in the 8 directions k 45 deg [T,8]"},
    {"/timeseries/r99_m", "m", "radius holding 99 % of the mobile grains"},
    {"/timeseries/r_cluster_m", "m", "radius of the main connected mass"},
    {"/timeseries/h_axis_m", "m", "deposit height at the axis above the base level"},
    {"/timeseries/n_cluster", "1", "grains in the main connected mass"},
    {"/timeseries/contacts", "1", "touching grain pairs"},
    {"/timeseries/contact_fraction", "-",
     "P_ij: share of touching pairs by species pair, (0,0), (0,1), ... (1,1) ... [T,S(S+1)/2]"},
    {"/timeseries/max_overlap_m", "m", "largest grain-grain overlap since the previous sample"},
    {"/timeseries/max_wall_overlap_m", "m", "largest grain-wall overlap since the previous sample"},
    {"/timeseries/springs", "1", "touching feature springs (polyhedra; 0 for spheres)"},
    {"/timeseries/max_springs", "1",
     "most feature springs of one grain pair since the last sample"},
    {"/timeseries/max_wall_springs", "1", "most vertex springs of one grain on a wall since then"},
    {"/timeseries/dt_s", "s", "time step at the sample (adaptive: the current rung)"},
    {"/timeseries/dt_over_limit", "-",
     "polyhedra: dt / (2/omega), omega the contacts' frequency bound (stable below 1)"},
    {"/checkpoint/mobile", "1", "1 = mobile, 0 = fixed base grain, per stable id"},
    {"/checkpoint/x_m", "m", "position per stable id [N,3]"},
    {"/checkpoint/v_m_s", "m/s", "velocity [N,3]"},
    {"/checkpoint/w_rad_s", "rad/s", "angular velocity, world frame [N,3]"},
    {"/checkpoint/f_N", "N", "force of the last step [N,3]"},
    {"/checkpoint/tq_Nm", "N m", "torque of the last step [N,3]"},
    {"/checkpoint/q_wxyz", "-", "orientation quaternion (w,x,y,z) [N,4]"},
    {"/checkpoint/r_m", "m", "radius (polyhedra: bounding radius)"},
    {"/checkpoint/m_kg", "kg", "mass"},
    {"/checkpoint/inertia_kg_m2", "kg m^2", "principal moments of inertia [N,3]"},
    {"/checkpoint/species", "1", "species index (0-based)"},
    {"/checkpoint/shape", "1", "shape row (-1 = sphere)"},
    {"/xdmf/*/position_m", "m",
     "snapshot k's positions: a virtual view of row k of /snapshots/position_m (for XDMF readers)"},
    {"/xdmf/*/velocity_m_s", "m/s",
     "snapshot k's velocities: a virtual view of row k of /snapshots/velocity_m_s"},
    {"/xdmf/*/orientation_wxyz", "-",
     "snapshot k's orientations: a virtual view of row k of /snapshots/orientation_wxyz"},
};

const Doc res_docs[] = {
    {"n_grains", "1", "mobile grains"},
    {"n_fixed", "1", "fixed base grains"},
    {"R_i", "m", "tube radius R_i"},
    {"H_i", "m", "initial column height H_i (Voronoi: carving height)"},
    {"alpha", "-", "aspect ratio H_i / R_i"},
    {"phi_i", "-", "initial solid fraction"},
    {"d_mean", "m", "mean grain diameter (Voronoi: cell size)"},
    {"R_inf", "m", "final run-out: mean front radius of the 8 directions"},
    {"R99", "m", "final radius holding 99 % of the grains"},
    {"R_cluster", "m", "final radius of the main connected mass"},
    {"H_inf", "m", "final deposit height at the axis"},
    {"Rr", "-", "relative run-out (R_inf - R_i) / R_i"},
    {"E_max", "J", "peak of the mean translational kinetic energy per grain"},
    {"t_max", "s", "time of E_max after the release"},
    {"t_f", "s", "halt time: E below time.halt_ke_fraction of E_max after t_max (NaN: never)"},
    {"t_f_front", "s", "time after which the front stays within d/2 of R_inf"},
    {"T_max", "-", "t_max / sqrt(R_i / g)"},
    {"T_f", "-", "t_f / sqrt(R_i / g)"},
    {"V_cone", "m^3", "deposit cone volume pi R_inf^2 H_inf / 3"},
    {"V_init", "m^3", "initial column volume pi R_i^2 H_i"},
    {"max_overlap_over_d", "-", "largest grain-grain overlap / d_mean over the run"},
    {"max_wall_overlap_over_d", "-", "largest grain-wall overlap / d_mean over the run"},
    {"dt", "s", "time step"},
    {"kn", "N/m", "normal stiffness K_n (polyhedra: per feature spring)"},
    {"steps", "1", "time steps of the collapse"},
    {"t_end", "s", "simulated time reached"},
    {"wall_s", "s", "wall time of the collapse (all sessions)"},
    {"fill_wall_s", "s", "wall time of building the column (pour and settle, or Voronoi build)"},
    {"total_wall_s", "s", "fill_wall_s + wall_s"},
    {"neighbor_builds", "1", "neighbour-list rebuilds since the last start or resume"},
    {"threads", "1", "OpenMP threads of the last session"},
    {"halted", "1", "1 if the flow stopped (t_f found) before t_end"},
    {"max_springs", "1", "polyhedra: most touching feature springs of one grain pair"},
    {"max_wall_springs", "1", "polyhedra: most vertex springs of one grain on a wall"},
    {"springs_per_contact", "-", "polyhedra: final touching springs per touching grain pair"},
    {"t_c", "s", "contact time of one spring for the lightest pair"},
    {"dt_over_tc_worst", "-", "dt / (t_c / sqrt(max_springs)): above 0.2 under-resolved"},
    {"case_id", "-", "sweep case id: its varied keys and a hash of its settings"},
    {"shape", "-", "grain shape: sphere or voronoi"},
    {"seed", "1", "random seed of the case"},
    {"n_species", "1", "number of species"},
    {"mu_11", "-", "friction between grains of species 0 (Grain#1)"},
    {"mu_22", "-", "friction between grains of species 1 (Grain#2)"},
    {"mu_12", "-", "friction between the two species"},
    {"mu_w", "-", "number-weighted grain-base friction"},
    {"x_2", "-", "number fraction of species 1 (Grain#2)"},
    {"phi_target", "-", "Voronoi: column.solid_fraction asked for (NaN for spheres)"},
    {"mu_p", "-", "effective inter-particle friction of the mixture (well-mixed theory)"},
    {"kn_setting", "N/m", "contact.kn_N_m as given (NaN = automatic)"},
    {"restitution", "-", "normal coefficient of restitution e"},
};

extern "C" herr_t visit_dataset(hid_t, const char* name, const H5O_info_t* info, void* data) {
    if (info->type == H5O_TYPE_DATASET)
        static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
}

} // namespace

std::span<const Doc> run_file_docs() {
    // the checkpoint's contact store: its keys and one dataset per field of the contact
    // model's history schema (sim/contact_model.h), documented from the schema itself
    static const std::vector<std::string> names = [] {
        std::vector<std::string> v;
        for (const sim::HistoryField& h : sim::history_schema)
            v.push_back(std::string("/checkpoint/contacts/") + h.file);
        return v;
    }();
    static const std::vector<Doc> all = [] {
        std::vector<Doc> d(std::begin(run_docs), std::end(run_docs));
        d.push_back({"/checkpoint/contacts/key", "1",
                     "contact key (id_a, id_b, feature) [C,3]: stable grain ids a < b, or b a wall "
                     "(4294967280 = base, 4294967281 = tube); feature: 0 for spheres, the feature "
                     "key (type << 30 | feature of a << 15 | of b) or the vertex of a polyhedron"});
        for (std::size_t k = 0; k < sim::history_schema.size(); ++k)
            d.push_back(
                {names[k].c_str(), sim::history_schema[k].unit, sim::history_schema[k].doc});
        return d;
    }();
    return all;
}
std::span<const Doc> result_docs() {
    return res_docs;
}

namespace {
/// name matches pattern, where a "*" component of the pattern stands for any one component.
bool path_matches(const std::string& pattern, const std::string& name) {
    const std::size_t star = pattern.find("/*/");
    if (star == std::string::npos) return pattern == name;
    if (name.compare(0, star + 1, pattern, 0, star + 1) != 0) return false;
    const std::size_t next = name.find('/', star + 1);
    return next != std::string::npos && next > star + 1 &&
           path_matches(pattern.substr(star + 2), name.substr(next));
}
} // namespace

const Doc* find_doc(std::span<const Doc> docs, const std::string& name) {
    for (const Doc& d : docs)
        if (path_matches(d.name, name)) return &d;
    if (docs.data() == res_docs) {
        static const Doc pij = {"P_ij", "-", "final share of touching pairs between species i, j"};
        static const Doc rk = {"radius_k", "m", "final front radius in direction k 45 deg"};
        if (name.rfind("P_", 0) == 0) return &pij;
        if (name.rfind("radius_", 0) == 0) return &rk;
    }
    return nullptr;
}

std::vector<std::string> describe_datasets(H5File& f, std::span<const Doc> docs,
                                           const std::string& group, bool by_leaf) {
    std::vector<std::string> names;
    if (!f.exists(group)) return {};
    H5Id g(H5Oopen(f.id(), group.c_str(), H5P_DEFAULT));
    H5Ovisit2(g.get(), H5_INDEX_NAME, H5_ITER_NATIVE, visit_dataset, &names, H5O_INFO_BASIC);
    std::vector<std::string> unknown;
    const std::string base = group == "/" ? "/" : group + "/";
    for (const std::string& n : names) {
        const std::string path = base + n;
        const std::string key = by_leaf ? path.substr(path.rfind('/') + 1) : path;
        const Doc* d = find_doc(docs, key);
        if (!d) {
            unknown.push_back(path);
            continue;
        }
        f.attr(path, "unit", std::string(d->unit));
        f.attr(path, "description", std::string(d->description));
    }
    return unknown;
}

} // namespace pilelab::data

// SPDX-License-Identifier: MIT
#include "data/result_file.h"

#include <cstdio>
#include <filesystem>

#include "data/h5.h"

namespace pilelab::data {
namespace {

using R = sim::RunResult;
/// The numeric results, by name: one table for writing and reading.
const std::pair<const char*, double R::*> numbers[] = {
    {"R_i", &R::R_i},
    {"H_i", &R::H_i},
    {"alpha", &R::alpha},
    {"phi_i", &R::phi_i},
    {"d_mean", &R::d_mean},
    {"R_inf", &R::R_inf},
    {"R99", &R::R99},
    {"R_cluster", &R::R_cluster},
    {"H_inf", &R::H_inf},
    {"Rr", &R::Rr},
    {"E_max", &R::E_max},
    {"t_max", &R::t_max},
    {"t_f", &R::t_f},
    {"t_f_front", &R::t_f_front},
    {"T_max", &R::T_max},
    {"T_f", &R::T_f},
    {"V_cone", &R::V_cone},
    {"V_init", &R::V_init},
    {"max_overlap_over_d", &R::max_overlap_over_d},
    {"max_wall_overlap_over_d", &R::max_wall_overlap_over_d},
    {"dt", &R::dt},
    {"kn", &R::kn},
    {"t_end", &R::t_end},
    {"wall_s", &R::wall_s}};
/// [poly] Sphero-polyhedra: contact multiplicity and time-step resolution (0 for spheres;
/// optional on reading, files written before them lack them).
const std::pair<const char*, double R::*> poly_numbers[] = {
    {"springs_per_contact", &R::springs_per_contact},
    {"t_c", &R::t_c},
    {"dt_over_tc_worst", &R::dt_over_tc_worst}};
const std::pair<const char*, std::uint32_t R::*> counts32[] = {
    {"max_springs", &R::max_springs}, {"max_wall_springs", &R::max_wall_springs}};
const std::pair<const char*, std::uint64_t R::*> counts[] = {
    {"n_grains", &R::n_grains},
    {"n_fixed", &R::n_fixed},
    {"steps", &R::steps},
    {"neighbor_builds", &R::neighbor_builds}};
const std::pair<const char*, double sim::StageTimes::*> stages[] = {
    {"stage_kick_drift_s", &sim::StageTimes::kick_drift},
    {"stage_broad_phase_s", &sim::StageTimes::broad_phase},
    {"stage_narrow_phase_s", &sim::StageTimes::narrow_phase},
    {"stage_gather_s", &sim::StageTimes::gather}};

} // namespace

void write_results(H5File& f, const std::string& g, const sim::RunResult& r) {
    f.remove(g);
    for (const auto& [k, m] : numbers) f.attr(g, k, r.*m);
    for (const auto& [k, m] : poly_numbers) f.attr(g, k, r.*m);
    for (const auto& [k, m] : counts) f.attr(g, k, static_cast<std::int64_t>(r.*m));
    for (const auto& [k, m] : counts32) f.attr(g, k, static_cast<std::int64_t>(r.*m));
    for (const auto& [k, m] : stages) f.attr(g, k, r.stage_times.*m);
    f.attr(g, "halted", static_cast<std::int64_t>(r.halted));
    f.attr(g, "threads", static_cast<std::int64_t>(r.threads));
    f.attr(g, "radii_8", std::vector<double>(r.radii_8.begin(), r.radii_8.end()));
    f.attr(g, "contact_fraction", r.contact_fraction);
}

sim::RunResult read_results(const H5File& f, const std::string& g) {
    sim::RunResult r;
    for (const auto& [k, m] : numbers) r.*m = f.attr_double(g, k);
    for (const auto& [k, m] : poly_numbers)
        if (f.has_attr(g, k)) r.*m = f.attr_double(g, k);
    for (const auto& [k, m] : counts) r.*m = static_cast<std::uint64_t>(f.attr_int(g, k));
    for (const auto& [k, m] : counts32)
        if (f.has_attr(g, k)) r.*m = static_cast<std::uint32_t>(f.attr_int(g, k));
    for (const auto& [k, m] : stages) r.stage_times.*m = f.attr_double(g, k);
    r.halted = f.attr_int(g, "halted") != 0;
    r.threads = static_cast<int>(f.attr_int(g, "threads"));
    const auto radii = f.attr_doubles(g, "radii_8");
    for (std::size_t k = 0; k < 8 && k < radii.size(); ++k) r.radii_8[k] = radii[k];
    r.contact_fraction = f.attr_doubles(g, "contact_fraction");
    return r;
}

const std::vector<std::string>& result_keys() {
    static const std::vector<std::string> keys = {"n_grains",
                                                  "n_fixed",
                                                  "R_i",
                                                  "H_i",
                                                  "alpha",
                                                  "phi_i",
                                                  "d_mean",
                                                  "R_inf",
                                                  "R99",
                                                  "R_cluster",
                                                  "H_inf",
                                                  "Rr",
                                                  "E_max",
                                                  "t_max",
                                                  "t_f",
                                                  "t_f_front",
                                                  "T_max",
                                                  "T_f",
                                                  "V_cone",
                                                  "V_init",
                                                  "max_overlap_over_d",
                                                  "max_wall_overlap_over_d",
                                                  "dt",
                                                  "kn",
                                                  "steps",
                                                  "t_end",
                                                  "wall_s",
                                                  "neighbor_builds",
                                                  "threads"};
    return keys;
}

std::string hash_hex(const std::string& text) {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (unsigned char c : text) {
        h ^= c;
        h *= 0x100000001b3ULL;
    }
    char b[17];
    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
    return b;
}

void write_result_file(const std::string& path, const std::string& canonical_settings,
                       const sim::RunResult& r) {
    const std::string tmp = path + ".tmp";
    {
        H5File f(tmp, H5File::Mode::create);
        f.attr("/", "format", std::string("pilelab-result"));
        f.attr("/", "format_version", std::int64_t{1});
        f.write_string("/settings", canonical_settings);
        write_results(f, "/results", r);
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
        throw H5Error("cannot rename " + tmp + " to " + path);
}

std::optional<sim::RunResult> read_result_file(const std::string& path,
                                               const std::string& canonical_settings) {
    if (!std::filesystem::exists(path)) return std::nullopt;
    try {
        H5File f(path, H5File::Mode::read);
        if (f.read_string("/settings") != canonical_settings) return std::nullopt;
        return read_results(f, "/results");
    } catch (const H5Error&) {
        return std::nullopt; // damaged: recompute
    }
}

} // namespace pilelab::data

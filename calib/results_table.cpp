// SPDX-License-Identifier: MIT
#include "calib/results_table.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unistd.h>

#include "calib/mixture.h"
#include "data/experiment_table.h"
#include "data/h5.h"
#include "data/packing_file.h"
#include "data/result_file.h"
#include "sim/contact_law.h"
#include "sim/observables.h"

namespace pilelab::calib {
namespace {

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

double result_value(const sim::RunResult& r, const std::string& k) {
    static const std::map<std::string, double sim::RunResult::*> d = {
        {"R_i", &sim::RunResult::R_i},
        {"H_i", &sim::RunResult::H_i},
        {"alpha", &sim::RunResult::alpha},
        {"phi_i", &sim::RunResult::phi_i},
        {"d_mean", &sim::RunResult::d_mean},
        {"R_inf", &sim::RunResult::R_inf},
        {"R99", &sim::RunResult::R99},
        {"R_cluster", &sim::RunResult::R_cluster},
        {"H_inf", &sim::RunResult::H_inf},
        {"Rr", &sim::RunResult::Rr},
        {"E_max", &sim::RunResult::E_max},
        {"t_max", &sim::RunResult::t_max},
        {"t_f", &sim::RunResult::t_f},
        {"t_f_front", &sim::RunResult::t_f_front},
        {"T_max", &sim::RunResult::T_max},
        {"T_f", &sim::RunResult::T_f},
        {"V_cone", &sim::RunResult::V_cone},
        {"V_init", &sim::RunResult::V_init},
        {"max_overlap_over_d", &sim::RunResult::max_overlap_over_d},
        {"max_wall_overlap_over_d", &sim::RunResult::max_wall_overlap_over_d},
        {"dt", &sim::RunResult::dt},
        {"kn", &sim::RunResult::kn},
        {"t_end", &sim::RunResult::t_end},
        {"wall_s", &sim::RunResult::wall_s}};
    if (auto it = d.find(k); it != d.end()) return r.*(it->second);
    if (k == "n_grains") return static_cast<double>(r.n_grains);
    if (k == "n_fixed") return static_cast<double>(r.n_fixed);
    if (k == "steps") return static_cast<double>(r.steps);
    if (k == "neighbor_builds") return static_cast<double>(r.neighbor_builds);
    if (k == "threads") return r.threads;
    if (k == "halted") return r.halted ? 1.0 : 0.0;
    return nan;
}

/// Shortest text that reads back to the same double (bitwise round trip).
std::string format_number(double v) {
    if (!std::isfinite(v)) return "";
    char b[64];
    const auto r = std::to_chars(b, b + sizeof b, v);
    return std::string(b, r.ptr);
}

std::string pair_name(int a, int b) {
    return "P_" + std::to_string(a + 1) + std::to_string(b + 1);
}

std::string temp_name(const std::string& path) {
    return path + ".tmp" + std::to_string(::getpid());
}

void rename_into_place(const std::string& tmp, const std::string& path) {
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw TableError("cannot rename " + tmp + " to " + path + ": " + ec.message());
}

} // namespace

double ResultsTable::Row::get(const std::string& c) const {
    auto it = num.find(c);
    return it == num.end() ? nan : it->second;
}

std::string ResultsTable::Row::text(const std::string& c) const {
    auto it = str.find(c);
    return it == str.end() ? "" : it->second;
}

bool ResultsTable::has(const std::string& c) const {
    return std::find(columns.begin(), columns.end(), c) != columns.end();
}

std::vector<double> ResultsTable::column(const std::string& name) const {
    std::vector<double> v;
    v.reserve(rows.size());
    for (const auto& r : rows) v.push_back(r.get(name));
    return v;
}

std::vector<std::string> standard_columns(int n_species) {
    std::vector<std::string> c = {"case_id", "shape",      "seed",       "n_species", "mu_11",
                                  "mu_22",   "mu_12",      "mu_w",       "x_2",       "phi_target",
                                  "mu_p",    "kn_setting", "restitution"};
    for (const std::string& k : data::result_keys()) c.push_back(k);
    c.emplace_back("halted");
    for (int k = 0; k < 8; ++k) c.push_back("radius_" + std::to_string(k));
    for (int a = 0; a < n_species; ++a)
        for (int b = a; b < n_species; ++b) c.push_back(pair_name(a, b));
    return c;
}

ResultsTable::Row make_row(const std::string& case_id, const sim::Settings& s,
                           const sim::RunResult& r) {
    ResultsTable::Row row;
    row.str["case_id"] = case_id;
    row.str["shape"] = sim::to_string(s.grains.shape);
    const auto& sp = s.grains.species;
    const int n = static_cast<int>(sp.size());
    const sim::FrictionTable ft = sim::make_friction_table(s.grains, s.tube.mu);
    std::vector<double> x, mu, mu_w;
    for (const auto& e : sp) {
        x.push_back(e.number_fraction);
        mu_w.push_back(e.mu_base);
    }
    for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b)
            mu.push_back(ft.mu[static_cast<std::size_t>(a)][static_cast<std::size_t>(b)]);
    double total = 0;
    for (double e : x) total += e;
    auto& v = row.num;
    v["seed"] = static_cast<double>(s.seed);
    v["n_species"] = n;
    v["mu_11"] = ft.mu[0][0];
    v["mu_22"] = n > 1 ? ft.mu[1][1] : nan;
    v["mu_12"] = n > 1 ? ft.mu[0][1] : nan;
    const bool one_mu_w =
        std::all_of(mu_w.begin(), mu_w.end(), [&](double m) { return m == mu_w[0]; });
    v["mu_w"] = one_mu_w ? mu_w[0] : effective_base_friction(x, mu_w);
    v["x_2"] = n > 1 ? x[1] / total : 0.0;
    v["phi_target"] =
        s.column.packing == sim::PackingSource::voronoi ? s.column.solid_fraction : nan;
    v["mu_p"] = effective_friction(x, mu);
    v["kn_setting"] = s.contact.kn_N_m;
    v["restitution"] = s.contact.restitution;
    for (const std::string& k : data::result_keys()) v[k] = result_value(r, k);
    v["halted"] = result_value(r, "halted");
    for (int k = 0; k < 8; ++k)
        v["radius_" + std::to_string(k)] = r.radii_8[static_cast<std::size_t>(k)];
    for (int a = 0; a < n; ++a)
        for (int b = a; b < n; ++b) {
            const auto i = static_cast<std::size_t>(sim::pair_index(a, b, n));
            v[pair_name(a, b)] = i < r.contact_fraction.size() ? r.contact_fraction[i] : nan;
        }
    return row;
}

std::vector<std::vector<std::string>> table_cells(const ResultsTable& t) {
    std::vector<std::vector<std::string>> cells;
    for (const auto& r : t.rows) {
        std::vector<std::string> line;
        for (const auto& c : t.columns) {
            const bool text =
                std::find(t.text_columns.begin(), t.text_columns.end(), c) != t.text_columns.end();
            line.push_back(text ? r.text(c) : format_number(r.get(c)));
        }
        cells.push_back(std::move(line));
    }
    return cells;
}

void write_table_csv(const std::string& path, const ResultsTable& t) {
    const std::string tmp = temp_name(path);
    data::write_csv(tmp, t.columns, table_cells(t),
                    {"pilelab sweep results table (SI units; columns: calib/README.md). One row "
                     "per finished case."});
    rename_into_place(tmp, path);
}

void write_table_h5(const std::string& path, const ResultsTable& t) {
    const std::string tmp = temp_name(path);
    {
        data::H5File f(tmp, data::H5File::Mode::create);
        const std::string g = "/results_table";
        f.group(g);
        std::string cols, texts;
        for (const auto& c : t.columns) cols += (cols.empty() ? "" : ",") + c;
        for (const auto& c : t.text_columns) texts += (texts.empty() ? "" : ",") + c;
        f.attr(g, "format", std::string("pilelab sweep results table"));
        f.attr(g, "version", std::int64_t{1});
        f.attr(g, "columns", cols);
        f.attr(g, "text_columns", texts);
        f.attr(g, "documentation", std::string("calib/README.md, Results table; SI units"));
        for (const auto& c : t.columns) {
            const bool text =
                std::find(t.text_columns.begin(), t.text_columns.end(), c) != t.text_columns.end();
            if (text) {
                std::vector<std::string> v;
                for (const auto& r : t.rows) v.push_back(r.text(c));
                if (v.empty()) v.push_back(""); // HDF5 needs a non-empty dataset; rows = 0 below
                f.write_strings(g + "/" + c, v);
            } else {
                std::vector<double> v = t.column(c);
                if (v.empty()) v.push_back(nan);
                f.write(g + "/" + c, v);
            }
        }
        f.attr(g, "rows", static_cast<std::int64_t>(t.rows.size()));
        if (!t.series.empty()) {
            const std::string sg = g + "/timeseries";
            f.group(sg);
            f.attr(sg, "documentation",
                   std::string("per case id: time_s, r_front_m, ke_mean_J, contact_fraction "
                               "[T, pairs] as in the case run file's /timeseries"));
            for (const auto& [id, ts] : t.series) {
                const std::string cg = sg + "/" + id;
                f.group(cg);
                if (ts.time_s.empty()) continue;
                f.write(cg + "/time_s", ts.time_s);
                f.write(cg + "/r_front_m", ts.r_front_m);
                f.write(cg + "/ke_mean_J", ts.ke_mean_J);
                if (ts.n_pairs > 0 && ts.contact_fraction.size() == ts.time_s.size() * ts.n_pairs)
                    f.write(
                        cg + "/contact_fraction", ts.contact_fraction,
                        {static_cast<hsize_t>(ts.time_s.size()), static_cast<hsize_t>(ts.n_pairs)});
            }
        }
    }
    rename_into_place(tmp, path);
}

namespace {

std::vector<std::string> split(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        if (!item.empty()) out.push_back(item);
    return out;
}

ResultsTable read_h5(const std::string& path) {
    data::H5File f(path, data::H5File::Mode::read);
    const std::string g = "/results_table";
    if (!f.exists(g))
        throw TableError(path + ": no /results_table group (is it a pilelab sweep results file?)");
    ResultsTable t;
    t.source = path;
    t.columns = split(f.attr_string(g, "columns"));
    t.text_columns = split(f.attr_string(g, "text_columns"));
    const auto rows = f.attr_int(g, "rows");
    // every column has the rows the header says (checked before anything is allocated)
    for (const auto& c : t.columns) {
        if (!f.exists(g + "/" + c))
            throw TableError(path + ":" + g + "/" + c + ": missing (a damaged results file)");
        const auto d = f.dims(g + "/" + c);
        if (rows < 0 || d.size() != 1 || d[0] != static_cast<hsize_t>(rows))
            throw TableError(path + ":" + g + "/" + c + ": " +
                             std::to_string(d.empty() ? 0 : d[0]) + " rows, the table says " +
                             std::to_string(rows) + " (a damaged results file)");
    }
    const auto n = static_cast<std::size_t>(rows);
    t.rows.resize(n);
    for (const auto& c : t.columns) {
        const bool text =
            std::find(t.text_columns.begin(), t.text_columns.end(), c) != t.text_columns.end();
        if (text) {
            const auto v = f.read_strings(g + "/" + c);
            for (std::size_t i = 0; i < n && i < v.size(); ++i) t.rows[i].str[c] = v[i];
        } else {
            const auto v = f.read<double>(g + "/" + c);
            for (std::size_t i = 0; i < n && i < v.size(); ++i) t.rows[i].num[c] = v[i];
        }
    }
    const std::string sg = g + "/timeseries";
    if (f.exists(sg))
        for (const auto& r : t.rows) {
            const std::string id = r.text("case_id"), cg = sg + "/" + id;
            if (id.empty() || !f.exists(cg + "/time_s")) continue;
            ResultsTable::Series ts;
            ts.time_s = f.read<double>(cg + "/time_s");
            ts.r_front_m = f.read<double>(cg + "/r_front_m");
            ts.ke_mean_J = f.read<double>(cg + "/ke_mean_J");
            if (ts.r_front_m.size() != ts.time_s.size() || ts.ke_mean_J.size() != ts.time_s.size())
                throw TableError(path + ":" + cg +
                                 ": series of different lengths (a damaged "
                                 "results file)");
            if (f.exists(cg + "/contact_fraction")) {
                ts.contact_fraction = f.read<double>(cg + "/contact_fraction");
                if (!ts.time_s.empty() && ts.contact_fraction.size() % ts.time_s.size() != 0)
                    throw TableError(path + ":" + cg + "/contact_fraction: " +
                                     std::to_string(ts.contact_fraction.size()) +
                                     " values are no whole number of rows (a damaged file)");
                ts.n_pairs = ts.time_s.empty() ? 0 : ts.contact_fraction.size() / ts.time_s.size();
            }
            t.series.emplace(id, std::move(ts));
        }
    return t;
}

ResultsTable read_csv_table(const std::string& path) {
    data::CsvTable csv;
    try {
        csv = data::read_csv(path);
    } catch (const std::exception& e) {
        throw TableError(e.what());
    }
    ResultsTable t;
    t.source = path;
    t.columns = csv.header;
    for (const auto& c : standard_text_columns)
        if (csv.column(c) >= 0) t.text_columns.push_back(c);
    for (std::size_t i = 0; i < csv.rows.size(); ++i) {
        ResultsTable::Row r;
        for (std::size_t k = 0; k < csv.header.size(); ++k) {
            const std::string& c = csv.header[k];
            const std::string& cell = csv.rows[i][k];
            if (std::find(t.text_columns.begin(), t.text_columns.end(), c) !=
                t.text_columns.end()) {
                r.str[c] = cell;
                continue;
            }
            if (cell.empty()) {
                r.num[c] = nan;
                continue;
            }
            char* end = nullptr;
            const double v = std::strtod(cell.c_str(), &end);
            if (end == cell.c_str() || *end != '\0')
                throw TableError(path + ": line " + std::to_string(csv.lines[i]) + ", column " + c +
                                 ": not a number: \"" + cell + "\"");
            r.num[c] = v;
        }
        t.rows.push_back(std::move(r));
    }
    return t;
}

} // namespace

ResultsTable read_table(const std::string& path) {
    if (!std::filesystem::exists(path)) throw TableError(path + ": no such file");
    return data::is_hdf5(path) ? read_h5(path) : read_csv_table(path);
}

} // namespace pilelab::calib

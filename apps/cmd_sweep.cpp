// SPDX-License-Identifier: MIT
// pilelab sweep: a sweep file (TOML: [base] configuration, [grid] of varied keys, [[case]]
// entries) -> the list of cases -> calib::run_sweep (local cores, shards) or
// calib::run_sweep_mpi (mpirun). Also --status and --collect of an output folder.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>

#include <omp.h>

#include "apps/commands.h"
#include "apps/config.h"
#include "apps/terminal.h"
#include "calib/sweep.h"
#include "calib/sweep_mpi.h"
#include "data/result_file.h"

namespace pilelab::apps {
namespace fs = std::filesystem;
namespace {

/// One varied key with its value as TOML text, e.g. ("alpha", "4"), ("species[2].mu", "0.3").
using Assignment = std::pair<std::string, std::string>;

struct SweepFile {
    std::string origin;
    toml::table resolved; ///< the sweep with its base inlined (stored as DIR/sweep.toml)
    std::string default_dir;
    std::vector<calib::SweepCase> cases;
};

std::string shortest(double v) {
    char b[64];
    const auto r = std::to_chars(b, b + sizeof b, v);
    std::string s(b, r.ptr);
    if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
    return s;
}

std::string value_text(const toml::node& n) {
    if (auto s = n.as_string()) {
        std::ostringstream o;
        o << *s;
        return o.str();
    }
    if (auto f = n.as_floating_point()) return shortest(f->get());
    std::ostringstream o;
    n.visit([&](const auto& x) { o << x; });
    return o.str();
}

/// The value as it appears in a case id: strings bare, numbers %g.
std::string label_value(const std::string& toml_text) {
    std::string v = toml_text;
    if (v.size() >= 2 && (v.front() == '"' || v.front() == '\'')) return v.substr(1, v.size() - 2);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (end != v.c_str() && *end == '\0') {
        char b[32];
        std::snprintf(b, sizeof b, "%g", d);
        return b;
    }
    return v;
}

std::string safe_id(const std::string& s) {
    std::string o;
    for (char c : s) {
        const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' ||
                        c == '-' || c == '=' || c == '+';
        o += ok ? c : '_';
    }
    return o;
}

std::string short_key(const std::string& key) {
    std::string o;
    for (char c : key)
        if (c != '[' && c != ']') o += c;
    return o;
}

std::string text_of(const toml::table& t) {
    std::ostringstream s;
    s << t;
    return s.str();
}

int species_count(const toml::table& t) {
    if (auto a = t.get_as<toml::array>("species")) return static_cast<int>(a->size());
    return 1;
}

toml::table* section(toml::table& t, const std::string& name) {
    if (!t.get_as<toml::table>(name)) t.insert_or_assign(name, toml::table{});
    return t.get_as<toml::table>(name);
}

/// Applies one sweep assignment (alias or configuration key) to a configuration table.
void assign(toml::table& t, const std::string& key, const std::string& value,
            const std::string& where) {
    auto set = [&](const std::string& k, const std::string& v) { apply_override(t, k + "=" + v); };
    auto number = [&]() {
        char* end = nullptr;
        const double d = std::strtod(value.c_str(), &end);
        if (end == value.c_str() || *end != '\0')
            throw InputError(where + ": " + key + " must be a number, got " + value);
        return d;
    };
    if (key == "alpha") {
        section(t, "column")->erase("height_m");
        set("column.aspect_ratio", value);
    } else if (key == "H_i") {
        section(t, "column")->erase("aspect_ratio");
        set("column.height_m", value);
    } else if (key == "R_i") {
        set("column.radius_m", value);
    } else if (key == "d") {
        set("grains.diameter_m", value);
    } else if (key == "seed") {
        set("seed", value);
    } else if (key == "phi_i") {
        set("column.solid_fraction", value);
    } else if (key == "shape") {
        const std::string v = label_value(value);
        if (v != "sphere" && v != "voronoi")
            throw InputError(where + ": shape must be \"sphere\" or \"voronoi\", got " + value);
        set("grains.shape", "\"" + v + "\"");
        set("column.packing", v == "voronoi" ? "\"voronoi\"" : "\"pour\"");
        // Voronoi grains stand on the flat base plane (no rough base of polyhedra)
        if (v == "voronoi") set("base.kind", "\"flat\"");
    } else if (key == "mu_w") {
        number();
        for (int i = 1; i <= species_count(t); ++i)
            set("species[" + std::to_string(i) + "].mu_base", value);
    } else if (key == "x_2") {
        const double x = number();
        if (species_count(t) != 2)
            throw InputError(where +
                             ": x_2 (number fraction of species 2) needs exactly two "
                             "[[base.species]] tables, the base has " +
                             std::to_string(species_count(t)));
        if (!(x >= 0 && x <= 1)) throw InputError(where + ": x_2 must be in [0, 1], got " + value);
        set("species[1].number_fraction", shortest(1.0 - x));
        set("species[2].number_fraction", value);
    } else if (key.size() == 5 && key.rfind("mu_", 0) == 0 && std::isdigit(key[3]) &&
               std::isdigit(key[4])) {
        number();
        const int a = key[3] - '0', b = key[4] - '0';
        if (a < 1 || b < 1 || a > species_count(t) || b > species_count(t))
            throw InputError(where + ": " + key +
                             " names a species the base does not have (it has " +
                             std::to_string(species_count(t)) + " [[base.species]])");
        if (a == b)
            set("species[" + std::to_string(a) + "].mu", value);
        else
            set("friction.mu_" + std::to_string(std::min(a, b)) + std::to_string(std::max(a, b)),
                value);
    } else {
        set(key, value);
    }
}

/// Flattens a [grid] or [[case]] table into dotted keys; values stay nodes.
void flatten_keys(const toml::table& t, const std::string& prefix,
                  std::vector<std::pair<std::string, const toml::node*>>& out) {
    for (const auto& [k, v] : t) {
        const std::string key = prefix + std::string(k.str());
        if (auto sub = v.as_table())
            flatten_keys(*sub, key + ".", out);
        else
            out.emplace_back(key, &v);
    }
}

/// One grid dimension: its values, each a list of assignments (linked keys share a value).
struct Dimension {
    std::string name;
    std::vector<std::vector<Assignment>> values;
};

Dimension dimension(const std::string& key, const toml::node& n, const std::string& origin) {
    Dimension d;
    d.name = key;
    const auto* arr = n.as_array();
    if (!arr || arr->empty())
        throw InputError(where(origin, n) + ": grid." + key +
                         ": expected a non-empty array of values, e.g. " + key + " = [1, 2, 4]");
    for (const auto& e : *arr) {
        std::vector<Assignment> v;
        if (auto tab = e.as_table()) { // linked keys: {mu_11 = 0.1, mu_22 = 0.8}
            std::vector<std::pair<std::string, const toml::node*>> kv;
            flatten_keys(*tab, "", kv);
            if (kv.empty()) throw InputError(where(origin, n) + ": grid." + key + ": empty table");
            for (const auto& [k, node] : kv) {
                if (node->is_array() || node->is_table())
                    throw InputError(where(origin, n) + ": grid." + key + "." + k +
                                     ": expected a single value");
                v.emplace_back(k, value_text(*node));
            }
        } else if (e.is_array()) {
            throw InputError(where(origin, n) + ": grid." + key +
                             ": nested arrays are not values; use {key = value, ...} to vary "
                             "keys together");
        } else {
            v.emplace_back(key, value_text(e));
        }
        d.values.push_back(std::move(v));
    }
    return d;
}

std::string read_text(const std::string& path, const std::string& what) {
    return read_input_file(path, what);
}

/// Cases a sweep may have unless --force (each case is a run file and a row of the table).
constexpr std::size_t max_sweep_cases = 100000;

calib::SweepCase make_case(const toml::table& base, const std::vector<Assignment>& as,
                           const std::string& explicit_id, const std::string& origin,
                           const std::string& what, bool force) {
    toml::table t = base;
    for (const auto& [k, v] : as) {
        try {
            assign(t, k, v, origin + ": " + what);
        } catch (const ConfigError& e) {
            throw InputError(origin + ": " + what + ": key " + k + ": " + e.what());
        }
    }
    calib::SweepCase c;
    try {
        const Config cfg = load_config_text(text_of(t), origin + " (" + what + ")");
        c.settings = cfg.settings;
        c.input = cfg.echo;
        check_work(c.settings, origin + " (" + what + ")", force);
    } catch (const ConfigError& e) {
        std::string keys;
        for (const auto& a : as) keys += (keys.empty() ? "" : ", ") + a.first + " = " + a.second;
        throw InputError(std::string(e.what()) + (keys.empty() ? "" : "  [case: " + keys + "]"));
    }
    c.varied = as;
    if (!explicit_id.empty()) {
        c.id = explicit_id;
    } else {
        std::string label;
        for (const auto& [k, v] : as)
            label += (label.empty() ? "" : "_") + short_key(k) + "=" + label_value(v);
        if (label.empty()) label = "case";
        c.id = safe_id(label) + "-" + data::hash_hex(sim::canonical(c.settings)).substr(0, 8);
    }
    return c;
}

/// Reads a sweep file (or the resolved DIR/sweep.toml) into its cases.
SweepFile load_sweep(const std::string& text, const std::string& origin, const std::string& folder,
                     bool force) {
    SweepFile f;
    f.origin = origin;
    toml::table t = parse_toml(text, origin);
    // a sweep file has [sweep], [base], [grid] and [[case]]; configuration keys go into [base]
    TomlKeys top(&t, "", origin);
    top.finish({"sweep", "base", "grid", "case"});
    TomlKeys sw(top.table("sweep"), "sweep.", origin);
    f.default_dir = sw.string("output", "");
    const std::string base_file = sw.string("base_file", "");
    sw.string("name", "");
    sw.finish();
    toml::table base;
    if (!base_file.empty()) {
        if (t.contains("base"))
            throw InputError(origin + ": give either sweep.base_file or a [base] table, not both");
        const fs::path p =
            fs::path(base_file).is_absolute() ? fs::path(base_file) : fs::path(folder) / base_file;
        base =
            parse_toml(read_text(p.string(), "base configuration (sweep.base_file)"), p.string());
    } else if (const toml::node* n = t.get("base")) {
        if (!n->as_table()) throw InputError(where(origin, *n) + ": [base] must be a table");
        base = *n->as_table();
    } else {
        throw InputError(origin + ": missing [base] (a normal pilelab configuration) or "
                                  "sweep.base_file");
    }
    // sweeps keep only the first and last snapshot unless the base asks for more
    if (!base.get_as<toml::table>("output") ||
        !base.get_as<toml::table>("output")->contains("snapshot_interval_s"))
        section(base, "output")->insert_or_assign("snapshot_interval_s", 0.0);

    // grid: the product of its dimensions, in file order (the last key varies fastest)
    std::vector<Dimension> dims;
    if (const toml::node* n = t.get("grid")) {
        const auto* g = n->as_table();
        if (!g) throw InputError(where(origin, *n) + ": [grid] must be a table");
        std::vector<std::pair<std::string, const toml::node*>> kv;
        for (const auto& [k, v] : *g) {
            const std::string key(k.str());
            if (auto sub = v.as_table()) { // column.aspect_ratio = [...] written unquoted
                std::vector<std::pair<std::string, const toml::node*>> inner;
                flatten_keys(*sub, key + ".", inner);
                kv.insert(kv.end(), inner.begin(), inner.end());
            } else {
                kv.emplace_back(key, &v);
            }
        }
        for (const auto& [k, v] : kv) dims.push_back(dimension(k, *v, origin));
    }
    // counted before anything is expanded (a grid of 10^6 cases would take minutes and GB)
    std::size_t n_grid = dims.empty() ? 0 : 1;
    for (const auto& d : dims) {
        if (!force && n_grid > max_sweep_cases / d.values.size())
            throw InputError(origin + ": [grid] has more than " + std::to_string(max_sweep_cases) +
                             " cases (the product of its list lengths); --force runs it anyway");
        n_grid *= d.values.size();
    }
    for (std::size_t idx = 0; idx < n_grid; ++idx) {
        std::vector<Assignment> as;
        std::size_t rest = idx;
        std::vector<std::size_t> pick(dims.size());
        for (std::size_t d = dims.size(); d-- > 0;) {
            pick[d] = rest % dims[d].values.size();
            rest /= dims[d].values.size();
        }
        for (std::size_t d = 0; d < dims.size(); ++d)
            for (const auto& a : dims[d].values[pick[d]]) as.push_back(a);
        f.cases.push_back(
            make_case(base, as, "", origin, "grid case " + std::to_string(idx + 1), force));
    }
    if (const toml::node* n = t.get("case")) {
        const auto* arr = n->as_array();
        if (!arr || !arr->is_array_of_tables())
            throw InputError(where(origin, *n) + ": cases must be [[case]] tables");
        for (std::size_t i = 0; i < arr->size(); ++i) {
            const auto* ct = (*arr)[i].as_table();
            std::vector<std::pair<std::string, const toml::node*>> kv;
            flatten_keys(*ct, "", kv);
            std::vector<Assignment> as;
            std::string id;
            for (const auto& [k, v] : kv) {
                if (k == "id") {
                    auto s = v->as_string();
                    if (!s || s->get().empty() || safe_id(s->get()) != s->get())
                        throw InputError(where(origin, *v) + ": case[" + std::to_string(i + 1) +
                                         "].id: expected a non-empty string of letters, digits "
                                         "and . _ - = +");
                    id = s->get();
                    continue;
                }
                if (v->is_array() || v->is_table())
                    throw InputError(where(origin, *v) + ": case[" + std::to_string(i + 1) + "]." +
                                     k + ": expected a single value (lists go in [grid])");
                as.emplace_back(k, value_text(*v));
            }
            f.cases.push_back(
                make_case(base, as, id, origin, "case[" + std::to_string(i + 1) + "]", force));
        }
    }
    if (f.cases.empty())
        throw InputError(origin + ": the sweep has no cases (give a [grid] or [[case]] entries)");
    std::map<std::string, std::size_t> seen;
    for (std::size_t k = 0; k < f.cases.size(); ++k)
        if (auto [it, fresh] = seen.emplace(f.cases[k].id, k); !fresh)
            throw InputError(origin + ": cases " + std::to_string(it->second + 1) + " and " +
                             std::to_string(k + 1) + " have the same id " + f.cases[k].id +
                             " (the same settings twice, or a repeated [[case]] id)");
    // the resolved sweep: [base] inlined, without sweep.base_file
    f.resolved = t;
    if (auto* s = f.resolved.get_as<toml::table>("sweep")) s->erase("base_file");
    f.resolved.insert_or_assign("base", base);
    return f;
}

SweepFile load_sweep_dir(const std::string& dir) {
    const std::string p = dir + "/sweep.toml";
    if (!fs::exists(p))
        throw InputError(dir +
                         ": not a sweep folder (no sweep.toml; start one with pilelab "
                         "sweep SWEEP.toml -o " +
                         dir + ")");
    return load_sweep(read_text(p, "sweep file"), p, dir, true); // accepted when it started
}

void write_manifest(const SweepFile& f, const std::string& dir) {
    std::ostringstream m;
    m << "# pilelab sweep: one line per case; the varied keys as key=value\ncase_id,varied\n";
    for (const auto& c : f.cases) {
        std::string v;
        for (const auto& [k, val] : c.varied) v += (v.empty() ? "" : " ") + k + "=" + val;
        m << c.id << ",\"";
        for (char ch : v) m << (ch == '"' ? std::string("\"\"") : std::string(1, ch));
        m << "\"\n";
    }
    data::write_text_atomic(dir + "/cases.csv", m.str());
    data::write_text_atomic(dir + "/sweep.toml",
                            "# pilelab sweep, resolved (the base configuration inlined); "
                            "read by --status and --collect\n" +
                                text_of(f.resolved) + "\n");
}

struct SweepOpts {
    std::string file, out, status, collect, shard, order = "longest", import_table;
    int parallel = 0, threads_per_case = 1;
    bool quiet = false, list = false, force = false;
};

void parse_shard(const std::string& s, int& i, int& n) {
    // i and n as whole decimal numbers (from_chars: no space, "+" or overflow gets through)
    const char* end = s.data() + s.size();
    const auto [slash, e1] = std::from_chars(s.data(), end, i);
    bool ok = e1 == std::errc() && slash != end && *slash == '/';
    if (ok) {
        const auto [last, e2] = std::from_chars(slash + 1, end, n);
        ok = e2 == std::errc() && last == end;
    }
    if (!ok || n < 1 || i < 0 || i >= n)
        throw InputError("--shard " + s +
                         ": expected i/n with 0 <= i < n, e.g. --shard 0/4 (a "
                         "Slurm array: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)");
}

/// The sweep's folder -o: made (with cases/) before any case runs, or refused as bad input.
void make_sweep_dir(const std::string& dir) {
    std::error_code ec;
    if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
        throw InputError("-o " + dir + ": is a file, not a folder (for the cases and the table)");
    fs::create_directories(dir + "/cases", ec);
    if (ec) {
        const std::string in = fs::path(dir).parent_path().string();
        throw InputError("-o " + dir + ": cannot create the sweep folder" +
                         (in.empty() ? "" : " in " + in) + " (" + ec.message() + ")");
    }
}

int print_status(const std::string& dir) {
    const SweepFile f = load_sweep_dir(dir);
    const auto st = calib::sweep_status(f.cases, dir);
    std::map<calib::CaseState, std::size_t> count;
    double wall = 0, cost_done = 0, cost_left = 0;
    std::size_t imported = 0;
    for (std::size_t k = 0; k < st.size(); ++k) {
        ++count[st[k].state];
        imported += st[k].detail == "imported" ? 1 : 0;
        const double c = calib::case_cost(f.cases[k].settings);
        if (st[k].state == calib::CaseState::finished) {
            wall += st[k].wall_s;
            cost_done += c;
        } else {
            cost_left += c;
        }
    }
    std::cout << dir << ": " << count[calib::CaseState::finished] << "/" << st.size()
              << " cases finished"
              << (imported ? " (" + std::to_string(imported) + " imported)" : std::string()) << ", "
              << count[calib::CaseState::running] << " running, "
              << count[calib::CaseState::interrupted] << " interrupted (will resume), "
              << count[calib::CaseState::failed] << " failed, " << count[calib::CaseState::pending]
              << " pending\n";
    if (cost_done > 0 && cost_left > 0)
        std::cout << "  remaining work ~ " << format_duration(cost_left * wall / cost_done)
                  << " of case wall time (divide by the cases running at once)\n";
    std::cout << "  finished case wall time so far: " << format_duration(wall) << "\n";
    for (const auto& s : st)
        if (s.state != calib::CaseState::finished && s.state != calib::CaseState::pending)
            std::cout << "  " << calib::to_string(s.state) << "  " << s.id
                      << (s.detail.empty() ? "" : "  (" + s.detail + ")") << "\n";
    if (fs::exists(dir + "/results.csv"))
        std::cout << "  table: " << dir << "/results.csv, " << dir << "/results.h5\n";
    return 0;
}

int sweep_main(const SweepOpts& so, const Globals& g) {
    if (!so.status.empty()) return print_status(so.status);
    if (!so.collect.empty()) {
        const SweepFile f = load_sweep_dir(so.collect);
        std::vector<std::string> problems;
        const std::size_t rows = calib::rebuild_table(f.cases, so.collect, &problems);
        for (const std::string& p : problems)
            std::fprintf(stderr, "pilelab sweep: left out %s\n", p.c_str());
        std::fprintf(stderr, "pilelab sweep: %s/results.csv and results.h5: %zu of %zu cases\n",
                     so.collect.c_str(), rows, f.cases.size());
        return rows == f.cases.size() && problems.empty() ? 0 : 3;
    }
    if (so.file.empty())
        throw InputError("sweep: give a sweep file (or --status DIR / --collect DIR); see "
                         "pilelab sweep --help");
    SweepFile f = load_sweep(read_text(so.file, "sweep file"), so.file,
                             fs::path(so.file).parent_path().string(), so.force);
    std::string dir = so.out.empty() ? f.default_dir : so.out;
    if (dir.empty()) dir = fs::path(so.file).stem().string();
    calib::SweepOptions o;
    if (!so.shard.empty()) parse_shard(so.shard, o.shard_index, o.shard_count); // also --list
    if (so.list) {
        for (const auto& c : f.cases) std::cout << c.id << "\n";
        return 0;
    }
    o.dir = dir;
    o.order = so.order == "shortest" ? calib::CaseOrder::shortest
              : so.order == "file"   ? calib::CaseOrder::file
                                     : calib::CaseOrder::longest;
    o.parallel = so.parallel;
    o.threads_per_case = so.threads_per_case;
    o.command_line = g.command_line;
    const bool mpi = calib::mpi_launched();
    if (mpi && !so.shard.empty()) throw InputError("--shard and mpirun do not mix: use one");
    if (mpi && !calib::mpi_built())
        throw InputError("started by mpirun, but this pilelab was built without MPI (install "
                         "libopenmpi-dev and reconfigure), or use --shard i/n");
    int rank = 0;
    if (const char* r = std::getenv("OMPI_COMM_WORLD_RANK"))
        rank = std::atoi(r);
    else if (const char* r2 = std::getenv("PMI_RANK"))
        rank = std::atoi(r2);
    else if (const char* r3 = std::getenv("PMIX_RANK"))
        rank = std::atoi(r3);
    make_sweep_dir(dir);
    if (rank == 0) write_manifest(f, dir);
    if (!so.import_table.empty() && rank == 0) {
        calib::ImportSummary im;
        try {
            im = calib::import_rows(f.cases, dir, so.import_table);
        } catch (const calib::TableError& e) {
            throw InputError(std::string("--import: ") + e.what());
        }
        if (!so.quiet) {
            std::fprintf(stderr,
                         "pilelab sweep: %zu rows of %s imported (%zu new): those cases count "
                         "as finished (%s/imported.h5)\n",
                         im.imported, so.import_table.c_str(), im.added, dir.c_str());
            if (!im.unknown.empty())
                std::fprintf(stderr,
                             "pilelab sweep: %zu rows of %s are not cases of this sweep (other "
                             "settings), ignored, e.g. %s\n",
                             im.unknown.size(), so.import_table.c_str(), im.unknown[0].c_str());
        }
    }
    install_stop_handlers();
    o.stop_requested = [] { return stop_requested(); };
    const bool quiet = so.quiet || rank != 0;
    std::mutex print_mu;
    o.progress = [&](const calib::SweepProgress& p) {
        if (quiet) return;
        std::lock_guard<std::mutex> l(print_mu);
        if (p.last.empty()) {
            std::fprintf(stderr, "pilelab sweep: %zu cases in %s (%zu already finished)%s\n",
                         p.total, dir.c_str(), p.skipped,
                         o.shard_count > 1 ? (" [shard " + so.shard + "]").c_str() : "");
            return;
        }
        std::fprintf(stderr,
                     "pilelab sweep: [%zu/%zu] %s, %zu failed, %zu running, %s elapsed, ETA %s\n",
                     p.finished, p.total, p.last.c_str(), p.failed, p.running,
                     format_duration(p.wall_s).c_str(),
                     p.eta_s < 0 ? "--:--" : format_duration(p.eta_s).c_str());
    };
    o.case_done = [&](std::size_t k, const calib::CaseOutcome& c) {
        if (quiet) return;
        std::lock_guard<std::mutex> l(print_mu);
        if (c.ok)
            std::fprintf(stderr, "  %s: %s in %s, %llu grains, Rr = %.3f, H_inf/R_i = %.3f\n",
                         f.cases[k].id.c_str(),
                         c.cached ? "finished before"
                                  : (c.resumed ? "resumed and finished" : "finished"),
                         format_duration(c.result.wall_s).c_str(),
                         static_cast<unsigned long long>(c.result.n_grains), c.result.Rr,
                         c.result.H_inf / c.result.R_i);
        else
            std::fprintf(stderr, "  %s: %s\n", f.cases[k].id.c_str(),
                         c.error == "interrupted" ? "interrupted (checkpoint kept)"
                                                  : ("FAILED: " + c.error).c_str());
    };
    calib::SweepSummary sum;
    if (mpi) {
        const auto r = calib::run_sweep_mpi(f.cases, o);
        if (r.rank != 0) return 0;
        sum = r.summary;
    } else {
        sum = calib::run_sweep(f.cases, o);
    }
    if (!quiet)
        std::fprintf(stderr,
                     "pilelab sweep: %zu computed, %zu finished before, %zu failed, %zu "
                     "interrupted in %s; table %s/results.csv (+ .h5): %zu rows of %zu cases\n",
                     sum.finished, sum.skipped, sum.failed, sum.interrupted,
                     format_duration(sum.wall_s).c_str(), dir.c_str(), sum.table_rows,
                     f.cases.size());
    for (const auto& [id, err] : sum.failures)
        std::fprintf(stderr, "pilelab sweep: case %s failed: %s\n", id.c_str(), err.c_str());
    if (stop_requested() || sum.interrupted > 0) {
        std::fprintf(stderr, "pilelab sweep: interrupted; run the same command again to resume\n");
        return 130;
    }
    if (o.shard_count > 1 && rank == 0 && !quiet)
        std::fprintf(stderr,
                     "pilelab sweep: shard %s done; when every shard has finished: "
                     "pilelab sweep --collect %s\n",
                     so.shard.c_str(), dir.c_str());
    return sum.failed > 0 ? exit_codes::exit_run_failed : exit_codes::exit_ok;
}

} // namespace

void add_sweep_command(CLI::App& app, Globals& g) {
    auto* cmd = app.add_subcommand(
        "sweep",
        "Run a parameter sweep: many column collapses from one sweep file.\n"
        "  pilelab sweep sweep.toml -o DIR --parallel 2 --threads-per-case 1\n"
        "  pilelab sweep --status DIR                  progress of a running or stopped sweep\n"
        "  pilelab sweep sweep.toml -o DIR --shard 0/4  one of 4 shards (e.g. a Slurm array)\n"
        "  pilelab sweep --collect DIR                 merge the shards' cases into the table\n"
        "  mpirun -np 8 pilelab sweep sweep.toml -o DIR  cases handed out to MPI ranks\n"
        "A sweep file has [base] (a normal configuration, or sweep.base_file = \"x.toml\"),\n"
        "[grid] (lists of values; every combination is a case) and [[case]] tables (one case\n"
        "each). Keys: any configuration key (species[2].mu, column.aspect_ratio, ...) or a\n"
        "shortcut: alpha, H_i, R_i, d, mu_11, mu_22, mu_12, mu_w, x_2, phi_i, shape, seed.\n"
        "Values that vary together: friction = [{mu_11 = 0.1, mu_22 = 0.8}, ...].\n"
        "Each case writes DIR/cases/<id>.h5 (a run file: pilelab info, render); the table\n"
        "DIR/results.csv and DIR/results.h5 is rebuilt from the finished cases. A killed or\n"
        "Ctrl-C'd sweep resumes when the same command runs again (finished cases are skipped,\n"
        "interrupted ones continue from their checkpoint). On another machine, --import\n"
        "TABLE takes the cases already in a results table (a shipped data/*/results.h5)\n"
        "as finished. Format: calib/README.md.");
    auto so = std::make_shared<SweepOpts>();
    cmd->add_option("sweep", so->file, "sweep file (TOML)");
    cmd->add_option("-o,--output", so->out,
                    "output folder (default: sweep.output, else the sweep file's stem)");
    cmd->add_option("--parallel", so->parallel,
                    "cases at once on this machine (per MPI rank); default: one per core")
        ->check(whole_in(0, 4096, "a number of cases at once (0 = one per core)"));
    cmd->add_option("--threads-per-case", so->threads_per_case, "OpenMP threads of each case")
        ->capture_default_str()
        ->check(whole_in(1, 4096, "a thread count"));
    cmd->add_option("--shard", so->shard, "run only shard i of n (cases k with k mod n = i)");
    cmd->add_option("--order", so->order,
                    "which unfinished cases start first: longest (the most grains x steps: "
                    "the cores stay busy to the end), shortest (the most finished cases soonest, "
                    "for a sweep that will be cut short and resumed), file (as listed)")
        ->capture_default_str()
        ->check(CLI::IsMember({"longest", "shortest", "file"}));
    cmd->add_option("--status", so->status, "print the progress of the sweep in folder DIR");
    cmd->add_option("--collect", so->collect,
                    "rebuild DIR/results.csv and .h5 from the finished case files (exit 3 if "
                    "cases are missing)");
    cmd->add_option("--import", so->import_table,
                    "a results table (.h5 or .csv; the .h5 keeps the time series) of cases "
                    "finished elsewhere, e.g. the shipped data/*/results.h5 on a new machine: "
                    "its rows of this sweep's cases count as finished and go into the table "
                    "(kept in DIR/imported.h5; a case file in DIR takes precedence)");
    cmd->add_flag("--list", so->list, "print the case ids and exit");
    cmd->add_flag("-q,--quiet", so->quiet, "no progress output");
    cmd->add_flag("--force", so->force,
                  "run even above the work limits (100,000 cases; per case 2e7 grains, 1e9 "
                  "steps, the free memory)");
    cmd->callback([&g, so] {
        if (!so->status.empty() + !so->collect.empty() + !so->file.empty() > 1)
            throw InputError("sweep: give one of a sweep file, --status DIR or --collect DIR");
        if (!so->import_table.empty() && so->file.empty())
            throw InputError("--import needs a sweep file: pilelab sweep FILE -o DIR --import "
                             "TABLE");
        g.exit_code = sweep_main(*so, g);
    });
}

} // namespace pilelab::apps

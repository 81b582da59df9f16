// SPDX-License-Identifier: MIT
#include "calib/sweep.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include <omp.h>

namespace pilelab::calib {
namespace fs = std::filesystem;
namespace {

std::string lock_file(const std::string& dir, const std::string& id) {
    return dir + "/cases/" + id + ".lock";
}
std::string error_file(const std::string& dir, const std::string& id) {
    return dir + "/cases/" + id + ".error";
}

std::string host_name() {
    char b[256] = {0};
    ::gethostname(b, sizeof b - 1);
    return b;
}

void write_small(const std::string& path, const std::string& text) {
    try {
        data::write_text_atomic(path, text);
    } catch (const std::exception&) { // bookkeeping only: never fail a case for it
    }
}

void remove_quiet(const std::string& path) {
    std::error_code ec;
    fs::remove(path, ec);
}

std::string read_small(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

} // namespace

std::string case_file(const std::string& dir, const std::string& id) {
    return dir + "/cases/" + id + ".h5";
}

std::string imported_file(const std::string& dir) {
    return dir + "/imported.h5";
}

namespace {

/// DIR/imported.h5, or an empty table if there is none.
ResultsTable read_imported(const std::string& dir) {
    const std::string f = imported_file(dir);
    if (!fs::exists(f)) return {};
    return read_table(f);
}

/// Appends the names of `from` missing in `to` (file order kept).
void add_columns(std::vector<std::string>& to, const std::vector<std::string>& from) {
    for (const auto& col : from)
        if (std::find(to.begin(), to.end(), col) == to.end()) to.push_back(col);
}

} // namespace

ImportedRows::ImportedRows(const std::string& dir) : dir_(dir), table_(read_imported(dir)) {
    for (std::size_t r = 0; r < table_.rows.size(); ++r) at_[table_.rows[r].text("case_id")] = r;
}

const ResultsTable::Row* ImportedRows::row(const std::string& id) const {
    const auto it = at_.find(id);
    if (it == at_.end() || fs::exists(case_file(dir_, id))) return nullptr;
    return &table_.rows[it->second];
}

const ResultsTable::Series* ImportedRows::series(const std::string& id) const {
    const auto it = table_.series.find(id);
    return it == table_.series.end() ? nullptr : &it->second;
}

ImportSummary import_rows(const std::vector<SweepCase>& cases, const std::string& dir,
                          const std::string& table) {
    ResultsTable in = read_table(table);
    if (std::find(in.text_columns.begin(), in.text_columns.end(), "case_id") ==
        in.text_columns.end())
        throw TableError(table + ": no case_id column (not the results table of a sweep)");
    std::set<std::string> here;
    for (const auto& c : cases) here.insert(c.id);
    ResultsTable out = read_imported(dir);
    add_columns(out.columns, in.columns); // the union of both tables' columns, in file order
    add_columns(out.text_columns, in.text_columns);
    ImportSummary sum;
    std::map<std::string, std::size_t> at;
    for (std::size_t r = 0; r < out.rows.size(); ++r) at[out.rows[r].text("case_id")] = r;
    for (const auto& row : in.rows) {
        const std::string id = row.text("case_id");
        if (!here.count(id)) {
            sum.unknown.push_back(id);
            continue;
        }
        auto it = at.find(id);
        if (it == at.end()) {
            at[id] = out.rows.size();
            out.rows.push_back(row);
            ++sum.added;
        } else {
            out.rows[it->second] = row;
        }
        if (auto s = in.series.find(id); s != in.series.end())
            out.series[id] = s->second;
        else
            out.series.erase(id);
    }
    for (const auto& row : out.rows) sum.imported += here.count(row.text("case_id"));
    fs::create_directories(dir);
    write_table_h5(imported_file(dir), out);
    return sum;
}

double case_cost(const sim::Settings& s) {
    const double d = s.grains.diameter_m, R = s.column.radius_m, H = s.column.height_m;
    return R * R * H * std::sqrt(H) / std::pow(d, 3.5);
}

void sort_cases(std::vector<std::size_t>& todo, const std::vector<SweepCase>& cases,
                CaseOrder order) {
    // longest first keeps the cores busy to the end (costs differ by 100x between heights)
    auto cost = [&](std::size_t k) { return case_cost(cases[k].settings); };
    if (order == CaseOrder::longest)
        std::stable_sort(todo.begin(), todo.end(),
                         [&](std::size_t a, std::size_t b) { return cost(a) > cost(b); });
    else if (order == CaseOrder::shortest)
        std::stable_sort(todo.begin(), todo.end(),
                         [&](std::size_t a, std::size_t b) { return cost(a) < cost(b); });
    else
        std::sort(todo.begin(), todo.end());
}

const char* to_string(CaseState s) {
    switch (s) {
    case CaseState::pending:
        return "pending";
    case CaseState::running:
        return "running";
    case CaseState::interrupted:
        return "interrupted";
    case CaseState::finished:
        return "finished";
    case CaseState::failed:
        return "failed";
    }
    return "?";
}

std::size_t rebuild_table(const std::vector<SweepCase>& cases, const std::string& dir,
                          std::vector<std::string>* problems) {
    ResultsTable t;
    int n_species = 1;
    const ImportedRows imported(dir);
    auto problem = [&](const std::string& file, const std::string& why) {
        if (problems) problems->push_back(why.rfind(file, 0) == 0 ? why : file + ": " + why);
    };
    for (const auto& c : cases) {
        const std::string file = case_file(dir, c.id);
        auto r = read_finished_run(file);
        if (const ResultsTable::Row* row = imported.row(c.id)) { // run elsewhere
            t.rows.push_back(*row);
            if (const ResultsTable::Series* s = imported.series(c.id)) t.series.emplace(c.id, *s);
            n_species = std::max(n_species, static_cast<int>(c.settings.grains.species.size()));
            continue;
        }
        if (!r) {
            if (!fs::exists(file)) continue; // not run yet
            try { // why a file under the final name is not a finished run
                const data::RunFileReader rf(file);
                problem(file, "status " + rf.status() + ", no results (a damaged file)");
            } catch (const std::exception& e) {
                problem(file, e.what());
            }
            continue;
        }
        // the time series for the figures: files without them stay in the table, a file whose
        // series do not match in length is damaged and is left out
        ResultsTable::Series ts;
        bool have = false;
        try {
            data::RunFileReader rf(file);
            const char* names[] = {"time_s", "r_front_m", "ke_mean_J", "contact_fraction"};
            have = true;
            for (const char* n : names)
                have = have && rf.file().exists(std::string("/timeseries/") + n);
            if (have) { // series() checks each column against time_s
                ts.time_s = rf.series("time_s");
                ts.r_front_m = rf.series("r_front_m");
                ts.ke_mean_J = rf.series("ke_mean_J");
                ts.contact_fraction = rf.series("contact_fraction");
                ts.n_pairs = ts.time_s.empty() ? 0 : ts.contact_fraction.size() / ts.time_s.size();
            }
        } catch (const std::exception& e) {
            problem(file, e.what());
            continue;
        }
        t.rows.push_back(make_row(c.id, c.settings, *r));
        if (have) t.series.emplace(c.id, std::move(ts));
        n_species = std::max(n_species, static_cast<int>(c.settings.grains.species.size()));
    }
    t.columns = standard_columns(n_species);
    t.text_columns = standard_text_columns;
    fs::create_directories(dir);
    write_table_csv(dir + "/results.csv", t);
    write_table_h5(dir + "/results.h5", t);
    return t.rows.size();
}

SweepSummary run_sweep(const std::vector<SweepCase>& cases, const SweepOptions& o) {
    if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count)
        throw std::invalid_argument("--shard i/n needs 0 <= i < n (got " +
                                    std::to_string(o.shard_index) + "/" +
                                    std::to_string(o.shard_count) + ")");
    std::set<std::string> ids;
    for (const auto& c : cases)
        if (!ids.insert(c.id).second)
            throw std::invalid_argument("two cases have the id \"" + c.id +
                                        "\"; give distinct [[case]] ids or vary a key");
    fs::create_directories(o.dir + "/cases");

    const double t0 = omp_get_wtime();
    SweepSummary sum;
    // this process's cases: its shard, without those already finished
    std::vector<std::size_t> todo;
    std::size_t skipped = 0, mine = 0;
    const ImportedRows imported(o.dir);
    for (std::size_t k = 0; k < cases.size(); ++k) {
        if (!o.next_case &&
            static_cast<int>(k % static_cast<std::size_t>(o.shard_count)) != o.shard_index)
            continue;
        ++mine;
        if (!o.next_case &&
            (imported.row(cases[k].id) || read_finished_run(case_file(o.dir, cases[k].id)))) {
            ++skipped;
            continue;
        }
        todo.push_back(k);
    }
    sort_cases(todo, cases, o.order);
    sum.total = o.next_case ? 0 : mine;
    sum.skipped = skipped;

    std::vector<sim::Settings> settings;
    std::vector<std::string> files;
    std::vector<data::InputEcho> inputs;
    for (const auto& c : cases) {
        settings.push_back(c.settings);
        files.push_back(case_file(o.dir, c.id));
        inputs.push_back(c.input);
    }
    std::mutex mu;
    SweepProgress prog;
    prog.total = mine;
    prog.finished = prog.skipped = skipped;
    double done_wall = 0, done_cost = 0, left_cost = 0;
    for (std::size_t k : todo) left_cost += case_cost(cases[k].settings);
    std::set<std::size_t> running;
    std::map<std::size_t, double> started; // wall clock of each running case (fill included)
    const std::string me = host_name() + ":" + std::to_string(::getpid());

    RunnerOptions ro;
    ro.parallel = o.parallel;
    ro.threads_per_case = o.threads_per_case;
    ro.stop_requested = o.stop_requested;
    ro.run_files = files;
    ro.inputs = inputs;
    ro.command_line = o.command_line;
    ro.checkpoint_interval_wall_s = o.checkpoint_interval_wall_s;
    std::size_t pos = 0;
    ro.next_case = [&]() -> std::optional<std::size_t> { // called under the runner's lock
        if (o.stop_requested && o.stop_requested()) return std::nullopt; // start nothing new
        std::optional<std::size_t> k;
        if (o.next_case) {
            k = o.next_case();
        } else if (pos < todo.size()) {
            k = todo[pos++];
        }
        if (k && *k < cases.size()) {
            write_small(lock_file(o.dir, cases[*k].id), me + "\n");
            std::lock_guard<std::mutex> l(mu);
            running.insert(*k);
            started[*k] = omp_get_wtime();
        }
        return k;
    };
    const int slots = std::max(1, o.parallel > 0 ? o.parallel : omp_get_num_procs());
    ro.case_done = [&](std::size_t k, const CaseOutcome& c) { // under the runner's lock
        const std::string& id = cases[k].id;
        remove_quiet(lock_file(o.dir, id));
        std::lock_guard<std::mutex> l(mu);
        running.erase(k);
        const double cost = case_cost(cases[k].settings);
        left_cost -= cost;
        if (c.ok) {
            remove_quiet(error_file(o.dir, id));
            ++prog.finished;
            ++sum.finished;
            // the table grows with each finished case (a long sweep's table can be read and
            // committed while it runs); written atomically, rebuilt once more at the end
            if (!o.next_case && !c.cached) {
                try {
                    rebuild_table(cases, o.dir);
                } catch (const std::exception&) { // the rebuild at the end reports it
                }
            }
            if (!c.cached && started.count(k)) {
                done_wall += omp_get_wtime() - started[k];
                done_cost += cost;
            }
        } else if (c.error == "interrupted") {
            ++sum.interrupted;
        } else {
            write_small(error_file(o.dir, id), c.error + "\n");
            ++prog.failed;
            ++sum.failed;
            sum.failures.emplace_back(id, c.error);
        }
        prog.running = running.size();
        prog.wall_s = omp_get_wtime() - t0;
        prog.last = id;
        if (done_cost > 0) {
            const double left = std::max(left_cost, 0.0);
            const std::size_t n_left = o.next_case ? 1 : todo.size() - (pos - running.size());
            const double width = static_cast<double>(std::max<std::size_t>(
                1, std::min<std::size_t>(slots, std::max<std::size_t>(n_left, 1))));
            prog.eta_s = left * (done_wall / done_cost) / width;
        }
        if (o.case_done) o.case_done(k, c);
        if (o.progress) o.progress(prog);
    };
    if (o.progress) o.progress(prog);
    if (!todo.empty() || o.next_case) run_cases(settings, ro);
    sum.wall_s = omp_get_wtime() - t0;
    if (!o.next_case) sum.table_rows = rebuild_table(cases, o.dir);
    return sum;
}

std::vector<CaseStatus> sweep_status(const std::vector<SweepCase>& cases, const std::string& dir) {
    std::vector<CaseStatus> out;
    const std::string host = host_name();
    const ImportedRows imported(dir);
    for (const auto& c : cases) {
        CaseStatus s;
        s.id = c.id;
        const std::string f = case_file(dir, c.id);
        if (auto r = read_finished_run(f)) {
            s.state = CaseState::finished;
            s.wall_s = r->wall_s;
        } else if (const ResultsTable::Row* row = imported.row(c.id)) {
            s.state = CaseState::finished;
            s.wall_s = row->get("wall_s");
            if (!std::isfinite(s.wall_s)) s.wall_s = 0;
            s.detail = "imported";
        } else if (fs::exists(lock_file(dir, c.id))) {
            std::string who = read_small(lock_file(dir, c.id));
            while (!who.empty() && (who.back() == '\n' || who.back() == '\r')) who.pop_back();
            s.detail = who;
            s.state = CaseState::running;
            const auto colon = who.rfind(':');
            if (colon != std::string::npos && who.substr(0, colon) == host) {
                const int pid = std::atoi(who.c_str() + colon + 1);
                if (pid <= 0 || (::kill(pid, 0) != 0 && errno == ESRCH)) {
                    s.state = fs::exists(data::checkpoint_path(f)) ? CaseState::interrupted
                                                                   : CaseState::pending;
                    s.detail = "killed (" + who + " is gone)";
                }
            }
        } else if (fs::exists(error_file(dir, c.id))) {
            s.state = CaseState::failed;
            s.detail = read_small(error_file(dir, c.id));
            while (!s.detail.empty() && s.detail.back() == '\n') s.detail.pop_back();
        } else if (fs::exists(data::checkpoint_path(f))) {
            s.state = CaseState::interrupted;
        }
        out.push_back(s);
    }
    return out;
}

} // namespace pilelab::calib

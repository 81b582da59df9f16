// SPDX-License-Identifier: MIT
#include "calib/runner.h"

#include <atomic>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <thread>
#include <unistd.h>

#include <omp.h>

#include "data/result_file.h"
#include "data/version.h"

namespace pilelab::calib {
namespace fs = std::filesystem;
namespace {

/// A sink that opens the run file once the released world exists (sim::RunControl::on_release).
class LazyRunFile final : public sim::RunSink {
public:
    std::optional<data::RunFileWriter> w;
    void observe(const sim::Observation& o) override {
        if (w) w->observe(o);
    }
    void snapshot(const sim::Snapshot& s) override {
        if (w) w->snapshot(s);
    }
    void checkpoint(const sim::RunState& st) override {
        if (w) w->checkpoint(st);
    }
    void finish(const sim::RunResult& r) override {
        if (w) w->finish(r);
    }
};

struct CaseJob {
    std::size_t k = 0;
    const sim::Settings* s = nullptr;
    std::string run_file;
    const data::InputEcho* input = nullptr;
    const sim::Packing* packing = nullptr;
};

sim::RunControl control(const RunnerOptions& o, std::size_t k, const sim::Settings& s) {
    sim::RunControl ctl;
    ctl.stop_requested = o.stop_requested;
    ctl.checkpoint_interval_wall_s = o.checkpoint_interval_wall_s > 0
                                         ? o.checkpoint_interval_wall_s
                                         : s.output.checkpoint_interval_wall_s;
    if (o.case_progress)
        ctl.progress = [&o, k](const sim::RunProgress& p) { o.case_progress(k, p); };
    return ctl;
}

/// Continues the interrupted run file of a case from its checkpoint.
CaseOutcome resume_case(const CaseJob& j, const RunnerOptions& o) {
    CaseOutcome c;
    sim::Scenario sc;
    {
        data::RunFileReader ckr(data::checkpoint_path(j.run_file));
        sc = sim::resolve_scenario(*j.s, ckr.grain_stats());
    }
    sim::RunState st;
    std::string warning;
    data::RunFileWriter writer = data::RunFileWriter::resume(j.run_file, st, &warning);
    sim::World w = sim::restore_world(st.world, sc);
    const auto status = sim::run_collapse(w, sc, st, control(o, j.k, *j.s), writer, &c.result);
    c.ok = status == sim::RunStatus::finished;
    c.resumed = true;
    if (!c.ok) c.error = "interrupted";
    return c;
}

/// Runs a case from the start, writing its run file if it has one.
CaseOutcome fresh_case(const CaseJob& j, const RunnerOptions& o) {
    CaseOutcome c;
    sim::RunControl ctl = control(o, j.k, *j.s);
    LazyRunFile sink;
    if (!j.run_file.empty()) {
        ctl.on_release = [&](const sim::PreparedColumn& col) {
            data::RunHeader h;
            if (j.input) h.input = *j.input;
            h.provenance = data::current_provenance(o.command_line, j.s->seed);
            h.scenario = &col.sc;
            h.fill = col.fill;
            h.packing_source = col.source;
            sink.w.emplace(j.run_file, h, col.world);
        };
    }
    sim::RunStatus st = sim::RunStatus::finished;
    c.result = sim::run_column(*j.s, j.packing, ctl, &sink, &st);
    c.ok = st == sim::RunStatus::finished;
    if (!c.ok) c.error = "interrupted";
    return c;
}

CaseOutcome run_case(const CaseJob& j, const RunnerOptions& o) {
    const std::string key = std::string(pilelab::version()) + "\n" + sim::canonical(*j.s);
    const std::string cache = o.cache_dir.empty() ? "" : cache_path(o.cache_dir, *j.s);
    CaseOutcome c;
    if (!j.run_file.empty())
        if (auto r = read_finished_run(j.run_file)) {
            c.result = *r;
            c.ok = c.cached = true;
            return c;
        }
    if (!cache.empty() && j.run_file.empty())
        if (auto r = data::read_result_file(cache, key)) {
            c.result = *r;
            c.ok = c.cached = true;
            return c;
        }
    try {
        bool done = false;
        if (!j.run_file.empty() && fs::exists(data::checkpoint_path(j.run_file))) {
            try {
                c = resume_case(j, o);
                done = true;
            } catch (const data::H5Error&) { // a damaged checkpoint: start again
                std::error_code ec;
                fs::remove(data::checkpoint_path(j.run_file), ec);
            }
        }
        if (!done) c = fresh_case(j, o);
        if (c.ok && !cache.empty()) data::write_result_file(cache, key, c.result);
    } catch (const sim::Interrupted&) {
        c.ok = false;
        c.error = "interrupted";
    } catch (const std::exception& e) {
        c.ok = false;
        c.error = e.what();
    }
    return c;
}

} // namespace

std::string cache_path(const std::string& cache_dir, const sim::Settings& s) {
    const std::string key = std::string(pilelab::version()) + "\n" + sim::canonical(s);
    return cache_dir + "/" + data::hash_hex(key) + ".h5";
}

std::optional<sim::RunResult> read_finished_run(const std::string& path) {
    if (path.empty() || !fs::exists(path)) return std::nullopt;
    try {
        data::H5File f(path, data::H5File::Mode::read);
        if (!f.has_attr("/", "status") || f.attr_string("/", "status") != "complete" ||
            !f.exists("/results"))
            return std::nullopt;
        return data::read_results(f, "/results");
    } catch (const data::H5Error&) {
        return std::nullopt;
    }
}

std::vector<CaseOutcome> run_cases(const std::vector<sim::Settings>& cases,
                                   const RunnerOptions& o) {
    std::vector<CaseOutcome> out(cases.size());
    for (auto& c : out) c.error = "not run";
    if (!o.cache_dir.empty()) fs::create_directories(o.cache_dir);
    for (const auto& f : o.run_files)
        if (!f.empty() && fs::path(f).has_parent_path())
            fs::create_directories(fs::path(f).parent_path());
    const int workers = std::max(1, std::min<int>(o.parallel > 0 ? o.parallel : omp_get_num_procs(),
                                                  static_cast<int>(cases.size())));
    std::size_t next = 0;
    std::mutex mu;
    RunnerProgress prog;
    prog.total = cases.size();
    const double t0 = omp_get_wtime();
    auto take = [&]() -> std::optional<std::size_t> {
        std::lock_guard<std::mutex> l(mu);
        if (o.next_case) {
            auto k = o.next_case();
            if (k && *k >= cases.size()) return std::nullopt;
            if (k) ++prog.running;
            return k;
        }
        if (next >= cases.size()) return std::nullopt;
        ++prog.running;
        return next++;
    };
    auto work = [&] {
        omp_set_num_threads(std::max(1, o.threads_per_case));
        for (;;) {
            const auto k = take();
            if (!k) return;
            CaseOutcome c;
            if (o.stop_requested && o.stop_requested()) {
                c.error = "interrupted";
            } else {
                CaseJob j;
                j.k = *k;
                j.s = &cases[*k];
                j.run_file = *k < o.run_files.size() ? o.run_files[*k] : "";
                j.input = *k < o.inputs.size() ? &o.inputs[*k] : nullptr;
                j.packing = *k < o.packings.size() ? o.packings[*k] : nullptr;
                c = run_case(j, o);
            }
            std::lock_guard<std::mutex> l(mu);
            out[*k] = std::move(c);
            --prog.running;
            // a case stopped by a signal is neither finished nor failed: it resumes next time
            if (!out[*k].ok && out[*k].error == "interrupted") {
                ++prog.interrupted;
            } else {
                ++prog.done;
                prog.cached += out[*k].cached ? 1 : 0;
                prog.failed += out[*k].ok ? 0 : 1;
            }
            prog.wall_s = omp_get_wtime() - t0;
            if (o.case_done) o.case_done(*k, out[*k]);
            if (o.progress) o.progress(prog);
        }
    };
    std::vector<std::thread> pool;
    for (int w = 1; w < workers; ++w) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
    return out;
}

} // namespace pilelab::calib

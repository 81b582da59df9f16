// SPDX-License-Identifier: MIT
#include "calib/runner.h"

#include <atomic>
#include <filesystem>
#include <mutex>
#include <thread>

#include <omp.h>

#include "data/result_file.h"
#include "data/version.h"

namespace pilelab::calib {

std::string cache_path(const std::string& cache_dir, const sim::Settings& s) {
    const std::string key = std::string(pilelab::version()) + "\n" + sim::canonical(s);
    return cache_dir + "/" + data::hash_hex(key) + ".h5";
}

std::vector<CaseOutcome> run_cases(const std::vector<sim::Settings>& cases,
                                   const RunnerOptions& o) {
    std::vector<CaseOutcome> out(cases.size());
    if (!o.cache_dir.empty()) std::filesystem::create_directories(o.cache_dir);
    const int workers = std::max(1, std::min<int>(o.parallel > 0 ? o.parallel : omp_get_num_procs(),
                                                  static_cast<int>(cases.size())));
    std::atomic<std::size_t> next{0};
    std::mutex mu;
    RunnerProgress prog;
    prog.total = cases.size();
    const double t0 = omp_get_wtime();
    auto work = [&] {
        omp_set_num_threads(std::max(1, o.threads_per_case));
        for (;;) {
            const std::size_t k = next.fetch_add(1);
            if (k >= cases.size()) return;
            if (o.stop_requested && o.stop_requested()) {
                out[k].error = "interrupted";
                continue;
            }
            const sim::Settings& s = cases[k];
            const std::string key = std::string(pilelab::version()) + "\n" + sim::canonical(s);
            const std::string path = o.cache_dir.empty() ? "" : cache_path(o.cache_dir, s);
            {
                std::lock_guard<std::mutex> l(mu);
                ++prog.running;
            }
            CaseOutcome c;
            if (!path.empty())
                if (auto r = data::read_result_file(path, key)) {
                    c.result = *r;
                    c.ok = c.cached = true;
                }
            if (!c.ok) {
                try {
                    sim::RunControl ctl;
                    ctl.stop_requested = o.stop_requested;
                    sim::RunStatus st = sim::RunStatus::finished;
                    const sim::Packing* pk = k < o.packings.size() ? o.packings[k] : nullptr;
                    c.result = sim::run_column(s, pk, ctl, nullptr, &st);
                    c.ok = st == sim::RunStatus::finished;
                    if (!c.ok) c.error = "interrupted";
                    if (c.ok && !path.empty()) data::write_result_file(path, key, c.result);
                } catch (const sim::Interrupted&) {
                    c.error = "interrupted";
                } catch (const std::exception& e) {
                    c.error = e.what();
                }
            }
            out[k] = std::move(c);
            std::lock_guard<std::mutex> l(mu);
            --prog.running;
            ++prog.done;
            prog.cached += out[k].cached ? 1 : 0;
            prog.failed += out[k].ok ? 0 : 1;
            prog.wall_s = omp_get_wtime() - t0;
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

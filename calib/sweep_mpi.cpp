// SPDX-License-Identifier: MIT
#include "calib/sweep_mpi.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <omp.h>

#ifdef PILELAB_WITH_MPI
#include <mpi.h>
#endif

namespace pilelab::calib {

bool mpi_built() {
#ifdef PILELAB_WITH_MPI
    return true;
#else
    return false;
#endif
}

bool mpi_launched() {
    for (const char* k : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
        if (const char* v = std::getenv(k))
            if (std::atoi(v) > 1) return true;
    return false;
}

#ifndef PILELAB_WITH_MPI

MpiSweepResult run_sweep_mpi(const std::vector<SweepCase>&, const SweepOptions&) {
    throw std::runtime_error("this pilelab was built without MPI (install libopenmpi-dev and "
                             "reconfigure); use --shard i/n to split a sweep over machines");
}

#else

namespace {

constexpr int tag_request = 1; ///< worker -> 0: [n, (index, ok) x n] finished cases, wants more
constexpr int tag_bye = 2;     ///< worker -> 0: the same, and no more requests
constexpr int tag_reply = 3;   ///< 0 -> worker: next case index, or -1 = none left

struct Finished {
    int index = 0, ok = 0;
};

std::vector<int> pack(const std::vector<Finished>& f) {
    std::vector<int> m{static_cast<int>(f.size())};
    for (const auto& e : f) {
        m.push_back(e.index);
        m.push_back(e.ok);
    }
    return m;
}

} // namespace

MpiSweepResult run_sweep_mpi(const std::vector<SweepCase>& cases, const SweepOptions& o) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    MpiSweepResult res;
    MPI_Comm_rank(MPI_COMM_WORLD, &res.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &res.size);
    SweepOptions local = o;
    if (local.parallel <= 0) local.parallel = 1;
    // below SERIALIZED only the main thread may call MPI: one case at a time on worker ranks
    if (provided < MPI_THREAD_SERIALIZED) local.parallel = 1;
    try {
        if (res.rank == 0) {
            // the queue: every unfinished case once (finished ones are skipped here)
            std::vector<std::size_t> todo;
            std::size_t skipped = 0;
            const ImportedRows imported(o.dir);
            for (std::size_t k = 0; k < cases.size(); ++k) {
                if (imported.row(cases[k].id) || read_finished_run(case_file(o.dir, cases[k].id)))
                    ++skipped;
                else
                    todo.push_back(k);
            }
            sort_cases(todo, cases, o.order);
            std::deque<std::size_t> queue(todo.begin(), todo.end());
            std::mutex mu;
            SweepProgress prog;
            prog.total = cases.size();
            prog.finished = prog.skipped = skipped;
            const double t0 = omp_get_wtime();
            auto take = [&]() -> std::optional<std::size_t> {
                std::lock_guard<std::mutex> l(mu);
                if (queue.empty() || (o.stop_requested && o.stop_requested())) return std::nullopt;
                const std::size_t k = queue.front();
                queue.pop_front();
                ++prog.running;
                return k;
            };
            auto report = [&](std::size_t k, bool ok, const CaseOutcome* c) {
                std::lock_guard<std::mutex> l(mu);
                --prog.running;
                prog.finished += ok ? 1 : 0;
                prog.failed += ok ? 0 : 1;
                prog.wall_s = omp_get_wtime() - t0;
                prog.last = cases[k].id;
                if (c && o.case_done) o.case_done(k, *c);
                if (o.progress) o.progress(prog);
            };
            SweepSummary mine;
            std::thread worker([&] {
                SweepOptions w = local;
                w.next_case = take;
                w.progress = nullptr;
                w.case_done = [&](std::size_t k, const CaseOutcome& c) { report(k, c.ok, &c); };
                mine = run_sweep(cases, w);
            });
            if (o.progress) o.progress(prog);
            int byes = 0;
            while (byes < res.size - 1) {
                int flag = 0;
                MPI_Status st;
                MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
                if (!flag) {
                    std::this_thread::sleep_for(std::chrono::milliseconds(20));
                    continue;
                }
                int count = 0;
                MPI_Get_count(&st, MPI_INT, &count);
                std::vector<int> msg(static_cast<std::size_t>(std::max(count, 1)));
                MPI_Recv(msg.data(), count, MPI_INT, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD,
                         MPI_STATUS_IGNORE);
                for (int i = 0; i < msg[0]; ++i) {
                    const auto k =
                        static_cast<std::size_t>(msg[static_cast<std::size_t>(1 + 2 * i)]);
                    const bool ok = msg[static_cast<std::size_t>(2 + 2 * i)] != 0;
                    if (k < cases.size()) report(k, ok, nullptr);
                }
                if (st.MPI_TAG == tag_bye) {
                    ++byes;
                    continue;
                }
                const auto k = take();
                int reply = k ? static_cast<int>(*k) : -1;
                MPI_Send(&reply, 1, MPI_INT, st.MPI_SOURCE, tag_reply, MPI_COMM_WORLD);
            }
            worker.join();
            res.summary = mine;
            res.summary.total = cases.size();
            res.summary.skipped = skipped;
            res.summary.finished = prog.finished - skipped;
            res.summary.failed = prog.failed;
            res.summary.wall_s = omp_get_wtime() - t0;
            res.summary.table_rows = rebuild_table(cases, o.dir);
        } else {
            std::vector<Finished> done;
            bool exhausted = false;
            SweepOptions w = local;
            w.progress = nullptr;
            // next_case and case_done run under the runner's lock: MPI calls are serialized
            w.next_case = [&]() -> std::optional<std::size_t> {
                if (exhausted) return std::nullopt;
                const auto m = pack(done);
                done.clear();
                MPI_Send(m.data(), static_cast<int>(m.size()), MPI_INT, 0, tag_request,
                         MPI_COMM_WORLD);
                int reply = -1;
                MPI_Recv(&reply, 1, MPI_INT, 0, tag_reply, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
                if (reply < 0) {
                    exhausted = true;
                    return std::nullopt;
                }
                return static_cast<std::size_t>(reply);
            };
            w.case_done = [&](std::size_t k, const CaseOutcome& c) {
                done.push_back({static_cast<int>(k), c.ok ? 1 : 0});
                if (o.case_done) o.case_done(k, c);
            };
            res.summary = run_sweep(cases, w);
            const auto m = pack(done);
            MPI_Send(m.data(), static_cast<int>(m.size()), MPI_INT, 0, tag_bye, MPI_COMM_WORLD);
        }
    } catch (...) {
        MPI_Abort(MPI_COMM_WORLD, 2);
        throw;
    }
    MPI_Barrier(MPI_COMM_WORLD);
    MPI_Finalize();
    return res;
}

#endif

} // namespace pilelab::calib

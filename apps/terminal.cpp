// SPDX-License-Identifier: MIT
#include "apps/terminal.h"

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <sstream>
#include <unistd.h>

#include <omp.h>

namespace pilelab::apps {
namespace {

std::atomic<int> g_stops{0};
std::atomic<bool> g_nothing_to_keep{false};

extern "C" void on_stop_signal(int) {
    if (g_nothing_to_keep.load()) { // nothing on disk yet, nothing worth a checkpoint
        const char msg[] = "\npilelab: interrupted before the column was filled; nothing was "
                           "written\n";
        [[maybe_unused]] auto r = ::write(2, msg, sizeof msg - 1);
        std::_Exit(130);
    }
    if (g_stops.fetch_add(1) >= 1) {
        const char msg[] = "\npilelab: second interrupt, exiting without a checkpoint\n";
        [[maybe_unused]] auto r = ::write(2, msg, sizeof msg - 1);
        std::_Exit(130);
    }
}

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

} // namespace

void install_stop_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

void set_nothing_to_keep(bool nothing) {
    g_nothing_to_keep.store(nothing);
}

bool stop_requested() {
    return g_stops.load(std::memory_order_relaxed) > 0;
}

std::string format_duration(double s) {
    if (!std::isfinite(s) || s < 0) return "--:--";
    const long t = std::lround(s);
    char b[32];
    if (t >= 3600)
        std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
    else
        std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
    return b;
}

Progress::Progress(bool quiet, double plain_every_s)
    : quiet_(quiet), tty_(::isatty(2) != 0), plain_every_s_(plain_every_s) {}

void Progress::emit(const std::string& line, bool force_plain) {
    if (quiet_) return;
    if (tty_) {
        std::fprintf(stderr, "\r\033[2K%s", line.c_str());
        std::fflush(stderr);
        open_line_ = true;
        return;
    }
    const double now = omp_get_wtime();
    if (force_plain || now - last_plain_ >= plain_every_s_) {
        last_plain_ = now;
        std::fprintf(stderr, "%s\n", line.c_str());
        std::fflush(stderr);
    }
}

void Progress::fill(const sim::PrepProgress& p) {
    std::ostringstream s;
    s << "filling: " << p.stage << "  " << p.grains << " grains  t=" << fmt("%.3f", p.sim_time)
      << " s  v_rms=" << fmt("%.2e", p.v_rms) << " m/s (stops below " << fmt("%.1e", p.target)
      << ")";
    emit(s.str(), false);
}

void Progress::run(const sim::RunProgress& p) {
    std::ostringstream s;
    const int width = 24;
    const int full = static_cast<int>(std::lround(p.fraction * width));
    s << "collapse [";
    for (int k = 0; k < width; ++k) s << (k < full ? '#' : '-');
    s << "] " << fmt("%3.0f", 100 * p.fraction) << "%  t=" << fmt("%.3f", p.t) << " s  ETA "
      << (p.eta_to_end ? "<= " : "") << format_duration(p.eta_s)
      << (p.eta_to_end ? " (t_end)" : " (to rest)") << "  E=" << fmt("%.2e", p.ke_mean)
      << " J/grain  r_f=" << fmt("%.1f", 1000 * p.r_front) << " mm"
      << (p.halting ? "  (halted, finishing)" : "");
    emit(s.str(), false);
}

void Progress::done() {
    if (tty_ && open_line_ && !quiet_) std::fprintf(stderr, "\n");
    open_line_ = false;
}

} // namespace pilelab::apps

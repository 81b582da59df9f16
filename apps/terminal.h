// SPDX-License-Identifier: MIT
// Progress reporting and signal handling for long commands.
//  - Progress: on a terminal, one line redrawn in place (bar, ETA, energy, front radius); when
//    stderr is not a terminal (logs, CI), a plain line every `plain_every_s` seconds.
//  - Signals: the first SIGINT/SIGTERM asks the running command to stop cleanly (it writes a
//    checkpoint); a second one exits at once.
#pragma once

#include <string>

#include "sim/run.h"
#include "sim/scenario.h"

namespace pilelab::apps {

class Progress {
public:
    explicit Progress(bool quiet, double plain_every_s = 10.0);
    ~Progress() { done(); } ///< an error message after an open bar starts on its own line
    Progress(const Progress&) = delete;
    Progress& operator=(const Progress&) = delete;
    void fill(const sim::PrepProgress& p);
    void run(const sim::RunProgress& p);
    /// Ends the current terminal line.
    void done();
    bool terminal() const { return tty_; }
    bool quiet() const { return quiet_; }

private:
    void emit(const std::string& line, bool force_plain);
    bool quiet_, tty_;
    double plain_every_s_, last_plain_ = -1e9;
    bool open_line_ = false;
};

/// Installs the SIGINT/SIGTERM handlers (idempotent).
void install_stop_handlers();
/// While set, a stop signal exits at once (exit code 130): for the start of a run that has
/// written nothing yet (building and sorting a column of millions of grains takes seconds
/// without a point where the engine polls for a stop). Cleared before the first file is written.
void set_nothing_to_keep(bool nothing);
/// True once a stop was requested.
bool stop_requested();
/// Formats seconds as h:mm:ss or m:ss.
std::string format_duration(double s);

} // namespace pilelab::apps

// SPDX-License-Identifier: MIT
// pilelab bench (filled in below)
#include "apps/commands.h"

namespace pilelab::apps {
void add_bench_command(CLI::App&, Globals&) {}
} // namespace pilelab::apps

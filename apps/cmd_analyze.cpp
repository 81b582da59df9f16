// SPDX-License-Identifier: MIT
// pilelab analyze | figures (placeholder)
#include "apps/commands.h"
namespace pilelab::apps {
void add_analysis_commands(CLI::App&, Globals&) {}
} // namespace pilelab::apps

// SPDX-License-Identifier: MIT
// pilelab version and the git revision of the source it was built from (generated at build time).
#pragma once

namespace pilelab {
/// Project version, e.g. "0.1.0".
const char* version();
/// Short git revision of the source tree at build time, with "-dirty" for uncommitted changes.
const char* git_revision();
} // namespace pilelab

// SPDX-License-Identifier: MIT
// A tiny poured column (~100 grains) shared by the data tests.
#pragma once

#include "sim/run.h"
#include "sim/scenario.h"

namespace pilelab::test {

inline sim::Settings small_settings() {
    sim::Settings s;
    s.column.radius_m = 0.005;
    s.column.height_m = 0.008;
    s.base.half_width_m = 0.014;
    s.time.t_end_s = 0.06;
    s.time.stop_when_halted = false;
    s.output.snapshot_interval_s = 0.01;
    s.grains.species = {{"glass", 0.5, 2678, 0.3, 0.4}, {"sand", 0.5, 2664, 0.6, 0.4}};
    s.seed = 21;
    return s;
}

} // namespace pilelab::test

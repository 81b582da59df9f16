// SPDX-License-Identifier: MIT
// A tiny poured column (~100 grains), a scratch path and a run header, shared by the data tests.
#pragma once

#include <filesystem>
#include <string>

#include "data/run_file.h"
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

/// A run-file path in the test folder with no run file, .part or .ckpt left from before.
inline std::string tmp(const std::string& name) {
    std::filesystem::create_directories(PILELAB_TEST_TMP);
    const std::string p = std::string(PILELAB_TEST_TMP) + "/" + name;
    for (const auto& q : {p, p + ".part", p + ".ckpt"}) std::filesystem::remove(q);
    return p;
}

/// The header of a test run: a one-line configuration echo with `seed`, test provenance.
inline data::RunHeader test_header(const sim::Scenario& sc, std::uint64_t seed,
                                   const std::string& packing_source) {
    data::RunHeader h;
    h.input.config_toml = "seed = " + std::to_string(seed) + "\n";
    h.input.flat = {{"seed", std::to_string(seed)}};
    h.provenance.version = "test";
    h.provenance.git_revision = "test";
    h.provenance.seed = seed;
    h.scenario = &sc;
    h.packing_source = packing_source;
    return h;
}

} // namespace pilelab::test

// SPDX-License-Identifier: MIT
// Shared helpers for the vision tests: generated scenes, settings that match them, temp paths,
// running the pilelab executable.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

#include "vision/pile.h"
#include "vision/synth.h"

namespace pilelab::vision::test {

inline std::string tmp_path(const std::string& name) {
    std::filesystem::create_directories(PILELAB_TEST_TMP);
    return (std::filesystem::path(PILELAB_TEST_TMP) / name).string();
}

/// A modest photo (1280 x 960 px at 4 px/mm) so the suite stays fast.
inline synth::PileScene small_scene() {
    synth::PileScene s;
    s.image_size = {1280, 960};
    s.px_per_mm = 4.0;
    s.R_mean_mm = 55;
    s.stray_grains = 50;
    return s;
}

inline PileSettings settings_for(const synth::PileScene& sc) {
    PileSettings s;
    if (sc.target == synth::Target::marker) {
        s.scale.kind = ScaleSpec::Kind::marker;
        s.scale.marker_id = sc.marker_id;
        s.scale.marker_mm = sc.marker_mm;
    } else if (sc.target == synth::Target::checkerboard) {
        s.scale.kind = ScaleSpec::Kind::checkerboard;
        s.scale.board_cols = sc.board_cols;
        s.scale.board_rows = sc.board_rows;
        s.scale.square_mm = sc.square_mm;
    }
    s.R_i_mm = sc.R_i_mm;
    s.H_i_mm = 50;
    return s;
}

struct Errors {
    double R_inf_pct = 0; ///< (R_inf / truth - 1) in %
    double max_r_mm = 0;  ///< max over k of |r_k - truth_k|
};

inline Errors errors(const PileMeasurement& m, const synth::PileTruth& t) {
    Errors e;
    e.R_inf_pct = 100 * (m.R_inf_mm / t.R_inf_mm - 1);
    for (std::size_t k = 0; k < 8; ++k)
        e.max_r_mm = std::max(e.max_r_mm, std::abs(m.radii_mm[k] - t.radii_mm[k]));
    return e;
}

struct Run {
    int code = -1;
    std::string out, err;
};

/// Runs pilelab with `args` (a shell-quoted string), capturing stdout and stderr.
inline Run run_pilelab(const std::string& args) {
    static int n = 0;
    const std::string o = tmp_path("run" + std::to_string(++n) + ".out"),
                      e = tmp_path("run" + std::to_string(n) + ".err");
    const std::string cmd = std::string("\"") + PILELAB_EXE + "\" " + args + " >" + o + " 2>" + e;
    const int st = std::system(cmd.c_str());
    Run r;
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    auto slurp = [](const std::string& p) {
        std::ifstream in(p);
        std::stringstream ss;
        ss << in.rdbuf();
        return ss.str();
    };
    r.out = slurp(o);
    r.err = slurp(e);
    return r;
}

} // namespace pilelab::vision::test

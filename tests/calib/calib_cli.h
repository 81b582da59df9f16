// SPDX-License-Identifier: MIT
// Helpers of the calibration tests: run the pilelab command, write files, read JSON numbers.
#pragma once

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace pilelab::test {

/// A fresh folder under the test tmp folder.
inline std::string calib_tmp(const std::string& sub) {
    const std::string d = std::string(PILELAB_TEST_TMP) + "/" + sub;
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    return d;
}

struct CliOut {
    int code = -1;
    std::string out; ///< stdout
    std::string err; ///< stderr
};

inline std::string read_text(const std::string& path) {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Runs `pilelab args` in `dir`; stdout and stderr captured separately.
inline CliOut pilelab(const std::string& dir, const std::string& args) {
    const std::string o = dir + "/.stdout", e = dir + "/.stderr";
    const std::string cmd = "cd '" + dir + "' && '" + std::string(PILELAB_EXE) + "' " + args +
                            " >'" + o + "' 2>'" + e + "'";
    const int st = std::system(cmd.c_str());
    CliOut r;
    r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.out = read_text(o);
    r.err = read_text(e);
    return r;
}

/// Starts `pilelab args` in `dir` as a child process (output to dir/.bg.log); returns its pid.
inline pid_t pilelab_background(const std::string& dir, const std::string& args) {
    const std::string cmd = "cd '" + dir + "' && exec '" + std::string(PILELAB_EXE) + "' " + args +
                            " >'" + dir + "/.bg.log' 2>&1";
    const pid_t pid = fork();
    if (pid == 0) {
        execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    return pid;
}

/// A sphere column configuration with the two species of a calibration (1 glass, 2 sand; mu 0.3,
/// mu_w 0.4, the lab's densities): grain diameter d, tube radius R and fill height H (m);
/// `column_extra` goes into [column] (e.g. "pour_mu = 0.3\n"), `tail` after it.
inline std::string two_species_toml(double d_m, double R_m, double H_m,
                                    const std::string& column_extra = "",
                                    const std::string& tail = "") {
    auto num = [](double v) {
        char b[40];
        std::snprintf(b, sizeof b, "%.9g", v);
        return std::string(b);
    };
    std::string s = "seed = 1\n[grains]\nshape = \"sphere\"\ndiameter_m = " + num(d_m) +
                    "\npolydispersity = 0.1\n";
    for (const char* sp : {"name = \"glass\"\ndensity_kg_m3 = 2678.0\n",
                           "name = \"sand\"\ndensity_kg_m3 = 2664.0\n"})
        s += std::string("[[species]]\n") + sp + "number_fraction = 0.5\nmu = 0.3\nmu_base = 0.4\n";
    s += "[column]\nradius_m = " + num(R_m) + "\nheight_m = " + num(H_m) + "\n" + column_extra;
    return s + tail;
}

inline void write_file(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
}

/// The number after "key": in a JSON text, searched after the first "object": (the whole text
/// when object is empty); NaN if absent or null.
inline double json_number(const std::string& json, const std::string& key,
                          const std::string& object = "") {
    std::size_t from = 0;
    if (!object.empty()) {
        from = json.find("\"" + object + "\":");
        if (from == std::string::npos) return std::nan("");
    }
    const std::regex re("\"" + key + "\": (-?[0-9.eE+-]+)");
    std::smatch m;
    const std::string tail = json.substr(from);
    if (!std::regex_search(tail, m, re)) return std::nan("");
    return std::stod(m[1]);
}

/// Number of finished cache entries (*.h5) in a folder.
inline int cache_entries(const std::string& dir) {
    int n = 0;
    if (!std::filesystem::exists(dir)) return 0;
    for (const auto& e : std::filesystem::directory_iterator(dir))
        if (e.path().extension() == ".h5") ++n;
    return n;
}

} // namespace pilelab::test

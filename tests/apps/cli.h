// SPDX-License-Identifier: MIT
// Running the pilelab command from a test: its exit code and everything it printed.
#pragma once

#include <cstdio>
#include <filesystem>
#include <regex>
#include <string>
#include <sys/wait.h>

#include <catch2/catch.hpp>

namespace pilelab::test {

struct Out {
    int code;         ///< exit code (-1 if pilelab did not exit normally)
    std::string text; ///< stdout and stderr
};

/// A scratch folder below the build's test folder, created on first use.
inline std::string tmp_dir(const std::string& name) {
    const std::string d = std::string(PILELAB_TEST_TMP) + "/" + name;
    std::filesystem::create_directories(d);
    return d;
}

/// Runs `pilelab args` in `dir`; `prefix` goes before the program (e.g. "mpirun -np 2 ").
inline Out run_pilelab_in(const std::string& dir, const std::string& args,
                          const std::string& prefix = "") {
    const std::string cmd = "cd " + dir + " && " + prefix + PILELAB_EXE + " " + args + " 2>&1";
    FILE* p = popen(cmd.c_str(), "r");
    std::string text;
    char buf[4096];
    while (fgets(buf, sizeof buf, p)) text += buf;
    const int st = pclose(p);
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, text};
}

/// The number after "key": in a JSON text (the test fails if it is not there).
inline double json_number(const std::string& json, const std::string& key) {
    const std::regex re("\"" + key + "\": ?([-0-9.eE+]+)");
    std::smatch m;
    REQUIRE(std::regex_search(json, m, re));
    return std::stod(m[1]);
}

} // namespace pilelab::test

// SPDX-License-Identifier: MIT
// The pilelab command as a user runs it: help, exit codes for bad input, a tiny simulation,
// info --json, and a run killed with SIGKILL mid-way then resumed, ending with the same results
// as an uninterrupted run.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "tests/apps/cli.h"

namespace fs = std::filesystem;

namespace {

std::string dir() {
    return pilelab::test::tmp_dir("cli");
}

using pilelab::test::json_number;
using pilelab::test::Out;

Out run(const std::string& args) {
    return pilelab::test::run_pilelab_in(dir(), args);
}

const char* tiny = R"(seed = 4
[column]
radius_m = 0.005
aspect_ratio = 1.5
[base]
half_width_m = 0.014
[time]
t_end_s = 1.2
stop_when_halted = false
[output]
snapshot_interval_s = 0.05
checkpoint_interval_wall_s = 0.2
)";

} // namespace

TEST_CASE("pilelab --help teaches and bad input exits with 2", "[apps][cli]") {
    Out h = run("--help");
    CHECK(h.code == 0);
    CHECK(h.text.find("simulate") != std::string::npos);
    CHECK(h.text.find("demo") != std::string::npos);
    Out hs = run("simulate --help");
    CHECK(hs.code == 0);
    CHECK(hs.text.find("--resume") != std::string::npos);

    std::ofstream(dir() + "/bad.toml") << "[contact]\nrestitution = 3\n";
    Out b = run("simulate bad.toml");
    CHECK(b.code == 2);
    CHECK(b.text.find("contact.restitution") != std::string::npos);
    Out m = run("simulate missing.toml");
    CHECK(m.code == 2);
    CHECK(m.text.find("missing.toml") != std::string::npos);
    Out i = run("info missing.h5");
    CHECK(i.code == 2);
    CHECK(i.text.find("missing.h5") != std::string::npos);
    std::ofstream(dir() + "/dt.toml") << "[time]\ndt_s = 1e-3\n";
    Out d = run("simulate dt.toml");
    CHECK(d.code == 2);
    CHECK(d.text.find("time.dt_s") != std::string::npos);
    CHECK(d.text.find("largest allowed dt") != std::string::npos);
    Out n = run("nosuchcommand");
    CHECK(n.code != 0);
    std::ofstream(dir() + "/nofile.toml") << "[column]\npacking = \"file\"\nfile = \"nope.dump\"\n"
                                             "file_units = \"cgs\"\n";
    Out f = run("simulate nofile.toml");
    CHECK(f.code == 2);
    CHECK(f.text.find("nope.dump") != std::string::npos);
}

TEST_CASE("bench --job times one whole run and projects a cut one", "[apps][cli][bench]") {
    const std::string cfg = std::string(PILELAB_SOURCE_DIR) + "/examples/voronoi_column.toml";
    const Out o = run("bench --job " + cfg + " --t-end 0.002 --threads 1 --json");
    INFO(o.text);
    REQUIRE(o.code == 0);
    CHECK(json_number(o.text, "grains") > 200);
    CHECK(json_number(o.text, "threads") == 1);
    const double steps = json_number(o.text, "steps"), dt = json_number(o.text, "dt_s");
    const double t = json_number(o.text, "t_end_s");
    CHECK(t == Approx(0.002).margin(dt)); // stopped at --t-end
    CHECK(steps * dt == Approx(t).epsilon(1e-9));
    CHECK(o.text.find("\"halted\": false") != std::string::npos);
    const double wall = json_number(o.text, "collapse_wall_s");
    CHECK(json_number(o.text, "grain_steps_per_s") ==
          Approx(json_number(o.text, "grains") * steps / wall).epsilon(1e-9));
    // not at rest: the projection is the measured wall time per simulated second times 0.6 s
    CHECK(json_number(o.text, "projected_collapse_wall_s") == Approx(wall / t * 0.6).epsilon(1e-9));
    CHECK(json_number(o.text, "total_wall_s") >= wall);
    // a missing configuration is refused with its name
    const Out bad = run("bench --job no_such_column.toml");
    CHECK(bad.code == 2);
    CHECK(bad.text.find("no_such_column.toml") != std::string::npos);
}

TEST_CASE("a killed run resumes to the same results", "[apps][cli][resume]") {
    std::ofstream(dir() + "/tiny.toml") << tiny;
    for (const char* f : {"full.h5", "killed.h5", "killed.h5.part", "killed.h5.ckpt"})
        fs::remove(dir() + "/" + f);
    Out full = run("simulate tiny.toml -o full.h5 --quiet --threads 2");
    REQUIRE(full.code == 0);
    Out jf = run("info full.h5 --json");
    REQUIRE(jf.code == 0);

    // start the same run, SIGKILL it once it has written a checkpoint
    const std::string killed = dir() + "/killed.h5";
    pid_t pid = fork();
    if (pid == 0) {
        if (chdir(dir().c_str()) != 0) _exit(99);
        execl(PILELAB_EXE, PILELAB_EXE, "simulate", "tiny.toml", "-o", "killed.h5", "--quiet",
              "--threads", "1", static_cast<char*>(nullptr));
        _exit(99);
    }
    bool ckpt = false;
    for (int k = 0; k < 600 && !ckpt; ++k) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        ckpt = fs::exists(killed + ".ckpt");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(150)); // kill it at some random moment
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    REQUIRE(ckpt);
    REQUIRE(WIFSIGNALED(status));
    CHECK_FALSE(fs::exists(killed)); // nothing under the final name

    Out r = run("simulate --resume killed.h5 --quiet --threads 2");
    INFO(r.text);
    REQUIRE(r.code == 0);
    Out jk = run("info killed.h5 --json");
    REQUIRE(jk.code == 0);
    for (const char* k : {"R_inf", "R99", "R_cluster", "H_inf", "t_max", "E_max", "steps"})
        CHECK(json_number(jk.text, k) == json_number(jf.text, k));
    CHECK(fs::exists(dir() + "/killed.xdmf"));
}

namespace {

/// A column whose fill (pour and settling) takes a few seconds: R_i = 9 mm, ~400 grains.
const char* slow_fill = R"(seed = 5
[column]
radius_m = 0.009
aspect_ratio = 1.5
settle_speed_m_s = 0.0005
[base]
half_width_m = 0.02
[time]
t_end_s = 0.15
stop_when_halted = false
[output]
snapshot_interval_s = 0.05
checkpoint_interval_wall_s = 0.2
)";

/// Starts `pilelab simulate fill.toml -o name`, waits until its fill checkpoint exists while
/// the column is still being filled (no .part yet), then sends `sig`. True if it was caught so.
bool stop_during_fill(const std::string& name, int sig, int* exit_status) {
    const std::string out = dir() + "/" + name;
    for (const std::string& f : {out, out + ".part", out + ".ckpt", out + ".fill.ckpt"})
        fs::remove(f);
    pid_t pid = fork();
    if (pid == 0) {
        if (chdir(dir().c_str()) != 0) _exit(99);
        execl(PILELAB_EXE, PILELAB_EXE, "simulate", "fill.toml", "-o", name.c_str(), "--quiet",
              "--threads", "1", static_cast<char*>(nullptr));
        _exit(99);
    }
    bool during = false;
    for (int k = 0; k < 6000; ++k) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        if (fs::exists(out + ".fill.ckpt")) {
            std::this_thread::sleep_for(std::chrono::milliseconds(300)); // into the settling
            during = !fs::exists(out + ".part");
            break;
        }
    }
    kill(pid, sig);
    waitpid(pid, exit_status, 0);
    return during;
}

} // namespace

TEST_CASE("a run stopped or killed while its column is filled resumes to the same results",
          "[apps][cli][resume]") {
    std::ofstream(dir() + "/fill.toml") << slow_fill;
    fs::remove(dir() + "/fill_full.h5");
    Out full = run("simulate fill.toml -o fill_full.h5 --quiet --threads 2");
    INFO(full.text);
    REQUIRE(full.code == 0);
    CHECK_FALSE(fs::exists(dir() + "/fill_full.h5.fill.ckpt")); // removed when the run is done
    Out jf = run("info fill_full.h5 --json");
    REQUIRE(jf.code == 0);
    for (int sig : {SIGTERM, SIGKILL}) {
        const std::string name = sig == SIGTERM ? "fill_term.h5" : "fill_kill.h5";
        int status = 0;
        const bool during = stop_during_fill(name, sig, &status);
        INFO(name);
        REQUIRE(during); // stopped during the fill, with a fill checkpoint
        if (sig == SIGTERM) {
            REQUIRE(WIFEXITED(status));
            CHECK(WEXITSTATUS(status) == 130);
        } else {
            CHECK(WIFSIGNALED(status));
        }
        CHECK_FALSE(fs::exists(dir() + "/" + name)); // nothing under the final name
        REQUIRE(fs::exists(dir() + "/" + name + ".fill.ckpt"));
        Out r = run("simulate --resume " + name + " --threads 2");
        INFO(r.text);
        REQUIRE(r.code == 0);
        CHECK(r.text.find("resuming the fill") != std::string::npos);
        Out jk = run("info " + name + " --json");
        REQUIRE(jk.code == 0);
        for (const char* k :
             {"R_inf", "R99", "R_cluster", "H_inf", "t_max", "E_max", "steps", "n_grains", "phi_i"})
            CHECK(json_number(jk.text, k) == json_number(jf.text, k));
    }
}

// SPDX-License-Identifier: MIT
// pilelab render on the command line: a picture, and clear errors (exit code 2, the file or
// option named) for a missing file, a frame out of range, an output that cannot be written and
// malformed options.
#include <filesystem>

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/render/render_fixture.h"

using namespace pilelab::render;
namespace t = pilelab::render::test;

namespace {

// Each test case runs as its own ctest process, possibly in parallel with the others: every
// case writes its own copy of the tiny run file.
std::string tiny_run(const std::string& name) {
    SceneStatic s;
    Frame f;
    s.R_i_m = 0.005;
    t::add_grain(s, f, Vec3(0.002, 0.001, 0.002), 0.002, 0);
    t::add_grain(s, f, Vec3(-0.002, -0.001, 0.002), 0.002, 1);
    Frame g = f;
    g.time_s = 0.1;
    const std::string p = t::tmp_path("cli_" + name + ".h5");
    t::write_run_file(p, s, {f, g});
    return p;
}

} // namespace

TEST_CASE("pilelab render writes the picture it was asked for", "[render][cli]") {
    std::string out;
    const std::string png = t::tmp_path("cli_iso.png");
    std::filesystem::remove(png);
    REQUIRE(t::run_pilelab("render " + tiny_run("picture") +
                               " --size 128x96 --colors \"#0000ff,#00ff00\" -o " + png,
                           out) == 0);
    INFO(out);
    const cv::Mat img = cv::imread(png, cv::IMREAD_UNCHANGED);
    REQUIRE(img.type() == CV_8UC3);
    CHECK(img.cols == 128);
    CHECK(img.rows == 96);
    CHECK(out.find("rendered 1 frame") != std::string::npos);
}

TEST_CASE("pilelab render --frame all -o new_dir/ creates the directory of frames",
          "[render][cli]") {
    std::string out;
    const std::string dir = t::tmp_path("cli_lapse");
    std::filesystem::remove_all(dir);
    REQUIRE(t::run_pilelab("render " + tiny_run("lapse") +
                               " --frame all --size 64x48 --no-mp4 -o " + dir + "/",
                           out) == 0);
    INFO(out);
    CHECK(std::filesystem::exists(dir + "/frame_0000.png"));
    CHECK(std::filesystem::exists(dir + "/frame_0001.png"));
    CHECK_FALSE(std::filesystem::exists(dir + "/movie.mp4"));
}

TEST_CASE("pilelab render: bad input gives exit code 2 and names the culprit", "[render][cli]") {
    std::string out;
    const std::string run = tiny_run("errors");
    const std::string png = t::tmp_path("cli_bad.png");
    SECTION("missing run file") {
        CHECK(t::run_pilelab("render /no/such/run.h5 -o " + png, out) == 2);
        CHECK(out.find("/no/such/run.h5") != std::string::npos);
    }
    SECTION("not a run file") {
        const std::string junk = t::tmp_path("junk.h5");
        std::FILE* fp = std::fopen(junk.c_str(), "w");
        std::fputs("not hdf5", fp);
        std::fclose(fp);
        CHECK(t::run_pilelab("render " + junk + " -o " + png, out) == 2);
        CHECK(out.find("junk.h5") != std::string::npos);
    }
    SECTION("frame out of range") {
        CHECK(t::run_pilelab("render " + run + " --frame 7 -o " + png, out) == 2);
        CHECK(out.find("--frame 7") != std::string::npos);
        CHECK(out.find("out of range") != std::string::npos);
    }
    SECTION("output directory missing") {
        CHECK(t::run_pilelab("render " + run + " -o /no/such/dir/x.png", out) == 2);
        CHECK(out.find("/no/such/dir") != std::string::npos);
    }
    SECTION("output not writable") {
        CHECK(t::run_pilelab("render " + run + " -o /proc/pilelab_test.png", out) == 2);
        CHECK(out.find("/proc") != std::string::npos);
    }
    SECTION("output is not a png") {
        CHECK(t::run_pilelab("render " + run + " -o " + t::tmp_path("x.jpg"), out) == 2);
        CHECK(out.find(".png") != std::string::npos);
    }
    SECTION("time lapse into a file") {
        CHECK(t::run_pilelab("render " + run + " --frame all -o " + png, out) == 2);
        CHECK(out.find("directory") != std::string::npos);
    }
    SECTION("bad size, colour, view") {
        CHECK(t::run_pilelab("render " + run + " --size 12by9 -o " + png, out) == 2);
        CHECK(out.find("--size") != std::string::npos);
        CHECK(t::run_pilelab("render " + run + " --size 4x4 -o " + png, out) == 2);
        CHECK(out.find("--size") != std::string::npos);
        CHECK(t::run_pilelab("render " + run + " --colors \"#12345\" -o " + png, out) == 2);
        CHECK(out.find("--colors") != std::string::npos);
        CHECK(t::run_pilelab("render " + run + " --view fisheye -o " + png, out) == 2);
        CHECK(out.find("--view") != std::string::npos);
    }
}

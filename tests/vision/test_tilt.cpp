// SPDX-License-Identifier: MIT
// Tilt test: theta_s from generated MJPG videos within 0.3 degree (the threshold onset lags and
// is only an upper bound), several trials, protractor readings, and a video without a slide.
#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vision/tilt.h"

#include "tests/vision/fixtures.h"

using namespace pilelab::vision;
using namespace pilelab::vision::test;

namespace {

synth::TiltScene scene(double theta_s, double rate) {
    synth::TiltScene s;
    s.theta_s_deg = theta_s;
    s.rate_deg_per_frame = rate;
    s.theta0_deg = theta_s - 28 * rate;
    return s;
}

} // namespace

TEST_CASE("sliding angle from an MJPG video", "[vision][tilt]") {
    struct C {
        double theta_s, rate, mu_k_ratio;
    };
    for (const C c : {C{28.0, 0.5, 0.8}, C{21.3, 0.25, 0.85}, C{33.7, 0.4, 0.7}}) {
        synth::TiltScene sc = scene(c.theta_s, c.rate);
        sc.mu_k_ratio = c.mu_k_ratio;
        std::mt19937_64 rng(static_cast<std::uint64_t>(c.theta_s * 10));
        const synth::SynthTilt v = synth::make_tilt_video(sc, rng);
        const std::string path =
            tmp_path("tilt_" + std::to_string(static_cast<int>(c.theta_s * 10)) + ".avi");
        synth::write_mjpg(v.frames, path, sc.fps);
        const TiltTrial t = analyse_tilt(path, TiltSettings{});
        INFO("theta_s " << c.theta_s << " deg at " << c.rate << " deg/frame: measured "
                        << t.theta_s_deg << ", threshold " << t.theta_threshold_deg
                        << ", onset frame " << t.onset_frame << " (truth " << v.truth.onset_frame
                        << ")");
        CHECK(std::abs(t.theta_s_deg - c.theta_s) <= 0.3);
        CHECK(t.mu == Approx(std::tan(t.theta_s_deg * CV_PI / 180)));
        CHECK(t.theta_threshold_deg >= t.theta_s_deg); // an upper bound
        CHECK(t.fps == Approx(sc.fps));
        CHECK(t.onset_time_s == Approx(t.onset_frame / sc.fps));
        CHECK(t.frames == static_cast<int>(v.frames.size()));
        for (std::size_t i = 0; i < v.frames.size(); ++i) // the plate angle, frame by frame
            REQUIRE(std::abs(t.theta_deg[i] - v.truth.theta_deg[i]) < 0.1);
    }
}

TEST_CASE("several trials, a folder of frames, the protractor offset", "[vision][tilt]") {
    std::vector<TiltTrial> trials;
    const double truth[] = {24.0, 25.2, 23.4};
    for (int i = 0; i < 3; ++i) {
        std::mt19937_64 rng(100 + static_cast<std::uint64_t>(i));
        const synth::SynthTilt v = synth::make_tilt_video(scene(truth[i], 0.3), rng);
        if (i == 0) { // as a folder of PNG frames, with a 1.5 deg protractor offset
            const std::string dir = tmp_path("tilt_frames");
            std::filesystem::remove_all(dir);
            std::filesystem::create_directories(dir);
            for (std::size_t f = 0; f < v.frames.size(); ++f) {
                char name[32];
                std::snprintf(name, sizeof name, "f%04zu.png", f);
                REQUIRE(cv::imwrite(dir + "/" + name, v.frames[f]));
            }
            TiltSettings s;
            s.protractor_offset_deg = 1.5;
            s.fps = 30;
            const TiltTrial t = analyse_tilt(dir, s);
            CHECK(t.theta_s_deg == Approx(truth[i] - 1.5).margin(0.3));
            s.protractor_offset_deg = 0;
            trials.push_back(analyse_tilt(dir, s));
        } else {
            trials.push_back(analyse_tilt_frames(v.frames, 30, TiltSettings{}, "trial"));
        }
    }
    const TiltSummary s = summarize(trials);
    CHECK(s.n == 3);
    CHECK(s.mean_theta_s_deg == Approx((24.0 + 25.2 + 23.4) / 3).margin(0.2));
    CHECK(s.sd_theta_s_deg == Approx(0.9165).margin(0.2)); // sample sd of the truths
    double mu = 0;
    for (const auto& t : trials) mu += t.mu / 3;
    CHECK(s.mean_mu == Approx(mu));
    CHECK(s.sd_mu > 0);
}

TEST_CASE("protractor readings", "[vision][tilt][readings]") {
    const std::string with_header = tmp_path("readings.csv");
    std::ofstream(with_header) << "trial,theta_s_deg\n1,5.0\n2,4.0\n3,4.5\n";
    const auto t = read_protractor_readings(with_header, TiltSettings{});
    REQUIRE(t.size() == 3);
    const TiltSummary s = summarize(t);
    CHECK(s.mean_theta_s_deg == Approx(4.5));
    CHECK(s.sd_theta_s_deg == Approx(0.5));
    const double m =
        (std::tan(5.0 * CV_PI / 180) + std::tan(4.0 * CV_PI / 180) + std::tan(4.5 * CV_PI / 180)) /
        3;
    CHECK(s.mean_mu == Approx(m));
    const std::string plain = tmp_path("readings_plain.csv");
    std::ofstream(plain) << "10.5\n11.5\n";
    TiltSettings off;
    off.protractor_offset_deg = 0.5;
    const auto p = read_protractor_readings(plain, off);
    REQUIRE(p.size() == 2);
    CHECK(p[0].theta_s_deg == Approx(10.0));
    CHECK(std::isnan(summarize({p[0]}).sd_theta_s_deg));
    const std::string bad = tmp_path("readings_bad.csv");
    std::ofstream(bad) << "theta_s_deg\n12\n95\n";
    CHECK_THROWS_WITH(read_protractor_readings(bad, TiltSettings{}),
                      Catch::Contains("readings_bad.csv:3") && Catch::Contains("between 0 and 90"));
}

TEST_CASE("a video without a slide is an error, not a number", "[vision][tilt][bad]") {
    std::mt19937_64 rng(7);
    synth::SynthTilt v = synth::make_tilt_video(scene(30, 0.4), rng);
    v.frames.resize(static_cast<std::size_t>(v.truth.onset_frame) - 2); // stop before the slide
    CHECK_THROWS_WITH(analyse_tilt_frames(v.frames, 30, TiltSettings{}, "still.avi"),
                      Catch::Contains("still.avi") && Catch::Contains("never slides"));
    const cv::Mat blank(480, 640, CV_8UC3, cv::Scalar(180, 180, 180));
    CHECK_THROWS_WITH(
        analyse_tilt_frames(std::vector<cv::Mat>(12, blank), 30, TiltSettings{}, "blank.avi"),
        Catch::Contains("blank.avi") && Catch::Contains("no plate"));
    CHECK_THROWS_WITH(analyse_tilt(tmp_path("no_video.avi"), TiltSettings{}),
                      Catch::Contains("no such file"));
    const Run r = run_pilelab("tilt \"" + tmp_path("no_video.avi") + "\" --json");
    CHECK(r.code == 2);
    CHECK_THAT(r.err, Catch::Contains("no_video.avi"));
}

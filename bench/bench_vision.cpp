// SPDX-License-Identifier: MIT
// bench_vision: the numbers vision/README.md reports.
//   bench_vision timing [--mpx 12] [--repeat 5] [--scene default|glass]
//                                                  one core (cv::setNumThreads(1)): measure-pile
//                                                  on a synthetic 12-MP photo, warm, with and
//                                                  without imread (glass: clear glass on white)
//   bench_vision accuracy [--cases N] [--method otsu|flat|lda|all]
//                                                  R_inf and r_k errors on generated photos
//   bench_vision tilt [--cases N]                  theta_s errors on generated tilt videos
//   bench_vision lab-piles [--cases N] [--first I] [--size full|small] [--px-per-mm S]
//                          [--condition NAME] [--save DIR] [--verbose 1]
//                                                  glass on white, mixture on light paper, sand,
//                                                  piles cut by the frame (12-20 px/mm; small:
//                                                  5 px/mm, or S): within the bounds, wrong but
//                                                  flagged, or silent wrong numbers
//                          environment: PL_NORIM=1 the see-through flag alone (no rim
//                          edge, the code before it); PL_NATIVE=1 a working copy at full
//                          resolution, PL_VIEWRES / PL_VIEWMPX the top view's px/mm and MP cap;
//                          PL_DUMP=1 (with --verbose 1) every direction of every photo
//   bench_vision lab-tilt [--cases N] [--size full|small]
//                                                  plain carts, 2-15 deg, 1-2.5 deg/s, PNG folders
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "vision/pile.h"
#include "vision/synth.h"
#include "vision/tilt.h"

namespace pv = pilelab::vision;
namespace ps = pilelab::vision::synth;

namespace {

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

const char* arg(int argc, char** argv, const char* name, const char* def) {
    for (int i = 2; i + 1 < argc; ++i)
        if (std::string(argv[i]) == name) return argv[i + 1];
    return def;
}

/// The generated set: a spread of grains, tables, light, shadows and camera angles.
ps::PileScene scene_for(int i) {
    ps::PileScene s;
    const ps::Background bg[] = {ps::Background::paper, ps::Background::card, ps::Background::wood,
                                 ps::Background::cloth};
    const ps::Grain gr[] = {ps::Grain::sand, ps::Grain::glass, ps::Grain::mixture};
    s.background = bg[i % 4];
    s.grain = gr[(i / 4) % 3];
    if (s.background == ps::Background::paper && s.grain == ps::Grain::glass)
        s.grain = ps::Grain::mixture;
    const cv::Scalar cards[] = {{150, 95, 45}, {70, 140, 60}, {60, 60, 170}};
    s.card_bgr = cards[i % 3];
    s.tilt_deg = (i % 3) * 12.0;
    s.azimuth_deg = 37.0 * i;
    s.roll_deg = (i % 5) * 4.0 - 8;
    s.extra_shadow = (i % 4 == 1) ? 0.35 : 0.0;
    s.shadow = 0.2 + 0.1 * (i % 3);
    s.light_azimuth_deg = 50.0 * i;
    s.deposit_offset_mm = {6.0 * std::cos(i * 1.3), 6.0 * std::sin(i * 1.3)};
    s.R_mean_mm = 55 + 4 * (i % 5);
    s.target = (i % 6 == 5) ? ps::Target::checkerboard : ps::Target::marker;
    return s;
}

pv::PileSettings settings_for(const ps::PileScene& sc) {
    pv::PileSettings s;
    if (sc.target == ps::Target::marker) {
        s.scale.kind = pv::ScaleSpec::Kind::marker;
        s.scale.marker_id = sc.marker_id;
        s.scale.marker_mm = sc.marker_mm;
    } else if (sc.target == ps::Target::none) {
        s.scale.kind = pv::ScaleSpec::Kind::px_per_mm; // straight above, resolution given
        s.scale.px_per_mm = sc.px_per_mm;
    } else {
        s.scale.kind = pv::ScaleSpec::Kind::checkerboard;
        s.scale.board_cols = sc.board_cols;
        s.scale.board_rows = sc.board_rows;
        s.scale.square_mm = sc.square_mm;
    }
    s.R_i_mm = sc.R_i_mm;
    s.H_i_mm = 50;
    if (const char* v = std::getenv("PL_VIEWRES")) s.view_px_per_mm = std::atof(v);
    if (const char* v = std::getenv("PL_NORIM")) s.rim_edge = v[0] != '1';
    return s;
}

int accuracy(int argc, char** argv) {
    const int n = std::atoi(arg(argc, argv, "--cases", "24"));
    const std::string which = arg(argc, argv, "--method", "all");
    std::vector<pv::SegmentMethod> methods;
    for (auto m : {pv::SegmentMethod::otsu, pv::SegmentMethod::flat, pv::SegmentMethod::lda})
        if (which == "all" || which == pv::to_string(m)) methods.push_back(m);
    const int first = std::atoi(arg(argc, argv, "--first", "0"));
    std::printf("case  background grain    tilt shadow |");
    for (auto m : methods) std::printf(" %-6s dR%%   max|dr| |", pv::to_string(m).c_str());
    std::printf("\n");
    std::vector<int> pass(methods.size(), 0);
    std::vector<double> worst_R(methods.size(), 0), worst_r(methods.size(), 0);
    const char* bgn[] = {"paper", "card", "wood", "cloth"};
    const char* grn[] = {"sand", "glass", "mixture"};
    for (int i = first; i < first + n; ++i) {
        const ps::PileScene sc = scene_for(i);
        std::mt19937_64 rng(1000 + static_cast<unsigned>(i));
        const ps::SynthPile sp = ps::make_pile_photo(sc, rng);
        const pv::Photo ph = pv::make_photo(sp.photo, "case" + std::to_string(i));
        std::printf("%4d  %-10s %-8s %4.0f %5.2f%s |", i, bgn[static_cast<int>(sc.background)],
                    grn[static_cast<int>(sc.grain)], sc.tilt_deg, sc.shadow,
                    sc.extra_shadow > 0 ? "+" : " ");
        for (std::size_t j = 0; j < methods.size(); ++j) {
            pv::PileSettings s = settings_for(sc);
            s.segment.method = methods[j];
            s.center_px = sp.truth.center_px;
            if (std::getenv("PL_TRUTHSCALE")) {
                s.scale = pv::ScaleSpec{};
                s.scale.kind = pv::ScaleSpec::Kind::px_per_mm;
                s.scale.px_per_mm = sp.truth.px_per_mm;
            }
            try {
                const pv::PileMeasurement m = pv::measure_pile(ph, s);
                double mx = 0;
                for (std::size_t k = 0; k < 8; ++k)
                    mx = std::max(mx, std::abs(m.radii_mm[k] - sp.truth.radii_mm[k]));
                const double dR = 100 * (m.R_inf_mm / sp.truth.R_inf_mm - 1);
                const bool ok = std::abs(dR) <= 1.0 && mx <= 1.5;
                pass[j] += ok;
                worst_R[j] = std::max(worst_R[j], std::abs(dR));
                worst_r[j] = std::max(worst_r[j], mx);
                std::printf(" %+7.2f %7.2f %s |", dR, mx, ok ? "ok  " : "FAIL");
                const std::string save = arg(argc, argv, "--save", "");
                if (!save.empty()) {
                    cv::Mat a = pv::annotate(ph, m);
                    for (std::size_t k = 0; k < 8; ++k)
                        std::fprintf(stderr, "  r%zu %.2f truth %.2f err %+.2f\n", k, m.radii_mm[k],
                                     sp.truth.radii_mm[k], m.radii_mm[k] - sp.truth.radii_mm[k]);
                    std::fprintf(stderr, "  %s, px/mm %.4f truth %.4f (%+.2f %%)\n",
                                 m.segmentation.c_str(), m.px_per_mm, sp.truth.px_per_mm,
                                 100 * (m.px_per_mm / sp.truth.px_per_mm - 1));
                    std::size_t kw = 0;
                    for (std::size_t k = 0; k < 8; ++k)
                        if (std::abs(m.radii_mm[k] - sp.truth.radii_mm[k]) >
                            std::abs(m.radii_mm[kw] - sp.truth.radii_mm[kw]))
                            kw = k;
                    const cv::Point2d e = m.ray_end_px[kw];
                    const cv::Point2d te =
                        m.center_px + (e - m.center_px) * (sp.truth.radii_mm[kw] / m.radii_mm[kw]);
                    cv::Rect box(static_cast<int>(e.x) - 60, static_cast<int>(e.y) - 60, 120, 120);
                    box &= cv::Rect(0, 0, sp.photo.cols, sp.photo.rows);
                    cv::Mat crop = sp.photo(box).clone(), big;
                    cv::resize(crop, big, cv::Size(), 4, 4, cv::INTER_NEAREST);
                    cv::circle(big, (te - cv::Point2d(box.tl())) * 4, 5, cv::Scalar(255, 255, 255),
                               2);
                    cv::circle(big, (e - cv::Point2d(box.tl())) * 4, 5, cv::Scalar(0, 0, 255), 2);
                    cv::line(big, (m.center_px - cv::Point2d(box.tl())) * 4,
                             (e - cv::Point2d(box.tl())) * 4, cv::Scalar(0, 255, 255), 1);
                    cv::imwrite(save + "/case" + std::to_string(i) + "_crop.png", big);
                    cv::imwrite(save + "/case" + std::to_string(i) + "_" +
                                    pv::to_string(methods[j]) + ".png",
                                a);
                }
            } catch (const std::exception& e) {
                worst_R[j] = worst_r[j] = INFINITY;
                std::printf(" %-20s |", "error");
                std::fprintf(stderr, "case %d %s: %s\n", i, pv::to_string(methods[j]).c_str(),
                             e.what());
            }
        }
        std::printf("\n");
        std::fflush(stdout);
    }
    for (std::size_t j = 0; j < methods.size(); ++j)
        std::printf("%-5s: %d/%d within (|dR| <= 1 %%, max|dr| <= 1.5 mm); worst |dR| %.2f %%, "
                    "worst |dr| %.2f mm\n",
                    pv::to_string(methods[j]).c_str(), pass[j], n, worst_R[j], worst_r[j]);
    return 0;
}

/// CPU time of this thread (s): unlike wall time, not inflated by other work on a shared
/// machine.
double cpu_s() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

int timing(int argc, char** argv) {
    cv::setNumThreads(1);
    const double mpx = std::atof(arg(argc, argv, "--mpx", "12"));
    const int repeat = std::atoi(arg(argc, argv, "--repeat", "5"));
    // --scene glass: clear glass on white paper, straight above (lab_pile_scene case 9, its
    // field at the resolution that gives --mpx), whose edge is read from the beads' rims
    const bool glass = std::string(arg(argc, argv, "--scene", "default")) == "glass";
    ps::PileScene sc;
    if (glass) {
        sc = ps::lab_pile_scene(ps::LabPile::glass_on_white, 9, true);
        const double k = std::sqrt(mpx * 1e6 / sc.image_size.area());
        sc.image_size = cv::Size(static_cast<int>(sc.image_size.width * k),
                                 static_cast<int>(sc.image_size.height * k));
        sc.px_per_mm *= k;
    } else {
        const double aspect = 4.0 / 3.0;
        const int h = static_cast<int>(std::sqrt(mpx * 1e6 / aspect));
        sc.image_size = cv::Size(static_cast<int>(h * aspect), h);
        sc.px_per_mm = sc.image_size.width / 320.0; // a 320 mm wide field
        sc.tilt_deg = 15;
    }
    std::mt19937_64 rng(7);
    std::printf("generating a %dx%d photo (%.1f MP, %.1f px/mm, %s) ...\n", sc.image_size.width,
                sc.image_size.height, sc.image_size.area() / 1e6, sc.px_per_mm,
                glass ? "clear glass on white paper, straight above" : "camera tilted 15 deg");
    const ps::SynthPile sp = ps::make_pile_photo(sc, rng);
    const std::string path =
        (std::filesystem::temp_directory_path() / "pilelab_bench_12mp.jpg").string();
    cv::imwrite(path, sp.photo, {cv::IMWRITE_JPEG_QUALITY, 92});
    pv::PileSettings s = settings_for(sc);
    s.center_px = sp.truth.center_px;
    struct Times {
        std::vector<double> wall, cpu;
    } read, measure, total;
    pv::PileMeasurement m;
    for (int r = 0; r < repeat + 1; ++r) { // the first run warms caches and is dropped
        const double w0 = now_s(), c0 = cpu_s();
        const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
        const double w1 = now_s(), c1 = cpu_s();
        const pv::Photo ph = pv::make_photo(img, path); // the working copy is part of measuring
        m = pv::measure_pile(ph, s);
        const double w2 = now_s(), c2 = cpu_s();
        if (r == 0) continue;
        read.wall.push_back(w1 - w0), read.cpu.push_back(c1 - c0);
        measure.wall.push_back(w2 - w1), measure.cpu.push_back(c2 - c1);
        total.wall.push_back(w2 - w0), total.cpu.push_back(c2 - c0);
    }
    auto med = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        return 1000 * v[v.size() / 2];
    };
    std::printf(
        "one thread (cv::setNumThreads(1)), median of %d warm runs, ms (CPU time / wall):\n",
        repeat);
    std::printf("  imread (JPEG decode)                                   %6.0f / %6.0f\n",
                med(read.cpu), med(read.wall));
    std::printf("  measure: working copy, marker, top view, segmentation,  %6.0f / %6.0f\n",
                med(measure.cpu), med(measure.wall));
    std::printf("           radii (everything after imread)\n");
    std::printf("  imread + measure                                       %6.0f / %6.0f\n",
                med(total.cpu), med(total.wall));
    double mx = 0;
    for (std::size_t k = 0; k < 8; ++k)
        mx = std::max(mx, std::abs(m.radii_mm[k] - sp.truth.radii_mm[k]));
    std::printf(
        "  result: R_inf %.2f mm (truth %.2f), max |r_k error| %.2f mm, %s, view %.1f px/mm%s\n",
        m.R_inf_mm, sp.truth.R_inf_mm, mx, m.segmentation.c_str(), s.view_px_per_mm,
        m.unreliable_directions.empty() ? "" : ", some directions unreliable");
    if (m.translucent_edge)
        std::printf("  see-through edge (%.0f %%): %zu directions from the beads' rims at %.1f "
                    "px/mm\n",
                    100 * m.see_through_mean, m.rim_directions.size(), m.rim_px_per_mm);
    std::filesystem::remove(path);
    return 0;
}

/// With PL_TILT_DEBUG set: the hinge and the displacement around the onset.
void debug_trial(const pv::TiltTrial& t, const ps::TiltScene& sc) {
    if (!std::getenv("PL_TILT_DEBUG")) return;
    std::printf("    hinge %.1f,%.1f (truth %.1f,%.1f), onset frame %.2f\n", t.pivot_px.x,
                t.pivot_px.y,
                sc.hinge_right ? sc.image_size.width - 1 - sc.pivot_px.x : sc.pivot_px.x,
                sc.pivot_px.y, t.onset_frame);
    for (int f = std::max(0, static_cast<int>(t.onset_frame) - 12);
         f < std::min(t.frames, static_cast<int>(t.onset_frame) + 14); ++f)
        std::printf("    frame %3d theta %6.3f slide %8.3f px\n", f,
                    t.theta_deg[static_cast<std::size_t>(f)],
                    t.slide_px[static_cast<std::size_t>(f)]);
}

int tilt(int argc, char** argv) {
    const int n = std::atoi(arg(argc, argv, "--cases", "10"));
    const double only_rate = std::atof(arg(argc, argv, "--rate", "0"));
    double worst = 0, worst_thr = 0;
    std::printf("case theta_s  rate/frame  measured  error   threshold(upper bound)\n");
    for (int i = 0; i < n; ++i) {
        ps::TiltScene sc;
        sc.theta_s_deg = 18 + 2.3 * i;
        sc.rate_deg_per_frame = only_rate > 0 ? only_rate : 0.2 + 0.05 * (i % 5);
        sc.theta0_deg = sc.theta_s_deg - sc.rate_deg_per_frame * (25 + 3 * (i % 4));
        sc.mu_k_ratio = 0.7 + 0.05 * (i % 4);
        std::mt19937_64 rng(500 + static_cast<unsigned>(i));
        const ps::SynthTilt v = ps::make_tilt_video(sc, rng);
        const std::string path = (std::filesystem::temp_directory_path() /
                                  ("pilelab_bench_tilt" + std::to_string(i) + ".avi"))
                                     .string();
        ps::write_mjpg(v.frames, path, sc.fps);
        try {
            const pv::TiltTrial t = pv::analyse_tilt(path, pv::TiltSettings{});
            const double e = t.theta_s_deg - sc.theta_s_deg;
            worst = std::max(worst, std::abs(e));
            worst_thr = std::max(worst_thr, t.theta_threshold_deg - sc.theta_s_deg);
            std::printf("%4d %7.2f %8.2f %10.2f %+7.2f %10.2f\n", i, sc.theta_s_deg,
                        sc.rate_deg_per_frame, t.theta_s_deg, e, t.theta_threshold_deg);
            debug_trial(t, sc);
        } catch (const std::exception& e) {
            worst = INFINITY;
            std::printf("%4d error: %s\n", i, e.what());
        }
        std::filesystem::remove(path);
    }
    std::printf("worst |theta_s error| %.2f deg; threshold lags by up to %.2f deg\n", worst,
                worst_thr);
    return 0;
}

/// Lab-like pile photos (synth::lab_pile_scene): per condition, R_inf and r_k errors, or the
/// refusal. A cut pile counts as handled when it is refused naming the image border, or
/// measured with --allow-cut within the bounds on its whole directions.
int lab_piles(int argc, char** argv) {
    const int n = std::atoi(arg(argc, argv, "--cases", "6"));
    const bool small = std::string(arg(argc, argv, "--size", "full")) == "small";
    const std::string only = arg(argc, argv, "--condition", "");
    const int first = std::atoi(arg(argc, argv, "--first", "0"));
    const std::string save = arg(argc, argv, "--save", "");
    const double res = std::atof(arg(argc, argv, "--px-per-mm", "0"));
    const bool verbose = std::string(arg(argc, argv, "--verbose", "0")) == "1";
    const char* names[] = {"glass_on_white", "mixture_on_light", "sand_on_light", "cut_by_frame"};
    std::printf("condition         case px/mm  MP   R_inf  dR%%    max|dr|  min conf  result\n");
    for (int ci = 0; ci < 4; ++ci) {
        if (!only.empty() && only != names[ci]) continue;
        int ok = 0, n_flagged = 0, n_good_flagged = 0, n_refused = 0;
        double worst_R = 0, worst_r = 0;
        for (int i = first; i < first + n; ++i) {
            ps::PileScene sc = ps::lab_pile_scene(static_cast<ps::LabPile>(ci), i, !small);
            if (res > 0) {
                // the reduced-size scene at another resolution (same field, grains and light)
                sc.image_size =
                    cv::Size(static_cast<int>(sc.image_size.width * res / sc.px_per_mm),
                             static_cast<int>(sc.image_size.height * res / sc.px_per_mm));
                sc.axis_offset_px *= res / sc.px_per_mm;
                sc.px_per_mm = res;
            }
            std::mt19937_64 rng(3000 + 100 * static_cast<unsigned>(ci) + static_cast<unsigned>(i));
            const ps::SynthPile sp = ps::make_pile_photo(sc, rng);
            pv::Photo ph = pv::make_photo(sp.photo, names[ci] + std::to_string(i));
            if (std::getenv("PL_NATIVE")) ph.work = ph.image, ph.work_scale = 1;
            pv::PileSettings s = settings_for(sc);
            if (const char* v = std::getenv("PL_VIEWMPX")) s.max_view_mpx = std::atof(v);
            s.center_px = sp.truth.center_px;
            s.allow_cut = ci == 3;
            if (!save.empty()) // the photo itself, for `pilelab measure-pile`
                cv::imwrite(save + "/" + names[ci] + std::to_string(i) + "_photo.png", sp.photo);
            std::printf("%-17s %4d %5.1f %4.1f ", names[ci], i, sc.px_per_mm,
                        sc.image_size.area() / 1e6);
            try {
                const pv::PileMeasurement m = pv::measure_pile(ph, s);
                double mx = 0, sum = 0, conf = 1;
                int nw = 0;
                for (std::size_t k = 0; k < 8; ++k) {
                    if (!std::isfinite(m.radii_mm[k])) continue;
                    mx = std::max(mx, std::abs(m.radii_mm[k] - sp.truth.radii_mm[k]));
                    sum += sp.truth.radii_mm[k], ++nw;
                    conf = std::min(conf, m.confidence[k]);
                }
                const double dR = 100 * (m.R_inf_mm / (sum / nw) - 1);
                const bool good = std::abs(dR) <= 1.0 && mx <= 1.5;
                // a wrong number is flagged when every radius more than 1.5 mm off has a
                // confidence below 0.3, and R_inf more than 1 % off comes with every radius
                // flagged or is within 1 % over the directions not flagged
                bool flagged = !good;
                double sum_m = 0, sum_t = 0;
                for (std::size_t k = 0; k < 8; ++k) {
                    if (!std::isfinite(m.radii_mm[k])) continue;
                    if (std::abs(m.radii_mm[k] - sp.truth.radii_mm[k]) > 1.5 &&
                        m.confidence[k] >= 0.3)
                        flagged = false;
                    if (m.confidence[k] >= 0.3)
                        sum_m += m.radii_mm[k], sum_t += sp.truth.radii_mm[k];
                }
                if (std::abs(dR) > 1.0 && sum_t > 0 && std::abs(sum_m / sum_t - 1) > 0.01)
                    flagged = false;
                ok += good;
                n_flagged += flagged;
                n_good_flagged += good && !m.unreliable_directions.empty();
                if (!good && !flagged)
                    worst_R = std::max(worst_R, std::abs(dR)), worst_r = std::max(worst_r, mx);
                std::printf(
                    "%6.1f %+6.2f %7.2f %8.2f  %s%s\n", m.R_inf_mm, dR, mx, conf,
                    good ? (m.unreliable_directions.empty() ? "ok" : "ok, flagged")
                         : (flagged ? "wrong, flagged" : "FAIL"),
                    m.cut_directions.empty()
                        ? ""
                        : (" (" + std::to_string(m.cut_directions.size()) + " directions cut)")
                              .c_str());
                if (verbose)
                    std::printf("    axis %.2f,%.2f px\n", sp.truth.center_px.x,
                                sp.truth.center_px.y);
                if (!good && verbose)
                    for (const auto& w : m.warnings) std::printf("    warning: %s\n", w.c_str());
                if ((!good || std::getenv("PL_DUMP")) && verbose)
                    for (std::size_t k = 0; k < 8; ++k)
                        std::printf("    r%zu %7.2f truth %7.2f err %+6.2f conf %.2f contrast "
                                    "%.1f seen %.3f notch %.2f\n",
                                    k, m.radii_mm[k], sp.truth.radii_mm[k],
                                    m.radii_mm[k] - sp.truth.radii_mm[k], m.confidence[k],
                                    m.edge_contrast[k], m.see_through[k], m.rim_notch_mm[k]);
                if (verbose)
                    std::printf("    see-through mean %.3f, %s\n", m.see_through_mean,
                                m.segmentation.c_str());
                if (!save.empty()) {
                    cv::imwrite(save + "/" + names[ci] + std::to_string(i) + ".png",
                                pv::annotate(ph, m));
                    // each direction more than 1.5 mm off: the photo around both ends, 4x,
                    // the measured end red, the true one blue
                    for (std::size_t k = 0; k < 8; ++k) {
                        const double err = m.radii_mm[k] - sp.truth.radii_mm[k];
                        if (!std::isfinite(err) || std::abs(err) <= 1.5) continue;
                        const cv::Point2d d = (m.ray_end_px[k] - m.center_px) *
                                              (1.0 / cv::norm(m.ray_end_px[k] - m.center_px));
                        const cv::Point2d te =
                            m.center_px + sp.truth.radii_mm[k] * sp.truth.px_per_mm * d;
                        const cv::Point2d mid = 0.5 * (te + m.ray_end_px[k]);
                        const int h = static_cast<int>(8 * sp.truth.px_per_mm);
                        const cv::Rect box = cv::Rect(static_cast<int>(mid.x) - h,
                                                      static_cast<int>(mid.y) - h, 2 * h, 2 * h) &
                                             cv::Rect(0, 0, ph.image.cols, ph.image.rows);
                        cv::Mat crop;
                        cv::resize(ph.image(box), crop, cv::Size(), 3, 3, cv::INTER_NEAREST);
                        auto at = [&](cv::Point2d q) {
                            return cv::Point(static_cast<int>((q.x - box.x + 0.5) * 3),
                                             static_cast<int>((q.y - box.y + 0.5) * 3));
                        };
                        cv::line(crop, at(m.center_px), at(m.ray_end_px[k]),
                                 cv::Scalar(0, 200, 255), 1);
                        cv::circle(crop, at(m.ray_end_px[k]), 5, cv::Scalar(0, 0, 255), 2);
                        cv::circle(crop, at(te), 5, cv::Scalar(255, 0, 0), 2);
                        cv::imwrite(save + "/" + names[ci] + std::to_string(i) + "_r" +
                                        std::to_string(k) + ".png",
                                    crop);
                    }
                }
            } catch (const pv::PileFailure& e) {
                const bool refusal_ok =
                    ci == 3 && std::string(e.what()).find("image border") != std::string::npos;
                ok += refusal_ok;
                n_refused += !refusal_ok; // a clear refusal, not a number
                std::printf("refused%s: %s\n", refusal_ok ? " (ok)" : "", e.what());
                if (!save.empty())
                    cv::imwrite(save + "/" + names[ci] + std::to_string(i) + ".png",
                                pv::annotate(ph, e.partial));
            }
            std::fflush(stdout);
        }
        std::printf("%s: %d/%d within (|dR| <= 1 %%, every r_k <= 1.5 mm) or refused with the "
                    "reason (%d of them flagged); %d wrong and flagged (confidence < 0.3); %d "
                    "refused; %d silent wrong numbers, worst |dR| %.2f %%, worst |dr| %.2f mm\n",
                    names[ci], ok, n, n_good_flagged, n_flagged, n_refused,
                    n - ok - n_flagged - n_refused, worst_R, worst_r);
    }
    return 0;
}

/// Lab-like tilt videos (synth::lab_tilt_scene): plain carts, 2-15 deg, 1-2.5 deg/s; full HD
/// frames are written as a PNG folder and read back like a lab's.
int lab_tilt(int argc, char** argv) {
    const int n = std::atoi(arg(argc, argv, "--cases", "16"));
    const bool small = std::string(arg(argc, argv, "--size", "full")) == "small";
    double worst = 0;
    int ok = 0;
    std::printf("case theta_s deg/s hinge  stops  cart(BGR)        measured  error  frames\n");
    const std::string dir =
        (std::filesystem::temp_directory_path() / "pilelab_bench_labtilt").string();
    const int first = std::atoi(arg(argc, argv, "--first", "0"));
    for (int i = first; i < first + n; ++i) {
        const ps::TiltScene sc = ps::lab_tilt_scene(i, !small);
        std::mt19937_64 rng(900 + static_cast<unsigned>(i));
        std::filesystem::remove_all(dir);
        std::filesystem::create_directories(dir);
        std::size_t frames = 0;
        {
            const ps::SynthTilt v = ps::make_tilt_video(sc, rng);
            frames = v.frames.size();
            for (std::size_t f = 0; f < v.frames.size(); ++f) {
                char name[32];
                std::snprintf(name, sizeof name, "/frame_%05zu.png", f);
                cv::imwrite(dir + name, v.frames[f]);
            }
        }
        std::printf("%4d %7.2f %5.2f %-6s %-5s (%3.0f,%3.0f,%3.0f) ", i, sc.theta_s_deg,
                    sc.rate_deg_per_frame * sc.fps, sc.hinge_right ? "right" : "left",
                    sc.cart_stops ? "yes" : "no", sc.cart_bgr[0], sc.cart_bgr[1], sc.cart_bgr[2]);
        try {
            pv::TiltSettings s;
            s.fps = sc.fps;
            const pv::TiltTrial t = pv::analyse_tilt(dir, s);
            const double e = t.theta_s_deg - sc.theta_s_deg;
            worst = std::max(worst, std::abs(e));
            ok += std::abs(e) <= 0.3;
            std::printf("%8.2f %+6.2f %5zu\n", t.theta_s_deg, e, frames);
            debug_trial(t, sc);
        } catch (const std::exception& e) {
            worst = INFINITY;
            std::printf("error: %s\n", e.what());
        }
        std::fflush(stdout);
    }
    std::filesystem::remove_all(dir);
    std::printf("%d/%d within 0.3 deg; worst |theta_s error| %.2f deg\n", ok, n, worst);
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    const std::string mode = argc > 1 ? argv[1] : "";
    try {
        if (mode == "timing") return timing(argc, argv);
        if (mode == "accuracy") return accuracy(argc, argv);
        if (mode == "tilt") return tilt(argc, argv);
        if (mode == "lab-tilt") return lab_tilt(argc, argv);
        if (mode == "lab-piles") return lab_piles(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_vision: %s\n", e.what());
        return 1;
    }
    std::fprintf(stderr,
                 "usage: bench_vision timing|accuracy|tilt [options] (see the source header)\n");
    return 2;
}

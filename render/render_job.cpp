// SPDX-License-Identifier: MIT
// render_run_file: frames -> camera -> images -> files.
#include "render/render_job.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "render/camera.h"
#include "render/instances.h"
#include "render/lab_scale.h"
#include "render/overlay.h"
#include "render/photo_look.h"
#include "render/renderer.h"
#include "render/run_data.h"

extern char** environ;

namespace pilelab::render {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

void require_writable_dir(const fs::path& dir, const std::string& what) {
    std::error_code ec;
    const fs::path d = dir.empty() ? fs::path(".") : dir;
    if (!fs::is_directory(d, ec))
        throw InputError("-o " + what + ": directory " + d.string() + " does not exist");
    if (::access(d.c_str(), W_OK) != 0)
        throw InputError("-o " + what + ": directory " + d.string() + " is not writable");
}

void write_png(const std::string& path, const cv::Mat& img) {
    bool ok = false;
    try {
        ok = cv::imwrite(path, img, {cv::IMWRITE_PNG_COMPRESSION, 1});
    } catch (const cv::Exception& e) {
        throw InputError("cannot write " + path + ": " + e.what());
    }
    if (!ok) throw InputError("cannot write " + path);
}

std::string frame_name(std::size_t k) {
    char b[32];
    std::snprintf(b, sizeof b, "frame_%04zu.png", k);
    return b;
}

/// Runs argv[0] (found on PATH) and waits; returns its exit status (-1 if it could not start).
int run_program(const std::vector<std::string>& args) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
    int status = 0;
    if (waitpid(pid, &status, 0) < 0) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

} // namespace

std::string find_on_path(const std::string& program) {
    const char* path = std::getenv("PATH");
    if (!path) return "";
    std::string p = path;
    std::size_t a = 0;
    while (a <= p.size()) {
        const std::size_t b = std::min(p.find(':', a), p.size());
        const fs::path cand =
            fs::path(p.substr(a, b - a).empty() ? "." : p.substr(a, b - a)) / program;
        if (::access(cand.c_str(), X_OK) == 0) return cand.string();
        a = b + 1;
    }
    return "";
}

JobReport render_run_file(const std::string& run_path, const FrameSelection& sel,
                          const OutputTarget& out, const RenderSettings& settings_in,
                          const std::function<void(std::size_t, std::size_t)>& progress) {
    settings_in.validate();
    const RenderSettings s = resolved(settings_in);
    const auto t_setup = Clock::now();

    // output: check before any work
    if (out.path.empty()) throw InputError("-o: no output path given");
    if (!out.directory && sel.kind == FrameSelection::Kind::all)
        throw InputError("-o " + out.path +
                         ": --frame all writes numbered PNGs; give a directory (ending in /)");
    if (out.directory) {
        std::error_code ec;
        fs::path dir(out.path);
        if (!dir.has_filename()) dir = dir.parent_path(); // "frames/" -> "frames"
        if (!fs::exists(dir, ec)) {
            require_writable_dir(dir.parent_path(), out.path);
            fs::create_directories(dir, ec);
            if (ec) throw InputError("-o " + out.path + ": cannot create the directory");
        }
        require_writable_dir(dir, out.path);
    } else {
        if (fs::path(out.path).extension() != ".png")
            throw InputError("-o " + out.path + ": the image must be a .png file");
        require_writable_dir(fs::path(out.path).parent_path(), out.path);
        std::error_code ec;
        if (fs::exists(out.path, ec) && ::access(out.path.c_str(), W_OK) != 0)
            throw InputError("-o " + out.path + ": file exists and is not writable");
    }

    const RunData run(run_path);
    const std::size_t n_frames = run.frame_count();
    if (n_frames == 0) throw InputError(run_path + " has no snapshots to render");
    std::vector<std::size_t> ks;
    switch (sel.kind) {
    case FrameSelection::Kind::last:
        ks = {n_frames - 1};
        break;
    case FrameSelection::Kind::index:
        if (sel.index >= n_frames)
            throw InputError("--frame " + std::to_string(sel.index) + ": out of range, " +
                             run_path + " has " + std::to_string(n_frames) + " snapshots (0.." +
                             std::to_string(n_frames - 1) + ")");
        ks = {sel.index};
        break;
    case FrameSelection::Kind::all:
        for (std::size_t k = 0; k < n_frames; ++k) ks.push_back(k);
        break;
    }

    // one camera for every frame: bounds over all selected frames
    const SceneStatic& scene = run.scene();
    Frame frame;
    BoundsAccumulator acc(scene, s.frame_percentile);
    for (std::size_t k : ks) {
        run.load_frame(k, frame);
        acc.add(frame);
    }
    const SceneBounds bounds = acc.bounds();
    const Camera cam = frame_camera(s, bounds);

    JobReport rep;
    auto ctx = make_gl_context(s.gl);
    rep.gl = ctx->info();
    Renderer renderer(*ctx, s);
    renderer.set_scene(scene, bounds, cam);
    rep.mesh_triangles = renderer.mesh_triangles();
    rep.setup_s = since(t_setup);

    const InstanceLayout layout(scene);
    FrameInstances inst;
    const Rgb bg = s.view == View::lab ? s.lab_background : s.background;
    const double lum = 0.299 * bg.r + 0.587 * bg.g + 0.114 * bg.b;
    const cv::Scalar ink = lum > 128 ? cv::Scalar(40, 40, 40) : cv::Scalar(255, 255, 255);
    const ScaleBar bar = make_scale_bar(cam);
    double warm = 0, png = 0;
    for (std::size_t i = 0; i < ks.size(); ++i) {
        if (frame.index != ks[i]) run.load_frame(ks[i], frame);
        build_instances(scene, layout, frame, s, inst);
        const auto t0 = Clock::now();
        cv::Mat& img = renderer.render(inst, cam);
        if (s.look == Look::photo) apply_photo_look(img, s.lab_background, ks[i] + 1);
        const double dt = since(t0);
        (i == 0 ? rep.first_frame_s : warm) += dt;
        if (s.scale_bar) draw_scale_bar(img, bar, ink, s.view != View::lab);
        if (s.time_label) draw_time_label(img, frame.time_s, ink);
        const std::string path =
            out.directory ? (fs::path(out.path) / frame_name(ks[i])).string() : out.path;
        const auto t1 = Clock::now();
        write_png(path, img);
        png += since(t1);
        rep.images.push_back(path);
        if (s.view == View::lab) {
            LabScale ls = lab_scale(cam);
            ls.R_i_mm = 1000 * scene.R_i_m;
            ls.z_ref_mm = 1000 * scene.z_ref_m;
            ls.source = run_path;
            ls.frame = frame.index;
            ls.time_s = frame.time_s;
            ls.background = s.lab_background;
            const std::string jp = json_path_for(path);
            std::ofstream f(jp);
            f << to_json(ls);
            if (!f) throw InputError("cannot write " + jp);
            rep.sidecars.push_back(jp);
        }
        if (progress) progress(i + 1, ks.size());
    }
    rep.warm_frame_s = ks.size() > 1 ? warm / static_cast<double>(ks.size() - 1) : 0;
    rep.png_write_s = png / static_cast<double>(ks.size());

    if (out.directory && ks.size() > 1 && out.mp4) {
        const std::string ff = find_on_path("ffmpeg");
        if (ff.empty()) {
            rep.note = "ffmpeg is not on PATH: no MP4 written (the PNG frames are complete)";
        } else {
            const std::string mp4 = (fs::path(out.path) / "movie.mp4").string();
            char fps[32];
            std::snprintf(fps, sizeof fps, "%g", out.fps);
            const int rc = run_program({ff, "-y", "-loglevel", "error", "-framerate", fps,
                                        "-start_number", std::to_string(ks.front()), "-i",
                                        (fs::path(out.path) / "frame_%04d.png").string(), "-vf",
                                        "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264",
                                        "-pix_fmt", "yuv420p", "-crf", "18", mp4});
            if (rc == 0)
                rep.mp4 = mp4;
            else
                rep.note = "ffmpeg failed (exit " + std::to_string(rc) + "): no MP4 written";
        }
    }
    return rep;
}

} // namespace pilelab::render

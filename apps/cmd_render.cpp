// SPDX-License-Identifier: MIT
// pilelab render: pictures and time lapses of run files (render/README.md).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <unistd.h>

#include "apps/commands.h"
#include "render/render_job.h"

namespace pilelab::apps {
namespace {

namespace fs = std::filesystem;
namespace rd = pilelab::render;

struct RenderArgs {
    std::string run, frame = "last", cut = "auto", view = "iso", projection = "auto";
    std::string size = "1920x1080", output, colors, background, gl = "osmesa", aa = "edge";
    std::string base = "auto", camera_dir, camera_up, look = "plain";
    double fov_deg = 30, px_per_mm = 0, fps = 10;
    bool no_ao = false, no_shadows = false, no_scale_bar = false, no_time = false, no_mp4 = false;
};

template <class E>
E pick(const std::string& opt, const std::string& v, const std::map<std::string, E>& m) {
    const auto it = m.find(v);
    if (it != m.end()) return it->second;
    std::string keys;
    for (const auto& [k, e] : m) keys += (keys.empty() ? "" : "|") + k;
    throw InputError(opt + " " + v + ": expected one of " + keys);
}

rd::Rgb parse_color(const std::string& opt, std::string c) {
    const std::string orig = c;
    if (!c.empty() && c[0] == '#') c = c.substr(1);
    if (c.size() != 6 || c.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos)
        throw InputError(opt + ": \"" + orig + "\" is not a colour like #d62728");
    const unsigned long v = std::stoul(c, nullptr, 16);
    return {static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>((v >> 8) & 255),
            static_cast<std::uint8_t>(v & 255)};
}

sim::Vec3 parse_vec(const std::string& opt, const std::string& s) {
    std::stringstream in(s);
    sim::Vec3 v;
    char c1 = 0, c2 = 0;
    if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || !in.eof())
        throw InputError(opt + ": \"" + s + "\" is not a vector like 1,-1,0.8");
    return v;
}

rd::FrameSelection parse_frame(const std::string& f) {
    rd::FrameSelection sel;
    if (f == "last") return sel;
    if (f == "all") {
        sel.kind = rd::FrameSelection::Kind::all;
        return sel;
    }
    if (f.empty() || f.find_first_not_of("0123456789") != std::string::npos)
        throw InputError("--frame " + f + ": expected a snapshot index, last or all");
    sel.kind = rd::FrameSelection::Kind::index;
    sel.index = std::stoull(f);
    return sel;
}

void run_render(const RenderArgs& a) {
    rd::RenderSettings s;
    const auto x = a.size.find('x');
    if (x == std::string::npos || a.size.find_first_not_of("0123456789x") != std::string::npos ||
        x == 0 || x + 1 == a.size.size())
        throw InputError("--size " + a.size + ": expected WIDTHxHEIGHT in pixels, e.g. 1920x1080");
    s.width_px = std::stoi(a.size.substr(0, x));
    s.height_px = std::stoi(a.size.substr(x + 1));
    s.view = pick<rd::View>("--view", a.view,
                            {{"iso", rd::View::iso},
                             {"top", rd::View::top},
                             {"side", rd::View::side},
                             {"lab", rd::View::lab},
                             {"custom", rd::View::custom}});
    s.cut = pick<rd::Cut>("--cut", a.cut,
                          {{"auto", rd::Cut::automatic},
                           {"none", rd::Cut::none},
                           {"quarter", rd::Cut::quarter},
                           {"half", rd::Cut::half}});
    s.projection = pick<rd::Projection>("--projection", a.projection,
                                        {{"auto", rd::Projection::automatic},
                                         {"ortho", rd::Projection::orthographic},
                                         {"persp", rd::Projection::perspective}});
    s.antialias = pick<rd::Antialias>("--aa", a.aa,
                                      {{"none", rd::Antialias::none},
                                       {"edge", rd::Antialias::edge},
                                       {"ssaa2", rd::Antialias::ssaa2}});
    s.base_grains = pick<rd::BaseGrains>("--base", a.base,
                                         {{"auto", rd::BaseGrains::automatic},
                                          {"show", rd::BaseGrains::show},
                                          {"hide", rd::BaseGrains::hide}});
    s.look =
        pick<rd::Look>("--look", a.look, {{"plain", rd::Look::plain}, {"photo", rd::Look::photo}});
    s.gl = pick<rd::GlBackend>("--gl", a.gl,
                               {{"osmesa", rd::GlBackend::osmesa}, {"egl", rd::GlBackend::egl}});
    if (!a.colors.empty()) {
        s.species_colors.clear();
        std::stringstream in(a.colors);
        std::string c;
        while (std::getline(in, c, ',')) s.species_colors.push_back(parse_color("--colors", c));
        // species beyond the given colours keep the default palette
        const auto def = rd::default_species_colors();
        for (std::size_t i = s.species_colors.size(); i < def.size(); ++i)
            s.species_colors.push_back(def[i]);
    }
    if (!a.background.empty()) {
        const rd::Rgb bg = parse_color("--background", a.background);
        (s.view == rd::View::lab ? s.lab_background : s.background) = bg;
    }
    if (!a.camera_dir.empty()) s.custom_dir = parse_vec("--camera-dir", a.camera_dir);
    if (!a.camera_up.empty()) s.custom_up = parse_vec("--camera-up", a.camera_up);
    s.fov_y_deg = a.fov_deg;
    s.lab_px_per_mm = a.px_per_mm;
    s.ambient_occlusion = !a.no_ao;
    s.shadows = !a.no_shadows;
    s.scale_bar = !a.no_scale_bar;
    s.time_label = !a.no_time;

    const rd::FrameSelection sel = parse_frame(a.frame);
    rd::OutputTarget out;
    out.mp4 = !a.no_mp4;
    out.fps = a.fps;
    const std::string stem = fs::path(a.run).stem().string();
    if (a.output.empty()) {
        out.directory = sel.kind == rd::FrameSelection::Kind::all;
        out.path = out.directory ? stem + "_frames" : stem + "_" + a.view + ".png";
    } else {
        std::error_code ec;
        out.path = a.output;
        out.directory = a.output.back() == '/' || fs::is_directory(a.output, ec);
    }

    rd::JobReport rep;
    try {
        // on a terminal one line redrawn; in a log a plain line every 10 % of the frames
        const bool tty = ::isatty(2) != 0;
        rep = rd::render_run_file(a.run, sel, out, s, [tty](std::size_t done, std::size_t total) {
            if (total <= 1) return;
            if (tty) {
                std::fprintf(stderr, "\rrendering frame %zu/%zu", done, total);
                if (done == total) std::fprintf(stderr, "\n");
            } else if (done == total || done % std::max<std::size_t>(1, total / 10) == 0) {
                std::fprintf(stderr, "rendering frame %zu/%zu\n", done, total);
            }
        });
    } catch (const rd::InputError& e) {
        throw InputError(e.what());
    }
    std::ostringstream o;
    char b[256];
    std::snprintf(b, sizeof b, "pilelab: rendered %zu frame%s of %s (%dx%d, %s view, cut %s) on %s",
                  rep.images.size(), rep.images.size() == 1 ? "" : "s", a.run.c_str(), s.width_px,
                  s.height_px, rd::to_string(s.view), rd::to_string(rd::resolved(s).cut),
                  rep.gl.renderer.c_str());
    o << b << " via " << a.gl << "\n";
    std::snprintf(b, sizeof b,
                  "  times       setup %.2f s, first frame %.3f s (with shader compilation)",
                  rep.setup_s, rep.first_frame_s);
    o << b;
    if (rep.warm_frame_s > 0) {
        std::snprintf(b, sizeof b, ", later frames %.3f s", rep.warm_frame_s);
        o << b;
    }
    std::snprintf(b, sizeof b, ", PNG write %.3f s/frame\n", rep.png_write_s);
    o << b;
    o << "  written     "
      << (rep.images.size() == 1 ? rep.images.front() : out.path + " (frame_*.png)");
    if (!rep.sidecars.empty())
        o << " + " << (rep.sidecars.size() == 1 ? rep.sidecars.front() : "frame_*.json")
          << " (lab scale)";
    if (!rep.mp4.empty()) o << " + " << rep.mp4;
    o << "\n";
    if (!rep.note.empty()) o << "  note        " << rep.note << "\n";
    std::cout << o.str() << std::flush;
}

} // namespace

void add_render_command(CLI::App& app, Globals& g) {
    auto a = std::make_shared<RenderArgs>();
    CLI::App* c = app.add_subcommand(
        "render",
        "Draw a run file headless (OSMesa or EGL, llvmpipe): a picture of one snapshot, or a time\n"
        "lapse of all of them (numbered PNGs + movie.mp4 when ffmpeg is on PATH).\n"
        "  pilelab render run.h5                         last snapshot, iso view, quarter cut\n"
        "  pilelab render run.h5 --view side --cut half  cross-section\n"
        "  pilelab render run.h5 --view lab -o pile.png  calibrated top view + pile.json\n"
        "  pilelab render run.h5 --view lab --look photo a lab-like photo (still measurable)\n"
        "  pilelab render run.h5 --frame all -o frames/  time lapse, one camera for all frames");
    c->add_option("run", a->run, "run file (.h5) to draw")->required();
    c->add_option("--frame", a->frame, "snapshot index, last or all")->capture_default_str();
    c->add_option("--cut", a->cut,
                  "auto|quarter|half|none: remove grains with x>0 and y>0 (quarter) or y>0 "
                  "(half); auto = quarter for iso/custom, half for side, none for top/lab")
        ->capture_default_str();
    c->add_option("--view", a->view, "iso|top|side|lab|custom")->capture_default_str();
    c->add_option("--look", a->look,
                  "lab view: plain (species colours, plain background) or photo (glass beads and "
                  "sand, textured plate, soft light, sensor noise, every grain framed)")
        ->capture_default_str();
    c->add_option("--projection", a->projection,
                  "auto|ortho|persp (auto: perspective for iso/custom, orthographic otherwise)")
        ->capture_default_str();
    c->add_option("--size", a->size, "image size WIDTHxHEIGHT (px)")->capture_default_str();
    c->add_option("-o,--output", a->output,
                  "a .png file, or a directory (ending in /) for --frame all; default "
                  "<run>_<view>.png or <run>_frames/");
    c->add_option("--colors", a->colors,
                  "species colours in order, e.g. \"#d62728,#ffd700\" (default: red, yellow, "
                  "then tab10)");
    c->add_option("--background", a->background, "background colour, e.g. \"#ffffff\"");
    c->add_option("--gl", a->gl, "osmesa|egl: the headless GL context")->capture_default_str();
    c->add_option("--aa", a->aa,
                  "edge|ssaa2|none: anti-aliasing (edge: a blend across luma edges, FXAA's "
                  "subpixel step; ssaa2: render 2x2 larger and average)")
        ->capture_default_str();
    c->add_option("--base", a->base,
                  "auto|show|hide the fixed rough-base grains (auto hides "
                  "them in the lab view)")
        ->capture_default_str();
    c->add_option("--fov", a->fov_deg, "perspective vertical field of view (deg)")
        ->capture_default_str();
    c->add_option("--camera-dir", a->camera_dir,
                  "custom view: direction from the pile to the camera, e.g. 1,-1,0.8");
    c->add_option("--camera-up", a->camera_up, "custom view: world direction shown up, e.g. 0,0,1");
    c->add_option("--px-per-mm", a->px_per_mm, "lab view scale (px/mm); 0 = fit the pile")
        ->capture_default_str();
    c->add_option("--fps", a->fps, "time-lapse movie frame rate (1/s)")
        ->capture_default_str()
        ->check(finite_in(0.01, 1000));
    c->add_flag("--no-ao", a->no_ao, "no ambient occlusion");
    c->add_flag("--no-shadows", a->no_shadows, "no shadows");
    c->add_flag("--no-scale-bar", a->no_scale_bar, "no scale bar (the lab view always has one)");
    c->add_flag("--no-time", a->no_time, "no time label");
    c->add_flag("--no-mp4", a->no_mp4, "time lapse: PNG frames only");
    c->callback([a, &g] {
        run_render(*a);
        g.exit_code = 0;
    });
}

} // namespace pilelab::apps

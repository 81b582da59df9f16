// SPDX-License-Identifier: MIT
// pilelab_bench_render: frame times of the renderer on synthetic piles (random spheres and random
// Voronoi-like sphero-polyhedra), 1920x1080 by default. Not a test: timings depend on the machine
// and its load. Prints setup, first-frame (shader JIT) and warm frame times and the PNG write time.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <time.h>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "render/camera.h"
#include "render/instances.h"
#include "render/renderer.h"
#include "render/synthetic.h"

namespace rd = pilelab::render;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// CPU time of the whole process, all threads (s): independent of other load on the machine.
double cpu_s() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct Args {
    std::size_t spheres = 50000, polyhedra = 68500;
    int width = 1920, height = 1080, warm = 5;
    rd::GlBackend gl = rd::GlBackend::osmesa;
    std::string png_prefix; // write the images when set
    bool only_spheres = false, only_poly = false;
    bool ao = true, shadows = true, cull = true;
    rd::Antialias aa = rd::Antialias::edge;
};

void usage() {
    std::puts("pilelab_bench_render [--spheres N] [--polyhedra N] [--size WxH] [--warm K]\n"
              "                     [--gl osmesa|egl] [--only spheres|polyhedra] [--png PREFIX]\n"
              "                     [--no-ao] [--no-shadows] [--no-cull] [--aa edge|ssaa2|none]");
}

void bench(const char* name, const rd::SyntheticPile& pile, rd::Cut cut, const Args& a) {
    rd::SceneStatic scene;
    rd::Frame frame;
    auto t = Clock::now();
    rd::make_synthetic_pile(pile, scene, frame);
    const double t_scene = since(t);

    rd::RenderSettings s;
    s.width_px = a.width;
    s.height_px = a.height;
    s.cut = cut;
    s.gl = a.gl;
    s.ambient_occlusion = a.ao;
    s.shadows = a.shadows;
    s.antialias = a.aa;
    s = rd::resolved(s);
    s.validate();
    rd::BoundsAccumulator acc(scene, s.frame_percentile);
    acc.add(frame);
    const rd::SceneBounds b = acc.bounds();
    const rd::Camera cam = rd::frame_camera(s, b);

    t = Clock::now();
    auto ctx = rd::make_gl_context(s.gl);
    const double t_ctx = since(t);
    t = Clock::now();
    rd::Renderer r(*ctx, s);
    r.set_occlusion_culling(a.cull);
    const double t_shaders = since(t);
    t = Clock::now();
    r.set_scene(scene, b, cam);
    const double t_static = since(t);

    const rd::InstanceLayout layout(scene);
    rd::FrameInstances inst;
    t = Clock::now();
    rd::build_instances(scene, layout, frame, s, inst);
    const double t_inst = since(t);
    r.render(inst, cam);
    const double first = r.last_times().total_s;
    std::vector<double> warm, warm_cpu;
    for (int k = 0; k < a.warm; ++k) {
        rd::build_instances(scene, layout, frame, s, inst);
        const double c0 = cpu_s();
        r.render(inst, cam);
        warm_cpu.push_back(cpu_s() - c0);
        warm.push_back(r.last_times().total_s);
    }
    std::sort(warm.begin(), warm.end());
    std::sort(warm_cpu.begin(), warm_cpu.end());
    const double med_cpu = warm_cpu.empty() ? 0 : warm_cpu[warm_cpu.size() / 2];
    const double med = warm.empty() ? 0 : warm[warm.size() / 2];
    const double best = warm.empty() ? 0 : warm.front();
    cv::Mat& img = r.render(inst, cam);
    t = Clock::now();
    const std::string png =
        a.png_prefix.empty() ? "/tmp/pilelab_bench_render.png" : a.png_prefix + "_" + name + ".png";
    cv::imwrite(png, img, {cv::IMWRITE_PNG_COMPRESSION, 1});
    const double t_png = since(t);
    std::printf("%-22s %6zu grains (%zu after the cut; %zu polyhedra not occluded), %5.1f M mesh "
                "triangles\n",
                name, scene.size(), scene.size() - inst.cut_count, r.polyhedra_drawn(),
                static_cast<double>(r.mesh_triangles()) / 1e6);
    std::printf("  scene %.2f s | context %.3f s | shaders %.3f s | static upload %.3f s | "
                "instances %.4f s\n",
                t_scene, t_ctx, t_shaders, t_static, t_inst);
    std::printf("  first frame %.3f s | warm frame median %.3f s, best %.3f s, CPU %.3f s "
                "(all threads) | PNG write %.3f s\n",
                first, med, best, med_cpu, t_png);
}

} // namespace

int main(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; ++i) {
        const std::string k = argv[i];
        auto next = [&]() -> std::string {
            if (i + 1 >= argc) {
                usage();
                std::exit(2);
            }
            return argv[++i];
        };
        if (k == "--spheres")
            a.spheres = std::stoul(next());
        else if (k == "--polyhedra")
            a.polyhedra = std::stoul(next());
        else if (k == "--warm")
            a.warm = std::stoi(next());
        else if (k == "--png")
            a.png_prefix = next();
        else if (k == "--no-ao")
            a.ao = false;
        else if (k == "--no-cull")
            a.cull = false;
        else if (k == "--no-shadows")
            a.shadows = false;
        else if (k == "--aa") {
            const std::string w = next();
            a.aa = w == "none" ? rd::Antialias::none
                               : (w == "ssaa2" ? rd::Antialias::ssaa2 : rd::Antialias::edge);
        } else if (k == "--gl")
            a.gl = next() == "egl" ? rd::GlBackend::egl : rd::GlBackend::osmesa;
        else if (k == "--only") {
            const std::string w = next();
            a.only_spheres = w == "spheres";
            a.only_poly = w == "polyhedra";
        } else if (k == "--size") {
            const std::string v = next();
            const auto x = v.find('x');
            a.width = std::stoi(v.substr(0, x));
            a.height = std::stoi(v.substr(x + 1));
        } else {
            usage();
            return k == "--help" || k == "-h" ? 0 : 2;
        }
    }
    const char* lp = std::getenv("LP_NUM_THREADS");
    std::printf("pilelab_bench_render: %dx%d, %s, LP_NUM_THREADS=%s, AO %s, shadows %s, AA %s\n",
                a.width, a.height, rd::to_string(a.gl), lp ? lp : "(default: all cores)",
                a.ao ? "on" : "off", a.shadows ? "on" : "off",
                a.aa == rd::Antialias::edge ? "edge"
                                            : (a.aa == rd::Antialias::ssaa2 ? "ssaa2" : "none"));
    rd::SyntheticPile sp;
    sp.grains = a.spheres;
    rd::SyntheticPile pp;
    pp.grains = a.polyhedra;
    pp.polyhedra = true;
    if (!a.only_poly) {
        bench("spheres, no cut", sp, rd::Cut::none, a);
        bench("spheres, quarter cut", sp, rd::Cut::quarter, a);
    }
    if (!a.only_spheres) {
        bench("polyhedra, no cut", pp, rd::Cut::none, a);
        bench("polyhedra, quarter cut", pp, rd::Cut::quarter, a);
    }
    return 0;
}

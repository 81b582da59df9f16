// SPDX-License-Identifier: MIT
// pilelab measure-pile | tilt: photos of piles and tilt-test videos -> radii, friction and the
// experiment tables of data/ (vision/README.md). Parsing only; the work is in vision/.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "apps/commands.h"
#include "data/experiment_table.h"
#include "data/json.h"
#include "data/version.h"
#include "vision/batch.h"
#include "vision/pile.h"
#include "vision/tilt.h"

namespace pilelab::apps {
using data::Json;
namespace fs = std::filesystem;
namespace {

std::string num(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

std::string json_strings(const std::vector<std::string>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Json::quote(v[i]);
    return s + "]";
}

/// Runs `f`, turning vision and table errors into InputError (exit code 2).
template <class F>
auto as_input_error(F&& f) {
    try {
        return f();
    } catch (const vision::VisionError& e) {
        throw InputError(e.what());
    } catch (const data::TableError& e) {
        throw InputError(e.what());
    }
}

std::string source_tag(const char* command) {
    return std::string("pilelab ") + pilelab::version() + " " + command;
}

// ---------------------------------------------------------------- measure-pile

struct PileOpts {
    std::vector<std::string> photos;
    std::string manifest;
    double px_per_mm = 0;
    std::string marker, checkerboard, tube_points, known_length, scale_json, center, before;
    double R_i_mm = 0, H_i_mm = 0;
    std::string material, base_material = "unspecified", method = "lda";
    double grain_mm = 2.0, max_radius_mm = 250, view_px_per_mm = 8.0;
    bool json = false, skip_failed = false, allow_cut = false;
    std::vector<std::string> outputs;
    std::string annotate;
};

vision::PileSettings settings_from(const PileOpts& o) {
    vision::PileSettings s;
    s.R_i_mm = o.R_i_mm;
    s.H_i_mm = o.H_i_mm;
    int scales = 0;
    if (o.px_per_mm > 0) {
        s.scale.kind = vision::ScaleSpec::Kind::px_per_mm;
        s.scale.px_per_mm = o.px_per_mm;
        ++scales;
    }
    if (!o.marker.empty()) s.scale = vision::parse_marker_option(o.marker), ++scales;
    if (!o.checkerboard.empty())
        s.scale = vision::parse_checkerboard_option(o.checkerboard), ++scales;
    if (!o.known_length.empty())
        s.scale = vision::parse_length_option(o.known_length, false, 0), ++scales;
    if (!o.tube_points.empty())
        s.scale =
            vision::parse_length_option(o.tube_points, true, o.R_i_mm > 0 ? 2 * o.R_i_mm : 46.0),
        ++scales;
    if (!o.scale_json.empty()) s.sidecar = o.scale_json, ++scales;
    if (scales > 1)
        throw InputError("give one scale option (--px-per-mm, --marker, --checkerboard, "
                         "--known-length, --tube-points or --scale-json)");
    if (!o.center.empty()) s.center_px = vision::parse_point_option(o.center, "--center");
    s.before_photo = o.before;
    s.segment.method = vision::parse_segment_method(o.method);
    s.segment.grain_mm = o.grain_mm;
    s.max_radius_mm = o.max_radius_mm;
    s.view_px_per_mm = o.view_px_per_mm;
    s.allow_cut = o.allow_cut;
    return s;
}

std::string pile_json(const vision::PileMeasurement& m) {
    Json j;
    j.str("photo", m.photo);
    j.nums("radii_mm", std::vector<double>(m.radii_mm.begin(), m.radii_mm.end()));
    j.num("R_inf_mm", m.R_inf_mm);
    j.num("spread_mm", m.spread_mm);
    if (m.R_i_mm > 0) j.num("Rr", m.Rr), j.num("R_i_mm", m.R_i_mm);
    if (m.H_i_mm > 0) j.num("H_i_mm", m.H_i_mm);
    j.num("px_per_mm", m.px_per_mm);
    j.nums("center_px", {m.center_px.x, m.center_px.y});
    j.str("center_source", m.center_source);
    j.str("scale_source", m.scale_source);
    j.num("area_mm2", m.area_mm2);
    j.str("segmentation", m.segmentation);
    j.nums("confidence", std::vector<double>(m.confidence.begin(), m.confidence.end()));
    j.nums("edge_contrast", std::vector<double>(m.edge_contrast.begin(), m.edge_contrast.end()));
    j.nums("unreliable_directions",
           std::vector<double>(m.unreliable_directions.begin(), m.unreliable_directions.end()));
    j.nums("see_through", std::vector<double>(m.see_through.begin(), m.see_through.end()));
    j.boolean("translucent_edge", m.translucent_edge);
    j.nums("rim_directions", std::vector<double>(m.rim_directions.begin(), m.rim_directions.end()));
    if (m.rim_px_per_mm > 0) j.num("rim_px_per_mm", m.rim_px_per_mm);
    j.nums("cut_directions", std::vector<double>(m.cut_directions.begin(), m.cut_directions.end()));
    j.raw("cut_reason", json_strings(m.cut_reason));
    j.boolean("touches_border", m.touches_border);
    j.raw("warnings", json_strings(m.warnings));
    return j.text();
}

void print_pile(const vision::PileMeasurement& m) {
    std::string s = m.photo + ": R_inf = " + num("%.1f", m.R_inf_mm) + " mm (sd " +
                    num("%.1f", m.spread_mm) + " mm over 8 directions)";
    if (m.R_i_mm > 0) s += ", Rr = (R_inf - R_i)/R_i = " + num("%.3f", m.Rr);
    s += "\n  r_k (mm; k = 0..7 at 45k deg counter-clockwise from +x):";
    for (double r : m.radii_mm) s += " " + (std::isfinite(r) ? num("%.1f", r) : "cut");
    s += "\n  confidence:";
    for (double c : m.confidence) s += " " + num("%.2f", c);
    if (!m.rim_directions.empty()) {
        s += "\n  edge from the beads' rims (" + num("%.1f", m.rim_px_per_mm) + " px/mm):";
        for (int k : m.rim_directions) s += " r" + std::to_string(k);
    }
    if (!m.unreliable_directions.empty()) {
        s += "\n  UNRELIABLE (confidence < 0.3):";
        for (int k : m.unreliable_directions) s += " r" + std::to_string(k);
        if (m.translucent_edge) s += " (the edge shows the table through it: see the warning)";
    }
    s += "\n  axis " + num("%.1f", m.center_px.x) + "," + num("%.1f", m.center_px.y) + " px (" +
         m.center_source + (m.center_source == "centroid" ? ": a weaker estimate" : "") + "), " +
         "scale " + num("%.3f", m.px_per_mm) + " px/mm (" + m.scale_source + "), " +
         m.segmentation + "\n";
    for (const auto& w : m.warnings) s += "  warning: " + w + "\n";
    std::cout << s;
}

struct Job {
    std::string photo, id, material, base_material;
    double fraction_1 = 1;
    vision::PileSettings settings;
};

std::string annotate_path(const PileOpts& o, const std::string& photo, bool many) {
    if (!many) return o.annotate;
    fs::create_directories(o.annotate);
    return (fs::path(o.annotate) / (fs::path(photo).stem().string() + "_annotated.png")).string();
}

int measure_pile(const PileOpts& o) {
    std::vector<Job> jobs;
    const bool want_table = !o.outputs.empty();
    if (!o.manifest.empty()) {
        if (!o.photos.empty()) throw InputError("give photos or --manifest, not both");
        for (const auto& r : vision::read_manifest(o.manifest, settings_from(o), o.base_material))
            jobs.push_back({r.photo, r.id, r.material, r.base_material, r.fraction_1, r.settings});
    } else {
        if (o.photos.empty())
            throw InputError("measure-pile: give one or more photos (or --manifest)");
        const vision::PileSettings s = settings_from(o);
        std::string material;
        double f1 = 1;
        if (want_table) {
            if (o.material.empty() || !(o.R_i_mm > 0) || !(o.H_i_mm > 0))
                throw InputError("-o writes an experiment table (data/README.md), which needs "
                                 "--material, --R-i and --H-i; or use --json");
            vision::parse_material(o.material, &material, &f1);
        }
        for (const auto& p : o.photos)
            jobs.push_back({p, fs::path(p).stem().string(), material, o.base_material, f1, s});
    }
    const bool many = jobs.size() > 1;
    std::vector<vision::PileMeasurement> done;
    std::vector<data::RunoutRow> rows;
    int failed = 0;
    for (const auto& job : jobs) {
        try {
            const vision::Photo photo = vision::load_photo(job.photo);
            vision::PileMeasurement m;
            try {
                m = vision::measure_pile(photo, job.settings);
            } catch (const vision::PileFailure& f) {
                // the overlay of a failure shows what was found and why it stopped
                if (!o.annotate.empty()) {
                    const std::string out = annotate_path(o, job.photo, many);
                    if (cv::imwrite(out, vision::annotate(photo, f.partial)))
                        std::fprintf(stderr, "pilelab: %s: the overlay of the failure is %s\n",
                                     job.photo.c_str(), out.c_str());
                }
                throw;
            }
            if (!o.annotate.empty()) {
                const std::string out = annotate_path(o, job.photo, many);
                if (!cv::imwrite(out, vision::annotate(photo, m)))
                    throw vision::VisionError(out + ": cannot write the annotated image");
            }
            if (want_table)
                rows.push_back(vision::to_runout_row(m, job.id, job.material, job.fraction_1,
                                                     job.base_material,
                                                     source_tag("measure-pile")));
            done.push_back(std::move(m));
        } catch (const vision::VisionError& e) {
            if (!many) throw; // one photo: its problem is the error
            std::fprintf(stderr, "pilelab: %s\n", e.what());
            ++failed;
        } catch (const cv::Exception& e) {
            const std::string msg = job.photo + ": OpenCV error: " + e.what();
            if (!many) throw vision::VisionError(msg);
            std::fprintf(stderr, "pilelab: %s\n", msg.c_str());
            ++failed;
        }
    }
    if (failed > 0 && !o.skip_failed)
        throw InputError(std::to_string(failed) + " of " + std::to_string(jobs.size()) +
                         " photos could not be measured (see above); nothing was written "
                         "(--skip-failed keeps the others)");
    if (failed > 0)
        std::fprintf(stderr, "pilelab: skipped %d of %zu photos\n", failed, jobs.size());
    if (o.json) {
        if (done.size() == 1 && !many) {
            std::cout << pile_json(done[0]) << "\n";
        } else {
            std::cout << "[\n";
            for (std::size_t i = 0; i < done.size(); ++i)
                std::cout << pile_json(done[i]) << (i + 1 < done.size() ? ",\n" : "\n");
            std::cout << "]\n";
        }
    } else {
        for (const auto& m : done) print_pile(m);
    }
    for (const auto& out : o.outputs) {
        data::write_runout_table(out, rows);
        if (!o.json) std::cout << "written " << out << " (" << rows.size() << " rows)\n";
    }
    return 0;
}

// ---------------------------------------------------------------- tilt

struct TiltOpts {
    std::vector<std::string> inputs;
    double fps = 0, offset_deg = 0, threshold_px = 1.5, angle_log_offset_s = 0;
    int hold = 3;
    std::string cart, material, base_material, id, angle_log;
    bool json = false;
    std::vector<std::string> outputs;
};

std::string trial_json(const vision::TiltTrial& t) {
    Json j;
    j.str("source", t.source);
    j.str("kind", t.kind);
    j.num("theta_s_deg", t.theta_s_deg);
    j.num("mu", t.mu);
    if (t.kind == "video") {
        j.num("theta_threshold_deg", t.theta_threshold_deg);
        j.num("onset_time_s", t.onset_time_s);
        j.num("onset_frame", t.onset_frame);
        j.num("frames", t.frames);
        j.num("fps", t.fps);
        j.num("noise_px", t.noise_px);
        j.str("angle_source", t.angle_source);
        j.num("theta_video_deg", t.theta_video_deg);
    }
    j.raw("warnings", json_strings(t.warnings));
    return j.text();
}

int tilt(const TiltOpts& o) {
    if (o.inputs.empty())
        throw InputError("tilt: give a video, a folder of frames or a CSV of readings");
    vision::TiltSettings s;
    s.fps = o.fps;
    s.protractor_offset_deg = o.offset_deg;
    s.threshold_px = o.threshold_px;
    s.hold_frames = o.hold;
    s.angle_log = o.angle_log;
    s.angle_log_offset_s = o.angle_log_offset_s;
    if (!o.cart.empty()) {
        std::vector<double> v;
        std::string item;
        std::stringstream ss(o.cart);
        while (std::getline(ss, item, ',')) v.push_back(std::atof(item.c_str()));
        if (v.size() != 4) throw InputError("--cart: expected X,Y,W,H in pixels");
        s.cart_box = cv::Rect(static_cast<int>(v[0]), static_cast<int>(v[1]),
                              static_cast<int>(v[2]), static_cast<int>(v[3]));
    }
    std::vector<vision::TiltTrial> trials;
    for (const auto& in : o.inputs) {
        std::string ext = fs::path(in).extension().string();
        for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (ext == ".csv" || ext == ".txt") {
            for (auto& t : vision::read_protractor_readings(in, s)) trials.push_back(std::move(t));
        } else {
            trials.push_back(vision::analyse_tilt(in, s));
        }
    }
    const vision::TiltSummary sum = vision::summarize(trials);
    if (o.json) {
        Json j;
        if (trials.size() == 1) {
            j.num("theta_s_deg", trials[0].theta_s_deg);
            j.num("mu", trials[0].mu);
        }
        j.num("n", sum.n);
        j.num("mean_theta_s_deg", sum.mean_theta_s_deg);
        j.num("sd_theta_s_deg", sum.sd_theta_s_deg);
        j.num("mean_mu", sum.mean_mu);
        j.num("sd_mu", sum.sd_mu);
        std::string arr = "[";
        for (std::size_t i = 0; i < trials.size(); ++i)
            arr += (i ? ", " : "") + trial_json(trials[i]);
        j.raw("trials", arr + "]");
        std::cout << j.text() << "\n";
    } else {
        for (const auto& t : trials) {
            std::cout << t.source << ": theta_s = " << num("%.2f", t.theta_s_deg)
                      << " deg, mu = tan(theta_s) = " << num("%.3f", t.mu);
            if (t.kind == "video")
                std::cout << " (slide extrapolated back to frame " << num("%.2f", t.onset_frame)
                          << ", t = " << num("%.3f", t.onset_time_s) << " s; the " << o.threshold_px
                          << " px threshold fired at " << num("%.2f", t.theta_threshold_deg)
                          << " deg, an upper bound)";
            std::cout << "\n";
            for (const auto& w : t.warnings) std::cout << "  warning: " << w << "\n";
        }
        if (trials.size() > 1)
            std::cout << "n = " << sum.n << ": theta_s = " << num("%.2f", sum.mean_theta_s_deg)
                      << " +- " << num("%.2f", sum.sd_theta_s_deg)
                      << " deg, mu = " << num("%.3f", sum.mean_mu) << " +- "
                      << num("%.3f", sum.sd_mu) << " (mean +- sample sd)\n";
    }
    if (!o.outputs.empty()) {
        if (o.material.empty() || o.base_material.empty())
            throw InputError("-o writes a tilt table (data/README.md), which needs --material and "
                             "--base-material");
        data::TiltRow r;
        r.id = o.id.empty() ? o.material + "_on_" + o.base_material : o.id;
        r.material = o.material;
        r.base_material = o.base_material;
        r.n_trials = sum.n;
        r.theta_s_deg_mean = sum.mean_theta_s_deg;
        r.theta_s_deg_sd = sum.sd_theta_s_deg;
        r.mu_mean = sum.mean_mu;
        r.mu_sd = sum.sd_mu;
        r.source = source_tag("tilt");
        for (const auto& out : o.outputs) {
            data::write_tilt_table(out, {r});
            if (!o.json) std::cout << "written " << out << "\n";
        }
    }
    return 0;
}

} // namespace

void add_vision_commands(CLI::App& app, Globals& g) {
    auto* mp = app.add_subcommand(
        "measure-pile",
        "Final radius of a pile from a photo: eight radii from the tube axis (every 45 deg,\n"
        "counter-clockwise from the photo's +x axis), their mean R_inf and sd, Rr = (R_inf - "
        "R_i)/R_i.\n"
        "  pilelab measure-pile pile.jpg --marker 7:40 --before tube.jpg --R-i 23 --json\n"
        "  pilelab measure-pile --manifest manifest.csv -o experiments.csv -o experiments.h5\n"
        "Scale: a printed ArUco marker (DICT_4X4_50) or checkerboard on the table (perspective\n"
        "corrected), a known length or resolution, or a renderer sidecar. Axis: --center,\n"
        "--before, --tube-points, the sidecar, or else the deposit centroid (flagged as weaker).\n"
        "Several photos: --json prints a JSON array. Details: vision/README.md.");
    auto o = std::make_shared<PileOpts>();
    mp->add_option("photos", o->photos, "photos of piles");
    mp->add_option("--manifest", o->manifest,
                   "CSV: photo, material, R_i_mm, H_i_mm [, id, base_material, marker, ...]");
    mp->add_option("--px-per-mm", o->px_per_mm,
                   "resolution of a photo taken straight from above (px/mm)")
        ->check(CLI::Validator(
            [](std::string& v) {
                char* end = nullptr;
                const double x = std::strtod(v.c_str(), &end);
                if (end == v.c_str() || *end != '\0' || !std::isfinite(x) || !(x > 0))
                    return "the resolution must be a positive number of px per mm, got " + v;
                return std::string();
            },
            "PX_PER_MM"));
    mp->add_option("--marker", o->marker,
                   "ID:SIZE_MM of a printed DICT_4X4_50 marker on the table");
    mp->add_option("--checkerboard", o->checkerboard,
                   "COLSxROWS:SQUARE_MM (inner corners) on the table");
    mp->add_option("--tube-points", o->tube_points,
                   "X1,Y1,X2,Y2: ends of a tube diameter in px (2 R_i, default 46 mm, apart); "
                   "their midpoint is the axis");
    mp->add_option("--known-length", o->known_length,
                   "X1,Y1,X2,Y2:MM two points a known distance apart");
    mp->add_option("--scale-json", o->scale_json,
                   "sidecar of a rendered pile (px_per_mm, center_px)");
    mp->add_option("--center", o->center, "X,Y: the tube axis in the photo (px)");
    mp->add_option("--before", o->before, "photo of the filled tube before the lift (same camera)");
    mp->add_option("--R-i", o->R_i_mm, "tube radius (mm)");
    mp->add_option("--H-i", o->H_i_mm, "initial column height (mm)");
    mp->add_option("--material", o->material,
                   "for -o: glass, sand, a glass:sand ratio (1:1) or the glass fraction");
    mp->add_option("--base-material", o->base_material, "for -o: what the pile lies on")
        ->capture_default_str();
    mp->add_option("--method", o->method, "segmentation: lda (default), flat or otsu (baselines)")
        ->capture_default_str();
    mp->add_option("--grain-mm", o->grain_mm, "typical grain diameter (mm)")->capture_default_str();
    mp->add_option("--max-radius", o->max_radius_mm, "search this far from the axis (mm)")
        ->capture_default_str();
    mp->add_option("--view-px-per-mm", o->view_px_per_mm,
                   "resolution of the rectified top view (px/mm)")
        ->capture_default_str();
    mp->add_flag("--json", o->json, "print JSON (one object; an array for several photos)");
    mp->add_option("-o,--output", o->outputs,
                   "write the run-out experiment table (.csv or .h5); may be repeated")
        ->allow_extra_args(false);
    mp->add_option("--annotate", o->annotate,
                   "write the photo with outline and radii (PNG); a folder for several photos");
    mp->add_flag("--skip-failed", o->skip_failed, "keep going past photos that cannot be measured");
    mp->add_flag("--allow-cut", o->allow_cut,
                 "measure a pile the picture cuts along its whole directions only (the cut ones "
                 "are null, listed in cut_directions); default: refuse it");
    mp->callback([&g, o] { g.exit_code = as_input_error([&] { return measure_pile(*o); }); });

    auto* tl = app.add_subcommand(
        "tilt",
        "Sliding angle theta_s and mu = tan(theta_s) from a tilt test: a side-view video (or a\n"
        "folder of frames) of a cart on a plate being raised, or a CSV of protractor readings.\n"
        "The onset is the sliding motion extrapolated back to its start; the angle where the\n"
        "displacement first exceeds a threshold is reported as an upper bound.\n"
        "  pilelab tilt trial1.avi trial2.avi trial3.avi --json\n"
        "  pilelab tilt readings.csv -o tilt.csv --material glass --base-material PMMA");
    auto t = std::make_shared<TiltOpts>();
    tl->add_option("inputs", t->inputs,
                   "videos, folders of frames, or CSV readings (trial,theta_s_deg)");
    tl->add_option("--fps", t->fps, "frame rate (1/s); default: the video's (a folder: 1)");
    tl->add_option("--protractor-offset", t->offset_deg, "subtracted from every angle (deg)");
    tl->add_option("--threshold-px", t->threshold_px, "threshold onset: displacement (px)")
        ->capture_default_str();
    tl->add_option("--hold-frames", t->hold, "... held for this many frames")
        ->capture_default_str();
    tl->add_option("--cart", t->cart, "X,Y,W,H: the cart in the first frame (px); default: found");
    tl->add_option("--angle-log", t->angle_log,
                   "CSV of (time s, angle deg) from an inclinometer on the plate (a phone): "
                   "theta_s is its angle at the video's onset time");
    tl->add_option("--angle-log-offset", t->angle_log_offset_s,
                   "the angle log's time at the video's first frame (s)")
        ->capture_default_str();
    tl->add_flag("--json", t->json, "print one JSON object");
    tl->add_option("-o,--output", t->outputs,
                   "write a tilt experiment table (.csv or .h5); may be repeated")
        ->allow_extra_args(false);
    tl->add_option("--material", t->material,
                   "for -o: grain of the cart's feet (glass, sand, mixture)");
    tl->add_option("--base-material", t->base_material, "for -o: the plate");
    tl->add_option("--id", t->id, "for -o: row id (default MATERIAL_on_BASE)");
    tl->callback([&g, t] { g.exit_code = as_input_error([&] { return tilt(*t); }); });
}

} // namespace pilelab::apps

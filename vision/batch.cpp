// SPDX-License-Identifier: MIT
// Manifests, option strings and table rows (see batch.h).
#include "vision/batch.h"

#include <cmath>
#include <filesystem>
#include <sstream>

namespace pilelab::vision {
namespace {

double to_number(const std::string& s, const std::string& what) {
    try {
        std::size_t used = 0;
        const double v = std::stod(s, &used);
        while (used < s.size() && std::isspace(static_cast<unsigned char>(s[used]))) ++used;
        if (used != s.size() || !std::isfinite(v)) throw std::invalid_argument(s);
        return v;
    } catch (const std::logic_error&) {
        throw VisionError(what + ": \"" + s + "\" is not a number");
    }
}

std::vector<double> numbers(const std::string& s, char sep, const std::string& what) {
    std::vector<double> v;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, sep)) v.push_back(to_number(item, what));
    return v;
}

std::string trim(const std::string& s) {
    const auto a = s.find_first_not_of(" \t");
    if (a == std::string::npos) return "";
    return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

} // namespace

ScaleSpec parse_marker_option(const std::string& text) {
    const auto c = text.find(':');
    if (c == std::string::npos)
        throw VisionError("--marker: expected ID:SIZE_MM, e.g. 3:40 (got \"" + text + "\")");
    ScaleSpec s;
    s.kind = ScaleSpec::Kind::marker;
    const double id = to_number(text.substr(0, c), "--marker id");
    if (id != std::floor(id)) throw VisionError("--marker: the id must be an integer");
    s.marker_id = static_cast<int>(id);
    s.marker_mm = to_number(text.substr(c + 1), "--marker size");
    s.validate();
    return s;
}

ScaleSpec parse_checkerboard_option(const std::string& text) {
    const auto x = text.find('x'), c = text.find(':');
    if (x == std::string::npos || c == std::string::npos || c < x)
        throw VisionError(
            "--checkerboard: expected COLSxROWS:SQUARE_MM (inner corners), e.g. 7x5:20 (got \"" +
            text + "\")");
    ScaleSpec s;
    s.kind = ScaleSpec::Kind::checkerboard;
    s.board_cols = static_cast<int>(to_number(text.substr(0, x), "--checkerboard columns"));
    s.board_rows =
        static_cast<int>(to_number(text.substr(x + 1, c - x - 1), "--checkerboard rows"));
    s.square_mm = to_number(text.substr(c + 1), "--checkerboard square size");
    s.validate();
    return s;
}

ScaleSpec parse_length_option(const std::string& text, bool tube_points, double diameter_mm) {
    const std::string opt = tube_points ? "--tube-points" : "--known-length";
    ScaleSpec s;
    s.kind = ScaleSpec::Kind::known_length;
    s.tube_points = tube_points;
    std::string pts = text;
    if (tube_points) {
        s.length_mm = diameter_mm;
    } else {
        const auto c = text.rfind(':');
        if (c == std::string::npos)
            throw VisionError(opt + ": expected X1,Y1,X2,Y2:MM (got \"" + text + "\")");
        pts = text.substr(0, c);
        s.length_mm = to_number(text.substr(c + 1), opt + " length");
    }
    const auto v = numbers(pts, ',', opt);
    if (v.size() != 4)
        throw VisionError(opt + ": expected four pixel coordinates X1,Y1,X2,Y2 (got \"" + pts +
                          "\")");
    s.p1 = {v[0], v[1]};
    s.p2 = {v[2], v[3]};
    s.validate();
    return s;
}

cv::Point2d parse_point_option(const std::string& text, const std::string& option) {
    const auto v = numbers(text, ',', option);
    if (v.size() != 2)
        throw VisionError(option + ": expected X,Y in pixels (got \"" + text + "\")");
    return {v[0], v[1]};
}

void parse_material(const std::string& raw, std::string* material, double* fraction_1) {
    const std::string t = trim(raw);
    if (t == "glass") {
        *material = "glass", *fraction_1 = 1;
        return;
    }
    if (t == "sand") {
        *material = "sand", *fraction_1 = 0;
        return;
    }
    double f = -1;
    std::string ratio = t;
    if (t.rfind("glass:sand=", 0) == 0) ratio = t.substr(11);
    if (t.rfind("mixture:", 0) == 0) {
        f = to_number(t.substr(8), "material");
    } else if (ratio.find(':') != std::string::npos) {
        const auto c = ratio.find(':');
        const double a = to_number(ratio.substr(0, c), "material ratio"),
                     b = to_number(ratio.substr(c + 1), "material ratio");
        if (a < 0 || b < 0 || a + b <= 0) throw VisionError("material: bad ratio \"" + t + "\"");
        f = a / (a + b);
    } else {
        try {
            f = to_number(t, "material");
        } catch (const VisionError&) {
            throw VisionError(
                "material: unknown \"" + t +
                "\" (glass, sand, a glass:sand ratio such as 1:1, or the glass fraction 0..1)");
        }
    }
    if (!(f >= 0 && f <= 1))
        throw VisionError("material: the glass fraction must be within [0, 1] (\"" + t + "\")");
    *fraction_1 = f;
    *material = f == 1 ? "glass" : f == 0 ? "sand" : "mixture";
}

std::vector<ManifestRow> read_manifest(const std::string& path, const PileSettings& defaults,
                                       const std::string& default_base_material) {
    namespace fs = std::filesystem;
    data::CsvTable t;
    try {
        t = data::read_csv(path);
    } catch (const data::TableError& e) {
        throw VisionError(e.what());
    }
    static const std::vector<std::string> known = {
        "photo",       "material",      "R_i_mm",    "H_i_mm", "R_i_m",        "H_i_m",
        "id",          "base_material", "px_per_mm", "marker", "checkerboard", "known_length",
        "tube_points", "scale_json",    "center",    "before"};
    for (const auto& h : t.header)
        if (std::find(known.begin(), known.end(), h) == known.end())
            throw VisionError(path + ": unknown column \"" + h +
                              "\" (see vision/README.md, Batch mode)");
    for (const char* need : {"photo", "material"})
        if (t.column(need) < 0) throw VisionError(path + ": missing column " + std::string(need));
    if (t.column("R_i_mm") < 0 && t.column("R_i_m") < 0)
        throw VisionError(path + ": missing column R_i_mm (tube radius, mm)");
    if (t.column("H_i_mm") < 0 && t.column("H_i_m") < 0)
        throw VisionError(path + ": missing column H_i_mm (column height, mm)");
    const fs::path dir = fs::path(path).parent_path();
    auto resolve = [&](const std::string& p) {
        const fs::path q(p);
        return (q.is_absolute() || dir.empty() ? q : dir / q).string();
    };
    std::vector<ManifestRow> out;
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
        const auto& r = t.rows[i];
        ManifestRow m;
        m.line = t.lines[i];
        std::string col;
        auto cell = [&](const std::string& name) {
            const int c = t.column(name);
            col = name;
            return c < 0 ? std::string() : trim(r[static_cast<std::size_t>(c)]);
        };
        try {
            m.settings = defaults;
            PileSettings& s = m.settings;
            const std::string photo = cell("photo");
            if (photo.empty()) throw VisionError("missing value");
            m.photo = resolve(photo);
            parse_material(cell("material"), &m.material, &m.fraction_1);
            std::string v;
            if (!(v = cell("R_i_mm")).empty()) s.R_i_mm = to_number(v, "R_i_mm");
            if (!(v = cell("R_i_m")).empty()) s.R_i_mm = 1000 * to_number(v, "R_i_m");
            if (!(v = cell("H_i_mm")).empty()) s.H_i_mm = to_number(v, "H_i_mm");
            if (!(v = cell("H_i_m")).empty()) s.H_i_mm = 1000 * to_number(v, "H_i_m");
            col = "R_i_mm";
            if (!(s.R_i_mm > 0)) throw VisionError("tube radius missing or not > 0");
            col = "H_i_mm";
            if (!(s.H_i_mm > 0)) throw VisionError("column height missing or not > 0");
            m.id = cell("id");
            if (m.id.empty()) m.id = fs::path(photo).stem().string();
            m.base_material = cell("base_material");
            if (m.base_material.empty()) m.base_material = default_base_material;
            // per-row scale (replaces the default scale) and axis
            int scales = 0;
            auto set_scale = [&](const ScaleSpec& sc) {
                s.scale = sc;
                s.sidecar.clear();
                ++scales;
            };
            if (!(v = cell("px_per_mm")).empty()) {
                ScaleSpec sc;
                sc.kind = ScaleSpec::Kind::px_per_mm;
                sc.px_per_mm = to_number(v, "px_per_mm");
                set_scale(sc);
            }
            if (!(v = cell("marker")).empty()) set_scale(parse_marker_option(v));
            if (!(v = cell("checkerboard")).empty()) set_scale(parse_checkerboard_option(v));
            if (!(v = cell("known_length")).empty()) set_scale(parse_length_option(v, false, 0));
            if (!(v = cell("tube_points")).empty())
                set_scale(parse_length_option(v, true, 2 * s.R_i_mm));
            if (!(v = cell("scale_json")).empty()) {
                s.scale = ScaleSpec{};
                s.sidecar = resolve(v);
                ++scales;
            }
            if (scales > 1)
                throw VisionError("give one scale per row (px_per_mm, marker, checkerboard, "
                                  "known_length, tube_points or scale_json)");
            if (!(v = cell("center")).empty()) s.center_px = parse_point_option(v, "center");
            if (!(v = cell("before")).empty()) s.before_photo = resolve(v);
            s.validate();
        } catch (const VisionError& e) {
            throw VisionError(path + ": line " + std::to_string(m.line) + ", column " + col + ": " +
                              e.what());
        }
        out.push_back(std::move(m));
    }
    if (out.empty()) throw VisionError(path + ": the manifest lists no photos");
    return out;
}

data::RunoutRow to_runout_row(const PileMeasurement& m, const std::string& id,
                              const std::string& material, double fraction_1,
                              const std::string& base_material, const std::string& source) {
    if (!m.cut_directions.empty())
        throw VisionError(m.photo + ": " + std::to_string(m.cut_directions.size()) +
                          " of the eight directions are cut by the picture: not written to an "
                          "experiment table (which needs all eight radii)");
    data::RunoutRow r;
    r.id = id;
    r.material = material;
    r.fraction_1 = fraction_1;
    r.base_material = base_material;
    r.R_i_m = m.R_i_mm / 1000;
    r.H_i_m = m.H_i_mm / 1000;
    r.R_inf_m = m.R_inf_mm / 1000;
    r.R_inf_sd_m = m.spread_mm / 1000;
    for (std::size_t k = 0; k < 8; ++k) r.r_m[k] = m.radii_mm[k] / 1000;
    r.px_per_mm = m.px_per_mm;
    r.center_source = m.center_source;
    r.photo = m.photo;
    r.source = source;
    return r;
}

} // namespace pilelab::vision

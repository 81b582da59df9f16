// SPDX-License-Identifier: MIT
// Plane maps from markers, checkerboards and known lengths (see plane_map.h).
#include "vision/plane_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "vision/aruco_adapter.h"

namespace pilelab::vision {
namespace {

cv::Point2d apply(const cv::Matx33d& H, cv::Point2d p) {
    const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1.0);
    return {v[0] / v[2], v[1] / v[2]};
}

std::string num(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

/// Grey copy of the full-resolution image inside `roi` (clipped to the image).
cv::Mat gray_roi(const cv::Mat& bgr, cv::Rect& roi) {
    roi &= cv::Rect(0, 0, bgr.cols, bgr.rows);
    cv::Mat g;
    cv::cvtColor(bgr(roi), g, cv::COLOR_BGR2GRAY);
    return g;
}

/// Moves each side of a dark quadrilateral onto its edge: samples the intensity profile across
/// the side at many points, takes the gradient maximum (sub-pixel), fits a line per side and
/// intersects neighbours. Under symmetric blur a step edge keeps its place at the gradient
/// maximum, so this is more accurate than corner-window refinement on blurred photos.
std::array<cv::Point2d, 4> refine_quad_edges(const cv::Mat& gray, std::array<cv::Point2d, 4> q,
                                             double reach_px) {
    std::array<cv::Vec4f, 4> lines;
    for (int s = 0; s < 4; ++s) {
        const cv::Point2d a = q[static_cast<std::size_t>(s)];
        const cv::Point2d b = q[static_cast<std::size_t>((s + 1) % 4)];
        const double len = cv::norm(b - a);
        if (len < 8) return q;
        const cv::Point2d d = (b - a) / len, n(-d.y, d.x);
        std::vector<cv::Point2f> pts;
        const int samples = std::clamp(static_cast<int>(len / 1.5), 8, 400);
        const double step = 0.25;
        const int m = static_cast<int>(reach_px / step);
        std::vector<double> prof(static_cast<std::size_t>(2 * m + 1));
        for (int i = 0; i < samples; ++i) {
            const double t = 0.15 + 0.7 * i / (samples - 1.0);
            const cv::Point2d p = a + t * (b - a);
            for (int j = -m; j <= m; ++j)
                prof[static_cast<std::size_t>(j + m)] =
                    sample_bilinear(gray, p.x + j * step * n.x, p.y + j * step * n.y);
            // the edge: where the profile crosses the mean of its two ends' levels, nearest to
            // the steepest point (robust to the flat gradient of a pixel-aligned edge)
            const int tail = std::max(2, m / 3);
            double lo = 0, hi = 0;
            for (int j = 0; j < tail; ++j) {
                lo += prof[static_cast<std::size_t>(j)];
                hi += prof[static_cast<std::size_t>(2 * m - j)];
            }
            const double level = 0.5 * (lo + hi) / tail;
            if (std::abs(hi - lo) / tail < 20) continue; // no clear edge here (glare, occlusion)
            int best = -1;
            double gbest = 0;
            for (int j = 1; j + 1 < 2 * m + 1; ++j) {
                const double g = std::abs(prof[static_cast<std::size_t>(j + 1)] -
                                          prof[static_cast<std::size_t>(j - 1)]);
                if (g > gbest) {
                    gbest = g;
                    best = j;
                }
            }
            if (best < 1) continue;
            double o = std::numeric_limits<double>::quiet_NaN();
            for (int r = 0; r < m && std::isnan(o); ++r)
                for (int j : {best - r, best + r - 1}) {
                    if (j < 0 || j + 1 > 2 * m) continue;
                    const double a0 = prof[static_cast<std::size_t>(j)] - level;
                    const double a1 = prof[static_cast<std::size_t>(j + 1)] - level;
                    if ((a0 <= 0) != (a1 <= 0)) {
                        o = (j - m + a0 / (a0 - a1)) * step;
                        break;
                    }
                }
            if (std::isnan(o)) continue;
            pts.emplace_back(static_cast<float>(p.x + o * n.x), static_cast<float>(p.y + o * n.y));
        }
        if (pts.size() < 6) return q;
        cv::fitLine(pts, lines[static_cast<std::size_t>(s)], cv::DIST_HUBER, 0, 0.01, 0.01);
    }
    std::array<cv::Point2d, 4> out;
    for (int c = 0; c < 4; ++c) {
        // corner c is where side c-1 (ending at c) meets side c (starting at c)
        const cv::Vec4f& l1 = lines[static_cast<std::size_t>((c + 3) % 4)];
        const cv::Vec4f& l2 = lines[static_cast<std::size_t>(c)];
        const double det = l1[0] * (-l2[1]) - l1[1] * (-l2[0]);
        if (std::abs(det) < 1e-6) return q;
        const double rx = l2[2] - l1[2], ry = l2[3] - l1[3];
        const double t = (rx * (-l2[1]) - ry * (-l2[0])) / det;
        out[static_cast<std::size_t>(c)] = {l1[2] + t * l1[0], l1[3] + t * l1[1]};
        if (cv::norm(out[static_cast<std::size_t>(c)] - q[static_cast<std::size_t>(c)]) >
            2 * reach_px)
            return q; // refinement wandered off: keep OpenCV's corners
    }
    return out;
}

PlaneMap marker_map(const Photo& photo, const ScaleSpec& spec) {
    // look on a small copy first (fast), then on the working copy, then at full resolution;
    // the corners are refined on the full-resolution pixels afterwards
    cv::Mat work_gray;
    cv::cvtColor(photo.work, work_gray, cv::COLOR_BGR2GRAY);
    const int f2 = (std::max(work_gray.cols, work_gray.rows) + 1279) / 1280;
    std::vector<std::pair<cv::Mat, double>> levels; // grey image, its px per image px
    if (f2 > 1) {
        cv::Mat g;
        cv::resize(work_gray, g, cv::Size(work_gray.cols / f2, work_gray.rows / f2), 0, 0,
                   cv::INTER_AREA);
        levels.emplace_back(g, photo.work_scale / f2);
    }
    levels.emplace_back(work_gray, photo.work_scale);
    if (photo.work_scale < 1) levels.emplace_back(cv::Mat(), 1.0);
    std::vector<MarkerDetection> found;
    double scale = 1;
    auto has_id = [&] {
        return std::any_of(found.begin(), found.end(),
                           [&](const MarkerDetection& m) { return m.id == spec.marker_id; });
    };
    for (auto& [g, sc] : levels) {
        if (g.empty()) cv::cvtColor(photo.image, g, cv::COLOR_BGR2GRAY);
        found = detect_aruco_markers(g);
        scale = sc;
        if (has_id()) break;
    }
    const MarkerDetection* best = nullptr;
    double best_area = 0;
    std::vector<int> seen;
    for (const auto& m : found) {
        seen.push_back(m.id);
        if (m.id != spec.marker_id) continue;
        const double area =
            std::abs(cv::contourArea(std::vector<cv::Point2f>(m.corners.begin(), m.corners.end())));
        if (area > best_area) {
            best_area = area;
            best = &m;
        }
    }
    if (!best) {
        std::string s =
            "no ArUco marker with id " + std::to_string(spec.marker_id) + " (DICT_4X4_50) found";
        if (seen.empty()) {
            s += "; no marker at all was found (is it in the picture, flat, sharp, not glared?)";
        } else {
            std::sort(seen.begin(), seen.end());
            s += "; markers found:";
            for (int id : seen) s += std::string(" ") + std::to_string(id);
        }
        throw VisionError(photo.name + ": " + s);
    }
    std::array<cv::Point2d, 4> q;
    for (std::size_t k = 0; k < 4; ++k) {
        const cv::Point2d w = best->corners[k];
        q[k] = {(w.x + 0.5) / scale - 0.5, (w.y + 0.5) / scale - 0.5};
    }
    // refine on the full-resolution pixels around the marker
    const double side = 0.25 * (cv::norm(q[0] - q[1]) + cv::norm(q[1] - q[2]) +
                                cv::norm(q[2] - q[3]) + cv::norm(q[3] - q[0]));
    const double module = side / 6; // 4x4 bits + one border module each side
    const double reach = std::clamp(0.4 * module, 1.5, 12.0);
    double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
    for (const auto& p : q) {
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y);
        x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    const int pad = static_cast<int>(reach + 4);
    cv::Rect roi(static_cast<int>(x0) - pad, static_cast<int>(y0) - pad,
                 static_cast<int>(x1 - x0) + 2 * pad + 1, static_cast<int>(y1 - y0) + 2 * pad + 1);
    const cv::Mat g = gray_roi(photo.image, roi);
    for (auto& p : q) p -= cv::Point2d(roi.x, roi.y);
    q = refine_quad_edges(g, q, reach);
    for (auto& p : q) p += cv::Point2d(roi.x, roi.y);

    const double S = spec.marker_mm;
    std::vector<cv::Point2f> src, dst = {{0, 0},
                                         {static_cast<float>(S), 0},
                                         {static_cast<float>(S), static_cast<float>(S)},
                                         {0, static_cast<float>(S)}};
    for (const auto& p : q) src.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
    const cv::Matx33d raw(cv::getPerspectiveTransform(src, dst));
    PlaneMap map(raw, "marker");
    // mask the marker and its white margin (one module each side, plus slack); the corners go
    // through the raw marker frame because the map may have flipped Y for handedness
    const double m = 0.35 * S;
    for (const auto& c : {cv::Point2d(-m, -m), cv::Point2d(S + m, -m), cv::Point2d(S + m, S + m),
                          cv::Point2d(-m, S + m)})
        map.target_mm.push_back(map.to_plane(apply(raw.inv(), c)));
    return map;
}

PlaneMap checkerboard_map(const Photo& photo, const ScaleSpec& spec) {
    cv::Mat gray;
    cv::cvtColor(photo.work, gray, cv::COLOR_BGR2GRAY);
    const cv::Size pattern(spec.board_cols, spec.board_rows);
    std::vector<cv::Point2f> corners;
    const bool ok = cv::findChessboardCornersSB(
        gray, pattern, corners, cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE);
    if (!ok || corners.size() != static_cast<std::size_t>(pattern.area()))
        throw VisionError(photo.name + ": checkerboard with " + std::to_string(spec.board_cols) +
                          "x" + std::to_string(spec.board_rows) +
                          " inner corners not found (COLSxROWS counts inner corners, where "
                          "four squares meet; the whole board must be visible)");
    std::vector<cv::Point2f> img;
    for (const auto& c : corners)
        img.emplace_back(static_cast<float>((c.x + 0.5) / photo.work_scale - 0.5),
                         static_cast<float>((c.y + 0.5) / photo.work_scale - 0.5));
    // sub-pixel refinement at full resolution
    const double sq_px = cv::norm(img[0] - img[1]); // neighbouring corners: one square apart
    const int win = std::clamp(static_cast<int>(0.3 * sq_px), 2, 15);
    cv::Rect roi = cv::boundingRect(img);
    roi.x -= 2 * win + 2, roi.y -= 2 * win + 2, roi.width += 4 * win + 5, roi.height += 4 * win + 5;
    const cv::Mat g = gray_roi(photo.image, roi);
    for (auto& p : img) p -= cv::Point2f(static_cast<float>(roi.x), static_cast<float>(roi.y));
    cv::cornerSubPix(g, img, cv::Size(win, win), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.01));
    for (auto& p : img) p += cv::Point2f(static_cast<float>(roi.x), static_cast<float>(roi.y));

    std::vector<cv::Point2f> grid;
    for (int r = 0; r < spec.board_rows; ++r)
        for (int c = 0; c < spec.board_cols; ++c)
            grid.emplace_back(static_cast<float>(c * spec.square_mm),
                              static_cast<float>(r * spec.square_mm));
    const cv::Matx33d raw(cv::findHomography(img, grid, 0));
    PlaneMap map(raw, "checkerboard");
    double se = 0;
    for (std::size_t i = 0; i < img.size(); ++i) {
        const cv::Point2d back = apply(raw.inv(), grid[i]);
        se += std::pow(cv::norm(back - cv::Point2d(img[i])), 2);
    }
    map.rms_error_px = std::sqrt(se / static_cast<double>(img.size()));
    const double m = 1.6 * spec.square_mm;
    const double W = (spec.board_cols - 1) * spec.square_mm,
                 H = (spec.board_rows - 1) * spec.square_mm;
    for (const auto& c : {cv::Point2d(-m, -m), cv::Point2d(W + m, -m), cv::Point2d(W + m, H + m),
                          cv::Point2d(-m, H + m)})
        map.target_mm.push_back(map.to_plane(apply(raw.inv(), c)));
    return map;
}

} // namespace

void ScaleSpec::validate() const {
    switch (kind) {
    case Kind::none:
        break;
    case Kind::px_per_mm:
        if (!(px_per_mm > 0 && std::isfinite(px_per_mm)))
            throw VisionError("--px-per-mm must be > 0 (got " + num(px_per_mm) + ")");
        break;
    case Kind::marker:
        if (marker_id < 0 || marker_id >= aruco_dictionary_size())
            throw VisionError("--marker: id must be 0.." +
                              std::to_string(aruco_dictionary_size() - 1) + " (DICT_4X4_50; got " +
                              std::to_string(marker_id) + ")");
        if (!(marker_mm > 0 && std::isfinite(marker_mm)))
            throw VisionError("--marker: size must be > 0 mm (got " + num(marker_mm) + ")");
        break;
    case Kind::checkerboard:
        if (board_cols < 2 || board_rows < 2)
            throw VisionError("--checkerboard: need at least 2x2 inner corners (got " +
                              std::to_string(board_cols) + "x" + std::to_string(board_rows) + ")");
        if (!(square_mm > 0 && std::isfinite(square_mm)))
            throw VisionError("--checkerboard: square size must be > 0 mm (got " + num(square_mm) +
                              ")");
        break;
    case Kind::known_length:
        if (!(length_mm > 0 && std::isfinite(length_mm)))
            throw VisionError(std::string(tube_points ? "--tube-points" : "--known-length") +
                              ": length must be > 0 mm (got " + num(length_mm) + ")");
        if (cv::norm(p1 - p2) < 5)
            throw VisionError(std::string(tube_points ? "--tube-points" : "--known-length") +
                              ": the two points must be at least 5 px apart");
        break;
    }
}

std::string ScaleSpec::describe() const {
    switch (kind) {
    case Kind::none:
        return "none";
    case Kind::px_per_mm:
        return "px_per_mm " + num(px_per_mm);
    case Kind::marker:
        return "marker " + std::to_string(marker_id) + " (" + num(marker_mm) + " mm)";
    case Kind::checkerboard:
        return "checkerboard " + std::to_string(board_cols) + "x" + std::to_string(board_rows) +
               " (" + num(square_mm) + " mm)";
    case Kind::known_length:
        return std::string(tube_points ? "tube_points" : "known_length") + " (" + num(length_mm) +
               " mm)";
    }
    return "?";
}

PlaneMap::PlaneMap(const cv::Matx33d& image_to_plane, std::string source)
    : to_plane_(image_to_plane), source_(std::move(source)) {
    to_image_ = to_plane_.inv();
    // keep the image's handedness: det of d(plane)/d(image) must be positive
    const cv::Point2d c(0, 0);
    const cv::Point2d p0 = to_plane(c), px = to_plane(c + cv::Point2d(1, 0)),
                      py = to_plane(c + cv::Point2d(0, 1));
    const double det = (px.x - p0.x) * (py.y - p0.y) - (px.y - p0.y) * (py.x - p0.x);
    if (det < 0) {
        to_plane_ = cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, 1) * to_plane_;
        to_image_ = to_plane_.inv();
    }
}

cv::Point2d PlaneMap::to_plane(cv::Point2d px) const {
    return apply(to_plane_, px);
}

cv::Point2d PlaneMap::to_image(cv::Point2d mm) const {
    return apply(to_image_, mm);
}

double PlaneMap::px_per_mm_at(cv::Point2d px) const {
    const cv::Point2d m = to_plane(px);
    const double h = 1.0; // mm
    const cv::Point2d a = to_image(m), b = to_image(m + cv::Point2d(h, 0)),
                      c = to_image(m + cv::Point2d(0, h));
    const double det = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    return std::sqrt(std::abs(det)) / h;
}

double PlaneMap::image_x_angle_at(cv::Point2d px) const {
    const cv::Point2d a = to_plane(px - cv::Point2d(0.5, 0)),
                      b = to_plane(px + cv::Point2d(0.5, 0));
    return std::atan2(-(b.y - a.y), b.x - a.x);
}

PlaneMap uniform_plane_map(double px_per_mm, std::string source) {
    const double s = 1.0 / px_per_mm;
    return PlaneMap(cv::Matx33d(s, 0, 0, 0, s, 0, 0, 0, 1), std::move(source));
}

PlaneMap calibrate_plane(const Photo& photo, const ScaleSpec& spec) {
    spec.validate();
    switch (spec.kind) {
    case ScaleSpec::Kind::none:
        throw VisionError(photo.name + ": no scale given (use --marker, --checkerboard, "
                                       "--px-per-mm, --known-length, --tube-points or "
                                       "--scale-json)");
    case ScaleSpec::Kind::px_per_mm:
        return uniform_plane_map(spec.px_per_mm, "px_per_mm");
    case ScaleSpec::Kind::known_length: {
        for (const auto& p : {spec.p1, spec.p2})
            if (p.x < 0 || p.y < 0 || p.x > photo.image.cols - 1 || p.y > photo.image.rows - 1)
                throw VisionError(photo.name + ": point (" + num(p.x) + ", " + num(p.y) +
                                  ") is outside the " + std::to_string(photo.image.cols) + "x" +
                                  std::to_string(photo.image.rows) + " px image");
        return uniform_plane_map(cv::norm(spec.p2 - spec.p1) / spec.length_mm,
                                 spec.tube_points ? "tube_points" : "known_length");
    }
    case ScaleSpec::Kind::marker:
        return marker_map(photo, spec);
    case ScaleSpec::Kind::checkerboard:
        return checkerboard_map(photo, spec);
    }
    throw VisionError(photo.name + ": unknown scale kind");
}

} // namespace pilelab::vision

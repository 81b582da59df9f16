// SPDX-License-Identifier: MIT
// Scale bar and time label (OpenCV Hershey fonts, anti-aliased lines).
#include "render/overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace pilelab::render {

double nice_length(double target_m) {
    if (!(target_m > 0)) return 0;
    const double p = std::pow(10.0, std::floor(std::log10(target_m)));
    for (double m : {5.0, 2.0, 1.0})
        if (m * p <= target_m * (1 + 1e-9)) return m * p;
    return p;
}

namespace {

double font_scale(int rows) {
    return std::max(0.4, rows / 1080.0);
}
double font_scale(const cv::Mat& img) {
    return font_scale(img.rows);
}
int thickness(int rows) {
    return std::max(1, static_cast<int>(std::lround(rows / 540.0)));
}
int thickness(const cv::Mat& img) {
    return thickness(img.rows);
}

/// Lightens (or darkens, for light ink) a rectangle behind a label so it reads on any scene.
void backdrop(cv::Mat& img, cv::Rect r, const cv::Scalar& ink) {
    r &= cv::Rect(0, 0, img.cols, img.rows);
    if (r.empty()) return;
    const double lum = 0.114 * ink[0] + 0.587 * ink[1] + 0.299 * ink[2];
    const cv::Scalar paper = lum > 128 ? cv::Scalar(0, 0, 0) : cv::Scalar(255, 255, 255);
    cv::Mat roi = img(r);
    cv::Mat fill(roi.size(), roi.type(), paper);
    cv::addWeighted(roi, 0.3, fill, 0.7, 0, roi);
}

} // namespace

ScaleBar make_scale_bar(const Camera& cam) {
    ScaleBar b;
    const double depth = (cam.eye_m - cam.target_m).norm();
    const double ppm = cam.px_per_m(depth);
    const double width_m = cam.width_px / ppm;
    b.length_m = nice_length(width_m / 5);
    b.length_px = b.length_m * ppm;
    const double margin = 0.05 * std::min(cam.width_px, cam.height_px);
    b.p0_px = {margin, cam.height_px - 1 - margin};
    b.p1_px = {margin + b.length_px, b.p0_px.y};
    char s[64];
    const double mm = b.length_m * 1000;
    std::snprintf(s, sizeof s, mm >= 1 ? "%.0f mm" : "%.2g mm", mm);
    b.label = s;
    if (cam.projection == Projection::perspective) b.label += " at the axis";
    // a label wider than the bar stays inside the picture: move the bar right
    int base = 0;
    const double tw = cv::getTextSize(b.label, cv::FONT_HERSHEY_SIMPLEX, font_scale(cam.height_px),
                                      thickness(cam.height_px), &base)
                          .width;
    const double shift = std::max(0.0, 0.5 * (tw - b.length_px));
    b.p0_px.x += shift;
    b.p1_px.x += shift;
    return b;
}

void draw_scale_bar(cv::Mat& img, const ScaleBar& b, const cv::Scalar& ink, bool with_backdrop) {
    const int t = thickness(img) + 1;
    const double tick = 0.012 * img.rows + 2;
    // subpixel-accurate ends (shift = 4 bits)
    auto P = [](double x, double y) {
        return cv::Point(static_cast<int>(std::lround(x * 16)),
                         static_cast<int>(std::lround(y * 16)));
    };
    const double fs = font_scale(img);
    int base = 0;
    const cv::Size ts =
        cv::getTextSize(b.label, cv::FONT_HERSHEY_SIMPLEX, fs, thickness(img), &base);
    const double cx = 0.5 * (b.p0_px.x + b.p1_px.x);
    const int x = std::max(2, static_cast<int>(cx - ts.width / 2.0));
    const int y = static_cast<int>(b.p0_px.y - tick - 0.4 * ts.height);
    if (with_backdrop) {
        const int pad = static_cast<int>(0.6 * ts.height);
        const int x0 = std::min(x, static_cast<int>(b.p0_px.x)) - pad;
        const int x1 = std::max(x + ts.width, static_cast<int>(b.p1_px.x)) + pad;
        const int y0 = y - ts.height - pad, y1 = static_cast<int>(b.p0_px.y + tick) + pad;
        backdrop(img, cv::Rect(x0, y0, x1 - x0, y1 - y0), ink);
    }
    cv::line(img, P(b.p0_px.x, b.p0_px.y), P(b.p1_px.x, b.p1_px.y), ink, t, cv::LINE_AA, 4);
    for (const cv::Point2d& e : {b.p0_px, b.p1_px})
        cv::line(img, P(e.x, e.y - tick), P(e.x, e.y + tick), ink, t, cv::LINE_AA, 4);
    cv::putText(img, b.label, {x, y}, cv::FONT_HERSHEY_SIMPLEX, fs, ink, thickness(img),
                cv::LINE_AA);
}

void draw_time_label(cv::Mat& img, double time_s, const cv::Scalar& ink) {
    char s[64];
    std::snprintf(s, sizeof s, "t = %.3f s", time_s);
    const double fs = font_scale(img);
    int base = 0;
    const cv::Size ts = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, fs, thickness(img), &base);
    const int m = static_cast<int>(0.04 * std::min(img.rows, img.cols));
    const int pad = static_cast<int>(0.5 * ts.height);
    backdrop(img, cv::Rect(m - pad, m - pad, ts.width + 2 * pad, ts.height + base + 2 * pad), ink);
    cv::putText(img, s, {m, m + ts.height}, cv::FONT_HERSHEY_SIMPLEX, fs, ink, thickness(img),
                cv::LINE_AA);
}

} // namespace pilelab::render

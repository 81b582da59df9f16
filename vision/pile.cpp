// SPDX-License-Identifier: MIT
// Pile radius from a photo (see pile.h).
#include "vision/pile.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "vision/sidecar.h"

namespace pilelab::vision {
namespace {

constexpr double pi = 3.14159265358979323846;
/// the confidence every direction gets at most when the pile's edge shows the table through it
constexpr double translucent_confidence = 0.25;

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

std::string pt(cv::Point2d p) {
    return std::string("(") + fmt("%.1f", p.x) + ", " + fmt("%.1f", p.y) + ")";
}

/// The photo's outline on the plane (mm); throws when the horizon is inside the photo.
std::vector<cv::Point2d> footprint_mm(const Photo& photo, const PlaneMap& map) {
    const double W = photo.image.cols - 0.5, H = photo.image.rows - 0.5;
    std::vector<cv::Point2d> out;
    const cv::Matx33d& M = map.image_to_plane();
    double sign = 0;
    for (const auto& c :
         {cv::Point2d(-0.5, -0.5), cv::Point2d(W, -0.5), cv::Point2d(W, H), cv::Point2d(-0.5, H)}) {
        const cv::Vec3d v = M * cv::Vec3d(c.x, c.y, 1);
        if (sign == 0) sign = v[2] > 0 ? 1 : -1;
        if (v[2] * sign <= 0)
            throw VisionError(photo.name + ": the camera is too oblique (the horizon of the table "
                                           "plane is inside the photo)");
        out.emplace_back(v[0] / v[2], v[1] / v[2]);
    }
    return out;
}

/// The plane rectangle `box_mm` rectified at `res` px/mm from the working copy, or from the
/// full-resolution photo when `full_res`; `fp` is the photo's outline on the plane.
TopView rectify(const Photo& photo, const PlaneMap& map, const std::vector<cv::Point2d>& fp,
                cv::Rect2d box_mm, double res, bool full_res) {
    const double x0 = box_mm.x, y0 = box_mm.y, x1 = box_mm.x + box_mm.width,
                 y1 = box_mm.y + box_mm.height;
    TopView v;
    v.px_per_mm = res;
    v.origin_mm = {x0, y0};
    const cv::Size size(std::max(8, static_cast<int>(std::ceil((x1 - x0) * res))),
                        std::max(8, static_cast<int>(std::ceil((y1 - y0) * res))));
    const double f = full_res ? 1.0 : photo.work_scale;
    const cv::Matx33d view_to_plane(1 / res, 0, x0, 0, 1 / res, y0, 0, 0, 1);
    const cv::Matx33d image_to_work(f, 0, 0.5 * f - 0.5, 0, f, 0.5 * f - 0.5, 0, 0, 1);
    const cv::Matx33d M = image_to_work * map.plane_to_image() * view_to_plane;
    cv::warpPerspective(full_res ? photo.image : photo.work, v.bgr, cv::Mat(M), size,
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT,
                        cv::Scalar(0, 0, 0));
    auto poly = [&](const std::vector<cv::Point2d>& mm) {
        std::vector<cv::Point> p;
        for (const auto& q : mm) {
            const cv::Point2d u = v.to_view(q);
            p.emplace_back(static_cast<int>(std::lround(u.x)), static_cast<int>(std::lround(u.y)));
        }
        return p;
    };
    v.footprint = cv::Mat::zeros(size, CV_8U);
    cv::fillPoly(v.footprint, std::vector<std::vector<cv::Point>>{poly(fp)}, cv::Scalar(255));
    cv::erode(v.footprint, v.footprint, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
    v.target = cv::Mat::zeros(size, CV_8U);
    if (!map.target_mm.empty())
        cv::fillPoly(v.target, std::vector<std::vector<cv::Point>>{poly(map.target_mm)},
                     cv::Scalar(255));
    return v;
}

/// Rectifies the part of the table plane within `half_mm` of `center_mm` (or the whole
/// footprint) into a metric top view.
TopView make_top_view(const Photo& photo, const PlaneMap& map, std::optional<cv::Point2d> center_mm,
                      double half_mm, double res, double max_mpx) {
    const std::vector<cv::Point2d> fp = footprint_mm(photo, map);
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& p : fp) {
        x0 = std::min(x0, p.x), y0 = std::min(y0, p.y);
        x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
    }
    if (center_mm) {
        x0 = std::max(x0, center_mm->x - half_mm), x1 = std::min(x1, center_mm->x + half_mm);
        y0 = std::max(y0, center_mm->y - half_mm), y1 = std::min(y1, center_mm->y + half_mm);
    }
    if (!(x1 > x0 && y1 > y0))
        throw VisionError(photo.name + ": the tube axis is outside the photo");
    res = std::min(res, std::sqrt(max_mpx * 1e6 / ((x1 - x0) * (y1 - y0))));
    return rectify(photo, map, fp, cv::Rect2d(x0, y0, x1 - x0, y1 - y0), res, false);
}

/// Least-squares circle through points (Kasa fit) with two rounds of outlier rejection.
cv::Vec3d fit_circle(const std::vector<cv::Point2d>& pts) {
    std::vector<char> use(pts.size(), 1);
    cv::Vec3d c(0, 0, 0);
    for (int it = 0; it < 3; ++it) {
        cv::Matx33d A = cv::Matx33d::zeros();
        cv::Vec3d b(0, 0, 0);
        for (std::size_t i = 0; i < pts.size(); ++i) {
            if (!use[i]) continue;
            const cv::Vec3d row(pts[i].x, pts[i].y, 1);
            const double z = -(pts[i].x * pts[i].x + pts[i].y * pts[i].y);
            A += row * row.t();
            b += z * row;
        }
        cv::Vec3d s;
        cv::solve(A, b, s, cv::DECOMP_SVD);
        const double cx = -s[0] / 2, cy = -s[1] / 2;
        c = {cx, cy, std::sqrt(std::max(0.0, cx * cx + cy * cy - s[2]))};
        std::vector<double> res;
        for (const auto& p : pts) res.push_back(std::abs(std::hypot(p.x - cx, p.y - cy) - c[2]));
        std::vector<double> sorted = res;
        std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                         sorted.end());
        const double sigma = 1.4826 * sorted[sorted.size() / 2] + 1e-9;
        for (std::size_t i = 0; i < pts.size(); ++i) use[i] = res[i] < 3 * sigma;
    }
    return c;
}

std::vector<cv::Point2d> circle_px(const PlaneMap& map, cv::Point2d c_mm, double r_mm) {
    std::vector<cv::Point2d> out;
    for (int i = 0; i <= 96; ++i) {
        const double a = 2 * pi * i / 96;
        out.push_back(map.to_image(c_mm + r_mm * cv::Point2d(std::cos(a), std::sin(a))));
    }
    return out;
}

/// Distance (view px) from `c` along the unit direction `d` to the farthest point where the
/// bilinearly interpolated mask is >= 0.5, its 0.5 crossing interpolated between samples a
/// quarter pixel apart (robust to holes); -1 when the ray meets no pile. `first_exit`: where
/// the ray first leaves the mask.
double farthest_on_ray(const cv::Mat& mask, cv::Point2d c, cv::Point2d d, double* first_exit) {
    constexpr double step = 0.25;
    const double t_max = std::hypot(mask.cols, mask.rows);
    double last_in = -1, crossing = -1, prev = 0;
    for (double t = 0; t <= t_max; t += step) {
        const cv::Point2d p = c + t * d;
        if (p.x < 0 || p.y < 0 || p.x > mask.cols - 1 || p.y > mask.rows - 1) break;
        const double val = sample_bilinear(mask, p.x, p.y) / 255.0;
        if (val >= 0.5) {
            last_in = t;
        } else if (last_in >= 0 && t - last_in <= step + 1e-9) {
            crossing = last_in + step * (prev - 0.5) / std::max(1e-9, prev - val);
            if (*first_exit < 0) *first_exit = crossing;
        }
        prev = val;
    }
    return last_in < 0 ? -1 : std::max(crossing, last_in);
}

/// Per direction k (the sector within 22.5 deg of it, seen from `c`; plane angle phi0 + k
/// pi/4, view y down): the fraction of the pile's outer band (up to 1.5 grains inside the
/// outline) whose pixels have the table's own colour, the table taken 1.5-4 grains outside the
/// outline in the same sector (per channel: median, and 3 robust sd but at least 4 levels as
/// the tolerance). Clear grains lying in one layer at the edge show the table through them;
/// -1 for a sector with fewer than 50 samples on either side.
std::array<double, 8> see_through(const cv::Mat& bgr_full, const cv::Mat& mask_full,
                                  const cv::Mat& valid_full, cv::Point2d c_full, double phi0,
                                  double grain_px) {
    // only the pile and 4 grains around it matter
    const int pad = static_cast<int>(std::ceil(4 * grain_px)) + 2;
    const cv::Rect box = cv::boundingRect(mask_full);
    const cv::Rect roi =
        cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) &
        cv::Rect(0, 0, mask_full.cols, mask_full.rows);
    const cv::Mat bgr = bgr_full(roi), mask = mask_full(roi), valid = valid_full(roi);
    const cv::Point2d c = c_full - cv::Point2d(roi.tl());
    cv::Mat din, dout; // the same as on the whole view: every mask pixel is inside the box
    cv::distanceTransform(mask, din, cv::DIST_L2, 3);
    cv::distanceTransform(~mask, dout, cv::DIST_L2, 3);
    auto sector = [&](int x, int y) {
        const double u = (std::atan2(c.y - y, x - c.x) - phi0) / (pi / 4) + 0.5;
        return static_cast<std::size_t>(((static_cast<long>(std::floor(u)) % 8) + 8) % 8);
    };
    std::array<std::array<std::vector<int>, 3>, 8> table;
    for (int y = 0; y < mask.rows; ++y) {
        const float* o = dout.ptr<float>(y);
        const unsigned char* va = valid.ptr<unsigned char>(y);
        const unsigned char* p = bgr.ptr<unsigned char>(y);
        for (int x = 0; x < mask.cols; ++x)
            if (va[x] && o[x] > 1.5 * grain_px && o[x] < 4 * grain_px) {
                auto& t = table[sector(x, y)];
                for (std::size_t ch = 0; ch < 3; ++ch) t[ch].push_back(p[3 * x + ch]);
            }
    }
    std::array<std::array<int, 3>, 8> med{}, tol{};
    auto median = [](std::vector<int>& v) {
        std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
        return v[v.size() / 2];
    };
    for (std::size_t k = 0; k < 8; ++k)
        for (std::size_t ch = 0; ch < 3 && table[k][0].size() >= 50; ++ch) {
            auto& v = table[k][ch];
            med[k][ch] = median(v);
            for (auto& q : v) q = std::abs(q - med[k][ch]);
            tol[k][ch] = std::max(4, static_cast<int>(std::lround(3 * 1.4826 * median(v))));
        }
    std::array<int, 8> n{}, like{};
    for (int y = 0; y < mask.rows; ++y) {
        const float* i = din.ptr<float>(y);
        const unsigned char* p = bgr.ptr<unsigned char>(y);
        for (int x = 0; x < mask.cols; ++x) {
            if (!(i[x] > 0 && i[x] <= 1.5 * grain_px)) continue;
            const std::size_t k = sector(x, y);
            if (table[k][0].size() < 50) continue;
            ++n[k];
            bool same = true;
            for (std::size_t ch = 0; ch < 3; ++ch)
                same = same && std::abs(p[3 * x + ch] - med[k][ch]) <= tol[k][ch];
            like[k] += same;
        }
    }
    std::array<double, 8> out;
    for (std::size_t k = 0; k < 8; ++k)
        out[k] = n[k] >= 50 ? static_cast<double>(like[k]) / n[k] : -1.0;
    return out;
}

/// The pile's edge read from the dark rims of its beads (clear grains showing the table through
/// them), on a top view at the photo's own resolution over the pile's bounding box and 4 grains
/// around it (see `RimEdge`).
struct RimEdge {
    bool measured = false;               ///< false: too few table samples, or no rims at the axis
    double px_per_mm = 0;                ///< resolution of the fine view
    double megapixels = 0;               ///< its size
    std::array<double, 8> radius_mm{};   ///< the rim envelope's reach from the axis (NaN: none)
    std::array<double, 8> notch_mm{};    ///< how deep the envelope's end lies in a notch (mm)
    std::array<double, 8> spur_mm{};     ///< how far it reaches beyond the envelope opened at
                                         ///< 1.5 grains (a spur of stray grains), mm
    std::array<double, 8> opened_mm{};   ///< the opened envelope's reach (mm)
    std::vector<cv::Point2d> outline_mm; ///< the envelope's outline on the plane
};

/// The black top-hat of the grey (structuring element half a grain: thin dark lines, not the
/// smooth shading or shadows) above the table's own level (median + 6 robust sd of it 1.5-4
/// grains outside `mask`, at least 6 grey levels) marks the rims; the rims joined to the pile
/// (`mask` included), closed at `close_grains` and with their holes filled, are the envelope.
/// Per direction k (plane angle phi0 + k pi/4): the envelope's farthest point along the ray;
/// the notch depth (how much farther the envelope closed at 3 grains reaches: the ray ends in
/// a gap between edge beads or at a missing one).
RimEdge rim_edge(const Photo& photo, const PlaneMap& map, const TopView& v, const cv::Mat& mask,
                 cv::Point2d axis_mm, double phi0, double grain_mm, double max_mpx,
                 double close_grains) {
    RimEdge out;
    out.radius_mm.fill(std::nan(""));
    const cv::Rect box = cv::boundingRect(mask);
    const double pad = 4 * grain_mm;
    const cv::Rect2d box_mm(v.to_mm(cv::Point2d(box.tl())) - cv::Point2d(pad, pad),
                            v.to_mm(cv::Point2d(box.br())) + cv::Point2d(pad, pad));
    const double native = map.px_per_mm_at(map.to_image(axis_mm));
    const double res = std::min(native, std::sqrt(max_mpx * 1e6 / box_mm.area()));
    out.px_per_mm = res;
    out.megapixels = box_mm.area() * res * res / 1e6;
    const TopView f = rectify(photo, map, footprint_mm(photo, map), box_mm, res, true);
    const double grain_px = grain_mm * res;
    cv::Mat mf; // the pile's mask on the fine view
    {
        const double k = v.px_per_mm / res;
        const cv::Point2d o = (f.origin_mm - v.origin_mm) * v.px_per_mm;
        cv::warpAffine(mask, mf, cv::Mat(cv::Matx23d(k, 0, o.x, 0, k, o.y)), f.bgr.size(),
                       cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
        mf = mf > 127;
    }
    const cv::Mat valid = f.footprint & ~f.target;
    cv::Mat grey, hat;
    cv::cvtColor(f.bgr, grey, cv::COLOR_BGR2GRAY);
    const int se = std::max(3, static_cast<int>(std::lround(0.5 * grain_px))) | 1;
    cv::morphologyEx(grey, hat, cv::MORPH_BLACKHAT,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(se, se)));
    cv::Mat dout;
    cv::distanceTransform(~mf, dout, cv::DIST_L2, 3);
    std::vector<int> t;
    for (int y = 0; y < hat.rows; y += 2) {
        const float* o = dout.ptr<float>(y);
        const unsigned char* h = hat.ptr<unsigned char>(y);
        const unsigned char* va = valid.ptr<unsigned char>(y);
        for (int x = y / 2 % 2; x < hat.cols; x += 2)
            if (va[x] && o[x] > 1.5 * grain_px && o[x] < 4 * grain_px) t.push_back(h[x]);
    }
    if (t.size() < 200) return out;
    auto median = [](std::vector<int>& w) {
        std::nth_element(w.begin(), w.begin() + static_cast<long>(w.size() / 2), w.end());
        return w[w.size() / 2];
    };
    const int med = median(t);
    for (auto& q : t) q = std::abs(q - med);
    const cv::Mat rims = (hat > med + std::max(6.0, 6 * 1.4826 * median(t))) & valid;
    cv::Mat labels;
    cv::connectedComponents(rims | mf, labels, 8, CV_32S);
    const cv::Point2d c = f.to_view(axis_mm);
    const cv::Point ci(std::clamp(static_cast<int>(std::lround(c.x)), 0, labels.cols - 1),
                       std::clamp(static_cast<int>(std::lround(c.y)), 0, labels.rows - 1));
    const int lab = labels.at<int>(ci);
    if (lab == 0) return out;
    cv::Mat net = labels == lab;
    const int cs = std::max(3, static_cast<int>(std::lround(close_grains * grain_px))) | 1;
    cv::morphologyEx(net, net, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(cs, cs)));
    {
        std::vector<std::vector<cv::Point>> contours;
        cv::findContours(net, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
        net = cv::Mat::zeros(net.size(), CV_8U);
        cv::drawContours(net, contours, -1, cv::Scalar(255), cv::FILLED);
        const auto big =
            std::max_element(contours.begin(), contours.end(),
                             [](const auto& a, const auto& b) { return a.size() < b.size(); });
        if (big != contours.end())
            for (std::size_t i = 0; i < big->size(); i += 2)
                out.outline_mm.push_back(f.to_mm(cv::Point2d((*big)[i])));
    }
    // the notches, on a copy at about 5 px per grain
    cv::Mat coarse, closed3, opened;
    const double cf = std::min(1.0, 5.0 / grain_px);
    cv::resize(net, coarse, cv::Size(), cf, cf, cv::INTER_AREA);
    const double gc = grain_px * cf; // a grain on the copy (px)
    const int k3 = static_cast<int>(3 * gc) | 1, k15 = static_cast<int>(1.5 * gc) | 1;
    cv::morphologyEx(coarse, closed3, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k3, k3)));
    // and the spurs: what an opening at 1.5 grains removes (a chain of stray grains whose rims
    // touch the edge's, not a band of edge beads)
    cv::morphologyEx(coarse, opened, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k15, k15)));
    const cv::Point2d cc = (c + cv::Point2d(0.5, 0.5)) * cf - cv::Point2d(0.5, 0.5);
    for (std::size_t k = 0; k < 8; ++k) {
        const double phi = phi0 + static_cast<double>(k) * pi / 4;
        const cv::Point2d d(std::cos(phi), -std::sin(phi));
        double unused = -1;
        const double tt = farthest_on_ray(net, c, d, &unused);
        if (tt >= 0) out.radius_mm[k] = tt / res;
        const double t1 = farthest_on_ray(coarse, cc, d, &unused);
        const double t3 = farthest_on_ray(closed3, cc, d, &unused);
        out.notch_mm[k] = std::max(0.0, t3 - t1) / (cf * res);
        const double to = farthest_on_ray(opened, cc, d, &unused);
        out.spur_mm[k] = to >= 0 ? std::max(0.0, t1 - to) / (cf * res) : 0.0;
        out.opened_mm[k] = to >= 0 ? to / (cf * res) : std::nan("");
    }
    out.measured = true;
    return out;
}

PlaneMap map_for(const Photo& photo, const PileSettings& s, RenderSidecar* sidecar) {
    if (!s.sidecar.empty()) {
        *sidecar = read_render_sidecar(s.sidecar);
        if (sidecar->image_size != photo.image.size())
            throw VisionError(photo.name + ": the sidecar " + s.sidecar + " describes a " +
                              std::to_string(sidecar->image_size.width) + "x" +
                              std::to_string(sidecar->image_size.height) +
                              " px picture, this one is " + std::to_string(photo.image.cols) + "x" +
                              std::to_string(photo.image.rows));
        return uniform_plane_map(sidecar->px_per_mm, "sidecar");
    }
    return calibrate_plane(photo, s.scale);
}

} // namespace

void PileSettings::validate() const {
    scale.validate();
    segment.validate();
    if (scale.kind == ScaleSpec::Kind::none && sidecar.empty())
        throw VisionError("no scale given: use --marker, --checkerboard, --px-per-mm, "
                          "--known-length, --tube-points or --scale-json");
    if (scale.kind != ScaleSpec::Kind::none && !sidecar.empty())
        throw VisionError("--scale-json gives the scale already: drop the other scale option");
    if (!(R_i_mm >= 0 && std::isfinite(R_i_mm))) throw VisionError("--R-i must be > 0 mm");
    if (!(H_i_mm >= 0 && std::isfinite(H_i_mm))) throw VisionError("--H-i must be > 0 mm");
    if (!(view_px_per_mm > 0.2 && view_px_per_mm <= 50))
        throw VisionError("view resolution must be in (0.2, 50] px/mm");
    if (!(max_radius_mm > 5)) throw VisionError("--max-radius must be > 5 mm");
    if (!(max_view_mpx > 0.05)) throw VisionError("max_view_mpx must be > 0.05");
    if (!(see_through_limit >= 0 && see_through_limit <= 1))
        throw VisionError("see_through_limit must be in [0, 1]");
    if (!(sharp_px_per_grain >= 0)) throw VisionError("sharp_px_per_grain must be >= 0");
    if (!(rim_max_mpx > 0.05)) throw VisionError("rim_max_mpx must be > 0.05");
    if (!(rim_min_px_per_grain > 0)) throw VisionError("rim_min_px_per_grain must be > 0");
    if (!(rim_notch_grains >= 0)) throw VisionError("rim_notch_grains must be >= 0");
    if (center_px && !(std::isfinite(center_px->x) && std::isfinite(center_px->y)))
        throw VisionError("--center must be two finite pixel coordinates");
}

cv::Point2d find_tube_axis(const Photo& before, const PlaneMap& map, const PileSettings& s,
                           double* radius_mm, std::vector<std::string>* warnings) {
    const TopView v = make_top_view(before, map, std::nullopt, 0, s.view_px_per_mm, s.max_view_mpx);
    SegmentResult seg;
    try {
        seg = segment_pile(v, std::nullopt, 0, s.segment);
    } catch (const VisionError& e) {
        throw VisionError(before.name + ": tube not found in the before photo (" + e.what() + ")");
    }
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(seg.mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    if (contours.empty()) throw VisionError(before.name + ": tube not found in the before photo");
    const auto& c =
        *std::max_element(contours.begin(), contours.end(),
                          [](const auto& a, const auto& b) { return a.size() < b.size(); });
    std::vector<cv::Point2d> pts;
    for (const auto& p : c) pts.push_back(v.to_mm(cv::Point2d(p)));
    const cv::Vec3d circ = fit_circle(pts);
    const double area = cv::countNonZero(seg.mask) / (v.px_per_mm * v.px_per_mm);
    const double fill = area / (pi * circ[2] * circ[2]);
    if (!(fill > 0.8 && fill < 1.2))
        throw VisionError(before.name + ": no round tube in the before photo (the largest blob " +
                          "fills " + fmt("%.0f", 100 * fill) + " % of its fitted circle)");
    for (const auto& p :
         {cv::Point2d(circ[0] - circ[2], circ[1]), cv::Point2d(circ[0] + circ[2], circ[1]),
          cv::Point2d(circ[0], circ[1] - circ[2]), cv::Point2d(circ[0], circ[1] + circ[2])}) {
        const cv::Point2d u = v.to_view(p);
        if (u.x < 1 || u.y < 1 || u.x > v.footprint.cols - 2 || u.y > v.footprint.rows - 2 ||
            !v.footprint.at<unsigned char>(static_cast<int>(u.y), static_cast<int>(u.x)))
            throw VisionError(before.name + ": the tube touches the border of the before photo");
    }
    *radius_mm = circ[2];
    if (s.R_i_mm > 0 && std::abs(circ[2] - s.R_i_mm) > 0.25 * s.R_i_mm && warnings)
        warnings->push_back("the tube in the before photo has radius " + fmt("%.1f", circ[2]) +
                            " mm, not R_i = " + fmt("%.1f", s.R_i_mm) + " mm");
    return {circ[0], circ[1]};
}

/// The measurement, filled in as far as it gets (for the overlay of a failure).
void measure_into(const Photo& photo, const PileSettings& s, PileMeasurement& m) {
    try {
        s.validate();
    } catch (const VisionError& e) {
        throw VisionError(photo.name + ": " + e.what());
    }
    m.photo = photo.name;
    m.R_i_mm = s.R_i_mm;
    m.H_i_mm = s.H_i_mm;
    RenderSidecar sidecar;
    const PlaneMap map = map_for(photo, s, &sidecar);
    m.scale_source = map.source();
    if (!s.sidecar.empty() && m.R_i_mm == 0) m.R_i_mm = sidecar.R_i_mm;
    for (const auto& p : map.target_mm) m.target_px.push_back(map.to_image(p));

    // ---- the tube axis
    std::optional<cv::Point2d> axis_mm;
    if (s.center_px) {
        m.center_source = "given";
        m.center_px = *s.center_px;
    } else if (!s.before_photo.empty()) {
        const Photo before = load_photo(s.before_photo);
        if (before.image.size() != photo.image.size())
            throw VisionError(
                s.before_photo + ": the before photo is " + std::to_string(before.image.cols) +
                "x" + std::to_string(before.image.rows) + " px, the pile photo " +
                std::to_string(photo.image.cols) + "x" + std::to_string(photo.image.rows) +
                " px: take both with the same camera");
        PlaneMap bmap = map;
        if (s.scale.kind == ScaleSpec::Kind::marker ||
            s.scale.kind == ScaleSpec::Kind::checkerboard) {
            // the target's frame is fixed on the table: the axis survives a camera moved between
            // the two photos
            try {
                bmap = calibrate_plane(before, s.scale);
            } catch (const VisionError&) {
                m.warnings.push_back("calibration target not found in the before photo; assuming "
                                     "the camera did not move");
            }
        }
        axis_mm = find_tube_axis(before, bmap, s, &m.tube_radius_mm, &m.warnings);
        m.center_source = "before";
        m.center_px = map.to_image(*axis_mm);
    } else if (!s.sidecar.empty()) {
        m.center_source = "sidecar";
        m.center_px = sidecar.center_px;
    } else if (s.scale.kind == ScaleSpec::Kind::known_length && s.scale.tube_points) {
        m.center_source = "given";
        m.center_px = 0.5 * (s.scale.p1 + s.scale.p2);
    }
    if (!m.center_source.empty()) {
        if (m.center_px.x < 0 || m.center_px.y < 0 || m.center_px.x > photo.image.cols - 1 ||
            m.center_px.y > photo.image.rows - 1)
            throw VisionError(photo.name + ": the tube axis " + pt(m.center_px) +
                              " px is outside the " + std::to_string(photo.image.cols) + "x" +
                              std::to_string(photo.image.rows) + " px photo");
        if (!axis_mm) axis_mm = map.to_plane(m.center_px);
    }

    // ---- top view and segmentation
    const double native = map.px_per_mm_at(
        axis_mm ? m.center_px : cv::Point2d(photo.image.cols / 2.0, photo.image.rows / 2.0));
    const TopView v =
        make_top_view(photo, map, axis_mm, s.max_radius_mm,
                      std::min(s.view_px_per_mm, native * photo.work_scale), s.max_view_mpx);
    const double res = v.px_per_mm;
    std::optional<cv::Point2d> seed;
    if (axis_mm) seed = v.to_view(*axis_mm);
    const double seed_r = (m.R_i_mm > 0 ? 0.5 * m.R_i_mm : 5.0) * res;
    SegmentResult seg;
    try {
        seg = segment_pile(v, seed, seed_r, s.segment);
    } catch (const VisionError& e) {
        throw VisionError(photo.name + ": " + e.what());
    }
    m.segmentation = to_string(s.segment.method) + " (" + seg.features +
                     (seg.dprime > 0 ? ", d' " + fmt("%.1f", seg.dprime) : std::string()) + ")";
    const cv::Mat& mask = seg.mask;
    m.area_mm2 = cv::countNonZero(mask) / (res * res);
    {
        std::vector<std::vector<cv::Point>> contours;
        cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
        if (!contours.empty()) {
            const auto& big =
                *std::max_element(contours.begin(), contours.end(),
                                  [](const auto& a, const auto& b) { return a.size() < b.size(); });
            for (const auto& p : big) m.outline_px.push_back(map.to_image(v.to_mm(cv::Point2d(p))));
        }
    }
    const double min_area = m.R_i_mm > 0 ? 0.5 * pi * m.R_i_mm * m.R_i_mm : 50.0;
    if (m.area_mm2 < min_area)
        throw VisionError(photo.name + ": pile not found (the blob " +
                          (axis_mm ? std::string("at the axis") : std::string("found")) +
                          " covers " + fmt("%.0f", m.area_mm2) + " mm^2, less than " +
                          fmt("%.0f", min_area) + " mm^2)");
    // where the picture ends: the photo's border (features there are blurred with the black
    // outside, so a grain and a few px of margin) and, inside the photo, the view's edge at
    // --max-radius
    const double grain_px = s.segment.grain_mm * res;
    const int margin = static_cast<int>(std::ceil(grain_px)) + 3;
    // the photo's outline drawn on a canvas larger than the view: beyond a view edge that is
    // the photo's edge the canvas is empty, beyond one cut at --max-radius it is not
    cv::Mat photo_zone, radius_zone = cv::Mat::zeros(mask.size(), CV_8U);
    {
        const int pad = margin + 3;
        cv::Mat canvas = cv::Mat::zeros(mask.rows + 2 * pad, mask.cols + 2 * pad, CV_8U);
        std::vector<cv::Point> poly;
        for (const auto& q : footprint_mm(photo, map)) {
            const cv::Point2d u = v.to_view(q) + cv::Point2d(pad, pad);
            poly.emplace_back(static_cast<int>(std::lround(std::clamp(u.x, -1e6, 1e6))),
                              static_cast<int>(std::lround(std::clamp(u.y, -1e6, 1e6))));
        }
        cv::fillPoly(canvas, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255));
        cv::dilate(
            canvas == 0, canvas,
            cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * margin + 5, 2 * margin + 5)));
        photo_zone = canvas(cv::Rect(pad, pad, mask.cols, mask.rows)).clone();
    }
    cv::rectangle(radius_zone, cv::Rect(0, 0, mask.cols, mask.rows), cv::Scalar(255), 2 * margin);
    radius_zone &= ~photo_zone;
    const bool touches_photo = cv::countNonZero(mask & photo_zone) > 0;
    const bool touches_radius = cv::countNonZero(mask & radius_zone) > 0;
    {
        const cv::Mat k5 = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5));
        cv::Mat near_target;
        cv::dilate(v.target, near_target, k5);
        if (cv::countNonZero(mask & near_target) > 0)
            m.warnings.push_back("the pile touches the calibration target; radii towards it may "
                                 "be short");
    }
    if (!axis_mm) {
        if (touches_photo || touches_radius)
            throw VisionError(photo.name + ": the pile runs out of the " +
                              (touches_photo ? std::string("photo") : "--max-radius view") +
                              " and no tube axis is given: its centroid cannot stand in for the "
                              "axis (give --center or --before)");
        const cv::Moments mo = cv::moments(mask, true);
        axis_mm = v.to_mm({mo.m10 / mo.m00, mo.m01 / mo.m00});
        m.center_source = "centroid";
        m.center_px = map.to_image(*axis_mm);
        m.warnings.push_back("no tube axis given (--center or --before): the radii are measured "
                             "from the deposit's centroid, a weaker estimate");
    }
    m.center_mm = *axis_mm;
    m.px_per_mm = map.px_per_mm_at(m.center_px);

    // ---- the eight radii: farthest pile point along each ray, boundary interpolated; per
    // direction whether the picture cuts it and how clear its edge is
    const double phi0 = map.image_x_angle_at(m.center_px);
    const cv::Point2d c = v.to_view(*axis_mm);
    std::vector<int> cut_photo, cut_radius;
    std::array<bool, 8> spur{}; // the ray's end was moved back off a spur
    cv::Mat photo_dist, opened;
    cv::distanceTransform(~photo_zone, photo_dist, cv::DIST_L2, 3);
    {
        const int ks = 2 * static_cast<int>(std::lround(0.75 * grain_px)) + 1;
        cv::morphologyEx(mask, opened, cv::MORPH_OPEN,
                         cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(ks, ks)));
    }
    // confidence of an edge at t along d: the classifier's contrast across it (in class sd),
    // and how far the farthest pile point lies beyond the first exit (a ragged or bridged edge)
    auto edge_confidence = [&](double t, cv::Point2d d, double first_exit, double* contrast) {
        const cv::Point2d e = c + t * d;
        double in = 0, out = 0;
        int ni = 0, no = 0;
        for (double u = 0.5 * grain_px; u <= 2.5 * grain_px; u += 0.5) {
            const cv::Point2d pi_ = e - u * d, po = e + u * d;
            if (pi_.x >= 0 && pi_.y >= 0 && pi_.x <= mask.cols - 1 && pi_.y <= mask.rows - 1)
                in += sample_bilinear(seg.score, pi_.x, pi_.y), ++ni;
            if (po.x >= 0 && po.y >= 0 && po.x <= mask.cols - 1 && po.y <= mask.rows - 1)
                out += sample_bilinear(seg.score, po.x, po.y), ++no;
        }
        *contrast = ni > 0 && no > 0 ? in / ni - out / no : 0.0;
        const double ragged = first_exit >= 0 ? (t - first_exit) / std::max(1.0, grain_px) : 0.0;
        return std::clamp((*contrast - 1.0) / 3.0, 0.0, 1.0) *
               std::clamp(1.0 - (ragged - 1.0) / 4.0, 0.0, 1.0);
    };
    for (int k = 0; k < 8; ++k) {
        const auto kk = static_cast<std::size_t>(k);
        const double phi = phi0 + k * pi / 4;
        const cv::Point2d d(std::cos(phi), -std::sin(phi)); // plane Y points down on screen
        double first_exit = -1;
        double t = farthest_on_ray(mask, c, d, &first_exit);
        if (t < 0)
            throw VisionError(photo.name + ": no pile along direction " + std::to_string(45 * k) +
                              " deg from the axis");
        std::optional<std::pair<double, double>> retracted_from; // (t, first exit)
        {
            // an end on a spur narrower than 1.5 grains whose pixels the classifier itself puts
            // on the table's side (a shadow or a bridge the closing made): the spur is not pile.
            // The fitted discriminant decides, not the texture classifier, which adds only
            // regions wider than such a spur (a stray bead joined to the edge is no band)
            double unused = -1;
            const double t_open = farthest_on_ray(opened, c, d, &unused);
            if (t_open >= 0 && t - t_open > 0.5 * grain_px) {
                double sum = 0;
                int n = 0;
                for (double u = t_open + 0.25 * grain_px; u <= t; u += 0.5) {
                    const cv::Point2d p = c + u * d;
                    sum += sample_bilinear(seg.score_fitted, p.x, p.y), ++n;
                }
                if (n > 0 && sum / n < 0) {
                    m.warnings.push_back(
                        "r" + std::to_string(k) + " (" + std::to_string(45 * k) + " deg): a " +
                        fmt("%.1f", (t - t_open) / res) +
                        " mm spur the classifier puts on the table's side (a shadow or a "
                        "bridge) is left out");
                    retracted_from = std::pair(t, first_exit);
                    spur[kk] = true;
                    t = t_open;
                    first_exit = std::min(first_exit, t_open);
                }
            }
        }
        const double r = t / res;
        m.radii_mm[kk] = r;
        m.ray_end_px[kk] = map.to_image(*axis_mm + r * d);
        const cv::Point2d e = c + t * d;
        const cv::Point ei(std::clamp(static_cast<int>(std::lround(e.x)), 0, mask.cols - 1),
                           std::clamp(static_cast<int>(std::lround(e.y)), 0, mask.rows - 1));
        // within a grain of the zone the grain-sized feature filters reach the photo's edge
        if (photo_dist.at<float>(ei) < grain_px) {
            cut_photo.push_back(k);
        } else if (radius_zone.at<unsigned char>(ei)) {
            cut_radius.push_back(k);
        }
        double contrast = 0;
        double conf = edge_confidence(t, d, first_exit, &contrast);
        if (retracted_from) {
            // never more confident than the edge it replaces
            double c0 = 0;
            const double conf0 =
                edge_confidence(retracted_from->first, d, retracted_from->second, &c0);
            if (conf0 < conf) conf = conf0, contrast = c0;
        }
        m.edge_contrast[kk] = contrast;
        m.confidence[kk] = conf;
    }
    auto dirs = [](const std::vector<int>& ks) {
        std::string out;
        for (std::size_t i = 0; i < ks.size(); ++i)
            out += (i ? ", " : "") + std::string("r") + std::to_string(ks[i]) + " (" +
                   std::to_string(45 * ks[i]) + " deg)";
        return out;
    };
    for (int k : cut_photo) m.cut_directions.push_back(k);
    for (int k : cut_radius) m.cut_directions.push_back(k);
    std::sort(m.cut_directions.begin(), m.cut_directions.end());
    for (int k : m.cut_directions) {
        m.confidence[static_cast<std::size_t>(k)] = 0;
        m.cut_reason.push_back(std::find(cut_photo.begin(), cut_photo.end(), k) != cut_photo.end()
                                   ? "image border"
                                   : "max radius");
    }
    m.touches_border = touches_photo || touches_radius;
    if (!m.cut_directions.empty()) {
        std::string why;
        if (!cut_photo.empty())
            why = "the pile runs out of the photo (its edge is at the image border) along " +
                  dirs(cut_photo);
        if (!cut_radius.empty())
            why += (why.empty() ? "" : "; ") + std::string("the pile reaches farther than ") +
                   "--max-radius " + fmt("%.0f", s.max_radius_mm) + " mm from the axis along " +
                   dirs(cut_radius);
        if (8 - static_cast<int>(m.cut_directions.size()) < 3 || !s.allow_cut)
            throw VisionError(
                photo.name + ": " + why + (cut_photo.empty() ? "" : ": frame the whole pile") +
                (cut_radius.empty() ? "" : ": raise --max-radius") +
                (s.allow_cut ? " (fewer than 3 whole directions are left)"
                             : " (or --allow-cut to measure the whole directions only)"));
        m.warnings.push_back(why +
                             ": those radii are not measured (null); R_inf and its sd "
                             "are over the " +
                             std::to_string(8 - m.cut_directions.size()) + " whole directions");
        for (int k : m.cut_directions) m.radii_mm[static_cast<std::size_t>(k)] = std::nan("");
    } else if (m.touches_border) {
        m.warnings.push_back(
            "the pile touches the " +
            std::string(touches_photo ? "image border" : "--max-radius view edge") +
            " between the eight directions: the radii are whole, the area is a "
            "lower bound");
    }
    for (int k = 0; k < 8; ++k) {
        const auto kk = static_cast<std::size_t>(k);
        if (std::isfinite(m.radii_mm[kk]) && m.confidence[kk] < 0.15)
            throw VisionError(photo.name + ": no clear edge along r" + std::to_string(k) + " (" +
                              std::to_string(45 * k) + " deg): confidence " +
                              fmt("%.2f", m.confidence[kk]) + ", edge contrast " +
                              fmt("%.1f", m.edge_contrast[kk]) +
                              " sd (the pile and the table look alike there, or the outline "
                              "leaks into a shadow or stray grains): see the overlay");
    }
    // ---- an edge that shows the table through it (clear grains in one layer): the outermost
    // of them can look like the table to every classifier, and the outline then lies a grain or
    // two inside with a clear edge; the edge's own contrast cannot tell, so no direction is
    // reported as reliable
    const std::array<double, 8> seen =
        see_through(v.bgr, mask, v.footprint & ~v.target, c, phi0, grain_px);
    {
        double sum_seen = 0;
        int n_seen = 0;
        for (std::size_t k = 0; k < 8; ++k) {
            m.see_through[k] = std::max(0.0, seen[k]);
            if (seen[k] >= 0) sum_seen += seen[k], ++n_seen;
        }
        m.see_through_mean = n_seen > 0 ? sum_seen / n_seen : 0.0;
    }
    m.translucent_edge = m.see_through_mean > s.see_through_limit;
    std::array<bool, 8> capped{};
    std::optional<RimEdge> rim;
    const double native_px = map.px_per_mm_at(m.center_px);
    if (m.translucent_edge && s.rim_edge &&
        native_px * s.segment.grain_mm >= s.rim_min_px_per_grain)
        rim = rim_edge(photo, map, v, mask, *axis_mm, phi0, s.segment.grain_mm, s.rim_max_mpx, 1.5);
    // the fine view may be coarser than the photo (its size is capped): the rims must still be
    // resolved there
    if (rim && rim->measured && rim->px_per_mm * s.segment.grain_mm >= s.rim_min_px_per_grain) {
        // the edge read from the bead rims at the photo's resolution: a direction keeps its
        // confidence unless the envelope's end is on a spur of stray grains, at the bottom of a
        // notch, or where the picture ends (or the discriminant's end was moved off a spur)
        m.rim_px_per_mm = rim->px_per_mm;
        m.rim_notch_mm = rim->notch_mm;
        std::vector<int> notched, spurs;
        for (int k = 0; k < 8; ++k) {
            const auto kk = static_cast<std::size_t>(k);
            if (!std::isfinite(m.radii_mm[kk])) continue;
            const bool rim_spur = rim->spur_mm[kk] > 0.5 * s.segment.grain_mm;
            const double r = rim_spur ? rim->opened_mm[kk] : rim->radius_mm[kk];
            bool use = std::isfinite(r) && !spur[kk];
            if (use) {
                const double phi = phi0 + k * pi / 4;
                const cv::Point2d d(std::cos(phi), -std::sin(phi));
                const cv::Point2d e = c + std::max(r, m.radii_mm[kk]) * res * d;
                const cv::Point ei(
                    std::clamp(static_cast<int>(std::lround(e.x)), 0, mask.cols - 1),
                    std::clamp(static_cast<int>(std::lround(e.y)), 0, mask.rows - 1));
                // the envelope must end where the picture does not: else the lda's edge, flagged
                use = photo_dist.at<float>(ei) >= grain_px && !radius_zone.at<unsigned char>(ei);
                if (use && r > m.radii_mm[kk]) {
                    m.radii_mm[kk] = r;
                    m.ray_end_px[kk] = map.to_image(*axis_mm + r * d);
                }
            }
            bool reliable = use;
            if (use && rim_spur) spurs.push_back(k), reliable = false;
            if (use && reliable && rim->notch_mm[kk] > s.rim_notch_grains * s.segment.grain_mm)
                notched.push_back(k), reliable = false;
            if (use) m.rim_directions.push_back(k);
            if (!reliable && m.confidence[kk] > translucent_confidence)
                m.confidence[kk] = translucent_confidence, capped[kk] = true;
        }
        if (!rim->outline_mm.empty()) {
            m.outline_px.clear();
            for (const auto& q : rim->outline_mm) m.outline_px.push_back(map.to_image(q));
        }
        m.warnings.push_back(
            fmt("%.0f", 100 * m.see_through_mean) +
            " % of the pile's outer band has the table's colour: its edge grains show the table "
            "through them (clear grains in one layer), so the edge is read from the beads' dark "
            "rims on a view at " +
            fmt("%.1f", rim->px_per_mm) + " px/mm (" + std::to_string(m.rim_directions.size()) +
            " of the whole directions)");
        if (!spurs.empty())
            m.warnings.push_back(dirs(spurs) +
                                 ": the rims there run out along a spur narrower than 1.5 grains "
                                 "(stray grains touching the edge), left out: unreliable "
                                 "(confidence at most " +
                                 fmt("%.2f", translucent_confidence) + ")");
        if (!notched.empty())
            m.warnings.push_back(dirs(notched) +
                                 ": the edge ends in a notch between edge beads (a missing bead, "
                                 "or beads too faint to see): unreliable (confidence at most " +
                                 fmt("%.2f", translucent_confidence) + ")");
        std::vector<int> other;
        for (int k = 0; k < 8; ++k)
            if (std::isfinite(m.radii_mm[static_cast<std::size_t>(k)]) &&
                std::find(m.rim_directions.begin(), m.rim_directions.end(), k) ==
                    m.rim_directions.end())
                other.push_back(k);
        if (!other.empty())
            m.warnings.push_back(dirs(other) +
                                 ": the rims could not be followed there (a spur, or the picture "
                                 "ends): unreliable (confidence at most " +
                                 fmt("%.2f", translucent_confidence) + ")");
    } else if (m.translucent_edge) {
        for (std::size_t k = 0; k < 8; ++k)
            if (std::isfinite(m.radii_mm[k]) && m.confidence[k] > translucent_confidence)
                m.confidence[k] = translucent_confidence, capped[k] = true;
        m.warnings.push_back(
            fmt("%.0f", 100 * m.see_through_mean) +
            " % of the pile's outer band has the table's colour (limit " +
            fmt("%.0f", 100 * s.see_through_limit) +
            " %): its edge grains show the table through them (clear grains in one layer), and "
            "the outermost of them can look like the table to every classifier, the outline "
            "then a grain or two inside" +
            std::string(rim ? " (and no rims of the beads were found)" : "") +
            ": every radius is unreliable (confidence at most " +
            fmt("%.2f", translucent_confidence) +
            "); photograph such grains on dark or coloured paper");
    }
    for (int k = 0; k < 8; ++k) {
        const auto kk = static_cast<std::size_t>(k);
        if (std::isfinite(m.radii_mm[kk]) && m.confidence[kk] < 0.3)
            m.unreliable_directions.push_back(k);
    }
    for (int k = 0; k < 8; ++k)
        if (std::isfinite(m.radii_mm[static_cast<std::size_t>(k)]) &&
            m.confidence[static_cast<std::size_t>(k)] < 0.3 && !capped[static_cast<std::size_t>(k)])
            m.warnings.push_back(
                "r" + std::to_string(k) + " (" + std::to_string(45 * k) + " deg): low confidence " +
                fmt("%.2f", m.confidence[static_cast<std::size_t>(k)]) + " (edge contrast " +
                fmt("%.1f", m.edge_contrast[static_cast<std::size_t>(k)]) +
                " sd): check the overlay");
    double sum = 0, ss = 0;
    int nw = 0;
    for (double r : m.radii_mm)
        if (std::isfinite(r)) sum += r, ++nw;
    m.R_inf_mm = sum / nw;
    for (double r : m.radii_mm)
        if (std::isfinite(r)) ss += (r - m.R_inf_mm) * (r - m.R_inf_mm);
    m.spread_mm = std::sqrt(ss / std::max(1, nw - 1));
    m.Rr = m.R_i_mm > 0 ? (m.R_inf_mm - m.R_i_mm) / m.R_i_mm : std::nan("");
    // last: the specific problems above come first
    if (m.px_per_mm * s.segment.grain_mm < s.sharp_px_per_grain)
        m.warnings.push_back(
            "the photo has " + fmt("%.1f", m.px_per_mm) + " px/mm at the axis (" +
            fmt("%.0f", m.px_per_mm * s.segment.grain_mm) + " px per grain): below " +
            fmt("%.0f", s.sharp_px_per_grain) +
            " px per grain an edge of light or clear grains on a light table can read up to a "
            "grain short without being flagged (vision/README.md, Limitations); photograph at " +
            fmt("%.0f", s.sharp_px_per_grain / s.segment.grain_mm) + " px/mm or more");
    if (m.tube_radius_mm > 0)
        m.tube_px = circle_px(map, *axis_mm, m.tube_radius_mm);
    else if (m.R_i_mm > 0)
        m.tube_px = circle_px(map, *axis_mm, m.R_i_mm);
}

PileMeasurement measure_pile(const Photo& photo, const PileSettings& s) {
    PileMeasurement m;
    try {
        measure_into(photo, s, m);
    } catch (const VisionError& e) {
        m.error = e.what();
        throw PileFailure(e.what(), std::move(m));
    }
    return m;
}

cv::Mat annotate(const Photo& photo, const PileMeasurement& m) {
    cv::Mat out = photo.image.clone();
    const double side = std::max(out.cols, out.rows);
    const int t = std::max(1, static_cast<int>(std::lround(side / 700)));
    const double fs = std::max(0.4, side / 2200);
    constexpr int shift = 4; // sub-pixel drawing
    auto P = [](cv::Point2d p) {
        return cv::Point(static_cast<int>(std::lround(p.x * (1 << shift))),
                         static_cast<int>(std::lround(p.y * (1 << shift))));
    };
    auto poly = [&](const std::vector<cv::Point2d>& pts, const cv::Scalar& col, bool closed) {
        if (pts.size() < 2) return;
        std::vector<cv::Point> q;
        for (const auto& p : pts) q.push_back(P(p));
        cv::polylines(out, std::vector<std::vector<cv::Point>>{q}, closed, col, t, cv::LINE_AA,
                      shift);
    };
    poly(m.target_px, cv::Scalar(255, 0, 255), true);
    poly(m.tube_px, cv::Scalar(255, 255, 0), true);
    poly(m.outline_px, cv::Scalar(0, 255, 0), true);
    auto label = [&](const std::string& s, cv::Point2d at, const cv::Scalar& col) {
        int base = 0;
        const cv::Size sz = cv::getTextSize(s, cv::FONT_HERSHEY_SIMPLEX, fs, t, &base);
        const cv::Point o(static_cast<int>(at.x - sz.width / 2.0),
                          static_cast<int>(at.y + sz.height / 2.0));
        cv::rectangle(out, o + cv::Point(-3, base), o + cv::Point(sz.width + 3, -sz.height - 3),
                      cv::Scalar(0, 0, 0), cv::FILLED);
        cv::putText(out, s, o, cv::FONT_HERSHEY_SIMPLEX, fs, col, t, cv::LINE_AA);
    };
    const bool have_axis = !m.center_source.empty();
    for (int k = 0; k < 8 && have_axis; ++k) {
        const auto kk = static_cast<std::size_t>(k);
        const cv::Point2d e = m.ray_end_px[kk];
        if (e == cv::Point2d(0, 0)) continue; // not measured (the failure came first)
        const bool cut = !std::isfinite(m.radii_mm[kk]);
        const cv::Scalar col =
            cut ? cv::Scalar(0, 0, 255)
                : (m.confidence[kk] < 0.3 ? cv::Scalar(0, 140, 255) : cv::Scalar(0, 220, 255));
        cv::line(out, P(m.center_px), P(e), col, t, cv::LINE_AA, shift);
        cv::circle(out, P(e), (2 * t + 1) << shift, cv::Scalar(0, 0, 255), cv::FILLED, cv::LINE_AA,
                   shift);
        const cv::Point2d dir = e - m.center_px;
        const double n = std::max(1e-9, cv::norm(dir));
        label(std::string("r") + std::to_string(k) + " " +
                  (cut ? std::string("cut") : fmt("%.1f", m.radii_mm[kk])),
              cut ? e - dir * (fs * 60 / n) : e + dir * (fs * 60 / n), col);
    }
    const int arm = 6 * t;
    if (have_axis) {
        cv::line(out, P(m.center_px - cv::Point2d(arm, 0)), P(m.center_px + cv::Point2d(arm, 0)),
                 cv::Scalar(0, 0, 255), t, cv::LINE_AA, shift);
        cv::line(out, P(m.center_px - cv::Point2d(0, arm)), P(m.center_px + cv::Point2d(0, arm)),
                 cv::Scalar(0, 0, 255), t, cv::LINE_AA, shift);
    }
    std::vector<std::string> lines;
    cv::Scalar head_col(255, 255, 255);
    if (!m.error.empty()) {
        // the failure, wrapped to the picture's width
        head_col = cv::Scalar(80, 80, 255);
        std::string cur = "FAILED:";
        std::size_t p = 0;
        while (p < m.error.size()) {
            std::size_t q = m.error.find(' ', p);
            if (q == std::string::npos) q = m.error.size();
            const std::string word = m.error.substr(p, q - p);
            int base = 0;
            if (cv::getTextSize(cur + " " + word, cv::FONT_HERSHEY_SIMPLEX, fs, t, &base).width >
                out.cols - 40)
                lines.push_back(cur), cur = word;
            else
                cur += " " + word;
            p = q + 1;
        }
        lines.push_back(cur);
    } else {
        std::string head =
            "R_inf " + fmt("%.1f", m.R_inf_mm) + " mm, sd " + fmt("%.1f", m.spread_mm) + " mm";
        if (std::isfinite(m.Rr)) head += ", Rr " + fmt("%.2f", m.Rr);
        head += " | axis: " + m.center_source + (m.center_source == "centroid" ? " (weaker)" : "");
        head += " | scale: " + m.scale_source + " " + fmt("%.2f", m.px_per_mm) + " px/mm";
        if (!m.cut_directions.empty())
            head += " | " + std::to_string(m.cut_directions.size()) + " directions cut";
        if (!m.unreliable_directions.empty())
            head += " | " + std::to_string(m.unreliable_directions.size()) + " unreliable" +
                    (m.translucent_edge ? " (see-through edge)" : "");
        lines.push_back(head);
        if (m.center_source == "centroid") head_col = cv::Scalar(0, 160, 255);
        if (!m.cut_directions.empty() || !m.unreliable_directions.empty())
            head_col = cv::Scalar(0, 160, 255);
    }
    int y = 10;
    for (const auto& ln : lines) {
        int base = 0;
        const cv::Size sz = cv::getTextSize(ln, cv::FONT_HERSHEY_SIMPLEX, fs, t, &base);
        cv::rectangle(out, cv::Point(0, y - 10),
                      cv::Point(sz.width + 20, y + sz.height + base + 10), cv::Scalar(0, 0, 0),
                      cv::FILLED);
        cv::putText(out, ln, cv::Point(10, y + sz.height), cv::FONT_HERSHEY_SIMPLEX, fs, head_col,
                    t, cv::LINE_AA);
        y += sz.height + base + 10;
    }
    return out;
}

} // namespace pilelab::vision

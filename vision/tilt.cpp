// SPDX-License-Identifier: MIT
// Tilt test from a side-view video (see tilt.h).
#include "vision/tilt.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <numeric>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "data/experiment_table.h"
#include "vision/photo.h"
#include "vision/segment.h"

namespace pilelab::vision {
namespace {

constexpr double pi = 3.14159265358979323846;
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

/// A cell that is one finite decimal number and nothing else (blanks around it aside): not
/// "45abc", "0x1A" (std::stod reads it as 26) or "nan".
bool decimal(const std::string& cell, double* v) {
    const auto a = cell.find_first_not_of(" \t\r");
    if (a == std::string::npos) return false;
    const char* end = cell.data() + cell.find_last_not_of(" \t\r") + 1;
    const char* at = cell.data() + a;
    if (*at == '+' && end - at > 1 && at[1] != '-') ++at; // "+25" (from_chars takes "-" only)
    const auto [stop, ec] = std::from_chars(at, end, *v); // chars_format::general: no hex
    return ec == std::errc() && stop == end && std::isfinite(*v);
}

// ---------------------------------------------------------------- frame sources

class FrameSource {
public:
    virtual ~FrameSource() = default;
    /// Next frame as 8-bit BGR; false at the end.
    virtual bool next(cv::Mat& bgr) = 0;
    virtual void rewind() = 0;
};

class MemorySource final : public FrameSource {
public:
    explicit MemorySource(const std::vector<cv::Mat>& f) : f_(f) {}
    bool next(cv::Mat& bgr) override {
        if (i_ >= f_.size()) return false;
        const cv::Mat& m = f_[i_++];
        if (m.channels() == 1)
            cv::cvtColor(m, bgr, cv::COLOR_GRAY2BGR);
        else
            bgr = m;
        return true;
    }
    void rewind() override { i_ = 0; }

private:
    const std::vector<cv::Mat>& f_;
    std::size_t i_ = 0;
};

class VideoSource final : public FrameSource {
public:
    explicit VideoSource(std::string path) : path_(std::move(path)) { rewind(); }
    bool next(cv::Mat& bgr) override { return cap_.read(bgr) && !bgr.empty(); }
    void rewind() override {
        cap_.release();
        // FFmpeg reads the lab's containers (AVI, MP4, MOV; MJPG, H.264); letting OpenCV try
        // GStreamer first printed its pipeline warnings before our message for a bad file
        if (!cap_.open(path_, cv::CAP_FFMPEG) || !cap_.isOpened())
            throw VisionError(path_ +
                              ": cannot open the video (not a video OpenCV/FFmpeg can read)");
    }
    double fps() { return cap_.get(cv::CAP_PROP_FPS); }

private:
    std::string path_;
    cv::VideoCapture cap_;
};

class FolderSource final : public FrameSource {
public:
    explicit FolderSource(const std::string& dir) : dir_(dir) {
        namespace fs = std::filesystem;
        for (const auto& e : fs::directory_iterator(dir)) {
            if (!e.is_regular_file()) continue;
            std::string ext = e.path().extension().string();
            std::transform(ext.begin(), ext.end(), ext.begin(),
                           [](unsigned char c) { return std::tolower(c); });
            if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" ||
                ext == ".tif" || ext == ".tiff")
                files_.push_back(e.path().string());
        }
        std::sort(files_.begin(), files_.end());
        if (files_.empty())
            throw VisionError(dir + ": no image files (png, jpg, bmp, tif) in the folder");
    }
    bool next(cv::Mat& bgr) override {
        if (i_ >= files_.size()) return false;
        bgr = cv::imread(files_[i_], cv::IMREAD_COLOR);
        if (bgr.empty()) throw VisionError(files_[i_] + ": cannot read the frame");
        ++i_;
        return true;
    }
    void rewind() override { i_ = 0; }

private:
    std::string dir_;
    std::vector<std::string> files_;
    std::size_t i_ = 0;
};

// ---------------------------------------------------------------- plate

struct PlateLine {
    bool ok = false;
    cv::Point2d q, u;            ///< a point on the centre line, unit direction (u.x > 0)
    double theta_deg = 0;        ///< atan2(-u.y, u.x): counter-clockwise on screen
    double a_min = 0, a_max = 0; ///< extent along u from q (px)
    double width = 0;            ///< thickness (px)
};

/// The centre line of one dark blob: a line through the centres of its cross-sections (bins a
/// few px long), leaving out the sections much thicker than the plate (a dark cart standing on
/// it, the lifting arm, a support) or much thinner (its ends).
PlateLine fit_bar(const std::vector<cv::Point>& pts, cv::Size img) {
    PlateLine pl;
    if (pts.size() < 50) return pl;
    std::vector<cv::Point2f> fp;
    const std::size_t stride = std::max<std::size_t>(1, pts.size() / 20000);
    for (std::size_t i = 0; i < pts.size(); i += stride) fp.emplace_back(pts[i]);
    cv::Vec4f l;
    cv::fitLine(fp, l, cv::DIST_HUBER, 0, 0.01, 0.001);
    cv::Point2d u(l[0], l[1]), q(l[2], l[3]);
    if (u.x < 0) u = -u;
    double len = 0, kept = 0;
    for (int it = 0; it < 3; ++it) {
        const cv::Point2d nrm(-u.y, u.x);
        double a0 = 1e300, a1 = -1e300;
        for (const auto& p : pts) {
            const double a = (cv::Point2d(p) - q).dot(u);
            a0 = std::min(a0, a), a1 = std::max(a1, a);
        }
        len = a1 - a0 + 1;
        const int nb = std::clamp(static_cast<int>(len / 3), 8, 600);
        struct Bin {
            double n = 0, sa = 0, sb = 0, lo = 1e300, hi = -1e300;
        };
        std::vector<Bin> bins(static_cast<std::size_t>(nb));
        for (const auto& p : pts) {
            const cv::Point2d d = cv::Point2d(p) - q;
            const double a = d.dot(u), b = d.dot(nrm);
            auto& B = bins[static_cast<std::size_t>(
                std::clamp(static_cast<int>((a - a0) / len * nb), 0, nb - 1))];
            B.n += 1, B.sa += a, B.sb += b, B.lo = std::min(B.lo, b), B.hi = std::max(B.hi, b);
        }
        std::vector<double> th;
        for (const auto& B : bins)
            if (B.n > 0) th.push_back(B.hi - B.lo + 1);
        if (th.size() < 4) return pl;
        std::nth_element(th.begin(), th.begin() + static_cast<long>(th.size() / 2), th.end());
        const double med = th[th.size() / 2];
        double sw = 0, sa = 0, sb = 0, saa = 0, sab = 0, amin = 1e300, amax = -1e300;
        kept = 0;
        for (const auto& B : bins) {
            if (B.n <= 0) continue;
            const double t = B.hi - B.lo + 1;
            if (t > 1.25 * med + 2 || t < 0.6 * med) continue;
            const double a = B.sa / B.n, b = B.sb / B.n, w = B.n;
            sw += w, sa += w * a, sb += w * b, saa += w * a * a, sab += w * a * b;
            amin = std::min(amin, a), amax = std::max(amax, a);
            kept += 1;
        }
        if (kept < 4) return pl;
        const double am = sa / sw, bm = sb / sw, var = saa / sw - am * am;
        const double beta = var > 1e-9 ? (sab / sw - am * bm) / var : 0.0;
        q = q + am * u + bm * nrm;
        u = u + beta * nrm;
        u *= 1.0 / cv::norm(u);
        pl.width = med;
        pl.a_min = amin - am, pl.a_max = amax - am;
        kept /= static_cast<double>(th.size());
    }
    pl.u = u;
    pl.q = q;
    pl.theta_deg = std::atan2(-u.y, u.x) * 180 / pi;
    pl.ok = len > 6 * pl.width && len > 0.2 * std::max(img.width, img.height) && kept >= 0.4;
    return pl;
}

/// The plate: the long thin dark blob (pixels below T), the one nearest the previous frame's
/// plate when there is one, else the longest.
PlateLine plate_line(const cv::Mat& gray, int T, const PlateLine* prev = nullptr) {
    const cv::Mat mask = gray < T;
    cv::Mat labels, st, cen;
    const int n = cv::connectedComponentsWithStats(mask, labels, st, cen, 8, CV_32S);
    std::vector<int> order;
    for (int i = 1; i < n; ++i)
        if (st.at<int>(i, cv::CC_STAT_AREA) >= 50) order.push_back(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        return st.at<int>(a, cv::CC_STAT_AREA) > st.at<int>(b, cv::CC_STAT_AREA);
    });
    if (order.size() > 5) order.resize(5);
    PlateLine best;
    double best_score = 1e300;
    for (int i : order) {
        const cv::Rect box(st.at<int>(i, cv::CC_STAT_LEFT), st.at<int>(i, cv::CC_STAT_TOP),
                           st.at<int>(i, cv::CC_STAT_WIDTH), st.at<int>(i, cv::CC_STAT_HEIGHT));
        std::vector<cv::Point> pts;
        cv::findNonZero(labels(box) == i, pts);
        for (auto& p : pts) p += box.tl();
        // a table or bench along the bottom of the frame is not a plate seen edge-on
        int bottom = 0;
        for (const auto& p : pts) bottom += p.y >= gray.rows - 2;
        if (bottom > 0.1 * gray.cols) continue;
        const PlateLine pl = fit_bar(pts, gray.size());
        if (!pl.ok) continue;
        const double score = prev ? std::abs((prev->q - pl.q).dot(cv::Point2d(-pl.u.y, pl.u.x))) +
                                        10 * std::abs(prev->theta_deg - pl.theta_deg)
                                  : -(pl.a_max - pl.a_min);
        if (score < best_score) best_score = score, best = pl;
    }
    return best;
}

/// Threshold separating the plate: the lower of two nested Otsu splits that yields a long
/// thin dark blob.
int plate_threshold(const cv::Mat& gray) {
    const int t1 = static_cast<int>(std::ceil(otsu_threshold(gray)));
    const int t2 = static_cast<int>(std::ceil(otsu_threshold(gray, gray < t1)));
    for (int t : {t2, t1})
        if (plate_line(gray, t).ok) return t;
    return -1;
}

// ---------------------------------------------------------------- cart

/// The cart's colour against the wall behind it and against the plate under it: two Fisher
/// discriminants on BGR, each scaled so that p = w . bgr - s_bg is 0 at the other class's mean
/// and 1 at the cart's (two, because a grey cart lies between a dark plate and a light wall,
/// which one linear split cannot separate). A blurred edge mixes two colours linearly, so
/// min(p_wall, p_plate) is the cart's coverage of a pixel and the coverage-weighted centroid
/// is sub-pixel.
struct CartModel {
    cv::Vec3d w[2];      ///< against the wall, against the plate
    double s_bg[2] = {}; ///< p_j = w_j . bgr - s_bg_j; the cart's coverage is min(p_0, p_1)
    double dprime = 0;   ///< the smaller of the two separations
    cv::Rect box;        ///< in frame 0 (image px)
    double area = 0;     ///< p > 0.5 pixels in frame 0
};

struct CartHit {
    bool found = false, at_border = false;
    cv::Point2d c; ///< p-weighted centroid (image px)
    double area = 0;
    cv::Rect box;
};

cv::Mat coverage(const cv::Mat& bgr, const CartModel& m) {
    cv::Mat f, p[2];
    bgr.convertTo(f, CV_32F);
    for (int j = 0; j < 2; ++j) {
        const cv::Matx13f W(static_cast<float>(m.w[j][0]), static_cast<float>(m.w[j][1]),
                            static_cast<float>(m.w[j][2]));
        cv::transform(f, p[j], W);
        p[j] -= m.s_bg[j];
    }
    return cv::min(p[0], p[1]);
}

/// The cart in the window `win` of a frame: the largest component of p > 0.5 (at least
/// `min_area` px), its p-weighted centroid.
CartHit locate(const cv::Mat& frame, const CartModel& m, cv::Rect win, double min_area,
               int join_px) {
    CartHit h;
    win &= cv::Rect(0, 0, frame.cols, frame.rows);
    if (win.width < 4 || win.height < 4) return h;
    const cv::Mat p = coverage(frame(win), m);
    cv::Mat bin = p > 0.5;
    // thin lines of mixed colour (the blurred edge between a dark plate and a light wall can
    // look like a grey cart) go; then a printed pattern breaks the cart into pieces: join what lies
    // closer than join_px
    cv::morphologyEx(bin, bin, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    cv::Mat joined;
    const int k = std::max(3, join_px) | 1;
    cv::morphologyEx(bin, joined, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
    cv::Mat labels, st, cen;
    const int n = cv::connectedComponentsWithStats(joined, labels, st, cen, 8, CV_32S);
    int pick = 0, jarea = 0;
    for (int i = 1; i < n; ++i)
        if (st.at<int>(i, cv::CC_STAT_AREA) > jarea)
            jarea = st.at<int>(i, cv::CC_STAT_AREA), pick = i;
    if (pick == 0) return h;
    const cv::Mat comp = labels == pick;
    const int area = cv::countNonZero(comp & bin);
    if (area < min_area) return h;
    cv::Mat near;
    cv::dilate(comp, near, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(7, 7)));
    double sw = 0, sx = 0, sy = 0;
    for (int y = 0; y < p.rows; ++y) {
        const float* pr = p.ptr<float>(y);
        const unsigned char* nr = near.ptr<unsigned char>(y);
        for (int x = 0; x < p.cols; ++x)
            if (nr[x]) {
                const double w = std::clamp(static_cast<double>(pr[x]), 0.0, 1.0);
                sw += w, sx += w * x, sy += w * y;
            }
    }
    h.found = sw > 0;
    h.c = cv::Point2d(win.x + sx / sw, win.y + sy / sw);
    h.area = area;
    h.box = cv::Rect(st.at<int>(pick, cv::CC_STAT_LEFT) + win.x,
                     st.at<int>(pick, cv::CC_STAT_TOP) + win.y, st.at<int>(pick, cv::CC_STAT_WIDTH),
                     st.at<int>(pick, cv::CC_STAT_HEIGHT));
    h.at_border = h.box.x <= 1 || h.box.y <= 1 || h.box.br().x >= frame.cols - 1 ||
                  h.box.br().y >= frame.rows - 1;
    return h;
}

/// Frame 0: the cart standing on the plate (or inside `given`) and its colour model. The
/// frame is rotated so the plate is level; in the band above it each pixel is compared with
/// its column's median colour (the wall behind, lighting gradients included); the cart is the
/// largest blob unlike it whose bottom rests on the plate.
CartModel find_cart(const cv::Mat& bgr, const PlateLine& pl, const std::optional<cv::Rect>& given,
                    const std::function<VisionError(const std::string&)>& fail) {
    const double len = pl.a_max - pl.a_min;
    const double band_h = std::max(20.0, 0.35 * len);
    // band coordinates: x along the plate from its lower-left end, y down; the plate's upper
    // face at y = top
    const int bw = static_cast<int>(len), bh = static_cast<int>(band_h + pl.width);
    const int top = static_cast<int>(band_h);
    const cv::Point2d up(pl.u.y, -pl.u.x); // the plate's upper side on screen
    const cv::Point2d o = pl.q + pl.a_min * pl.u + (0.5 * pl.width + band_h) * up;
    // image point = o + x u - y up
    cv::Matx23d to_img(pl.u.x, -up.x, o.x, pl.u.y, -up.y, o.y);
    cv::Mat band;
    cv::warpAffine(bgr, band, cv::Mat(to_img), cv::Size(bw, bh),
                   cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT,
                   cv::Scalar(-1, -1, -1));
    cv::Mat inside;
    cv::warpAffine(cv::Mat(bgr.size(), CV_8U, cv::Scalar(255)), inside, cv::Mat(to_img),
                   cv::Size(bw, bh), cv::INTER_NEAREST | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT,
                   cv::Scalar(0));
    cv::Mat cart = cv::Mat::zeros(band.size(), CV_8U);
    if (given) {
        // the given box (image px) in band coordinates
        std::vector<cv::Point> poly;
        const cv::Rect& b = *given;
        for (const cv::Point2d c :
             {cv::Point2d(b.x, b.y), cv::Point2d(b.x + b.width, b.y),
              cv::Point2d(b.x + b.width, b.y + b.height), cv::Point2d(b.x, b.y + b.height)}) {
            const cv::Point2d d = c - o;
            poly.emplace_back(static_cast<int>(d.dot(pl.u)), static_cast<int>(-d.dot(up)));
        }
        cv::fillConvexPoly(cart, poly, cv::Scalar(255));
        cv::erode(cart, cart, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
        if (cv::countNonZero(cart & inside) < 30)
            throw fail("--cart: the box is not on the plate in the first frame");
    } else {
        // per column: median colour of the band above the plate
        const int rows = top;
        if (rows < 10) throw fail("no room above the plate in the first frame to look for a cart");
        cv::Mat diff(rows, bw, CV_32F, cv::Scalar(0));
        std::vector<int> v;
        for (int x = 0; x < bw; ++x)
            for (int ch = 0; ch < 3; ++ch) {
                v.clear();
                for (int y = 0; y < rows; ++y)
                    if (inside.at<unsigned char>(y, x)) v.push_back(band.at<cv::Vec3b>(y, x)[ch]);
                if (v.size() < 5) continue;
                std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
                const double med = v[v.size() / 2];
                for (int y = 0; y < rows; ++y) {
                    const double e = band.at<cv::Vec3b>(y, x)[ch] - med;
                    diff.at<float>(y, x) += static_cast<float>(e * e);
                }
            }
        cv::sqrt(diff, diff);
        cv::blur(diff, diff, cv::Size(3, 3));
        const cv::Mat in_top = inside(cv::Rect(0, 0, bw, rows));
        // noise level of the wall: MAD of the difference; threshold above Otsu and noise
        std::vector<float> dv;
        for (int y = 0; y < rows; y += 2)
            for (int x = 0; x < bw; x += 2)
                if (in_top.at<unsigned char>(y, x)) dv.push_back(diff.at<float>(y, x));
        if (dv.size() < 20)
            throw fail("no room above the plate in the first frame to look for a cart");
        std::nth_element(dv.begin(), dv.begin() + static_cast<long>(dv.size() / 2), dv.end());
        const double thr = std::max(otsu_threshold(diff, in_top), 4.0 * dv[dv.size() / 2] + 6);
        cv::Mat bin = (diff > thr) & in_top;
        cv::morphologyEx(bin, bin, cv::MORPH_OPEN,
                         cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
        cv::morphologyEx(bin, bin, cv::MORPH_CLOSE,
                         cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
        cv::Mat labels, st, cen;
        const int n = cv::connectedComponentsWithStats(bin, labels, st, cen, 8, CV_32S);
        int pick = 0, area = 0;
        const int gap = std::max(4, static_cast<int>(0.08 * band_h));
        for (int i = 1; i < n; ++i) {
            const int bottom = st.at<int>(i, cv::CC_STAT_TOP) + st.at<int>(i, cv::CC_STAT_HEIGHT);
            if (bottom >= rows - gap && st.at<int>(i, cv::CC_STAT_HEIGHT) >= 6 &&
                st.at<int>(i, cv::CC_STAT_WIDTH) >= 6 && st.at<int>(i, cv::CC_STAT_AREA) > area)
                area = st.at<int>(i, cv::CC_STAT_AREA), pick = i;
        }
        if (pick == 0 || area < 100)
            throw fail("no cart found in the first frame: looked for a blob standing on the "
                       "plate's upper face whose colour differs from the wall behind it (give its "
                       "box with --cart X,Y,W,H)");
        cart(cv::Rect(0, 0, bw, rows)).setTo(255, labels == pick);
        cv::erode(cart, cart, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
    }
    // colour statistics: the cart, the wall above the plate and the plate around it
    cv::Mat around;
    cv::dilate(cart, around, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9)));
    around = ~around & inside;
    cv::Mat wall_m = around.clone(), plate_m = around.clone();
    wall_m(cv::Rect(0, std::max(0, top - 2), bw, bh - std::max(0, top - 2))).setTo(0);
    plate_m(cv::Rect(0, 0, bw, std::min(bh, top + 2))).setTo(0);
    auto stats = [&](const cv::Mat& m, cv::Vec3d& mean, cv::Matx33d& cov) {
        std::vector<cv::Vec3d> px;
        for (int y = 0; y < band.rows; ++y)
            for (int x = 0; x < band.cols; ++x)
                if (m.at<unsigned char>(y, x)) {
                    const cv::Vec3b b = band.at<cv::Vec3b>(y, x);
                    px.emplace_back(b[0], b[1], b[2]);
                }
        mean = {0, 0, 0};
        cov = cv::Matx33d::zeros();
        for (const auto& c : px) mean += c;
        const double n = static_cast<double>(px.size());
        if (n < 2) return n;
        mean *= 1.0 / n;
        for (const auto& c : px) {
            const cv::Vec3d d = c - mean;
            cov += d * d.t();
        }
        cov *= 1.0 / n;
        return n;
    };
    cv::Vec3d mc;
    cv::Matx33d cc;
    if (stats(cart, mc, cc) < 20) throw fail("no cart found in the first frame (too few pixels)");
    CartModel m;
    m.dprime = 1e300;
    for (int j = 0; j < 2; ++j) {
        cv::Vec3d mb;
        cv::Matx33d cb;
        if (stats(j == 0 ? wall_m : plate_m, mb, cb) < 20)
            throw fail(j == 0 ? "no wall visible above the plate around the cart"
                              : "the plate under the cart is too thin to see its colour");
        const cv::Matx33d S = cc + cb + cv::Matx33d::eye() * 1.0;
        const cv::Vec3d w = S.inv() * (mc - mb);
        const double span = w.dot(mc - mb);
        m.w[j] = w * (1.0 / span);
        m.s_bg[j] = m.w[j].dot(mb);
        m.dprime = std::min(m.dprime, std::sqrt(2 * span));
    }
    // how many surrounding pixels look like the cart
    cv::Mat like_m = coverage(band, m) > 0.5;
    cv::morphologyEx(like_m, like_m, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    // ... along the cart's path: the strip above the plate up to 1.5 cart heights
    cv::Mat path = cv::Mat::zeros(band.size(), CV_8U);
    {
        const cv::Rect cr = cv::boundingRect(cart);
        const int y0 = std::max(0, top - static_cast<int>(1.5 * (top - cr.y)));
        path(cv::Rect(0, y0, band.cols, band.rows - y0)).setTo(255);
    }
    const int like = cv::countNonZero(like_m & around & path),
              total = std::max(1, cv::countNonZero(around & path));
    if (m.dprime < 1.5 || like > 0.02 * total)
        throw fail("the cart's colour does not stand out from the wall and plate around it "
                   "(separation d' = " +
                   fmt("%.1f", m.dprime) + ", " + fmt("%.1f", 100.0 * like / total) +
                   " % of the surroundings look like it): a uniformly coloured cart that "
                   "contrasts with the wall is needed");
    // the box in the image
    cv::Rect bb = cv::boundingRect(cart);
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const cv::Point2d c : {cv::Point2d(bb.x, bb.y), cv::Point2d(bb.br().x, bb.y),
                                cv::Point2d(bb.br()), cv::Point2d(bb.x, bb.br().y)}) {
        const cv::Point2d q = o + c.x * pl.u - c.y * up;
        x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x),
        y1 = std::max(y1, q.y);
    }
    m.box = cv::Rect(cv::Point(static_cast<int>(x0) - 4, static_cast<int>(y0) - 4),
                     cv::Point(static_cast<int>(x1) + 5, static_cast<int>(y1) + 5));
    const CartHit h = locate(bgr, m, m.box, 30, std::min(m.box.width, m.box.height) / 4);
    if (!h.found) throw fail("no cart found in the first frame (its colour model finds nothing)");
    m.area = h.area;
    m.box = h.box;
    return m;
}

// ---------------------------------------------------------------- onset

struct Onset {
    double frame = nan; ///< fractional frame of t0
    int threshold_frame = -1;
    double noise = 0;
};

/// Least-squares line a + b j through d over frames [j0, j1).
void rest_line(const std::vector<double>& d, int j0, int j1, double* a, double* b) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0, m = 0;
    for (int j = j0; j < j1; ++j) {
        const double y = d[static_cast<std::size_t>(j)];
        sx += j, sy += y, sxx += double(j) * j, sxy += j * y, m += 1;
    }
    const double den = m * sxx - sx * sx;
    *b = m >= 2 && std::abs(den) > 1e-12 ? (m * sxy - sx * sy) / den : 0.0;
    *a = m > 0 ? (sy - *b * sx) / m : 0.0;
}

/// The onset of the slide. At rest the measured displacement may drift slowly in proportion
/// to the angle turned (a hinge not exactly where it was fitted), so the rest is a line in the
/// frame index, not a constant. The threshold frame is the first where the displacement
/// exceeds the line through the preceding rest frames by `thr` for `hold` frames; then
/// d_j = c0 + c1 j + A max(j - t0, 0)^2 + B max(j - t0, 0)^3 (A, B >= 0: the acceleration at
/// the onset and its growth as the plate keeps rising) is fitted to the rest before and the
/// first frames of the slide (t0 by search, the rest by linear least squares for each t0).
Onset find_onset(const std::vector<double>& d, double thr, int hold, double fps,
                 std::string* problem) {
    Onset o;
    int n = static_cast<int>(d.size());
    int nf = 0; // tracking stops at the first loss
    while (nf < n && std::isfinite(d[static_cast<std::size_t>(nf)])) ++nf;
    const std::string lost = nf < n ? "; the cart was lost from frame " + std::to_string(nf) +
                                          " (t = " + fmt("%.2f", nf / fps) +
                                          " s: out of the picture, hidden, or unlike frame 0)"
                                    : std::string();
    n = nf;
    if (n < 8) {
        *problem = "the cart could be followed for only " + std::to_string(n) + " frames" + lost;
        return o;
    }
    constexpr int W = 60; // rest frames for the drift line
    double mx = 0;
    for (int i = 1; i + hold <= n; ++i) {
        double a = 0, b = 0;
        if (i < 8) {
            a = d[0];
        } else {
            rest_line(d, std::max(0, i - W), i, &a, &b);
        }
        bool all = true;
        for (int j = i; j < i + hold; ++j) {
            const double e = d[static_cast<std::size_t>(j)] - a - b * j;
            all = all && e > thr;
            if (j == i) mx = std::max(mx, e);
        }
        if (all) {
            o.threshold_frame = i;
            break;
        }
    }
    if (o.threshold_frame < 0) {
        *problem = "the cart never slides (largest displacement down the plate " + fmt("%.1f", mx) +
                   " px beyond its rest, threshold " + fmt("%.1f", thr) + " px for " +
                   std::to_string(hold) + " frames)" + lost;
        return o;
    }
    const int it = o.threshold_frame;
    if (it < 8) {
        *problem = "the cart slides from the first frames: start the video before the slide";
        return o;
    }
    double la = 0, lb = 0;
    const int r0 = std::max(0, it - W);
    rest_line(d, r0, it, &la, &lb);
    std::vector<double> dev;
    for (int j = r0; j < it; ++j)
        dev.push_back(std::abs(d[static_cast<std::size_t>(j)] - la - lb * j));
    std::nth_element(dev.begin(), dev.begin() + static_cast<long>(dev.size() / 2), dev.end());
    o.noise = std::max(0.02, 1.4826 * dev[dev.size() / 2]);
    int quiet = it - 1;
    while (quiet > r0 && d[static_cast<std::size_t>(quiet)] - la - lb * quiet > 3 * o.noise)
        --quiet;
    const double d_hi = std::max(20.0, 12 * thr);
    const int first = std::max(0, quiet - 25);
    int last = quiet + 1;
    while (last + 1 < n && last - quiet < 15 &&
           d[static_cast<std::size_t>(last)] - la - lb * last < d_hi)
        ++last;
    if (last - quiet < 2 || last >= n) {
        *problem = "too few frames of the slide to extrapolate its start" + lost;
        return o;
    }
    double best = 1e300;
    const double jc = quiet; // centre of the line term (conditioning)
    for (double t0 = std::max(first + 2.0, quiet - 1.0); t0 <= it; t0 += 0.01) {
        // normal equations of [1, j - jc, tau^2, tau^3]; the full model, else a reduced one
        cv::Matx44d S = cv::Matx44d::zeros();
        cv::Vec4d r(0, 0, 0, 0);
        double yy = 0;
        for (int j = first; j <= last; ++j) {
            const double tau = std::max(0.0, j - t0), y = d[static_cast<std::size_t>(j)];
            const cv::Vec4d bj(1, j - jc, tau * tau, tau * tau * tau);
            S += bj * bj.t();
            r += y * bj;
            yy += y * y;
        }
        for (const auto& use :
             {cv::Vec4d(1, 1, 1, 1), cv::Vec4d(1, 1, 1, 0), cv::Vec4d(1, 1, 0, 1)}) {
            cv::Matx44d A = cv::Matx44d::eye();
            cv::Vec4d rhs(0, 0, 0, 0);
            for (int a = 0; a < 4; ++a) {
                if (use[a] == 0) continue;
                rhs[a] = r[a];
                for (int c = 0; c < 4; ++c) A(a, c) = use[c] != 0 ? S(a, c) : (a == c ? 1.0 : 0.0);
            }
            cv::Vec4d x;
            if (!cv::solve(A, rhs, x, cv::DECOMP_CHOLESKY)) continue;
            if (x[2] < 0 || x[3] < 0 || (x[2] == 0 && x[3] == 0)) continue;
            const double sse = yy - 2 * x.dot(r) + x.dot(S * x);
            if (sse < best) best = sse, o.frame = t0;
            break;
        }
    }
    if (!std::isfinite(o.frame)) *problem = "the slide's start could not be fitted";
    return o;
}

/// Plate angle at a fractional frame: local linear fit of the measured angles.
double angle_at(const std::vector<double>& theta, double frame) {
    const int n = static_cast<int>(theta.size());
    const int c = static_cast<int>(std::lround(frame));
    const int a = std::max(0, c - 15), b = std::min(n - 1, c + 15);
    double sx = 0, sy = 0, sxx = 0, sxy = 0, m = 0;
    for (int i = a; i <= b; ++i) {
        sx += i, sy += theta[static_cast<std::size_t>(i)], sxx += double(i) * i,
            sxy += i * theta[static_cast<std::size_t>(i)], m += 1;
    }
    const double den = m * sxx - sx * sx;
    if (m < 2 || std::abs(den) < 1e-12)
        return theta[static_cast<std::size_t>(std::clamp(c, 0, n - 1))];
    const double slope = (m * sxy - sx * sy) / den, icept = (sy - slope * sx) / m;
    return icept + slope * frame;
}

/// Angle of an inclinometer log at time t (s): local linear fit of the samples within
/// +-0.5 s (at least the two nearest).
double log_angle_at(const AngleLog& log, double t) {
    std::vector<std::size_t> use;
    for (std::size_t i = 0; i < log.t_s.size(); ++i)
        if (std::abs(log.t_s[i] - t) <= 0.5) use.push_back(i);
    if (use.size() < 2) {
        std::vector<std::size_t> idx(log.t_s.size());
        std::iota(idx.begin(), idx.end(), 0);
        std::partial_sort(idx.begin(), idx.begin() + 2, idx.end(), [&](auto a, auto b) {
            return std::abs(log.t_s[a] - t) < std::abs(log.t_s[b] - t);
        });
        use.assign(idx.begin(), idx.begin() + 2);
    }
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double m = static_cast<double>(use.size());
    for (std::size_t i : use) {
        const double x = log.t_s[i] - t, y = log.angle_deg[i];
        sx += x, sy += y, sxx += x * x, sxy += x * y;
    }
    const double den = m * sxx - sx * sx;
    if (std::abs(den) < 1e-12) return sy / m;
    const double slope = (m * sxy - sx * sy) / den;
    return (sy - slope * sx) / m;
}

// ---------------------------------------------------------------- analysis

TiltTrial analyse(FrameSource& src, double fps, const TiltSettings& s, const std::string& name) {
    s.validate();
    TiltTrial tr;
    tr.source = name;
    tr.kind = "video";
    tr.fps = fps > 0 ? fps : 1.0;
    const std::function<VisionError(const std::string&)> fail = [&](const std::string& what) {
        return VisionError(name + ": " + what);
    };
    std::optional<AngleLog> log;
    if (!s.angle_log.empty()) log = read_angle_log(s.angle_log);

    // one pass: the plate line and the cart's centroid in every frame
    std::vector<PlateLine> lines;
    std::vector<cv::Point2d> cart_c;
    std::vector<char> cart_ok;
    CartModel cart;
    int T = -1;
    cv::Size size;
    cv::Mat f, g;
    cv::Point2d v(0, 0);
    bool tracking = true;
    int lost_at = -1;
    while (src.next(f)) {
        const int i = static_cast<int>(lines.size());
        if (f.channels() == 1) cv::cvtColor(f, f, cv::COLOR_GRAY2BGR);
        cv::cvtColor(f, g, cv::COLOR_BGR2GRAY);
        if (i == 0) {
            size = g.size();
            T = plate_threshold(g);
            if (T < 0)
                throw fail("no plate found in the first frame: looked for a long thin dark bar "
                           "seen edge-on (at least 20 % of the frame long, 6 times longer than "
                           "thick, darker than what surrounds it)");
        } else if (g.size() != size) {
            throw fail("frame " + std::to_string(i) + " has a different size");
        }
        PlateLine pl = plate_line(g, T, i > 0 ? &lines.back() : nullptr);
        if (!pl.ok && i > 0) {
            const int t = plate_threshold(g); // the exposure may have changed
            if (t > 0) pl = plate_line(g, t, &lines.back());
        }
        if (!pl.ok)
            throw fail("plate lost in frame " + std::to_string(i) +
                       " (no long thin dark bar near the previous frame's plate)");
        if (i > 0 && std::abs(pl.theta_deg - lines.back().theta_deg) > 5)
            throw fail("the plate jumps by " +
                       fmt("%.1f", std::abs(pl.theta_deg - lines.back().theta_deg)) +
                       " deg between frames " + std::to_string(i - 1) + " and " +
                       std::to_string(i) + ": another dark bar was taken for it");
        lines.push_back(pl);
        if (i == 0) cart = find_cart(f, pl, s.cart_box, fail);
        CartHit h;
        if (tracking) {
            const cv::Point2d pc = i == 0 ? cv::Point2d(cart.box.x + cart.box.width / 2.0,
                                                        cart.box.y + cart.box.height / 2.0)
                                          : cart_c.back() + v;
            for (double grow = 1; grow <= 2.5; grow += 1.5) {
                const double hw = grow * (0.65 * cart.box.width + std::abs(v.x) + 8),
                             hh = grow * (0.65 * cart.box.height + std::abs(v.y) + 8);
                const cv::Rect win(static_cast<int>(pc.x - hw), static_cast<int>(pc.y - hh),
                                   static_cast<int>(2 * hw), static_cast<int>(2 * hh));
                h = locate(f, cart, win, 0.3 * cart.area,
                           std::min(cart.box.width, cart.box.height) / 4);
                const cv::Rect clipped = win & cv::Rect(0, 0, f.cols, f.rows);
                const bool at_win =
                    h.found && (h.box.x <= clipped.x || h.box.y <= clipped.y ||
                                h.box.br().x >= clipped.br().x || h.box.br().y >= clipped.br().y);
                if (!at_win || h.at_border) break;
            }
            if (!h.found || h.at_border || h.area < 0.75 * cart.area || h.area > 1.35 * cart.area) {
                tracking = false;
                lost_at = i;
            }
        }
        if (tracking) {
            if (i > 0) v = h.c - cart_c.back();
            cart_c.push_back(h.c);
        } else {
            cart_c.emplace_back(nan, nan);
        }
    }
    if (lines.size() < 10)
        throw fail(lines.empty() ? std::string("no frames")
                                 : "only " + std::to_string(lines.size()) + " frames");
    tr.frames = static_cast<int>(lines.size());
    // rotation sense: the plate rises to the right (counter-clockwise, sgn +1) or to the left
    const auto far = std::max_element(lines.begin(), lines.end(), [](const auto& a, const auto& b) {
        return std::abs(a.theta_deg) < std::abs(b.theta_deg);
    });
    const double sgn = far->theta_deg >= 0 ? 1.0 : -1.0;
    double th_lo = 1e9, th_hi = -1e9;
    for (const auto& l : lines) {
        tr.theta_deg.push_back(sgn * l.theta_deg - s.protractor_offset_deg);
        th_lo = std::min(th_lo, l.theta_deg), th_hi = std::max(th_hi, l.theta_deg);
    }

    if (th_hi - th_lo < 0.3)
        throw fail("the plate does not turn (the dark bar taken for it turns by " +
                   fmt("%.2f", th_hi - th_lo) +
                   " deg over the video): no tilt to measure, or the plate was not found");
    // hinge: every plate centre line keeps a fixed distance rho from it (n_i . P - rho =
    // n_i . q_i, least squares). Below 8 degrees of turn rho cannot be told from the lines'
    // offset and is taken as 0 (the hinge on the centre line); the displacement then drifts by
    // rho times the angle turned, which the onset's rest line absorbs.
    cv::Point2d P;
    if (th_hi - th_lo >= 1.0) {
        const bool with_rho = th_hi - th_lo >= 8.0;
        cv::Matx33d A = cv::Matx33d::zeros();
        cv::Vec3d b(0, 0, 0);
        for (const auto& l : lines) {
            const cv::Vec3d row(-l.u.y, l.u.x, with_rho ? -1.0 : 0.0);
            A += row * row.t();
            b += row * (-l.u.y * l.q.x + l.u.x * l.q.y);
        }
        if (!with_rho) A(2, 2) = 1;
        cv::Vec3d x;
        cv::solve(A, b, x, cv::DECOMP_SVD);
        P = {x[0], x[1]};
    } else {
        const auto& l = lines.front();
        P = l.q + (sgn > 0 ? l.a_min : l.a_max) * l.u;
        tr.warnings.push_back(
            "the plate turns by less than 1 degree: hinge taken at its lower end");
    }
    tr.pivot_px = P;

    // displacement down the plate (towards the hinge), from frame 0
    tr.slide_px.assign(lines.size(), nan);
    const double a0 = (cart_c[0] - P).dot(lines[0].u);
    for (std::size_t i = 0; i < lines.size(); ++i)
        if (std::isfinite(cart_c[i].x))
            tr.slide_px[i] = -sgn * ((cart_c[i] - P).dot(lines[i].u) - a0);

    std::string problem;
    const Onset on = find_onset(tr.slide_px, s.threshold_px, s.hold_frames, tr.fps, &problem);
    if (!problem.empty()) throw fail(problem);
    if (lost_at >= 0 && lost_at < tr.frames)
        tr.warnings.push_back("the cart left the picture or was lost from frame " +
                              std::to_string(lost_at) + " (after the slide began)");
    tr.noise_px = on.noise;
    tr.onset_frame = on.frame;
    tr.onset_time_s = on.frame / tr.fps;
    if (log) {
        const double t = tr.onset_time_s + s.angle_log_offset_s;
        if (t < log->t_s.front() - 0.5 || t > log->t_s.back() + 0.5)
            throw fail("the slide starts at t = " + fmt("%.2f", t) + " s on the clock of " +
                       s.angle_log + ", which covers " + fmt("%.2f", log->t_s.front()) + " to " +
                       fmt("%.2f", log->t_s.back()) + " s (check --angle-log-offset)");
        tr.angle_source = "angle log";
        tr.theta_s_deg = std::abs(log_angle_at(*log, t)) - s.protractor_offset_deg;
        tr.theta_threshold_deg =
            std::abs(log_angle_at(*log, on.threshold_frame / tr.fps + s.angle_log_offset_s)) -
            s.protractor_offset_deg;
        const double video = angle_at(tr.theta_deg, on.frame);
        tr.theta_video_deg = video;
        if (std::abs(video - tr.theta_s_deg) > 1.0)
            tr.warnings.push_back("the angle log says " + fmt("%.2f", tr.theta_s_deg) +
                                  " deg at the onset, the plate in the video " +
                                  fmt("%.2f", video) + " deg (clock offset, camera roll?)");
    } else {
        tr.angle_source = "video";
        tr.theta_s_deg = angle_at(tr.theta_deg, on.frame);
        tr.theta_video_deg = tr.theta_s_deg;
        tr.theta_threshold_deg = tr.theta_deg[static_cast<std::size_t>(on.threshold_frame)];
    }
    tr.mu = std::tan(tr.theta_s_deg * pi / 180);
    if (!(tr.theta_s_deg > 0 && tr.theta_s_deg < 90))
        throw fail("sliding angle " + fmt("%.2f", tr.theta_s_deg) +
                   " deg is not between 0 and 90 "
                   "(check --protractor-offset)");
    return tr;
}

} // namespace

void TiltSettings::validate() const {
    if (!(fps >= 0 && std::isfinite(fps))) throw VisionError("--fps must be > 0");
    if (!std::isfinite(protractor_offset_deg) || std::abs(protractor_offset_deg) > 45)
        throw VisionError("--protractor-offset must be within +-45 degrees");
    if (!(threshold_px > 0)) throw VisionError("--threshold-px must be > 0");
    if (hold_frames < 1) throw VisionError("--hold-frames must be >= 1");
    if (!std::isfinite(angle_log_offset_s))
        throw VisionError("--angle-log-offset must be a finite time (s)");
    if (cart_box && (cart_box->width < 8 || cart_box->height < 8))
        throw VisionError("--cart: the box must be at least 8x8 px");
}

TiltTrial analyse_tilt(const std::string& path, const TiltSettings& s) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::exists(path, ec)) throw VisionError(path + ": no such file or folder");
    if (fs::is_directory(path, ec)) {
        FolderSource src(path);
        return analyse(src, s.fps > 0 ? s.fps : 1.0, s, path);
    }
    VideoSource src(path);
    const double fps = s.fps > 0 ? s.fps : src.fps();
    return analyse(src, fps > 0 ? fps : 1.0, s, path);
}

TiltTrial analyse_tilt_frames(const std::vector<cv::Mat>& frames, double fps, const TiltSettings& s,
                              const std::string& name) {
    for (std::size_t i = 0; i < frames.size(); ++i)
        if (frames[i].empty() || frames[i].depth() != CV_8U)
            throw VisionError(name + ": frame " + std::to_string(i) + " is empty or not 8-bit");
    MemorySource src(frames);
    return analyse(src, s.fps > 0 ? s.fps : fps, s, name);
}

std::vector<TiltTrial> read_protractor_readings(const std::string& path, const TiltSettings& s) {
    s.validate();
    data::CsvTable t;
    try {
        t = data::read_csv(path, false);
    } catch (const data::TableError& e) {
        throw VisionError(e.what());
    }
    if (t.rows.empty()) throw VisionError(path + ": no readings");
    auto is_number = [](const std::string& c) {
        double v = 0;
        return decimal(c, &v);
    };
    int col = -1;
    std::size_t first = 0;
    const auto& h = t.rows[0];
    if (!is_number(h.back())) { // a header line
        first = 1;
        for (std::size_t j = 0; j < h.size(); ++j)
            if (h[j] == "theta_s_deg") col = static_cast<int>(j);
        for (std::size_t j = 0; j < h.size() && col < 0; ++j)
            if (h[j].find("theta") != std::string::npos || h[j].find("angle") != std::string::npos)
                col = static_cast<int>(j);
        if (col < 0)
            throw VisionError(path +
                              ": no theta_s_deg (or other theta/angle) column in the header");
    }
    std::vector<TiltTrial> out;
    for (std::size_t i = first; i < t.rows.size(); ++i) {
        const auto& r = t.rows[i];
        const std::string where = path + ":" + std::to_string(t.lines[i]);
        if (first == 1 && r.size() > h.size())
            throw VisionError(where + ": " + std::to_string(r.size()) + " cells, expected " +
                              std::to_string(h.size()) + " as in the header");
        const std::size_t j = col >= 0 ? static_cast<std::size_t>(col) : r.size() - 1;
        double angle = 0;
        if (j >= r.size() || !decimal(r[j], &angle))
            throw VisionError(where + ": not an angle in degrees (a decimal number)" +
                              (j < r.size() ? ", got \"" + r[j] + "\"" : std::string()));
        TiltTrial tr;
        tr.source = where;
        tr.kind = "reading";
        tr.angle_source = "reading";
        tr.theta_s_deg = angle - s.protractor_offset_deg;
        if (!(tr.theta_s_deg > 0 && tr.theta_s_deg < 90))
            throw VisionError(where + ": angle " + fmt("%.3g", tr.theta_s_deg) +
                              " deg is not between 0 and 90 (degrees, after --protractor-offset)");
        tr.theta_threshold_deg = tr.theta_s_deg;
        tr.mu = std::tan(tr.theta_s_deg * pi / 180);
        out.push_back(tr);
    }
    if (out.empty()) throw VisionError(path + ": no readings (only a header line)");
    return out;
}

AngleLog read_angle_log(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw VisionError(path + ": cannot open the angle log");
    auto split = [](const std::string& line) {
        std::vector<std::string> out;
        std::string cell;
        bool q = false;
        for (char c : line) {
            if (c == '"') {
                q = !q;
            } else if (!q && (c == ',' || c == ';' || c == '\t')) {
                out.push_back(cell), cell.clear();
            } else if (c != '\r') {
                cell += c;
            }
        }
        out.push_back(cell);
        for (auto& x : out) {
            const auto a = x.find_first_not_of(" "), b = x.find_last_not_of(" ");
            x = a == std::string::npos ? std::string() : x.substr(a, b - a + 1);
        }
        return out;
    };
    AngleLog log;
    int tcol = 0, acol = 1, line_no = 0;
    double tscale = 1;
    bool header_seen = false;
    std::string line;
    while (std::getline(in, line)) {
        ++line_no;
        if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
        const auto first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos || line[first] == '#') continue;
        const auto cells = split(line);
        double t = 0, a = 0;
        if (!decimal(cells[0], &t)) {
            if (header_seen || !log.t_s.empty())
                throw VisionError(path + ":" + std::to_string(line_no) + ": not a number: \"" +
                                  cells[0] + "\"");
            header_seen = true;
            std::vector<std::string> low;
            for (auto c : cells) {
                for (auto& ch : c)
                    ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
                low.push_back(c);
            }
            tcol = -1;
            for (std::size_t j = 0; j < low.size() && tcol < 0; ++j)
                if (low[j].find("time") != std::string::npos || low[j] == "t" ||
                    low[j].rfind("t ", 0) == 0 || low[j].rfind("t(", 0) == 0 ||
                    low[j].rfind("t_", 0) == 0)
                    tcol = static_cast<int>(j);
            if (tcol < 0)
                throw VisionError(path + ":" + std::to_string(line_no) +
                                  ": no time column in the header (a name with \"time\" or \"t\")");
            if (low[static_cast<std::size_t>(tcol)].find("ms") != std::string::npos) tscale = 1e-3;
            acol = -1;
            for (const char* key : {"angle", "theta", "tilt", "incl", "pitch", "roll", "deg"})
                for (std::size_t j = 0; j < low.size() && acol < 0; ++j)
                    if (static_cast<int>(j) != tcol && low[j].find(key) != std::string::npos)
                        acol = static_cast<int>(j);
            if (acol < 0) acol = tcol + 1;
            if (acol >= static_cast<int>(low.size()))
                throw VisionError(path + ":" + std::to_string(line_no) +
                                  ": no angle column in the header");
            continue;
        }
        const std::string where = path + ":" + std::to_string(line_no);
        if (static_cast<int>(cells.size()) <= std::max(tcol, acol) ||
            !decimal(cells[static_cast<std::size_t>(tcol)], &t) ||
            !decimal(cells[static_cast<std::size_t>(acol)], &a))
            throw VisionError(where + ": expected a time (s) and an angle (deg)");
        t *= tscale;
        if (!log.t_s.empty() && !(t > log.t_s.back()))
            throw VisionError(where + ": the times must increase");
        if (std::abs(a) > 90)
            throw VisionError(where + ": angle " + fmt("%.3g", a) + " deg is not within +-90");
        log.t_s.push_back(t);
        log.angle_deg.push_back(a);
    }
    if (log.t_s.size() < 2) throw VisionError(path + ": the angle log needs at least two rows");
    return log;
}

TiltSummary summarize(const std::vector<TiltTrial>& trials) {
    TiltSummary s;
    s.n = static_cast<int>(trials.size());
    if (s.n == 0) return s;
    auto mean_sd = [&](auto get, double& mean, double& sd) {
        double m = 0;
        for (const auto& t : trials) m += get(t);
        m /= s.n;
        double ss = 0;
        for (const auto& t : trials) ss += (get(t) - m) * (get(t) - m);
        mean = m;
        sd = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : nan;
    };
    mean_sd([](const TiltTrial& t) { return t.theta_s_deg; }, s.mean_theta_s_deg, s.sd_theta_s_deg);
    mean_sd([](const TiltTrial& t) { return t.mu; }, s.mean_mu, s.sd_mu);
    return s;
}

} // namespace pilelab::vision

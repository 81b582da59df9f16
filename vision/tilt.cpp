// SPDX-License-Identifier: MIT
// Tilt test from a side-view video (see tilt.h).
#include "vision/tilt.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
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
        if (!cap_.open(path_) || !cap_.isOpened())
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

PlateLine plate_line(const cv::Mat& gray, int T) {
    PlateLine pl;
    const cv::Mat mask = gray < T;
    cv::Mat labels, st, cen;
    const int n = cv::connectedComponentsWithStats(mask, labels, st, cen, 8, CV_32S);
    int pick = 0, best = 0;
    for (int i = 1; i < n; ++i)
        if (st.at<int>(i, cv::CC_STAT_AREA) > best)
            best = st.at<int>(i, cv::CC_STAT_AREA), pick = i;
    if (pick == 0 || best < 50) return pl;
    std::vector<cv::Point> pts;
    cv::findNonZero(labels == pick, pts);
    std::vector<cv::Point2f> fp;
    const std::size_t stride = std::max<std::size_t>(1, pts.size() / 20000);
    for (std::size_t i = 0; i < pts.size(); i += stride) fp.emplace_back(pts[i]);
    cv::Vec4f l;
    cv::fitLine(fp, l, cv::DIST_HUBER, 0, 0.01, 0.001);
    cv::Point2d u(l[0], l[1]);
    if (u.x < 0) u = -u;
    pl.u = u;
    pl.q = {l[2], l[3]};
    pl.theta_deg = std::atan2(-u.y, u.x) * 180 / pi;
    double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
    const cv::Point2d nrm(-u.y, u.x);
    for (const auto& p : fp) {
        const cv::Point2d d = cv::Point2d(p) - pl.q;
        a0 = std::min(a0, d.dot(u)), a1 = std::max(a1, d.dot(u));
        b0 = std::min(b0, d.dot(nrm)), b1 = std::max(b1, d.dot(nrm));
    }
    pl.a_min = a0, pl.a_max = a1, pl.width = b1 - b0 + 1;
    pl.ok = (a1 - a0) > 6 * pl.width && (a1 - a0) > 0.2 * std::max(gray.cols, gray.rows);
    return pl;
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

// ---------------------------------------------------------------- onset

struct Onset {
    double frame = nan; ///< fractional frame of t0
    int threshold_frame = -1;
    double noise = 0;
};

/// Fits d_j = A max(j - t0, 0)^2 to the frames around the start of the slide (t0 by search,
/// A by least squares for each t0).
Onset find_onset(const std::vector<double>& d, double thr, int hold, std::string* problem) {
    Onset o;
    const int n = static_cast<int>(d.size());
    for (int i = 0; i + hold <= n; ++i) {
        bool all = true;
        for (int j = i; j < i + hold; ++j)
            all = all && std::isfinite(d[static_cast<std::size_t>(j)]) &&
                  d[static_cast<std::size_t>(j)] > thr;
        if (all) {
            o.threshold_frame = i;
            break;
        }
    }
    if (o.threshold_frame < 0) {
        double mx = 0;
        for (double v : d)
            if (std::isfinite(v)) mx = std::max(mx, v);
        *problem = "the cart never slides (largest displacement down the plate " + fmt("%.1f", mx) +
                   " px, threshold " + fmt("%.1f", thr) + " px for " + std::to_string(hold) +
                   " frames)";
        return o;
    }
    const int it = o.threshold_frame;
    if (it < 4) {
        *problem = "the cart slides from the first frames: start the video before the slide";
        return o;
    }
    // noise at rest: MAD of the frames before the threshold
    std::vector<double> rest(d.begin(), d.begin() + it);
    std::vector<double> dev;
    std::vector<double> sorted = rest;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                     sorted.end());
    const double med = sorted[sorted.size() / 2];
    for (double v : rest) dev.push_back(std::abs(v - med));
    std::nth_element(dev.begin(), dev.begin() + static_cast<long>(dev.size() / 2), dev.end());
    o.noise = std::max(0.05, 1.4826 * dev[dev.size() / 2]);
    // last frame at rest before the threshold
    int quiet = it - 1;
    while (quiet > 0 && d[static_cast<std::size_t>(quiet)] - med > 3 * o.noise) --quiet;
    // window: a few frames at rest, then the slide until it is well under way
    const double d_hi = std::max(20.0, 12 * thr);
    const int first = std::max(0, quiet - 4);
    int last = quiet + 1;
    while (last + 1 < n && std::isfinite(d[static_cast<std::size_t>(last + 1)]) &&
           last - quiet < 6 && d[static_cast<std::size_t>(last)] - med < d_hi)
        ++last;
    if (last - quiet < 2) {
        *problem = "too few frames of the slide to extrapolate its start";
        return o;
    }
    double best = 1e300;
    for (double t0 = quiet - 1.0; t0 <= it; t0 += 0.005) {
        double sxx = 0, sxy = 0;
        for (int j = first; j <= last; ++j) {
            const double tau = std::max(0.0, j - t0);
            sxx += tau * tau * tau * tau;
            sxy += tau * tau * (d[static_cast<std::size_t>(j)] - med);
        }
        const double A = sxx > 0 ? std::max(0.0, sxy / sxx) : 0.0;
        double sse = 0;
        for (int j = first; j <= last; ++j) {
            const double tau = std::max(0.0, j - t0);
            const double e = d[static_cast<std::size_t>(j)] - med - A * tau * tau;
            sse += e * e;
        }
        if (sse < best) best = sse, o.frame = t0;
    }
    return o;
}

/// Plate angle at a fractional frame: local linear fit of the measured angles.
double angle_at(const std::vector<double>& theta, double frame) {
    const int n = static_cast<int>(theta.size());
    const int c = static_cast<int>(std::lround(frame));
    const int a = std::max(0, c - 10), b = std::min(n - 1, c + 10);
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

// ---------------------------------------------------------------- analysis

TiltTrial analyse(FrameSource& src, double fps, const TiltSettings& s, const std::string& name) {
    s.validate();
    TiltTrial tr;
    tr.source = name;
    tr.kind = "video";
    tr.fps = fps > 0 ? fps : 1.0;
    auto fail = [&](const std::string& what) -> VisionError {
        return VisionError(name + ": " + what);
    };

    // pass 1: plate lines
    bool mirror = false;
    std::vector<PlateLine> lines;
    int T = -1;
    cv::Size size;
    for (int attempt = 0; attempt < 2; ++attempt) {
        lines.clear();
        src.rewind();
        cv::Mat f, g;
        int i = 0;
        while (src.next(f)) {
            if (mirror) cv::flip(f, f, 1);
            cv::cvtColor(f, g, cv::COLOR_BGR2GRAY);
            if (i == 0) {
                size = g.size();
                T = plate_threshold(g);
                if (T < 0)
                    throw fail("no plate found in the first frame (the plate must be a long "
                               "dark bar, seen from the side)");
            } else if (g.size() != size) {
                throw fail("frame " + std::to_string(i) + " has a different size");
            }
            const PlateLine pl = plate_line(g, T);
            if (!pl.ok) throw fail("plate lost in frame " + std::to_string(i));
            lines.push_back(pl);
            ++i;
        }
        if (lines.size() < 10)
            throw fail(lines.empty() ? std::string("no frames")
                                     : "only " + std::to_string(lines.size()) + " frames");
        const auto far =
            std::max_element(lines.begin(), lines.end(), [](const auto& a, const auto& b) {
                return std::abs(a.theta_deg) < std::abs(b.theta_deg);
            });
        if (far->theta_deg >= 0 || mirror) break;
        mirror = true; // the plate rises to the left: analyse the mirror image
    }
    tr.frames = static_cast<int>(lines.size());
    double th_lo = 1e9, th_hi = -1e9;
    for (const auto& l : lines) {
        tr.theta_deg.push_back(l.theta_deg - s.protractor_offset_deg);
        th_lo = std::min(th_lo, l.theta_deg), th_hi = std::max(th_hi, l.theta_deg);
    }

    // hinge: n_i . P - rho = n_i . q_i for every frame
    cv::Point2d P;
    if (th_hi - th_lo >= 2.0) {
        cv::Mat A(static_cast<int>(lines.size()), 3, CV_64F),
            b(static_cast<int>(lines.size()), 1, CV_64F);
        for (int i = 0; i < A.rows; ++i) {
            const auto& l = lines[static_cast<std::size_t>(i)];
            const cv::Point2d nrm(-l.u.y, l.u.x);
            A.at<double>(i, 0) = nrm.x, A.at<double>(i, 1) = nrm.y, A.at<double>(i, 2) = -1;
            b.at<double>(i) = nrm.dot(l.q);
        }
        cv::Mat x;
        cv::solve(A, b, x, cv::DECOMP_SVD);
        P = {x.at<double>(0), x.at<double>(1)};
    } else {
        const auto& l = lines.front();
        P = l.q + l.a_min * l.u;
        tr.warnings.push_back(
            "the plate turns by less than 2 degrees: hinge taken at its lower end");
    }
    tr.pivot_px = mirror ? cv::Point2d(size.width - 1 - P.x, P.y) : P;

    // the horizontal frame (plate rotated flat about the hinge), region above the plate
    const PlateLine& l0 = lines.front();
    auto flat = [&](int i) {
        return cv::getRotationMatrix2D(
            cv::Point2f(static_cast<float>(P.x), static_cast<float>(P.y)),
            -lines[static_cast<std::size_t>(i)].theta_deg, 1.0);
    };
    auto apply = [](const cv::Mat& A, cv::Point2d p) {
        return cv::Point2d(A.at<double>(0, 0) * p.x + A.at<double>(0, 1) * p.y + A.at<double>(0, 2),
                           A.at<double>(1, 0) * p.x + A.at<double>(1, 1) * p.y +
                               A.at<double>(1, 2));
    };
    const cv::Mat A0 = flat(0);
    const cv::Point2d e0 = apply(A0, l0.q + l0.a_min * l0.u),
                      e1 = apply(A0, l0.q + l0.a_max * l0.u);
    const double plate_len = e1.x - e0.x;
    const double band = 0.35 * plate_len;
    const cv::Rect roi(static_cast<int>(e0.x) - 10, static_cast<int>(e0.y - band) - 10,
                       static_cast<int>(plate_len) + 20, static_cast<int>(band + l0.width) + 30);
    auto warp = [&](const cv::Mat& img, int i) {
        cv::Mat A = flat(i);
        A.at<double>(0, 2) -= roi.x;
        A.at<double>(1, 2) -= roi.y;
        cv::Mat out;
        cv::warpAffine(img, out, A, roi.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
        return out;
    };

    // pass 2: the cart
    src.rewind();
    cv::Mat f, g;
    if (!src.next(f)) throw fail("no frames");
    if (mirror) cv::flip(f, f, 1);
    const cv::Mat h0 = warp(f, 0);
    cv::Rect box;
    if (s.cart_box) {
        cv::Rect2d b = *s.cart_box;
        if (mirror) b.x = size.width - b.x - b.width;
        double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
        for (const auto& c :
             {b.tl(), cv::Point2d(b.x + b.width, b.y), b.br(), cv::Point2d(b.x, b.y + b.height)}) {
            const cv::Point2d q = apply(A0, c) - cv::Point2d(roi.x, roi.y);
            x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x),
            y1 = std::max(y1, q.y);
        }
        box = cv::Rect(cv::Point(static_cast<int>(x0 + 2), static_cast<int>(y0 + 2)),
                       cv::Point(static_cast<int>(x1 - 2), static_cast<int>(y1 - 2)));
    } else {
        cv::Mat hg;
        cv::cvtColor(h0, hg, cv::COLOR_BGR2GRAY);
        // top of the plate: first row mostly dark across the plate
        const int xa = static_cast<int>(e0.x) - roi.x, xb = static_cast<int>(e1.x) - roi.x;
        int top = -1;
        for (int y = 0; y < hg.rows && top < 0; ++y) {
            int dark = 0;
            for (int x = xa; x < xb; ++x) dark += hg.at<unsigned char>(y, x) < T;
            if (dark > 0.5 * (xb - xa)) top = y;
        }
        if (top < 8) throw fail("cannot find the top of the plate in the first frame");
        const cv::Rect br(xa, 0, xb - xa, top - 1);
        cv::Mat bandc = h0(br).clone();
        std::vector<cv::Mat> ch;
        cv::split(bandc, ch);
        cv::Mat dist = cv::Mat::zeros(br.size(), CV_32F);
        for (auto& c : ch) {
            std::vector<unsigned char> v(c.begin<unsigned char>(), c.end<unsigned char>());
            std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
            cv::Mat cf;
            c.convertTo(cf, CV_32F, 1.0, -v[v.size() / 2]);
            dist += cf.mul(cf);
        }
        cv::sqrt(dist, dist);
        cv::blur(dist, dist, cv::Size(5, 5));
        cv::Mat d8;
        cv::normalize(dist, d8, 0, 255, cv::NORM_MINMAX, CV_8U);
        cv::Mat bin;
        cv::threshold(d8, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
        cv::morphologyEx(bin, bin, cv::MORPH_OPEN,
                         cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
        cv::Mat labels, st, cen;
        const int n = cv::connectedComponentsWithStats(bin, labels, st, cen, 8, CV_32S);
        int pick = 0, area = 0;
        for (int i = 1; i < n; ++i) {
            const int bottom = st.at<int>(i, cv::CC_STAT_TOP) + st.at<int>(i, cv::CC_STAT_HEIGHT);
            if (bottom >= br.height - 6 && st.at<int>(i, cv::CC_STAT_AREA) > area)
                area = st.at<int>(i, cv::CC_STAT_AREA), pick = i;
        }
        if (pick == 0 || area < 100)
            throw fail(
                "no cart found on the plate in the first frame (give its box with --cart X,Y,W,H)");
        box = cv::Rect(
            st.at<int>(pick, cv::CC_STAT_LEFT) + xa + 2, st.at<int>(pick, cv::CC_STAT_TOP) + 2,
            st.at<int>(pick, cv::CC_STAT_WIDTH) - 4, st.at<int>(pick, cv::CC_STAT_HEIGHT) - 4);
    }
    box &= cv::Rect(0, 0, roi.width, roi.height);
    if (box.width < 8 || box.height < 8)
        throw fail("the cart is too small to track (" + std::to_string(box.width) + "x" +
                   std::to_string(box.height) + " px)");
    cv::Mat h0g;
    cv::cvtColor(h0, h0g, cv::COLOR_BGR2GRAY);
    const cv::Mat tmpl = h0g(box).clone();
    const double dir =
        (box.x + box.width / 2.0 + roi.x > P.x) ? 1.0 : -1.0; // downhill = towards the hinge
    tr.slide_px.assign(lines.size(), nan);
    double x_prev = box.x, v = 0;
    bool lost = false;
    for (int i = 0; i < tr.frames; ++i) {
        if (i > 0) {
            if (!src.next(f)) break;
            if (mirror) cv::flip(f, f, 1);
        }
        if (lost) continue;
        cv::cvtColor(f, g, cv::COLOR_BGR2GRAY);
        const cv::Mat h = warp(g, i);
        const int W = 6 + static_cast<int>(2 * std::abs(v));
        cv::Rect win(static_cast<int>(std::floor(x_prev + (i > 1 ? v : 0))) - W, box.y - 6,
                     box.width + 2 * W, box.height + 12);
        win &= cv::Rect(0, 0, h.cols, h.rows);
        if (win.width < tmpl.cols + 2 || win.height < tmpl.rows + 2) {
            lost = true;
            continue;
        }
        cv::Mat res;
        cv::matchTemplate(h(win), tmpl, res, cv::TM_CCOEFF_NORMED);
        double mx = 0;
        cv::Point loc;
        cv::minMaxLoc(res, nullptr, &mx, nullptr, &loc);
        if (mx < 0.5) {
            lost = true;
            continue;
        }
        double dx = 0;
        if (loc.x > 0 && loc.x + 1 < res.cols) {
            const double a = res.at<float>(loc.y, loc.x - 1), b = res.at<float>(loc.y, loc.x),
                         c = res.at<float>(loc.y, loc.x + 1);
            const double den = a - 2 * b + c;
            if (den < 0) dx = std::clamp(0.5 * (a - c) / den, -0.5, 0.5);
        }
        const double x = win.x + loc.x + dx;
        if (i > 0) v = x - x_prev;
        x_prev = x;
        tr.slide_px[static_cast<std::size_t>(i)] = dir * (box.x - x);
    }

    std::string problem;
    const Onset on = find_onset(tr.slide_px, s.threshold_px, s.hold_frames, &problem);
    if (!problem.empty()) throw fail(problem);
    tr.noise_px = on.noise;
    tr.onset_frame = on.frame;
    tr.onset_time_s = on.frame / tr.fps;
    tr.theta_s_deg = angle_at(tr.theta_deg, on.frame);
    tr.theta_threshold_deg = tr.theta_deg[static_cast<std::size_t>(on.threshold_frame)];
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
        try {
            std::size_t used = 0; // the whole cell: "45abc" is not an angle
            const double v = std::stod(c, &used);
            return used > 0 && std::isfinite(v) &&
                   c.find_first_not_of(" \t\r", used) == std::string::npos;
        } catch (const std::logic_error&) {
            return false;
        }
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
        const std::size_t j = col >= 0 ? static_cast<std::size_t>(col) : r.size() - 1;
        if (j >= r.size() || !is_number(r[j]))
            throw VisionError(where + ": not an angle in degrees");
        TiltTrial tr;
        tr.source = where;
        tr.kind = "reading";
        tr.theta_s_deg = std::stod(r[j]) - s.protractor_offset_deg;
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

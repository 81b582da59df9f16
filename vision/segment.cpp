// SPDX-License-Identifier: MIT
// Pile segmentation (see segment.h).
#include "vision/segment.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "vision/photo.h"

namespace pilelab::vision {
namespace {

using Features = std::vector<cv::Mat>; // CV_32F planes of the same size

int odd(double v) {
    const int k = std::max(1, static_cast<int>(std::lround(v)));
    return k | 1;
}

cv::Mat disk(int diameter) {
    const int d = odd(diameter);
    return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d));
}

double masked_mean(const cv::Mat& f, const cv::Mat& mask) {
    return cv::mean(f, mask)[0];
}

/// Least-squares quadratic surface a0 + a1 x + a2 y + a3 x^2 + a4 xy + a5 y^2 fitted to `f`
/// where `mask` is set (every `stride`-th pixel), with outlier rejection; returns its image.
cv::Mat fit_quadratic(const cv::Mat& f, const cv::Mat& mask, int stride) {
    const double sx = 2.0 / std::max(1, f.cols - 1), sy = 2.0 / std::max(1, f.rows - 1);
    std::vector<std::array<double, 6>> rows;
    std::vector<double> vals;
    for (int r = 0; r < f.rows; r += stride) {
        const float* p = f.ptr<float>(r);
        const unsigned char* m = mask.ptr<unsigned char>(r);
        const double y = r * sy - 1;
        for (int c = (r / stride) % stride; c < f.cols; c += stride)
            if (m[c]) {
                const double x = c * sx - 1;
                rows.push_back({1, x, y, x * x, x * y, y * y});
                vals.push_back(p[c]);
            }
    }
    cv::Matx<double, 6, 1> a = cv::Matx<double, 6, 1>::zeros();
    if (rows.size() < 12) {
        a(0) = vals.empty() ? 0 : vals[0];
    } else {
        std::vector<char> use(rows.size(), 1);
        for (int it = 0; it < 3; ++it) {
            cv::Matx<double, 6, 6> A = cv::Matx<double, 6, 6>::zeros();
            cv::Matx<double, 6, 1> b = cv::Matx<double, 6, 1>::zeros();
            for (std::size_t i = 0; i < rows.size(); ++i) {
                if (!use[i]) continue;
                for (int j = 0; j < 6; ++j) {
                    b(j) += rows[i][static_cast<std::size_t>(j)] * vals[i];
                    for (int k = 0; k < 6; ++k)
                        A(j, k) += rows[i][static_cast<std::size_t>(j)] *
                                   rows[i][static_cast<std::size_t>(k)];
                }
            }
            cv::solve(A, b, a, cv::DECOMP_SVD);
            std::vector<double> res;
            for (std::size_t i = 0; i < rows.size(); ++i) {
                double e = vals[i];
                for (int j = 0; j < 6; ++j) e -= a(j) * rows[i][static_cast<std::size_t>(j)];
                res.push_back(std::abs(e));
            }
            std::vector<double> sorted = res;
            std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                             sorted.end());
            const double sigma = 1.4826 * sorted[sorted.size() / 2] + 1e-6;
            for (std::size_t i = 0; i < rows.size(); ++i) use[i] = res[i] < 3 * sigma;
        }
    }
    cv::Mat out(f.size(), CV_32F);
    for (int r = 0; r < f.rows; ++r) {
        float* o = out.ptr<float>(r);
        const double y = r * sy - 1;
        for (int c = 0; c < f.cols; ++c) {
            const double x = c * sx - 1;
            o[c] = static_cast<float>(a(0) + a(1) * x + a(2) * y + a(3) * x * x + a(4) * x * y +
                                      a(5) * y * y);
        }
    }
    return out;
}

struct ClassStats {
    std::vector<double> mean;
    std::vector<double> cov; // n x n, row-major
    std::size_t n = 0;
};

ClassStats stats(const Features& F, const cv::Mat& mask) {
    const std::size_t d = F.size();
    ClassStats s;
    s.mean.assign(d, 0.0);
    s.cov.assign(d * d, 0.0);
    std::vector<double> v(d);
    std::vector<const float*> rows(d);
    // two passes: mean, then covariance
    for (int pass = 0; pass < 2; ++pass) {
        std::size_t n = 0;
        for (int r = 0; r < mask.rows; ++r) {
            const unsigned char* m = mask.ptr<unsigned char>(r);
            for (std::size_t j = 0; j < d; ++j) rows[j] = F[j].ptr<float>(r);
            for (int c = 0; c < mask.cols; ++c) {
                if (!m[c]) continue;
                ++n;
                for (std::size_t j = 0; j < d; ++j) v[j] = rows[j][c];
                if (pass == 0) {
                    for (std::size_t j = 0; j < d; ++j) s.mean[j] += v[j];
                } else {
                    for (std::size_t j = 0; j < d; ++j)
                        for (std::size_t k = 0; k < d; ++k)
                            s.cov[j * d + k] += (v[j] - s.mean[j]) * (v[k] - s.mean[k]);
                }
            }
        }
        s.n = n;
        if (n == 0) return s;
        if (pass == 0)
            for (auto& m : s.mean) m /= static_cast<double>(n);
        else
            for (auto& c : s.cov) c /= static_cast<double>(n);
    }
    return s;
}

struct Discriminant {
    std::vector<double> w;
    double threshold = 0; ///< score > threshold: pile
    double dprime = 0;
    double sd = 1; ///< pooled sd of the score
};

/// Fisher's linear discriminant between pile and background statistics on the feature subset
/// `use` (indices into the feature list).
Discriminant fisher(const ClassStats& p, const ClassStats& b, const std::vector<int>& use) {
    const int n = static_cast<int>(use.size());
    const std::size_t d = p.mean.size();
    cv::Mat S(n, n, CV_64F), dm(n, 1, CV_64F);
    for (int i = 0; i < n; ++i) {
        const auto ui = static_cast<std::size_t>(use[static_cast<std::size_t>(i)]);
        dm.at<double>(i) = p.mean[ui] - b.mean[ui];
        for (int j = 0; j < n; ++j) {
            const auto uj = static_cast<std::size_t>(use[static_cast<std::size_t>(j)]);
            S.at<double>(i, j) = p.cov[ui * d + uj] + b.cov[ui * d + uj] + (i == j ? 1e-8 : 0.0);
        }
    }
    cv::Mat w;
    cv::solve(S, dm, w, cv::DECOMP_SVD);
    Discriminant D;
    D.w.assign(d, 0.0);
    double mp = 0, mb = 0, vp = 0, vb = 0;
    for (int i = 0; i < n; ++i) {
        const auto ui = static_cast<std::size_t>(use[static_cast<std::size_t>(i)]);
        D.w[ui] = w.at<double>(i);
        mp += D.w[ui] * p.mean[ui];
        mb += D.w[ui] * b.mean[ui];
    }
    for (std::size_t i = 0; i < d; ++i)
        for (std::size_t j = 0; j < d; ++j) {
            vp += D.w[i] * D.w[j] * p.cov[i * d + j];
            vb += D.w[i] * D.w[j] * b.cov[i * d + j];
        }
    D.threshold = 0.5 * (mp + mb);
    D.sd = std::sqrt(0.5 * (vp + vb) + 1e-30);
    D.dprime = (mp - mb) / D.sd;
    return D;
}

cv::Mat project(const Features& F, const std::vector<double>& w) {
    cv::Mat s = cv::Mat::zeros(F[0].size(), CV_32F);
    for (std::size_t i = 0; i < F.size(); ++i)
        if (w[i] != 0) cv::scaleAdd(F[i], w[i], s, s);
    return s;
}

/// Background samples: the band of the visible plane next to the photo's (or view's) edge.
cv::Mat border_band(const TopView& v, const cv::Mat& valid) {
    cv::Mat fp;
    cv::copyMakeBorder(v.footprint, fp, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
    cv::Mat dist;
    cv::distanceTransform(fp, dist, cv::DIST_L2, 3);
    dist = dist(cv::Rect(1, 1, v.footprint.cols, v.footprint.rows));
    const double band = std::max(6.0, 0.07 * std::min(v.footprint.cols, v.footprint.rows));
    cv::Mat m = (dist < band) & valid;
    return m;
}

/// The pile: the component at the seed (or the largest), holes filled.
cv::Mat fill_holes(const cv::Mat& comp, const cv::Rect& box) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(comp(box), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, box.tl());
    cv::Mat filled = cv::Mat::zeros(comp.size(), CV_8U);
    cv::drawContours(filled, contours, -1, cv::Scalar(255), cv::FILLED);
    return filled;
}

cv::Mat pick_component(const cv::Mat& bin, std::optional<cv::Point2d> seed, double seed_r,
                       cv::Point2d* seed_out) {
    if (seed) {
        // the component holding the foreground pixel nearest to the axis (within the seed disk)
        const int r = std::max(1, static_cast<int>(seed_r));
        const int cx = static_cast<int>(std::lround(seed->x)),
                  cy = static_cast<int>(std::lround(seed->y));
        cv::Point start(-1, -1);
        long best = static_cast<long>(r) * r + 1;
        for (int y = std::max(0, cy - r); y <= std::min(bin.rows - 1, cy + r); ++y)
            for (int x = std::max(0, cx - r); x <= std::min(bin.cols - 1, cx + r); ++x) {
                const long d =
                    static_cast<long>(x - cx) * (x - cx) + static_cast<long>(y - cy) * (y - cy);
                if (d < best && bin.at<unsigned char>(y, x)) best = d, start = {x, y};
            }
        if (start.x < 0)
            throw VisionError("pile not found at the tube axis (nothing unlike the background "
                              "within " +
                              std::to_string(r) + " px of it)");
        cv::Mat work = bin.clone();
        cv::Rect box;
        cv::floodFill(work, start, cv::Scalar(128), &box, cv::Scalar(), cv::Scalar(), 8);
        *seed_out = *seed;
        return fill_holes(work == 128, box);
    }
    cv::Mat labels, st, cen;
    const int n = cv::connectedComponentsWithStats(bin, labels, st, cen, 8, CV_32S);
    if (n <= 1)
        throw VisionError("pile not found (nothing in the picture differs from the "
                          "background)");
    int pick = 0, area = 0;
    for (int i = 1; i < n; ++i)
        if (st.at<int>(i, cv::CC_STAT_AREA) > area)
            area = st.at<int>(i, cv::CC_STAT_AREA), pick = i;
    const cv::Rect box(st.at<int>(pick, cv::CC_STAT_LEFT), st.at<int>(pick, cv::CC_STAT_TOP),
                       st.at<int>(pick, cv::CC_STAT_WIDTH), st.at<int>(pick, cv::CC_STAT_HEIGHT));
    const cv::Mat filled = fill_holes(labels == pick, box);
    cv::Mat dist;
    cv::distanceTransform(filled, dist, cv::DIST_L2, 3);
    cv::Point mx;
    cv::minMaxLoc(dist, nullptr, nullptr, nullptr, &mx);
    *seed_out = cv::Point2d(mx);
    return filled;
}

cv::Mat clean(const cv::Mat& bin, double grain_px) {
    cv::Mat m;
    // opening below a grain drops specks and thin bridges to stray grains; closing at a grain
    // fills the gaps between the grains of the edge
    cv::morphologyEx(bin, m, cv::MORPH_OPEN,
                     disk(static_cast<int>(std::max(3.0, 0.75 * grain_px))));
    cv::morphologyEx(m, m, cv::MORPH_CLOSE, disk(static_cast<int>(std::max(3.0, grain_px))));
    return m;
}

SegmentResult threshold_method(const TopView& v, std::optional<cv::Point2d> seed, double seed_r,
                               const SegmentSettings& s, const cv::Mat& valid) {
    cv::Mat gray, f;
    cv::cvtColor(v.bgr, gray, cv::COLOR_BGR2GRAY);
    gray.convertTo(f, CV_32F);
    const cv::Mat band = border_band(v, valid);
    if (s.method == SegmentMethod::otsu) {
        cv::GaussianBlur(f, f, cv::Size(5, 5), 0);
    } else {
        const double grain_px = s.grain_mm * v.px_per_mm;
        cv::log(f + 4.0, f);
        cv::blur(f, f, cv::Size(odd(grain_px), odd(grain_px)));
        f -= fit_quadratic(f, band, 3);
    }
    const double t = otsu_threshold(f, valid);
    const double bg = masked_mean(f, band);
    cv::Mat bin;
    if (seed) {
        cv::Mat sd = cv::Mat::zeros(f.size(), CV_8U);
        cv::circle(sd, cv::Point(static_cast<int>(seed->x), static_cast<int>(seed->y)),
                   static_cast<int>(seed_r), cv::Scalar(255), cv::FILLED);
        const bool bright = masked_mean(f, sd & valid) > t;
        bin = bright ? (f > t) : (f <= t);
    } else {
        bin = bg > t ? (f <= t) : (f > t);
    }
    bin &= valid;
    SegmentResult r;
    {
        cv::Scalar mean, sd;
        cv::meanStdDev(f, mean, sd, band);
        const bool pile_above =
            seed ? cv::countNonZero(bin & (f > t)) > cv::countNonZero(bin & (f <= t)) : bg <= t;
        r.score = (f - t) * ((pile_above ? 1.0 : -1.0) / std::max(1e-6, sd[0]));
    }
    r.score_fitted = r.score;
    r.features = s.method == SegmentMethod::otsu ? "grey" : "flattened intensity";
    r.mask = pick_component(clean(bin, s.grain_mm * v.px_per_mm), seed, seed_r, &r.seed_view);
    return r;
}

/// The four per-pixel features at view resolution, each smoothed over about a grain:
/// 0 log R/G, 1 log B/G (chromaticity: shadows and shading scale all channels alike),
/// 2 log-intensity (flattened later), 3 log grain texture.
Features lda_features(const cv::Mat& bgr, double grain_px) {
    // one pass over the pixels: log R/G, log B/G, log grey (lookup tables), and the grey on a
    // log scale in 8 bits for the texture
    static const std::array<float, 256> lg = [] {
        std::array<float, 256> l{};
        for (int i = 0; i < 256; ++i)
            l[static_cast<std::size_t>(i)] = static_cast<float>(std::log(i + 4.0));
        return l;
    }();
    static const std::array<unsigned char, 256> to8 = [] {
        std::array<unsigned char, 256> l{};
        for (int i = 0; i < 256; ++i)
            l[static_cast<std::size_t>(i)] = cv::saturate_cast<unsigned char>(
                255 * (std::log(i + 4.0) - std::log(4.0)) / (std::log(259.0) - std::log(4.0)));
        return l;
    }();
    Features F(4);
    for (auto& f : F) f.create(bgr.size(), CV_32F);
    cv::Mat g8(bgr.size(), CV_8U);
    for (int y = 0; y < bgr.rows; ++y) {
        const unsigned char* p = bgr.ptr<unsigned char>(y);
        float *c1 = F[0].ptr<float>(y), *c2 = F[1].ptr<float>(y), *li = F[2].ptr<float>(y);
        unsigned char* g = g8.ptr<unsigned char>(y);
        for (int x = 0; x < bgr.cols; ++x, p += 3) {
            const float b = lg[p[0]], gr = lg[p[1]], r = lg[p[2]];
            const int grey = (p[0] * 1868 + p[1] * 9617 + p[2] * 4899 + 8192) >> 14; // BT.601
            c1[x] = r - gr;
            c2[x] = b - gr;
            li[x] = lg[static_cast<std::size_t>(grey)];
            g[x] = to8[static_cast<std::size_t>(grey)];
        }
    }
    {
        // grain texture: small bright and dark details of the log-intensity (white + black
        // top-hat, structuring element below the grain size). Openings and closings keep large
        // steps in place, so unlike a local variance this does not bleed across the pile's edge;
        // in the log domain it does not see smooth shadows either.
        static const cv::Mat texlut = [] {
            cv::Mat l(1, 256, CV_32F);
            for (int i = 0; i < 256; ++i) l.at<float>(i) = static_cast<float>(std::log(i + 0.5));
            return l;
        }();
        cv::Mat op, cl;
        const cv::Mat se = disk(static_cast<int>(std::max(3.0, 0.7 * grain_px)));
        cv::morphologyEx(g8, op, cv::MORPH_OPEN, se);
        cv::morphologyEx(g8, cl, cv::MORPH_CLOSE, se);
        cv::LUT(cl - op, texlut, F[3]);
    }
    const int k = odd(grain_px);
    for (auto& x : F) cv::blur(x, x, cv::Size(k, k));
    return F;
}

SegmentResult lda_method(const TopView& v, std::optional<cv::Point2d> seed, double seed_r,
                         const SegmentSettings& s, const cv::Mat& valid) {
    const double grain_px = s.grain_mm * v.px_per_mm;
    Features F = lda_features(v.bgr, grain_px);

    // statistics on a coarser grid (a few 1e4 samples is plenty)
    const int st =
        std::max(1, static_cast<int>(std::lround(std::sqrt(cv::countNonZero(valid) / 80000.0))));
    const cv::Size small((valid.cols + st - 1) / st, (valid.rows + st - 1) / st);
    auto shrink = [&](const cv::Mat& m) {
        cv::Mat o;
        cv::resize(m, o, small, 0, 0, cv::INTER_NEAREST);
        return o;
    };
    Features Fs;
    for (const auto& f : F) Fs.push_back(shrink(f));
    TopView vs;
    vs.footprint = shrink(v.footprint);
    const cv::Mat valid_s = shrink(valid), band_s = border_band(vs, valid_s);
    // lighting: quadratic surface through the background's log-intensity, divided out
    {
        const cv::Mat q = fit_quadratic(Fs[2], band_s, 1);
        cv::Mat qf;
        cv::resize(q, qf, F[2].size(), 0, 0, cv::INTER_LINEAR);
        F[2] -= qf;
        Fs[2] -= q;
    }
    const std::vector<int> invariant = {0, 1, 3}, all = {0, 1, 2, 3};
    const double gs = grain_px / st; // grain size on the coarse grid

    cv::Mat seed_s = cv::Mat::zeros(small, CV_8U);
    SegmentResult r;
    if (!seed) {
        // no axis: the pile is the largest blob of background-unlike pixels
        const ClassStats b = stats(Fs, band_s);
        const int nf = static_cast<int>(Fs.size());
        cv::Mat cov(nf, nf, CV_64F, const_cast<double*>(b.cov.data())), inv;
        cv::invert(cov + cv::Mat::eye(nf, nf, CV_64F) * 1e-8, inv, cv::DECOMP_SVD);
        cv::Mat d2 = cv::Mat::zeros(small, CV_32F);
        for (int i = 0; i < nf; ++i)
            for (int j = 0; j < nf; ++j) {
                cv::Mat t;
                cv::multiply(Fs[static_cast<std::size_t>(i)] - b.mean[static_cast<std::size_t>(i)],
                             Fs[static_cast<std::size_t>(j)] - b.mean[static_cast<std::size_t>(j)],
                             t, inv.at<double>(i, j));
                d2 += t;
            }
        cv::Mat d;
        cv::sqrt(cv::max(d2, 0.0), d);
        const cv::Mat bin = (d > std::max(otsu_threshold(d, valid_s), 3.0)) & valid_s;
        cv::Point2d sv;
        const cv::Mat blob = pick_component(clean(bin, gs), std::nullopt, 0, &sv);
        cv::Mat dist;
        cv::distanceTransform(blob, dist, cv::DIST_L2, 3);
        double dmax = 0;
        cv::minMaxLoc(dist, nullptr, &dmax);
        seed = sv * st;
        seed_r = std::max(2.0, 0.5 * dmax * st);
    }
    cv::circle(seed_s, cv::Point(static_cast<int>(seed->x / st), static_cast<int>(seed->y / st)),
               std::max(1, static_cast<int>(seed_r / st)), cv::Scalar(255), cv::FILLED);
    seed_s &= valid_s;
    if (cv::countNonZero(seed_s) < 4)
        throw VisionError("pile not found (the axis is outside the picture)");

    // two rounds: seeds (axis disk vs border band), then each class away from the boundary
    cv::Mat p_mask = seed_s, b_mask = band_s & ~seed_s;
    Discriminant D, Dt;
    for (int pass = 0; pass < 2; ++pass) {
        const ClassStats P = stats(Fs, p_mask), B = stats(Fs, b_mask);
        Dt = fisher(P, B, {3});
        if (P.n < 4 || B.n < 4)
            throw VisionError("pile not found (no background visible around it)");
        const Discriminant Di = fisher(P, B, invariant);
        D = (s.invariant_only_dprime > 0 && Di.dprime >= s.invariant_only_dprime)
                ? Di
                : fisher(P, B, all);
        if (pass == 1) break;
        const cv::Mat bin = (project(Fs, D.w) > D.threshold) & valid_s;
        cv::Mat din, dout;
        cv::distanceTransform(bin, din, cv::DIST_L2, 3);
        cv::distanceTransform(~bin, dout, cv::DIST_L2, 3);
        const cv::Mat pe = (din > 2 * gs) & valid_s, nb = (dout > 4 * gs) & valid_s;
        if (cv::countNonZero(pe) > cv::countNonZero(seed_s)) p_mask = pe;
        if (cv::countNonZero(nb) > 100) b_mask = nb;
    }
    r.features = D.w[2] == 0 ? "chroma+texture" : "chroma+texture+intensity";
    r.dprime = D.dprime;
    if (!(D.dprime > 1.0))
        throw VisionError("pile not found (pile and background look alike: class separation d' = " +
                          std::to_string(D.dprime) + ")");
    r.score = (project(F, D.w) - D.threshold) * (1.0 / D.sd);
    // The texture alone, as a second classifier. Where the outermost grains are clear beads
    // in one layer on white paper, their colour and brightness are the paper's seen through
    // them and only their rims and highlights (grain texture) tell them from the table: the
    // discriminant above, fitted on the pile's interior, puts them on the table's side. Where
    // the texture alone says pile, in regions at least 1.5 grains wide (the body and a band of
    // beads along its edge; lone stray grains and chains of them one grain wide do not count),
    // that region is pile, and the higher of the two scores is the score the edges are read
    // from. Only when the texture alone separates the classes (d' >= texture_dprime): on a
    // table as textured as the pile it does not.
    r.score_fitted = r.score;
    r.texture = (F[3] * Dt.w[3] - Dt.threshold) * (1.0 / Dt.sd);
    r.texture_dprime = Dt.dprime;
    cv::Mat wide;
    if (s.texture_dprime > 0 && Dt.dprime >= s.texture_dprime) {
        wide = (r.texture > 0) & valid;
        cv::morphologyEx(wide, wide, cv::MORPH_OPEN,
                         disk(static_cast<int>(std::max(3.0, 1.5 * grain_px))));
        cv::Mat tex = r.texture.clone();
        tex.setTo(-1e3, ~wide);
        cv::Mat both; // a new buffer: score_fitted shares the old one
        cv::max(r.score, tex, both);
        r.score = both;
        r.features += ", texture alone";
    }
    cv::Mat bin = (r.score_fitted > 0) & valid;
    if (!wide.empty()) {
        // what the texture adds to the discriminant's pile where it is at least half a grain
        // wide (a band of clear beads), not the thin rim by which the texture, averaged over a
        // grain, reaches beyond any edge (on wood it read glass piles 0.3-0.7 % large)
        cv::Mat extra = wide & ~bin;
        cv::morphologyEx(extra, extra, cv::MORPH_OPEN,
                         disk(static_cast<int>(std::max(3.0, 0.5 * grain_px))));
        bin |= extra;
    }
    bin = clean(bin, grain_px);
    r.mask = pick_component(bin, seed, seed_r, &r.seed_view);
    return r;
}

} // namespace

double otsu_threshold(const cv::Mat& values, const cv::Mat& mask_in) {
    cv::Mat f = values;
    if (values.depth() != CV_32F) values.convertTo(f, CV_32F);
    const cv::Mat mask = mask_in.empty() ? cv::Mat(values.size(), CV_8U, cv::Scalar(255)) : mask_in;
    double lo = 0, hi = 0;
    cv::minMaxLoc(f, &lo, &hi, nullptr, nullptr, mask);
    if (!(hi > lo)) return lo;
    constexpr int bins = 256;
    std::vector<double> h(bins, 0.0);
    const double sc = (bins - 1) / (hi - lo);
    for (int r = 0; r < f.rows; ++r) {
        const float* p = f.ptr<float>(r);
        const unsigned char* m = mask.ptr<unsigned char>(r);
        for (int c = 0; c < f.cols; ++c)
            if (m[c]) h[static_cast<std::size_t>((p[c] - lo) * sc)] += 1;
    }
    double total = 0, sum = 0;
    for (int i = 0; i < bins; ++i)
        total += h[static_cast<std::size_t>(i)], sum += i * h[static_cast<std::size_t>(i)];
    double w0 = 0, s0 = 0, best = -1;
    int t = 0;
    for (int i = 0; i < bins; ++i) {
        w0 += h[static_cast<std::size_t>(i)];
        s0 += i * h[static_cast<std::size_t>(i)];
        if (w0 == 0 || w0 == total) continue;
        const double m0 = s0 / w0, m1 = (sum - s0) / (total - w0);
        const double v = w0 * (total - w0) * (m0 - m1) * (m0 - m1);
        if (v > best) best = v, t = i;
    }
    return lo + (t + 0.5) / sc;
}

SegmentMethod parse_segment_method(const std::string& name) {
    if (name == "otsu") return SegmentMethod::otsu;
    if (name == "flat") return SegmentMethod::flat;
    if (name == "lda") return SegmentMethod::lda;
    throw VisionError("unknown segmentation method \"" + name + "\" (known: otsu, flat, lda)");
}

std::string to_string(SegmentMethod m) {
    switch (m) {
    case SegmentMethod::otsu:
        return "otsu";
    case SegmentMethod::flat:
        return "flat";
    case SegmentMethod::lda:
        return "lda";
    }
    return "?";
}

void SegmentSettings::validate() const {
    if (!(grain_mm > 0 && grain_mm < 50))
        throw VisionError("--grain-mm must be in (0, 50) mm (got " + std::to_string(grain_mm) +
                          ")");
    if (!(invariant_only_dprime >= 0)) throw VisionError("invariant_only_dprime must be >= 0");
    if (!(texture_dprime >= 0)) throw VisionError("texture_dprime must be >= 0");
}

SegmentResult segment_pile(const TopView& v, std::optional<cv::Point2d> seed, double seed_r,
                           const SegmentSettings& s) {
    s.validate();
    const cv::Mat valid = v.footprint & ~v.target;
    if (cv::countNonZero(valid) < 100) throw VisionError("pile not found (empty view)");
    if (s.method == SegmentMethod::lda) return lda_method(v, seed, seed_r, s, valid);
    return threshold_method(v, seed, seed_r, s, valid);
}

} // namespace pilelab::vision

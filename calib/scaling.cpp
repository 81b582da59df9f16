// SPDX-License-Identifier: MIT
#include "calib/scaling.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/Dense>

#include "sim/random.h"

namespace pilelab::calib {
namespace {

struct Solved {
    double rss = std::numeric_limits<double>::infinity();
    Eigen::VectorXd coef; // a, b0, d1, ..., dK
};

/// Least squares of log y on the hinge basis for fixed transitions (log x).
Solved solve(const std::vector<double>& l, const std::vector<double>& ly,
             const std::vector<double>& lb) {
    const auto n = static_cast<Eigen::Index>(l.size());
    const auto k = static_cast<Eigen::Index>(lb.size());
    Eigen::MatrixXd A(n, 2 + k);
    Eigen::VectorXd b(n);
    for (Eigen::Index i = 0; i < n; ++i) {
        const double li = l[static_cast<std::size_t>(i)];
        A(i, 0) = 1.0;
        A(i, 1) = li;
        for (Eigen::Index m = 0; m < k; ++m)
            A(i, 2 + m) = std::max(li - lb[static_cast<std::size_t>(m)], 0.0);
        b(i) = ly[static_cast<std::size_t>(i)];
    }
    Solved s;
    s.coef = A.colPivHouseholderQr().solve(b);
    s.rss = (A * s.coef - b).squaredNorm();
    return s;
}

/// Every segment must hold the minimum number of distinct x values (repeated x, as in a sweep
/// with several cases per height or a bootstrap resample, do not fix a slope).
bool admissible(const std::vector<double>& l_sorted, const std::vector<double>& lb, int min_pts) {
    std::size_t i = 0;
    for (std::size_t m = 0; m <= lb.size(); ++m) {
        const double hi = m < lb.size() ? lb[m] : std::numeric_limits<double>::infinity();
        int distinct = 0;
        for (; i < l_sorted.size() && l_sorted[i] < hi; ++i)
            if (i == 0 || l_sorted[i] != l_sorted[i - 1] || distinct == 0) ++distinct;
        if (distinct < min_pts) return false;
    }
    return true;
}

/// Golden-section refinement of transition m with the others fixed.
void refine(const std::vector<double>& l, const std::vector<double>& ly,
            const std::vector<double>& ls, std::vector<double>& lb, std::size_t m, double lo,
            double hi, int min_pts) {
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    auto f = [&](double v) {
        std::vector<double> t = lb;
        t[m] = v;
        if (!std::is_sorted(t.begin(), t.end()) || !admissible(ls, t, min_pts))
            return std::numeric_limits<double>::infinity();
        return solve(l, ly, t).rss;
    };
    double a = lo, b = hi, c = b - g * (b - a), d = a + g * (b - a);
    double fc = f(c), fd = f(d);
    for (int it = 0; it < 60 && b - a > 1e-10; ++it) {
        if (fc < fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    const double best = fc < fd ? c : d;
    if (std::min(fc, fd) <= f(lb[m])) lb[m] = best;
}

PowerLawFit fit_once(const std::vector<double>& x, const std::vector<double>& y,
                     const PowerLawOptions& o) {
    std::vector<double> l(x.size()), ly(y.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
        l[i] = std::log(x[i]);
        ly[i] = std::log(y[i]);
    }
    std::vector<double> ls = l;
    std::sort(ls.begin(), ls.end());
    const int K = o.transitions;
    std::vector<double> lb;
    if (K > 0) {
        const int grid = K == 1 ? 200 : 60;
        const double lo = ls.front(), hi = ls.back();
        double best = std::numeric_limits<double>::infinity();
        std::vector<double> t(static_cast<std::size_t>(K));
        auto at = [&](int g) { return lo + (hi - lo) * (g + 0.5) / grid; };
        if (K == 1) {
            for (int g = 0; g < grid; ++g) {
                t[0] = at(g);
                if (!admissible(ls, t, o.min_points_per_segment)) continue;
                const double r = solve(l, ly, t).rss;
                if (r < best) {
                    best = r;
                    lb = t;
                }
            }
        } else {
            for (int g1 = 0; g1 < grid; ++g1)
                for (int g2 = g1 + 1; g2 < grid; ++g2) {
                    t[0] = at(g1);
                    t[1] = at(g2);
                    if (!admissible(ls, t, o.min_points_per_segment)) continue;
                    const double r = solve(l, ly, t).rss;
                    if (r < best) {
                        best = r;
                        lb = t;
                    }
                }
        }
        if (lb.empty())
            throw std::invalid_argument(
                "too few points for " + std::to_string(K) + " transition(s) with " +
                std::to_string(o.min_points_per_segment) + " points per segment");
        const double step = (hi - lo) / (K == 1 ? 200 : 60);
        for (int pass = 0; pass < 3; ++pass)
            for (std::size_t m = 0; m < lb.size(); ++m)
                refine(l, ly, ls, lb, m, lb[m] - 1.5 * step, lb[m] + 1.5 * step,
                       o.min_points_per_segment);
    }
    const Solved s = solve(l, ly, lb);
    PowerLawFit f;
    f.n = x.size();
    f.rms_log = std::sqrt(s.rss / static_cast<double>(x.size()));
    double a = s.coef(0), b = s.coef(1);
    f.exponents.push_back(b);
    f.prefactors.push_back(std::exp(a));
    for (std::size_t m = 0; m < lb.size(); ++m) {
        const double dm = s.coef(static_cast<Eigen::Index>(2 + m));
        a -= dm * lb[m];
        b += dm;
        f.exponents.push_back(b);
        f.prefactors.push_back(std::exp(a));
        f.breaks.push_back(std::exp(lb[m]));
    }
    return f;
}

/// A robust standard error of bootstrap replicates: half the 16-84 % range (= sigma for a
/// normal spread). The sample sd is ruled by the few resamples in which a transition slides to
/// the edge of the data and a short segment's exponent runs away.
double robust_se(std::vector<double> v) {
    if (v.size() < 2) return std::numeric_limits<double>::quiet_NaN();
    std::sort(v.begin(), v.end());
    auto q = [&](double p) {
        const double pos = p * static_cast<double>(v.size() - 1);
        const auto lo = static_cast<std::size_t>(std::floor(pos));
        const std::size_t hi = std::min(lo + 1, v.size() - 1);
        return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
    };
    return 0.5 * (q(0.84) - q(0.16));
}

} // namespace

double PowerLawFit::operator()(double x) const {
    std::size_t k = 0;
    while (k < breaks.size() && x > breaks[k]) ++k;
    return prefactors[k] * std::pow(x, exponents[k]);
}

PowerLawFit fit_power_law(const std::vector<double>& x, const std::vector<double>& y,
                          const PowerLawOptions& o) {
    if (x.size() != y.size()) throw std::invalid_argument("x and y differ in length");
    if (o.transitions < 0 || o.transitions > 2)
        throw std::invalid_argument("transitions must be 0, 1 or 2");
    const std::size_t need =
        static_cast<std::size_t>((o.transitions + 1) * std::max(o.min_points_per_segment, 2));
    if (x.size() < need)
        throw std::invalid_argument("need at least " + std::to_string(need) + " points, got " +
                                    std::to_string(x.size()));
    for (std::size_t i = 0; i < x.size(); ++i)
        if (!(x[i] > 0) || !(y[i] > 0) || !std::isfinite(x[i]) || !std::isfinite(y[i]))
            throw std::invalid_argument("power-law fits need positive finite x and y (point " +
                                        std::to_string(i) + ")");
    PowerLawFit f = fit_once(x, y, o);
    if (o.bootstrap <= 0) return f;
    sim::Rng rng(sim::mix_seed(o.seed, 0xb007ULL));
    const std::size_t K = f.breaks.size();
    std::vector<std::vector<double>> br(K), ex(K + 1), pf(K + 1);
    std::vector<double> bx(x.size()), by(y.size());
    for (int r = 0; r < o.bootstrap; ++r) {
        for (std::size_t i = 0; i < x.size(); ++i) {
            const auto j = static_cast<std::size_t>(rng.below(x.size()));
            bx[i] = x[j];
            by[i] = y[j];
        }
        try {
            const PowerLawFit b = fit_once(bx, by, o);
            for (std::size_t k = 0; k < K; ++k) br[k].push_back(b.breaks[k]);
            for (std::size_t k = 0; k <= K; ++k) {
                ex[k].push_back(b.exponents[k]);
                pf[k].push_back(b.prefactors[k]);
            }
        } catch (const std::invalid_argument&) { // a resample without enough distinct points
        }
    }
    f.bootstrap = static_cast<int>(ex[0].size());
    for (std::size_t k = 0; k < K; ++k) f.breaks_se.push_back(robust_se(br[k]));
    for (std::size_t k = 0; k <= K; ++k) {
        f.exponents_se.push_back(robust_se(ex[k]));
        f.prefactors_se.push_back(robust_se(pf[k]));
    }
    return f;
}

} // namespace pilelab::calib

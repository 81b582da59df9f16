// SPDX-License-Identifier: MIT
// The two-stage calibration driver (calib/calibrate.h): NLopt searches, the response surface
// over DEM evaluations and the Gauss-Newton uncertainties.
#include "calib/calibrate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

#include <Eigen/Dense>
#include <nlopt.hpp>
#include <omp.h>

#include "sim/random.h"

namespace pilelab::calib {
namespace {

constexpr double inf = std::numeric_limits<double>::infinity();
const double nan_v = std::numeric_limits<double>::quiet_NaN();

std::string num(double v, const char* f = "%.6g") {
    char b[40];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

/// Derivative-free algorithms that take bound constraints.
const char* const algorithms[] = {"GN_CRS2_LM",  "GN_ISRES",         "GN_ESCH",  "GN_DIRECT",
                                  "GN_DIRECT_L", "GN_DIRECT_L_RAND", "GN_AGS",   "LN_BOBYQA",
                                  "LN_COBYLA",   "LN_NELDERMEAD",    "LN_SBPLX", "LN_NEWUOA_BOUND",
                                  "LN_PRAXIS"};

nlopt::algorithm algorithm_of(const std::string& name) {
    return static_cast<nlopt::algorithm>(nlopt_algorithm_from_string(name.c_str()));
}

bool is_global(const std::string& name) {
    return name.rfind("GN_", 0) == 0;
}

using Minimum = OptimizerResult;

} // namespace

// Exceptions thrown by f (a failing DEM column, an interruption) are rethrown as they were:
// NLopt's C++ wrapper would turn them into a generic std::runtime_error.
OptimizerResult minimize(const OptimizerSettings& o, const std::string& key,
                         const std::vector<double>& lo, const std::vector<double>& hi,
                         std::vector<double> x0,
                         const std::function<double(const std::vector<double>&)>& f,
                         double initial_step_fraction) {
    const unsigned n = static_cast<unsigned>(lo.size());
    struct Ctx {
        const std::function<double(const std::vector<double>&)>* f;
        std::exception_ptr error;
        int evals = 0, max_evals = 0;
        bool budget_hit = false;
        double best = inf;
        std::vector<double> best_x;
    } ctx{&f, nullptr, 0, o.max_evals, false, inf, {}};
    auto call = [](const std::vector<double>& x, std::vector<double>&, void* data) -> double {
        auto* c = static_cast<Ctx*>(data);
        // after a failure some algorithms (CRS2 filling its population) still ask for points
        // before they see the forced stop: evaluate nothing more
        if (c->error) throw nlopt::forced_stop();
        // the budget is a hard limit: CRS2 with a small population asks for more points than
        // its maxeval (its local mutations are not counted against it)
        if (c->evals >= c->max_evals) {
            c->budget_hit = true;
            throw nlopt::forced_stop();
        }
        try {
            const double v = (*c->f)(x);
            ++c->evals;
            if (v < c->best) {
                c->best = v;
                c->best_x = x;
            }
            return std::isfinite(v) ? v : 1e300;
        } catch (...) {
            c->error = std::current_exception();
            throw nlopt::forced_stop();
        }
    };
    nlopt::opt opt(algorithm_of(o.algorithm), n);
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(call, &ctx);
    opt.set_maxeval(o.max_evals);
    if (o.population > 0) opt.set_population(static_cast<unsigned>(o.population));
    if (o.xtol_rel > 0) opt.set_xtol_rel(o.xtol_rel);
    if (o.ftol_abs > 0) opt.set_ftol_abs(o.ftol_abs);
    if (std::isfinite(o.stopval)) opt.set_stopval(o.stopval);
    if (o.max_time_s > 0) opt.set_maxtime(o.max_time_s);
    if (!is_global(o.algorithm)) {
        std::vector<double> step(n);
        for (unsigned k = 0; k < n; ++k) step[k] = initial_step_fraction * (hi[k] - lo[k]);
        opt.set_initial_step(step);
    }
    for (unsigned k = 0; k < n; ++k) x0[k] = std::clamp(x0[k], lo[k], hi[k]);
    nlopt::srand(o.seed);
    Minimum m;
    double fx = inf;
    try {
        const nlopt::result r = opt.optimize(x0, fx);
        switch (r) {
        case nlopt::SUCCESS:
            m.reason = "success";
            break;
        case nlopt::STOPVAL_REACHED:
            m.reason = "stopval reached";
            break;
        case nlopt::FTOL_REACHED:
            m.reason = "ftol reached";
            break;
        case nlopt::XTOL_REACHED:
            m.reason = "xtol reached";
            break;
        case nlopt::MAXEVAL_REACHED:
            m.reason = "evaluation budget used";
            break;
        case nlopt::MAXTIME_REACHED:
            m.reason = "time limit reached";
            break;
        default:
            m.reason = "nlopt result " + std::to_string(static_cast<int>(r));
        }
    } catch (const nlopt::forced_stop&) {
        if (ctx.error) std::rethrow_exception(ctx.error);
        if (!ctx.budget_hit) throw;
        m.reason = "evaluation budget used";
    } catch (const nlopt::roundoff_limited&) {
        m.reason = "roundoff limited";
    } catch (const std::invalid_argument& e) {
        if (ctx.error) std::rethrow_exception(ctx.error);
        throw CalibrationError(key + ": NLopt refused the settings (algorithm " + o.algorithm +
                               ", population " + std::to_string(o.population) + ", " +
                               std::to_string(n) + " parameters): " + e.what() +
                               "; CRS2 needs a population of at least n + 1");
    } catch (const std::runtime_error&) {
        if (ctx.error) std::rethrow_exception(ctx.error);
        throw;
    }
    if (ctx.error) std::rethrow_exception(ctx.error);
    m.x = ctx.best_x.empty() ? x0 : ctx.best_x;
    m.f = ctx.best;
    m.evals = ctx.evals;
    return m;
}

namespace {

/// Covariance (J^T W J + P)^-1 with unidentified directions marked by infinite sd.
void gauss_newton_covariance(const Eigen::MatrixXd& J, const Eigen::VectorXd& w,
                             const Eigen::VectorXd& prior_precision, Estimate& e) {
    const Eigen::Index n = J.cols();
    Eigen::MatrixXd F = J.transpose() * w.asDiagonal() * J;
    F.diagonal() += prior_precision;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(F);
    const Eigen::VectorXd ev = es.eigenvalues();
    const double top = std::max(ev.maxCoeff(), 0.0);
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n);
    std::vector<bool> weak(static_cast<std::size_t>(n), false);
    for (Eigen::Index k = 0; k < n; ++k) {
        const Eigen::VectorXd v = es.eigenvectors().col(k);
        if (!(ev(k) > 1e-10 * top) || !(top > 0)) {
            for (Eigen::Index j = 0; j < n; ++j)
                if (std::abs(v(j)) > 0.1) weak[static_cast<std::size_t>(j)] = true;
            continue;
        }
        C += v * v.transpose() / ev(k);
    }
    e.cov.assign(static_cast<std::size_t>(n), std::vector<double>(static_cast<std::size_t>(n)));
    e.sd.assign(static_cast<std::size_t>(n), 0.0);
    for (Eigen::Index i = 0; i < n; ++i) {
        for (Eigen::Index j = 0; j < n; ++j)
            e.cov[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] = C(i, j);
        e.sd[static_cast<std::size_t>(i)] =
            weak[static_cast<std::size_t>(i)] ? inf : std::sqrt(std::max(C(i, i), 0.0));
    }
}

/// The free parameters of one stage (indices into CalibrationSettings::free).
std::vector<std::size_t> stage_params(const CalibrationSettings& s, bool (*affects)(Param)) {
    std::vector<std::size_t> k;
    for (std::size_t i = 0; i < s.free.size(); ++i)
        if (affects(s.free[i].which)) k.push_back(i);
    return k;
}

std::vector<ParameterSpec> subset(const std::vector<ParameterSpec>& all,
                                  const std::vector<std::size_t>& idx) {
    std::vector<ParameterSpec> v;
    for (auto i : idx) v.push_back(all[i]);
    return v;
}

// ---------------------------------------------------------------- surrogate stage

std::vector<double> surrogate_Rr(const Surrogate& sg, const std::vector<DataPoint>& pts,
                                 const ParamValues& v) {
    std::vector<double> r(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i)
        r[i] = sg.predict(pts[i].alpha, pts[i].fraction_1, v);
    return r;
}

/// chi^2 with per-point multiplicities (the bootstrap's resampling weights).
double weighted_chi2(const std::vector<DataPoint>& pts, const std::vector<double>& Rr,
                     const std::vector<double>& mult) {
    double c = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        if (!pts[i].in_fit || mult[i] == 0) continue;
        if (!std::isfinite(Rr[i])) return inf;
        const double r = (Rr[i] - pts[i].Rr) / pts[i].sigma_Rr;
        c += mult[i] * r * r;
    }
    return c;
}

StageResult surrogate_stage(const CalibrationSettings& s, const Surrogate& sg,
                            const std::vector<std::size_t>& idx, const ParamValues& fixed,
                            CalibrationResult& res, const CalibrationHooks& h) {
    const double t0 = omp_get_wtime();
    StageResult st;
    st.stage = "surrogate";
    const auto spec = subset(s.free, idx);
    for (const auto& p : spec) {
        st.params.push_back(p.which);
        st.lower.push_back(p.lower);
        st.upper.push_back(p.upper);
        st.start.push_back(p.start_value());
    }
    const auto& pts = s.data;
    std::vector<double> ones(pts.size(), 1.0);
    auto objective = [&](const std::vector<double>& x, const std::vector<double>& mult) {
        const ParamValues v = values_at(fixed, spec, x);
        return weighted_chi2(pts, surrogate_Rr(sg, pts, v), mult) + prior_chi2(spec, x);
    };
    int counter = 0;
    auto logged = [&](const std::vector<double>& x) {
        const ParamValues v = values_at(fixed, spec, x);
        Evaluation e;
        e.stage = "surrogate";
        e.index = ++counter;
        e.x = x;
        e.Rr = surrogate_Rr(sg, pts, v);
        e.chi2_data = data_chi2(pts, e.Rr);
        e.chi2_prior = prior_chi2(spec, x);
        e.chi2 = e.chi2_data + e.chi2_prior;
        res.evaluations.push_back(std::move(e));
        return res.evaluations.back().chi2;
    };
    Minimum g = minimize(s.surrogate_opt, "surrogate", st.lower, st.upper, st.start, logged);
    // polish: the surrogate is smooth, so a local quadratic-model method converges quickly
    OptimizerSettings pol;
    pol.algorithm = "LN_BOBYQA";
    pol.max_evals = 1000;
    pol.xtol_rel = 1e-10;
    Minimum p = minimize(pol, "surrogate polish", st.lower, st.upper, g.x, logged, 0.02);
    const Minimum& m = p.f <= g.f ? p : g;
    st.best_x = m.x;
    st.best_chi2 = m.f;
    st.evals = g.evals + p.evals;
    st.stop_reason = s.surrogate_opt.algorithm + ": " + g.reason + ", then LN_BOBYQA: " + p.reason;

    Estimate& e = st.estimate;
    e.x = m.x;
    e.chi2 = m.f;
    e.Rr = surrogate_Rr(sg, pts, values_at(fixed, spec, m.x));
    // Jacobian of the fit points' Rr by central differences (one-sided at a bound)
    const std::size_t n = spec.size();
    std::vector<std::size_t> fit;
    for (std::size_t i = 0; i < pts.size(); ++i)
        if (pts[i].in_fit) fit.push_back(i);
    Eigen::MatrixXd J(static_cast<Eigen::Index>(fit.size()), static_cast<Eigen::Index>(n));
    Eigen::VectorXd w(static_cast<Eigen::Index>(fit.size())), P(static_cast<Eigen::Index>(n));
    for (std::size_t k = 0; k < n; ++k) {
        const double hk = 1e-5 * (st.upper[k] - st.lower[k]);
        std::vector<double> a = m.x, b = m.x;
        a[k] = std::max(m.x[k] - hk, st.lower[k]);
        b[k] = std::min(m.x[k] + hk, st.upper[k]);
        const auto ra = surrogate_Rr(sg, pts, values_at(fixed, spec, a));
        const auto rb = surrogate_Rr(sg, pts, values_at(fixed, spec, b));
        for (std::size_t j = 0; j < fit.size(); ++j)
            J(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(k)) =
                (rb[fit[j]] - ra[fit[j]]) / (b[k] - a[k]);
        P(static_cast<Eigen::Index>(k)) =
            spec[k].has_prior() ? 1.0 / (spec[k].prior_sd * spec[k].prior_sd) : 0.0;
    }
    for (std::size_t j = 0; j < fit.size(); ++j)
        w(static_cast<Eigen::Index>(j)) = 1.0 / (pts[fit[j]].sigma_Rr * pts[fit[j]].sigma_Rr);
    gauss_newton_covariance(J, w, P, e);
    e.method = "surrogate minimum; sd from the Gauss-Newton curvature of chi^2 (J^T W J + prior "
               "precision), J by central differences";

    // bootstrap over the data points (priors kept), when the data can identify the parameters
    if (s.bootstrap > 0 && fit.size() >= n + 1) {
        sim::Rng rng(sim::mix_seed(s.surrogate_opt.seed, 0xb0075ULL));
        std::vector<std::vector<double>> xs;
        OptimizerSettings bo;
        bo.algorithm = "LN_BOBYQA";
        bo.max_evals = 400;
        bo.xtol_rel = 1e-8;
        for (int b = 0; b < s.bootstrap; ++b) {
            std::vector<double> mult(pts.size(), 0.0);
            for (std::size_t j = 0; j < fit.size(); ++j) mult[fit[rng.below(fit.size())]] += 1.0;
            const auto mb = minimize(
                bo, "surrogate bootstrap", st.lower, st.upper, m.x,
                [&](const std::vector<double>& x) { return objective(x, mult); }, 0.05);
            xs.push_back(mb.x);
        }
        e.boot_sd.assign(n, 0.0);
        for (std::size_t k = 0; k < n; ++k) {
            double mean = 0, q = 0;
            for (const auto& x : xs) mean += x[k];
            mean /= static_cast<double>(xs.size());
            for (const auto& x : xs) q += (x[k] - mean) * (x[k] - mean);
            e.boot_sd[k] = std::sqrt(q / static_cast<double>(xs.size() - 1));
        }
        e.boot_samples = static_cast<int>(xs.size());
    }
    for (std::size_t k = 0; k < n; ++k) {
        const double span = st.upper[k] - st.lower[k];
        if (m.x[k] - st.lower[k] < 1e-4 * span || st.upper[k] - m.x[k] < 1e-4 * span)
            e.warnings.push_back(std::string(to_string(spec[k].which)) +
                                 " ends on a bound of its range (" + num(m.x[k]) +
                                 "): widen the bounds or check the data");
    }
    if (sg.curve().breaks.size() == 1)
        for (std::size_t i : fit) {
            const double ae =
                point_alpha_eff(pts[i].alpha, pts[i].fraction_1, values_at(fixed, spec, m.x));
            if (ae < sg.alpha_eff_min() * 0.9 || ae > sg.alpha_eff_max() * 1.1)
                e.warnings.push_back("point " + pts[i].id + ": alpha_eff = " + num(ae) +
                                     " lies outside the master curve's data (" +
                                     num(sg.alpha_eff_min()) + " .. " + num(sg.alpha_eff_max()) +
                                     "): the surrogate extrapolates");
        }
    st.wall_s = omp_get_wtime() - t0;
    if (h.log)
        h.log("surrogate stage: chi2 = " + num(m.f) + " after " + std::to_string(st.evals) +
              " evaluations in " + num(st.wall_s, "%.3f") + " s");
    return st;
}

// ---------------------------------------------------------------- response surface

/// Each fit point's Rr as a polynomial (order 1 or 2) in u = (x - c) / half, least squares over
/// the DEM evaluations.
struct ResponseSurface {
    int order = 1;
    std::vector<double> c, half;
    Eigen::MatrixXd coef;   ///< [terms x points]
    Eigen::MatrixXd XtXinv; ///< [terms x terms]
    std::vector<double> s2; ///< residual variance per point

    static int terms(int order, std::size_t n) {
        return order == 1 ? static_cast<int>(1 + n) : static_cast<int>(1 + n + n * (n + 1) / 2);
    }
    Eigen::VectorXd phi(const std::vector<double>& x) const {
        const std::size_t n = c.size();
        Eigen::VectorXd f(terms(order, n));
        Eigen::Index t = 0;
        f(t++) = 1.0;
        std::vector<double> u(n);
        for (std::size_t k = 0; k < n; ++k) f(t++) = u[k] = (x[k] - c[k]) / half[k];
        if (order == 2)
            for (std::size_t k = 0; k < n; ++k)
                for (std::size_t l = k; l < n; ++l) f(t++) = u[k] * u[l];
        return f;
    }
    Eigen::MatrixXd dphi(const std::vector<double>& x) const { // [terms x n]
        const std::size_t n = c.size();
        Eigen::MatrixXd d = Eigen::MatrixXd::Zero(terms(order, n), static_cast<Eigen::Index>(n));
        std::vector<double> u(n);
        for (std::size_t k = 0; k < n; ++k) u[k] = (x[k] - c[k]) / half[k];
        Eigen::Index t = 1;
        for (std::size_t k = 0; k < n; ++k) d(t++, static_cast<Eigen::Index>(k)) = 1.0 / half[k];
        if (order == 2)
            for (std::size_t k = 0; k < n; ++k)
                for (std::size_t l = k; l < n; ++l) {
                    d(t, static_cast<Eigen::Index>(k)) += u[l] / half[k];
                    d(t, static_cast<Eigen::Index>(l)) += u[k] / half[l];
                    ++t;
                }
        return d;
    }
    double predict(std::size_t j, const std::vector<double>& x) const {
        return phi(x).dot(coef.col(static_cast<Eigen::Index>(j)));
    }
    double pred_var(std::size_t j, const std::vector<double>& x) const {
        const Eigen::VectorXd f = phi(x);
        return s2[j] * f.dot(XtXinv * f);
    }
};

bool fit_surface(const std::vector<std::vector<double>>& X,
                 const std::vector<std::vector<double>>& Y, const std::vector<double>& c,
                 const std::vector<double>& half, int order, ResponseSurface& rs) {
    const std::size_t n = c.size();
    const int p = ResponseSurface::terms(order, n);
    if (static_cast<int>(X.size()) < p + 1) return false;
    rs.order = order;
    rs.c = c;
    rs.half = half;
    const auto N = static_cast<Eigen::Index>(X.size());
    Eigen::MatrixXd A(N, p);
    for (Eigen::Index i = 0; i < N; ++i) A.row(i) = rs.phi(X[static_cast<std::size_t>(i)]);
    const std::size_t m = Y.front().size();
    Eigen::MatrixXd B(N, static_cast<Eigen::Index>(m));
    for (Eigen::Index i = 0; i < N; ++i)
        for (std::size_t j = 0; j < m; ++j)
            B(i, static_cast<Eigen::Index>(j)) = Y[static_cast<std::size_t>(i)][j];
    const Eigen::MatrixXd AtA = A.transpose() * A;
    Eigen::FullPivLU<Eigen::MatrixXd> lu(AtA);
    if (lu.rank() < p) return false;
    rs.XtXinv = lu.inverse();
    rs.coef = rs.XtXinv * (A.transpose() * B);
    rs.s2.assign(m, 0.0);
    const Eigen::MatrixXd R = A * rs.coef - B;
    for (std::size_t j = 0; j < m; ++j)
        rs.s2[j] = R.col(static_cast<Eigen::Index>(j)).squaredNorm() / static_cast<double>(N - p);
    return true;
}

// ---------------------------------------------------------------- DEM stage

StageResult dem_stage(const CalibrationSettings& s, const std::vector<std::size_t>& idx,
                      const ParamValues& fixed, const std::vector<double>& center,
                      const std::vector<bool>& boxed, CalibrationResult& res,
                      const CalibrationHooks& h) {
    const double t0 = omp_get_wtime();
    StageResult st;
    st.stage = "dem";
    const auto spec = subset(s.free, idx);
    const std::size_t n = spec.size();
    for (std::size_t k = 0; k < n; ++k) {
        const auto& p = spec[k];
        st.params.push_back(p.which);
        double lo = p.lower, hi = p.upper;
        if (boxed[k]) {
            const double half = s.box_fraction * (p.upper - p.lower);
            lo = center[k] - half;
            hi = center[k] + half;
            if (lo < p.lower) {
                hi = std::min(p.upper, hi + (p.lower - lo));
                lo = p.lower;
            }
            if (hi > p.upper) {
                lo = std::max(p.lower, lo - (hi - p.upper));
                hi = p.upper;
            }
        }
        st.lower.push_back(lo);
        st.upper.push_back(hi);
        st.start.push_back(std::clamp(center[k], lo, hi));
    }
    // the model columns of the fit points
    const auto& pts = s.data;
    std::vector<std::size_t> fit;
    std::vector<ModelColumn> cols;
    for (std::size_t i = 0; i < pts.size(); ++i)
        if (pts[i].in_fit) {
            fit.push_back(i);
            cols.push_back(model_column(s.model, pts[i]));
        }
    std::size_t per_eval = 0;
    {
        std::vector<ModelColumn> u;
        for (const auto& c : cols)
            if (std::find(u.begin(), u.end(), c) == u.end()) u.push_back(c);
        per_eval = u.size() * static_cast<std::size_t>(s.model.seeds);
    }
    std::vector<std::vector<double>> X, Y;
    double compute_wall = 0;
    int counter = 0;
    StageProgress prog;
    prog.stage = "dem";
    prog.max_evals = s.dem_opt.max_evals;
    auto report = [&](std::size_t done) {
        prog.cases_done = done;
        prog.cases_total = per_eval;
        prog.wall_s = omp_get_wtime() - t0;
        const std::size_t remaining =
            static_cast<std::size_t>(std::max(0, prog.max_evals - prog.eval)) * per_eval +
            (per_eval - std::min(done, per_eval));
        prog.eta_s = prog.computed > 0 ? compute_wall / static_cast<double>(prog.computed) *
                                             static_cast<double>(remaining)
                                       : nan_v;
        if (h.progress) h.progress(prog);
    };
    auto objective = [&](const std::vector<double>& x) {
        const double te = omp_get_wtime();
        const ParamValues v = values_at(fixed, spec, x);
        ++counter;
        prog.eval = counter;
        report(0);
        std::size_t base_computed = prog.computed, base_cached = prog.cached;
        const DemPrediction d = predict_dem(
            s.model, cols, v,
            [&](const RunnerProgress& rp) {
                prog.computed = base_computed + (rp.done - rp.cached);
                prog.cached = base_cached + rp.cached;
                report(rp.done);
            },
            h.stop_requested);
        const double dt = omp_get_wtime() - te;
        if (d.computed > 0) compute_wall += dt;
        prog.computed = base_computed + d.computed;
        prog.cached = base_cached + d.cached;
        Evaluation e;
        e.stage = "dem";
        e.index = counter;
        e.x = x;
        e.Rr.assign(pts.size(), nan_v);
        e.Rr_sd.assign(pts.size(), nan_v);
        for (std::size_t j = 0; j < fit.size(); ++j) {
            e.Rr[fit[j]] = d.Rr_mean[j];
            e.Rr_sd[fit[j]] = d.Rr_sd[j];
        }
        e.chi2_data = data_chi2(pts, e.Rr);
        e.chi2_prior = prior_chi2(spec, x);
        e.chi2 = e.chi2_data + e.chi2_prior;
        e.computed = d.computed;
        e.cached = d.cached;
        e.wall_s = dt;
        st.computed += d.computed;
        st.cached += d.cached;
        X.push_back(x);
        Y.push_back(d.Rr_mean);
        prog.best_chi2 = std::min(prog.best_chi2, e.chi2);
        for (const auto& wmsg : d.warnings)
            if (std::find(st.estimate.warnings.begin(), st.estimate.warnings.end(), wmsg) ==
                st.estimate.warnings.end())
                st.estimate.warnings.push_back(wmsg);
        if (h.evaluated) h.evaluated(e);
        res.evaluations.push_back(e);
        return e.chi2;
    };
    const Minimum m = minimize(s.dem_opt, "dem", st.lower, st.upper, st.start, objective);
    st.best_x = m.x;
    st.best_chi2 = m.f;
    st.evals = m.evals;
    st.stop_reason = s.dem_opt.algorithm + ": " + m.reason;

    // response surface over the evaluations: quadratic with enough points, else linear
    Estimate& e = st.estimate;
    std::vector<double> c(n), half(n);
    for (std::size_t k = 0; k < n; ++k) {
        c[k] = 0.5 * (st.lower[k] + st.upper[k]);
        half[k] = 0.5 * (st.upper[k] - st.lower[k]);
    }
    ResponseSurface rs;
    const bool quad = static_cast<int>(X.size()) >= 2 * ResponseSurface::terms(2, n) &&
                      fit_surface(X, Y, c, half, 2, rs);
    const bool ok = quad || fit_surface(X, Y, c, half, 1, rs);
    st.dem_noise.assign(pts.size(), nan_v);
    if (!ok) {
        e.x = m.x;
        e.chi2 = m.f;
        e.sd.assign(n, nan_v);
        e.method = "best DEM evaluation (too few evaluations for a response surface: need at "
                   "least " +
                   std::to_string(ResponseSurface::terms(1, n) + 1) + ")";
        e.Rr.clear();
        for (const auto& ev : res.evaluations)
            if (ev.stage == "dem" && ev.x == m.x) e.Rr = ev.Rr;
    } else {
        for (std::size_t j = 0; j < fit.size(); ++j) st.dem_noise[fit[j]] = std::sqrt(rs.s2[j]);
        auto chi2_rs = [&](const std::vector<double>& x) {
            double q = prior_chi2(spec, x);
            for (std::size_t j = 0; j < fit.size(); ++j) {
                const auto& p = pts[fit[j]];
                const double r = (rs.predict(j, x) - p.Rr) / p.sigma_Rr;
                q += r * r;
            }
            return q;
        };
        OptimizerSettings lo;
        lo.algorithm = "LN_BOBYQA";
        lo.max_evals = 2000;
        lo.xtol_rel = 1e-10;
        Minimum a = minimize(lo, "dem response surface", st.lower, st.upper, m.x, chi2_rs, 0.1);
        Minimum b = minimize(lo, "dem response surface", st.lower, st.upper, c, chi2_rs, 0.1);
        const Minimum& best = a.f <= b.f ? a : b;
        e.x = best.x;
        e.chi2 = best.f;
        e.Rr.assign(pts.size(), nan_v);
        for (std::size_t j = 0; j < fit.size(); ++j) e.Rr[fit[j]] = rs.predict(j, best.x);
        // Gauss-Newton with the data variance plus the surface's prediction variance
        Eigen::MatrixXd J(static_cast<Eigen::Index>(fit.size()), static_cast<Eigen::Index>(n));
        Eigen::VectorXd w(static_cast<Eigen::Index>(fit.size())), P(static_cast<Eigen::Index>(n));
        const Eigen::MatrixXd dphi = rs.dphi(best.x);
        for (std::size_t j = 0; j < fit.size(); ++j) {
            const Eigen::VectorXd g = dphi.transpose() * rs.coef.col(static_cast<Eigen::Index>(j));
            J.row(static_cast<Eigen::Index>(j)) = g.transpose();
            const double sg = pts[fit[j]].sigma_Rr;
            w(static_cast<Eigen::Index>(j)) = 1.0 / (sg * sg + rs.pred_var(j, best.x));
        }
        for (std::size_t k = 0; k < n; ++k)
            P(static_cast<Eigen::Index>(k)) =
                spec[k].has_prior() ? 1.0 / (spec[k].prior_sd * spec[k].prior_sd) : 0.0;
        gauss_newton_covariance(J, w, P, e);
        e.method = std::string("minimum of chi^2 on a ") + (quad ? "quadratic" : "linear") +
                   " response surface of each point's Rr fitted to " + std::to_string(X.size()) +
                   " DEM evaluations; sd from its Gauss-Newton curvature with the data variance "
                   "plus the surface's prediction variance (DEM noise)";
        for (std::size_t k = 0; k < n; ++k) {
            const double span = st.upper[k] - st.lower[k];
            const bool at_lo = best.x[k] - st.lower[k] < 1e-3 * span;
            const bool at_hi = st.upper[k] - best.x[k] < 1e-3 * span;
            if ((at_lo && st.lower[k] > spec[k].lower) || (at_hi && st.upper[k] < spec[k].upper))
                e.warnings.push_back(std::string(to_string(spec[k].which)) +
                                     ": the estimate lies on the edge of the DEM box [" +
                                     num(st.lower[k]) + ", " + num(st.upper[k]) +
                                     "]: widen dem.box_fraction or check the surrogate");
            else if (at_lo || at_hi)
                e.warnings.push_back(std::string(to_string(spec[k].which)) +
                                     ": the estimate lies on a bound of its range");
        }
    }
    st.wall_s = omp_get_wtime() - t0;
    if (h.log)
        h.log("DEM stage: " + std::to_string(st.evals) + " evaluations, " +
              std::to_string(st.computed) + " columns run, " + std::to_string(st.cached) +
              " from the cache, " + num(st.wall_s, "%.1f") + " s");
    return st;
}

} // namespace

// ---------------------------------------------------------------- public

void OptimizerSettings::validate(const std::string& prefix) const {
    bool known = false;
    for (const char* a : algorithms) known = known || algorithm == a;
    if (!known)
        throw CalibrationError(prefix + ".algorithm: unknown algorithm \"" + algorithm +
                               "\" (known: " + nlopt_algorithm_names() + ")");
    if (max_evals < 1)
        throw CalibrationError(prefix + ".max_evals: must be >= 1, got " +
                               std::to_string(max_evals));
    if (population < 0) throw CalibrationError(prefix + ".population: must be >= 0 (0 = default)");
    if (xtol_rel < 0) throw CalibrationError(prefix + ".xtol_rel: must be >= 0");
    if (ftol_abs < 0) throw CalibrationError(prefix + ".ftol_abs: must be >= 0");
    if (max_time_s < 0) throw CalibrationError(prefix + ".max_time_s: must be >= 0");
}

std::string nlopt_algorithm_names() {
    std::string s;
    for (const char* a : algorithms) s += (s.empty() ? "" : ", ") + std::string(a);
    return s;
}

void CalibrationSettings::validate() const {
    if (free.empty()) throw CalibrationError("parameters: no free parameter");
    for (std::size_t i = 0; i < free.size(); ++i) {
        free[i].validate(std::string("parameters.") + to_string(free[i].which));
        for (std::size_t j = 0; j < i; ++j) {
            if (free[j].which == free[i].which)
                throw CalibrationError(std::string("parameters.") + to_string(free[i].which) +
                                       ": given twice");
            const bool w_all = free[i].which == Param::mu_w || free[j].which == Param::mu_w;
            const bool w_one = free[i].which == Param::mu_w_1 || free[i].which == Param::mu_w_2 ||
                               free[j].which == Param::mu_w_1 || free[j].which == Param::mu_w_2;
            if (w_all && w_one)
                throw CalibrationError("parameters.mu_w: free together with mu_w_1/mu_w_2; "
                                       "give either one mu_w or one per species");
        }
    }
    if (!use_surrogate && !use_dem)
        throw CalibrationError("surrogate.enabled and dem.enabled are both false: nothing to do");
    auto count = [&](bool (*affects)(Param)) {
        std::size_t n = 0;
        for (const auto& p : free) n += affects(p.which) ? 1 : 0;
        return n;
    };
    // CRS2 needs a population of at least n + 1 (NLopt would refuse it only once running)
    auto population = [&](const OptimizerSettings& o, const char* prefix, std::size_t n) {
        if (o.algorithm == "GN_CRS2_LM" && o.population > 0 &&
            static_cast<std::size_t>(o.population) < n + 1)
            throw CalibrationError(std::string(prefix) + ".population: GN_CRS2_LM needs at least " +
                                   std::to_string(n + 1) + " (free parameters + 1) here, got " +
                                   std::to_string(o.population) + " (0 = its default)");
    };
    if (use_surrogate) {
        surrogate_opt.validate("surrogate");
        population(surrogate_opt, "surrogate", count(affects_surrogate));
    }
    if (use_dem) {
        dem_opt.validate("dem");
        population(dem_opt, "dem", count(affects_dem));
        model.validate();
        if (!(box_fraction > 0 && box_fraction <= 1))
            throw CalibrationError("dem.box_fraction: must be in (0, 1], got " + num(box_fraction));
        bool any = false;
        for (const auto& p : free) any = any || affects_dem(p.which);
        if (!any)
            throw CalibrationError("dem.enabled: no free parameter acts on the DEM (beta is a "
                                   "surrogate parameter only)");
    }
    if (data.empty() || fit_points(data) == 0)
        throw CalibrationError("experiment: no data point to fit");
    if (bootstrap < 0) throw CalibrationError("surrogate.bootstrap: must be >= 0");
}

int CalibrationResult::evals_total() const {
    int n = 0;
    for (const auto& s : stages) n += s.evals;
    return n;
}

CalibrationResult calibrate(const CalibrationSettings& s, const Surrogate* surrogate,
                            const CalibrationHooks& h) {
    s.validate();
    CalibrationResult res;
    ParamValues fixed = s.fixed;
    for (const auto& p : s.free) fixed.set(p.which, p.start_value());
    if (surrogate && std::none_of(s.free.begin(), s.free.end(),
                                  [](const ParameterSpec& p) { return p.which == Param::beta; }))
        fixed.beta = surrogate->beta();
    res.x.assign(s.free.size(), nan_v);
    res.sd.assign(s.free.size(), nan_v);
    res.from.assign(s.free.size(), "start");
    for (std::size_t k = 0; k < s.free.size(); ++k) res.x[k] = s.free[k].start_value();

    std::vector<bool> known_by_surrogate(s.free.size(), false);
    if (s.use_surrogate) {
        if (!surrogate)
            throw CalibrationError("surrogate.enabled: the surrogate stage needs a master curve "
                                   "(surrogate.table)");
        const auto idx = stage_params(s, affects_surrogate);
        if (!idx.empty()) {
            StageResult st = surrogate_stage(s, *surrogate, idx, fixed, res, h);
            for (std::size_t j = 0; j < idx.size(); ++j) {
                res.x[idx[j]] = st.estimate.x[j];
                res.sd[idx[j]] = st.estimate.sd[j];
                res.from[idx[j]] = "surrogate";
                fixed.set(s.free[idx[j]].which, st.estimate.x[j]);
                known_by_surrogate[idx[j]] = true;
            }
            res.chi2 = st.estimate.chi2;
            res.stages.push_back(std::move(st));
        }
    }
    if (s.use_dem) {
        const auto idx = stage_params(s, affects_dem);
        std::vector<double> center;
        std::vector<bool> boxed;
        for (auto i : idx) {
            center.push_back(res.x[i]);
            boxed.push_back(known_by_surrogate[i]);
        }
        StageResult st = dem_stage(s, idx, fixed, center, boxed, res, h);
        for (std::size_t j = 0; j < idx.size(); ++j) {
            res.x[idx[j]] = st.estimate.x[j];
            res.sd[idx[j]] = st.estimate.sd[j];
            res.from[idx[j]] = "dem";
            fixed.set(s.free[idx[j]].which, st.estimate.x[j]);
        }
        res.chi2 = st.estimate.chi2;
        res.dem_computed = st.computed;
        res.dem_cached = st.cached;
        res.stages.push_back(std::move(st));
    }
    res.values = fixed;
    return res;
}

std::vector<CurvePoint> predict_curves(const CalibrationSettings& s, const Surrogate* surrogate,
                                       const CalibrationResult& r,
                                       const std::vector<std::pair<double, double>>& points,
                                       bool dem, const CalibrationHooks& h,
                                       std::size_t* dem_computed, std::size_t* dem_cached) {
    std::vector<CurvePoint> out;
    for (const auto& [alpha, f1] : points) {
        CurvePoint c;
        c.alpha = alpha;
        c.fraction_1 = f1;
        out.push_back(c);
    }
    if (surrogate) {
        // parameter uncertainty through the surrogate: g^T C g per stage block (blocks are
        // independent estimates: the DEM stage's covariance for its parameters, the surrogate's
        // for the surrogate-only ones)
        for (auto& c : out) {
            c.Rr_surrogate = surrogate->predict(c.alpha, c.fraction_1, r.values);
            double var = 0;
            bool any = false;
            for (const auto& st : r.stages) {
                const auto& e = st.estimate;
                if (e.cov.empty()) continue;
                std::vector<double> g(st.params.size(), 0.0);
                for (std::size_t k = 0; k < st.params.size(); ++k) {
                    bool final_here = false;
                    for (std::size_t q = 0; q < s.free.size(); ++q)
                        if (s.free[q].which == st.params[k] && r.from[q] == st.stage)
                            final_here = true;
                    if (!final_here || !affects_surrogate(st.params[k])) continue;
                    ParamValues a = r.values, b = r.values;
                    const double hk = 1e-5 * std::max(1.0, std::abs(r.values.get(st.params[k])));
                    a.set(st.params[k], r.values.get(st.params[k]) - hk);
                    b.set(st.params[k], r.values.get(st.params[k]) + hk);
                    g[k] = (surrogate->predict(c.alpha, c.fraction_1, b) -
                            surrogate->predict(c.alpha, c.fraction_1, a)) /
                           (2 * hk);
                }
                for (std::size_t k = 0; k < g.size(); ++k)
                    for (std::size_t l = 0; l < g.size(); ++l)
                        if (g[k] != 0 && g[l] != 0) {
                            var += g[k] * e.cov[k][l] * g[l];
                            any = true;
                        }
                for (std::size_t k = 0; k < g.size(); ++k)
                    if (g[k] != 0 && !std::isfinite(e.sd[k])) var = inf;
            }
            c.Rr_param_sd = any ? std::sqrt(std::max(var, 0.0)) : nan_v;
        }
    }
    if (dem && !points.empty()) {
        std::vector<ModelColumn> cols;
        for (const auto& c : out) {
            DataPoint p;
            p.alpha = c.alpha;
            p.fraction_1 = c.fraction_1;
            p.R_i_m = s.data.empty() ? 0.023 : s.data.front().R_i_m;
            cols.push_back(model_column(s.model, p));
        }
        StageProgress prog;
        prog.stage = "prediction";
        prog.eval = 1;
        prog.max_evals = 1;
        const double t0 = omp_get_wtime();
        const DemPrediction d = predict_dem(
            s.model, cols, r.values,
            [&](const RunnerProgress& rp) {
                prog.cases_done = rp.done;
                prog.cases_total = rp.total;
                prog.computed = rp.done - rp.cached;
                prog.cached = rp.cached;
                prog.wall_s = omp_get_wtime() - t0;
                prog.eta_s = prog.computed > 0 ? prog.wall_s / static_cast<double>(rp.done) *
                                                     static_cast<double>(rp.total - rp.done)
                                               : nan_v;
                if (h.progress) h.progress(prog);
            },
            h.stop_requested);
        if (dem_computed) *dem_computed = d.computed;
        if (dem_cached) *dem_cached = d.cached;
        for (std::size_t i = 0; i < out.size(); ++i) {
            out[i].Rr_dem = d.Rr_mean[i];
            out[i].Rr_dem_sd = d.Rr_sd[i];
            out[i].Rr_seed = d.Rr_seed[i];
            out[i].first_seed = d.first_seed[i];
        }
    }
    return out;
}

} // namespace pilelab::calib

// SPDX-License-Identifier: MIT
// pilelab calibrate: report.md, report.json, the --json summary and calibration.png (the figure
// style of render/plots.h): the lab points with their uncertainties, the calibrated DEM points
// with their seed scatter, and the surrogate's curves, for glass, sand and the mixtures.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "apps/cmd_calibrate.h"
#include "apps/commands.h"
#include "data/json.h"
#include "data/run_file.h"
#include "data/version.h"
#include "render/plots.h"

namespace pilelab::apps {
namespace fs = std::filesystem;
namespace pc = pilelab::calib;
using data::Json;

namespace {

std::string num(double v, const char* f = "%.4g") {
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    if (std::isnan(v)) return "-";
    char b[48];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

std::string material_of(double f1) {
    if (f1 >= 1) return "glass";
    if (f1 <= 0) return "sand";
    if (f1 == 0.5) return "1:1 mixture";
    char b[40];
    std::snprintf(b, sizeof b, "mixture (%.0f %% glass)", 100 * f1);
    return b;
}

/// The combined uncertainty of a model-vs-data difference at one point.
/// v plus the variance of the model's own Rr: the DEM seed scatter / seeds and the
/// parameters' uncertainty through the surrogate, each where known (`known`: either was).
double add_model_variance(double v, const pc::CurvePoint& c, int seeds, bool* known = nullptr) {
    if (known) *known = std::isfinite(c.Rr_dem_sd) || std::isfinite(c.Rr_param_sd);
    if (std::isfinite(c.Rr_dem_sd)) v += c.Rr_dem_sd * c.Rr_dem_sd / seeds;
    if (std::isfinite(c.Rr_param_sd)) v += c.Rr_param_sd * c.Rr_param_sd;
    return v;
}

double combined_sd(const pc::DataPoint& d, const pc::CurvePoint& c, int seeds) {
    return std::sqrt(add_model_variance(d.sigma_Rr * d.sigma_Rr, c, seeds));
}

/// sd of the model's own Rr (without the lab's sigma); NaN when nothing of it is known.
double prediction_sd(const pc::CurvePoint& c, int seeds) {
    bool known = false;
    const double v = add_model_variance(0.0, c, seeds, &known);
    return known ? std::sqrt(v) : std::numeric_limits<double>::quiet_NaN();
}

double model_value(const pc::CurvePoint& c) {
    return std::isfinite(c.Rr_dem) ? c.Rr_dem : c.Rr_surrogate;
}

const pc::StageResult* stage_of(const pc::CalibrationResult& r, const std::string& s) {
    for (const auto& st : r.stages)
        if (st.stage == s) return &st;
    return nullptr;
}

double boot_sd_of(const pc::CalibrationResult& r, pc::Param p) {
    const auto* st = stage_of(r, "surrogate");
    if (!st || st->estimate.boot_sd.empty()) return std::nan("");
    for (std::size_t k = 0; k < st->params.size(); ++k)
        if (st->params[k] == p) return st->estimate.boot_sd[k];
    return std::nan("");
}

std::string curve_formula(const pc::PowerLawFit& f) {
    std::ostringstream s;
    for (std::size_t k = 0; k < f.exponents.size(); ++k) {
        if (k) s << "; ";
        s << "Rr = " << num(f.prefactors[k], "%.4g") << " alpha_eff^"
          << num(f.exponents[k], "%.3g");
        if (k < f.breaks.size())
            s << " for alpha_eff < " << num(f.breaks[k], "%.3g");
        else if (k > 0)
            s << " above";
    }
    return s.str();
}

std::string json_array(const std::vector<double>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + Json::number(v[i]);
    return s + "]";
}

std::string param_json(const CalibJob& job, const CalibOutcome& out, std::size_t k) {
    const auto& p = job.settings.free[k];
    Json j;
    j.str("name", pc::to_string(p.which));
    j.num("value", out.result.x[k]);
    j.num("sd", out.result.sd[k]);
    j.num("bootstrap_sd", boot_sd_of(out.result, p.which));
    j.str("estimated_by", out.result.from[k]);
    j.num("lower", p.lower);
    j.num("upper", p.upper);
    if (p.has_prior()) {
        j.num("prior_mean", p.prior_mean);
        j.num("prior_sd", p.prior_sd);
        j.str("prior_source", p.prior_source);
    }
    return j.text();
}

} // namespace

void write_calib_report(const CalibJob& job, const CalibOutcome& out) {
    const auto& S = job.settings;
    const auto& R = out.result;
    const std::size_t nfit = pc::fit_points(S.data);
    const std::size_t dof = nfit > S.free.size() ? nfit - S.free.size() : 0;
    std::ostringstream m;
    m << "# pilelab calibration report\n\n";
    m << "- calibration file: `" << job.path << "`\n- run-out table: `" << job.runout_path << "`";
    if (!job.tilt_path.empty()) m << "; tilt table: `" << job.tilt_path << "`";
    m << "\n- pilelab " << pilelab::version() << " (" << pilelab::git_revision() << "), "
      << data::utc_now() << ", wall time " << num(out.wall_s, "%.1f") << " s\n\n";

    m << "## Result\n\n| parameter | value | sd | bootstrap sd | estimated by | bounds | prior |\n"
      << "|---|---|---|---|---|---|---|\n";
    for (std::size_t k = 0; k < S.free.size(); ++k) {
        const auto& p = S.free[k];
        m << "| " << pc::to_string(p.which) << " | " << num(R.x[k], "%.4f") << " | "
          << num(R.sd[k], "%.3f") << " | " << num(boot_sd_of(R, p.which), "%.3f") << " | "
          << R.from[k] << " | [" << num(p.lower) << ", " << num(p.upper) << "] | "
          << (p.has_prior() ? num(p.prior_mean) + " +- " + num(p.prior_sd) : std::string("none"))
          << " |\n";
    }
    const auto& v = R.values;
    m << "\nmu_12 in effect: " << num(v.mu_12_effective(), "%.4f")
      << (std::isfinite(v.mu_12) ? " (calibrated or given)"
                                 : " (friction rule of the base configuration)")
      << "; mu_w: glass " << num(v.mu_w_1, "%.4f") << ", sand " << num(v.mu_w_2, "%.4f")
      << "; restitution " << num(v.restitution) << "; beta " << num(v.beta, "%.3f") << ".\n\n";
    m << "Objective chi^2 = " << num(R.chi2, "%.4g") << " over " << nfit << " fitted point(s)";
    if (dof > 0) m << ", chi^2/dof = " << num(R.chi2 / static_cast<double>(dof), "%.3g");
    m << " (weighted least squares of Rr with the data's sigma, plus prior penalties). "
      << R.evals_total() << " evaluations in all";
    if (const auto* d = stage_of(R, "dem"))
        m << ", " << d->evals << " of them with the DEM (" << R.dem_computed << " columns run, "
          << R.dem_cached << " from the cache)";
    if (out.prediction_computed + out.prediction_cached > 0)
        m << "; the prediction at the estimate: " << out.prediction_computed << " columns run, "
          << out.prediction_cached << " from the cache";
    m << ".\n\n";
    m << "Uncertainty: ";
    for (const auto& st : R.stages) m << "**" << st.stage << "**: " << st.estimate.method << ". ";
    if (dof > 0 && R.chi2 / static_cast<double>(dof) > 2)
        m << "chi^2/dof > 2: the data scatter more than their stated sigma, or the model misses "
             "them; scale the sd by sqrt(chi^2/dof) = "
          << num(std::sqrt(R.chi2 / static_cast<double>(dof)), "%.3g") << " for a conservative "
          << "estimate. ";
    m << "An infinite sd means the data do not constrain that parameter (its direction of the "
         "curvature is flat).\n\n";

    m << "## Stages\n\n| stage | evaluations | best evaluated chi^2 | estimate chi^2 | stop | wall "
         "(s) |\n|---|---|---|---|---|---|\n";
    for (const auto& st : R.stages)
        m << "| " << st.stage << " | " << st.evals << " | " << num(st.best_chi2) << " | "
          << num(st.estimate.chi2) << " | " << st.stop_reason << " | " << num(st.wall_s, "%.3g")
          << " |\n";
    if (out.surrogate) {
        const auto& sg = *out.surrogate;
        m << "\nSurrogate: " << sg.source() << ", " << sg.rows()
          << " rows; beta = " << num(sg.beta(), "%.3g")
          << (sg.beta_fitted() ? " (tightest master curve)" : " (given)") << "; "
          << curve_formula(sg.curve()) << "; rms(log Rr) = " << num(sg.curve().rms_log, "%.3g")
          << "; built in " << num(out.surrogate_build_s, "%.3g") << " s";
        if (!out.surrogate_written.empty())
            m << " (" << out.design_computed << " design columns run, " << out.design_cached
              << " from the cache)";
        m << ".\n";
    }
    if (const auto* d = stage_of(R, "dem")) {
        m << "\nDEM box:";
        for (std::size_t k = 0; k < d->params.size(); ++k)
            m << " " << pc::to_string(d->params[k]) << " in [" << num(d->lower[k]) << ", "
              << num(d->upper[k]) << "]";
        m << "; best evaluation at";
        for (std::size_t k = 0; k < d->best_x.size(); ++k)
            m << " " << pc::to_string(d->params[k]) << " = " << num(d->best_x[k], "%.4f");
        m << ". DEM noise of a seed-averaged Rr (scatter about the response surface):";
        for (std::size_t i = 0; i < S.data.size(); ++i)
            if (std::isfinite(d->dem_noise[i]))
                m << " " << S.data[i].id << " " << num(d->dem_noise[i], "%.3g");
        m << ".\n";
    }

    m << "\n## Data and calibrated model\n\n| id | material | alpha | Rr lab | sigma | Rr DEM | "
         "seed sd | Rr surrogate | (model - lab)/sd | fitted "
         "|\n|---|---|---|---|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < S.data.size() && i < out.at_data.size(); ++i) {
        const auto& d = S.data[i];
        const auto& c = out.at_data[i];
        const double z = (model_value(c) - d.Rr) / combined_sd(d, c, S.model.seeds);
        m << "| " << d.id << " | " << material_of(d.fraction_1) << " | " << num(d.alpha, "%.3f")
          << " | " << num(d.Rr, "%.3f") << " | " << num(d.sigma_Rr, "%.3f") << " | "
          << num(c.Rr_dem, "%.3f") << " | " << num(c.Rr_dem_sd, "%.3f") << " | "
          << num(c.Rr_surrogate, "%.3f") << " | " << num(z, "%.2f") << " | "
          << (d.in_fit ? "yes" : "no (predicted)") << " |\n";
    }
    m << "\nsd of a difference: the lab sigma, the DEM seed scatter / sqrt(seeds) and the "
         "parameters' uncertainty carried through the surrogate, in quadrature.\n";

    bool any_mix = false;
    for (const auto& d : S.data) any_mix = any_mix || d.material == "mixture";
    if (any_mix) {
        m << "\n## Mixture prediction\n\n";
        for (std::size_t i = 0; i < S.data.size() && i < out.at_data.size(); ++i) {
            const auto& d = S.data[i];
            if (d.material != "mixture") continue;
            const auto& c = out.at_data[i];
            const double sd = combined_sd(d, c, S.model.seeds);
            const double R_mm = 1000 * d.R_i_m * (1 + model_value(c));
            const double psd = prediction_sd(c, S.model.seeds);
            auto pm = [](double x, const char* f) {
                return std::isfinite(x) ? " +- " + num(x, f) : std::string();
            };
            m << "- " << d.id << " (glass fraction " << num(d.fraction_1) << ", alpha "
              << num(d.alpha, "%.3f") << "): " << (d.in_fit ? "fitted" : "predicted")
              << " Rr = " << num(model_value(c), "%.3f") << pm(psd, "%.3f")
              << " (R_inf = " << num(R_mm, "%.1f") << pm(1000 * d.R_i_m * psd, "%.1f")
              << " mm at the lab's R_i), measured " << num(d.Rr, "%.3f")
              << " (R_inf = " << num(1000 * d.R_i_m * (1 + d.Rr), "%.1f") << " mm): difference "
              << num(model_value(c) - d.Rr, "%+.3f") << " = "
              << num((model_value(c) - d.Rr) / sd, "%+.2f")
              << " sd. mu_12 = " << num(v.mu_12_effective(), "%.4f") << ".\n";
        }
    }
    m << "\n## Calibrated curves\n\n| alpha |";
    for (double f : job.pred_fractions) m << " " << material_of(f) << " |";
    m << "\n|---|";
    for (std::size_t k = 0; k < job.pred_fractions.size(); ++k) m << "---|";
    m << "\n";
    for (double a : job.pred_alphas) {
        m << "| " << num(a, "%.3f") << " |";
        for (double f : job.pred_fractions)
            for (const auto& c : out.curves)
                if (c.alpha == a && c.fraction_1 == f) {
                    m << " " << num(model_value(c), "%.3f");
                    if (std::isfinite(c.Rr_dem_sd)) m << " +- " << num(c.Rr_dem_sd, "%.2f");
                    m << " |";
                }
        m << "\n";
    }
    m << "\n(DEM mean +- seed sd where the DEM ran, else the surrogate.)\n";

    m << "\n## Model\n\n- base configuration: " << job.base_origin << "; " << S.model.seeds
      << " seed(s) per point from seed " << S.model.seed << "; tube radius "
      << (std::isnan(S.model.radius_m) ? std::string("of the lab")
                                       : num(1000 * S.model.radius_m) + " mm")
      << ", d = " << num(1000 * S.model.base.grains.diameter_m)
      << " mm: R_i/d = " << num(model_ratio(job), "%.3g")
      << " (lab: " << num(lab_ratio(job), "%.3g") << ")\n"
      << "- DEM cache: `" << S.model.runner.cache_dir << "` (a rerun reads every finished column "
      << "from it)\n";
    std::vector<std::string> warn = out.notes;
    for (const auto& st : R.stages)
        for (const auto& w : st.estimate.warnings) warn.push_back(st.stage + ": " + w);
    if (!warn.empty()) {
        m << "\n## Warnings and notes\n\n";
        for (const auto& w : warn) m << "- " << w << "\n";
    }
    m << "\n## Files\n\n- `report.json` (everything here), `evaluations.csv` (DEM evaluations), "
         "`predictions.csv` (curves), `calibrated.toml` (pilelab simulate it)"
      << (job.plot ? ", `calibration.png`" : "")
      << (out.surrogate_written.empty() ? "" : ", `surrogate_table.csv` (the design)") << "\n";
    std::ofstream(fs::path(job.out_dir) / "report.md") << m.str();

    // report.json
    Json j;
    j.str("format", "pilelab calibration report");
    j.num("version", 1);
    j.str("pilelab_version", pilelab::version());
    j.str("git_revision", pilelab::git_revision());
    j.str("calibration_file", job.path);
    j.str("runout_table", job.runout_path);
    j.str("tilt_table", job.tilt_path);
    std::string ps = "[";
    for (std::size_t k = 0; k < S.free.size(); ++k) ps += (k ? ", " : "") + param_json(job, out, k);
    j.raw("parameters", ps + "]");
    Json vals;
    vals.num("mu_11", v.mu_11).num("mu_22", v.mu_22).num("mu_12", v.mu_12_effective());
    vals.num("mu_w_1", v.mu_w_1).num("mu_w_2", v.mu_w_2).num("restitution", v.restitution);
    vals.num("mu_roll", v.mu_roll).num("beta", v.beta);
    j.raw("values", vals.text());
    j.num("chi2", R.chi2);
    j.num("fit_points", static_cast<double>(nfit));
    j.num("dof", static_cast<double>(dof));
    j.num("evaluations", R.evals_total());
    j.num("dem_columns_run", static_cast<double>(R.dem_computed));
    j.num("dem_columns_cached", static_cast<double>(R.dem_cached));
    j.num("prediction_columns_run", static_cast<double>(out.prediction_computed));
    j.num("prediction_columns_cached", static_cast<double>(out.prediction_cached));
    std::string stg = "[";
    for (std::size_t s = 0; s < R.stages.size(); ++s) {
        const auto& st = R.stages[s];
        Json o;
        o.str("stage", st.stage);
        std::string names = "[";
        for (std::size_t k = 0; k < st.params.size(); ++k)
            names += (k ? ", " : "") + Json::quote(pc::to_string(st.params[k]));
        o.raw("params", names + "]");
        o.nums("lower", st.lower).nums("upper", st.upper).nums("start", st.start);
        o.nums("best_x", st.best_x).num("best_chi2", st.best_chi2);
        o.nums("x", st.estimate.x).nums("sd", st.estimate.sd).num("chi2", st.estimate.chi2);
        std::string cov = "[";
        for (std::size_t a = 0; a < st.estimate.cov.size(); ++a)
            cov += (a ? ", " : "") + json_array(st.estimate.cov[a]);
        o.raw("covariance", cov + "]");
        if (!st.estimate.boot_sd.empty())
            o.nums("bootstrap_sd", st.estimate.boot_sd)
                .num("bootstrap_samples", st.estimate.boot_samples);
        o.str("method", st.estimate.method)
            .num("evaluations", st.evals)
            .str("stop", st.stop_reason);
        o.num("wall_s", st.wall_s).num("columns_run", static_cast<double>(st.computed));
        o.num("columns_cached", static_cast<double>(st.cached));
        if (st.stage == "dem") o.nums("dem_noise_Rr", st.dem_noise);
        std::string w = "[";
        for (std::size_t k = 0; k < st.estimate.warnings.size(); ++k)
            w += (k ? ", " : "") + Json::quote(st.estimate.warnings[k]);
        o.raw("warnings", w + "]");
        stg += (s ? ", " : "") + o.text();
    }
    j.raw("stages", stg + "]");
    std::string pts = "[";
    for (std::size_t i = 0; i < S.data.size() && i < out.at_data.size(); ++i) {
        const auto& d = S.data[i];
        const auto& c = out.at_data[i];
        Json o;
        o.str("id", d.id).str("material", d.material).num("fraction_1", d.fraction_1);
        o.num("alpha", d.alpha).num("R_i_m", d.R_i_m).num("Rr", d.Rr).num("sigma_Rr", d.sigma_Rr);
        o.str("sigma_source", d.sigma_source).boolean("fitted", d.in_fit);
        o.num("Rr_dem", c.Rr_dem)
            .num("Rr_dem_seed_sd", c.Rr_dem_sd)
            .nums("Rr_dem_seeds", c.Rr_seed);
        o.num("Rr_surrogate", c.Rr_surrogate).num("Rr_param_sd", c.Rr_param_sd);
        o.num("z", (model_value(c) - d.Rr) / combined_sd(d, c, S.model.seeds));
        pts += (i ? ", " : "") + o.text();
    }
    j.raw("data", pts + "]");
    std::string cur = "[";
    for (std::size_t i = 0; i < out.curves.size(); ++i) {
        const auto& c = out.curves[i];
        Json o;
        o.num("alpha", c.alpha).num("fraction_1", c.fraction_1).num("Rr_dem", c.Rr_dem);
        o.num("Rr_dem_seed_sd", c.Rr_dem_sd).num("Rr_surrogate", c.Rr_surrogate);
        o.num("Rr_param_sd", c.Rr_param_sd);
        cur += (i ? ", " : "") + o.text();
    }
    j.raw("curves", cur + "]");
    if (out.surrogate) {
        const auto& sg = *out.surrogate;
        Json o;
        o.str("source", sg.source()).num("rows", static_cast<double>(sg.rows()));
        o.num("beta", sg.beta()).boolean("beta_fitted", sg.beta_fitted());
        o.nums("breaks", sg.curve().breaks).nums("exponents", sg.curve().exponents);
        o.nums("prefactors", sg.curve().prefactors).num("rms_log", sg.curve().rms_log);
        o.nums("exponents_se", sg.curve().exponents_se).num("build_s", out.surrogate_build_s);
        j.raw("surrogate", o.text());
    }
    Json mo;
    mo.str("base", job.base_origin)
        .num("seeds", S.model.seeds)
        .num("first_seed", static_cast<double>(S.model.seed));
    mo.num("radius_m", S.model.radius_m).num("grain_diameter_m", S.model.base.grains.diameter_m);
    mo.num("R_i_over_d", model_ratio(job)).num("lab_R_i_over_d", lab_ratio(job));
    mo.str("cache_dir", S.model.runner.cache_dir);
    j.raw("model", mo.text());
    j.num("wall_s", out.wall_s).num("prediction_s", out.prediction_s);
    j.str("calibrated_toml", out.calibrated_toml);
    std::ofstream(fs::path(job.out_dir) / "report.json") << j.text() << "\n";
}

std::string calib_summary_json(const CalibJob& job, const CalibOutcome& out) {
    const auto& R = out.result;
    Json j;
    Json best, sd;
    for (std::size_t k = 0; k < job.settings.free.size(); ++k) {
        best.num(pc::to_string(job.settings.free[k].which), R.x[k]);
        sd.num(pc::to_string(job.settings.free[k].which), R.sd[k]);
    }
    j.raw("best", best.text());
    j.raw("sd", sd.text());
    j.num("chi2", R.chi2);
    j.num("evaluations", R.evals_total());
    for (const auto& st : R.stages) j.num(st.stage + "_evaluations", st.evals);
    j.num("dem_columns_run", static_cast<double>(R.dem_computed + out.design_computed));
    j.num("dem_columns_cached", static_cast<double>(R.dem_cached + out.design_cached));
    j.num("prediction_columns_run", static_cast<double>(out.prediction_computed));
    j.num("prediction_columns_cached", static_cast<double>(out.prediction_cached));
    j.num("mu_12", R.values.mu_12_effective());
    std::string mix = "[";
    bool first = true;
    for (std::size_t i = 0; i < job.settings.data.size() && i < out.at_data.size(); ++i) {
        const auto& d = job.settings.data[i];
        if (d.material != "mixture") continue;
        Json o;
        const auto& c = out.at_data[i];
        o.str("id", d.id).num("Rr_measured", d.Rr).num("Rr_predicted", model_value(c));
        o.num("Rr_predicted_sd", prediction_sd(c, job.settings.model.seeds));
        o.num("R_inf_measured_m", d.R_i_m * (1 + d.Rr));
        o.num("R_inf_predicted_m", d.R_i_m * (1 + model_value(c)));
        o.num("Rr_dem_seed_sd", c.Rr_dem_sd).boolean("fitted", d.in_fit);
        mix += (first ? "" : ", ") + o.text();
        first = false;
    }
    j.raw("mixtures", mix + "]");
    j.num("wall_s", out.wall_s);
    j.str("report", (fs::path(job.out_dir) / "report.md").string());
    j.str("calibrated_toml", out.calibrated_toml);
    return j.text();
}

void write_calib_plot(const CalibJob& job, const CalibOutcome& out, const std::string& png) {
    using render::LineStyle;
    using render::Marker;
    using render::PlotSeries;
    const auto& S = job.settings;
    // the alpha range of the data and the curves, for the surrogate's lines
    double amin = 1e300, amax = 0;
    for (const auto& d : S.data) {
        amin = std::min(amin, d.alpha);
        amax = std::max(amax, d.alpha);
    }
    for (const auto& c : out.curves) {
        amin = std::min(amin, c.alpha);
        amax = std::max(amax, c.alpha);
    }
    if (!(amax > 0)) return;
    const double x0 = std::max(0.0, amin - 0.1 * (amax - amin + 0.5));
    const double x1 = amax + 0.1 * (amax - amin + 0.5);
    // Okabe-Ito: glass vermillion, sand orange, mixtures reddish purple
    auto colour_of = [](double f1) -> std::uint32_t {
        return f1 >= 1 ? 0xD55E00 : (f1 <= 0 ? 0xE69F00 : 0xCC79A7);
    };
    render::PlotPanel p;
    p.xlabel = "#ga = #fiH#fr#di#u/#fiR#fr#di#u";
    p.ylabel = "#fiR#fr#dr#u = (#fiR#fr#d∞#u − #fiR#fr#di#u)/#fiR#fr#di#u";
    p.title = "pilelab calibrate: " + fs::path(job.path).filename().string();
    p.ymin = 0;
    p.xmin = x0;
    p.xmax = x1;
    // surrogate curves (dashed) per fraction
    if (out.surrogate)
        for (double f : job.pred_fractions) {
            PlotSeries s;
            s.marker = Marker::none;
            s.line = LineStyle::dashed;
            s.rgb = colour_of(f);
            s.line_width_pt = 0.9;
            for (int i = 0; i <= 200; ++i) {
                const double a = x0 + (x1 - x0) * i / 200.0;
                if (a <= 0) continue;
                s.x.push_back(a);
                s.y.push_back(out.surrogate->predict(a, f, out.result.values));
            }
            p.series.push_back(s);
        }
    // DEM predictions: open circles with the seed sd, joined
    for (double f : job.pred_fractions) {
        PlotSeries s;
        s.marker = Marker::circle;
        s.hollow = true;
        s.line = LineStyle::solid;
        s.rgb = colour_of(f);
        s.label = material_of(f) + ": DEM ± seed sd";
        for (const auto& c : out.curves)
            if (c.fraction_1 == f && std::isfinite(c.Rr_dem)) {
                const double e = std::isfinite(c.Rr_dem_sd) ? c.Rr_dem_sd : 0.0;
                s.x.push_back(c.alpha);
                s.y.push_back(c.Rr_dem);
                s.y_lo.push_back(c.Rr_dem - e);
                s.y_hi.push_back(c.Rr_dem + e);
            }
        if (!s.x.empty()) p.series.push_back(s);
    }
    // lab data: filled circles (fitted) or squares (predicted, not fitted) with their sigma
    for (const auto& d : S.data) {
        PlotSeries s;
        s.marker = d.in_fit ? Marker::circle : Marker::square;
        s.rgb = colour_of(d.fraction_1);
        s.x = {d.alpha};
        s.y = {d.Rr};
        s.y_lo = {d.Rr - d.sigma_Rr};
        s.y_hi = {d.Rr + d.sigma_Rr};
        p.series.push_back(s);
    }
    auto key = [&](const std::string& label, Marker m, LineStyle l, std::uint32_t rgb) {
        PlotSeries s; // a legend entry without data
        s.label = label;
        s.marker = m;
        s.line = l;
        s.rgb = rgb;
        p.series.push_back(s);
    };
    if (out.surrogate)
        key("surrogate: #ga#deff#u master curve", Marker::none, LineStyle::dashed, 0x7F7F7F);
    key("lab data ± #gs (fitted)", Marker::circle, LineStyle::none, 0x000000);
    key("lab data ± #gs (predicted)", Marker::square, LineStyle::none, 0x000000);
    // the calibrated values and the mixture prediction, as notes under the plot
    const auto& v = out.result.values;
    for (std::size_t k = 0; k < S.free.size(); ++k)
        p.notes.push_back(std::string(pc::to_string(S.free[k].which)) + " = " +
                          render::value_pm(out.result.x[k], out.result.sd[k]) + " (" +
                          out.result.from[k] + ")");
    p.notes.push_back("#gm#d11#u = " + render::plot_number(v.mu_11, "%.3f") +
                      ", #gm#d22#u = " + render::plot_number(v.mu_22, "%.3f") +
                      ", #gm#d12#u = " + render::plot_number(v.mu_12_effective(), "%.3f") +
                      ", #gm#dw#u = " + render::plot_number(v.mu_w_1, "%.3f") + " / " +
                      render::plot_number(v.mu_w_2, "%.3f") +
                      ", #gb = " + render::plot_number(v.beta, "%.2f"));
    p.notes.push_back("#gx#u2#d = " + render::plot_number(out.result.chi2, "%.3g") + ", " +
                      std::to_string(out.result.evals_total()) + " evaluations");
    for (std::size_t i = 0; i < S.data.size() && i < out.at_data.size(); ++i)
        if (S.data[i].material == "mixture" && p.notes.size() < 10)
            p.notes.push_back(S.data[i].id + ": " + (S.data[i].in_fit ? "fitted " : "predicted ") +
                              render::plot_number(model_value(out.at_data[i]), "%.3f") + ", lab " +
                              render::plot_number(S.data[i].Rr, "%.3f"));
    render::Figure fig;
    fig.style = render::two_column_style();
    fig.style.panel_aspect = 0.5;
    fig.panels = {p};
    std::string stem = png;
    if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, ".png") == 0)
        stem.resize(stem.size() - 4);
    render::save_figure(fig, stem, {"png"});
}

} // namespace pilelab::apps

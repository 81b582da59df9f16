// SPDX-License-Identifier: MIT
// pilelab calibrate: the calibration file (TOML) -> calib::CalibrationSettings, the surrogate
// (a results table or a small DEM design), the two calibration stages with progress and
// Ctrl-C, the prediction of the calibrated curves, and the output files.
#include "apps/cmd_calibrate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <unistd.h>

#include <omp.h>

#include "apps/commands.h"
#include "apps/config.h"
#include "apps/terminal.h"
#include "data/version.h"

namespace pilelab::apps {
namespace fs = std::filesystem;
namespace pc = pilelab::calib;

namespace {

const double nan_v = std::numeric_limits<double>::quiet_NaN();

std::string num(double v, const char* f = "%.6g") {
    char b[48];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

// strict TOML reading: TomlKeys (apps/toml_reader.h)
using Keys = TomlKeys;

std::string resolve(const std::string& file, const std::string& rel) {
    if (rel.empty() || fs::path(rel).is_absolute()) return rel;
    return (fs::path(file).parent_path() / rel).lexically_normal().string();
}

pc::OptimizerSettings read_optimizer(Keys& k, pc::OptimizerSettings o) {
    o.algorithm = k.string("algorithm", o.algorithm);
    o.max_evals = k.integer("max_evals", o.max_evals, 1, 10000000);
    o.population = k.integer("population", o.population, 0, 100000);
    o.xtol_rel = k.number("xtol_rel", o.xtol_rel);
    o.ftol_abs = k.number("ftol_abs", o.ftol_abs);
    o.stopval = k.number("stopval", o.stopval);
    o.max_time_s = k.number("max_time_s", o.max_time_s);
    o.seed = static_cast<std::uint64_t>(k.integer("seed", static_cast<int>(o.seed), 0, 1 << 30));
    return o;
}

/// A tilt prior of one free base-friction parameter.
pc::ParameterSpec prior_from_tilt(pc::ParameterSpec p, const CalibJob& job) {
    if (job.tilt_path.empty())
        throw ConfigError(job.path + ": parameters." + pc::to_string(p.which) +
                          ".prior = \"tilt\" needs experiment.tilt (a tilt table)");
    if (job.base_material.empty())
        throw ConfigError(job.path + ": parameters." + pc::to_string(p.which) +
                          ".prior = \"tilt\" needs experiment.base_material (which plate)");
    try {
        if (p.which == pc::Param::mu_w_1)
            return pc::tilt_prior(p, job.tilt, job.tilt_path, "glass", job.base_material);
        if (p.which == pc::Param::mu_w_2)
            return pc::tilt_prior(p, job.tilt, job.tilt_path, "sand", job.base_material);
        // one mu_w for both: the mixture row if there is one, else glass and sand combined
        bool mix = false;
        for (const auto& r : job.tilt)
            mix = mix || (r.material == "mixture" && r.base_material == job.base_material);
        if (mix) return pc::tilt_prior(p, job.tilt, job.tilt_path, "mixture", job.base_material);
        const auto g = pc::tilt_prior(p, job.tilt, job.tilt_path, "glass", job.base_material);
        const auto s = pc::tilt_prior(p, job.tilt, job.tilt_path, "sand", job.base_material);
        p.prior_mean = 0.5 * (g.prior_mean + s.prior_mean);
        p.prior_sd =
            std::max({g.prior_sd, s.prior_sd, 0.5 * std::abs(g.prior_mean - s.prior_mean)});
        p.prior_source = job.tilt_path + ": mean of glass and sand on " + job.base_material +
                         " (mu = " + num(p.prior_mean) + " +- " + num(p.prior_sd) +
                         ", sd at least half their difference)";
        return p;
    } catch (const pc::CalibrationError& e) {
        throw InputError(e.what());
    }
}

} // namespace

// ---------------------------------------------------------------- the calibration file

CalibJob load_calib_file(const std::string& path, const std::vector<std::string>& overrides) {
    CalibJob job;
    job.path = path;
    toml::table t = parse_toml(read_input_file(path, "calibration file"), path);
    for (const auto& o : overrides) apply_override(t, o);
    Keys top(&t, "", path);
    auto& S = job.settings;

    // [experiment]
    Keys ex(top.table("experiment"), "experiment.", path);
    job.runout_path = resolve(path, ex.string("runout", ""));
    if (job.runout_path.empty()) ex.fail(nullptr, "runout", "missing: the run-out table to fit");
    job.tilt_path = resolve(path, ex.string("tilt", ""));
    job.base_material = ex.string("base_material", "");
    job.lab_grain_diameter_m = ex.number("grain_diameter_m", 0.002);
    if (!(job.lab_grain_diameter_m > 0 && job.lab_grain_diameter_m < 0.05))
        ex.fail(ex.get("grain_diameter_m"), "grain_diameter_m",
                "must be a diameter in metres in (0, 0.05)");
    pc::DataOptions dopt;
    dopt.materials = ex.strings("materials");
    dopt.fit_mixtures = ex.choice("mixtures", "predict", {"predict", "fit"}) == "fit";
    const std::string sig = ex.choice("sigma", "sd", {"sd", "sd_of_mean", "floor"});
    dopt.sigma = sig == "sd"
                     ? pc::SigmaRule::sd
                     : (sig == "sd_of_mean" ? pc::SigmaRule::sd_of_mean : pc::SigmaRule::floor);
    dopt.sigma_floor_m = ex.number("sigma_floor_m", dopt.sigma_floor_m);
    if (ex.boolean("filter_base", false)) dopt.base_material = job.base_material;
    ex.finish();

    // the data
    try {
        job.rows = data::read_runout_table(job.runout_path);
        if (!job.tilt_path.empty()) job.tilt = data::read_tilt_table(job.tilt_path);
        S.data = pc::make_data_points(job.rows, dopt, job.runout_path);
    } catch (const data::TableError& e) {
        throw InputError(e.what());
    } catch (const pc::CalibrationError& e) {
        throw InputError(e.what());
    }

    // [model]
    Keys md(top.table("model"), "model.", path);
    const std::string cfg = resolve(path, md.string("config", ""));
    const toml::table* inline_base = md.table("base");
    if (cfg.empty() == (inline_base == nullptr))
        md.fail(nullptr, "config",
                "give the base DEM configuration either as model.config = \"file.toml\" or as an "
                "inline [model.base] table (one of the two)");
    if (inline_base) {
        job.base_table = *inline_base;
        job.base_origin = path + " [model.base]";
    } else {
        try {
            job.base_table = parse_toml(read_input_file(cfg, "base configuration"), cfg);
        } catch (const ConfigError& e) {
            throw ConfigError(path + ": model.config: " + e.what());
        }
        job.base_origin = cfg;
    }
    for (const auto& o : md.strings("set")) apply_override(job.base_table, o);
    bool lab_radius = false;
    S.model.radius_m = md.number_or("radius_m", nan_v, "lab", lab_radius);
    // the tube radius and height are set per column; the base is checked with the first one
    {
        const double R = std::isnan(S.model.radius_m) ? S.data.front().R_i_m : S.model.radius_m;
        if (auto* col = job.base_table.get_as<toml::table>("column")) col->erase("aspect_ratio");
        apply_override(job.base_table, "column.radius_m=" + num(R, "%.9g"));
        apply_override(job.base_table, "column.height_m=" + num(S.data.front().alpha * R, "%.9g"));
    }
    S.model.base = settings_from_toml(job.base_table, job.base_origin);
    if (S.model.base.grains.species.size() != 2)
        throw ConfigError(job.base_origin +
                          ": species: a calibration's base configuration needs exactly two "
                          "[[species]] (1 = glass, 2 = sand); it has " +
                          std::to_string(S.model.base.grains.species.size()));
    S.model.seeds = md.integer("seeds", 2, 1, 100);
    S.model.seed = static_cast<std::uint64_t>(md.integer("seed", 1, 0, 1 << 30));
    S.model.runner.parallel = md.integer("parallel", 0, 0, 4096);
    S.model.runner.threads_per_case = md.integer("threads_per_case", 1, 1, 4096);
    const std::string cache = md.string("cache_dir", "");
    S.model.runner.cache_dir = resolve(path, cache);
    md.finish();

    // [parameters]
    S.fixed = pc::values_from_settings(S.model.base);
    const toml::table* pt = top.table("parameters");
    if (!pt || pt->empty())
        throw ConfigError(path +
                          ": [parameters]: no free parameter; add e.g. [parameters.mu_11] "
                          "lower = 0.05, upper = 0.8 (known: " +
                          pc::param_names() + ")");
    for (const auto& [k, v] : *pt) {
        const std::string name(k.str());
        const auto which = pc::param_from_string(name);
        const std::string where =
            path + (v.source().begin.line ? ":" + std::to_string(v.source().begin.line) : "");
        if (!which)
            throw ConfigError(where + ": unknown key parameters." + name +
                              " (known parameters: " + pc::param_names() + ")");
        if (!v.is_table())
            throw ConfigError(where + ": parameters." + name +
                              ": must be a table, e.g. { lower = 0.05, upper = 0.8 }");
        Keys pk(v.as_table(), "parameters." + name + ".", path);
        pc::ParameterSpec p;
        p.which = *which;
        if (p.which == pc::Param::restitution) {
            p.lower = 0.05;
            p.upper = 0.9;
        } else if (p.which == pc::Param::beta) {
            p.lower = 0.5;
            p.upper = 6.0;
        } else if (p.which == pc::Param::mu_roll) {
            p.lower = 0.0;
            p.upper = 0.5;
        }
        p.lower = pk.number("lower", p.lower);
        p.upper = pk.number("upper", p.upper);
        p.start = pk.number("start", nan_v);
        if (const toml::node* pr = pk.get("prior")) {
            if (auto s = pr->as_string()) {
                if (s->get() != "tilt")
                    pk.fail(pr, "prior",
                            "expected \"tilt\" or { mean = .., sd = .. }, got \"" + s->get() +
                                "\"");
                if (p.which != pc::Param::mu_w && p.which != pc::Param::mu_w_1 &&
                    p.which != pc::Param::mu_w_2)
                    pk.fail(pr, "prior",
                            "\"tilt\" priors exist for base friction only (mu_w, "
                            "mu_w_1, mu_w_2)");
                p = prior_from_tilt(p, job);
            } else if (auto tb = pr->as_table()) {
                Keys q(tb, "parameters." + name + ".prior.", path);
                p.prior_mean = q.number("mean", nan_v);
                p.prior_sd = q.number("sd", nan_v);
                q.finish();
                p.prior_source = "given in " + path;
            } else {
                pk.fail(pr, "prior",
                        "expected \"tilt\" or { mean = .., sd = .. }, got " + type_name(*pr));
            }
        }
        pk.finish();
        S.free.push_back(p);
    }
    top.get("parameters");

    // [surrogate]
    Keys sg(top.table("surrogate"), "surrogate.", path);
    S.use_surrogate = sg.boolean("enabled", true);
    job.surrogate_table = sg.string("table", "design");
    if (job.surrogate_table != "design") job.surrogate_table = resolve(path, job.surrogate_table);
    job.surrogate_shape = sg.string("shape", "");
    bool beta_fit = false;
    job.surrogate_options.beta = sg.number_or("beta", nan_v, "fit", beta_fit);
    {
        bool automatic = false;
        const double tr = sg.number_or("transitions", -1, "auto", automatic);
        if (!automatic && tr != 0 && tr != 1 && tr != -1)
            sg.fail(sg.get("transitions"), "transitions", "expected 0, 1 or \"auto\"");
        job.surrogate_options.transitions = automatic ? -1 : static_cast<int>(tr);
    }
    job.surrogate_options.beta_lower = sg.number("beta_lower", 0.25);
    job.surrogate_options.beta_upper = sg.number("beta_upper", 8.0);
    job.design.points = sg.integer("design_points", 16, 4, 100000);
    std::vector<double> da = sg.numbers("design_alpha", {});
    if (!da.empty() && (da.size() != 2 || !(da[0] > 0 && da[0] <= da[1])))
        sg.fail(sg.get("design_alpha"), "design_alpha",
                "expected [alpha_min, alpha_max] with 0 < min <= max");
    if (da.empty()) {
        double lo = 1e300, hi = 0;
        for (const auto& p : S.data) {
            lo = std::min(lo, p.alpha);
            hi = std::max(hi, p.alpha);
        }
        da = {0.7 * lo, 1.4 * hi};
    }
    job.design.alpha_min = da[0];
    job.design.alpha_max = da[1];
    std::vector<double> dfrac = sg.numbers("design_fractions", {});
    if (dfrac.empty())
        for (const auto& p : S.data)
            if (p.in_fit && std::find(dfrac.begin(), dfrac.end(), p.fraction_1) == dfrac.end())
                dfrac.push_back(p.fraction_1);
    for (double f : dfrac)
        if (f < 0 || f > 1)
            sg.fail(sg.get("design_fractions"), "design_fractions",
                    "glass fractions lie in [0, 1]");
    job.design.fractions = dfrac;
    S.surrogate_opt = read_optimizer(sg, {"GN_CRS2_LM", 4000});
    job.design.seed = S.surrogate_opt.seed + 1000;
    S.bootstrap = sg.integer("bootstrap", 200, 0, 100000);
    sg.finish();

    // [dem]
    Keys dm(top.table("dem"), "dem.", path);
    S.use_dem = dm.boolean("enabled", true);
    S.dem_opt = read_optimizer(dm, {"GN_CRS2_LM", 40});
    S.box_fraction = dm.number("box_fraction", 0.15);
    dm.finish();

    // [prediction]
    Keys pr(top.table("prediction"), "prediction.", path);
    job.predict_dem = pr.boolean("dem", true);
    job.pred_alphas = pr.numbers("alphas", {});
    for (double a : job.pred_alphas)
        if (!(a > 0)) pr.fail(pr.get("alphas"), "alphas", "aspect ratios must be > 0");
    job.pred_fractions = pr.numbers("fractions", {});
    for (double f : job.pred_fractions)
        if (f < 0 || f > 1)
            pr.fail(pr.get("fractions"), "fractions", "glass fractions lie in [0, 1]");
    job.simulate_alpha = pr.number("simulate_alpha", nan_v);
    job.simulate_fraction = pr.number("simulate_fraction", nan_v);
    if (std::isfinite(job.simulate_alpha) && !(job.simulate_alpha > 0))
        pr.fail(pr.get("simulate_alpha"), "simulate_alpha", "must be > 0");
    if (std::isfinite(job.simulate_fraction) &&
        (job.simulate_fraction < 0 || job.simulate_fraction > 1))
        pr.fail(pr.get("simulate_fraction"), "simulate_fraction", "must be in [0, 1]");
    pr.finish();

    // [output]
    Keys ou(top.table("output"), "output.", path);
    job.out_dir = resolve(path, ou.string("dir", "calibration"));
    job.plot = ou.boolean("plot", true);
    ou.finish();
    top.finish();

    if (job.pred_alphas.empty())
        for (const auto& p : S.data)
            if (std::find(job.pred_alphas.begin(), job.pred_alphas.end(), p.alpha) ==
                job.pred_alphas.end())
                job.pred_alphas.push_back(p.alpha);
    std::sort(job.pred_alphas.begin(), job.pred_alphas.end());
    if (job.pred_fractions.empty()) {
        for (const auto& p : S.data)
            if (std::find(job.pred_fractions.begin(), job.pred_fractions.end(), p.fraction_1) ==
                job.pred_fractions.end())
                job.pred_fractions.push_back(p.fraction_1);
        if (std::find(job.pred_fractions.begin(), job.pred_fractions.end(), 0.5) ==
            job.pred_fractions.end())
            job.pred_fractions.push_back(0.5);
    }
    std::sort(job.pred_fractions.rbegin(), job.pred_fractions.rend());
    try {
        S.validate();
        job.surrogate_options.validate();
    } catch (const pc::CalibrationError& e) {
        throw ConfigError(path + ": " + e.what());
    }
    return job;
}

double model_ratio(const CalibJob& job) {
    const auto& m = job.settings.model;
    const double R = std::isnan(m.radius_m) ? job.settings.data.front().R_i_m : m.radius_m;
    return R / m.base.grains.diameter_m;
}

double lab_ratio(const CalibJob& job) {
    return job.settings.data.front().R_i_m / job.lab_grain_diameter_m;
}

namespace {

// ---------------------------------------------------------------- progress

class CalibProgress {
public:
    explicit CalibProgress(bool quiet) : quiet_(quiet), tty_(::isatty(2) != 0) {}
    void stage(const pc::StageProgress& p) {
        if (quiet_) return;
        std::ostringstream s;
        s << (p.stage == "dem" ? "DEM stage" : p.stage) << ": evaluation " << p.eval << "/"
          << p.max_evals << ", columns " << p.cases_done << "/" << p.cases_total << "  ("
          << p.computed << " run, " << p.cached << " cached)  " << format_duration(p.wall_s)
          << " elapsed, ETA " << format_duration(p.eta_s);
        if (std::isfinite(p.best_chi2)) s << "  best chi2 " << num(p.best_chi2, "%.4g");
        emit(s.str());
    }
    void runner(const char* what, const pc::RunnerProgress& p) {
        if (quiet_) return;
        const double eta =
            p.done > p.cached && p.done > 0
                ? p.wall_s / static_cast<double>(p.done) * static_cast<double>(p.total - p.done)
                : nan_v;
        std::ostringstream s;
        s << what << ": columns " << p.done << "/" << p.total << " (" << p.cached << " cached, "
          << p.failed << " failed)  " << format_duration(p.wall_s) << " elapsed, ETA "
          << format_duration(eta);
        emit(s.str());
    }
    void line(const std::string& msg) {
        if (quiet_) return;
        done();
        std::fprintf(stderr, "pilelab: %s\n", msg.c_str());
    }
    void done() {
        if (tty_ && open_) std::fprintf(stderr, "\n");
        open_ = false;
    }

private:
    void emit(const std::string& l) {
        std::lock_guard<std::mutex> g(mu_);
        if (tty_) {
            std::fprintf(stderr, "\r\033[2K%s", l.c_str());
            open_ = true;
        } else {
            const double now = omp_get_wtime();
            if (now - last_ < 10.0) return;
            last_ = now;
            std::fprintf(stderr, "%s\n", l.c_str());
        }
        std::fflush(stderr);
    }
    bool quiet_, tty_, open_ = false;
    double last_ = -1e9;
    std::mutex mu_;
};

// ---------------------------------------------------------------- output files

void write_evaluations(const std::string& path, const CalibJob& job,
                       const std::vector<pc::Evaluation>& evals) {
    std::vector<std::string> header = {"stage", "index"};
    const auto& free = job.settings.free;
    // DEM evaluations carry the DEM stage's parameters, surrogate ones the surrogate's
    for (const auto& p : free) header.push_back(pc::to_string(p.which));
    header.insert(header.end(),
                  {"chi2", "chi2_data", "chi2_prior", "columns_run", "columns_cached", "wall_s"});
    for (const auto& d : job.settings.data) header.push_back("Rr_" + d.id);
    std::vector<std::vector<std::string>> rows;
    for (const auto& e : evals) {
        if (e.stage != "dem") continue;
        std::vector<std::string> r = {e.stage, std::to_string(e.index)};
        std::size_t k = 0;
        for (const auto& p : free)
            r.push_back(pc::affects_dem(p.which) && k < e.x.size() ? num(e.x[k++], "%.9g") : "");
        for (double v : {e.chi2, e.chi2_data, e.chi2_prior}) r.push_back(num(v, "%.9g"));
        r.push_back(std::to_string(e.computed));
        r.push_back(std::to_string(e.cached));
        r.push_back(num(e.wall_s, "%.3f"));
        for (double v : e.Rr) r.push_back(std::isfinite(v) ? num(v, "%.6g") : "");
        rows.push_back(std::move(r));
    }
    data::write_csv(path, header, rows,
                    {"pilelab calibrate: DEM objective evaluations (the surrogate stage's are "
                     "counted in report.json)"});
}

void write_predictions(const std::string& path, const CalibOutcome& out) {
    std::vector<std::vector<std::string>> rows;
    auto add = [&](const char* kind, const pc::CurvePoint& c) {
        rows.push_back({kind, num(c.alpha, "%.6g"), num(c.fraction_1, "%.6g"),
                        std::isfinite(c.Rr_dem) ? num(c.Rr_dem, "%.6g") : "",
                        std::isfinite(c.Rr_dem_sd) ? num(c.Rr_dem_sd, "%.4g") : "",
                        std::isfinite(c.Rr_surrogate) ? num(c.Rr_surrogate, "%.6g") : "",
                        std::isfinite(c.Rr_param_sd) ? num(c.Rr_param_sd, "%.4g") : ""});
    };
    for (const auto& c : out.curves) add("curve", c);
    data::write_csv(
        path,
        {"kind", "alpha", "fraction_1", "Rr_dem", "Rr_dem_seed_sd", "Rr_surrogate", "Rr_param_sd"},
        rows, {"pilelab calibrate: calibrated curves (glass fraction 1 = glass)"});
}

/// calibrated.toml: the base configuration with the calibrated values, a column of the
/// prediction (mixture) at simulate_alpha; checked by parsing it back.
std::string write_calibrated_toml(const CalibJob& job, const CalibOutcome& out) {
    toml::table t = job.base_table;
    const auto& v = out.result.values;
    auto set = [&](const std::string& kv) { apply_override(t, kv); };
    auto g = [](double x) { return num(x, "%.9g"); };
    double frac = job.simulate_fraction;
    double alpha = job.simulate_alpha;
    for (const auto& p : job.settings.data)
        if (p.material == "mixture") {
            if (!std::isfinite(frac)) frac = p.fraction_1;
            if (!std::isfinite(alpha)) alpha = p.alpha;
            break;
        }
    if (!std::isfinite(frac)) frac = 0.5;
    if (!std::isfinite(alpha)) alpha = job.settings.data.front().alpha;
    set("species[1].mu=" + g(v.mu_11));
    set("species[2].mu=" + g(v.mu_22));
    set("species[1].mu_base=" + g(v.mu_w_1));
    set("species[2].mu_base=" + g(v.mu_w_2));
    set("species[1].number_fraction=" + g(frac));
    set("species[2].number_fraction=" + g(1 - frac));
    set("contact.restitution=" + g(v.restitution));
    if (v.mu_roll > 0 || job.settings.model.base.contact.mu_roll > 0)
        set("contact.mu_roll=" + g(v.mu_roll));
    if (std::isfinite(v.mu_12)) set("friction.mu_12=" + g(v.mu_12));
    const double R = std::isnan(job.settings.model.radius_m) ? job.settings.data.front().R_i_m
                                                             : job.settings.model.radius_m;
    set("column.radius_m=" + g(R));
    if (auto* col = t.get_as<toml::table>("column")) col->erase("aspect_ratio");
    set("column.height_m=" + g(alpha * R));
    std::ostringstream s;
    s << "# pilelab calibrate: the calibrated model (" << job.path
      << "), a column of glass fraction " << num(frac) << " at alpha = " << num(alpha) << ".\n"
      << "# mu_11 = " << g(v.mu_11) << ", mu_22 = " << g(v.mu_22)
      << ", mu_12 = " << g(v.mu_12_effective()) << " ("
      << (std::isfinite(v.mu_12) ? "calibrated" : "friction rule") << "), mu_w = " << g(v.mu_w_1)
      << " / " << g(v.mu_w_2) << "\n"
      << "# Run it: pilelab simulate calibrated.toml -o prediction.h5\n"
      << t << "\n";
    const std::string path = (fs::path(job.out_dir) / "calibrated.toml").string();
    load_config_text(s.str(), path); // must parse as a configuration
    std::ofstream o(path);
    o << s.str();
    if (!o) throw InputError(path + ": cannot write");
    return path;
}

// ---------------------------------------------------------------- the work

/// The DEM work a calibration may do, before any column is built: every design column and, for
/// the DEM stage, dem.max_evals evaluations of every lab point x seed (`evals`; an upper bound:
/// the cache and the stopping rules make it less). Every column is checked as `simulate` checks
/// its run (grains, steps, memory; refused with its name unless `force`). Friction does not
/// change a column's size, so the columns are sized at the fixed values.
struct CalibWork {
    double columns = 0, grain_steps = 0, largest = 0; ///< columns, sum grains x steps, grains
    std::size_t design = 0;
    std::string text() const {
        char b[200];
        std::snprintf(
            b, sizeof b,
            "work estimate: up to %.0f DEM columns (%zu design), the largest ~%.0f grains, "
            "up to %.3g grain-steps in all",
            columns, design, largest, grain_steps);
        return b;
    }
};

CalibWork calib_work(const CalibJob& job, bool design, int evals, bool predict, bool force) {
    const auto& S = job.settings;
    CalibWork w;
    auto add = [&](const sim::Settings& s, double times, const std::string& what) {
        const sim::WorkEstimate e = check_work(s, job.path + ": " + what, force);
        w.columns += times;
        if (!e.known) return;
        w.grain_steps += times * e.grains * e.steps;
        w.largest = std::max(w.largest, e.grains);
    };
    if (design) {
        const double R = std::isnan(S.model.radius_m) ? S.data.front().R_i_m : S.model.radius_m;
        const auto cases = pc::design_cases(job.design, S.model.base, S.fixed, S.free, R);
        w.design = cases.size();
        for (std::size_t i = 0; i < cases.size(); ++i)
            add(cases[i], 1, "surrogate design column " + std::to_string(i + 1));
    }
    if (evals > 0)
        for (const auto& p : S.data)
            for (int k = 0; k < S.model.seeds; ++k)
                add(pc::column_settings(S.model.base, pc::model_column(S.model, p), S.fixed,
                                        S.model.seed + static_cast<std::uint64_t>(k)),
                    evals, "the DEM column of point " + p.id);
    if (predict) // the curves' points (pred.alphas x pred.fractions) at the data's R_i
        for (double f : job.pred_fractions)
            for (double a : job.pred_alphas) {
                pc::DataPoint p = S.data.front();
                p.alpha = a;
                p.fraction_1 = f;
                for (int k = 0; k < S.model.seeds; ++k)
                    add(pc::column_settings(S.model.base, pc::model_column(S.model, p), S.fixed,
                                            S.model.seed + static_cast<std::uint64_t>(k)),
                        1, "the prediction column at alpha " + num(a, "%.3g"));
            }
    return w;
}

// ---------------------------------------------------------------- the run

int run_calibration(const std::string& file, const std::vector<std::string>& sets,
                    const std::string& out_opt, bool json, bool quiet, bool force) {
    const double t0 = omp_get_wtime();
    CalibJob job = load_calib_file(file, sets);
    if (!out_opt.empty()) job.out_dir = out_opt;
    auto& S = job.settings;
    // before any folder or column: the work, and a refusal of columns above the limits
    const CalibWork work =
        calib_work(job, S.use_surrogate && job.surrogate_table == "design",
                   S.use_dem ? S.dem_opt.max_evals : 0, S.use_dem && job.predict_dem, force);
    fs::create_directories(job.out_dir);
    if (S.model.runner.cache_dir.empty())
        S.model.runner.cache_dir = (fs::path(job.out_dir) / "cache").string();
    install_stop_handlers();
    CalibProgress prog(quiet || json);
    CalibOutcome out;

    const double rm = model_ratio(job), rl = lab_ratio(job);
    if (std::abs(rm / rl - 1) > 0.1)
        out.notes.push_back("model R_i/d = " + num(rm, "%.3g") +
                            ", lab R_i/d = " + num(rl, "%.3g") +
                            ": a reduced model; run-out depends on R_i/d (Warnett et al. 2014), "
                            "so the friction calibrated here is that of this model");
    for (const auto& n : out.notes) prog.line("note: " + n);
    prog.line(work.text());
    prog.line("calibrating " + std::to_string(S.free.size()) + " parameter(s) on " +
              std::to_string(pc::fit_points(S.data)) + " data point(s) of " + job.runout_path +
              "; DEM cache " + S.model.runner.cache_dir);

    auto stopper = [] { return stop_requested(); };
    std::unique_ptr<pc::Surrogate> surrogate;
    try {
        // the surrogate: a results table, or a small design run now (cached)
        if (S.use_surrogate) {
            const double ts = omp_get_wtime();
            std::vector<pc::MasterCurveRow> rows;
            std::string source;
            if (job.surrogate_table == "design") {
                const double R =
                    std::isnan(S.model.radius_m) ? S.data.front().R_i_m : S.model.radius_m;
                auto cases = pc::design_cases(job.design, S.model.base, S.fixed, S.free, R);
                pc::RunnerOptions ro = S.model.runner;
                ro.progress = [&](const pc::RunnerProgress& p) {
                    prog.runner("surrogate design", p);
                };
                ro.stop_requested = stopper;
                const auto res = pc::run_cases(cases, ro);
                std::vector<std::vector<std::string>> table;
                for (std::size_t i = 0; i < res.size(); ++i) {
                    if (res[i].error == "interrupted") throw pc::CalibrationInterrupted();
                    if (!res[i].ok)
                        throw InputError("surrogate design column " + std::to_string(i + 1) +
                                         " failed: " + res[i].error);
                    (res[i].cached ? out.design_cached : out.design_computed) += 1;
                    table.push_back(pc::results_table_row(cases[i], res[i].result));
                }
                prog.done();
                rows = pc::rows_from_cases(cases, res);
                out.surrogate_written = (fs::path(job.out_dir) / "surrogate_table.csv").string();
                pc::write_results_table(out.surrogate_written, table,
                                        "pilelab calibrate: surrogate design of " + job.path +
                                            " (results table, sweep column names)");
                source = out.surrogate_written + " (design of " + std::to_string(rows.size()) +
                         " DEM columns)";
            } else {
                std::size_t skipped = 0;
                rows =
                    pc::read_master_curve_table(job.surrogate_table, job.surrogate_shape, &skipped);
                source = job.surrogate_table;
                if (skipped > 0) {
                    source += " (" + std::to_string(skipped) + " rows with Rr <= 0 left out)";
                    out.notes.push_back(job.surrogate_table + ": " + std::to_string(skipped) +
                                        " rows with Rr <= 0 (no spreading) left out of the "
                                        "master curve");
                }
            }
            surrogate =
                std::make_unique<pc::Surrogate>(std::move(rows), job.surrogate_options, source);
            out.surrogate = surrogate.get();
            out.surrogate_build_s = omp_get_wtime() - ts;
            prog.line("surrogate: " + std::to_string(surrogate->rows()) +
                      " rows, beta = " + num(surrogate->beta(), "%.3g") +
                      (surrogate->beta_fitted() ? " (fitted)" : "") +
                      ", rms(log Rr) = " + num(surrogate->curve().rms_log, "%.3g"));
        }

        pc::CalibrationHooks hooks;
        hooks.progress = [&](const pc::StageProgress& p) { prog.stage(p); };
        hooks.stop_requested = stopper;
        hooks.log = [&](const std::string& m) { prog.line(m); };
        const std::string evals_csv = (fs::path(job.out_dir) / "evaluations.csv").string();
        std::vector<pc::Evaluation> seen;
        hooks.evaluated = [&](const pc::Evaluation& e) {
            seen.push_back(e);
            write_evaluations(evals_csv, job, seen); // kept current: readable while it runs
        };
        out.result = pc::calibrate(S, surrogate.get(), hooks);
        prog.done();
        write_evaluations(evals_csv, job, out.result.evaluations);

        // the model at the data points and along the curves
        const double tp = omp_get_wtime();
        std::vector<std::pair<double, double>> at;
        for (const auto& p : S.data) at.emplace_back(p.alpha, p.fraction_1);
        std::vector<std::pair<double, double>> curve;
        for (double f : job.pred_fractions)
            for (double a : job.pred_alphas) curve.emplace_back(a, f);
        // one DEM run for both sets (the data points are among the curve points by default)
        std::vector<std::pair<double, double>> all = curve;
        for (const auto& p : at)
            if (std::find(all.begin(), all.end(), p) == all.end()) all.push_back(p);
        if (S.use_dem && job.predict_dem)
            prog.line("predicting " + std::to_string(all.size()) +
                      " points with the calibrated "
                      "DEM (" +
                      std::to_string(S.model.seeds) + " seeds each)");
        const auto pred =
            pc::predict_curves(S, surrogate.get(), out.result, all, S.use_dem && job.predict_dem,
                               hooks, &out.prediction_computed, &out.prediction_cached);
        prog.done();
        for (const auto& p : at)
            for (const auto& c : pred)
                if (c.alpha == p.first && c.fraction_1 == p.second) {
                    out.at_data.push_back(c);
                    break;
                }
        for (const auto& p : curve)
            for (const auto& c : pred)
                if (c.alpha == p.first && c.fraction_1 == p.second) {
                    out.curves.push_back(c);
                    break;
                }
        out.prediction_s = omp_get_wtime() - tp;
    } catch (const pc::CalibrationInterrupted&) {
        prog.done();
        std::fprintf(stderr,
                     "pilelab: interrupted; every finished DEM column is cached in %s\n"
                     "         rerun the same command to resume: cached columns are not run "
                     "again\n",
                     S.model.runner.cache_dir.c_str());
        return 130;
    } catch (const pc::CalibrationError& e) {
        throw InputError(file + ": " + e.what());
    } catch (const data::TableError& e) {
        throw InputError(e.what());
    }
    out.calibrated_toml = write_calibrated_toml(job, out);
    write_predictions((fs::path(job.out_dir) / "predictions.csv").string(), out);
    out.wall_s = omp_get_wtime() - t0;
    write_calib_report(job, out);
    if (job.plot) write_calib_plot(job, out, (fs::path(job.out_dir) / "calibration.png").string());
    out.wall_s = omp_get_wtime() - t0;
    write_calib_report(job, out); // with the final wall time
    if (json) {
        std::cout << calib_summary_json(job, out) << "\n";
    } else {
        std::ifstream in(fs::path(job.out_dir) / "report.md");
        std::string line;
        int n = 0;
        while (std::getline(in, line) && n++ < 40) std::cout << line << "\n";
        std::cout << "(full report: " << (fs::path(job.out_dir) / "report.md").string() << ")\n";
    }
    return 0;
}

/// `pilelab calibrate calib.toml --twin mu_11=0.2,mu_22=0.6`: the calibration's own DEM model
/// run at the given values on the points of its run-out table. Writes the same rows with R_inf
/// replaced by the model's (mean over model.seeds seeds, scaled by the lab R_i when the model is
/// reduced) and R_inf_sd by the spread of the first seed's eight radii: lab data of known
/// friction, to see what a calibration on such points can recover before the lab spends time
/// on them. `--set model.seed=101` makes a fraternal twin (other packings than the calibration).
int run_twin(const std::string& file, const std::vector<std::string>& sets,
             const std::string& out_opt, const std::string& spec, bool quiet, bool force) {
    CalibJob job = load_calib_file(file, sets);
    if (!out_opt.empty()) job.out_dir = out_opt;
    auto& S = job.settings;
    pc::ParamValues v = S.fixed;
    std::string shown;
    std::stringstream ss(spec);
    for (std::string item; std::getline(ss, item, ',');) {
        const auto eq = item.find('=');
        const std::string name = item.substr(0, eq);
        const auto p = pc::param_from_string(name);
        if (eq == std::string::npos || !p || !pc::affects_dem(*p))
            throw InputError("--twin: '" + item +
                             "': expected NAME=VALUE with NAME one of the "
                             "parameters the DEM depends on: " +
                             pc::param_names() + " except beta");
        std::size_t used = 0;
        double x = nan_v;
        try {
            x = std::stod(item.substr(eq + 1), &used);
        } catch (const std::exception&) {
        }
        if (used != item.size() - eq - 1 || !std::isfinite(x) || x < 0)
            throw InputError("--twin: '" + item + "': the value must be a number >= 0");
        v.set(*p, x);
        shown += (shown.empty() ? "" : ", ") + name + " = " + num(x);
    }
    if (shown.empty())
        throw InputError("--twin: give the true values, e.g. --twin mu_11=0.2,mu_22=0.6");
    const CalibWork work = calib_work(job, false, 1, false, force); // before any folder
    fs::create_directories(job.out_dir);
    if (S.model.runner.cache_dir.empty())
        S.model.runner.cache_dir = (fs::path(job.out_dir) / "cache").string();
    install_stop_handlers();
    CalibProgress prog(quiet);
    prog.line(work.text());
    std::vector<pc::ModelColumn> cols;
    for (const auto& p : S.data) cols.push_back(pc::model_column(S.model, p));
    prog.line("twin: " + std::to_string(cols.size()) + " point(s) of " + job.runout_path +
              " with the model at " + shown + ", " + std::to_string(S.model.seeds) +
              " seed(s) from " + std::to_string(S.model.seed));
    pc::DemPrediction d;
    try {
        d = pc::predict_dem(
            S.model, cols, v, [&](const pc::RunnerProgress& p) { prog.runner("twin", p); },
            [] { return stop_requested(); });
    } catch (const pc::CalibrationInterrupted&) {
        prog.done();
        std::fprintf(stderr,
                     "pilelab: interrupted; finished columns are cached in %s, rerun to "
                     "resume\n",
                     S.model.runner.cache_dir.c_str());
        return 130;
    } catch (const pc::CalibrationError& e) {
        throw InputError(file + ": " + e.what());
    }
    prog.done();
    for (const auto& w : d.warnings) prog.line("warning: " + w);
    std::vector<data::RunoutRow> rows;
    const std::string source = std::string("pilelab ") + pilelab::version() + " (" +
                               pilelab::git_revision() + ") calibrate --twin (" + shown +
                               "; DEM, " + std::to_string(S.model.seeds) + " seed(s) from " +
                               std::to_string(S.model.seed) + ")";
    for (std::size_t i = 0; i < S.data.size(); ++i) {
        const auto& p = S.data[i];
        auto it = std::find_if(job.rows.begin(), job.rows.end(),
                               [&](const data::RunoutRow& r) { return r.id == p.id; });
        data::RunoutRow r = *it;
        const double scale = r.R_i_m / cols[i].R_i_m; // lab R_i / model R_i
        r.R_inf_m = r.R_i_m * (1 + d.Rr_mean[i]);
        const auto& radii = d.first_seed[i].radii_8;
        double m = 0, q = 0;
        for (double x : radii) m += x / 8;
        for (double x : radii) q += (x - m) * (x - m);
        r.R_inf_sd_m = scale * std::sqrt(q / 7);
        r.r_m.fill(data::table_nan);
        if (S.model.seeds == 1)
            for (int k = 0; k < 8; ++k) r.r_m[k] = scale * radii[k];
        r.px_per_mm = data::table_nan;
        r.center_source.clear();
        r.photo.clear();
        r.source = source;
        rows.push_back(r);
        prog.line("  " + r.id + ": alpha " + num(p.alpha, "%.3g") + ", glass fraction " +
                  num(p.fraction_1, "%.3g") + ": Rr = " + num(d.Rr_mean[i], "%.4g") +
                  (S.model.seeds > 1 ? " +- " + num(d.Rr_sd[i], "%.2g") + " (seed sd)" : ""));
    }
    const std::string path = (fs::path(job.out_dir) / "twin_runout.csv").string();
    data::write_runout_table(path, rows);
    std::cout << path << "\n";
    return 0;
}

const char* const example_calib =
    R"(# pilelab calibrate: DEM friction from lab run-out curves R(alpha).
# Paths are relative to this file. Every key is documented in calib/README.md, "Calibration".

[experiment]
runout = "runout.csv"           # run-out table (data/README.md, "Experiment tables"), CSV or .h5
tilt = "tilt.csv"               # optional tilt table: priors for the base friction
base_material = "PMMA"          # the plate of the tilt rows used as priors
grain_diameter_m = 0.002        # lab grain size (checks R_i/d of the model against the lab's)
mixtures = "predict"            # predict (from the pure materials) or fit
sigma = "sd"                    # uncertainty of R_inf: sd of the 8 radii | sd_of_mean | floor
sigma_floor_m = 0.001           # ... but at least this

[model]                         # the DEM columns of one evaluation
config = "column.toml"          # a pilelab configuration with two species: 1 glass, 2 sand
radius_m = "lab"                # "lab" (each row's R_i) or a tube radius of a reduced model
seeds = 2                       # columns per data point (Rr averaged)
set = ["time.t_end_s=1.5"]      # overrides of the base configuration

[parameters.mu_11]              # glass-glass friction
lower = 0.05
upper = 0.8
[parameters.mu_22]              # sand-sand friction
lower = 0.05
upper = 0.8
# [parameters.mu_w_1]           # glass-base friction with the tilt-test prior
# lower = 0.02
# upper = 0.6
# prior = "tilt"                # or prior = { mean = 0.075, sd = 0.01 }

[surrogate]                     # fast stage: the alpha_eff master curve
table = "design"                # "design" (a small DEM design, cached) or a results table CSV
beta = "fit"                    # beta of alpha_eff: "fit" (tightest master curve) or a number
design_points = 16
algorithm = "GN_CRS2_LM"
max_evals = 4000

[dem]                           # refinement with DEM evaluations around the surrogate optimum
algorithm = "GN_CRS2_LM"        # or GN_ISRES, LN_BOBYQA, LN_SBPLX, ... (pilelab calibrate --help)
max_evals = 40
population = 0                  # 0 = NLopt's default (CRS2: 10 (n + 1))
box_fraction = 0.15             # box half width / (upper - lower)
seed = 1                        # nlopt::srand

[prediction]
fractions = [1.0, 0.5, 0.0]     # glass fractions of the predicted curves
alphas = [0.5, 1.0, 2.0, 4.0]   # default: the data's aspect ratios

[output]
dir = "calibration"
)";

} // namespace

void add_calibrate_command(CLI::App& app, Globals& g) {
    auto* c = app.add_subcommand(
        "calibrate",
        "Calibrate DEM friction against lab run-out curves Rr(alpha) (glass, sand, mixtures).\n"
        "  pilelab calibrate calib.toml                 report + plot in calibration/\n"
        "  pilelab calibrate calib.toml --json -o out/  one JSON object on stdout\n"
        "  pilelab calibrate --print-example            a commented calib.toml to start from\n"
        "  pilelab calibrate calib.toml --twin mu_11=0.2,mu_22=0.6 -o twin/\n"
        "                                               lab data made by the model (a twin)\n"
        "Two stages: a global NLopt search on the alpha_eff master curve (a results table or a\n"
        "small DEM design), then NLopt with DEM columns in a box around that optimum (every\n"
        "column of an evaluation runs in parallel and is cached on disk). Ctrl-C stops; the same\n"
        "command resumes from the cache. Writes report.md, report.json, calibration.png,\n"
        "evaluations.csv, predictions.csv and calibrated.toml (pilelab simulate it).\n"
        "NLopt algorithms: " +
            pc::nlopt_algorithm_names() + ". Keys: calib/README.md, \"Calibration\".");
    struct Opts {
        std::string file, out;
        std::vector<std::string> sets;
        std::string twin;
        bool json = false, quiet = false, example = false, force = false;
    };
    auto o = std::make_shared<Opts>();
    c->add_option("calib", o->file, "calibration file (TOML)");
    c->add_option("-o,--output", o->out, "output folder (default: output.dir, else calibration/)");
    c->add_option("--set", o->sets,
                  "override a key of the calibration file, e.g. --set dem.max_evals=20")
        ->take_all();
    c->add_flag("--json", o->json,
                "print one JSON object (parameters, uncertainties, objective, evaluations)");
    c->add_flag("-q,--quiet", o->quiet, "no progress output");
    c->add_flag("--force", o->force,
                "run DEM columns above the work limits (grains, steps, free memory)");
    c->add_flag("--print-example", o->example, "print an example calibration file and exit");
    c->add_option("--twin", o->twin,
                  "instead of calibrating, run the model at known values (e.g.\n"
                  "mu_11=0.2,mu_22=0.6) on the run-out table's points and write\n"
                  "OUTPUT/twin_runout.csv: lab data to calibrate back (a twin experiment)");
    c->callback([&g, o] {
        apply_threads(g);
        if (o->example) {
            std::cout << example_calib;
            return;
        }
        if (o->file.empty())
            throw InputError(
                "calibrate: give a calibration file (pilelab calibrate --print-example "
                "shows one); see pilelab calibrate --help");
        g.exit_code = o->twin.empty()
                          ? run_calibration(o->file, o->sets, o->out, o->json, o->quiet, o->force)
                          : run_twin(o->file, o->sets, o->out, o->twin, o->quiet, o->force);
    });
}

} // namespace pilelab::apps

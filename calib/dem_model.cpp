// SPDX-License-Identifier: MIT
// DEM columns of a calibration, run through the cached case runner (calib/dem_model.h).
#include "calib/dem_model.h"

#include <cmath>
#include <cstdio>
#include <map>

namespace pilelab::calib {
namespace {

std::string num(double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}

std::string describe(const ModelColumn& c) {
    return "R_i = " + num(1000 * c.R_i_m) + " mm, H_i = " + num(1000 * c.H_i_m) +
           " mm, glass fraction " + num(c.fraction_1);
}

} // namespace

void DemModel::validate() const {
    if (base.grains.species.size() != 2)
        throw CalibrationError("model: the base configuration needs exactly two [[species]] (1 = "
                               "glass, 2 = sand), it has " +
                               std::to_string(base.grains.species.size()));
    if (!std::isnan(radius_m) && !(radius_m > 0 && radius_m < 1))
        throw CalibrationError("model.radius_m: must be \"lab\" or a radius in metres in (0, 1), "
                               "got " +
                               num(radius_m));
    if (seeds < 1 || seeds > 100)
        throw CalibrationError("model.seeds: must be in [1, 100], got " + std::to_string(seeds));
    if (runner.parallel < 0) throw CalibrationError("model.parallel: must be >= 0 (0 = all cores)");
    if (runner.threads_per_case < 1) throw CalibrationError("model.threads_per_case: must be >= 1");
    try {
        base.validate();
    } catch (const sim::SettingsError& e) {
        throw CalibrationError(std::string("model base configuration: ") + e.what());
    }
}

ModelColumn model_column(const DemModel& m, const DataPoint& p) {
    ModelColumn c;
    c.R_i_m = std::isnan(m.radius_m) ? p.R_i_m : m.radius_m;
    c.H_i_m = p.alpha * c.R_i_m;
    c.fraction_1 = p.fraction_1;
    return c;
}

sim::Settings column_settings(const sim::Settings& base, const ModelColumn& c, const ParamValues& v,
                              std::uint64_t seed) {
    sim::Settings s = base;
    apply_values(s, v);
    auto& sp = s.grains.species;
    sp[0].number_fraction = c.fraction_1;
    sp[1].number_fraction = 1.0 - c.fraction_1;
    if (c.fraction_1 >= 1.0 || c.fraction_1 <= 0.0) {
        // only one species present: make the absent one a copy of it (friction), so the
        // canonical settings depend on the parameters that act
        const std::size_t have = c.fraction_1 >= 1.0 ? 0 : 1;
        const std::size_t absent = 1 - have;
        sp[absent].mu = sp[have].mu;
        sp[absent].mu_base = sp[have].mu_base;
        sp[absent].density_kg_m3 = sp[have].density_kg_m3;
        auto& pairs = s.grains.friction_pairs;
        pairs.clear();
        s.grains.friction_rule = sim::FrictionRule::harmonic;
        sp[have].number_fraction = 1.0;
        sp[absent].number_fraction = 0.0;
    }
    s.column.radius_m = c.R_i_m;
    s.column.height_m = c.H_i_m;
    s.output.snapshot_interval_s = 0;
    s.seed = seed;
    return s;
}

DemPrediction predict_dem(const DemModel& m, const std::vector<ModelColumn>& cols,
                          const ParamValues& v,
                          const std::function<void(const RunnerProgress&)>& progress,
                          const std::function<bool()>& stop) {
    // unique columns (two lab points at the same alpha and mixture share their columns)
    std::vector<ModelColumn> uniq;
    std::vector<std::size_t> slot(cols.size());
    for (std::size_t i = 0; i < cols.size(); ++i) {
        std::size_t k = 0;
        while (k < uniq.size() && !(uniq[k] == cols[i])) ++k;
        if (k == uniq.size()) uniq.push_back(cols[i]);
        slot[i] = k;
    }
    std::vector<sim::Settings> cases;
    for (const auto& c : uniq)
        for (int k = 0; k < m.seeds; ++k)
            cases.push_back(column_settings(m.base, c, v, m.seed + static_cast<std::uint64_t>(k)));
    RunnerOptions o = m.runner;
    o.progress = progress;
    o.stop_requested = stop;
    const auto out = run_cases(cases, o);

    DemPrediction p;
    for (std::size_t j = 0; j < out.size(); ++j) {
        if (out[j].error == "interrupted") throw CalibrationInterrupted();
        if (!out[j].ok)
            throw CalibrationError("DEM column failed (" + describe(uniq[j / m.seeds]) + ", seed " +
                                   std::to_string(cases[j].seed) + "): " + out[j].error);
        (out[j].cached ? p.cached : p.computed) += 1;
    }
    std::vector<double> mean(uniq.size()), sd(uniq.size());
    std::vector<std::vector<double>> per(uniq.size());
    std::vector<sim::RunResult> first(uniq.size());
    for (std::size_t u = 0; u < uniq.size(); ++u) {
        double s = 0;
        for (int k = 0; k < m.seeds; ++k) {
            const auto& r = out[u * m.seeds + k].result;
            per[u].push_back(r.Rr);
            s += r.Rr;
            if (!r.halted)
                p.warnings.push_back("column " + describe(uniq[u]) + ", seed " +
                                     std::to_string(cases[u * m.seeds + k].seed) +
                                     " did not halt before time.t_end_s");
            if (r.max_overlap_over_d > 0.02)
                p.warnings.push_back("column " + describe(uniq[u]) + ": overlap " +
                                     num(100 * r.max_overlap_over_d) + " % of d");
        }
        mean[u] = s / m.seeds;
        double q = 0;
        for (double x : per[u]) q += (x - mean[u]) * (x - mean[u]);
        sd[u] = m.seeds > 1 ? std::sqrt(q / (m.seeds - 1)) : std::nan("");
        first[u] = out[u * m.seeds].result;
    }
    for (std::size_t i = 0; i < cols.size(); ++i) {
        p.Rr_mean.push_back(mean[slot[i]]);
        p.Rr_sd.push_back(sd[slot[i]]);
        p.Rr_seed.push_back(per[slot[i]]);
        p.first_seed.push_back(first[slot[i]]);
    }
    return p;
}

} // namespace pilelab::calib

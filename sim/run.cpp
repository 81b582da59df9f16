// SPDX-License-Identifier: MIT
#include "sim/run.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <omp.h>

#include "sim/time_step.h"

namespace pilelab::sim {

WorldState save_state(const World& w) {
    const Particles& p = w.particles();
    const std::size_t n = p.size();
    WorldState s;
    s.t = w.time();
    s.steps = w.step_count();
    s.tube = w.tube();
    w.lift_parameters(s.lifting, s.lift_rim0, s.lift_speed, s.lift_t0);
    s.stats = w.stats();
    s.omega2_bound = w.omega2_bound();
    s.mobile.resize(n);
    for (auto* a : {&s.x, &s.v, &s.w, &s.f, &s.tq, &s.inertia}) a->resize(n);
    s.q.resize(n);
    s.r.resize(n);
    s.m.resize(n);
    s.species.resize(n);
    s.shape.resize(n);
    for (std::uint32_t id = 0; id < n; ++id) {
        const std::uint32_t i = p.index_of_id[id];
        s.mobile[id] = i < p.n_mobile ? 1 : 0;
        s.x[id] = p.x[i];
        s.v[id] = p.v[i];
        s.w[id] = p.w[i];
        s.f[id] = p.f[i];
        s.tq[id] = p.tq[i];
        s.inertia[id] = p.inertia[i];
        s.q[id] = p.q[i];
        s.r[id] = p.r[i];
        s.m[id] = p.m[i];
        s.species[id] = p.species[i];
        s.shape[id] = p.shape[i];
    }
    s.contacts = w.contact_history();
    if (const PolyContacts* e = w.poly()) { // [poly]
        s.shapes = e->shared_shapes();
        s.feature_skin = e->params().feature_skin;
    }
    return s;
}

World restore_world(const WorldState& s, const Scenario& sc) {
    const std::size_t n = s.x.size();
    // a state from a file: every array of n grains, indices in range (data/ checks the file too)
    const std::size_t sizes[] = {s.mobile.size(), s.v.size(),       s.w.size(),    s.f.size(),
                                 s.tq.size(),     s.inertia.size(), s.q.size(),    s.r.size(),
                                 s.m.size(),      s.species.size(), s.shape.size()};
    for (std::size_t k : sizes)
        if (k != n) throw SettingsError("checkpoint", "per-grain arrays of different lengths");
    const std::size_t n_species = sc.settings.grains.species.size();
    for (std::size_t i = 0; i < n; ++i)
        if (s.species[i] >= n_species || (s.shape[i] >= 0 && !s.shapes))
            throw SettingsError("checkpoint",
                                "grain " + std::to_string(i) + ": species or shape out of range");
    if (s.contacts.values.size() != s.contacts.size() * history_width)
        throw SettingsError("checkpoint", "contact history of the wrong width");
    for (const auto& k : s.contacts.keys)
        if (k.id_a >= n || (k.id_b >= n && !is_wall_body(k.id_b)))
            throw SettingsError("checkpoint", "a contact names a grain id out of range");
    Particles p;
    p.resize(n);
    std::size_t out = 0;
    auto put = [&](std::uint32_t id) {
        p.x[out] = s.x[id];
        p.v[out] = s.v[id];
        p.w[out] = s.w[id];
        p.f[out] = s.f[id];
        p.tq[out] = s.tq[id];
        p.inertia[out] = s.inertia[id];
        p.inv_inertia[out] = s.mobile[id] ? Vec3(s.inertia[id].cwiseInverse()) : Vec3::Zero();
        p.q[out] = s.q[id];
        p.r[out] = s.r[id];
        p.m[out] = s.m[id];
        p.inv_m[out] = s.mobile[id] ? 1.0 / s.m[id] : 0.0;
        p.species[out] = s.species[id];
        p.shape[out] = s.shape[id];
        p.id[out] = id;
        ++out;
    };
    for (std::uint32_t id = 0; id < n; ++id)
        if (s.mobile[id]) put(id);
    p.n_mobile = out;
    for (std::uint32_t id = 0; id < n; ++id)
        if (!s.mobile[id]) put(id);
    World w(std::move(p), sc.contact, sc.plane_z, sc.skin, sc.keep_gap);
    w.set_sort_every(sc.settings.neighbor.sort_every);
    if (s.shapes) { // [poly]
        PolyParams pp;
        pp.feature_skin = sc.feature_skin;
        pp.refresh_fraction = sc.settings.neighbor.refresh_fraction;
        w.attach_polyhedra(std::make_unique<PolyContacts>(s.shapes, pp));
    }
    w.tube() = s.tube;
    if (s.lifting) w.set_tube_lift(s.lift_rim0, s.lift_speed, s.lift_t0);
    w.set_time(s.t);
    w.set_step_count(s.steps);
    w.restore_contacts(s.contacts, s.stats);
    w.set_omega2_bound(s.omega2_bound);
    return w;
}

RunState begin_run(const World& w, const Scenario& sc) {
    RunState st;
    st.H_i = column_height(w, sc.z_ref);
    // [poly] a Voronoi column's H_i is its carving height (cells with centroid in 0 < z < H_i):
    // the jagged top pokes out by up to ~1 cell, which the highest point would count
    if (w.poly()) st.H_i = sc.settings.column.height_m;
    st.phi_i = solid_fraction(w, sc.settings.column.radius_m, st.H_i);
    return st;
}

RunResult run_column(const Settings& s, const Packing* given, const RunControl& ctl, RunSink* sink,
                     RunStatus* status) {
    PrepControl prep;
    prep.stop_requested = ctl.stop_requested;
    PreparedColumn c = prepare_column(s, given, prep);
    const Scenario& sc = c.sc;
    World& w = c.world;
    release_tube(w, sc);
    if (ctl.on_release) ctl.on_release(c);
    RunState st = begin_run(w, sc);
    RunSink none;
    RunResult r;
    const RunStatus rs = run_collapse(w, sc, st, ctl, sink ? *sink : none, &r);
    if (status) *status = rs;
    return r;
}

double expected_end_time(const RunState& st, const Settings& s, double t, bool halted) {
    const double t_end = s.time.t_end_s;
    if (halted) return std::min(st.t_f + s.time.halt_extra_s, t_end);
    const auto& se = st.series;
    if (se.size() < 8 || st.e_max <= 0 || se.back().t <= st.t_max ||
        se.back().ke_mean >= 0.5 * st.e_max)
        return t_end;
    double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (std::size_t k = se.size(); k-- > 0;) {
        const Observation& o = se[k];
        if (o.t <= st.t_max || o.t < se.back().t - 0.05 || o.ke_mean <= 0) break;
        const double y = std::log(o.ke_mean);
        n += 1;
        sx += o.t;
        sy += y;
        sxx += o.t * o.t;
        sxy += o.t * y;
    }
    const double den = n * sxx - sx * sx;
    if (n < 4 || den <= 0) return t_end;
    const double slope = (n * sxy - sx * sy) / den; // 1/s
    if (!(slope < 0)) return t_end;
    const double y_now = (sy + slope * (n * t - sx)) / n; // the trend line at t
    const double t_halt = t + (std::log(s.time.halt_ke_fraction * st.e_max) - y_now) / slope;
    return std::clamp(t_halt + s.time.halt_extra_s, t, t_end);
}

double front_halt_time(const std::vector<Observation>& series, double tol) {
    if (series.empty()) return std::numeric_limits<double>::quiet_NaN();
    const double fin = series.back().r_front;
    std::size_t k = series.size();
    while (k > 0 && std::abs(series[k - 1].r_front - fin) <= tol) --k;
    return k < series.size() ? series[k].t : series.back().t;
}

namespace {

Snapshot make_snapshot(const World& w, std::uint32_t index, std::vector<Vec3>& x,
                       std::vector<Quat>& q, std::vector<Vec3>& v, std::vector<Vec3>& om) {
    const Particles& p = w.particles();
    x.clear();
    q.clear();
    v.clear();
    om.clear();
    for (std::uint32_t id = 0; id < p.size(); ++id) {
        const std::uint32_t i = p.index_of_id[id];
        if (i >= p.n_mobile) continue;
        x.push_back(p.x[i]);
        q.push_back(p.q[i]);
        v.push_back(p.v[i]);
        om.push_back(p.w[i]);
    }
    Snapshot s;
    s.index = index;
    s.t = w.time();
    s.x = &x;
    s.q = &q;
    s.v = &v;
    s.w = &om;
    return s;
}

/// The failure report of a world whose last step left non-finite values (StepStats::non_finite).
RunFailure non_finite_failure(const World& w) {
    const Particles& p = w.particles();
    RunFailure f;
    f.step = w.step_count();
    f.t = w.time();
    const char* what = "state";
    for (std::uint32_t id = 0; id < p.size(); ++id) {
        const std::uint32_t i = p.index_of_id[id];
        const char* bad = !p.x[i].allFinite()            ? "position"
                          : !p.v[i].allFinite()          ? "velocity"
                          : !p.f[i].allFinite()          ? "force"
                          : !p.tq[i].allFinite()         ? "torque"
                          : !p.w[i].allFinite()          ? "angular velocity"
                          : !p.q[i].coeffs().allFinite() ? "orientation"
                                                         : nullptr;
        if (bad) {
            f.grain = id;
            what = bad;
            break;
        }
    }
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "the run blew up: the %s of grain %u is not finite at step %llu (t = %.6g s); "
                  "the last checkpoint is the last finite state (a smaller time.dt_s or a "
                  "stiffer contact.kn_N_m may help)",
                  what, f.grain, static_cast<unsigned long long>(f.step), f.t);
    f.what = buf;
    return f;
}

} // namespace

RunStatus run_collapse(World& w, const Scenario& sc, RunState& st, const RunControl& ctl,
                       RunSink& sink, RunResult* result) {
    const Settings& s = sc.settings;
    const double dt = w.dt();
    const double R_i = s.column.radius_m;
    const double d = sc.grains.d_mean;
    // fixed step: observations every obs_every steps, snapshots every snap_every steps.
    // adaptive step (sim/time_step.h): the k-th observation at t = k observe_interval_s, a
    // snapshot at every snap_every-th observation, and the step before one is cut to land on it
    const bool adaptive = sc.adaptive_dt;
    AdaptiveStep stepper{
        .dt_max = dt, .fraction = sc.dt_fraction, .level = st.dt_level, .hold = st.dt_hold};
    const double obs_dt = s.output.observe_interval_s;
    const auto obs_every =
        adaptive
            ? 1
            : std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(obs_dt / dt)));
    const double snap_unit = adaptive ? obs_dt : dt;
    const std::uint64_t snap_every =
        s.output.snapshot_interval_s > 0
            ? std::max<std::uint64_t>(obs_every, static_cast<std::uint64_t>(std::llround(
                                                     s.output.snapshot_interval_s / snap_unit)))
            : 0;
    const auto step_end = static_cast<std::uint64_t>(std::llround(s.time.t_end_s / dt));
    // the step now (s): the adaptive ladder's current rung, or the fixed step
    auto step_now = [&] { return adaptive ? stepper.rung(stepper.level) : dt; };

    ObserverConfig oc;
    oc.R_i = R_i;
    oc.z_ref = sc.z_ref;
    oc.cluster_gap = sc.keep_gap;
    oc.axis_radius = std::max(0.2 * R_i, d);
    oc.n_species = static_cast<int>(s.grains.species.size());
    Observer observer(oc);
    std::vector<Vec3> sx, sv, sw;
    std::vector<Quat> sq;

    // sphero-polyhedra: an overlap that reaches the sum of two sphero-radii means the cores
    // interpenetrate; past it a vertex can cross a face, the springs weaken again and grains
    // pass through each other. Such a run is a failure, not a result (5 % spare).
    double core_overlap = std::numeric_limits<double>::infinity();
    if (const PolyContacts* pc = w.poly()) {
        double rs = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < pc->shapes().size(); ++k)
            rs = std::min(rs, pc->shapes()[k].sphero_radius);
        core_overlap = 0.95 * 2.0 * rs;
    }
    auto record = [&](const Observation& o) {
        if (o.max_overlap >= core_overlap) {
            RunFailure f;
            f.step = w.step_count();
            f.t = o.t;
            char buf[480];
            std::snprintf(buf, sizeof buf,
                          "grains interpenetrate by t = %.6g s (an overlap of "
                          "%.3g mm reached the two sphero-radii, %.3g mm, where the contact "
                          "geometry ends); the time step %.3g s is too large for contacts of many "
                          "feature springs or K_n too soft: raise time.dt_multiplicity (dt = t_c / "
                          "(20 sqrt(N))), set time.dt_rule = \"adaptive\" or raise contact.kn_N_m",
                          o.t, 1e3 * o.max_overlap, 1e3 * core_overlap / 0.95, step_now());
            f.what = buf;
            sink.fail(f);
            throw RunFailed(f);
        }
        st.series.push_back(o);
        st.series.back().dt = step_now();
        st.series.back().dt_over_limit = 0.5 * step_now() * std::sqrt(w.omega2_bound());
        st.max_overlap = std::max(st.max_overlap, o.max_overlap);
        st.max_wall_overlap = std::max(st.max_wall_overlap, o.max_wall_overlap);
        st.max_springs = std::max(st.max_springs, o.max_springs);
        st.max_wall_springs = std::max(st.max_wall_springs, o.max_wall_springs);
        if (o.ke_mean > st.e_max) {
            st.e_max = o.ke_mean;
            st.t_max = o.t;
            st.t_f_set = false;
        } else if (!st.t_f_set && o.t > st.t_max &&
                   o.ke_mean < s.time.halt_ke_fraction * st.e_max) {
            st.t_f = o.t;
            st.t_f_set = true;
        }
        sink.observe(st.series.back());
    };

    if (st.series.empty()) { // fresh start at the release
        w.reset_stats();
        w.prime();
        if (w.stats().non_finite) {
            const RunFailure f = non_finite_failure(w);
            sink.fail(f);
            throw RunFailed(f);
        }
        if (adaptive) stepper.settle(w.omega2_bound());
        record(observer.observe(w));
        sink.snapshot(make_snapshot(w, st.snapshots++, sx, sq, sv, sw));
        st.next_observe = adaptive ? 1 : w.step_count() + obs_every;
        st.next_snapshot = snap_every ? (adaptive ? snap_every : w.step_count() + snap_every) : 0;
    }

    const double wall0 = omp_get_wtime();
    const double wall_before = st.wall_s;
    const double t0 = w.time();
    double last_ckpt = wall0, last_progress = 0;
    w.reset_stage_times();
    const std::uint64_t builds0 = w.neighbors().builds();
    bool done = false, observed_last = true, snap_last = true;
    auto halting = [&] { return s.time.stop_when_halted && st.t_f_set; };
    // a state that had already reached its end (the final checkpoint of a run killed before its
    // file was renamed) finishes at once instead of running on to the next observation
    if (halting() && w.time() >= st.t_f + s.time.halt_extra_s - 0.5 * step_now()) done = true;
    auto save = [&] {
        st.dt_level = stepper.level;
        st.dt_hold = stepper.hold;
        st.world = save_state(w);
    };

    while (!done && (adaptive ? w.time() < s.time.t_end_s : w.step_count() < step_end)) {
        if (ctl.stop_requested && ctl.stop_requested()) {
            st.wall_s = wall_before + (omp_get_wtime() - wall0);
            save();
            sink.checkpoint(st);
            return RunStatus::interrupted;
        }
        bool observe_now = false, snap_now = false;
        if (adaptive) { // the ladder's step, cut to land on the next observation or t_end
            const double t_obs = static_cast<double>(st.next_observe) * obs_dt;
            const double t_event = std::min(t_obs, s.time.t_end_s);
            double h = stepper.next(w.omega2_bound());
            const bool land = t_event - w.time() <= h;
            if (land) h = t_event - w.time();
            w.set_dt(h);
            w.step();
            if (land) {
                w.set_time(t_event); // the grid's time, not a sum of steps
                observe_now = t_event == t_obs;
                snap_now = observe_now && snap_every && st.next_observe == st.next_snapshot;
            }
        } else {
            w.step();
            observe_now = w.step_count() == st.next_observe;
            snap_now = snap_every && w.step_count() == st.next_snapshot;
        }
        if (w.stats().non_finite) {
            const RunFailure f = non_finite_failure(w);
            sink.fail(f);
            throw RunFailed(f);
        }
        const std::uint64_t k = w.step_count();
        observed_last = snap_last = false;
        if (observe_now) {
            record(observer.observe(w));
            st.next_observe += obs_every;
            observed_last = true;
            if (halting() && w.time() >= st.t_f + s.time.halt_extra_s - 0.5 * step_now())
                done = true;
        }
        if (snap_now) {
            sink.snapshot(make_snapshot(w, st.snapshots++, sx, sq, sv, sw));
            st.next_snapshot += snap_every;
            snap_last = true;
        }
        if (observed_last && !done) {
            const double now = omp_get_wtime();
            if (now - last_ckpt >= ctl.checkpoint_interval_wall_s) {
                st.wall_s = wall_before + (now - wall0);
                save();
                sink.checkpoint(st);
                last_ckpt = omp_get_wtime();
            }
        }
        if ((k & 63) == 0 || done) {
            const double now = omp_get_wtime();
            if (ctl.progress && (now - last_progress >= 0.25 || done)) {
                last_progress = now;
                RunProgress pr;
                pr.t = w.time();
                pr.t_end = s.time.t_end_s;
                pr.wall_s = wall_before + (now - wall0);
                const double t_goal = expected_end_time(st, s, w.time(), halting());
                pr.eta_to_end = t_goal >= s.time.t_end_s;
                const double rate = (w.time() - t0) / std::max(now - wall0, 1e-9);
                pr.eta_s = rate > 0 ? std::max(t_goal - w.time(), 0.0) / rate : 0.0;
                pr.fraction = std::clamp(w.time() / t_goal, 0.0, 1.0);
                pr.ke_mean = st.series.back().ke_mean;
                pr.r_front = st.series.back().r_front;
                pr.halting = halting();
                ctl.progress(pr);
            }
        }
    }
    if (!observed_last) record(observer.observe(w));
    if (!snap_last) sink.snapshot(make_snapshot(w, st.snapshots++, sx, sq, sv, sw));
    st.wall_s = wall_before + (omp_get_wtime() - wall0);
    save();

    RunResult r;
    const Observation& last = st.series.back();
    r.n_grains = w.particles().n_mobile;
    r.n_fixed = w.particles().size() - w.particles().n_mobile;
    r.R_i = R_i;
    r.H_i = st.H_i;
    r.alpha = st.H_i / R_i;
    r.phi_i = st.phi_i;
    r.d_mean = d;
    r.R_inf = last.r_front;
    r.radii_8 = last.radii;
    r.R99 = last.r99;
    r.R_cluster = last.r_cluster;
    r.H_inf = last.h_axis;
    r.Rr = (r.R_inf - R_i) / R_i;
    r.E_max = st.e_max;
    r.t_max = st.t_max;
    r.t_f = st.t_f_set ? st.t_f : std::numeric_limits<double>::quiet_NaN();
    r.t_f_front = front_halt_time(st.series, 0.5 * d);
    const double tscale = std::sqrt(R_i / g_earth);
    r.T_max = r.t_max / tscale;
    r.T_f = r.t_f / tscale;
    r.V_cone = pi / 3.0 * r.R_inf * r.R_inf * r.H_inf;
    r.V_init = pi * R_i * R_i * r.H_i;
    r.halted = st.t_f_set;
    r.max_overlap_over_d = st.max_overlap / d;
    r.max_wall_overlap_over_d = st.max_wall_overlap / d;
    r.max_springs = st.max_springs; // [poly]
    r.max_wall_springs = st.max_wall_springs;
    r.springs_per_contact =
        last.contacts ? static_cast<double>(last.springs) / static_cast<double>(last.contacts) : 0;
    r.t_c = sc.t_c;
    r.adaptive_dt = adaptive;
    r.dt = adaptive && w.step_count() > 0 ? w.time() / static_cast<double>(w.step_count()) : dt;
    if (w.poly()) {
        // a vertex spring on a wall has m_e = m (twice the pair's), hence sqrt(2) longer t_c
        const double n_pair = std::max<double>(st.max_springs, 1.0);
        const double n_wall = std::max<double>(st.max_wall_springs, 1.0) / 2.0;
        r.dt_over_tc_worst = r.dt / (sc.t_c / std::sqrt(std::max(n_pair, n_wall)));
    } else {
        r.dt_over_tc_worst = dt / sc.t_c;
    }
    r.kn = sc.contact.kn;
    r.steps = w.step_count();
    r.t_end = w.time();
    r.wall_s = st.wall_s;
    r.contact_fraction = last.contact_fraction;
    r.neighbor_builds = w.neighbors().builds() - builds0;
    r.stage_times = w.stage_times();
    r.threads = omp_get_max_threads();
    sink.checkpoint(st);
    sink.finish(r);
    if (result) *result = r;
    return RunStatus::finished;
}

} // namespace pilelab::sim

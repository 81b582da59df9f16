// SPDX-License-Identifier: MIT
#include "sim/scenario.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <omp.h>

#include "sim/poly_contacts.h"
#include "sim/random.h"

namespace pilelab::sim {

double auto_kn(double density, double height, double d_mean) {
    return 2000.0 * density * g_earth * height * d_mean;
}

double auto_kn_poly(double density, double height, double d) {
    return poly_kn_kappa * density * g_earth * height * d;
}

double default_base_half_width(double R_i, double H_i) {
    return R_i * (2.0 + 2.5 * std::sqrt(std::max(H_i / R_i, 0.0)));
}

Scenario resolve_scenario(const Settings& s, const GrainStats& g) {
    s.validate();
    Scenario sc;
    sc.settings = s;
    sc.grains = g;
    const auto& sp = s.grains.species;
    double rho_max = 0, rho_min = 1e300;
    for (const auto& x : sp)
        if (x.number_fraction > 0) {
            rho_max = std::max(rho_max, x.density_kg_m3);
            rho_min = std::min(rho_min, x.density_kg_m3);
        }
    ContactParams& c = sc.contact;
    const bool poly = s.grains.shape == GrainShape::voronoi; // [poly]
    if (std::isnan(s.contact.kn_N_m) && poly) {
        c.kn = auto_kn_poly(rho_max, g.height, g.d_mean);
        std::ostringstream os;
        os << "auto (per feature spring): K_n = " << poly_kn_kappa
           << " rho g H_i d = " << poly_kn_kappa << " * " << rho_max << " * " << g_earth << " * "
           << g.height << " * " << g.d_mean;
        sc.kn_rule = os.str();
    } else if (std::isnan(s.contact.kn_N_m)) {
        c.kn = auto_kn(rho_max, g.height, g.d_mean);
        std::ostringstream os;
        os << "auto: K_n = 2000 rho g H_i d = 2000 * " << rho_max << " * " << g_earth << " * "
           << g.height << " * " << g.d_mean;
        sc.kn_rule = os.str();
    } else {
        c.kn = s.contact.kn_N_m;
        sc.kn_rule = "given (contact.kn_N_m)";
    }
    const double kt_ratio = std::isnan(s.contact.kt_over_kn)
                                ? (s.grains.shape == GrainShape::sphere ? 2.0 / 7.0 : 0.5)
                                : s.contact.kt_over_kn;
    c.kt = kt_ratio * c.kn;
    c.zeta = damping_ratio(s.contact.restitution);
    c.damping = s.contact.damping;
    if (c.damping == DampingModel::gamma) {
        c.gamma_n = s.contact.gamma_n_per_s;
        c.gamma_t = s.contact.gamma_t_per_s;
        c.wall_gamma_n = s.contact.wall_gamma_n_per_s;
        c.wall_gamma_t = s.contact.wall_gamma_t_per_s;
    }
    c.lever_full_radius = s.contact.lever_arm_full_radius;
    c.rolling = s.contact.rolling;
    c.mu_roll = s.contact.mu_roll;
    c.friction = make_friction_table(s.grains, s.tube.mu);

    // lightest grain: a sphere of the smallest diameter and density (polyhedra: set by builder)
    sc.m_min = std::isnan(g.m_min) ? rho_min * pi / 6.0 * g.d_min * g.d_min * g.d_min : g.m_min;
    sc.t_c = contact_time(c.kn, 0.5 * sc.m_min);
    // [poly] N coincident feature springs act as one spring N K_n: t_c(N) = t_c / sqrt(N)
    sc.dt_multiplicity = poly ? (std::isnan(s.time.dt_multiplicity) ? default_dt_multiplicity
                                                                    : s.time.dt_multiplicity)
                              : 1.0;
    const double t_c_n = sc.t_c / std::sqrt(sc.dt_multiplicity);
    sc.dt_max = t_c_n / 5.0;
    sc.adaptive_dt = s.time.dt_rule == DtRule::adaptive;
    if (sc.adaptive_dt) {
        // the step follows the contacts; dt_s and dt_multiplicity belong to the fixed rule
        if (!poly)
            throw SettingsError("time.dt_rule", "adaptive is a rule of Voronoi grains "
                                                "(grains.shape = \"voronoi\"); spheres use "
                                                "the fixed step t_c/20 (remove the key)");
        if (!std::isnan(s.time.dt_s))
            throw SettingsError("time.dt_s", "time.dt_rule = \"adaptive\" sizes each step "
                                             "itself: remove time.dt_s, or set time.dt_rule = "
                                             "\"fixed\" to keep a fixed step");
        if (!std::isnan(s.time.dt_multiplicity))
            throw SettingsError("time.dt_multiplicity",
                                "belongs to time.dt_rule = \"fixed\"; the adaptive step sizes "
                                "itself on the springs that touch (remove the key)");
        sc.dt_fraction = adaptive_dt_fraction;
        c.dt = sc.t_c / 20.0; // the longest step: one spring of the lightest pair
    } else if (std::isnan(s.time.dt_s)) {
        c.dt = t_c_n / 20.0;
    } else {
        if (s.time.dt_s > sc.dt_max) {
            std::ostringstream os;
            os << "dt = " << s.time.dt_s << " s does not resolve the contacts: the lightest pair "
               << "(" << (poly ? "m" : "d") << " = " << (poly ? sc.m_min : g.d_min)
               << (poly ? " kg" : " m") << ") has t_c = pi/sqrt(K_n/m_e) = " << sc.t_c
               << " s with K_n = " << c.kn << " N/m";
            if (poly)
                os << " per spring, t_c/sqrt(N) = " << t_c_n << " s for N = " << sc.dt_multiplicity
                   << " coincident springs (time.dt_multiplicity); the largest allowed dt is "
                      "t_c/(5 sqrt(N)) = "
                   << sc.dt_max << " s (default t_c/(20 sqrt(N)) = " << t_c_n / 20 << " s)";
            else
                os << "; the largest allowed dt is t_c/5 = " << sc.dt_max
                   << " s (default t_c/20 = " << sc.t_c / 20 << " s)";
            throw SettingsError("time.dt_s", os.str());
        }
        c.dt = s.time.dt_s;
    }
    sc.plane_z = 0.0;
    sc.z_ref = g.z_ref;
    sc.skin = s.neighbor.skin_over_d * g.d_mean;
    sc.keep_gap = 0.02 * g.d_mean;
    sc.feature_skin = poly ? s.neighbor.feature_skin_over_d * g.d_mean : 0.0; // [poly]
    sc.base_half_width = std::isnan(s.base.half_width_m)
                             ? default_base_half_width(s.column.radius_m, g.height)
                             : s.base.half_width_m;
    return sc;
}

WorkEstimate estimate_work(const Settings& s) {
    s.validate();
    WorkEstimate e;
    const double R = s.column.radius_m, H = s.column.height_m, d = s.grains.diameter_m;
    const double p = s.grains.polydispersity;
    const bool poly = s.grains.shape == GrainShape::voronoi;
    if (s.column.packing == PackingSource::file) {
        e.known = false;
        return e;
    }
    if (poly) { // one cell per d^3 in the carved cylinder, phi of them kept
        e.grains = pi * R * R * H / (d * d * d) * s.column.solid_fraction;
    } else { // as build_sphere_column inserts: ~1.12 H at a solid fraction of 0.6
        const double v_mean = pi / 6.0 * d * d * d * (1 + p * p);
        e.grains = 1.12 * 0.6 * pi * R * R * H / v_mean;
        if (s.base.kind == BaseKind::rough) {
            const double L = std::isnan(s.base.half_width_m) ? default_base_half_width(R, H)
                                                             : s.base.half_width_m;
            e.fixed = s.base.coverage * 4 * L * L / (pi * 0.25 * d * d);
        }
    }
    // the time step of the resolved scenario (Voronoi: a sphere of the cell size as the
    // lightest grain, which the builder's smallest cells undercut: an estimate)
    GrainStats g = pour_stats(s);
    const Scenario sc = resolve_scenario(s, g);
    e.steps = s.time.t_end_s / sc.contact.dt;
    e.bytes =
        bytes_program + (e.grains + e.fixed) * (poly ? bytes_per_polyhedron : bytes_per_sphere);
    return e;
}

Packing make_rough_base(double half_width, double coverage, double d_min, double d_max,
                        double plane_z, std::uint64_t seed) {
    Rng rng(seed);
    Packing pk;
    const double L = half_width;
    const double cell = d_max;
    const auto nc = static_cast<std::int64_t>(std::ceil(2 * L / cell)) + 1;
    std::vector<std::vector<std::uint32_t>> grid(static_cast<std::size_t>(nc * nc));
    const double target = coverage * 4 * L * L;
    double covered = 0;
    const double d_mean = 0.5 * (d_min + d_max);
    const auto max_tries =
        static_cast<std::uint64_t>(200.0 * target / (pi * 0.25 * d_mean * d_mean)) + 1000;
    for (std::uint64_t tries = 0; covered < target && tries < max_tries; ++tries) {
        const double r = 0.5 * rng.uniform(d_min, d_max);
        const double x = rng.uniform(-L + r, L - r), y = rng.uniform(-L + r, L - r);
        const auto ci = static_cast<std::int64_t>((x + L) / cell);
        const auto cj = static_cast<std::int64_t>((y + L) / cell);
        bool ok = true;
        for (std::int64_t a = std::max<std::int64_t>(ci - 1, 0);
             ok && a <= std::min(ci + 1, nc - 1); ++a)
            for (std::int64_t b = std::max<std::int64_t>(cj - 1, 0);
                 ok && b <= std::min(cj + 1, nc - 1); ++b)
                for (std::uint32_t k : grid[static_cast<std::size_t>(a * nc + b)]) {
                    const double dx = pk.x[k].x() - x, dy = pk.x[k].y() - y;
                    const double s = pk.r[k] + r + 1e-6;
                    if (dx * dx + dy * dy < s * s) {
                        ok = false;
                        break;
                    }
                }
        if (!ok) continue;
        grid[static_cast<std::size_t>(ci * nc + cj)].push_back(
            static_cast<std::uint32_t>(pk.x.size()));
        pk.x.emplace_back(x, y, plane_z + r);
        pk.r.push_back(r);
        pk.fixed.push_back(1);
        pk.species.push_back(0);
        covered += pi * r * r;
    }
    pk.source = "rough base (random sequential addition)";
    return pk;
}

namespace {

/// Species index for each of n grains: exact counts by largest remainder, shuffled.
std::vector<int> assign_species(std::size_t n, const std::vector<SpeciesSettings>& sp, Rng& rng) {
    double total = 0;
    for (const auto& s : sp) total += s.number_fraction;
    std::vector<std::size_t> count(sp.size());
    std::vector<std::pair<double, std::size_t>> rem;
    std::size_t used = 0;
    for (std::size_t k = 0; k < sp.size(); ++k) {
        const double want = static_cast<double>(n) * sp[k].number_fraction / total;
        count[k] = static_cast<std::size_t>(std::floor(want));
        used += count[k];
        rem.emplace_back(-(want - std::floor(want)), k);
    }
    std::stable_sort(rem.begin(), rem.end());
    for (std::size_t k = 0; used < n; ++k, ++used) ++count[rem[k % rem.size()].second];
    std::vector<int> out;
    out.reserve(n);
    for (std::size_t k = 0; k < sp.size(); ++k)
        out.insert(out.end(), count[k], static_cast<int>(k));
    rng.shuffle(out);
    return out;
}

double rms_speed(const World& w) {
    const auto& p = w.particles();
    double s = 0;
    for (std::size_t i = 0; i < p.n_mobile; ++i) s += p.v[i].squaredNorm();
    return p.n_mobile ? std::sqrt(s / static_cast<double>(p.n_mobile)) : 0.0;
}

/// Steps until the rms speed is below `target` (checked every 500 steps of the stage, after
/// t_min). Resumable at any step: the stage's start and step count live in `st`.
void settle(World& w, double target, double t_min, std::uint64_t min_steps, double t_max,
            const std::string& stage, const PrepControl& ctl, FillState& st) {
    using clock = std::chrono::steady_clock;
    auto last_ckpt = clock::now();
    const bool can_stop = static_cast<bool>(ctl.stop_requested);
    if (ctl.checkpoint && st.stage_steps == 0) ctl.checkpoint(w, st); // the stage's start
    // a stop asked for while that was written: the stage's start is saved, stop now (a step and
    // a second checkpoint of a column of millions of grains took ten seconds more)
    if (can_stop && ctl.stop_requested()) throw Interrupted();
    for (;;) {
        w.step();
        ++st.stage_steps;
        // every step: a step of a column of millions of grains takes seconds
        if (can_stop && ctl.stop_requested()) {
            if (ctl.checkpoint) ctl.checkpoint(w, st);
            throw Interrupted();
        }
        if (st.stage_steps % 500 != 0) continue;
        const double v = rms_speed(w);
        const double t = w.time() - st.stage_t0;
        if (ctl.progress) ctl.progress({stage, t, v, target, w.particles().n_mobile});
        if (t >= t_min && st.stage_steps >= min_steps && v < target) break;
        if (t > t_max) {
            std::ostringstream os;
            os << "the column did not settle: rms speed " << v << " m/s after " << t_max << " s of "
               << stage << " (target " << target << " m/s)";
            throw SettingsError("column.settle_speed_m_s", os.str());
        }
        if (ctl.checkpoint && std::chrono::duration<double>(clock::now() - last_ckpt).count() >=
                                  ctl.checkpoint_interval_wall_s) {
            ctl.checkpoint(w, st);
            last_ckpt = clock::now();
        }
    }
    st.report.sim_time += w.time() - st.stage_t0;
    st.report.steps += st.stage_steps;
}

/// column.pour_mu, if set, for every contact while the column is poured and settled.
void set_pour_friction(World& w, const Scenario& sc) {
    const double mu = sc.settings.column.pour_mu;
    if (std::isnan(mu)) return;
    FrictionTable f = sc.contact.friction;
    for (auto& row : f.mu) row.fill(mu);
    f.mu_base.fill(mu);
    w.set_friction(f);
}

/// The fill from `st` on: the settling stages, the trim, the report; friction as in the run.
World settle_column(const Scenario& sc, World w, FillState st, const PrepControl& ctl,
                    FillReport* report) {
    const Settings& s = sc.settings;
    const double R = s.column.radius_m, H = s.column.height_m;
    const double target = s.column.settle_speed_m_s;
    set_pour_friction(w, sc); // (again, after a restore)
    if (st.stage == 0) {
        settle(w, 2 * target, st.t_fall, 0, 10.0 + 5 * st.t_fall, "settling", ctl, st);
        w.remove_mobile_if([&](std::size_t i) { return w.particles().x[i].z() > sc.z_ref + H; });
        st.stage = 1;
        st.stage_t0 = w.time();
        st.stage_steps = 0;
    }
    if (st.stage == 1) settle(w, target, 0.0, 2500, 10.0, "settling after trim", ctl, st);
    FillReport rep = st.report; // stage 2: a settled packing, kept as it was
    rep.grains = w.particles().n_mobile;
    rep.fixed = w.particles().size() - w.particles().n_mobile;
    rep.H_i = column_height(w, sc.z_ref);
    rep.phi_i = solid_fraction(w, R, rep.H_i);
    if (report) *report = rep;
    if (!std::isnan(s.column.pour_mu)) w.set_friction(sc.contact.friction); // the collapse's
    w.set_time(0.0);
    w.set_step_count(0);
    return w;
}

} // namespace

World make_world(const Scenario& sc, const Packing& pk) {
    const Settings& s = sc.settings;
    Rng rng(mix_seed(s.seed, 0x5bec1e5ULL));
    std::vector<std::size_t> mobile, fixed;
    if (pk.r.size() != pk.x.size() || pk.fixed.size() != pk.x.size() ||
        pk.species.size() != pk.x.size())
        throw SettingsError("column.file", "the packing's arrays differ in length");
    const int n_species = static_cast<int>(s.grains.species.size());
    for (std::size_t k = 0; k < pk.x.size(); ++k) { // a packing file is input: checked here
        if (!(std::isfinite(pk.r[k]) && pk.r[k] > 0) || !all_finite(pk.x[k]))
            throw SettingsError("column.file", s.column.file + ": grain " + std::to_string(k) +
                                                   " has a radius or position "
                                                   "that is not a finite (positive) number");
        if (pk.species[k] >= n_species)
            throw SettingsError("column.file", s.column.file + ": grain " + std::to_string(k) +
                                                   " has species index " +
                                                   std::to_string(pk.species[k]) +
                                                   " (0-based), the configuration has " +
                                                   std::to_string(n_species) + " species");
        (pk.fixed[k] ? fixed : mobile).push_back(k);
    }
    std::vector<int> assigned = assign_species(mobile.size(), s.grains.species, rng);
    Particles p;
    p.resize(pk.x.size());
    p.n_mobile = mobile.size();
    std::size_t out = 0;
    auto put = [&](std::size_t k, int species) {
        const double r = pk.r[k];
        const double rho = s.grains.species[static_cast<std::size_t>(species)].density_kg_m3;
        const double m = rho * 4.0 / 3.0 * pi * r * r * r;
        const double I = 0.4 * m * r * r;
        p.x[out] = pk.x[k];
        p.r[out] = r;
        p.m[out] = m;
        p.inv_m[out] = 1.0 / m;
        p.inertia[out] = Vec3::Constant(I);
        p.inv_inertia[out] = Vec3::Constant(1.0 / I);
        p.species[out] = static_cast<std::uint8_t>(species);
        p.id[out] = static_cast<std::uint32_t>(k);
        ++out;
    };
    for (std::size_t a = 0; a < mobile.size(); ++a) {
        const int given = pk.species[mobile[a]];
        put(mobile[a], given >= 0 ? given : assigned[a]);
    }
    for (std::size_t k : fixed) put(k, std::max(pk.species[k], 0));
    World w(std::move(p), sc.contact, sc.plane_z, sc.skin, sc.keep_gap);
    w.set_sort_every(s.neighbor.sort_every);
    w.tube().active = true;
    w.tube().radius = s.column.radius_m;
    w.tube().rim_z = sc.plane_z - 1.0;
    return w;
}

World build_sphere_column(const Scenario& sc, const PrepControl& ctl, FillReport* report) {
    const Settings& s = sc.settings;
    const double R = s.column.radius_m, H = s.column.height_m;
    const double d = s.grains.diameter_m, p = s.grains.polydispersity;
    const double d_min = d * (1 - p), d_max = d * (1 + p);
    Packing pk;
    double z_top_base = sc.plane_z;
    if (s.base.kind == BaseKind::rough) {
        pk = make_rough_base(sc.base_half_width, s.base.coverage, d_min, d_max, sc.plane_z,
                             mix_seed(s.seed, 0xba5eULL));
        for (std::size_t k = 0; k < pk.x.size(); ++k)
            z_top_base = std::max(z_top_base, pk.x[k].z() + pk.r[k]);
    }
    const double z_ref = sc.z_ref;
    auto stop = [&] {
        if (ctl.stop_requested && ctl.stop_requested()) throw Interrupted();
    };
    stop();
    // lattice insertion inside the tube, enough grains for ~1.12 H at a solid fraction of 0.6
    Rng rng(mix_seed(s.seed, 0xf111ULL));
    const double v_mean = pi / 6.0 * d * d * d * (1 + p * p);
    const auto n_target = static_cast<std::size_t>(std::ceil(1.12 * 0.6 * pi * R * R * H / v_mean));
    const double a = 1.07 * d_max;
    const double r_in = R - 0.55 * d_max;
    const auto nl = static_cast<int>(std::floor(r_in / a));
    std::size_t inserted = 0;
    for (int iz = 0; inserted < n_target; ++iz) {
        const double z = z_top_base + 0.55 * d_max + iz * a;
        for (int ix = -nl; ix <= nl; ++ix)
            for (int iy = -nl; iy <= nl; ++iy) {
                const double x = ix * a + rng.uniform(-0.025, 0.025) * d;
                const double y = iy * a + rng.uniform(-0.025, 0.025) * d;
                if (std::hypot(ix * a, iy * a) >= r_in) continue;
                pk.x.emplace_back(x, y, z);
                pk.r.push_back(0.5 * rng.uniform(d_min, d_max));
                pk.fixed.push_back(0);
                pk.species.push_back(-1);
                ++inserted;
            }
        if (iz > 100000) throw SettingsError("column.radius_m", "no lattice site fits the tube");
        if (iz % 64 == 0) stop();
    }
    pk.source = "pour: lattice insertion and settling in the tube";
    stop();
    World w = make_world(sc, pk);
    stop();
    set_pour_friction(w, sc);
    w.prime();
    stop();
    FillState st;
    st.report.inserted = inserted;
    double z_top = z_top_base;
    for (std::size_t k = 0; k < pk.x.size(); ++k) z_top = std::max(z_top, pk.x[k].z());
    st.t_fall = std::sqrt(2.0 * (z_top - z_ref) / g_earth);
    st.stage_t0 = w.time();
    return settle_column(sc, std::move(w), st, ctl, report);
}

World resume_sphere_column(const Scenario& sc, World w, const FillState& st, const PrepControl& ctl,
                           FillReport* report) {
    return settle_column(sc, std::move(w), st, ctl, report);
}

GrainStats pour_stats(const Settings& s) {
    GrainStats g;
    const double d = s.grains.diameter_m, p = s.grains.polydispersity;
    g.d_mean = d;
    g.d_min = d * (1 - p);
    g.d_max = d * (1 + p);
    g.height = s.column.height_m;
    // the rough layer's mean top is the mean diameter (grains resting on the plane at z = 0)
    g.z_ref = s.base.kind == BaseKind::rough ? d : 0.0;
    return g;
}

GrainStats packing_stats(const Packing& pk, double z_ref) {
    GrainStats g;
    g.z_ref = z_ref;
    double sum = 0;
    std::size_t n = 0;
    g.d_min = 1e300;
    double top = z_ref;
    for (std::size_t k = 0; k < pk.x.size(); ++k) {
        if (pk.fixed[k]) continue;
        const double dd = 2 * pk.r[k];
        sum += dd;
        ++n;
        g.d_min = std::min(g.d_min, dd);
        g.d_max = std::max(g.d_max, dd);
        top = std::max(top, pk.x[k].z() + pk.r[k]);
    }
    g.d_mean = n ? sum / static_cast<double>(n) : 0.0;
    g.height = top - z_ref;
    return g;
}

double packing_z_ref(const Packing& pk, double plane_z) {
    double s = 0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < pk.x.size(); ++k)
        if (pk.fixed[k]) {
            s += pk.x[k].z() + pk.r[k];
            ++n;
        }
    return n ? s / static_cast<double>(n) : plane_z;
}

void release_tube(World& w, const Scenario& sc) {
    const double v = sc.settings.tube.lift_speed_m_s;
    if (v <= 0) {
        w.tube().active = false;
    } else {
        w.tube().active = true;
        w.set_tube_lift(sc.plane_z, v, w.time());
        w.tube().rim_z = sc.plane_z;
    }
}

double column_height(const World& w, double z_ref) {
    const auto& p = w.particles();
    double top = z_ref;
    if (const PolyContacts* e = w.poly()) { // [poly] highest point of the rounded shapes
        for (std::size_t i = 0; i < p.n_mobile; ++i) top = std::max(top, e->grain_top(i));
        return top - z_ref;
    }
    for (std::size_t i = 0; i < p.n_mobile; ++i) top = std::max(top, p.x[i].z() + p.r[i]);
    return top - z_ref;
}

double solid_fraction(const World& w, double R_i, double H_i) {
    const auto& p = w.particles();
    double v = 0;
    if (const PolyContacts* e = w.poly()) { // [poly] grain volumes of the shape table
        for (std::size_t i = 0; i < p.n_mobile; ++i) v += e->shapes()[p.shape[i]].volume;
        return v / (pi * R_i * R_i * H_i);
    }
    for (std::size_t i = 0; i < p.n_mobile; ++i) v += 4.0 / 3.0 * pi * std::pow(p.r[i], 3);
    return v / (pi * R_i * R_i * H_i);
}

// ---- [poly] Voronoi columns

poly::VoronoiColumnSettings voronoi_builder_settings(const Settings& s) {
    poly::VoronoiColumnSettings v = poly::voronoi_column_settings(s, 0.0);
    v.jitter_q = s.voronoi.jitter_q;
    v.removal = s.voronoi.removal == VoronoiRemoval::target_volume
                    ? poly::RemovalRule::target_volume
                    : poly::RemovalRule::bernoulli;
    const bool inside = s.voronoi.carve == VoronoiCarve::inside ||
                        (s.voronoi.carve == VoronoiCarve::automatic && s.tube.lift_speed_m_s > 0);
    v.carve = inside ? poly::CarveRule::inside : poly::CarveRule::centroid;
    v.mass =
        s.voronoi.mass_model == VoronoiMass::exact ? poly::MassModel::exact : poly::MassModel::cell;
    return v;
}

GrainStats voronoi_stats(const Settings& s, const poly::PolyGrains& g) {
    GrainStats st;
    st.d_mean = s.grains.diameter_m;
    st.z_ref = 0.0;
    double vmin = 1e300, vmax = 0, top = 0, mmin = 1e300;
    for (std::size_t k = 0; k < g.size(); ++k) {
        vmin = std::min(vmin, g.volume[k]);
        vmax = std::max(vmax, g.volume[k]);
        mmin = std::min(mmin, g.mass[k]);
        const poly::ShapeRecord& r = g.shapes[g.shape[k]];
        const Mat3 R = g.q[k].toRotationMatrix();
        for (std::size_t v = 0; v < r.nv; ++v)
            top = std::max(top, (g.x[k] + R * g.shapes.vert[r.v0 + v]).z() + r.sphero_radius);
    }
    if (g.size() == 0) throw SettingsError("column.height_m", "the Voronoi column has no grains");
    st.d_min = std::cbrt(vmin);
    st.d_max = std::cbrt(vmax);
    st.height = top;
    st.m_min = mmin;
    return st;
}

World make_poly_world(const Scenario& sc, poly::PolyGrains g) {
    const Settings& s = sc.settings;
    const std::size_t n = g.size();
    Particles p;
    p.resize(n);
    p.n_mobile = n;
    for (std::size_t k = 0; k < n; ++k) {
        p.x[k] = g.x[k];
        p.q[k] = g.q[k];
        p.r[k] = g.bound_radius[k];
        p.m[k] = g.mass[k];
        p.inv_m[k] = 1.0 / g.mass[k];
        p.inertia[k] = g.inertia[k];
        p.inv_inertia[k] = g.inertia[k].cwiseInverse();
        p.species[k] = g.species[k];
        p.id[k] = static_cast<std::uint32_t>(k);
        p.shape[k] = static_cast<std::int32_t>(g.shape[k]);
    }
    World w(std::move(p), sc.contact, sc.plane_z, sc.skin, sc.keep_gap);
    w.set_sort_every(s.neighbor.sort_every);
    auto shapes = std::make_shared<const poly::ShapeTable>(std::move(g.shapes));
    PolyParams pp;
    pp.feature_skin = sc.feature_skin;
    pp.refresh_fraction = s.neighbor.refresh_fraction;
    w.attach_polyhedra(std::make_unique<PolyContacts>(std::move(shapes), pp));
    w.tube().active = true;
    w.tube().radius = s.column.radius_m;
    w.tube().rim_z = sc.plane_z - 1.0;
    return w;
}

VoronoiColumn build_voronoi_column_world(const Settings& s) {
    s.validate();
    if (s.grains.shape != GrainShape::voronoi)
        throw SettingsError("grains.shape", "build_voronoi_column_world needs \"voronoi\"");
    VoronoiColumn c;
    poly::PolyGrains g = poly::build_voronoi_column(voronoi_builder_settings(s), &c.report);
    c.sc = resolve_scenario(s, voronoi_stats(s, g));
    c.world = make_poly_world(c.sc, std::move(g));
    return c;
}

} // namespace pilelab::sim

namespace pilelab::sim {

PreparedColumn prepare_column(const Settings& s, const Packing* given, const PrepControl& ctl) {
    const double wall0 = omp_get_wtime();
    PreparedColumn c;
    switch (s.column.packing) {
    case PackingSource::file: {
        if (!given) throw SettingsError("column.file", "the packing was not read (no file given)");
        c.sc = resolve_scenario(s, packing_stats(*given, packing_z_ref(*given, 0.0)));
        c.world = make_world(c.sc, *given);
        const Particles& p = c.world.particles();
        c.fill.inserted = c.fill.grains = p.n_mobile;
        c.fill.fixed = p.size() - p.n_mobile;
        c.source = "file " + s.column.file;
        break;
    }
    case PackingSource::pour:
        c.sc = resolve_scenario(s, pour_stats(s));
        c.world = build_sphere_column(c.sc, ctl, &c.fill);
        c.source = "pour (lattice insertion, settling in the tube, trimmed to H_i)";
        break;
    case PackingSource::voronoi: {
        if (ctl.stop_requested && ctl.stop_requested()) throw Interrupted();
        VoronoiColumn v = build_voronoi_column_world(s);
        c.sc = std::move(v.sc);
        c.world = std::move(v.world);
        const poly::VoronoiColumnReport& r = v.report;
        c.fill.inserted = r.carved;
        c.fill.grains = r.grains;
        char buf[512];
        std::snprintf(buf, sizeof buf,
                      "voronoi: %zu cells carved (%zu computed), %zu removed to phi_i = %.4f, "
                      "%zu grains (%.2f faces, %.2f vertices per core), carve %s, %zu cells "
                      "dropped, built in %.2f s",
                      r.carved, r.cells_computed, r.removed, r.solid_fraction, r.grains,
                      r.mean_faces, r.mean_vertices,
                      poly::to_string(voronoi_builder_settings(s).carve),
                      r.dropped_thin + r.dropped_degenerate, r.seconds_total);
        c.source = buf;
        break;
    }
    }
    c.fill.wall_s = omp_get_wtime() - wall0;
    return c;
}

} // namespace pilelab::sim

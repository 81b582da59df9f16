// SPDX-License-Identifier: MIT
// pilelab simulate | demo | info
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <unistd.h>

#include <omp.h>

#include "apps/commands.h"
#include "apps/config.h"
#include "apps/terminal.h"
#include "data/json.h"
#include "data/lammps_dump.h"
#include "data/packing_file.h"
#include "data/result_file.h"
#include "data/run_file.h"
#include "data/version.h"
#include "data/vtk_export.h"
#include "render/run_data.h"
#include "render/sphero_mesh.h"
#include "sim/run.h"
#include "sim/scenario.h"

namespace pilelab::apps {
using data::Json;
namespace fs = std::filesystem;

void apply_threads(const Globals& g) {
    if (g.threads > 0) omp_set_num_threads(g.threads);
}

namespace {

std::string mm(double m) {
    char b[32];
    std::snprintf(b, sizeof b, "%.1f mm", 1000 * m);
    return b;
}

std::string num(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

void print_result(const sim::RunResult& r, const std::string& out) {
    std::ostringstream s;
    // "halted": the mean kinetic energy per grain fell below time.halt_ke_fraction of its peak
    // (the pile as a whole is at rest; single grains may still roll or slide)
    s << "pilelab: collapse "
      << (r.halted ? "halted (mean kinetic energy below time.halt_ke_fraction of its peak)"
                   : "reached t_end")
      << " at t = " << num("%.3f", r.t_end) << " s after " << r.steps
      << " steps (dt = " << num("%.3g", r.dt) << " s) in " << num("%.1f", r.wall_s) << " s wall on "
      << r.threads << " threads ("
      << num("%.3g", static_cast<double>(r.n_grains) * static_cast<double>(r.steps) /
                         std::max(r.wall_s, 1e-9))
      << " grain-steps/s)\n";
    s << "  grains      " << r.n_grains << " mobile + " << r.n_fixed
      << " fixed base grains, d = " << mm(r.d_mean) << "\n";
    s << "  column      R_i = " << mm(r.R_i) << ", H_i = " << mm(r.H_i)
      << ", alpha = " << num("%.2f", r.alpha) << ", phi_i = " << num("%.3f", r.phi_i) << "\n";
    s << "  run-out     R_inf = " << mm(r.R_inf) << " (mean of 8 directions:";
    for (double x : r.radii_8) s << " " << num("%.1f", 1000 * x);
    s << "), Rr = (R_inf - R_i)/R_i = " << num("%.3f", r.Rr) << "\n";
    s << "              R99 = " << mm(r.R99) << ", main-mass radius R_cluster = " << mm(r.R_cluster)
      << "\n";
    s << "  deposit     H_inf = " << mm(r.H_inf) << ", V_cone = " << num("%.3g", r.V_cone)
      << " m^3 (V_init = " << num("%.3g", r.V_init) << " m^3)\n";
    s << "  times       t_max = " << num("%.4f", r.t_max) << " s (T_max = " << num("%.3f", r.T_max)
      << "), t_f = " << (std::isnan(r.t_f) ? std::string("not halted") : num("%.4f", r.t_f) + " s")
      << " (T_f = " << num("%.3f", r.T_f) << "), front still from " << num("%.3f", r.t_f_front)
      << " s\n";
    s << "  overlaps    max grain-grain " << num("%.2f", 100 * r.max_overlap_over_d)
      << " % of d, grain-base/tube " << num("%.2f", 100 * r.max_wall_overlap_over_d) << " % of d"
      << (r.max_overlap_over_d > 0.01 ? "  (above 1 %: raise contact.kn_N_m)" : "") << "\n";
    if (r.max_springs > 0) { // [poly] contact multiplicity and the time step
        s << "  springs     up to " << r.max_springs << " feature springs per grain pair, "
          << r.max_wall_springs << " vertex springs per grain on a wall; "
          << num("%.2f", r.springs_per_contact) << " per touching pair at the end\n";
        if (r.adaptive_dt)
            s << "              dt adaptive: mean " << num("%.3g", r.dt) << " s = t_c/"
              << num("%.1f", r.t_c / r.dt) << " (/timeseries/dt_s of the run file)\n";
        else
            s << "              dt = t_c(N K_n)/" << num("%.1f", 1.0 / r.dt_over_tc_worst)
              << " for the worst contact (N = " << r.max_springs << ")"
              << (r.dt_over_tc_worst > 0.2 ? "  (WARNING: above t_c(N K_n)/5: raise "
                                             "time.dt_multiplicity or set time.dt_rule = "
                                             "\"adaptive\")"
                                           : "")
              << "\n";
    }
    s << "  written     " << out << " (ParaView: " << data::xdmf_path(out) << ")\n";
    std::cout << s.str() << std::flush;
}

struct Prepared {
    sim::Scenario sc;
    sim::World world;
    sim::FillReport fill;
    std::string source;
};

/// How often the fill is checkpointed (wall seconds): often, since a fill has no other record.
constexpr double fill_checkpoint_interval_s = 5.0;

std::vector<std::string> species_names(const sim::Settings& s) {
    std::vector<std::string> v;
    for (const auto& sp : s.grains.species) v.push_back(sp.name);
    return v;
}

/// The fill (pour) of `out`: checkpointed to out.fill.ckpt while it settles and on a stop, and
/// once more when settled (the packing is kept until the run has finished). `resume_from`
/// continues a checkpointed fill.
void pour(Prepared& P, const Config& cfg, const std::string& out, Progress& prog,
          const data::FillCheckpoint* resume_from) {
    const sim::Settings& s = cfg.settings;
    sim::PrepControl ctl;
    ctl.progress = [&](const sim::PrepProgress& p) { prog.fill(p); };
    ctl.stop_requested = [] { return stop_requested(); };
    const std::string fck = data::fill_checkpoint_path(out);
    ctl.checkpoint = [&](const sim::World& w, const sim::FillState& st) {
        set_nothing_to_keep(false); // a stop from here on finishes this checkpoint first
        data::write_fill_checkpoint(fck, cfg.echo.config_toml, species_names(s), sim::save_state(w),
                                    st);
    };
    ctl.checkpoint_interval_wall_s =
        std::min(fill_checkpoint_interval_s, s.output.checkpoint_interval_wall_s);
    P.sc = sim::resolve_scenario(s, sim::pour_stats(s));
    if (resume_from)
        P.world = sim::resume_sphere_column(P.sc, sim::restore_world(resume_from->world, P.sc),
                                            resume_from->fill, ctl, &P.fill);
    else
        P.world = sim::build_sphere_column(P.sc, ctl, &P.fill);
    sim::FillState settled;
    settled.stage = 2; // the settled packing
    settled.report = P.fill;
    ctl.checkpoint(P.world, settled);
    prog.done();
    P.source = "pour (lattice insertion, settling in the tube, trimmed to H_i)";
}

Prepared prepare(const Config& cfg, const std::string& out, Progress& prog) {
    const sim::Settings& s = cfg.settings;
    sim::PrepControl ctl;
    ctl.progress = [&](const sim::PrepProgress& p) { prog.fill(p); };
    ctl.stop_requested = [] { return stop_requested(); };
    Prepared P;
    const double wall0 = omp_get_wtime();
    switch (s.column.packing) {
    case sim::PackingSource::file: {
        sim::Packing pk;
        data::DumpInfo info;
        try {
            if (data::is_hdf5(s.column.file)) {
                pk = data::read_packing(s.column.file);
                info.units = "si";
                info.atoms = pk.x.size();
                for (auto f : pk.fixed) info.fixed += f;
            } else {
                pk = data::read_lammps_dump(s.column.file, s.column.file_units,
                                            s.column.file_fixed_types, &info);
            }
        } catch (const std::runtime_error& e) {
            throw InputError(std::string("column.file: ") + e.what());
        }
        const double z_ref = sim::packing_z_ref(pk, 0.0);
        P.sc = sim::resolve_scenario(s, sim::packing_stats(pk, z_ref));
        P.world = sim::make_world(P.sc, pk);
        P.fill.inserted = info.atoms - info.fixed;
        P.fill.grains = info.atoms - info.fixed;
        P.fill.fixed = info.fixed;
        P.source = "file " + s.column.file + " (" + info.units + ", timestep " +
                   std::to_string(info.timestep) + ")";
        break;
    }
    case sim::PackingSource::pour:
        pour(P, cfg, out, prog, nullptr);
        break;
    case sim::PackingSource::voronoi: { // [poly]
        if (!prog.quiet())
            std::fprintf(stderr, "pilelab: building the Voronoi column (voro++, erosion)...\n");
        sim::PreparedColumn c = sim::prepare_column(s, nullptr, ctl);
        P.sc = std::move(c.sc);
        P.world = std::move(c.world);
        P.fill = c.fill;
        P.source = std::move(c.source);
        if (!prog.quiet()) std::fprintf(stderr, "pilelab: %s\n", P.source.c_str());
        break;
    }
    }
    P.fill.wall_s = omp_get_wtime() - wall0;
    return P;
}

data::RunHeader header_for(const Config& cfg, const Prepared& P, const Globals& g) {
    data::RunHeader h;
    h.input = cfg.echo;
    h.provenance = data::current_provenance(g.command_line, cfg.settings.seed);
    h.scenario = &P.sc;
    h.fill = P.fill;
    h.packing_source = P.source;
    return h;
}

int finish_run(sim::RunStatus st, const sim::RunResult& r, const std::string& out, Progress& prog) {
    prog.done();
    if (st == sim::RunStatus::interrupted) {
        std::fprintf(stderr,
                     "pilelab: interrupted; checkpoint written to %s\n"
                     "         continue with: pilelab simulate --resume %s\n",
                     data::checkpoint_path(out).c_str(), out.c_str());
        return exit_codes::exit_interrupted;
    }
    std::error_code ec;
    fs::remove(data::fill_checkpoint_path(out), ec); // the settled packing is no longer needed
    print_result(r, out);
    return 0;
}

sim::RunControl control_for(const sim::Settings& s, Progress& prog) {
    sim::RunControl rc;
    rc.progress = [&](const sim::RunProgress& p) { prog.run(p); };
    rc.stop_requested = [] { return stop_requested(); };
    rc.checkpoint_interval_wall_s = s.output.checkpoint_interval_wall_s;
    return rc;
}

/// The collapse of a prepared column (the pre-run line, the run file, the result).
int collapse(const Config& cfg, Prepared& P, const std::string& out, const Globals& g, bool quiet,
             Progress& prog) {
    const auto& sc = P.sc;
    if (!quiet && sc.adaptive_dt) // [poly]
        std::fprintf(stderr,
                     "pilelab: sphero-polyhedra: adaptive dt, %.2f of the contacts' stability "
                     "limit, at most t_c/20 = %.3g s; feature skin %.3g mm, Verlet skin %.3g mm\n",
                     sc.dt_fraction, sc.contact.dt, 1000 * sc.feature_skin, 1000 * sc.skin);
    else if (!quiet && sc.dt_multiplicity > 1) // [poly]
        std::fprintf(stderr,
                     "pilelab: sphero-polyhedra: dt sized for N = %g coincident feature springs, "
                     "dt = t_c(N K_n)/%.1f; feature skin %.3g mm, Verlet skin %.3g mm\n",
                     sc.dt_multiplicity, sc.t_c / std::sqrt(sc.dt_multiplicity) / sc.contact.dt,
                     1000 * sc.feature_skin, 1000 * sc.skin);
    if (!quiet)
        std::fprintf(stderr,
                     "pilelab: %zu grains (+%zu fixed), H_i = %.1f mm, phi_i = %.3f; K_n = %.4g "
                     "N/m (%s), dt = %.3g s = t_c/%.1f\n",
                     P.world.particles().n_mobile,
                     P.world.particles().size() - P.world.particles().n_mobile,
                     1000 * sim::column_height(P.world, sc.z_ref),
                     sim::solid_fraction(P.world, sc.settings.column.radius_m,
                                         sim::column_height(P.world, sc.z_ref)),
                     sc.contact.kn, sc.kn_rule.c_str(), sc.contact.dt, sc.t_c / sc.contact.dt);
    sim::release_tube(P.world, sc);
    data::RunFileWriter writer(out, header_for(cfg, P, g), P.world);
    sim::RunState st = sim::begin_run(P.world, sc);
    sim::RunResult r;
    const auto status =
        sim::run_collapse(P.world, sc, st, control_for(sc.settings, prog), writer, &r);
    return finish_run(status, r, out, prog);
}

int interrupted_fill(const std::string& out, Progress& prog) {
    prog.done();
    if (fs::exists(data::fill_checkpoint_path(out)))
        std::fprintf(stderr,
                     "pilelab: interrupted while filling the column; fill checkpoint written to "
                     "%s\n         continue with: pilelab simulate --resume %s\n",
                     data::fill_checkpoint_path(out).c_str(), out.c_str());
    else
        std::fprintf(stderr, "pilelab: interrupted before the column was filled; nothing was "
                             "written\n");
    return exit_codes::exit_interrupted;
}

int simulate(const Config& cfg, const std::string& out, const Globals& g, bool quiet, bool force,
             const std::string& origin) {
    // everything that can be refused is refused before the column is filled
    check_output_file(out);
    const sim::WorkEstimate work = check_work(cfg.settings, origin, force);
    if (!quiet) std::fprintf(stderr, "pilelab: %s\n", describe_work(work).c_str());
    install_stop_handlers();
    std::error_code ec;
    fs::remove(data::fill_checkpoint_path(out), ec); // a new run: an old fill is not this one's
    Progress prog(quiet);
    Prepared P;
    set_nothing_to_keep(true); // until the first checkpoint or the run file is written
    try {
        P = prepare(cfg, out, prog);
    } catch (const sim::Interrupted&) {
        return interrupted_fill(out, prog);
    }
    set_nothing_to_keep(false);
    return collapse(cfg, P, out, g, quiet, prog);
}

/// --resume of a run stopped while its column was filled (or before its first checkpoint).
int resume_fill(const std::string& out, const Globals& g, bool quiet) {
    const std::string fck = data::fill_checkpoint_path(out);
    const data::FillCheckpoint c = data::read_fill_checkpoint(fck);
    const Config cfg = load_config_text(c.config_toml, fck + ":/input/config_toml");
    check_output_file(out);
    if (!quiet)
        std::fprintf(stderr, "pilelab: resuming the fill of %s (%s)\n", out.c_str(),
                     c.fill.stage == 2 ? "settled: the packing is kept"
                                       : ("settling stage " + std::to_string(c.fill.stage + 1) +
                                          " of 2, step " + std::to_string(c.fill.stage_steps))
                                             .c_str());
    Progress prog(quiet);
    Prepared P;
    try {
        pour(P, cfg, out, prog, &c);
    } catch (const sim::Interrupted&) {
        return interrupted_fill(out, prog);
    }
    return collapse(cfg, P, out, g, quiet, prog);
}

int resume(const std::string& out, const Globals& g, bool quiet) {
    install_stop_handlers();
    const std::string ck = data::checkpoint_path(out);
    if (!fs::exists(ck) && fs::exists(data::fill_checkpoint_path(out)))
        return resume_fill(out, g, quiet);
    if (!fs::exists(ck)) {
        if (fs::exists(out)) {
            // "finished" only for what is a finished pilelab run; anything else says what it is
            data::RunFileReader done(out); // throws naming a foreign or damaged file
            if (done.status() == "complete")
                throw InputError(out + " has finished; there is nothing to resume");
            throw InputError(out + ": an unfinished run (status " + done.status() + ") without " +
                             ck + ": nothing to resume from; start it again");
        }
        throw InputError(ck + " not found: the run stopped before its first checkpoint "
                              "(or never started); start it again");
    }
    data::RunFileReader ckr(ck);
    const Config cfg = load_config_text(ckr.config_toml(), ck + ":/input/config_toml");
    const sim::Scenario sc = sim::resolve_scenario(cfg.settings, ckr.grain_stats());
    sim::RunState st;
    std::string warning;
    data::RunFileWriter writer = data::RunFileWriter::resume(out, st, &warning);
    if (!warning.empty()) std::fprintf(stderr, "pilelab: warning: %s\n", warning.c_str());
    sim::World w;
    try { // the engine checks the contact history against the grains it rebuilds
        w = sim::restore_world(st.world, sc);
    } catch (const std::exception& e) {
        throw InputError(ck + ": the checkpoint does not restore (a damaged file): " + e.what());
    }
    if (!quiet)
        std::fprintf(stderr, "pilelab: resuming %s at t = %.4f s (step %llu)\n", out.c_str(),
                     w.time(), static_cast<unsigned long long>(w.step_count()));
    Progress prog(quiet);
    sim::RunResult r;
    const auto status = sim::run_collapse(w, sc, st, control_for(sc.settings, prog), writer, &r);
    return finish_run(status, r, out, prog);
}

/// True if `path` is the run file of a run that blew up (status "failed").
bool is_failed_run(const std::string& path) {
    if (!fs::exists(path)) return false;
    try {
        return data::RunFileReader(path).status() == "failed";
    } catch (const data::H5Error&) {
        return false;
    }
}

int info(const std::string& path, bool json) {
    std::string file = path;
    if (!fs::exists(file)) {
        if (is_failed_run(data::part_path(path)))
            file = data::part_path(path);
        else if (fs::exists(data::checkpoint_path(path)))
            file = data::checkpoint_path(path);
        else if (fs::exists(data::part_path(path)))
            file = data::part_path(path);
        else
            throw InputError(path + ": no such run file (nor " + data::checkpoint_path(path) + ")");
    }
    data::RunFileReader r(file);
    const std::string status = r.status();
    r.validate(); // grains, species, shapes and snapshot shapes against the header
    // a damaged file names what is missing (never "map::at")
    auto need = [&](const auto& m, const std::string& k, const char* group) {
        auto it = m.find(k);
        if (it == m.end())
            throw data::H5Error(file + ":" + group + ": attribute " + k +
                                " missing (a damaged "
                                "or foreign file)");
        return it->second;
    };
    auto prov_map = r.provenance();
    auto scn_map = r.scenario_numbers();
    std::map<std::string, std::string> prov;
    for (const char* k :
         {"pilelab_version", "git_revision", "host", "started_utc", "seed", "threads"})
        prov[k] = need(prov_map, k, "/provenance");
    std::map<std::string, double> scn;
    for (const char* k : {"R_i_m", "dt_s", "kn_N_m"}) scn[k] = need(scn_map, k, "/scenario");
    if (status != "complete" && status != "running" && status != "checkpoint" && status != "failed")
        throw data::H5Error(file + ": status \"" + status +
                            "\" is not one of complete, running, "
                            "checkpoint, failed (a damaged file)");
    const bool failed = status == "failed";
    const std::string ck = data::checkpoint_path(path);
    const bool have_ckpt = failed && fs::exists(ck);
    if (json) {
        Json j;
        j.str("file", file);
        j.str("status", status);
        if (status == "complete") {
            auto res = r.results();
            for (const std::string& k : data::result_keys()) j.num(k, res.at(k));
            j.boolean("halted", res.at("halted") != 0);
            j.nums("radii_8", r.radii_8());
        } else if (failed) {
            data::H5File& f = r.file();
            j.str("failure", f.attr_string("/", "failure"));
            j.num("failure_step", static_cast<double>(f.attr_int("/", "failure_step")));
            j.num("failure_t", f.attr_double("/", "failure_t_s"));
            j.num("failure_grain_id", static_cast<double>(f.attr_int("/", "failure_grain_id")));
            if (have_ckpt) j.num("checkpoint_t", data::RunFileReader(ck).checkpoint().world.t);
            j.num("R_i", scn.at("R_i_m"));
            j.num("dt", scn.at("dt_s"));
        } else {
            const auto st = r.checkpoint();
            j.num("t", st.world.t);
            j.num("steps", static_cast<double>(st.world.steps));
            j.num("R_i", scn.at("R_i_m"));
            j.num("dt", scn.at("dt_s"));
        }
        j.num("seed", std::strtod(prov.at("seed").c_str(), nullptr));
        j.str("pilelab_version", prov.at("pilelab_version"));
        j.str("git_revision", prov.at("git_revision"));
        j.num("provenance_threads", std::strtod(prov.at("threads").c_str(), nullptr));
        std::cout << j.text() << "\n";
        return 0;
    }
    std::cout << file << ": " << status << "\n";
    std::cout << "  made by pilelab " << prov.at("pilelab_version") << " ("
              << prov.at("git_revision") << ") on " << prov.at("host") << ", "
              << prov.at("started_utc") << ", seed " << prov.at("seed") << ", "
              << prov.at("threads") << " threads\n";
    std::cout << "  K_n = " << scn.at("kn_N_m") << " N/m, dt = " << scn.at("dt_s")
              << " s, snapshots: " << r.snapshot_count() << "\n";
    if (status == "complete") {
        const auto res = r.results();
        std::cout << "  R_inf = " << mm(res.at("R_inf")) << ", Rr = " << res.at("Rr")
                  << ", R99 = " << mm(res.at("R99")) << ", R_cluster = " << mm(res.at("R_cluster"))
                  << ", H_inf = " << mm(res.at("H_inf")) << "\n";
        std::cout << "  t_max = " << res.at("t_max") << " s, t_f = " << res.at("t_f")
                  << " s, T_max = " << res.at("T_max") << ", T_f = " << res.at("T_f")
                  << ", V_cone = " << res.at("V_cone") << " m^3\n";
        std::cout << "  " << res.at("n_grains") << " grains, alpha = " << res.at("alpha")
                  << ", phi_i = " << res.at("phi_i") << ", max overlap "
                  << 100 * res.at("max_overlap_over_d") << " % of d, wall " << res.at("wall_s")
                  << " s\n";
    } else if (failed) {
        std::cout << "  FAILED: " << r.file().attr_string("/", "failure") << "\n";
        if (have_ckpt)
            std::cout << "  last checkpoint (finite) at t = "
                      << data::RunFileReader(ck).checkpoint().world.t << " s: " << ck << "\n";
        else
            std::cout << "  no checkpoint was written before the failure\n";
    } else {
        const auto st = r.checkpoint();
        std::cout << "  checkpoint at t = " << st.world.t << " s (step " << st.world.steps
                  << "); continue with: pilelab simulate --resume " << path << "\n";
    }
    return 0;
}

std::string default_output(const std::string& config_path) {
    return fs::path(config_path).stem().string() + ".h5";
}

} // namespace

void add_simulate_commands(CLI::App& app, Globals& g) {
    // ---- simulate
    auto* sim_cmd = app.add_subcommand(
        "simulate",
        "Run a column collapse from a TOML configuration.\n"
        "  pilelab simulate column.toml -o run.h5 --set contact.restitution=0.5\n"
        "  pilelab simulate --resume run.h5      (continue after a kill or Ctrl-C)\n"
        "The run writes run.h5.part while running, run.h5.ckpt at every checkpoint, and\n"
        "run.h5 (+ run.xdmf for ParaView) when it has finished. Keys: README.md, Configuration.");
    struct SimOpts {
        std::string config, out, resume;
        std::vector<std::string> sets;
        bool quiet = false, force = false;
    };
    auto so = std::make_shared<SimOpts>();
    sim_cmd->add_option("config", so->config, "configuration file (TOML)");
    auto* out_opt = sim_cmd->add_option("-o,--output", so->out,
                                        "run file to write (default: <config stem>.h5)");
    sim_cmd
        ->add_option("--set", so->sets,
                     "override a key, e.g. --set column.aspect_ratio=4 --set species[1].mu=0.3")
        ->take_all();
    sim_cmd->add_option("--resume", so->resume, "continue the interrupted run RUN.h5");
    sim_cmd->add_flag("-q,--quiet", so->quiet, "no progress output");
    sim_cmd->add_flag("--force", so->force,
                      "run even above the work limits (2e7 grains, 1e9 steps, the free memory)");
    sim_cmd->callback([&g, so, out_opt] {
        apply_threads(g);
        if (!so->resume.empty()) {
            if (!so->config.empty() || !so->sets.empty())
                throw InputError("--resume takes the configuration from the checkpoint; do not "
                                 "give a configuration file or --set");
            g.exit_code = resume(so->resume, g, so->quiet);
            return;
        }
        if (so->config.empty())
            throw InputError("simulate: give a configuration file (or --resume RUN.h5); see "
                             "pilelab simulate --help");
        const Config cfg = load_config_file(so->config, so->sets);
        // -o '' is refused by simulate() (check_output_file), not replaced by the default
        const std::string out = out_opt->count() ? so->out : default_output(so->config);
        g.exit_code = simulate(cfg, out, g, so->quiet, so->force, so->config);
    });

    // ---- demo
    auto* demo = app.add_subcommand(
        "demo",
        "Run the built-in example: about 3,000 spheres, alpha = 2, rough base (under 2 minutes\n"
        "on 2 cores); --shape voronoi: about 140 Voronoi sphero-polyhedra. --print-config shows\n"
        "its configuration, a starting point for your own.");
    struct DemoOpts {
        std::string out = "demo.h5";
        std::string shape = "sphere";
        std::vector<std::string> sets;
        bool print = false, quiet = false, force = false;
    };
    auto dopt = std::make_shared<DemoOpts>();
    demo->add_option("-o,--output", dopt->out, "run file to write")->capture_default_str();
    demo->add_option("--set", dopt->sets, "override a key of the demo configuration")->take_all();
    demo->add_option("--shape", dopt->shape,
                     "sphere (about 3,000 spheres, rough base) or voronoi (about 140 Voronoi "
                     "sphero-polyhedra, a 1:1 mixture, flat base)")
        ->capture_default_str()
        ->check(CLI::IsMember({"sphere", "voronoi"}));
    demo->add_flag("--print-config", dopt->print, "print the demo configuration and exit");
    demo->add_flag("-q,--quiet", dopt->quiet, "no progress output");
    demo->add_flag("--force", dopt->force, "run even above the work limits");
    demo->callback([&g, dopt] {
        apply_threads(g);
        const char* text = dopt->shape == "voronoi" ? demo_voronoi_config : demo_config;
        if (dopt->print) {
            std::cout << text << key_reference();
            return;
        }
        const Config cfg = load_config_text(text, "demo", dopt->sets);
        g.exit_code = simulate(cfg, dopt->out, g, dopt->quiet, dopt->force, "demo");
    });

    // ---- info
    auto* inf = app.add_subcommand(
        "info", "Print the results and provenance of a run file (or of an interrupted run).\n"
                "  pilelab info run.h5 --json     one JSON object, SI units, for scripts");
    struct InfoOpts {
        std::string path;
        bool json = false;
    };
    auto io = std::make_shared<InfoOpts>();
    inf->add_option("run", io->path, "run file")->required();
    inf->add_flag("--json", io->json, "print one JSON object");
    inf->callback([&g, io] {
        apply_threads(g);
        g.exit_code = info(io->path, io->json);
    });

    // ---- export
    auto* ex = app.add_subcommand(
        "export", "Write a run's snapshots for other tools.\n"
                  "  pilelab export run.h5 --vtk DIR            every snapshot: DIR/run_NNNN.vtu + "
                  "DIR/run.pvd\n"
                  "  pilelab export run.h5 --vtk DIR --snapshot 0 --snapshot 26\n"
                  "  pilelab export run.h5 --vtk DIR --rounded --snapshot 26   the grains' true "
                  "surfaces\n"
                  "Open DIR/run.pvd in ParaView: Voronoi grains as the polygons of their faces "
                  "(the core,\nwithout the rounding R_s), or with --rounded as triangles of the "
                  "rounded surface (core\ndilated by R_s, with point Normals for smooth shading; "
                  "about 20x larger files); spheres\nas points with radius_m (Glyph filter, scale "
                  "by radius_m); cell data grain (stable id),\nspecies (0-based), radius_m. The "
                  ".xdmf beside the run file shows the same snapshots as\npoints.");
    struct ExportOpts {
        std::string path, vtk;
        std::vector<std::size_t> snapshots;
        bool rounded = false;
        double segment_deg = 45;
    };
    auto eo = std::make_shared<ExportOpts>();
    ex->add_option("run", eo->path, "run file")->required()->check(CLI::ExistingFile);
    ex->add_option("--vtk", eo->vtk, "folder for the .vtu files and the .pvd collection")
        ->required();
    ex->add_option("--snapshot", eo->snapshots, "snapshot index (0 = the release; default: all)");
    ex->add_flag("--rounded", eo->rounded,
                 "Voronoi grains as their rounded surfaces (triangles), not their core faces");
    ex->add_option("--segment-deg", eo->segment_deg,
                   "with --rounded: the largest angle one flat segment of a rounded edge spans")
        ->check(finite_in(5.0, 180.0));
    ex->callback([&g, eo] {
        apply_threads(g);
        std::vector<data::BodyMesh> meshes;
        if (eo->rounded) {
            data::RunFileReader r(eo->path); // a pilelab run file, its shapes checked
            r.validate();
            render::ShapeTable shapes = render::read_shapes(r.file());
            shapes.validate(eo->path);
            meshes =
                render::rounded_body_meshes(shapes, eo->segment_deg * 3.14159265358979323846 / 180);
        }
        const auto files =
            data::export_vtk(eo->path, eo->vtk, eo->snapshots, eo->rounded ? &meshes : nullptr);
        std::printf("pilelab export: %zu files in %s (open %s in ParaView)\n", files.size(),
                    eo->vtk.c_str(), files.back().c_str());
        g.exit_code = exit_codes::exit_ok;
    });
}

} // namespace pilelab::apps

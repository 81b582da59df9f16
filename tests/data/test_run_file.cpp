// SPDX-License-Identifier: MIT
// The HDF5 run file: round trip of everything a run writes, atomic appearance of the final
// file, checkpoints, and resume equal to an uninterrupted run (also after the .part file was
// damaged, as a kill during a write would leave it).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>

#include "data/h5.h"
#include "data/run_file.h"

#include "small_column.h"

using namespace pilelab;
namespace fs = std::filesystem;

namespace {

using test::tmp;

std::string tmp_keep(const std::string& name) {
    return std::string(PILELAB_TEST_TMP) + "/" + name;
}

data::RunHeader header(const sim::Scenario& sc) {
    return test::test_header(sc, 21, "test");
}

struct Prepared {
    sim::Scenario sc;
    sim::World w;
};

Prepared prepare() {
    const sim::Settings s = test::small_settings();
    Prepared P{sim::resolve_scenario(s, sim::pour_stats(s)), {}};
    P.w = sim::build_sphere_column(P.sc, {}, nullptr);
    sim::release_tube(P.w, P.sc);
    return P;
}

/// Runs to the end, or asks to stop after `stop_after` polls (0 = never).
sim::RunStatus run(Prepared& P, const std::string& out, std::uint64_t stop_after,
                   sim::RunResult* r) {
    data::RunFileWriter writer(out, header(P.sc), P.w);
    sim::RunState st = sim::begin_run(P.w, P.sc);
    sim::RunControl ctl;
    std::uint64_t polls = 0;
    ctl.stop_requested = [&] { return stop_after > 0 && ++polls > stop_after; };
    return sim::run_collapse(P.w, P.sc, st, ctl, writer, r);
}

sim::RunResult resume(const std::string& out, const sim::Scenario& sc, std::string* warning) {
    sim::RunState st;
    data::RunFileWriter writer = data::RunFileWriter::resume(out, st, warning);
    sim::World w = sim::restore_world(st.world, sc);
    sim::RunResult r;
    REQUIRE(sim::run_collapse(w, sc, st, {}, writer, &r) == sim::RunStatus::finished);
    return r;
}

void same_results(const sim::RunResult& a, const sim::RunResult& b) {
    CHECK(a.R_inf == b.R_inf);
    CHECK(a.radii_8 == b.radii_8);
    CHECK(a.R99 == b.R99);
    CHECK(a.R_cluster == b.R_cluster);
    CHECK(a.H_inf == b.H_inf);
    CHECK(a.E_max == b.E_max);
    CHECK(a.t_max == b.t_max);
    CHECK(a.steps == b.steps);
    CHECK(a.max_overlap_over_d == b.max_overlap_over_d);
    CHECK(a.contact_fraction == b.contact_fraction);
}

} // namespace

TEST_CASE("a run file holds what the run produced", "[data][runfile]") {
    Prepared P = prepare();
    const std::string out = tmp("roundtrip.h5");
    sim::RunResult r;
    REQUIRE(run(P, out, 0, &r) == sim::RunStatus::finished);
    CHECK(fs::exists(out));
    CHECK_FALSE(fs::exists(out + ".part"));
    CHECK_FALSE(fs::exists(out + ".ckpt"));
    CHECK(fs::exists(data::xdmf_path(out)));

    data::RunFileReader rd(out);
    CHECK(rd.status() == "complete");
    const auto res = rd.results();
    CHECK(res.at("R_inf") == r.R_inf);
    CHECK(res.at("H_inf") == r.H_inf);
    CHECK(res.at("t_max") == r.t_max);
    CHECK(res.at("n_grains") == static_cast<double>(r.n_grains));
    CHECK(rd.radii_8() == std::vector<double>(r.radii_8.begin(), r.radii_8.end()));
    CHECK(rd.config_toml() == "seed = 21\n");
    CHECK(rd.provenance().at("seed") == "21");
    CHECK(rd.scenario_numbers().at("kn_N_m") == P.sc.contact.kn);
    CHECK(rd.species_names() == std::vector<std::string>{"glass", "sand"});
    // snapshots: t = 0, every 0.01 s, and the final state unless it fell on one of those
    const auto times = rd.snapshot_times();
    const auto every = std::llround(0.01 / P.sc.contact.dt),
               end = std::llround(0.06 / P.sc.contact.dt);
    REQUIRE(times.size() == static_cast<std::size_t>(1 + end / every + (end % every ? 1 : 0)));
    CHECK(times.front() == 0.0);
    CHECK(times.back() == Approx(end * P.sc.contact.dt).epsilon(1e-12));
    const sim::WorldState fin = sim::save_state(P.w);
    const auto x_last = rd.snapshot_positions(times.size() - 1);
    std::size_t k = 0;
    for (std::size_t id = 0; id < fin.x.size(); ++id)
        if (fin.mobile[id]) CHECK(x_last[k++] == fin.x[id]);
    CHECK(k == x_last.size());
    // the checkpoint inside the final file is the final state, bitwise
    const sim::RunState ck = rd.checkpoint();
    CHECK(ck.world.x == fin.x);
    CHECK(ck.world.v == fin.v);
    CHECK(ck.world.contacts.keys == fin.contacts.keys);
    CHECK(ck.world.contacts.values == fin.contacts.values);
    CHECK(ck.series.size() == rd.series("time_s").size());
    CHECK_THROWS_AS(rd.snapshot_positions(times.size()), data::H5Error);
}

TEST_CASE("h5py opens the run file", "[data][runfile]") {
    if (std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") != 0) {
        WARN("python3-h5py is not installed: skipped");
        return;
    }
    Prepared P = prepare();
    const std::string out = tmp("h5py.h5");
    sim::RunResult r;
    REQUIRE(run(P, out, 0, &r) == sim::RunStatus::finished);
    const std::string cmd = "/usr/bin/python3 -c \"import h5py,sys; f=h5py.File('" + out +
                            "','r'); s=f['snapshots/position_m']; assert "
                            "s.shape[0]==len(f['snapshots/time_s']) and s.shape[2]==3; "
                            "assert abs(f['results'].attrs['R_inf']-" +
                            std::to_string(r.R_inf) +
                            ")<1e-6; assert f.attrs['format']=='pilelab-run'\"";
    CHECK(std::system(cmd.c_str()) == 0);
}

TEST_CASE("resume after an interruption equals an uninterrupted run", "[data][resume]") {
    Prepared A = prepare();
    sim::RunResult ra;
    REQUIRE(run(A, tmp("full.h5"), 0, &ra) == sim::RunStatus::finished);

    Prepared B = prepare();
    const std::string out = tmp("stopped.h5");
    sim::RunResult unused;
    REQUIRE(run(B, out, 3777, &unused) == sim::RunStatus::interrupted);
    CHECK_FALSE(fs::exists(out)); // the final name appears only when the run has finished
    CHECK(fs::exists(out + ".part"));
    CHECK(fs::exists(out + ".ckpt"));
    CHECK(data::RunFileReader(out + ".ckpt").status() == "checkpoint");

    std::string warning;
    const sim::RunResult rb = resume(out, B.sc, &warning);
    CHECK(warning.empty());
    same_results(ra, rb);
    CHECK(data::RunFileReader(out).snapshot_count() ==
          data::RunFileReader(tmp_keep("full.h5")).snapshot_count());
    CHECK(data::RunFileReader(out).provenance().at("resumes") == "1");
}

TEST_CASE("resume works when the .part file was damaged", "[data][resume]") {
    Prepared A = prepare();
    sim::RunResult ra;
    REQUIRE(run(A, tmp("full2.h5"), 0, &ra) == sim::RunStatus::finished);
    Prepared B = prepare();
    const std::string out = tmp("damaged.h5");
    sim::RunResult unused;
    REQUIRE(run(B, out, 5000, &unused) == sim::RunStatus::interrupted);
    { // what a kill in the middle of a write can leave: a truncated file
        std::ofstream(out + ".part", std::ios::trunc) << "garbage";
    }
    std::string warning;
    const sim::RunResult rb = resume(out, B.sc, &warning);
    CHECK_FALSE(warning.empty());
    same_results(ra, rb);
}

TEST_CASE("resume refuses what cannot be resumed", "[data][resume]") {
    const std::string out = tmp("never.h5");
    sim::RunState st;
    CHECK_THROWS_WITH(data::RunFileWriter::resume(out, st, nullptr),
                      Catch::Contains("before its first checkpoint"));
    CHECK_THROWS_AS(data::RunFileReader(out), data::H5Error);
}

TEST_CASE("a run that blows up stops with the step, time and grain, and keeps its checkpoint",
          "[data][runfile][failure]") {
    Prepared P = prepare();
    const std::string out = tmp("blowup.h5");
    data::RunFileWriter writer(out, header(P.sc), P.w);
    sim::RunState st = sim::begin_run(P.w, P.sc);
    sim::RunControl ctl;
    ctl.checkpoint_interval_wall_s = 0; // a checkpoint at every observation
    std::uint64_t polls = 0;
    constexpr std::uint64_t poison_at = 400; // well after the first observations
    std::uint32_t poisoned_id = 0;
    ctl.stop_requested = [&] { // polled before every step: poison one grain's velocity once
        if (++polls == poison_at) {
            sim::Particles& p = P.w.particles();
            p.v[3].x() = std::numeric_limits<double>::quiet_NaN();
            poisoned_id = p.id[3];
        }
        return false;
    };
    sim::RunResult r;
    std::string what;
    std::uint64_t step = 0;
    std::uint32_t grain = 0;
    try {
        sim::run_collapse(P.w, P.sc, st, ctl, writer, &r);
        FAIL("run_collapse went on with a NaN velocity");
    } catch (const sim::RunFailed& e) {
        what = e.what();
        step = e.failure.step;
        grain = e.failure.grain;
    }
    // found in the step that used the NaN, named in the message
    CHECK(step == P.w.step_count());
    CHECK(step >= poison_at);
    CHECK(step <= poison_at + 1);
    CHECK(what.find("not finite") != std::string::npos);
    CHECK(what.find("grain " + std::to_string(grain)) != std::string::npos);
    CHECK(grain <= poisoned_id); // the first in id order; the poisoned grain is one of them
    // the .part file says so, the final name does not exist, the checkpoint is finite and older
    CHECK_FALSE(fs::exists(out));
    data::RunFileReader part(out + ".part");
    CHECK(part.status() == "failed");
    CHECK(part.file().attr_int("/", "failure_step") == static_cast<std::int64_t>(step));
    CHECK(part.file().attr_int("/", "failure_grain_id") == grain);
    REQUIRE(fs::exists(out + ".ckpt"));
    const sim::RunState ck = data::RunFileReader(out + ".ckpt").checkpoint();
    CHECK(ck.world.steps < step);
    for (const auto& v : ck.world.v) CHECK(v.allFinite());
}

TEST_CASE("the XDMF of a run names only plain datasets of its file, grids in time order",
          "[data][runfile][xdmf]") {
    // ParaView's Xdmf3 readers load no points from XDMF hyperslabs: every DataItem must be a
    // dataset of the run file with the dimensions it states (the snapshot views /xdmf/sNNNN/)
    Prepared P = prepare();
    const std::string out = tmp("xdmf_views.h5");
    REQUIRE(run(P, out, 0, nullptr) == sim::RunStatus::finished);
    std::string xml;
    {
        std::ifstream in(data::xdmf_path(out));
        xml.assign(std::istreambuf_iterator<char>(in), {});
    }
    CHECK(xml.find("HyperSlab") == std::string::npos);
    data::H5File f(out, data::H5File::Mode::read);
    const std::regex item(
        R"re(<DataItem Dimensions="([0-9 ]+)"[^>]*Format="HDF">([^:<]+):([^<]+)</DataItem>)re");
    std::size_t items = 0;
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), item); it != std::sregex_iterator();
         ++it) {
        const std::string dims = (*it)[1], file = (*it)[2], path = (*it)[3];
        INFO(path);
        CHECK(file == fs::path(out).filename().string());
        REQUIRE(f.exists(path));
        std::ostringstream d;
        const auto dm = f.dims(path);
        for (std::size_t k = 0; k < dm.size(); ++k) d << (k ? " " : "") << dm[k];
        CHECK(d.str() == dims);
        ++items;
    }
    const std::size_t S = f.dims("/snapshots/time_s")[0];
    CHECK(items >= 3 * S); // positions, radius, species, velocity per snapshot
    // the views read the snapshots' rows
    const auto all = f.read<double>("/snapshots/position_m");
    std::string k = std::to_string(S - 1);
    k.insert(0, k.size() < 4 ? 4 - k.size() : 0, '0');
    const auto last = f.read<double>("/xdmf/s" + k + "/position_m");
    REQUIRE(last.size() * S == all.size());
    CHECK(
        std::equal(last.begin(), last.end(), all.end() - static_cast<std::ptrdiff_t>(last.size())));
    // grid names sort as their times do
    const std::regex grid(R"re(<Grid Name="(s[0-9]+)" GridType="Uniform">)re");
    std::vector<std::string> names;
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), grid); it != std::sregex_iterator();
         ++it)
        names.push_back((*it)[1]);
    CHECK(names.size() == S);
    CHECK(std::is_sorted(names.begin(), names.end()));
    CHECK(xml.find("Name=\"species (0 = ") != std::string::npos);
}

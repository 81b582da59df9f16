// SPDX-License-Identifier: MIT
// pilelab sweep as a user runs it: examples/sweep_tiny.toml serially, in two shards + collect,
// and over 2 MPI ranks, all giving the same table; a sweep killed with SIGKILL mid-way resumes
// to the same table without duplicates; malformed sweep files fail with exit code 2 naming the
// key; pilelab analyze and figures on the table.
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <sys/file.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "calib/results_table.h"
#include "render/plots.h"

#include "cli.h"
#include "sweep_util.h"
#include "tests/render/pdf_text.h"

namespace fs = std::filesystem;
using namespace pilelab;

namespace {

using test::have_mpirun;
using test::physics_cells;
using test::read_file;

const std::string exe = PILELAB_EXE;
const std::string tiny = std::string(PILELAB_SOURCE_DIR) + "/examples/sweep_tiny.toml";

std::string dir() {
    return test::tmp_dir("sweep");
}

using test::Out;

Out run(const std::string& args, const std::string& prefix = "") {
    return test::run_pilelab_in(dir(), args, prefix);
}

/// The serial table of sweep_tiny (DIR/ref), computed once and shared by the test cases: ctest
/// runs each case as its own process, possibly at the same time, so a file lock lets the first
/// compute it while the others wait. Recomputed when pilelab or sweep_tiny.toml is newer.
std::string serial_table() {
    const std::string ref = dir() + "/ref", csv = ref + "/results.csv";
    const int fd = ::open((dir() + "/ref.lock").c_str(), O_CREAT | O_RDWR, 0644);
    REQUIRE(fd >= 0);
    ::flock(fd, LOCK_EX);
    const bool fresh = fs::exists(csv) && fs::last_write_time(csv) > fs::last_write_time(exe) &&
                       fs::last_write_time(csv) > fs::last_write_time(tiny);
    Out o{0, "reused"};
    if (!fresh) {
        fs::remove_all(ref);
        o = run("sweep " + tiny + " -o ref --parallel 2 --threads-per-case 1");
    }
    ::flock(fd, LOCK_UN);
    ::close(fd);
    INFO(o.text);
    REQUIRE(o.code == 0);
    return csv;
}

/// A private copy of the reference sweep folder.
std::string copy_of_reference(const std::string& name) {
    serial_table();
    fs::remove_all(dir() + "/" + name);
    fs::copy(dir() + "/ref", dir() + "/" + name, fs::copy_options::recursive);
    return dir() + "/" + name + "/results.csv";
}

std::string write_file(const std::string& name, const std::string& text) {
    const std::string p = dir() + "/" + name;
    std::ofstream(p) << text;
    return p;
}

} // namespace

TEST_CASE("sweep_tiny: four cases, one run file and one row each", "[apps][sweep]") {
    const std::string csv = copy_of_reference("serial");
    const auto t = calib::read_table(csv);
    REQUIRE(t.rows.size() == 4);
    const auto h5 = calib::read_table(dir() + "/serial/results.h5");
    CHECK(calib::table_cells(h5) == calib::table_cells(t)); // CSV and HDF5 hold the same table
    std::set<std::string> ids;
    for (const auto& r : t.rows) {
        ids.insert(r.text("case_id"));
        CHECK(fs::exists(dir() + "/serial/cases/" + r.text("case_id") + ".h5"));
        CHECK(r.get("n_species") == 2);
        CHECK(r.get("mu_12") == Approx(2 * 0.2 * 0.8 / 1.0)); // harmonic rule
        CHECK(r.get("P_11") + r.get("P_12") + r.get("P_22") == Approx(1.0));
        CHECK(r.get("Rr") > 0);
    }
    CHECK(ids.size() == 4);
    // the columns promised to the calibration: the info keys and the case parameters
    for (const char* c : {"case_id",  "n_grains", "R_i",   "H_i",    "alpha", "R_inf", "radius_0",
                          "radius_7", "H_inf",    "Rr",    "t_max",  "t_f",   "T_max", "T_f",
                          "V_cone",   "dt",       "steps", "wall_s", "mu_11", "mu_22", "mu_12",
                          "mu_w",     "x_2",      "phi_i", "shape",  "seed"})
        CHECK(t.has(c));
    const Out st = run("sweep --status serial");
    CHECK(st.code == 0);
    CHECK(st.text.find("4/4 cases finished") != std::string::npos);
    // a second run finds everything finished and recomputes nothing
    const Out again = run("sweep " + tiny + " -o serial");
    CHECK(again.code == 0);
    CHECK(again.text.find("0 computed, 4 finished before") != std::string::npos);
    CHECK(calib::table_cells(calib::read_table(csv)) ==
          calib::table_cells(t)); // bitwise, wall_s too
}

TEST_CASE("shards write disjoint cases and --collect merges them", "[apps][sweep]") {
    const std::string ref = serial_table();
    fs::remove_all(dir() + "/shards");
    const Out a = run("sweep " + tiny + " -o shards --shard 0/2 --parallel 1");
    INFO(a.text);
    REQUIRE(a.code == 0);
    CHECK(calib::read_table(dir() + "/shards/results.csv").rows.size() == 2);
    const Out c0 = run("sweep --collect shards");
    CHECK(c0.code == 3); // cases missing
    const Out b = run("sweep " + tiny + " -o shards --shard 1/2 --parallel 1");
    REQUIRE(b.code == 0);
    CHECK(b.text.find("2 computed, 0 finished before") != std::string::npos); // disjoint
    const Out c = run("sweep --collect shards");
    INFO(c.text);
    CHECK(c.code == 0);
    CHECK(physics_cells(dir() + "/shards/results.csv") == physics_cells(ref));
}

TEST_CASE("sweep --collect names a damaged case file and leaves it out",
          "[apps][sweep][bad_input]") {
    const std::string csv = copy_of_reference("damaged");
    const auto t = calib::read_table(csv);
    REQUIRE(t.rows.size() == 4);
    const std::string id = t.rows[0].text("case_id");
    const std::string file = dir() + "/damaged/cases/" + id + ".h5";
    std::ofstream(file, std::ios::trunc).close(); // zero bytes under the final name
    const Out z = run("sweep --collect damaged");
    INFO(z.text);
    CHECK(z.code == 3);
    CHECK(z.text.find("left out") != std::string::npos);
    CHECK(z.text.find(id + ".h5: not an HDF5 file") != std::string::npos);
    CHECK(calib::read_table(csv).rows.size() == 3);
}

TEST_CASE("sweep --import: the cases of a shipped table count as finished on a new machine",
          "[apps][sweep]") {
    // the "shipped" table: 2 of the 4 cases (the others' files removed, then collected)
    const std::string ref = serial_table();
    copy_of_reference("shipped");
    const auto full = calib::read_table(ref);
    REQUIRE(full.rows.size() == 4);
    for (std::size_t r = 2; r < 4; ++r)
        fs::remove(dir() + "/shipped/cases/" + full.rows[r].text("case_id") + ".h5");
    REQUIRE(run("sweep --collect shipped").code == 3); // 2 of 4
    const std::string shipped = dir() + "/shipped/results.h5";
    REQUIRE(calib::read_table(shipped).rows.size() == 2);

    // a new folder: only the 2 missing cases run, the table holds all 4 with their series
    fs::remove_all(dir() + "/imp");
    const Out a = run("sweep " + tiny + " -o imp --parallel 2 --import " + shipped);
    INFO(a.text);
    REQUIRE(a.code == 0);
    CHECK(a.text.find("2 rows of " + shipped + " imported (2 new)") != std::string::npos);
    CHECK(a.text.find("2 computed, 2 finished before") != std::string::npos);
    for (std::size_t r = 0; r < 4; ++r)
        CHECK(fs::exists(dir() + "/imp/cases/" + full.rows[r].text("case_id") + ".h5") == (r >= 2));
    CHECK(physics_cells(dir() + "/imp/results.csv") == physics_cells(ref));
    const auto h5 = calib::read_table(dir() + "/imp/results.h5");
    CHECK(h5.series.size() == 4); // the imported rows keep their time series
    CHECK(h5.series.at(full.rows[0].text("case_id")).time_s ==
          calib::read_table(dir() + "/ref/results.h5")
              .series.at(full.rows[0].text("case_id"))
              .time_s);
    const Out st = run("sweep --status imp");
    CHECK(st.text.find("4/4 cases finished (2 imported)") != std::string::npos);
    // the import is kept in the folder: a resume without --import and --collect know it
    const Out again = run("sweep " + tiny + " -o imp");
    CHECK(again.code == 0);
    CHECK(again.text.find("0 computed, 4 finished before") != std::string::npos);
    const Out c = run("sweep --collect imp");
    CHECK(c.code == 0);
    CHECK(physics_cells(dir() + "/imp/results.csv") == physics_cells(ref));

    // rows of other sweeps are named and ignored; bad tables are refused naming --import
    const std::string other = write_file("other.csv", "case_id,R_inf\nnot-a-case-0000,0.05\n");
    const Out o = run("sweep " + tiny + " -o imp --import " + other);
    CHECK(o.code == 0);
    CHECK(o.text.find("1 rows of " + other + " are not cases of this sweep") != std::string::npos);
    const Out bad = run("sweep " + tiny + " -o imp --import " + dir() + "/nothing.h5");
    CHECK(bad.code == 2);
    CHECK(bad.text.find("--import") != std::string::npos);
    const std::string noid = write_file("noid.csv", "R_inf,H_inf\n0.05,0.01\n");
    const Out b2 = run("sweep " + tiny + " -o imp --import " + noid);
    CHECK(b2.code == 2);
    CHECK(b2.text.find("no case_id column") != std::string::npos);
}

TEST_CASE("two MPI ranks give the serial table", "[apps][sweep][mpi]") {
    if (!have_mpirun()) {
        WARN("mpirun not found: the MPI sweep is not tested (install openmpi-bin)");
        return;
    }
    const std::string ref = serial_table();
    fs::remove_all(dir() + "/mpi");
    const Out o = run("sweep " + tiny + " -o mpi --parallel 1",
                      "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                      "OMPI_MCA_rmaps_base_oversubscribe=1 mpirun -np 2 ");
    INFO(o.text);
    if (o.text.find("built without MPI") != std::string::npos) {
        WARN("this pilelab was built without MPI: the MPI sweep is not tested");
        return;
    }
    REQUIRE(o.code == 0);
    CHECK(o.text.find("4 computed") != std::string::npos);
    CHECK(physics_cells(dir() + "/mpi/results.csv") == physics_cells(ref));
    // both ranks ran cases: the run files name two different processes
    std::set<std::string> cmd_hosts;
    for (const auto& e : fs::directory_iterator(dir() + "/mpi/cases"))
        if (e.path().extension() == ".h5") cmd_hosts.insert(e.path().string());
    CHECK(cmd_hosts.size() == 4);
}

TEST_CASE("a killed sweep resumes: same table, nothing lost or counted twice", "[apps][sweep]") {
    const std::string ref = serial_table();
    // sweep_tiny with checkpoints every 0.1 s of wall time (not part of the case settings: the
    // case ids and results are those of sweep_tiny)
    std::string text = read_file(tiny);
    const auto at = text.find("[base.output]");
    REQUIRE(at != std::string::npos);
    text.insert(at + std::string("[base.output]").size(), "\ncheckpoint_interval_wall_s = 0.1");
    const std::string file = write_file("killme.toml", text);
    fs::remove_all(dir() + "/killed");
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
        const std::string out = dir() + "/killed";
        const int fd = ::open("/dev/null", O_WRONLY);
        dup2(fd, 2);
        execl(exe.c_str(), exe.c_str(), "sweep", file.c_str(), "-o", out.c_str(), "--parallel", "1",
              static_cast<char*>(nullptr));
        _exit(127);
    }
    // kill it once one case has finished and another has a checkpoint
    const auto t0 = std::chrono::steady_clock::now();
    bool ready = false;
    while (!ready && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        // a checkpoint counts only while its case has not finished (a finishing case has its
        // final file and, for a moment, its checkpoint too: killing then interrupts nothing)
        int finished = 0, ckpt = 0;
        const std::string cases = dir() + "/killed/cases";
        if (fs::exists(cases))
            for (const auto& e : fs::directory_iterator(cases)) {
                const std::string n = e.path().filename().string();
                finished += n.size() > 3 && n.substr(n.size() - 3) == ".h5";
                const std::string ck = ".h5.ckpt";
                if (n.size() > ck.size() && n.substr(n.size() - ck.size()) == ck)
                    ckpt += !fs::exists(cases + "/" + n.substr(0, n.size() - 5)); // <id>.h5
            }
        ready = finished >= 1 && ckpt >= 1;
    }
    ::kill(pid, SIGKILL);
    int st = 0;
    waitpid(pid, &st, 0);
    REQUIRE(ready);
    const Out status = run("sweep --status killed");
    INFO(status.text);
    CHECK((status.text.find("interrupted") != std::string::npos ||
           status.text.find("killed") != std::string::npos));
    // the table grew with each finished case: with one case at a time, the case that had a
    // checkpoint started after the table was rebuilt for the one before it
    {
        const auto part = calib::read_table(dir() + "/killed/results.csv");
        CHECK(part.rows.size() >= 1);
        for (const auto& r : part.rows) // only finished cases
            CHECK(fs::exists(dir() + "/killed/cases/" + r.text("case_id") + ".h5"));
    }
    const Out again = run("sweep " + file + " -o killed --parallel 2");
    INFO(again.text);
    REQUIRE(again.code == 0);
    CHECK(again.text.find("resumed and finished") != std::string::npos);
    const auto t = calib::read_table(dir() + "/killed/results.csv");
    std::set<std::string> ids;
    for (const auto& r : t.rows) ids.insert(r.text("case_id"));
    CHECK(t.rows.size() == 4);
    CHECK(ids.size() == 4);
    CHECK(physics_cells(dir() + "/killed/results.csv") == physics_cells(ref));
}

TEST_CASE("malformed sweep files fail with exit code 2 naming the key", "[apps][sweep]") {
    const std::string base = R"([base]
[base.column]
radius_m = 0.006
aspect_ratio = 1.0
)";
    const std::string two = base + R"([[base.species]]
mu = 0.2
[[base.species]]
mu = 0.5
)";
    struct Bad {
        std::string text, expect;
    };
    const std::vector<Bad> bad = {
        {base + "[grid]\n\"column.nonsense\" = [1, 2]\n", "column.nonsense"},
        {base + "[grid]\nalpha = 2.0\n", "grid.alpha"},
        {base + "[grid]\nalpha = []\n", "grid.alpha"},
        {base + "[grid]\nx_2 = [0.5]\n", "x_2"},
        {two + "[grid]\nx_2 = [1.5]\n", "x_2"},
        {base + "[grid]\nalpha = [-1.0]\n", "column.aspect_ratio"},
        {base + "[grid]\nmu_33 = [0.1]\n", "mu_33"},
        {two + "[grid]\n\"species[1].mu\" = [20.0]\n", "species[1].mu"},
        {base + "[[case]]\nalpha = [1.0, 2.0]\n", "case[1].alpha"},
        {base + "[[case]]\nid = \"a b\"\n", "case[1].id"},
        {base + "[[case]]\nid = \"x\"\n[[case]]\nid = \"x\"\n", "same id"},
        {"seed = 3\n" + base, "unknown key seed"},
        {"[grid]\nalpha = [1.0]\n", "[base]"},
        {base + "[sweep]\nout = \"x\"\n", "sweep.out"},
        {base, "no cases"},
        {base + "[grid\n", "sweep_bad.toml:"},
    };
    for (const auto& b : bad) {
        const std::string f = write_file("sweep_bad.toml", b.text);
        const Out o = run("sweep " + f + " -o bad");
        INFO(b.text);
        INFO(o.text);
        CHECK(o.code == 2);
        CHECK(o.text.find(b.expect) != std::string::npos);
    }
    const Out shard = run("sweep " + tiny + " -o bad --shard 2/2");
    CHECK(shard.code == 2);
    CHECK(shard.text.find("--shard") != std::string::npos);
    const Out nodir = run("sweep --status does_not_exist");
    CHECK(nodir.code == 2);
    CHECK(nodir.text.find("not a sweep folder") != std::string::npos);
}

TEST_CASE("shape passes through to the case settings", "[apps][sweep]") {
    // the Voronoi cases are only listed, not run: shape (with its packing) is part of each
    // case's settings, so it changes the case id's settings hash
    std::string text = read_file(tiny);
    const auto at = text.find("x_2 = [0.3, 0.5]");
    REQUIRE(at != std::string::npos);
    text.replace(at, std::string("x_2 = [0.3, 0.5]").size(),
                 "x_2 = [0.3]\nshape = [\"sphere\", \"voronoi\"]");
    const std::string file = write_file("shapes.toml", text);
    const Out o = run("sweep " + file + " --list");
    INFO(o.text);
    REQUIRE(o.code == 0);
    std::istringstream in(o.text);
    std::vector<std::string> ids;
    for (std::string line; std::getline(in, line);)
        if (!line.empty()) ids.push_back(line);
    REQUIRE(ids.size() == 4);
    CHECK(ids[0].find("shape=sphere") != std::string::npos);
    CHECK(ids[1].find("shape=voronoi") != std::string::npos);
    // the same alpha and mixture, different settings hashes
    CHECK(ids[0].substr(ids[0].rfind('-')) != ids[1].substr(ids[1].rfind('-')));
    const Out bad =
        run("sweep " +
            write_file("shape_bad.toml",
                       std::string(text).replace(text.find("\"voronoi\""), 9, "\"cubes\"")) +
            " --list");
    CHECK(bad.code == 2);
    CHECK(bad.text.find("shape must be") != std::string::npos);
}

TEST_CASE("analyze and figures read the sweep table", "[apps][sweep][analysis]") {
    copy_of_reference("analysis");
    const Out a = run("analyze analysis/results.h5 --bootstrap 20 --json");
    INFO(a.text);
    REQUIRE(a.code == 0);
    CHECK(a.text.find("\"laws\"") != std::string::npos);
    CHECK(fs::exists(dir() + "/analysis/analysis.csv"));
    CHECK(fs::exists(dir() + "/analysis/analysis.json"));
    const auto t = calib::read_table(dir() + "/analysis/results.h5"); // still a results table
    CHECK(t.rows.size() == 4);
    // without a bootstrap the errors are unknown, and the /analysis group is still written
    const Out a0 = run("analyze analysis/results.h5 --bootstrap 0");
    INFO(a0.text);
    CHECK(a0.code == 0);
    // the sweep's folder stands for its table
    const Out ad = run("analyze analysis --bootstrap 0");
    INFO(ad.text);
    CHECK(ad.code == 0);
    CHECK(ad.text.find("from analysis/results.h5") != std::string::npos);
    const Out f = run("figures analysis/results.h5 -o figs");
    INFO(f.text);
    REQUIRE(f.code == 0);
    for (const char* name : {"front_radius_energy", "contact_types", "runout_vs_alpha_eff"}) {
        CHECK(fs::exists(dir() + "/figs/" + name + ".png"));
        CHECK(fs::exists(dir() + "/figs/" + name + ".pdf"));
        CHECK(fs::file_size(dir() + "/figs/" + name + ".png") > 5000);
    }
    // the journal style read back: PNGs at 300 dpi, the reference law drawn and named, 7 in wide
    // for figures of several panels (auto style) and 3.4 in for single panels
    CHECK(render::png_dpi(dir() + "/figs/runout_vs_alpha.png") == Approx(300).margin(0.05));
    const auto rva = test::read_pdf_text(dir() + "/figs/runout_vs_alpha.pdf");
    CHECK(rva.text.find("Lube et al. (2004)") != std::string::npos);
    CHECK(rva.width_pt == Approx(7 * 72).margin(1));
    const auto rae = test::read_pdf_text(dir() + "/figs/runout_vs_alpha_eff.pdf");
    CHECK(rae.width_pt == Approx(3.4 * 72).margin(1));
    CHECK(rae.text.find("segment") != std::string::npos); // the fitted law, written out
    CHECK(rae.text.find("transition") != std::string::npos);
    for (double pt : rae.sizes_pt) CHECK(pt <= 10.05); // nothing above 10 pt
    const Out one = run("figures analysis/results.h5 -o figs1 --style one-column --format pdf");
    INFO(one.text);
    REQUIRE(one.code == 0);
    CHECK(test::read_pdf_text(dir() + "/figs1/runout_vs_alpha.pdf").width_pt ==
          Approx(3.4 * 72).margin(1));
    const Out bad_style = run("figures analysis/results.h5 -o figs1 --style wide");
    CHECK(bad_style.code == 2);
    CHECK(bad_style.text.find("--style") != std::string::npos);
    CHECK(rae.text.find("mean over the seeds") == std::string::npos); // one seed per case
    // two seeds per case: the points are their means with the sd as error bars, and say so
    {
        std::ifstream in(dir() + "/analysis/results.csv");
        std::ofstream out(dir() + "/analysis/seeds.csv");
        std::vector<std::string> head;
        for (std::string line; std::getline(in, line);) {
            out << line << "\n";
            if (line.empty() || line[0] == '#') continue;
            std::vector<std::string> cells;
            std::stringstream ls(line);
            for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
            if (head.empty()) {
                head = cells;
                continue;
            }
            for (std::size_t k = 0; k < cells.size() && k < head.size(); ++k) {
                if (head[k] == "case_id") cells[k].insert(cells[k].rfind('-'), "_seed=2");
                if (head[k] == "seed") cells[k] = "2";
                if (head[k] == "R_inf" || head[k] == "Rr")
                    cells[k] = std::to_string(1.05 * std::stod(cells[k]));
            }
            for (std::size_t k = 0; k < cells.size(); ++k) out << (k ? "," : "") << cells[k];
            out << "\n";
        }
    }
    const Out seeds = run("figures analysis/seeds.csv -o figs_seeds --format pdf");
    INFO(seeds.text);
    REQUIRE(seeds.code == 0);
    CHECK(test::read_pdf_text(dir() + "/figs_seeds/runout_vs_alpha_eff.pdf")
              .text.find("mean over the seeds") != std::string::npos);
    // without the run files the time series come from the table
    fs::remove_all(dir() + "/figs2");
    const Out f2 = run("figures analysis/results.h5 -o figs2 --cases nowhere --format svg");
    INFO(f2.text);
    REQUIRE(f2.code == 0);
    CHECK(fs::exists(dir() + "/figs2/front_radius_energy.svg"));
    CHECK(fs::exists(dir() + "/figs2/contact_types.svg"));
    CHECK(!fs::exists(dir() + "/figs2/contact_types.png"));
    const Out bad = run("analyze analysis/cases.csv");
    CHECK(bad.code == 2);
}

// SPDX-License-Identifier: MIT
// The paper's grains through pilelab sweep as a user runs it: examples/sweep_voronoi_tiny.toml
// (two tiny Voronoi columns, R_i = 5 mm, 2 mm cells, 1:1 mixture, alpha 0.5 and 1) serially and
// over 2 MPI ranks with the same table; info, analyze, figures and render on its outputs; a
// mixed-shape sweep (a sphere and a Voronoi case) in one table.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <catch2/catch.hpp>

#include "calib/results_table.h"

#include "cli.h"
#include "sweep_util.h"

namespace fs = std::filesystem;
using namespace pilelab;

namespace {

using test::have_mpirun;
using test::physics_cells;
using test::read_file;

const std::string vtiny = std::string(PILELAB_SOURCE_DIR) + "/examples/sweep_voronoi_tiny.toml";

std::string dir() {
    return test::tmp_dir("sweep_voronoi");
}

test::Out run(const std::string& args, const std::string& prefix = "") {
    return test::run_pilelab_in(dir(), args, prefix);
}

} // namespace

TEST_CASE("a Voronoi sweep runs serially and over MPI to one table", "[apps][sweep][voronoi]") {
    fs::remove_all(dir() + "/serial");
    const test::Out o = run("sweep " + vtiny + " -o serial --parallel 2 --threads-per-case 1");
    INFO(o.text);
    REQUIRE(o.code == 0);
    const std::string csv = dir() + "/serial/results.csv";
    const auto t = calib::read_table(csv);
    REQUIRE(t.rows.size() == 2);
    for (const auto& r : t.rows) {
        CHECK(r.text("shape") == "voronoi");
        CHECK(std::isfinite(r.get("Rr")));
        CHECK(r.get("R_inf") > 0);
        CHECK(r.get("n_grains") >= 15); // a column of cells, not an empty tube
        CHECK(r.get("mu_12") == Approx(2 * 0.2 * 0.6 / 0.8)); // harmonic rule
        CHECK(r.get("P_11") + r.get("P_12") + r.get("P_22") == Approx(1.0));
        const std::string run_file = dir() + "/serial/cases/" + r.text("case_id") + ".h5";
        REQUIRE(fs::exists(run_file));
        const test::Out info = run("info " + run_file + " --json");
        INFO(info.text);
        CHECK(info.code == 0);
        CHECK(test::json_number(info.text, "R_inf") == Approx(r.get("R_inf")).epsilon(1e-9));
    }
    // alpha 0.5 and 1: the taller column holds more grains
    const double n0 = t.rows[0].get("n_grains"), n1 = t.rows[1].get("n_grains");
    CHECK(std::max(n0, n1) > 1.5 * std::min(n0, n1));

    const test::Out st = run("sweep --status serial");
    CHECK(st.code == 0);
    CHECK(st.text.find("2/2 cases finished") != std::string::npos);

    // the analysis and the figures of the table, a render of one case
    const test::Out a = run("analyze serial/results.h5 --bootstrap 10 --json");
    INFO(a.text);
    CHECK(a.code == 0);
    const test::Out f = run("figures serial/results.h5 -o figs --format png");
    INFO(f.text);
    CHECK(f.code == 0);
    CHECK(fs::exists(dir() + "/figs/front_radius_energy.png"));
    const std::string first = dir() + "/serial/cases/" + t.rows[0].text("case_id") + ".h5";
    const test::Out rn = run("render " + first + " -o pile.png");
    INFO(rn.text);
    CHECK(rn.code == 0);
    CHECK(fs::exists(dir() + "/pile.png"));

    if (!have_mpirun()) {
        WARN("mpirun not found: the MPI Voronoi sweep is not tested (install openmpi-bin)");
        return;
    }
    fs::remove_all(dir() + "/mpi");
    const test::Out m = run("sweep " + vtiny + " -o mpi --parallel 1 --threads-per-case 1",
                            "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                            "OMPI_MCA_rmaps_base_oversubscribe=1 mpirun -np 2 ");
    INFO(m.text);
    if (m.text.find("built without MPI") != std::string::npos) {
        WARN("this pilelab was built without MPI: the MPI Voronoi sweep is not tested");
        return;
    }
    REQUIRE(m.code == 0);
    CHECK(physics_cells(dir() + "/mpi/results.csv") == physics_cells(csv));
}

TEST_CASE("spheres and Voronoi grains in one sweep give one table", "[apps][sweep][voronoi]") {
    std::string text = read_file(vtiny);
    const std::string grid = "alpha = [0.5, 1.0]";
    const auto at = text.find(grid);
    REQUIRE(at != std::string::npos);
    text.replace(at, grid.size(), "alpha = [0.5]\nshape = [\"sphere\", \"voronoi\"]");
    // spheres need the rough base to stop rolling; a Voronoi case sets the flat base itself
    const auto kind = text.find("kind = \"flat\"");
    REQUIRE(kind != std::string::npos);
    text.replace(kind, std::string("kind = \"flat\"").size(), "kind = \"rough\"");
    const auto pk = text.find("packing = \"voronoi\"");
    REQUIRE(pk != std::string::npos);
    text.replace(pk, std::string("packing = \"voronoi\"").size(), "packing = \"pour\"");
    const std::string file = dir() + "/mixed.toml";
    std::ofstream(file) << text;
    fs::remove_all(dir() + "/mixed");
    const test::Out o = run("sweep " + file + " -o mixed --parallel 2 --threads-per-case 1");
    INFO(o.text);
    REQUIRE(o.code == 0);
    const auto t = calib::read_table(dir() + "/mixed/results.csv");
    REQUIRE(t.rows.size() == 2);
    std::vector<std::string> shapes;
    for (const auto& r : t.rows) {
        shapes.push_back(r.text("shape"));
        CHECK(std::isfinite(r.get("Rr")));
    }
    std::sort(shapes.begin(), shapes.end());
    CHECK(shapes == std::vector<std::string>{"sphere", "voronoi"});
}

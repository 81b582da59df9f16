// SPDX-License-Identifier: MIT
// Import of LAMMPS custom dumps: units from ITEM: UNITS or the caller, types to fixed grains,
// gzip files, the last frame, and clear errors.
#include <filesystem>
#include <fstream>
#include <zlib.h>

#include <catch2/catch.hpp>

#include "data/lammps_dump.h"

using namespace pilelab;
namespace fs = std::filesystem;

namespace {

const char* frame = R"(ITEM: TIMESTEP
100
ITEM: NUMBER OF ATOMS
3
ITEM: BOX BOUNDS ff ff ff
-1 1
-1 1
0 2
ITEM: ATOMS id type radius x y z
3 1 0.1 0.5 0.0 0.3
1 2 0.1 0.0 0.0 0.1
2 1 0.11 -0.5 0.2 0.3
)";

std::string write(const std::string& name, const std::string& text, bool gz = false) {
    fs::create_directories(PILELAB_TEST_TMP);
    const std::string p = std::string(PILELAB_TEST_TMP) + "/" + name;
    if (gz) {
        gzFile f = gzopen(p.c_str(), "wb");
        gzwrite(f, text.data(), static_cast<unsigned>(text.size()));
        gzclose(f);
    } else {
        std::ofstream(p) << text;
    }
    return p;
}

} // namespace

TEST_CASE("a cgs dump becomes an SI packing ordered by id", "[data][dump]") {
    const std::string p = write("a.dump", frame);
    data::DumpInfo info;
    const sim::Packing pk = data::read_lammps_dump(p, "cgs", {2}, &info);
    REQUIRE(pk.x.size() == 3);
    CHECK(info.units == "cgs");
    CHECK(info.timestep == 100);
    CHECK(info.fixed == 1);
    CHECK(pk.fixed == std::vector<std::uint8_t>{1, 0, 0}); // ids 1, 2, 3
    CHECK(pk.r[1] == Approx(0.0011));
    CHECK(pk.x[2].x() == Approx(0.005));
    CHECK(pk.x[1].y() == Approx(0.002));
}

TEST_CASE("units come from ITEM: UNITS, gzip is read, the last frame wins", "[data][dump]") {
    const std::string two =
        std::string("ITEM: UNITS\ncgs\n") + frame +
        std::string(frame).replace(std::string(frame).find("0.5 0.0 0.3"), 11, "0.7 0.0 0.3");
    const std::string p = write("b.dump.gz", two, true);
    const sim::Packing pk = data::read_lammps_dump(p, "", {2});
    CHECK(pk.x[2].x() == Approx(0.007));
    CHECK_THROWS_WITH(data::read_lammps_dump(p, "si", {2}), Catch::Contains("ITEM: UNITS cgs"));
}

TEST_CASE("bad dumps give errors naming the file and line", "[data][dump]") {
    CHECK_THROWS_WITH(data::read_lammps_dump(write("c.dump", frame), "", {2}),
                      Catch::Contains("does not state its units"));
    CHECK_THROWS_WITH(data::read_lammps_dump(write("d.dump", frame), "real", {2}),
                      Catch::Contains("not supported"));
    std::string cut(frame);
    cut.resize(cut.size() - 20);
    CHECK_THROWS_WITH(data::read_lammps_dump(write("e.dump", cut), "si", {2}),
                      Catch::Contains("e.dump:"));
    std::string nocols(frame);
    nocols.replace(nocols.find("radius"), 6, "mass");
    CHECK_THROWS_WITH(data::read_lammps_dump(write("f.dump", nocols), "si", {2}),
                      Catch::Contains("radius (or diameter)"));
    CHECK_THROWS_WITH(data::read_lammps_dump(write("g.dump", "hello\n"), "si", {2}),
                      Catch::Contains("no ITEM: ATOMS"));
    CHECK_THROWS_WITH(data::read_lammps_dump("/nonexistent/x.dump", "si", {2}),
                      Catch::Contains("cannot open"));
}

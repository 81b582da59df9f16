// SPDX-License-Identifier: MIT
// Bad input, as a careless user gives it: one table of (command line -> exit code, a fragment of
// the message). Every case is refused with exit 2 naming the input, before any work (no file
// under the output name), and damaged or foreign run files are refused by every reader. The run
// files are damaged (with data/h5.h) copies of a real tiny run; the intact file is the control.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "data/h5.h"

#include "tests/apps/cli.h"

namespace fs = std::filesystem;
using pilelab::test::Out;

namespace {

std::string dir() {
    return pilelab::test::tmp_dir("bad_input");
}

Out run(const std::string& args) {
    return pilelab::test::run_pilelab_in(dir(), args);
}

void write(const std::string& name, const std::string& text) {
    std::ofstream(dir() + "/" + name) << text;
}

struct Case {
    const char* args;     ///< pilelab command line (in dir())
    int code;             ///< expected exit code
    const char* fragment; ///< expected in the message
};

void check_cases(const std::vector<Case>& cases) {
    for (const auto& c : cases) {
        const auto t0 = std::chrono::steady_clock::now();
        const Out o = run(c.args);
        const double s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        INFO("pilelab " << c.args << "\n-> exit " << o.code << " after " << s << " s:\n" << o.text);
        CHECK(o.code == c.code);
        CHECK(o.text.find(c.fragment) != std::string::npos);
        CHECK(o.text.find("Sanitizer") == std::string::npos); // no ASan/UBSan report
        CHECK(o.text.find("runtime error") == std::string::npos);
    }
}

/// A tiny column (R_i = 4 mm, ~20 grains) that finishes in a few seconds and writes a
/// checkpoint at every observation, so its run file holds a /checkpoint group.
const char* tiny = R"(seed = 3
[column]
radius_m = 0.004
aspect_ratio = 1.0
[base]
kind = "flat"
[time]
t_end_s = 0.05
stop_when_halted = false
[output]
snapshot_interval_s = 0.02
checkpoint_interval_wall_s = 1e-6
)";

using pilelab::data::H5File;

/// Opens the copy `to` of `from` (in dir()) for writing.
H5File copy_for_damage(const std::string& from, const std::string& to) {
    fs::copy_file(dir() + "/" + from, dir() + "/" + to, fs::copy_options::overwrite_existing);
    H5File f(dir() + "/" + to, H5File::Mode::read_write);
    if (to.size() > 5 && to.substr(to.size() - 5) == ".ckpt") // as a checkpoint is written
        f.attr("/", "status", std::string("checkpoint"));
    return f;
}

/// Rewrites a dataset with `edit` applied to its values and dims.
template <class T, class F>
void edit(H5File& f, const std::string& dset, F edit) {
    std::vector<hsize_t> dims;
    std::vector<T> v = f.read<T>(dset, &dims);
    edit(v, dims);
    f.remove(dset);
    f.write(dset, v, dims);
}

/// Keeps the first `keep` rows of a dataset.
template <class T>
void cut(H5File& f, const std::string& dset, std::size_t keep) {
    edit<T>(f, dset, [&](std::vector<T>& v, std::vector<hsize_t>& d) {
        std::size_t row = 1;
        for (std::size_t k = 1; k < d.size(); ++k) row *= d[k];
        v.resize(keep * row);
        d[0] = keep;
    });
}

template <class T>
void set_first(H5File& f, const std::string& dset, T value) {
    edit<T>(f, dset, [&](std::vector<T>& v, std::vector<hsize_t>&) { v.at(0) = value; });
}

void delete_attr(H5File& f, const std::string& obj, const std::string& name) {
    REQUIRE(H5Adelete_by_name(f.id(), obj.c_str(), name.c_str(), H5P_DEFAULT) >= 0);
}

std::size_t rows(const std::string& file, const std::string& dset) {
    return H5File(dir() + "/" + file, H5File::Mode::read).dims(dset)[0];
}

} // namespace

TEST_CASE("bad settings, options and paths exit with 2 before any work", "[apps][bad_input]") {
    write("nan_alpha.toml", "[column]\naspect_ratio = nan\n");
    write("nan_dt.toml", "[time]\ndt_s = nan\n");
    write("inf_t.toml", "[time]\nt_end_s = inf\n");
    write("huge_alpha.toml", "[column]\naspect_ratio = 1e308\n");
    write("huge_density.toml", "[[species]]\ndensity_kg_m3 = 1e308\n");
    write("huge_t_end.toml", "[time]\nt_end_s = 1e308\n");
    write("tiny_grains.toml", "[grains]\ndiameter_m = 1e-6\n");
    write("big_tube.toml", "[column]\nradius_m = 2.0\nheight_m = 2.0\n");
    write("sort.toml", "[neighbor]\nsort_every = 99999999999\n");
    write("empty.toml", "");
    write("blank.toml", "  \n\n");
    fs::create_directories(dir() + "/adir.toml");
    fs::create_directories(dir() + "/outdir");
    write("grid.toml", "[base]\n[grid]\nseed = [1,2,3,4,5,6,7,8,9,10]\n"
                       "alpha = [1,2,3,4,5,6,7,8,9,10]\nmu_11 = [0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,"
                       "0.9,1.0]\nmu_w = [0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0]\n"
                       "d = [0.002,0.003,0.004,0.005,0.006,0.007,0.008,0.009,0.01,0.011]\n"
                       "R_i = [0.02,0.03,0.04,0.05,0.06,0.07,0.08,0.09,0.1,0.11]\n");
    write("grid_species.toml", "[base]\n[grid]\n\"species[3].mu\" = [0.2, 0.3]\n");
    write("grid_big_case.toml", "[base]\n[grid]\nd = [1e-5]\n");
    // LAMMPS dumps: a header that promises more atoms than the file holds, a NaN coordinate
    const std::string dump_head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n";
    const std::string dump_atoms = "ITEM: BOX BOUNDS pp pp pp\n-1 1\n-1 1\n0 1\n"
                                   "ITEM: ATOMS id type radius x y z\n";
    write("huge.dump", dump_head + "99999999999\n" + dump_atoms + "1 1 0.001 0 0 0.001\n");
    write("nanx.dump",
          dump_head + "2\n" + dump_atoms + "1 1 0.001 nan 0 0.001\n2 1 0.001 0.003 0 0.001\n");
    write("dump.toml", "[column]\npacking = \"file\"\nfile = \"huge.dump\"\nfile_units = \"si\"\n"
                       "file_fixed_types = []\n[base]\nkind = \"flat\"\n");
    // issue 18, second pass (CLI and vision): the fixtures in h18/ (the other test case removes
    // the run files of dir() itself)
    fs::create_directories(dir() + "/h18/ts");
    fs::create_directories(dir() + "/h18/cf");
    write("h18/tiny.toml", tiny);
    write("h18/sweep.toml", "[base]\n[grid]\nseed = [1, 2]\n");
    write("h18/header_only.csv", "case_id,alpha,Rr\n");
    write("h18/hex.csv", "trial,theta_s_deg\n1,0x1A\n");
    write("h18/extra.csv", "trial,theta_s_deg\n1,25,7\n");
    write("h18/snap.toml", "[output]\nsnapshot_interval_s = 1e-12\n");
    write("h18/snap_dt.toml", "[time]\ndt_s = 1e-5\n[output]\nsnapshot_interval_s = 1e-6\n");
    {
        const Out r = run("simulate h18/tiny.toml -o h18/run.h5 --quiet --threads 1");
        if (r.code != 0) FAIL(r.text);
        auto ts = copy_for_damage("h18/run.h5", "h18/ts/c1.h5");
        cut<double>(ts, "/timeseries/ke_mean_J", 1);
        auto cf = copy_for_damage("h18/run.h5", "h18/cf/c1.h5");
        cut<double>(cf, "/timeseries/contact_fraction", 1);
        write("h18/results.csv", "case_id,alpha\nc1,1\n");
    }
    {
        // a JPEG cut at 60 % with its end-of-image marker put back, and one with 10 % of its
        // middle overwritten: OpenCV decodes both (libjpeg only warns on stderr)
        cv::Mat img(240, 320, CV_8UC3);
        cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
        cv::circle(img, {160, 120}, 60, cv::Scalar(200, 200, 200), -1);
        REQUIRE(cv::imwrite(dir() + "/h18/pile.jpg", img));
        REQUIRE(cv::imwrite(dir() + "/h18/pile.png", img));
        std::ifstream in(dir() + "/h18/pile.jpg", std::ios::binary);
        const std::string jpg{std::istreambuf_iterator<char>(in), {}};
        std::ofstream(dir() + "/h18/eoi.jpg", std::ios::binary)
            << jpg.substr(0, jpg.size() * 6 / 10) << "\xFF\xD9";
        std::string noisy = jpg;
        std::mt19937 rng(18);
        for (std::size_t k = noisy.size() / 2; k < noisy.size() * 6 / 10; ++k)
            noisy[k] = static_cast<char>(rng() & 0xFF);
        std::ofstream(dir() + "/h18/noisy.jpg", std::ios::binary) << noisy;
        std::ifstream pin(dir() + "/h18/pile.png", std::ios::binary);
        const std::string png{std::istreambuf_iterator<char>(pin), {}};
        std::ofstream(dir() + "/h18/cut.png", std::ios::binary) << png.substr(0, png.size() / 2);
    }
    check_cases({
        {"simulate dump.toml -o t.h5", 2, "huge.dump:10: file ends after 1 of 99999999999 atoms"},
        {"simulate dump.toml --set column.file=nanx.dump -o t.h5", 2,
         "nanx.dump: grain 0 has a radius or position that is not a finite"},
        {"analyze x.csv --beta nan", 2, "--beta: must be a number in"},
        {"analyze x.csv --min-height-d nan", 2, "--min-height-d: must be a number in"},
        {"render x.h5 --fps nan", 2, "--fps: must be a number in"},
        {"simulate nan_alpha.toml", 2, "column.aspect_ratio: must be a finite number"},
        {"simulate nan_dt.toml", 2, "time.dt_s: must be a finite number"},
        {"simulate inf_t.toml", 2, "time.t_end_s: must be a finite number"},
        {"simulate huge_alpha.toml", 2, "column.aspect_ratio: must be in (0, 10000]"},
        {"simulate huge_density.toml", 2, "species[1].density_kg_m3: must be in"},
        {"simulate huge_t_end.toml", 2, "time.t_end_s: must be in"},
        {"simulate sort.toml", 2, "neighbor.sort_every: integer out of range"},
        {"simulate tiny_grains.toml -o t.h5", 2, "refusing a run of more than"},
        {"simulate big_tube.toml -o t.h5", 2, "work estimate: ~"},
        {"demo --set 'species[99999999999].mu=0.3' -o t.h5", 2, "species[N] with N a number"},
        {"demo --set 'species[17].mu=0.3' -o t.h5", 2, "at most 16 species"},
        {"demo --set 'species[9].mu=0.3' -o t.h5", 2,
         "species[9] does not exist: the configuration has 2 [[species]]"},
        {"demo --set 'species[0].mu=0.3' -o t.h5", 2, "numbered from 1"},
        {"demo --set time.dt_s=nan -o t.h5", 2, "time.dt_s: must be a finite number"},
        {"sweep grid.toml -o g --list", 2, "more than 100000 cases"},
        {"sweep grid_species.toml -o g --list", 2, "species[3] does not exist"},
        {"sweep grid_big_case.toml -o g --list", 2, "refusing a run of more than"},
        {"simulate empty.toml", 2, "empty.toml: the configuration file is empty"},
        {"simulate blank.toml", 2, "blank.toml: the configuration file is empty"},
        {"simulate adir.toml", 2, "adir.toml: is a folder, not a configuration file"},
        {"simulate missing.toml", 2, "missing.toml: no such configuration file"},
        {"sweep empty.toml -o g", 2, "empty.toml: the sweep file is empty"},
        {"demo -o nodir/x.h5", 2, "the output folder nodir does not exist"},
        {"demo -o /proc/x.h5", 2, "cannot write in the output folder /proc"},
        {"demo -o empty.toml/x.h5", 2, "empty.toml is not a folder"},
        {"demo -o outdir", 2, "outdir: is a folder"},
        {"simulate --nonsense", 2, "nonsense"},
        {"demo --threads abc", 2, "abc"},
        {"demo --threads -1", 2, "--threads: expected a thread count (0 = all cores)"},
        {"demo --threads 1e9", 2, "a whole number from 0 to 4096, got 1e9"},
        {"sweep grid.toml -o g --parallel -1", 2, "--parallel: expected a number of cases"},
        {"analyze x.csv --bootstrap -3", 2, "--bootstrap: expected a number of resamples"},
        {"analyze outdir", 2, "outdir: a folder without results.h5 or results.csv"},
        {"bench --grains x", 2, "x"},
        {"demo --shape cube", 2, "cube"},
        // issue 18, second pass (CLI and vision)
        {"simulate h18/tiny.toml -o ''", 2, "-o: the output file name is empty"},
        {"sweep h18/sweep.toml -o empty.toml", 2, "-o empty.toml: is a file, not a folder"},
        {"sweep h18/sweep.toml -o /proc/sw", 2,
         "-o /proc/sw: cannot create the sweep folder in /proc"},
        {"sweep h18/sweep.toml -o g --list --shard abc", 2, "--shard abc: expected i/n"},
        {"sweep h18/sweep.toml -o g --list --shard 2/2", 2, "--shard 2/2: expected i/n"},
        {"sweep h18/sweep.toml -o g --list --shard 1/2", 0, ""}, // the control
        {"sweep h18/sweep.toml -o g --list --order sideways", 2, "--order: sideways not in"},
        {"sweep h18/sweep.toml -o g --list --order shortest", 0, ""}, // the control
        {"analyze h18/header_only.csv -o h18/an", 2, "h18/header_only.csv: no rows"},
        {"figures h18/results.csv -o h18/figs --cases h18/ts", 2,
         "a damaged case run file: h18/ts/c1.h5:/timeseries/ke_mean_J"},
        {"figures h18/results.csv -o h18/figs --cases h18/cf", 2,
         "a damaged case run file: h18/cf/c1.h5:/timeseries/contact_fraction"},
        {"measure-pile h18/eoi.jpg --px-per-mm 4", 2,
         "h18/eoi.jpg: damaged JPEG (libjpeg: Corrupt JPEG data"},
        {"measure-pile h18/noisy.jpg --px-per-mm 4", 2, "h18/noisy.jpg: damaged JPEG (libjpeg:"},
        {"measure-pile h18/cut.png --px-per-mm 4", 2, "h18/cut.png: cannot read the image"},
        {"tilt h18/hex.csv", 2, "h18/hex.csv:2: not an angle in degrees (a decimal number)"},
        {"tilt h18/extra.csv", 2, "h18/extra.csv:2: 3 cells, expected 2 as in the header"},
        {"bench --job lab --t-end nan", 2, "--t-end: must be a number in"},
        {"bench --grains -5", 2, "--grains: must be a number in [1, 2e+07], got -5"},
        {"bench --grains 5000,-5", 2, "--grains: must be a number in [1, 2e+07], got -5"},
        {"demo --set output.snapshot_interval_s=1e-12 -o t.h5", 2,
         "output.snapshot_interval_s: must be 0 (the first and last only) or at least"},
        {"simulate h18/snap.toml -o t.h5", 2, "at least output.observe_interval_s = 0.001 s"},
        {"simulate h18/snap_dt.toml -o t.h5", 2,
         "(snapshots are taken at observations), got 1e-06"},
    });
    // nothing was written under any output name, and no .part/.ckpt was left
    for (const char* f : {"t.h5", "t.h5.part", "t.h5.ckpt", "outdir.part", "outdir.ckpt", "g"})
        CHECK_FALSE(fs::exists(dir() + "/" + f));
    for (const char* f : {"tiny.h5", "h18/tiny.h5", "h18/an", "h18/figs"})
        CHECK_FALSE(fs::exists(dir() + "/" + f)); // issue 18, second pass
}

TEST_CASE("damaged and foreign run files are refused by every reader", "[apps][bad_input]") {
    write("tiny.toml", tiny);
    for (const auto& e : fs::directory_iterator(dir()))
        if (e.path().extension() == ".h5" || e.path().extension() == ".ckpt" ||
            e.path().extension() == ".part")
            fs::remove(e.path());
    const Out ok = run("simulate tiny.toml -o good.h5 --quiet --threads 1");
    if (ok.code != 0) FAIL(ok.text);
    // a checkpoint: the finished file holds the last /checkpoint; as NAME.h5.ckpt it resumes
    copy_for_damage("good.h5", "ck.h5.ckpt"); // intact
    write("zero.h5", "");
    write("random.h5", std::string(4096, 'x'));
    std::ofstream(dir() + "/zero_ck.h5.ckpt").close();
    const double nan = std::numeric_limits<double>::quiet_NaN();
    copy_for_damage("good.h5", "foreign.h5").attr("/", "format", std::string("netcdf"));
    {
        auto f = copy_for_damage("good.h5", "noattr.h5");
        delete_attr(f, "/provenance", "host");
    }
    {
        auto f = copy_for_damage("good.h5", "nores.h5");
        delete_attr(f, "/results", "R_inf");
    }
    {
        auto f = copy_for_damage("good.h5", "nanr.h5");
        set_first<double>(f, "/static/grains/radius_m", nan);
    }
    {
        auto f = copy_for_damage("good.h5", "sp255.h5");
        set_first<std::uint8_t>(f, "/static/grains/species", 255);
    }
    {
        auto f = copy_for_damage("good.h5", "shortr.h5");
        cut<double>(f, "/static/grains/radius_m", 3);
    }
    {
        auto f = copy_for_damage("good.h5", "snapshape.h5");
        edit<double>(f, "/snapshots/position_m", [](std::vector<double>& v, auto& d) {
            d[1] = 2; // two grains per snapshot instead of all
            v.resize(d[0] * d[1] * d[2]);
        });
    }
    const std::size_t n = rows("good.h5", "/checkpoint/m_kg");
    const std::size_t np = rows("good.h5", "/checkpoint/contacts/fn_N");
    REQUIRE(n > 5);
    REQUIRE(np > 0);
    {
        auto f = copy_for_damage("good.h5", "ck_ke.h5.ckpt");
        cut<double>(f, "/timeseries/ke_mean_J", 1);
    }
    {
        auto f = copy_for_damage("good.h5", "ck_mass.h5.ckpt");
        cut<double>(f, "/checkpoint/m_kg", 2);
    }
    {
        auto f = copy_for_damage("good.h5", "ck_r.h5.ckpt");
        cut<double>(f, "/checkpoint/r_m", n - 1);
    }
    {
        auto f = copy_for_damage("good.h5", "ck_pairs.h5.ckpt");
        edit<double>(f, "/checkpoint/contacts/xi_m", [](std::vector<double>& v, auto& d) {
            d[0] += 5; // more tangential springs than pairs
            v.resize(d[0] * d[1]);
        });
    }
    {
        auto f = copy_for_damage("good.h5", "ck_pairid.h5.ckpt");
        set_first<std::uint32_t>(f, "/checkpoint/contacts/key", 4000000);
    }
    {
        auto f = copy_for_damage("good.h5", "ck_sp.h5.ckpt");
        set_first<std::uint8_t>(f, "/checkpoint/species", 255);
    }
    {
        auto f = copy_for_damage("good.h5", "ck_nan.h5.ckpt");
        set_first<double>(f, "/checkpoint/x_m", nan);
    }
    {
        auto f = copy_for_damage("good.h5", "ck_mobile.h5.ckpt");
        cut<std::uint8_t>(f, "/checkpoint/mobile", n - 3);
    }
    // the checkpoint's scalars and orientations, and a result that is not a number
    copy_for_damage("good.h5", "ck_tnan.h5.ckpt").attr("/checkpoint", "t_s", nan);
    copy_for_damage("good.h5", "ck_steps.h5.ckpt").attr("/checkpoint", "steps", std::int64_t{-5});
    copy_for_damage("good.h5", "ck_snaps.h5.ckpt")
        .attr("/checkpoint", "snapshots", std::int64_t{1000000000});
    copy_for_damage("good.h5", "ck_tube.h5.ckpt").attr("/checkpoint", "tube_radius_m", 0.0);
    {
        auto f = copy_for_damage("good.h5", "ck_q0.h5.ckpt");
        edit<double>(f, "/checkpoint/q_wxyz", [](std::vector<double>& v, auto&) {
            std::fill(v.begin(), v.begin() + 4, 0.0); // grain 0: no orientation
        });
    }
    copy_for_damage("good.h5", "resnan.h5").attr("/results", "R_inf", nan);
    check_cases({
        {"info good.h5", 0, "complete"},       // the control: intact copies read fine
        {"render good.h5 -o good.png", 0, ""}, // (render draws it)
        {"info ck.h5", 0, "checkpoint at t"},
        {"info ck.h5 --json", 0, "\"status\": \"checkpoint\""},
        {"info zero.h5", 2, "zero.h5: not an HDF5 file"},
        {"info random.h5", 2, "random.h5: not an HDF5 file"},
        {"info foreign.h5", 2, "not a pilelab run file"},
        {"info noattr.h5", 2, "/provenance: attribute host missing"},
        {"info nores.h5", 2, "/results: attribute R_inf missing"},
        {"info nores.h5 --json", 2, "/results: attribute R_inf missing"},
        {"render nanr.h5 -o x.png", 2, "/static/grains/radius_m: value 0 is not a positive"},
        {"render sp255.h5 -o x.png", 2, "/static/grains/species: grain 0 has species 255"},
        {"render shortr.h5 -o x.png", 2, "/static/grains/radius_m: 3 values, expected"},
        {"render snapshape.h5 -o x.png", 2, "/snapshots/position_m: shape does not match"},
        // info and export check the same against the header (info read none of it before)
        {"info nanr.h5", 2, "/static/grains/radius_m: value 0 is not a positive"},
        {"info sp255.h5 --json", 2, "/static/grains/species: grain 0 has species 255"},
        {"info snapshape.h5", 2, "/snapshots/position_m: shape does not match"},
        {"export snapshape.h5 --vtk vtk_x", 2, "/snapshots/position_m: shape does not match"},
        {"simulate --resume zero.h5", 2, "zero.h5: not an HDF5 file"},
        {"simulate --resume random.h5", 2, "not an HDF5 file"},
        {"simulate --resume foreign.h5", 2, "not a pilelab run file"},
        {"simulate --resume good.h5", 2, "good.h5 has finished; there is nothing to resume"},
        {"simulate --resume zero_ck.h5", 2, "zero_ck.h5.ckpt: not an HDF5 file"},
        {"info ck_ke.h5", 2, "/timeseries/ke_mean_J: 1 values, expected"},
        {"simulate --resume ck_ke.h5", 2, "/timeseries/ke_mean_J: 1 values, expected"},
        {"simulate --resume ck_mass.h5", 2, "/checkpoint/m_kg: 2 values, expected"},
        {"simulate --resume ck_r.h5", 2, "/checkpoint/r_m:"},
        {"simulate --resume ck_pairs.h5", 2, "/checkpoint/contacts/xi_m:"},
        {"simulate --resume ck_pairid.h5", 2,
         "/checkpoint/contacts/key: contact 0 names grains 4000000"},
        {"simulate --resume ck_sp.h5", 2, "/checkpoint/species: grain 0 has species 255"},
        {"simulate --resume ck_nan.h5", 2, "/checkpoint/x_m: value 0 is not finite"},
        {"simulate --resume ck_mobile.h5", 2, "/checkpoint/mobile:"},
        {"simulate --resume ck_tnan.h5", 2, "/checkpoint@t_s: expected a finite number >= 0"},
        {"info ck_tnan.h5", 2, "/checkpoint@t_s: expected a finite number >= 0"},
        {"simulate --resume ck_steps.h5", 2, "/checkpoint@steps: expected a count >= 0"},
        {"simulate --resume ck_snaps.h5", 2, "/checkpoint@snapshots: expected at most one"},
        {"simulate --resume ck_tube.h5", 2, "/checkpoint@tube_radius_m: expected a radius > 0"},
        {"simulate --resume ck_q0.h5", 2, "/checkpoint/q_wxyz: grain 0 has an orientation of"},
        {"info resnan.h5", 2, "/results@R_inf: not a finite number"},
        {"info resnan.h5 --json", 2, "/results@R_inf: not a finite number"},
    });
    for (const char* f : {"ck_mass.h5", "ck_nan.h5", "ck_sp.h5", "ck_tnan.h5", "ck_q0.h5", "x.png",
                          "vtk_x/snapshape.pvd"})
        CHECK_FALSE(fs::exists(dir() + "/" + f)); // a refused resume writes nothing final
}

TEST_CASE("bad tilt readings, photos and scales exit with 2", "[apps][bad_input][vision]") {
    write("header_only.csv", "trial,theta_s_deg\n");
    write("suffix.csv", "trial,theta_s_deg\n1,45abc\n");
    write("good_tilt.csv", "trial,theta_s_deg\n1,25\n2,26\n");
    cv::Mat img(240, 320, CV_8UC3, cv::Scalar(40, 120, 200));
    cv::circle(img, {160, 120}, 60, cv::Scalar(200, 200, 200), -1);
    REQUIRE(cv::imwrite(dir() + "/pile.jpg", img));
    const auto size = fs::file_size(dir() + "/pile.jpg");
    fs::copy_file(dir() + "/pile.jpg", dir() + "/cut.jpg", fs::copy_options::overwrite_existing);
    fs::resize_file(dir() + "/cut.jpg", size / 2);
    check_cases({
        {"tilt good_tilt.csv", 0, "theta_s"}, // the control
        {"tilt header_only.csv", 2, "header_only.csv: no readings"},
        {"tilt suffix.csv", 2, "not an angle in degrees"},
        {"measure-pile cut.jpg --px-per-mm 4", 2, "cut.jpg: a truncated JPEG"},
        {"measure-pile pile.jpg --px-per-mm abc", 2, "positive number of px per mm, got abc"},
        {"measure-pile pile.jpg --px-per-mm -1", 2, "positive number of px per mm, got -1"},
        {"measure-pile pile.jpg --px-per-mm 0", 2, "positive number of px per mm, got 0"},
        {"measure-pile pile.jpg --px-per-mm nan", 2, "positive number of px per mm, got nan"},
    });
}

// SPDX-License-Identifier: MIT
// lab_photos: draws the "lab photos" of the lab_workflow example with the synthetic photo
// generator of vision/ (vision/synth.h, the one its tests and benchmark use): for every pile of
// a CSV (id, material, R_i_mm, H_i_mm, R_inf_mm, seed) a photo of the deposit on paper with a
// printed ArUco marker (DICT_4X4_50, id 7, 40 mm) and a photo of the filled tube before the
// lift, plus the manifest that `pilelab measure-pile --manifest` reads and the drawn truth.
//   lab_photos piles.csv OUTDIR
// Writes OUTDIR/<id>.jpg, OUTDIR/<id>_tube.jpg, OUTDIR/manifest.csv, OUTDIR/truth.csv.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "data/experiment_table.h"
#include "vision/synth.h"

namespace fs = std::filesystem;
namespace vs = pilelab::vision::synth;

namespace {

double number(const pilelab::data::CsvTable& t, const std::vector<std::string>& row,
              const char* col) {
    const int c = t.column(col);
    if (c < 0) throw std::runtime_error(t.path + ": missing column " + col);
    try {
        return std::stod(row[static_cast<std::size_t>(c)]);
    } catch (const std::exception&) {
        throw std::runtime_error(t.path + ": column " + col + ": not a number: \"" +
                                 row[static_cast<std::size_t>(c)] + "\"");
    }
}

std::string text(const pilelab::data::CsvTable& t, const std::vector<std::string>& row,
                 const char* col) {
    const int c = t.column(col);
    if (c < 0) throw std::runtime_error(t.path + ": missing column " + col);
    return row[static_cast<std::size_t>(c)];
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 3) {
        std::fprintf(stderr, "usage: lab_photos piles.csv OUTDIR\n"
                             "  piles.csv columns: id, material (glass | sand | a glass:sand "
                             "ratio such as 1:1), R_i_mm, H_i_mm, R_inf_mm, seed\n");
        return 2;
    }
    try {
        const auto t = pilelab::data::read_csv(argv[1]);
        const fs::path out = argv[2];
        fs::create_directories(out);
        std::ofstream man(out / "manifest.csv"), truth(out / "truth.csv");
        man << "photo,id,material,base_material,R_i_mm,H_i_mm,marker,before\n";
        truth << "# lab_photos: the drawn piles (truth of the synthetic photos)\n"
                 "id,R_inf_mm,r0_mm,r1_mm,r2_mm,r3_mm,r4_mm,r5_mm,r6_mm,r7_mm\n";
        for (const auto& row : t.rows) {
            const std::string id = text(t, row, "id"), material = text(t, row, "material");
            vs::PileScene sc;
            sc.image_size = {1600, 1200};
            sc.px_per_mm = 4.5;
            sc.R_i_mm = number(t, row, "R_i_mm");
            sc.R_mean_mm = number(t, row, "R_inf_mm");
            sc.lobes = 0.04;
            sc.grain = material == "glass"
                           ? vs::Grain::glass
                           : (material == "sand" ? vs::Grain::sand : vs::Grain::mixture);
            sc.tilt_deg = 8; // a hand-held camera, not quite vertical
            sc.azimuth_deg = 30;
            std::mt19937_64 rng(static_cast<std::uint64_t>(number(t, row, "seed")));
            const vs::SynthPile p = vs::make_pile_photo(sc, rng, true);
            const std::string photo = id + ".jpg", tube = id + "_tube.jpg";
            if (!cv::imwrite((out / photo).string(), p.photo) ||
                !cv::imwrite((out / tube).string(), p.before))
                throw std::runtime_error("cannot write " + (out / photo).string());
            man << photo << "," << id << "," << material << ",paper," << sc.R_i_mm << ","
                << number(t, row, "H_i_mm") << ",7:40," << tube << "\n";
            truth << id << "," << p.truth.R_inf_mm;
            for (double r : p.truth.radii_mm) truth << "," << r;
            truth << "\n";
            std::printf("lab_photos: %s (R_inf %.1f mm)\n", (out / photo).string().c_str(),
                        p.truth.R_inf_mm);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "lab_photos: %s\n", e.what());
        return 2;
    }
    return 0;
}

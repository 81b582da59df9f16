// SPDX-License-Identifier: MIT
#include "data/lammps_dump.h"

#include <algorithm>
#include <cstdlib>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <zlib.h>

namespace pilelab::data {
namespace {

/// Line reader over plain or gzip files (zlib reads both).
class Lines {
public:
    explicit Lines(const std::string& path) : path_(path), f_(gzopen(path.c_str(), "rb")) {
        if (!f_) throw std::runtime_error(path + ": cannot open the packing file");
        gzbuffer(f_, 1 << 17);
    }
    ~Lines() {
        if (f_) gzclose(f_);
    }
    Lines(const Lines&) = delete;
    Lines& operator=(const Lines&) = delete;
    bool next(std::string& line) {
        line.clear();
        char buf[4096];
        while (gzgets(f_, buf, sizeof buf)) {
            line += buf;
            if (!line.empty() && line.back() == '\n') {
                line.pop_back();
                ++no_;
                return true;
            }
        }
        if (!line.empty()) {
            ++no_;
            return true;
        }
        return false;
    }
    [[noreturn]] void fail(const std::string& what) const {
        throw std::runtime_error(path_ + ":" + std::to_string(no_) + ": " + what);
    }

private:
    std::string path_;
    gzFile f_;
    long no_ = 0;
};

} // namespace

sim::Packing read_lammps_dump(const std::string& path, const std::string& units_hint,
                              const std::vector<int>& fixed_types, DumpInfo* info) {
    Lines in(path);
    std::string line, file_units;
    std::size_t n_atoms = 0; // as the last ITEM: NUMBER OF ATOMS says
    struct Atom {
        long long id;
        int type;
        double r, x, y, z;
    };
    std::vector<Atom> atoms;
    long long timestep = 0;
    bool have_frame = false;
    while (in.next(line)) {
        if (line.rfind("ITEM: UNITS", 0) == 0) {
            if (!in.next(line)) in.fail("expected the units after ITEM: UNITS");
            std::istringstream s(line);
            s >> file_units;
        } else if (line.rfind("ITEM: TIMESTEP", 0) == 0) {
            if (!in.next(line)) in.fail("expected a timestep after ITEM: TIMESTEP");
            timestep = std::atoll(line.c_str());
        } else if (line.rfind("ITEM: NUMBER OF ATOMS", 0) == 0) {
            if (!in.next(line)) in.fail("expected the number of atoms");
            const long long n = std::atoll(line.c_str());
            if (n <= 0) in.fail("the number of atoms must be positive, got \"" + line + "\"");
            n_atoms = static_cast<std::size_t>(n);
            atoms.clear();
            // the header is input: reserve at most 2^20 atoms ahead (the list grows past that
            // as atoms are read; a header claiming 1e11 atoms no longer sizes the allocation)
            atoms.reserve(static_cast<std::size_t>(std::min<long long>(n, 1 << 20)));
        } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
            std::istringstream h(line.substr(11));
            std::vector<std::string> cols;
            for (std::string c; h >> c;) cols.push_back(c);
            auto col = [&](const std::string& name) {
                const auto it = std::find(cols.begin(), cols.end(), name);
                return it == cols.end() ? -1 : static_cast<int>(it - cols.begin());
            };
            const int ci = col("id"), ct = col("type"), cx = col("x"), cy = col("y"), cz = col("z");
            int cr = col("radius");
            const int cd = col("diameter");
            if (ci < 0 || cx < 0 || cy < 0 || cz < 0 || (cr < 0 && cd < 0))
                in.fail("ITEM: ATOMS must list id, x, y, z and radius (or diameter); got \"" +
                        line + "\"");
            const std::size_t n = n_atoms;
            std::vector<double> v(cols.size());
            for (std::size_t k = 0; k < n; ++k) {
                if (!in.next(line))
                    in.fail("file ends after " + std::to_string(k) + " of " + std::to_string(n) +
                            " atoms");
                const char* p = line.c_str();
                for (std::size_t c = 0; c < cols.size(); ++c) {
                    char* e = nullptr;
                    v[c] = std::strtod(p, &e);
                    if (e == p) in.fail("expected " + std::to_string(cols.size()) + " numbers");
                    p = e;
                }
                const double r = cr >= 0 ? v[static_cast<std::size_t>(cr)]
                                         : 0.5 * v[static_cast<std::size_t>(cd)];
                if (!(r > 0)) in.fail("radius must be positive");
                atoms.push_back({static_cast<long long>(v[static_cast<std::size_t>(ci)]),
                                 ct >= 0 ? static_cast<int>(v[static_cast<std::size_t>(ct)]) : 1, r,
                                 v[static_cast<std::size_t>(cx)], v[static_cast<std::size_t>(cy)],
                                 v[static_cast<std::size_t>(cz)]});
            }
            have_frame = true;
        }
    }
    if (!have_frame) in.fail("no ITEM: ATOMS frame found: not a LAMMPS custom dump");
    std::string units = units_hint;
    if (!file_units.empty()) {
        if (!units.empty() && units != file_units)
            throw std::runtime_error(path + ": the dump says ITEM: UNITS " + file_units +
                                     " but column.file_units = \"" + units + "\"");
        units = file_units;
    }
    if (units.empty())
        throw std::runtime_error(path + ": the dump does not state its units (no ITEM: UNITS); "
                                        "set column.file_units = \"cgs\" or \"si\"");
    double scale = 1.0;
    if (units == "cgs")
        scale = 0.01;
    else if (units != "si")
        throw std::runtime_error(path + ": units \"" + units + "\" are not supported (si, cgs)");
    std::sort(atoms.begin(), atoms.end(), [](const Atom& a, const Atom& b) { return a.id < b.id; });
    for (std::size_t k = 1; k < atoms.size(); ++k)
        if (atoms[k].id == atoms[k - 1].id)
            throw std::runtime_error(path + ": atom id " + std::to_string(atoms[k].id) +
                                     " appears twice");
    sim::Packing pk;
    pk.source = path;
    std::size_t nfixed = 0;
    for (const auto& a : atoms) {
        const bool fixed =
            std::find(fixed_types.begin(), fixed_types.end(), a.type) != fixed_types.end();
        nfixed += fixed ? 1 : 0;
        pk.x.emplace_back(a.x * scale, a.y * scale, a.z * scale);
        pk.r.push_back(a.r * scale);
        pk.fixed.push_back(fixed ? 1 : 0);
        pk.species.push_back(-1);
    }
    if (nfixed == atoms.size())
        throw std::runtime_error(path + ": every atom has a fixed type; no mobile grains");
    if (info) *info = {units, timestep, atoms.size(), nfixed};
    return pk;
}

} // namespace pilelab::data

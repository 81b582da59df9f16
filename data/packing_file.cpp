// SPDX-License-Identifier: MIT
#include "data/packing_file.h"

#include <cstdio>

#include "data/h5.h"

namespace pilelab::data {

bool is_hdf5(const std::string& path) {
    h5_quiet();
    return H5Fis_hdf5(path.c_str()) > 0;
}

void write_packing(const std::string& path, const sim::Packing& pk,
                   const std::map<std::string, double>& numbers) {
    const std::string tmp = path + ".tmp";
    {
        H5File f(tmp, H5File::Mode::create);
        const std::size_t n = pk.x.size();
        std::vector<double> x(3 * n);
        std::vector<std::int32_t> sp(n);
        for (std::size_t k = 0; k < n; ++k) {
            for (int c = 0; c < 3; ++c) x[3 * k + static_cast<std::size_t>(c)] = pk.x[k][c];
            sp[k] = pk.species[k];
        }
        f.write("/packing/position_m", x, {static_cast<hsize_t>(n), 3});
        f.write("/packing/radius_m", pk.r);
        f.write("/packing/fixed", pk.fixed);
        f.write("/packing/species", sp);
        f.attr("/", "format", std::string("pilelab-packing"));
        f.attr("/", "format_version", std::int64_t{1});
        f.attr("/", "source", pk.source);
        for (const auto& [k, v] : numbers) f.attr("/", k, v);
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
        throw H5Error("cannot rename " + tmp + " to " + path);
}

sim::Packing read_packing(const std::string& path, std::map<std::string, double>* numbers) {
    H5File f(path, H5File::Mode::read);
    if (!f.has_attr("/", "format") || f.attr_string("/", "format") != "pilelab-packing")
        throw H5Error(path + ": not a pilelab packing file (format = \"pilelab-packing\")");
    sim::Packing pk;
    const auto x = f.read<double>("/packing/position_m");
    pk.r = f.read<double>("/packing/radius_m");
    pk.fixed = f.read<std::uint8_t>("/packing/fixed");
    const auto sp = f.read<std::int32_t>("/packing/species");
    const std::size_t n = pk.r.size();
    if (x.size() != 3 * n || pk.fixed.size() != n || sp.size() != n)
        throw H5Error(path + ": /packing datasets have inconsistent lengths");
    pk.x.resize(n);
    pk.species.assign(sp.begin(), sp.end());
    for (std::size_t k = 0; k < n; ++k) pk.x[k] = sim::Vec3(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
    pk.source = f.attr_string("/", "source");
    if (numbers)
        for (const auto& name : f.attr_names("/")) {
            H5Id o(H5Oopen(f.id(), "/", H5P_DEFAULT));
            H5Id a(H5Aopen(o.get(), name.c_str(), H5P_DEFAULT));
            H5Id t(H5Aget_type(a.get()));
            if (H5Tget_class(t.get()) == H5T_FLOAT) (*numbers)[name] = f.attr_double("/", name);
        }
    return pk;
}

sim::Packing packing_of(const sim::World& w) {
    const sim::Particles& p = w.particles();
    sim::Packing pk;
    for (std::uint32_t id = 0; id < p.size(); ++id) {
        const std::uint32_t i = p.index_of_id[id];
        pk.x.push_back(p.x[i]);
        pk.r.push_back(p.r[i]);
        pk.fixed.push_back(i >= p.n_mobile ? 1 : 0);
        pk.species.push_back(p.species[i]);
    }
    return pk;
}

} // namespace pilelab::data

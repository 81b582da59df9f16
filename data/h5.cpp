// SPDX-License-Identifier: MIT
#include "data/h5.h"

#include <numeric>

namespace pilelab::data {

void h5_quiet() {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

void H5Id::reset() {
    if (id_ < 0) return;
    switch (H5Iget_type(id_)) {
    case H5I_FILE:
        H5Fclose(id_);
        break;
    case H5I_GROUP:
        H5Gclose(id_);
        break;
    case H5I_DATASET:
        H5Dclose(id_);
        break;
    case H5I_DATASPACE:
        H5Sclose(id_);
        break;
    case H5I_DATATYPE:
        H5Tclose(id_);
        break;
    case H5I_ATTR:
        H5Aclose(id_);
        break;
    case H5I_GENPROP_LST:
        H5Pclose(id_);
        break;
    default:
        break;
    }
    id_ = H5I_INVALID_HID;
}

H5File::H5File(const std::string& path, Mode mode) : path_(path) {
    h5_quiet();
    hid_t f = -1;
    if (mode == Mode::create) {
        f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    } else {
        if (H5Fis_hdf5(path.c_str()) <= 0)
            throw H5Error(path + ": not an HDF5 file (missing, unreadable or damaged)");
        f = H5Fopen(path.c_str(), mode == Mode::read ? H5F_ACC_RDONLY : H5F_ACC_RDWR, H5P_DEFAULT);
    }
    if (f < 0) throw H5Error(path + ": cannot " + (mode == Mode::create ? "create" : "open"));
    file_ = H5Id(f);
}

void H5File::fail(const std::string& what, const std::string& obj) const {
    throw H5Error(path_ + ":" + obj + ": " + what);
}

void H5File::flush() {
    if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) fail("flush failed", "/");
}

bool H5File::exists(const std::string& obj) const {
    if (obj == "/") return true;
    // check each component, H5Lexists needs the parents to exist
    std::size_t pos = 1;
    while (true) {
        const std::size_t next = obj.find('/', pos);
        const std::string part = obj.substr(0, next);
        if (H5Lexists(file_.get(), part.c_str(), H5P_DEFAULT) <= 0) return false;
        if (next == std::string::npos) return true;
        pos = next + 1;
    }
}

void H5File::parent_groups(const std::string& path) {
    std::size_t pos = 1;
    while (true) {
        const std::size_t next = path.find('/', pos);
        if (next == std::string::npos) return;
        const std::string part = path.substr(0, next);
        if (H5Lexists(file_.get(), part.c_str(), H5P_DEFAULT) <= 0) {
            H5Id g(H5Gcreate2(file_.get(), part.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
            if (!g.valid()) fail("cannot create group", part);
        }
        pos = next + 1;
    }
}

H5Id H5File::group(const std::string& grp) {
    parent_groups(grp + "/x");
    H5Id g(H5Gopen2(file_.get(), grp.c_str(), H5P_DEFAULT));
    if (!g.valid()) fail("cannot open group", grp);
    return g;
}

void H5File::remove(const std::string& obj) {
    if (exists(obj) && H5Ldelete(file_.get(), obj.c_str(), H5P_DEFAULT) < 0)
        fail("cannot delete", obj);
}

H5Id H5File::open_obj(const std::string& obj) const {
    H5Id o(H5Oopen(file_.get(), obj.c_str(), H5P_DEFAULT));
    if (!o.valid()) fail("no such object", obj);
    return o;
}

std::vector<hsize_t> H5File::dims(const std::string& dset) const {
    H5Id d(H5Dopen2(file_.get(), dset.c_str(), H5P_DEFAULT));
    if (!d.valid()) fail("no such dataset", dset);
    H5Id sp(H5Dget_space(d.get()));
    const int rank = H5Sget_simple_extent_ndims(sp.get());
    std::vector<hsize_t> dm(static_cast<std::size_t>(std::max(rank, 0)));
    H5Sget_simple_extent_dims(sp.get(), dm.data(), nullptr);
    return dm;
}

template <class T>
void H5File::write(const std::string& dset, const std::vector<T>& v, std::vector<hsize_t> dims) {
    if (dims.empty()) dims = {static_cast<hsize_t>(v.size())};
    const hsize_t total =
        std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<hsize_t>());
    if (total != v.size()) fail("shape does not match the data", dset);
    remove(dset);
    parent_groups(dset);
    H5Id sp(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
    H5Id d(H5Dcreate2(file_.get(), dset.c_str(), h5_type<T>(), sp.get(), H5P_DEFAULT, H5P_DEFAULT,
                      H5P_DEFAULT));
    if (!d.valid()) fail("cannot create dataset", dset);
    if (total > 0 && H5Dwrite(d.get(), h5_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
        fail("write failed", dset);
}

template <class T>
std::vector<T> H5File::read(const std::string& dset, std::vector<hsize_t>* out_dims) const {
    H5Id d(H5Dopen2(file_.get(), dset.c_str(), H5P_DEFAULT));
    if (!d.valid()) fail("no such dataset", dset);
    const auto dm = dims(dset);
    const hsize_t total =
        std::accumulate(dm.begin(), dm.end(), hsize_t{1}, std::multiplies<hsize_t>());
    std::vector<T> v(total);
    if (total > 0 && H5Dread(d.get(), h5_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
        fail("read failed", dset);
    if (out_dims) *out_dims = dm;
    return v;
}

void H5File::write_row_view(const std::string& dset, const std::string& src, hsize_t index) {
    std::vector<hsize_t> dm = dims(src);
    if (dm.empty() || index >= dm[0]) fail("no such row for a view", src);
    H5Id sd(H5Dopen2(file_.get(), src.c_str(), H5P_DEFAULT));
    H5Id type(H5Dget_type(sd.get()));
    H5Id src_space(H5Screate_simple(static_cast<int>(dm.size()), dm.data(), nullptr));
    std::vector<hsize_t> start(dm.size(), 0), count = dm;
    start[0] = index;
    count[0] = 1;
    if (H5Sselect_hyperslab(src_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                            nullptr) < 0)
        fail("cannot select the row of", src);
    const std::vector<hsize_t> row(dm.begin() + 1, dm.end());
    H5Id vspace(H5Screate_simple(static_cast<int>(row.size()), row.data(), nullptr));
    H5Id pl(H5Pcreate(H5P_DATASET_CREATE));
    if (H5Pset_virtual(pl.get(), vspace.get(), ".", src.c_str(), src_space.get()) < 0)
        fail("cannot map a view of", src);
    remove(dset);
    parent_groups(dset);
    H5Id d(H5Dcreate2(file_.get(), dset.c_str(), type.get(), vspace.get(), H5P_DEFAULT, pl.get(),
                      H5P_DEFAULT));
    if (!d.valid()) fail("cannot create the view", dset);
}

void H5File::write_string(const std::string& dset, const std::string& s) {
    remove(dset);
    parent_groups(dset);
    H5Id t(H5Tcopy(H5T_C_S1));
    H5Tset_size(t.get(), H5T_VARIABLE);
    H5Tset_cset(t.get(), H5T_CSET_UTF8);
    H5Id sp(H5Screate(H5S_SCALAR)); // a scalar string (h5py: f[dset][()] is the text)
    H5Id d(H5Dcreate2(file_.get(), dset.c_str(), t.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT,
                      H5P_DEFAULT));
    if (!d.valid()) fail("cannot create dataset", dset);
    const char* c = s.c_str();
    if (H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &c) < 0)
        fail("write failed", dset);
}

std::string H5File::read_string(const std::string& dset) const {
    auto v = read_strings(dset);
    if (v.empty()) fail("empty string dataset", dset);
    return v[0];
}

void H5File::write_strings(const std::string& dset, const std::vector<std::string>& s) {
    remove(dset);
    parent_groups(dset);
    H5Id t(H5Tcopy(H5T_C_S1));
    H5Tset_size(t.get(), H5T_VARIABLE);
    H5Tset_cset(t.get(), H5T_CSET_UTF8);
    const hsize_t n = s.size();
    H5Id sp(H5Screate_simple(1, &n, nullptr));
    H5Id d(H5Dcreate2(file_.get(), dset.c_str(), t.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT,
                      H5P_DEFAULT));
    if (!d.valid()) fail("cannot create dataset", dset);
    std::vector<const char*> p;
    for (const auto& x : s) p.push_back(x.c_str());
    if (n > 0 && H5Dwrite(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) < 0)
        fail("write failed", dset);
}

std::vector<std::string> H5File::read_strings(const std::string& dset) const {
    H5Id d(H5Dopen2(file_.get(), dset.c_str(), H5P_DEFAULT));
    if (!d.valid()) fail("no such dataset", dset);
    H5Id t(H5Tcopy(H5T_C_S1));
    H5Tset_size(t.get(), H5T_VARIABLE);
    H5Tset_cset(t.get(), H5T_CSET_UTF8);
    const auto dm = dims(dset);
    const hsize_t n = dm.empty() ? 1 : dm[0];
    std::vector<char*> p(n, nullptr);
    if (n > 0 && H5Dread(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()) < 0)
        fail("read failed", dset);
    std::vector<std::string> out;
    for (char* c : p) out.emplace_back(c ? c : "");
    H5Id sp(H5Dget_space(d.get()));
    H5Dvlen_reclaim(t.get(), sp.get(), H5P_DEFAULT, p.data());
    return out;
}

template <class T>
void H5File::create_growing(const std::string& dset, const std::vector<hsize_t>& row,
                            hsize_t chunk_rows) {
    remove(dset);
    parent_groups(dset);
    std::vector<hsize_t> dm{0}, mx{H5S_UNLIMITED}, ch{std::max<hsize_t>(chunk_rows, 1)};
    for (hsize_t r : row) {
        dm.push_back(r);
        mx.push_back(r);
        ch.push_back(std::max<hsize_t>(r, 1));
    }
    H5Id sp(H5Screate_simple(static_cast<int>(dm.size()), dm.data(), mx.data()));
    H5Id pl(H5Pcreate(H5P_DATASET_CREATE));
    H5Pset_chunk(pl.get(), static_cast<int>(ch.size()), ch.data());
    H5Id d(H5Dcreate2(file_.get(), dset.c_str(), h5_type<T>(), sp.get(), H5P_DEFAULT, pl.get(),
                      H5P_DEFAULT));
    if (!d.valid()) fail("cannot create dataset", dset);
}

template <class T>
void H5File::append(const std::string& dset, const std::vector<T>& data, hsize_t rows) {
    H5Id d(H5Dopen2(file_.get(), dset.c_str(), H5P_DEFAULT));
    if (!d.valid()) fail("no such dataset", dset);
    auto dm = dims(dset);
    hsize_t per_row = 1;
    for (std::size_t k = 1; k < dm.size(); ++k) per_row *= dm[k];
    if (data.size() != rows * per_row) fail("appended data has the wrong size", dset);
    const hsize_t old = dm[0];
    dm[0] = old + rows;
    if (H5Dset_extent(d.get(), dm.data()) < 0) fail("cannot extend", dset);
    H5Id fs(H5Dget_space(d.get()));
    std::vector<hsize_t> start(dm.size(), 0), count = dm;
    start[0] = old;
    count[0] = rows;
    H5Sselect_hyperslab(fs.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
    H5Id ms(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
    if (H5Dwrite(d.get(), h5_type<T>(), ms.get(), fs.get(), H5P_DEFAULT, data.data()) < 0)
        fail("append failed", dset);
}

void H5File::truncate(const std::string& dset, hsize_t rows) {
    H5Id d(H5Dopen2(file_.get(), dset.c_str(), H5P_DEFAULT));
    if (!d.valid()) fail("no such dataset", dset);
    auto dm = dims(dset);
    if (dm.empty() || dm[0] <= rows) return;
    dm[0] = rows;
    if (H5Dset_extent(d.get(), dm.data()) < 0) fail("cannot truncate", dset);
}

template <class T>
std::vector<T> H5File::read_rows(const std::string& dset, hsize_t first, hsize_t count) const {
    H5Id d(H5Dopen2(file_.get(), dset.c_str(), H5P_DEFAULT));
    if (!d.valid()) fail("no such dataset", dset);
    auto dm = dims(dset);
    if (dm.empty() || first + count > dm[0]) fail("rows out of range", dset);
    std::vector<hsize_t> start(dm.size(), 0), cnt = dm;
    start[0] = first;
    cnt[0] = count;
    hsize_t total = 1;
    for (hsize_t c : cnt) total *= c;
    std::vector<T> v(total);
    H5Id fs(H5Dget_space(d.get()));
    H5Sselect_hyperslab(fs.get(), H5S_SELECT_SET, start.data(), nullptr, cnt.data(), nullptr);
    H5Id ms(H5Screate_simple(static_cast<int>(cnt.size()), cnt.data(), nullptr));
    if (total > 0 && H5Dread(d.get(), h5_type<T>(), ms.get(), fs.get(), H5P_DEFAULT, v.data()) < 0)
        fail("read failed", dset);
    return v;
}

namespace {
void write_attr(hid_t obj, const std::string& name, hid_t type, hid_t space, const void* buf,
                const std::string& where) {
    if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
    H5Id a(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT));
    if (!a.valid() || H5Awrite(a.get(), type, buf) < 0)
        throw H5Error(where + ": cannot write attribute " + name);
}
} // namespace

void H5File::attr(const std::string& obj, const std::string& name, double v) {
    if (!exists(obj)) group(obj);
    H5Id o = open_obj(obj);
    H5Id sp(H5Screate(H5S_SCALAR));
    write_attr(o.get(), name, H5T_NATIVE_DOUBLE, sp.get(), &v, path_ + ":" + obj);
}

void H5File::attr(const std::string& obj, const std::string& name, std::int64_t v) {
    if (!exists(obj)) group(obj);
    H5Id o = open_obj(obj);
    H5Id sp(H5Screate(H5S_SCALAR));
    write_attr(o.get(), name, H5T_NATIVE_INT64, sp.get(), &v, path_ + ":" + obj);
}

void H5File::attr(const std::string& obj, const std::string& name, const std::string& v) {
    if (!exists(obj)) group(obj);
    H5Id o = open_obj(obj);
    H5Id t(H5Tcopy(H5T_C_S1));
    H5Tset_size(t.get(), H5T_VARIABLE);
    H5Tset_cset(t.get(), H5T_CSET_UTF8);
    H5Id sp(H5Screate(H5S_SCALAR));
    const char* c = v.c_str();
    write_attr(o.get(), name, t.get(), sp.get(), &c, path_ + ":" + obj);
}

void H5File::attr(const std::string& obj, const std::string& name, const std::vector<double>& v) {
    if (!exists(obj)) group(obj);
    H5Id o = open_obj(obj);
    const hsize_t n = v.size();
    H5Id sp(H5Screate_simple(1, &n, nullptr));
    write_attr(o.get(), name, H5T_NATIVE_DOUBLE, sp.get(), v.data(), path_ + ":" + obj);
}

bool H5File::has_attr(const std::string& obj, const std::string& name) const {
    if (!exists(obj)) return false;
    H5Id o = open_obj(obj);
    return H5Aexists(o.get(), name.c_str()) > 0;
}

double H5File::attr_double(const std::string& obj, const std::string& name) const {
    H5Id o = open_obj(obj);
    H5Id a(H5Aopen(o.get(), name.c_str(), H5P_DEFAULT));
    double v = 0;
    if (!a.valid() || H5Aread(a.get(), H5T_NATIVE_DOUBLE, &v) < 0)
        fail("no numeric attribute " + name, obj);
    return v;
}

std::int64_t H5File::attr_int(const std::string& obj, const std::string& name) const {
    H5Id o = open_obj(obj);
    H5Id a(H5Aopen(o.get(), name.c_str(), H5P_DEFAULT));
    std::int64_t v = 0;
    if (!a.valid() || H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0)
        fail("no integer attribute " + name, obj);
    return v;
}

std::string H5File::attr_string(const std::string& obj, const std::string& name) const {
    H5Id o = open_obj(obj);
    H5Id a(H5Aopen(o.get(), name.c_str(), H5P_DEFAULT));
    if (!a.valid()) fail("no string attribute " + name, obj);
    H5Id t(H5Tcopy(H5T_C_S1));
    H5Tset_size(t.get(), H5T_VARIABLE);
    H5Tset_cset(t.get(), H5T_CSET_UTF8);
    char* c = nullptr;
    if (H5Aread(a.get(), t.get(), &c) < 0) fail("cannot read attribute " + name, obj);
    std::string s = c ? c : "";
    H5free_memory(c);
    return s;
}

std::vector<double> H5File::attr_doubles(const std::string& obj, const std::string& name) const {
    H5Id o = open_obj(obj);
    H5Id a(H5Aopen(o.get(), name.c_str(), H5P_DEFAULT));
    if (!a.valid()) fail("no attribute " + name, obj);
    H5Id sp(H5Aget_space(a.get()));
    const hssize_t n = H5Sget_simple_extent_npoints(sp.get());
    std::vector<double> v(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
    if (!v.empty() && H5Aread(a.get(), H5T_NATIVE_DOUBLE, v.data()) < 0)
        fail("cannot read attribute " + name, obj);
    return v;
}

std::vector<std::string> H5File::attr_names(const std::string& obj) const {
    H5Id o = open_obj(obj);
    H5O_info_t info;
    H5Oget_info2(o.get(), &info, H5O_INFO_NUM_ATTRS);
    std::vector<std::string> out;
    for (hsize_t k = 0; k < info.num_attrs; ++k) {
        char buf[512];
        H5Aget_name_by_idx(o.get(), ".", H5_INDEX_NAME, H5_ITER_INC, k, buf, sizeof buf,
                           H5P_DEFAULT);
        out.emplace_back(buf);
    }
    return out;
}

#define PILELAB_H5_INSTANTIATE(T)                                                                  \
    template void H5File::write<T>(const std::string&, const std::vector<T>&,                      \
                                   std::vector<hsize_t>);                                          \
    template std::vector<T> H5File::read<T>(const std::string&, std::vector<hsize_t>*) const;      \
    template void H5File::create_growing<T>(const std::string&, const std::vector<hsize_t>&,       \
                                            hsize_t);                                              \
    template void H5File::append<T>(const std::string&, const std::vector<T>&, hsize_t);           \
    template std::vector<T> H5File::read_rows<T>(const std::string&, hsize_t, hsize_t) const;
PILELAB_H5_INSTANTIATE(double)
PILELAB_H5_INSTANTIATE(float)
PILELAB_H5_INSTANTIATE(std::int32_t)
PILELAB_H5_INSTANTIATE(std::uint32_t)
PILELAB_H5_INSTANTIATE(std::int64_t)
PILELAB_H5_INSTANTIATE(std::uint64_t)
PILELAB_H5_INSTANTIATE(std::uint8_t)
#undef PILELAB_H5_INSTANTIATE

} // namespace pilelab::data

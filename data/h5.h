// SPDX-License-Identifier: MIT
// A thin RAII layer over the HDF5 C API: files, groups, datasets of numbers and strings,
// attributes, and datasets that grow along their first dimension. Every failure throws
// H5Error naming the file and the object path.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <hdf5.h>

namespace pilelab::data {

class H5Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// Owns one HDF5 identifier and closes it with the matching H5?close.
class H5Id {
public:
    H5Id() = default;
    explicit H5Id(hid_t id) : id_(id) {}
    ~H5Id() { reset(); }
    H5Id(H5Id&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
    H5Id& operator=(H5Id&& o) noexcept {
        if (this != &o) {
            reset();
            id_ = o.id_;
            o.id_ = H5I_INVALID_HID;
        }
        return *this;
    }
    H5Id(const H5Id&) = delete;
    H5Id& operator=(const H5Id&) = delete;
    hid_t get() const { return id_; }
    bool valid() const { return id_ >= 0; }
    void reset();

private:
    hid_t id_ = H5I_INVALID_HID;
};

template <class T>
hid_t h5_type();
template <>
inline hid_t h5_type<double>() {
    return H5T_NATIVE_DOUBLE;
}
template <>
inline hid_t h5_type<float>() {
    return H5T_NATIVE_FLOAT;
}
template <>
inline hid_t h5_type<std::int32_t>() {
    return H5T_NATIVE_INT32;
}
template <>
inline hid_t h5_type<std::uint32_t>() {
    return H5T_NATIVE_UINT32;
}
template <>
inline hid_t h5_type<std::int64_t>() {
    return H5T_NATIVE_INT64;
}
template <>
inline hid_t h5_type<std::uint64_t>() {
    return H5T_NATIVE_UINT64;
}
template <>
inline hid_t h5_type<std::uint8_t>() {
    return H5T_NATIVE_UINT8;
}

/// An open HDF5 file. Paths are absolute ("/timeseries/time_s"); groups are created on demand.
class H5File {
public:
    enum class Mode { read, read_write, create };
    H5File(const std::string& path, Mode mode);
    const std::string& path() const { return path_; }
    hid_t id() const { return file_.get(); }
    void flush();
    void close() { file_.reset(); }

    bool exists(const std::string& obj) const;
    /// Opens (creating parents as needed) the group `grp`.
    H5Id group(const std::string& grp);
    void remove(const std::string& obj);

    template <class T>
    void write(const std::string& dset, const std::vector<T>& v, std::vector<hsize_t> dims = {});
    template <class T>
    std::vector<T> read(const std::string& dset, std::vector<hsize_t>* dims = nullptr) const;
    void write_string(const std::string& dset, const std::string& s);
    std::string read_string(const std::string& dset) const;
    void write_strings(const std::string& dset, const std::vector<std::string>& s);
    std::vector<std::string> read_strings(const std::string& dset) const;
    std::vector<hsize_t> dims(const std::string& dset) const;

    /// A virtual dataset `dset` that reads row `index` of dataset `src` of this file (dims of
    /// src without the first): no data copied.
    void write_row_view(const std::string& dset, const std::string& src, hsize_t index);

    /// Creates an empty dataset that grows along dim 0; `row` gives the other dimensions.
    template <class T>
    void create_growing(const std::string& dset, const std::vector<hsize_t>& row,
                        hsize_t chunk_rows);
    /// Appends `rows` rows (data holds rows * prod(row) values).
    template <class T>
    void append(const std::string& dset, const std::vector<T>& data, hsize_t rows);
    /// Shrinks a growing dataset to `rows` rows.
    void truncate(const std::string& dset, hsize_t rows);
    /// Reads rows [first, first + count) of a dataset.
    template <class T>
    std::vector<T> read_rows(const std::string& dset, hsize_t first, hsize_t count) const;

    // attributes on a group or dataset
    void attr(const std::string& obj, const std::string& name, double v);
    void attr(const std::string& obj, const std::string& name, std::int64_t v);
    void attr(const std::string& obj, const std::string& name, const std::string& v);
    void attr(const std::string& obj, const std::string& name, const std::vector<double>& v);
    bool has_attr(const std::string& obj, const std::string& name) const;
    double attr_double(const std::string& obj, const std::string& name) const;
    std::int64_t attr_int(const std::string& obj, const std::string& name) const;
    std::string attr_string(const std::string& obj, const std::string& name) const;
    std::vector<double> attr_doubles(const std::string& obj, const std::string& name) const;
    /// Names of the attributes of an object.
    std::vector<std::string> attr_names(const std::string& obj) const;

private:
    H5Id open_obj(const std::string& obj) const;
    void parent_groups(const std::string& path);
    [[noreturn]] void fail(const std::string& what, const std::string& obj) const;
    H5Id file_;
    std::string path_;
};

/// Silences HDF5's own error printing (errors become exceptions instead). Idempotent.
void h5_quiet();

} // namespace pilelab::data

// SPDX-License-Identifier: MIT
// Experiment tables (format: data/README.md): one column schema per table, CSV and HDF5
// readers that both turn the file into text cells, one typed parse + validate path.
#include "data/experiment_table.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "data/h5.h"

namespace pilelab::data {
namespace {

// ---------------------------------------------------------------- schema

enum class Kind { text, number, integer };

struct Column {
    std::string name;
    Kind kind;
    bool required; ///< must be a column of the file and have a value in every row
    std::string unit;
    std::string meaning;
};

/// "r0_m" .. "r7_m" (a table: GCC 12 warns falsely on "r" + std::to_string(k)).
const std::string& radius_column(int k) {
    static const std::array<std::string, 8> n = {"r0_m", "r1_m", "r2_m", "r3_m",
                                                 "r4_m", "r5_m", "r6_m", "r7_m"};
    return n[static_cast<std::size_t>(k)];
}

const std::vector<Column>& runout_columns() {
    static const std::vector<Column> c = [] {
        std::vector<Column> v = {
            {"id", Kind::text, true, "", "unique row name"},
            {"material", Kind::text, true, "", "glass | sand | mixture"},
            {"fraction_1", Kind::number, true, "1", "number fraction of species 1 (glass)"},
            {"base_material", Kind::text, true, "", "surface the pile spread on"},
            {"R_i_m", Kind::number, true, "m", "tube radius"},
            {"H_i_m", Kind::number, true, "m", "initial column height"},
            {"R_inf_m", Kind::number, true, "m", "final radius, mean of 8 directions"},
            {"R_inf_sd_m", Kind::number, false, "m", "sample sd of the 8 radii"},
        };
        for (int k = 0; k < 8; ++k)
            v.push_back({radius_column(k), Kind::number, false, "m",
                         "radius at 45k deg counter-clockwise, k = " + std::to_string(k)});
        v.push_back({"px_per_mm", Kind::number, false, "px/mm", "photo resolution at the axis"});
        v.push_back({"center_source", Kind::text, false, "", "given|before|sidecar|centroid"});
        v.push_back({"photo", Kind::text, false, "", "photo file"});
        v.push_back({"source", Kind::text, false, "", "provenance"});
        return v;
    }();
    return c;
}

const std::vector<Column>& tilt_columns() {
    static const std::vector<Column> c = {
        {"id", Kind::text, true, "", "unique row name"},
        {"material", Kind::text, true, "", "grain of the cart's feet: glass | sand | mixture"},
        {"base_material", Kind::text, true, "", "the tilted plate"},
        {"n_trials", Kind::integer, true, "1", "trials averaged"},
        {"theta_s_deg_mean", Kind::number, true, "deg", "mean sliding angle"},
        {"theta_s_deg_sd", Kind::number, false, "deg", "sample sd of the sliding angle"},
        {"mu_mean", Kind::number, true, "1", "mean of tan(theta_s)"},
        {"mu_sd", Kind::number, false, "1", "sample sd of tan(theta_s)"},
        {"source", Kind::text, false, "", "provenance"},
    };
    return c;
}

const char* runout_group = "/runout_table";
const char* tilt_group = "/tilt_table";

std::string fmt_number(double v, const char* f = "%.9g") {
    if (!std::isfinite(v)) return "";
    char b[40];
    std::snprintf(b, sizeof b, f, v);
    return b;
}

bool is_h5_path(const std::string& path) {
    const auto dot = path.rfind('.');
    if (dot == std::string::npos) return false;
    const std::string ext = path.substr(dot);
    return ext == ".h5" || ext == ".hdf5";
}

[[noreturn]] void bad(const std::string& column, const std::string& problem) {
    throw TableError("column " + column + ": " + problem);
}

std::string show(double v) {
    return fmt_number(v, "%.6g");
}

void check_length_m(const std::string& col, double v, bool optional) {
    if (std::isnan(v)) {
        if (optional) return;
        bad(col, "missing value");
    }
    if (!std::isfinite(v)) bad(col, "NaN or infinite value");
    if (v <= 0) bad(col, "must be > 0 (got " + show(v) + ")");
    if (v > 1.0) bad(col, "must be in metres (got " + show(v) + ", which looks like millimetres)");
}

// ---------------------------------------------------------------- cells <-> rows

/// A row of text cells with the column index of its file, for typed access with errors.
class CellRow {
public:
    CellRow(const CsvTable& t, const std::vector<std::string>& cells) : t_(t), cells_(cells) {}
    bool has(const std::string& name) const { return t_.column(name) >= 0; }
    std::string text(const std::string& name) const {
        const int c = t_.column(name);
        return c < 0 ? std::string() : cells_[static_cast<std::size_t>(c)];
    }
    /// Empty cell or absent column = NaN; anything else must be a finite number.
    double number(const std::string& name) const {
        const std::string s = trim(text(name));
        if (s.empty()) return table_nan;
        double v = 0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        if (r.ec != std::errc() || r.ptr != s.data() + s.size())
            bad(name, "not a number: \"" + s + "\"");
        if (!std::isfinite(v))
            bad(name, "NaN or infinite value (\"" + s +
                          "\"); leave the cell empty if the value "
                          "was not measured");
        return v;
    }
    int integer(const std::string& name) const {
        const std::string s = trim(text(name));
        if (s.empty()) bad(name, "missing value");
        int v = 0;
        const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
        if (r.ec != std::errc() || r.ptr != s.data() + s.size())
            bad(name, "not an integer: \"" + s + "\"");
        return v;
    }
    static std::string trim(const std::string& s) {
        const auto a = s.find_first_not_of(" \t");
        if (a == std::string::npos) return "";
        return s.substr(a, s.find_last_not_of(" \t") - a + 1);
    }

private:
    const CsvTable& t_;
    const std::vector<std::string>& cells_;
};

RunoutRow runout_from(const CellRow& c) {
    RunoutRow r;
    r.id = CellRow::trim(c.text("id"));
    r.material = CellRow::trim(c.text("material"));
    r.fraction_1 = c.number("fraction_1");
    r.base_material = CellRow::trim(c.text("base_material"));
    r.R_i_m = c.number("R_i_m");
    r.H_i_m = c.number("H_i_m");
    r.R_inf_m = c.number("R_inf_m");
    r.R_inf_sd_m = c.number("R_inf_sd_m");
    for (int k = 0; k < 8; ++k) r.r_m[static_cast<std::size_t>(k)] = c.number(radius_column(k));
    // R_inf_sd_m left empty but all eight radii given: their sample sd (what measure-pile writes)
    if (std::isnan(r.R_inf_sd_m) &&
        std::all_of(r.r_m.begin(), r.r_m.end(), [](double x) { return std::isfinite(x); })) {
        double m = 0, q = 0;
        for (double x : r.r_m) m += x / 8;
        for (double x : r.r_m) q += (x - m) * (x - m);
        r.R_inf_sd_m = std::sqrt(q / 7);
    }
    r.px_per_mm = c.number("px_per_mm");
    r.center_source = CellRow::trim(c.text("center_source"));
    r.photo = c.text("photo");
    r.source = c.text("source");
    return r;
}

std::vector<std::string> runout_cells(const RunoutRow& r) {
    std::vector<std::string> v = {r.id,
                                  r.material,
                                  fmt_number(r.fraction_1, "%.6g"),
                                  r.base_material,
                                  fmt_number(r.R_i_m),
                                  fmt_number(r.H_i_m),
                                  fmt_number(r.R_inf_m),
                                  fmt_number(r.R_inf_sd_m)};
    for (double x : r.r_m) v.push_back(fmt_number(x));
    v.push_back(fmt_number(r.px_per_mm, "%.6g"));
    v.push_back(r.center_source);
    v.push_back(r.photo);
    v.push_back(r.source);
    return v;
}

TiltRow tilt_from(const CellRow& c) {
    TiltRow r;
    r.id = CellRow::trim(c.text("id"));
    r.material = CellRow::trim(c.text("material"));
    r.base_material = CellRow::trim(c.text("base_material"));
    r.n_trials = c.integer("n_trials");
    r.theta_s_deg_mean = c.number("theta_s_deg_mean");
    r.theta_s_deg_sd = c.number("theta_s_deg_sd");
    r.mu_mean = c.number("mu_mean");
    r.mu_sd = c.number("mu_sd");
    r.source = c.text("source");
    return r;
}

std::vector<std::string> tilt_cells(const TiltRow& r) {
    return {r.id,
            r.material,
            r.base_material,
            std::to_string(r.n_trials),
            fmt_number(r.theta_s_deg_mean, "%.6g"),
            fmt_number(r.theta_s_deg_sd, "%.6g"),
            fmt_number(r.mu_mean, "%.6g"),
            fmt_number(r.mu_sd, "%.6g"),
            r.source};
}

std::vector<std::string> names(const std::vector<Column>& cols) {
    std::vector<std::string> n;
    for (const auto& c : cols) n.push_back(c.name);
    return n;
}

// ---------------------------------------------------------------- files <-> cells

CsvTable h5_to_cells(const std::string& path, const char* group, const std::vector<Column>& cols) {
    H5File f(path, H5File::Mode::read);
    if (!f.exists(group))
        throw TableError(path + ": no group " + std::string(group) +
                         " (not a pilelab table of this kind)");
    CsvTable t;
    t.path = path;
    std::vector<std::vector<std::string>> columns;
    std::size_t n = 0;
    bool first = true;
    for (const auto& c : cols) {
        const std::string ds = std::string(group) + "/" + c.name;
        if (!f.exists(ds)) continue;
        std::vector<std::string> cells;
        if (c.kind == Kind::text) {
            cells = f.read_strings(ds);
        } else {
            for (double x : f.read<double>(ds))
                cells.push_back(c.kind == Kind::integer && std::isfinite(x)
                                    ? std::to_string(static_cast<long long>(std::llround(x)))
                                    : fmt_number(x, "%.17g"));
        }
        if (!first && cells.size() != n)
            throw TableError(path + ": column " + c.name + " has " + std::to_string(cells.size()) +
                             " rows, the others " + std::to_string(n));
        n = cells.size();
        first = false;
        t.header.push_back(c.name);
        columns.push_back(std::move(cells));
    }
    for (std::size_t i = 0; i < n; ++i) {
        std::vector<std::string> row;
        for (const auto& col : columns) row.push_back(col[i]);
        t.rows.push_back(std::move(row));
        t.lines.push_back(0);
    }
    return t;
}

void cells_to_h5(const std::string& path, const char* group, const std::string& format,
                 const std::vector<Column>& cols,
                 const std::vector<std::vector<std::string>>& rows) {
    H5File f(path, H5File::Mode::create);
    f.group(group);
    f.attr(group, "format", format);
    f.attr(group, "version", std::int64_t{1});
    f.attr(group, "documentation", std::string("pilelab data/README.md, Experiment tables"));
    for (std::size_t j = 0; j < cols.size(); ++j) {
        const std::string ds = std::string(group) + "/" + cols[j].name;
        if (cols[j].kind == Kind::text) {
            std::vector<std::string> v;
            for (const auto& r : rows) v.push_back(r[j]);
            f.write_strings(ds, v);
        } else {
            std::vector<double> v;
            for (const auto& r : rows) v.push_back(r[j].empty() ? table_nan : std::stod(r[j]));
            f.write(ds, v);
        }
        if (!cols[j].unit.empty()) f.attr(ds, "unit", cols[j].unit);
        f.attr(ds, "meaning", cols[j].meaning);
    }
}

std::string row_label(const CsvTable& t, std::size_t i) {
    std::string s = "row " + std::to_string(i + 1);
    if (i < t.lines.size() && t.lines[i] > 0) s += " (line " + std::to_string(t.lines[i]) + ")";
    return s;
}

template <class Row>
std::vector<Row> read_table(const std::string& path, const char* group,
                            const std::vector<Column>& cols,
                            const std::function<Row(const CellRow&)>& parse,
                            const std::function<std::string(const Row&)>& id_of) {
    CsvTable t;
    try {
        t = is_h5_path(path) ? h5_to_cells(path, group, cols) : read_csv(path);
    } catch (const H5Error& e) {
        throw TableError(e.what());
    }
    for (const auto& c : cols)
        if (c.required && t.column(c.name) < 0) {
            std::string have;
            for (const auto& h : t.header) have += (have.empty() ? "" : ", ") + h;
            throw TableError(path + ": missing column " + c.name + " (the file has: " + have +
                             "; format: data/README.md)");
        }
    std::vector<Row> out;
    std::set<std::string> ids;
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
        try {
            const CellRow cr(t, t.rows[i]);
            for (const auto& c : cols)
                if (c.required && c.kind == Kind::text && CellRow::trim(cr.text(c.name)).empty())
                    bad(c.name, "missing value");
            Row r = parse(cr);
            validate(r);
            if (!ids.insert(id_of(r)).second) bad("id", "duplicate id \"" + id_of(r) + "\"");
            out.push_back(std::move(r));
        } catch (const TableError& e) {
            throw TableError(path + ": " + row_label(t, i) + ", " + e.what());
        }
    }
    return out;
}

template <class Row>
void write_table(const std::string& path, const char* group, const std::string& format,
                 const std::vector<Column>& cols, const std::vector<Row>& rows,
                 const std::function<std::vector<std::string>(const Row&)>& cells,
                 const std::function<std::string(const Row&)>& id_of) {
    std::vector<std::vector<std::string>> text;
    std::set<std::string> ids;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        try {
            validate(rows[i]);
            if (!ids.insert(id_of(rows[i])).second)
                bad("id", "duplicate id \"" + id_of(rows[i]) + "\"");
        } catch (const TableError& e) {
            throw TableError(path + ": cannot write row " + std::to_string(i + 1) + " (id \"" +
                             id_of(rows[i]) + "\"), " + e.what());
        }
        text.push_back(cells(rows[i]));
    }
    if (is_h5_path(path)) {
        try {
            cells_to_h5(path, group, format, cols, text);
        } catch (const H5Error& e) {
            throw TableError(e.what());
        }
    } else {
        write_csv(path, names(cols), text,
                  {format + " v1; SI units, unit in each column name; see pilelab data/README.md"});
    }
}

} // namespace

// ---------------------------------------------------------------- validation

bool is_known_material(const std::string& m) {
    return m == "glass" || m == "sand" || m == "mixture";
}

void validate(const RunoutRow& r) {
    if (r.id.empty()) bad("id", "missing value");
    if (r.id.find_first_of(",\"\n") != std::string::npos)
        bad("id", "must not contain commas, quotes or line breaks (\"" + r.id + "\")");
    if (!is_known_material(r.material))
        bad("material", "unknown material \"" + r.material + "\" (known: glass, sand, mixture)");
    if (!std::isfinite(r.fraction_1)) bad("fraction_1", "missing value");
    if (r.fraction_1 < 0 || r.fraction_1 > 1)
        bad("fraction_1", "must be within [0, 1] (got " + show(r.fraction_1) + ")");
    if (r.material == "glass" && r.fraction_1 != 1)
        bad("fraction_1", "material glass needs fraction_1 = 1 (got " + show(r.fraction_1) + ")");
    if (r.material == "sand" && r.fraction_1 != 0)
        bad("fraction_1", "material sand needs fraction_1 = 0 (got " + show(r.fraction_1) + ")");
    if (r.material == "mixture" && (r.fraction_1 <= 0 || r.fraction_1 >= 1))
        bad("fraction_1",
            "material mixture needs 0 < fraction_1 < 1 (got " + show(r.fraction_1) + ")");
    if (r.base_material.empty()) bad("base_material", "missing value");
    check_length_m("R_i_m", r.R_i_m, false);
    check_length_m("H_i_m", r.H_i_m, false);
    check_length_m("R_inf_m", r.R_inf_m, false);
    if (!std::isnan(r.R_inf_sd_m) && !(r.R_inf_sd_m >= 0 && std::isfinite(r.R_inf_sd_m)))
        bad("R_inf_sd_m", "must be >= 0 or empty (got " + show(r.R_inf_sd_m) + ")");
    for (int k = 0; k < 8; ++k)
        check_length_m(radius_column(k), r.r_m[static_cast<std::size_t>(k)], true);
    if (!std::isnan(r.px_per_mm) && !(r.px_per_mm > 0 && std::isfinite(r.px_per_mm)))
        bad("px_per_mm", "must be > 0 or empty (got " + show(r.px_per_mm) + ")");
    static const std::set<std::string> centers = {"", "given", "before", "sidecar", "centroid"};
    if (!centers.count(r.center_source))
        bad("center_source", "unknown value \"" + r.center_source +
                                 "\" (known: given, before, sidecar, centroid, or empty)");
}

void validate(const TiltRow& r) {
    if (r.id.empty()) bad("id", "missing value");
    if (r.id.find_first_of(",\"\n") != std::string::npos)
        bad("id", "must not contain commas, quotes or line breaks (\"" + r.id + "\")");
    if (!is_known_material(r.material))
        bad("material", "unknown material \"" + r.material + "\" (known: glass, sand, mixture)");
    if (r.base_material.empty()) bad("base_material", "missing value");
    if (r.n_trials < 1) bad("n_trials", "must be >= 1 (got " + std::to_string(r.n_trials) + ")");
    if (std::isnan(r.theta_s_deg_mean)) bad("theta_s_deg_mean", "missing value");
    if (!(r.theta_s_deg_mean > 0 && r.theta_s_deg_mean < 90))
        bad("theta_s_deg_mean",
            "must be within (0, 90) degrees (got " + show(r.theta_s_deg_mean) + ")");
    if (!std::isnan(r.theta_s_deg_sd) &&
        !(r.theta_s_deg_sd >= 0 && std::isfinite(r.theta_s_deg_sd)))
        bad("theta_s_deg_sd", "must be >= 0 or empty (got " + show(r.theta_s_deg_sd) + ")");
    if (std::isnan(r.mu_mean)) bad("mu_mean", "missing value");
    if (!(r.mu_mean > 0 && std::isfinite(r.mu_mean)))
        bad("mu_mean", "must be > 0 (got " + show(r.mu_mean) + ")");
    if (!std::isnan(r.mu_sd) && !(r.mu_sd >= 0 && std::isfinite(r.mu_sd)))
        bad("mu_sd", "must be >= 0 or empty (got " + show(r.mu_sd) + ")");
    // mean(tan) and tan(mean) differ by O(sd^2) only: a large gap means degrees/radians mix-ups
    const double tan_mean = std::tan(r.theta_s_deg_mean * std::acos(-1.0) / 180);
    const double slack = 0.1 * r.mu_mean + (std::isnan(r.mu_sd) ? 0.0 : 3 * r.mu_sd) + 0.01;
    if (std::abs(tan_mean - r.mu_mean) > slack)
        bad("mu_mean", "does not match theta_s_deg_mean: tan(" + show(r.theta_s_deg_mean) +
                           " deg) = " + show(tan_mean) + ", mu_mean = " + show(r.mu_mean));
}

// ---------------------------------------------------------------- public readers/writers

std::vector<RunoutRow> read_runout_table(const std::string& path) {
    return read_table<RunoutRow>(path, runout_group, runout_columns(), runout_from,
                                 [](const RunoutRow& r) { return r.id; });
}

std::vector<TiltRow> read_tilt_table(const std::string& path) {
    return read_table<TiltRow>(path, tilt_group, tilt_columns(), tilt_from,
                               [](const TiltRow& r) { return r.id; });
}

void write_runout_table(const std::string& path, const std::vector<RunoutRow>& rows) {
    write_table<RunoutRow>(path, runout_group, "pilelab runout table", runout_columns(), rows,
                           runout_cells, [](const RunoutRow& r) { return r.id; });
}

void write_tilt_table(const std::string& path, const std::vector<TiltRow>& rows) {
    write_table<TiltRow>(path, tilt_group, "pilelab tilt table", tilt_columns(), rows, tilt_cells,
                         [](const TiltRow& r) { return r.id; });
}

// ---------------------------------------------------------------- CSV

int CsvTable::column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
        if (header[i] == name) return static_cast<int>(i);
    return -1;
}

CsvTable read_csv(const std::string& path, bool has_header) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw TableError(path + ": cannot open the file");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string s = ss.str();
    if (s.rfind("\xEF\xBB\xBF", 0) == 0) s.erase(0, 3); // UTF-8 byte-order mark

    CsvTable t;
    t.path = path;
    std::vector<std::string> row;
    std::string cell;
    bool quoted = false, in_quotes = false, at_line_start = true, comment = false;
    int line = 1, row_line = 1;
    auto end_row = [&] {
        row.push_back(cell);
        cell.clear();
        const bool blank = row.size() == 1 && CellRow::trim(row[0]).empty() && !quoted;
        if (!blank) {
            if (has_header && t.header.empty()) {
                for (auto& h : row) h = CellRow::trim(h);
                t.header = row;
            } else {
                if (has_header && row.size() != t.header.size())
                    throw TableError(path + ": line " + std::to_string(row_line) + " has " +
                                     std::to_string(row.size()) + " cells, the header " +
                                     std::to_string(t.header.size()));
                t.rows.push_back(row);
                t.lines.push_back(row_line);
            }
        }
        row.clear();
        quoted = false;
    };
    for (std::size_t i = 0; i < s.size(); ++i) {
        const char c = s[i];
        if (at_line_start) {
            at_line_start = false;
            row_line = line;
            comment = (c == '#');
        }
        if (comment) {
            if (c == '\n') {
                ++line;
                at_line_start = true;
                comment = false;
            }
            continue;
        }
        if (in_quotes) {
            if (c == '"') {
                if (i + 1 < s.size() && s[i + 1] == '"') {
                    cell += '"';
                    ++i;
                } else {
                    in_quotes = false;
                }
            } else {
                if (c == '\n') ++line;
                cell += c;
            }
            continue;
        }
        if (c == '"') {
            in_quotes = quoted = true;
        } else if (c == ',') {
            row.push_back(cell);
            cell.clear();
        } else if (c == '\n') {
            if (!cell.empty() && cell.back() == '\r') cell.pop_back();
            end_row();
            ++line;
            at_line_start = true;
        } else {
            cell += c;
        }
    }
    if (in_quotes)
        throw TableError(path + ": line " + std::to_string(row_line) + ": unterminated quote");
    if (!at_line_start && !comment) {
        if (!cell.empty() && cell.back() == '\r') cell.pop_back();
        end_row();
    }
    if (has_header && t.header.empty()) throw TableError(path + ": empty file (no header line)");
    return t;
}

void write_csv(const std::string& path, const std::vector<std::string>& header,
               const std::vector<std::vector<std::string>>& rows,
               const std::vector<std::string>& comment) {
    std::ofstream out(path, std::ios::binary);
    if (!out) throw TableError(path + ": cannot write the file");
    auto cell = [](const std::string& v) {
        if (v.find_first_of(",\"\n\r") == std::string::npos && (v.empty() || v[0] != '#')) return v;
        std::string q = "\"";
        for (char c : v) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
        return q + "\"";
    };
    auto line = [&](const std::vector<std::string>& r) {
        for (std::size_t i = 0; i < r.size(); ++i) out << (i ? "," : "") << cell(r[i]);
        out << "\n";
    };
    for (const auto& c : comment) out << "# " << c << "\n";
    line(header);
    for (const auto& r : rows) line(r);
    if (!out) throw TableError(path + ": write failed");
}

} // namespace pilelab::data

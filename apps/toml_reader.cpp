// SPDX-License-Identifier: MIT
#include "apps/toml_reader.h"

#include <cmath>
#include <limits>
#include <sstream>

namespace pilelab::apps {

std::string type_name(const toml::node& n) {
    switch (n.type()) {
    case toml::node_type::string:
        return "a string";
    case toml::node_type::integer:
        return "an integer";
    case toml::node_type::floating_point:
        return "a number";
    case toml::node_type::boolean:
        return "a boolean";
    case toml::node_type::array:
        return "an array";
    case toml::node_type::table:
        return "a table";
    default:
        return "a date/time";
    }
}

std::string where(const std::string& origin, const toml::node& n) {
    const auto& s = n.source();
    return s.begin.line ? origin + ":" + std::to_string(s.begin.line) : origin;
}

toml::table parse_toml(const std::string& text, const std::string& origin) {
    try {
        return toml::parse(text, origin);
    } catch (const toml::parse_error& e) {
        throw ConfigError(origin + ":" + std::to_string(e.source().begin.line) + ": " +
                          std::string(e.description()));
    }
}

TomlKeys::TomlKeys(const toml::table* t, std::string prefix, std::string origin)
    : t_(t), prefix_(std::move(prefix)), origin_(std::move(origin)) {}

const toml::node* TomlKeys::get(const std::string& k) {
    used_.insert(k);
    return t_ ? t_->get(k) : nullptr;
}

bool TomlKeys::has(const std::string& k) const {
    return t_ && t_->contains(k);
}

std::string TomlKeys::text(const std::string& k) const {
    const toml::node* n = t_ ? t_->get(k) : nullptr;
    if (!n) return "";
    std::ostringstream o;
    n->visit([&](const auto& x) { o << x; });
    return o.str();
}

void TomlKeys::fail(const toml::node* n, const std::string& k, const std::string& what) {
    throw ConfigError((n ? where(origin_, *n) : origin_) + ": " + prefix_ + k + ": " + what);
}

double TomlKeys::number(const std::string& k, double def, const char* keyword) {
    const toml::node* n = get(k);
    if (!n) return def;
    if (auto v = n->as_floating_point()) {
        if (!std::isfinite(v->get())) fail(n, k, "must be a finite number, got " + text(k));
        return v->get();
    }
    if (auto i = n->as_integer()) return static_cast<double>(i->get());
    if (auto s = n->as_string(); s && keyword && s->get() == keyword)
        return std::numeric_limits<double>::quiet_NaN();
    fail(n, k,
         std::string("expected a number") +
             (keyword ? std::string(" or \"") + keyword + "\"" : std::string()) + ", got " +
             type_name(*n));
}

double TomlKeys::number_or(const std::string& k, double def, const std::string& keyword,
                           bool& is_word) {
    const toml::node* n = t_ ? t_->get(k) : nullptr;
    auto s = n ? n->as_string() : nullptr;
    is_word = s && s->get() == keyword;
    return number(k, def, keyword.c_str());
}

std::int64_t TomlKeys::integer(const std::string& k, std::int64_t def, std::int64_t lo,
                               std::int64_t hi) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto i = n->as_integer();
    if (!i) fail(n, k, "expected an integer, got " + type_name(*n));
    if (i->get() < lo || i->get() > hi)
        fail(n, k,
             "integer out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                 std::to_string(i->get()));
    return i->get();
}

bool TomlKeys::boolean(const std::string& k, bool def) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto b = n->as_boolean();
    if (!b) fail(n, k, "expected true or false, got " + type_name(*n));
    return b->get();
}

std::string TomlKeys::string(const std::string& k, const std::string& def) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto s = n->as_string();
    if (!s) fail(n, k, "expected a string, got " + type_name(*n));
    return s->get();
}

std::string TomlKeys::choice(const std::string& k, const std::string& def,
                             std::initializer_list<const char*> options) {
    const std::vector<const char*> v(options);
    const int j = choice_index(k, -1, v);
    return j < 0 ? def : std::string(v[static_cast<std::size_t>(j)]);
}

int TomlKeys::choice_index(const std::string& k, int def, std::span<const char* const> options) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto s = n->as_string();
    std::string list;
    for (const char* o : options) list += std::string(list.empty() ? "" : ", ") + o;
    if (!s) fail(n, k, "expected one of " + list + ", got " + type_name(*n));
    for (std::size_t j = 0; j < options.size(); ++j)
        if (s->get() == options[j]) return static_cast<int>(j);
    fail(n, k, "expected one of " + list + ", got \"" + s->get() + "\"");
}

std::vector<double> TomlKeys::numbers(const std::string& k, const std::vector<double>& def) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto a = n->as_array();
    if (!a) fail(n, k, "expected an array of numbers, got " + type_name(*n));
    std::vector<double> v;
    for (const auto& e : *a) {
        if (auto f = e.as_floating_point(); f && std::isfinite(f->get()))
            v.push_back(f->get());
        else if (auto i = e.as_integer())
            v.push_back(static_cast<double>(i->get()));
        else
            fail(n, k, "expected an array of finite numbers");
    }
    return v;
}

std::vector<std::int64_t> TomlKeys::integers(const std::string& k,
                                             const std::vector<std::int64_t>& def, std::int64_t lo,
                                             std::int64_t hi) {
    const toml::node* n = get(k);
    if (!n) return def;
    auto a = n->as_array();
    if (!a) fail(n, k, "expected an array of integers, got " + type_name(*n));
    std::vector<std::int64_t> v;
    for (const auto& e : *a) {
        auto i = e.as_integer();
        if (!i || i->get() < lo || i->get() > hi)
            fail(n, k,
                 "expected an array of integers in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
        v.push_back(i->get());
    }
    return v;
}

std::vector<std::string> TomlKeys::strings(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return {};
    auto a = n->as_array();
    if (!a) fail(n, k, "expected an array of strings, got " + type_name(*n));
    std::vector<std::string> v;
    for (const auto& e : *a) {
        auto s = e.as_string();
        if (!s) fail(n, k, "expected an array of strings");
        v.push_back(s->get());
    }
    return v;
}

const toml::table* TomlKeys::table(const std::string& k) {
    const toml::node* n = get(k);
    if (!n) return nullptr;
    if (!n->is_table()) fail(n, k, "must be a table, got " + type_name(*n));
    return n->as_table();
}

void TomlKeys::finish(const std::set<std::string>& extra) {
    if (!t_) return;
    for (const auto& [k, v] : *t_) {
        const std::string key(k.str());
        if (used_.count(key) || extra.count(key)) continue;
        std::string known;
        for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
        for (const auto& u : extra) known += (known.empty() ? "" : ", ") + u;
        throw ConfigError(where(origin_, v) + ": unknown key " + prefix_ + key +
                          (known.empty() ? "" : " (known here: " + known + ")"));
    }
}

} // namespace pilelab::apps

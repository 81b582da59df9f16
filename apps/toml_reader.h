// SPDX-License-Identifier: MIT
// The one strict TOML reader of pilelab: configuration (apps/config.cpp, keys from the settings
// table), sweep (apps/cmd_sweep.cpp) and calibration files (apps/cmd_calibrate.cpp). A TomlKeys
// reads the keys of one table and remembers which it read, so that finish() reports every other
// key as unknown (a typo is never ignored). Errors name the file, line and key (ConfigError,
// exit code 2). NaN and inf are refused wherever a number is read.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace pilelab::apps {

/// A configuration problem: which key (or file), what was expected. Exit code 2.
class ConfigError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// "a string", "an integer", "a number", ... for error messages about a TOML value.
std::string type_name(const toml::node& n);
/// "origin:line" of a node (just origin when the node has no source line).
std::string where(const std::string& origin, const toml::node& n);
/// Parses TOML text; a syntax error is a ConfigError "origin:line: description".
toml::table parse_toml(const std::string& text, const std::string& origin);

class TomlKeys {
public:
    /// `t` may be null (an absent table: every key takes its default).
    TomlKeys(const toml::table* t, std::string prefix, std::string origin);

    const toml::node* get(const std::string& k);
    bool has(const std::string& k) const;
    /// The value of a key as written (for messages); "" if absent.
    std::string text(const std::string& k) const;
    [[noreturn]] void fail(const toml::node* n, const std::string& k, const std::string& what);

    /// A finite number (integers are accepted); `keyword` (e.g. "auto"), if given, is accepted
    /// as a string and returned as NaN.
    double number(const std::string& k, double def, const char* keyword = nullptr);
    /// As number(); `is_word` tells whether the keyword was given.
    double number_or(const std::string& k, double def, const std::string& keyword, bool& is_word);
    std::int64_t integer(const std::string& k, std::int64_t def, std::int64_t lo, std::int64_t hi);
    bool boolean(const std::string& k, bool def);
    std::string string(const std::string& k, const std::string& def);
    std::string choice(const std::string& k, const std::string& def,
                       std::initializer_list<const char*> options);
    /// One of `options`, returned as its index.
    int choice_index(const std::string& k, int def, std::span<const char* const> options);
    std::vector<double> numbers(const std::string& k, const std::vector<double>& def);
    std::vector<std::int64_t> integers(const std::string& k, const std::vector<std::int64_t>& def,
                                       std::int64_t lo, std::int64_t hi);
    std::vector<std::string> strings(const std::string& k);
    const toml::table* table(const std::string& k);
    /// Every key not read (nor in `extra`) is an error naming it and the keys known here.
    void finish(const std::set<std::string>& extra = {});

private:
    const toml::table* t_;
    std::string prefix_, origin_;
    std::set<std::string> used_;
};

} // namespace pilelab::apps

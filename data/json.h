// SPDX-License-Identifier: MIT
// A small JSON writer (one object at a time; NaN and inf become null), used by every --json
// output and the render sidecars.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace pilelab::data {

class Json {
public:
    Json& num(const std::string& k, double v) { return raw(k, number(v)); }
    Json& nums(const std::string& k, const std::vector<double>& v) {
        std::string s = "[";
        for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + number(v[i]);
        return raw(k, s + "]");
    }
    Json& str(const std::string& k, const std::string& v) { return raw(k, quote(v)); }
    Json& boolean(const std::string& k, bool v) { return raw(k, v ? "true" : "false"); }
    /// Adds a value that is already JSON text (an object or array).
    Json& raw(const std::string& k, const std::string& json) {
        body_ += (body_.empty() ? "" : ", ") + quote(k) + ": " + json;
        return *this;
    }
    std::string text() const { return "{" + body_ + "}"; }

    static std::string number(double v) {
        if (!std::isfinite(v)) return "null";
        char b[40];
        std::snprintf(b, sizeof b, "%.17g", v);
        return b;
    }
    static std::string quote(const std::string& s) {
        std::string o = "\"";
        for (char c : s) {
            if (c == '"' || c == '\\') {
                o += '\\';
                o += c;
            } else if (static_cast<unsigned char>(c) < 0x20) {
                char b[8];
                std::snprintf(b, sizeof b, "\\u%04x", c);
                o += b;
            } else {
                o += c;
            }
        }
        return o + "\"";
    }

private:
    std::string body_;
};

} // namespace pilelab::data

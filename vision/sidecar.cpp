// SPDX-License-Identifier: MIT
// A small JSON reader (objects, arrays, strings, numbers, true/false/null) for the renderer's
// sidecar files (see sidecar.h).
#include "vision/sidecar.h"

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <vector>

#include "vision/photo.h"

namespace pilelab::vision {
namespace {

struct JValue {
    enum class Type { null, boolean, number, string, array, object } type = Type::null;
    double number = 0;
    bool boolean = false;
    std::string string;
    std::vector<JValue> array;
    std::map<std::string, JValue> object;
};

class JParser {
public:
    JParser(const std::string& text, const std::string& path) : s_(text), path_(path) {}
    JValue document() {
        JValue v = value();
        ws();
        if (i_ != s_.size()) fail("unexpected text after the JSON value");
        return v;
    }

private:
    [[noreturn]] void fail(const std::string& what) const {
        throw VisionError(path_ + ": not valid JSON at offset " + std::to_string(i_) + ": " + what);
    }
    void ws() {
        while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
    }
    bool eat(char c) {
        ws();
        if (i_ < s_.size() && s_[i_] == c) {
            ++i_;
            return true;
        }
        return false;
    }
    void expect(char c) {
        if (!eat(c)) fail(std::string("expected '") + c + "'");
    }
    JValue value() {
        if (++depth_ > 64) fail("nested too deeply");
        ws();
        if (i_ >= s_.size()) fail("unexpected end");
        JValue v;
        const char c = s_[i_];
        if (c == '{') {
            ++i_;
            v.type = JValue::Type::object;
            if (!eat('}')) {
                do {
                    ws();
                    const std::string k = str();
                    expect(':');
                    v.object[k] = value();
                } while (eat(','));
                expect('}');
            }
        } else if (c == '[') {
            ++i_;
            v.type = JValue::Type::array;
            if (!eat(']')) {
                do v.array.push_back(value());
                while (eat(','));
                expect(']');
            }
        } else if (c == '"') {
            v.type = JValue::Type::string;
            v.string = str();
        } else if (s_.compare(i_, 4, "true") == 0 || s_.compare(i_, 5, "false") == 0) {
            v.type = JValue::Type::boolean;
            v.boolean = s_[i_] == 't';
            i_ += v.boolean ? 4 : 5;
        } else if (s_.compare(i_, 4, "null") == 0) {
            i_ += 4;
        } else {
            v.type = JValue::Type::number;
            const std::size_t a = i_;
            while (i_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[i_])) ||
                                      std::string("+-.eE").find(s_[i_]) != std::string::npos))
                ++i_;
            if (a == i_) fail("unexpected character");
            try {
                std::size_t used = 0;
                v.number = std::stod(s_.substr(a, i_ - a), &used);
                if (used != i_ - a) fail("bad number");
            } catch (const std::logic_error&) {
                fail("bad number");
            }
        }
        --depth_;
        return v;
    }
    std::string str() {
        if (i_ >= s_.size() || s_[i_] != '"') fail("expected a string");
        ++i_;
        std::string o;
        while (i_ < s_.size() && s_[i_] != '"') {
            char c = s_[i_++];
            if (c == '\\') {
                if (i_ >= s_.size()) fail("unterminated string");
                const char e = s_[i_++];
                switch (e) {
                case 'n':
                    o += '\n';
                    break;
                case 't':
                    o += '\t';
                    break;
                case 'r':
                    o += '\r';
                    break;
                case 'b':
                    o += '\b';
                    break;
                case 'f':
                    o += '\f';
                    break;
                case 'u':
                    if (i_ + 4 > s_.size()) fail("bad \\u escape");
                    o += '?'; // non-ASCII escapes are not needed by any key we read
                    i_ += 4;
                    break;
                default:
                    o += e;
                }
            } else {
                o += c;
            }
        }
        if (i_ >= s_.size()) fail("unterminated string");
        ++i_;
        return o;
    }
    const std::string& s_;
    const std::string& path_;
    std::size_t i_ = 0;
    int depth_ = 0;
};

} // namespace

RenderSidecar read_render_sidecar(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw VisionError(path + ": cannot open the scale sidecar");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    const JValue doc = JParser(text, path).document();
    if (doc.type != JValue::Type::object) throw VisionError(path + ": expected a JSON object");
    auto key = [&](const std::string& k) -> const JValue* {
        const auto it = doc.object.find(k);
        return it == doc.object.end() ? nullptr : &it->second;
    };
    auto number = [&](const std::string& k, bool required) -> double {
        const JValue* v = key(k);
        if (!v) {
            if (required) throw VisionError(path + ": missing key \"" + k + "\"");
            return 0;
        }
        if (v->type != JValue::Type::number || !std::isfinite(v->number))
            throw VisionError(path + ": key \"" + k + "\" must be a number");
        return v->number;
    };
    auto pair = [&](const std::string& k) -> cv::Point2d {
        const JValue* v = key(k);
        if (!v) throw VisionError(path + ": missing key \"" + k + "\"");
        if (v->type != JValue::Type::array || v->array.size() != 2 ||
            v->array[0].type != JValue::Type::number || v->array[1].type != JValue::Type::number)
            throw VisionError(path + ": key \"" + k + "\" must be an array of two numbers");
        return {v->array[0].number, v->array[1].number};
    };
    RenderSidecar s;
    s.path = path;
    const JValue* view = key("view");
    if (!view || view->type != JValue::Type::string)
        throw VisionError(path + ": missing key \"view\" (a string)");
    s.view = view->string;
    if (s.view != "lab")
        throw VisionError(path + ": view is \"" + s.view +
                          "\"; measure-pile needs the top-down \"lab\" view");
    s.px_per_mm = number("px_per_mm", true);
    if (!(s.px_per_mm > 0)) throw VisionError(path + ": px_per_mm must be > 0");
    s.center_px = pair("center_px");
    const cv::Point2d sz = pair("image_size");
    s.image_size =
        cv::Size(static_cast<int>(std::lround(sz.x)), static_cast<int>(std::lround(sz.y)));
    if (s.image_size.width <= 0 || s.image_size.height <= 0)
        throw VisionError(path + ": image_size must be positive");
    s.R_i_mm = number("R_i_mm", false);
    return s;
}

} // namespace pilelab::vision

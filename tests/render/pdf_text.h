// SPDX-License-Identifier: MIT
// Reading back what a cairo PDF prints (for the figure tests): the page size, every text run's
// font size in pt and the text of its literal strings. Cairo writes each run as "a 0 0 -a x y Tm
// /f-0-0 1 Tf [(..)..]TJ" in FlateDecode streams; the size is the scale of the text matrix.
#pragma once

#include <cmath>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <vector>
#include <zlib.h>

namespace pilelab::test {

struct PdfText {
    double width_pt = 0, height_pt = 0; ///< MediaBox
    std::vector<double> sizes_pt;       ///< font size of every text matrix set (pt)
    std::string text;                   ///< literal strings, one line per BT..ET block
};

inline std::string inflate_all(const std::string& in) {
    z_stream z{};
    if (inflateInit(&z) != Z_OK) return {};
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
    z.avail_in = static_cast<uInt>(in.size());
    std::string out;
    char buf[1 << 15];
    int rc = Z_OK;
    while (rc == Z_OK) {
        z.next_out = reinterpret_cast<Bytef*>(buf);
        z.avail_out = sizeof buf;
        rc = inflate(&z, Z_NO_FLUSH);
        out.append(buf, sizeof buf - z.avail_out);
    }
    inflateEnd(&z);
    return rc == Z_STREAM_END ? out : std::string();
}

/// The literal strings "(...)" of a text block, escapes undone.
inline std::string pdf_literals(const std::string& block) {
    std::string out;
    for (std::size_t i = 0; i < block.size(); ++i) {
        if (block[i] != '(') continue;
        int depth = 1;
        for (++i; i < block.size() && depth > 0; ++i) {
            char c = block[i];
            if (c == '\\' && i + 1 < block.size()) {
                const char e = block[++i];
                if (e >= '0' && e <= '7') { // octal: up to three digits
                    int v = e - '0';
                    for (int k = 0; k < 2 && i + 1 < block.size() && block[i + 1] >= '0' &&
                                    block[i + 1] <= '7';
                         ++k)
                        v = 8 * v + (block[++i] - '0');
                    out.push_back(static_cast<char>(v));
                } else {
                    out.push_back(e == 'n' ? '\n' : e);
                }
                continue;
            }
            if (c == '(') ++depth;
            if (c == ')' && --depth == 0) break;
            out.push_back(c);
        }
    }
    return out;
}

inline PdfText read_pdf_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    const std::string d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    PdfText r;
    std::smatch mb;
    if (std::regex_search(d, mb, std::regex(R"(/MediaBox\s*\[\s*0\s+0\s+([0-9.]+)\s+([0-9.]+))"))) {
        r.width_pt = std::stod(mb[1].str());
        r.height_pt = std::stod(mb[2].str());
    }
    for (std::size_t at = d.find("stream"); at != std::string::npos;
         at = d.find("stream", at + 6)) {
        if (at >= 3 && d.compare(at - 3, 3, "end") == 0) continue;
        std::size_t b = at + 6;
        if (b < d.size() && d[b] == '\r') ++b;
        if (b < d.size() && d[b] == '\n') ++b;
        const std::size_t e = d.find("endstream", b);
        if (e == std::string::npos) break;
        const std::string s = inflate_all(d.substr(b, e - b));
        for (std::size_t t = s.find("BT"); t != std::string::npos; t = s.find("BT", t + 2)) {
            const std::size_t end = s.find("ET", t);
            if (end == std::string::npos) break;
            const std::string block = s.substr(t + 2, end - t - 2);
            std::istringstream tok(block);
            std::vector<std::string> w;
            for (std::string x; tok >> x;) {
                if (x == "Tm" && w.size() >= 6)
                    r.sizes_pt.push_back(
                        std::hypot(std::stod(w[w.size() - 6]), std::stod(w[w.size() - 5])));
                w.push_back(x);
            }
            r.text += pdf_literals(block) + "\n";
            t = end;
        }
        at = e;
    }
    return r;
}

} // namespace pilelab::test

// SPDX-License-Identifier: MIT
// Photo loading and the working copy (see photo.h).
#include "vision/photo.h"

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

// libjpeg's headers in this order, after <cstdio>: jerror.h numbers its messages by the version
// jpeglib.h defines
// clang-format off
#include <jpeglib.h>
#include <jerror.h>
// clang-format on
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace pilelab::vision {
namespace {

/// libjpeg's error manager, keeping the first fatal error or corrupt-data warning (not printed).
struct JpegErrors {
    jpeg_error_mgr mgr; ///< first: libjpeg hands back &mgr
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

void jpeg_fail(j_common_ptr c) {
    auto* e = reinterpret_cast<JpegErrors*>(c->err);
    c->err->format_message(c, e->message);
    std::longjmp(e->jump, 1);
}

void jpeg_warn(j_common_ptr c, int level) {
    auto* e = reinterpret_cast<JpegErrors*>(c->err);
    // the warnings of damaged entropy-coded data (lost or garbled rows); not those that
    // cameras and encoders cause harmlessly (extraneous bytes before a marker, odd scan
    // parameters of a progressive file), which decode to the whole picture
    switch (c->err->msg_code) {
    case JWRN_ARITH_BAD_CODE:
    case JWRN_HIT_MARKER:
    case JWRN_HUFF_BAD_CODE:
    case JWRN_JPEG_EOF:
    case JWRN_MUST_RESYNC:
        if (level < 0 && e->message[0] == '\0') c->err->format_message(c, e->message);
        break;
    default:
        break;
    }
}

/// What libjpeg finds wrong decoding a JPEG, or "" if nothing. A scan cut short or overwritten
/// decodes to grey or garbled rows with only a warning on stderr (OpenCV returns the image),
/// so every scan line is decoded here (at 1/8 scale: all the coefficients, a fraction of the
/// inverse DCT).
std::string jpeg_damage(const std::string& bytes) {
    jpeg_decompress_struct cinfo{};
    JpegErrors err;
    err.message[0] = '\0';
    cinfo.err = jpeg_std_error(&err.mgr);
    err.mgr.error_exit = jpeg_fail;
    err.mgr.emit_message = jpeg_warn;
    if (setjmp(err.jump)) {
        jpeg_destroy_decompress(&cinfo);
        return err.message;
    }
    jpeg_create_decompress(&cinfo);
    jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
    jpeg_read_header(&cinfo, TRUE);
    cinfo.scale_num = 1;
    cinfo.scale_denom = 8;
    jpeg_start_decompress(&cinfo);
    JSAMPARRAY row = cinfo.mem->alloc_sarray(reinterpret_cast<j_common_ptr>(&cinfo), JPOOL_IMAGE,
                                             cinfo.output_width * cinfo.output_components, 1);
    while (cinfo.output_scanline < cinfo.output_height && err.message[0] == '\0')
        jpeg_read_scanlines(&cinfo, row, 1);
    if (err.message[0] == '\0') jpeg_finish_decompress(&cinfo);
    jpeg_destroy_decompress(&cinfo);
    return err.message;
}

} // namespace

Photo make_photo(const cv::Mat& image, const std::string& name) {
    if (image.empty()) throw VisionError(name + ": empty image (no pixels)");
    if (image.depth() != CV_8U)
        throw VisionError(name + ": only 8-bit images are supported (this one has depth " +
                          std::to_string(image.depth()) + ")");
    if (image.cols < 32 || image.rows < 32)
        throw VisionError(name + ": image too small (" + std::to_string(image.cols) + "x" +
                          std::to_string(image.rows) + " px)");
    Photo p;
    p.name = name;
    switch (image.channels()) {
    case 1:
        cv::cvtColor(image, p.image, cv::COLOR_GRAY2BGR);
        break;
    case 3:
        p.image = image;
        break;
    case 4:
        cv::cvtColor(image, p.image, cv::COLOR_BGRA2BGR);
        break;
    default:
        throw VisionError(name + ": unsupported number of channels (" +
                          std::to_string(image.channels()) + ")");
    }
    // an integer reduction keeps INTER_AREA on its fast path (a 12-MP photo: 8 ms, not 50)
    const int side = std::max(p.image.cols, p.image.rows);
    const int factor = (side + work_max_side_px - 1) / work_max_side_px;
    if (factor > 1) {
        cv::resize(p.image, p.work, cv::Size(p.image.cols / factor, p.image.rows / factor), 0, 0,
                   cv::INTER_AREA);
        p.work_scale = 1.0 / factor;
    } else {
        p.work = p.image;
        p.work_scale = 1;
    }
    return p;
}

Photo load_photo(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::exists(path, ec)) throw VisionError(path + ": no such file");
    if (fs::is_directory(path, ec)) throw VisionError(path + ": is a folder, not a photo");
    if (fs::file_size(path, ec) == 0) throw VisionError(path + ": empty file");
    { // a JPEG cut short decodes without an error (grey rows): its end-of-image marker is missing
        std::ifstream in(path, std::ios::binary);
        std::string bytes(2, '\0');
        in.read(bytes.data(), 2);
        if (bytes == "\xFF\xD8") {
            bytes.append(std::istreambuf_iterator<char>(in), {});
            if (bytes.find("\xFF\xD9", bytes.size() - std::min<std::size_t>(bytes.size(), 1024)) ==
                std::string::npos)
                throw VisionError(path + ": a truncated JPEG (no end-of-image marker): the file "
                                         "was cut short");
            if (const std::string why = jpeg_damage(bytes); !why.empty())
                throw VisionError(path + ": damaged JPEG (libjpeg: " + why + ")");
        }
    }
    cv::Mat m;
    try {
        m = cv::imread(path, cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
        throw VisionError(path + ": cannot decode the image (" + e.msg + ")");
    }
    if (m.empty())
        throw VisionError(path + ": cannot read the image (not an image OpenCV can decode, or "
                                 "damaged)");
    return make_photo(m, path);
}

double sample_bilinear(const cv::Mat& m, double x, double y) {
    x = std::clamp(x, 0.0, m.cols - 1.0);
    y = std::clamp(y, 0.0, m.rows - 1.0);
    const int x0 = std::min(static_cast<int>(x), m.cols - 2 < 0 ? 0 : m.cols - 2);
    const int y0 = std::min(static_cast<int>(y), m.rows - 2 < 0 ? 0 : m.rows - 2);
    const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
    const double fx = x - x0, fy = y - y0;
    auto at = [&](int r, int c) -> double {
        return m.depth() == CV_8U ? m.at<unsigned char>(r, c) : m.at<float>(r, c);
    };
    return (1 - fy) * ((1 - fx) * at(y0, x0) + fx * at(y0, x1)) +
           fy * ((1 - fx) * at(y1, x0) + fx * at(y1, x1));
}

} // namespace pilelab::vision

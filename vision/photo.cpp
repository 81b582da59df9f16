// SPDX-License-Identifier: MIT
// Photo loading and the working copy (see photo.h).
#include "vision/photo.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace pilelab::vision {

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
        unsigned char head[2] = {0, 0};
        in.read(reinterpret_cast<char*>(head), 2);
        if (head[0] == 0xFF && head[1] == 0xD8) {
            const auto size = static_cast<std::streamoff>(fs::file_size(path, ec));
            const std::streamoff tail = std::min<std::streamoff>(size, 1024);
            std::string end(static_cast<std::size_t>(tail), '\0');
            in.seekg(size - tail);
            in.read(end.data(), tail);
            if (end.find("\xFF\xD9") == std::string::npos)
                throw VisionError(path + ": a truncated JPEG (no end-of-image marker): the file "
                                         "was cut short");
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

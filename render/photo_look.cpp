// SPDX-License-Identifier: MIT
#include "render/photo_look.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace pilelab::render {
namespace {

/// A well-mixed 64-bit hash (splitmix64's finaliser) -> [0, 1).
double unit_hash(std::uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return static_cast<double>(x >> 11) * 0x1.0p-53;
}

std::uint8_t clamp8(double v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
}

/// A zero-mean, unit-sd noise field of the picture's size, smoothed by the given kernel.
cv::Mat noise_field(cv::Size size, cv::RNG& rng, cv::Size kernel, double sx, double sy) {
    cv::Mat n(size, CV_32F);
    rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
    cv::GaussianBlur(n, n, kernel, sx, sy, cv::BORDER_REFLECT);
    cv::Scalar mean, sd;
    cv::meanStdDev(n, mean, sd);
    n = (n - mean[0]) / std::max(sd[0], 1e-9);
    return n;
}

} // namespace

std::vector<Rgb> photo_species_colors() {
    std::vector<Rgb> c = default_species_colors();
    c.at(0) = Rgb{198, 214, 203}; // soda-lime glass beads: light grey-green
    c.at(1) = Rgb{178, 146, 104}; // river sand: brown-beige
    return c;
}

Rgb photo_plate_color() {
    return Rgb{64, 64, 62};
}

Rgb photo_grain_color(Rgb base, int species, std::size_t grain) {
    const std::uint64_t key = (static_cast<std::uint64_t>(grain) << 8) ^ 0x5eedULL;
    const double u1 = unit_hash(key), u2 = unit_hash(key + 1), u3 = unit_hash(key + 2);
    double r = base.r, g = base.g, b = base.b;
    if (species == 1) {
        // sand: between a pale beige, the base tone and a dark brown, plus a grey cast
        const double pale[3] = {206, 184, 146}, dark[3] = {132, 98, 66};
        const double t = 2 * u1 - 1;
        const double* to = t > 0 ? pale : dark;
        const double w = std::abs(t) * 0.8;
        r += w * (to[0] - r);
        g += w * (to[1] - g);
        b += w * (to[2] - b);
        const double grey = 0.25 * u3, mean = (r + g + b) / 3;
        r += grey * (mean - r);
        g += grey * (mean - g);
        b += grey * (mean - b);
        const double l = 0.88 + 0.24 * u2;
        r *= l;
        g *= l;
        b *= l;
    } else {
        const double l = (species == 0 ? 0.96 + 0.08 * u2 : 0.94 + 0.12 * u2);
        r *= l;
        g *= l * (species == 0 ? 1.0 + 0.02 * (u1 - 0.5) : 1.0);
        b *= l;
    }
    return Rgb{clamp8(r), clamp8(g), clamp8(b)};
}

void apply_photo_look(cv::Mat& bgr, Rgb plate, std::uint64_t seed) {
    CV_Assert(bgr.type() == CV_8UC3);
    const cv::Size size = bgr.size();
    cv::RNG rng(seed * 0x9e3779b97f4a7c15ULL + 0x1234567ULL);
    // plate texture: streaks of a brushed finish (long along x) and broad blotches
    const cv::Mat streaks = noise_field(size, rng, cv::Size(61, 3), 18.0, 0.8);
    cv::Mat blotch(std::max(2, size.height / 24), std::max(2, size.width / 24), CV_32F);
    rng.fill(blotch, cv::RNG::NORMAL, 0.0, 1.0);
    cv::resize(blotch, blotch, size, 0, 0, cv::INTER_CUBIC);
    cv::GaussianBlur(blotch, blotch, cv::Size(0, 0), 6.0);
    cv::Scalar bm, bs;
    cv::meanStdDev(blotch, bm, bs);
    blotch = (blotch - bm[0]) / std::max(bs[0], 1e-9);

    cv::Mat img;
    bgr.convertTo(img, CV_32FC3);
    const float pb = plate.b, pg = plate.g, pr = plate.r;
    const double cx = 0.45 * size.width, cy = 0.42 * size.height; // the lamp, off the axis
    const double r_max = std::hypot(std::max(cx, size.width - cx), std::max(cy, size.height - cy));
    for (int y = 0; y < size.height; ++y) {
        auto* row = img.ptr<cv::Vec3f>(y);
        const float* st = streaks.ptr<float>(y);
        const float* bl = blotch.ptr<float>(y);
        for (int x = 0; x < size.width; ++x) {
            cv::Vec3f& c = row[x];
            // how much of the pixel is plate (1 on the plain background, 0 on grains)
            const float d =
                std::max({std::abs(c[0] - pb), std::abs(c[1] - pg), std::abs(c[2] - pr)});
            const float w = std::clamp(1.0f - d / 28.0f, 0.0f, 1.0f);
            const float tex = 1.0f + 0.045f * st[x] + 0.035f * bl[x];
            c[0] += w * (pb * tex + 0.8f * bl[x] - pb);
            c[1] += w * (pg * tex - pg);
            c[2] += w * (pr * tex - 0.5f * bl[x] - pr);
            // soft light: a broad lamp above the pile, falling off towards the corners
            const double rr = std::hypot(x - cx, y - cy) / r_max;
            c *= static_cast<float>(1.0 - 0.16 * rr * rr);
        }
    }
    cv::GaussianBlur(img, img, cv::Size(0, 0), 0.55); // lens and demosaicing softness
    // sensor noise: read noise and shot noise (variance growing with the signal)
    cv::Mat n(size, CV_32FC3);
    rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
    for (int y = 0; y < size.height; ++y) {
        auto* row = img.ptr<cv::Vec3f>(y);
        const auto* nr = n.ptr<cv::Vec3f>(y);
        for (int x = 0; x < size.width; ++x)
            for (int k = 0; k < 3; ++k) {
                const float v = std::max(row[x][k], 0.0f);
                row[x][k] = v + std::sqrt(2.0f * 2.0f + 0.035f * v) * nr[x][k];
            }
    }
    img.convertTo(bgr, CV_8UC3); // rounds and saturates
}

} // namespace pilelab::render

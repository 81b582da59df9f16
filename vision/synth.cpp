// SPDX-License-Identifier: MIT
// Synthetic pile photos and tilt-test videos with known truth (see synth.h). Pixels are shaded
// procedurally: each image pixel is mapped to the table plane through the camera homography
// and coloured from hashed noise, so textures, the outline and the marker keep their metric
// size under perspective. Rows are drawn in parallel; the hashes make the result independent
// of the thread count.
#include "vision/synth.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "vision/aruco_adapter.h"
#include "vision/plane_map.h"

namespace pilelab::vision::synth {
namespace {

constexpr double pi = 3.14159265358979323846;
constexpr double deg = pi / 180;

std::uint64_t mix(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}
std::uint64_t hash2(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
    return mix(seed ^ mix(static_cast<std::uint64_t>(ix) * 0x632BE59BD9B4E019ull +
                          static_cast<std::uint64_t>(iy)));
}
double u01(std::uint64_t h) {
    return static_cast<double>(h >> 11) * 0x1.0p-53;
}
double smooth(double t) {
    return t * t * (3 - 2 * t);
}
double smoothstep(double a, double b, double x) {
    return smooth(std::clamp((x - a) / (b - a), 0.0, 1.0));
}

/// Value noise in [0, 1].
double vnoise(double x, double y, std::uint64_t seed) {
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
    const double tx = smooth(x - fx), ty = smooth(y - fy);
    const double a = u01(hash2(ix, iy, seed)), b = u01(hash2(ix + 1, iy, seed));
    const double c = u01(hash2(ix, iy + 1, seed)), d = u01(hash2(ix + 1, iy + 1, seed));
    return (a + (b - a) * tx) * (1 - ty) + (c + (d - c) * tx) * ty;
}
/// Fractal noise in about [-1, 1].
double fbm(double x, double y, std::uint64_t seed, int octaves) {
    double s = 0, a = 1, n = 0;
    for (int o = 0; o < octaves; ++o) {
        s += a * (2 * vnoise(x, y, seed + static_cast<std::uint64_t>(o) * 7919) - 1);
        n += a;
        a *= 0.5;
        x *= 2.03, y *= 2.03;
    }
    return s / n;
}

cv::Vec3d lerp(const cv::Vec3d& a, const cv::Vec3d& b, double t) {
    return a + (b - a) * t;
}

/// A star-shaped outline about `c`: radius as a function of the polar angle (tabulated).
struct Outline {
    cv::Point2d c;
    std::vector<double> lut; // radius at angle 2 pi i / n (plane angle atan2(dy, dx))
    double r_max = 0;
    double radius(double a) const {
        const double n = static_cast<double>(lut.size());
        double x = a / (2 * pi) * n;
        x -= n * std::floor(x / n);
        const auto i = static_cast<std::size_t>(x) % lut.size();
        const double f = x - std::floor(x);
        return lut[i] * (1 - f) + lut[(i + 1) % lut.size()] * f;
    }
    /// Radial signed distance (mm): negative inside.
    double sd(cv::Point2d p) const {
        const cv::Point2d d = p - c;
        return std::hypot(d.x, d.y) - radius(std::atan2(d.y, d.x));
    }
};

Outline make_outline(cv::Point2d c, double R, double lobes, std::mt19937_64& rng) {
    std::normal_distribution<double> N(0, 1);
    std::uniform_real_distribution<double> U(0, 2 * pi);
    std::vector<std::array<double, 3>> h; // n, amplitude (mm), phase
    for (int n = 2; n <= 6; ++n)
        h.push_back({double(n), lobes * R * N(rng) / std::sqrt(2.5), U(rng)});
    for (int n = 7; n <= 40; ++n) h.push_back({double(n), 0.35 * N(rng) * 6 / n, U(rng)});
    Outline o;
    o.c = c;
    o.lut.resize(4096);
    for (std::size_t i = 0; i < o.lut.size(); ++i) {
        const double a = 2 * pi * static_cast<double>(i) / static_cast<double>(o.lut.size());
        double r = R;
        for (const auto& k : h) r += k[1] * std::cos(k[0] * a + k[2]);
        o.lut[i] = std::max(0.3 * R, r);
        o.r_max = std::max(o.r_max, o.lut[i]);
    }
    return o;
}

struct Worley {
    double f1 = 1e9, f2 = 1e9;
    std::uint64_t id = 0;
};
Worley worley(cv::Point2d p, double cell, std::uint64_t seed) {
    const double gx = p.x / cell, gy = p.y / cell;
    const auto cx = static_cast<std::int64_t>(std::floor(gx)),
               cy = static_cast<std::int64_t>(std::floor(gy));
    Worley w;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
            const std::uint64_t h = hash2(cx + dx, cy + dy, seed);
            const double px = static_cast<double>(cx + dx) + 0.1 + 0.8 * u01(h);
            const double py = static_cast<double>(cy + dy) + 0.1 + 0.8 * u01(mix(h));
            const double d = std::hypot(gx - px, gy - py) * cell;
            if (d < w.f1) {
                w.f2 = w.f1;
                w.f1 = d;
                w.id = h;
            } else if (d < w.f2) {
                w.f2 = d;
            }
        }
    return w;
}

bool is_glass(std::uint64_t id, Grain g) {
    return g == Grain::glass || (g == Grain::mixture && u01(mix(id ^ 0x33ull)) < 0.5);
}

cv::Vec3d grain_colour(std::uint64_t id, Grain g) {
    const double u = u01(mix(id ^ 0x51ull)), j = 0.85 + 0.3 * u01(mix(id ^ 0x77ull));
    const bool glass = is_glass(id, g);
    cv::Vec3d c;
    if (glass) {
        c = u < 0.8 ? cv::Vec3d(188, 206, 182) : cv::Vec3d(140, 158, 138); // greenish, translucent
    } else if (u < 0.45) {
        c = {105, 150, 190}; // tan
    } else if (u < 0.65) {
        c = {150, 185, 212}; // light
    } else if (u < 0.8) {
        c = {70, 100, 140}; // brown
    } else if (u < 0.88) {
        c = {50, 55, 62}; // dark
    } else if (u < 0.95) {
        c = {172, 184, 194}; // quartz
    } else {
        c = {80, 110, 170}; // reddish
    }
    return c * j;
}

/// A clear glass bead over `bg` (the table under it): mostly the table seen through it, a
/// dark refraction rim towards its outline (`rim` 0 at the centre .. 1 at the outline) and a
/// specular highlight; `seen_through` is how much of the table shows (less under several
/// layers of beads).
cv::Vec3d clear_bead(const cv::Vec3d& bg, double rim, double seen_through, bool highlight) {
    const cv::Vec3d glass(196, 208, 200);
    cv::Vec3d c = seen_through * cv::Vec3d(bg[0] * 0.93, bg[1] * 0.97, bg[2] * 0.94) +
                  (1 - seen_through) * glass;
    c *= 1 - 0.5 * smoothstep(0.55, 0.95, rim);
    if (highlight && rim < 0.2) c = {252, 252, 252};
    return c;
}

/// Colour of the grain layer at p (mm): grains with dark gaps, highlights on glass. With
/// `clear` glass beads show the table `bg` through them, the more so the nearer the outline
/// (`depth_mm` inside it: a single layer at the edge).
cv::Vec3d grains_at(cv::Point2d p, double grain_mm, Grain g, std::uint64_t seed,
                    const cv::Vec3d& bg = {}, bool clear = false, double depth_mm = 1e9) {
    const Worley w = worley(p, grain_mm, seed);
    const bool glass = is_glass(w.id, g);
    cv::Vec3d c = grain_colour(w.id, g);
    const double edge = (w.f2 - w.f1) / grain_mm;
    const double layers = std::clamp(depth_mm / (3 * grain_mm), 0.0, 1.0); // 0 at the outline
    if (u01(mix(w.id ^ 0x99ull)) < 0.03) // a missing grain: a hole, the table at the edge
        return clear && layers < 0.7 ? bg * (0.8 + 0.15 * layers) : c * 0.3;
    if (clear && glass) {
        if (edge < 0.06) return bg * (0.75 - 0.3 * layers); // the gap: shadowed table
        return clear_bead(bg, 1 - std::min(1.0, edge / 0.45), 0.9 - 0.6 * layers,
                          u01(mix(w.id ^ 0x42ull)) < 0.5 && w.f1 < 0.16 * grain_mm);
    }
    if (edge < 0.07) return c * 0.45; // gap between grains
    c *= std::clamp(0.85 + 0.3 * (1 - w.f1 / (0.7 * grain_mm)), 0.8, 1.15);
    if (glass && u01(mix(w.id ^ 0x42ull)) < 0.3 && w.f1 < 0.14 * grain_mm) c = {250, 250, 250};
    return c;
}

cv::Vec3d background_at(cv::Point2d p, const PileScene& s, std::uint64_t seed) {
    switch (s.background) {
    case Background::paper: {
        const double v = 1 + 0.03 * fbm(p.x / 40, p.y / 40, seed, 3) +
                         0.025 * fbm(p.x / 0.6, p.y / 0.6, seed + 1, 2);
        return cv::Vec3d(222, 226, 228) * v;
    }
    case Background::card: {
        const double v = 1 + 0.04 * fbm(p.x / 50, p.y / 50, seed, 3) +
                         0.03 * fbm(p.x / 0.8, p.y / 0.8, seed + 1, 2);
        return cv::Vec3d(s.card_bgr[0], s.card_bgr[1], s.card_bgr[2]) * v;
    }
    case Background::wood: {
        const double a = 0.3; // grain direction
        const double along = p.x * std::cos(a) + p.y * std::sin(a),
                     across = -p.x * std::sin(a) + p.y * std::cos(a);
        const double ring =
            0.5 + 0.5 * std::sin(2 * pi * (across + 4 * fbm(along / 60, across / 25, seed, 3)) / 7);
        const double streak = fbm(along / 12, across / 0.5, seed + 2, 3);
        cv::Vec3d c =
            lerp(cv::Vec3d(115, 165, 210), cv::Vec3d(82, 128, 178), smoothstep(0.6, 0.97, ring));
        return c * (1 + 0.08 * streak + 0.04 * fbm(p.x / 80, p.y / 80, seed + 3, 2));
    }
    case Background::cloth: {
        const double w = std::sin(2 * pi * p.x / 1.1) * std::sin(2 * pi * p.y / 1.1);
        const double v = 1 + 0.12 * w + 0.08 * fbm(p.x / 20, p.y / 20, seed, 3) +
                         0.05 * fbm(p.x / 0.5, p.y / 0.5, seed + 1, 2);
        return cv::Vec3d(62, 60, 58) * v;
    }
    }
    return {128, 128, 128};
}

/// The calibration target's colour at p, or false when p is not on its paper.
bool target_at(cv::Point2d p, const PileScene& s, const cv::Mat& marker, cv::Vec3d* out) {
    if (s.target == Target::none) return false;
    const double a = -s.target_rotation_deg * deg; // into the target frame
    const cv::Point2d d = p - s.target_center_mm;
    const double u = d.x * std::cos(a) - d.y * std::sin(a),
                 v = d.x * std::sin(a) + d.y * std::cos(a);
    const cv::Vec3d white(232, 234, 234), black(28, 28, 30);
    if (s.target == Target::marker) {
        const double S = s.marker_mm, half = S / 2 + 0.25 * S;
        if (std::abs(u) > half || std::abs(v) > half) return false;
        if (std::abs(u) >= S / 2 || std::abs(v) >= S / 2) {
            *out = white;
            return true;
        }
        const int i = std::clamp(static_cast<int>((u + S / 2) / (S / 6)), 0, 5);
        const int j = std::clamp(static_cast<int>((v + S / 2) / (S / 6)), 0, 5);
        *out = marker.at<unsigned char>(j, i) > 127 ? white : black;
        return true;
    }
    const double q = s.square_mm;
    const double W = (s.board_cols + 1) * q, H = (s.board_rows + 1) * q;
    if (std::abs(u) > W / 2 + 0.5 * q || std::abs(v) > H / 2 + 0.5 * q) return false;
    if (std::abs(u) >= W / 2 || std::abs(v) >= H / 2) {
        *out = white;
        return true;
    }
    const int i = static_cast<int>((u + W / 2) / q), j = static_cast<int>((v + H / 2) / q);
    *out = ((i + j) % 2 == 0) ? black : white;
    return true;
}

struct Stray {
    cv::Point2d c;
    double r;
    std::uint64_t id;
};

/// plane mm -> image px for the camera of the scene (see vision/README.md, "Test images").
cv::Matx33d camera_homography(const PileScene& s) {
    const double D = 600; // camera distance to the axis (mm)
    const double tau = s.tilt_deg * deg, psi = s.azimuth_deg * deg, rho = s.roll_deg * deg;
    const double f = s.px_per_mm * D / std::sqrt(std::cos(tau));
    const cv::Vec3d C(-D * std::sin(tau) * std::sin(psi), -D * std::sin(tau) * std::cos(psi),
                      D * std::cos(tau));
    const cv::Vec3d z = -C / D;
    const cv::Vec3d x0(std::cos(psi), -std::sin(psi), 0);
    const cv::Vec3d y0 = z.cross(x0);
    const cv::Vec3d x = std::cos(rho) * x0 + std::sin(rho) * y0,
                    y = -std::sin(rho) * x0 + std::cos(rho) * y0;
    const cv::Matx33d R(x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]);
    const cv::Vec3d t = -(R * C);
    const cv::Vec3d c1 = R * cv::Vec3d(1, 0, 0), c2 = R * cv::Vec3d(0, -1, 0);
    const cv::Matx33d M(c1[0], c2[0], t[0], c1[1], c2[1], t[1], c1[2], c2[2], t[2]);
    const double cx = s.image_size.width / 2.0 - 0.5 + s.axis_offset_px.x;
    const double cy = s.image_size.height / 2.0 - 0.5 + s.axis_offset_px.y;
    const cv::Matx33d K(f, 0, cx, 0, f, cy, 0, 0, 1);
    return K * M;
}

cv::Point2d apply(const cv::Matx33d& H, cv::Point2d p) {
    const cv::Vec3d v = H * cv::Vec3d(p.x, p.y, 1);
    return {v[0] / v[2], v[1] / v[2]};
}

void finish(cv::Mat& img, double blur, double noise, int jpeg, std::mt19937_64& rng) {
    if (blur > 0) cv::GaussianBlur(img, img, cv::Size(0, 0), blur);
    if (noise > 0) {
        cv::RNG r(rng());
        cv::Mat n(img.size(), CV_32FC3);
        r.fill(n, cv::RNG::NORMAL, 0, noise);
        cv::Mat f;
        img.convertTo(f, CV_32FC3);
        f += n;
        f.convertTo(img, CV_8UC3);
    }
    if (jpeg > 0) {
        std::vector<unsigned char> buf;
        cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, jpeg});
        img = cv::imdecode(buf, cv::IMREAD_COLOR);
    }
}

enum class Scene { pile, before };

cv::Mat render(const PileScene& s, const cv::Matx33d& H, const Outline& o,
               const std::vector<Stray>& stray, Scene what, std::uint64_t seed) {
    const cv::Matx33d Hi = H.inv();
    const cv::Mat marker =
        s.target == Target::marker ? draw_aruco_marker(s.marker_id, 6) : cv::Mat();
    const cv::Point2d light(std::cos(s.light_azimuth_deg * deg),
                            -std::sin(s.light_azimuth_deg * deg));
    const double La = s.light_azimuth_deg * deg;
    const double sh_dir = 2 * pi * u01(mix(seed ^ 0x5eedull));
    const cv::Point2d sh_n(std::cos(sh_dir), std::sin(sh_dir));
    const cv::Point2d sh_p = o.c + (o.r_max * 0.6) * sh_n;
    const double tube_wall = 2.5;
    const double shadow_len = what == Scene::before ? 2 * s.shadow_length_mm : s.shadow_length_mm;
    // stray grains bucketed on a 4 mm grid
    const double bucket = 4;
    const double ext = o.r_max + 80;
    const int nb = static_cast<int>(2 * ext / bucket) + 1;
    std::vector<std::vector<int>> grid(static_cast<std::size_t>(nb * nb));
    auto cell_of = [&](cv::Point2d p, int& bx, int& by) {
        bx = static_cast<int>((p.x - o.c.x + ext) / bucket);
        by = static_cast<int>((p.y - o.c.y + ext) / bucket);
        return bx >= 0 && by >= 0 && bx < nb && by < nb;
    };
    for (std::size_t i = 0; i < stray.size(); ++i) {
        int bx = 0, by = 0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx)
                if (cell_of(stray[i].c + cv::Point2d(dx * bucket, dy * bucket), bx, by))
                    grid[static_cast<std::size_t>(by * nb + bx)].push_back(static_cast<int>(i));
    }
    for (auto& g : grid) {
        std::sort(g.begin(), g.end());
        g.erase(std::unique(g.begin(), g.end()), g.end());
    }
    const double rim2 = std::pow(0.5 * std::hypot(s.image_size.width, s.image_size.height), 2);
    const cv::Point2d ic(s.image_size.width / 2.0, s.image_size.height / 2.0);

    cv::Mat img(s.image_size, CV_8UC3);
    cv::parallel_for_(cv::Range(0, img.rows), [&](const cv::Range& rows) {
        for (int y = rows.start; y < rows.end; ++y) {
            auto* row = img.ptr<cv::Vec3b>(y);
            for (int x = 0; x < img.cols; ++x) {
                const cv::Point2d p = apply(Hi, cv::Point2d(x, y));
                cv::Vec3d c;
                bool on_pile = false;
                bool on_target = target_at(p, s, marker, &c);
                if (on_target) {
                    // anti-alias the printed target (4x4 samples): its edges calibrate the scale
                    cv::Vec3d sum(0, 0, 0);
                    for (int j = 0; j < 4; ++j)
                        for (int i = 0; i < 4; ++i) {
                            cv::Vec3d ci;
                            const cv::Point2d q =
                                apply(Hi, cv::Point2d(x + (i - 1.5) / 4, y + (j - 1.5) / 4));
                            if (!target_at(q, s, marker, &ci)) ci = background_at(q, s, seed);
                            sum += ci;
                        }
                    c = sum / 16.0;
                }
                if (!on_target) {
                    c = background_at(p, s, seed);
                    if (what == Scene::pile) {
                        const double sd = o.sd(p);
                        if (sd < 0) {
                            on_pile = true;
                            c = grains_at(p, s.grain_mm, s.grain, seed + 11, c, s.clear_glass, -sd);
                            const cv::Point2d d = p - o.c;
                            const double rr = std::hypot(d.x, d.y);
                            const double az = std::atan2(-d.y, d.x);
                            c *= 1 + 0.18 * std::cos(az - La) * std::min(1.0, rr / (0.3 * o.r_max));
                        } else {
                            int bx = 0, by = 0;
                            if (cell_of(p, bx, by))
                                for (int i : grid[static_cast<std::size_t>(by * nb + bx)]) {
                                    const Stray& g = stray[static_cast<std::size_t>(i)];
                                    const double dd = std::hypot(p.x - g.c.x, p.y - g.c.y);
                                    if (dd < g.r) {
                                        c = s.clear_glass && is_glass(g.id, s.grain)
                                                ? clear_bead(c, dd / g.r, 0.9,
                                                             u01(mix(g.id ^ 0x42ull)) < 0.5)
                                                : grain_colour(g.id, s.grain) *
                                                      (0.8 + 0.3 * (1 - dd / g.r));
                                        on_pile = true;
                                    }
                                }
                        }
                    } else {
                        const double rr = std::hypot(p.x, p.y);
                        if (rr < s.R_i_mm) {
                            on_pile = true;
                            c = grains_at(p, s.grain_mm, s.grain, seed + 11);
                        } else if (rr < s.R_i_mm + tube_wall) {
                            on_pile = true;
                            const double t = (rr - s.R_i_mm) / tube_wall;
                            c = 0.75 * c + 0.25 * cv::Vec3d(235, 235, 235) +
                                cv::Vec3d(1, 1, 1) *
                                    (40 * std::exp(-std::pow((t - 0.3) / 0.15, 2)));
                        }
                    }
                }
                // light: gradient, vignetting, cast shadow, extra shadow
                double L = 1 + s.light_gradient * (p.x * light.x + p.y * light.y) / 200;
                const double r2 = (x - ic.x) * (x - ic.x) + (y - ic.y) * (y - ic.y);
                L *= 1 - 0.18 * r2 / rim2;
                if (!on_pile && s.shadow > 0) {
                    double sh = 0;
                    for (int j = 1; j <= 6; ++j) {
                        const double t = j / 6.0 * shadow_len;
                        const cv::Point2d q = p + t * light;
                        const double sd = what == Scene::pile
                                              ? o.sd(q)
                                              : std::hypot(q.x, q.y) - s.R_i_mm - tube_wall;
                        sh = std::max(sh, std::clamp(0.5 - sd / 2.0, 0.0, 1.0) *
                                              (1 - 0.5 * t / shadow_len));
                    }
                    L *= 1 - s.shadow * sh;
                }
                if (s.extra_shadow > 0)
                    L *= 1 - s.extra_shadow * smoothstep(-15, 15, (p - sh_p).dot(sh_n));
                c *= L;
                row[x] = cv::Vec3b(cv::saturate_cast<unsigned char>(c[0]),
                                   cv::saturate_cast<unsigned char>(c[1]),
                                   cv::saturate_cast<unsigned char>(c[2]));
            }
        }
    });
    return img;
}

} // namespace

SynthPile make_pile_photo(const PileScene& scene, std::mt19937_64& rng, bool with_before) {
    SynthPile out;
    PileScene s = scene;
    const cv::Matx33d H = camera_homography(s);
    if (s.target_at.x >= 0)
        s.target_center_mm = apply(
            H.inv(), {s.target_at.x * s.image_size.width, s.target_at.y * s.image_size.height});
    const std::uint64_t seed = rng();
    const Outline o = make_outline(s.deposit_offset_mm, s.R_mean_mm, s.lobes, rng);
    // stray grains: most a few mm to a few cm outside, some almost touching
    std::vector<Stray> stray;
    std::uniform_real_distribution<double> U(0, 1);
    std::exponential_distribution<double> E(1.0 / 10);
    for (int i = 0; i < s.stray_grains; ++i) {
        const double a = 2 * pi * U(rng);
        // at least a grain diameter off the edge: closer grains belong to the edge's own
        // roughness, where the truth is uncertain by a grain anyway
        const double gap =
            (i % 5 == 0 ? 1.0 + 0.5 * U(rng) : 1.5 + std::min(45.0, E(rng) / s.grain_mm)) *
            s.grain_mm;
        const double r = (0.35 + 0.4 * U(rng)) * s.grain_mm;
        const double R = o.radius(a) + gap + r;
        stray.push_back({o.c + R * cv::Point2d(std::cos(a), std::sin(a)), r, rng()});
    }
    out.photo = render(s, H, o, stray, Scene::pile, seed);
    finish(out.photo, s.blur_px, s.noise, s.jpeg_quality, rng);
    if (with_before) {
        out.before = render(s, H, o, {}, Scene::before, seed + 1);
        finish(out.before, s.blur_px, s.noise, s.jpeg_quality, rng);
    }
    // truth
    const PlaneMap pm(H.inv(), "truth");
    PileTruth& t = out.truth;
    t.plane_to_image = H;
    t.center_px = apply(H, {0, 0});
    t.px_per_mm = pm.px_per_mm_at(t.center_px);
    const double phi0 = pm.image_x_angle_at(t.center_px);
    const cv::Point2d zero = pm.to_plane(t.center_px); // (0, 0) up to rounding
    for (int k = 0; k < 8; ++k) {
        const double phi = phi0 + k * pi / 4;
        const cv::Point2d d(std::cos(phi), -std::sin(phi));
        double last = 0;
        for (double r = 0; r <= o.r_max + 2 * cv::norm(s.deposit_offset_mm) + 5; r += 0.05)
            if (o.sd(zero + r * d) < 0) last = r;
        double lo = last, hi = last + 0.05;
        for (int it = 0; it < 40; ++it) {
            const double m = 0.5 * (lo + hi);
            (o.sd(zero + m * d) < 0 ? lo : hi) = m;
        }
        t.radii_mm[static_cast<std::size_t>(k)] = 0.5 * (lo + hi);
    }
    t.R_inf_mm = 0;
    for (double r : t.radii_mm) t.R_inf_mm += r / 8;
    // area centroid of the outline
    double A = 0, cx = 0, cy = 0;
    const std::size_t n = o.lut.size();
    for (std::size_t i = 0; i < n; ++i) {
        const double a0 = 2 * pi * static_cast<double>(i) / static_cast<double>(n);
        const double a1 = 2 * pi * static_cast<double>(i + 1) / static_cast<double>(n);
        const cv::Point2d p0 = o.c + o.lut[i] * cv::Point2d(std::cos(a0), std::sin(a0));
        const cv::Point2d p1 = o.c + o.lut[(i + 1) % n] * cv::Point2d(std::cos(a1), std::sin(a1));
        const double cr = p0.x * p1.y - p1.x * p0.y;
        A += cr / 2;
        cx += (p0.x + p1.x) * cr / 6;
        cy += (p0.y + p1.y) * cr / 6;
    }
    t.centroid_px = apply(H, {cx / A, cy / A});
    return out;
}

SynthTilt make_tilt_video(const TiltScene& s, std::mt19937_64& rng) {
    SynthTilt out;
    const double rate = s.rate_deg_per_frame;
    const double onset = (s.theta_s_deg - s.theta0_deg) / rate; // frames
    if (onset < 5)
        throw std::invalid_argument("tilt scene: the onset must be at least 5 frames in");
    const int n = static_cast<int>(std::ceil(onset)) + s.frames_after;
    const double g = 9810; // mm/s^2
    const double mu_k = s.mu_k_ratio * std::tan(s.theta_s_deg * deg);
    out.truth.theta_s_deg = s.theta_s_deg;
    out.truth.onset_frame = onset;
    // slide: integrate from the onset with small steps
    std::vector<double> slide(static_cast<std::size_t>(n), 0.0);
    {
        double t = onset / s.fps, x = 0, v = 0;
        const double dt = 1 / (s.fps * 50);
        for (int i = 0; i < n; ++i) {
            const double ti = i / s.fps;
            while (t + dt <= ti) {
                const double th = (s.theta0_deg + rate * s.fps * t) * deg;
                const double a = std::max(0.0, g * (std::sin(th) - mu_k * std::cos(th)));
                v += a * dt;
                x += v * dt;
                t += dt;
            }
            // a stop at the lower end of the plate keeps the cart in the picture
            const double stop = s.cart_stops ? s.cart_position_mm - s.cart_length_mm / 2 - 5 : 1e9;
            slide[static_cast<std::size_t>(i)] = ti > onset / s.fps ? std::min(x, stop) : 0;
        }
    }
    const std::uint64_t seed = rng();
    // the static scene: a textured wall and a bench under the hinge
    cv::Mat wall(s.image_size, CV_8UC3);
    for (int y = 0; y < wall.rows; ++y)
        for (int x = 0; x < wall.cols; ++x) {
            cv::Vec3d c(s.wall_bgr[0], s.wall_bgr[1], s.wall_bgr[2]);
            c *= 1 + 0.06 * fbm(x / 60.0, y / 60.0, seed, 4) +
                 0.03 * fbm(x / 3.0, y / 3.0, seed + 5, 2);
            c *= 1 - s.wall_gradient * (0.5 * y / wall.rows + 0.5 * x / wall.cols);
            if (y > s.pivot_px.y + 4)
                c = cv::Vec3d(95, 100, 105) * (1 + 0.05 * fbm(x / 8.0, y / 2.0, seed + 9, 2));
            wall.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<unsigned char>(c[0]),
                                                 cv::saturate_cast<unsigned char>(c[1]),
                                                 cv::saturate_cast<unsigned char>(c[2]));
        }
    const double ppm = s.px_per_mm;
    const double L = s.plate_length_mm * ppm, T = s.plate_thickness_mm * ppm;
    const double Lc = s.cart_length_mm * ppm, Hc = s.cart_height_mm * ppm;
    const double feet = s.textured_cart ? 1.5 * ppm : 0.0; // a plain box stands on its base
    for (int i = 0; i < n; ++i) {
        const double th = (s.theta0_deg + rate * i) * deg;
        out.truth.theta_deg.push_back(s.theta0_deg + rate * i);
        out.truth.slide_mm.push_back(slide[static_cast<std::size_t>(i)]);
        const cv::Point2d u(std::cos(th), -std::sin(th)), nr(-std::sin(th), -std::cos(th));
        const double sc = (s.cart_position_mm - slide[static_cast<std::size_t>(i)]) * ppm;
        cv::Mat f = wall.clone();
        cv::parallel_for_(cv::Range(0, f.rows), [&](const cv::Range& rows) {
            for (int y = rows.start; y < rows.end; ++y) {
                auto* row = f.ptr<cv::Vec3b>(y);
                for (int x = 0; x < f.cols; ++x) {
                    const cv::Point2d d = cv::Point2d(x, y) - s.pivot_px;
                    const double a = d.dot(u), b = d.dot(nr); // along, up (px)
                    if (a < -2 || a > L + 2 || b < -2 || b > T + Hc + 2) continue;
                    cv::Vec3d c(row[x][0], row[x][1], row[x][2]);
                    auto cover = [](double lo, double hi, double v) {
                        return std::clamp(std::min(v - lo, hi - v) + 0.5, 0.0, 1.0);
                    };
                    // plate (dark side face)
                    const double kp = cover(0, L, a) * cover(0, T, b);
                    if (kp > 0)
                        c = lerp(c,
                                 cv::Vec3d(s.plate_bgr[0], s.plate_bgr[1], s.plate_bgr[2]) *
                                     (1 + 0.05 * fbm(a / 6, b / 2, seed + 3, 2)),
                                 kp);
                    // cart body with a printed pattern, and its grain feet
                    const double ca = a - sc;
                    const double kc = cover(-Lc / 2, Lc / 2, ca) * cover(T + feet, T + Hc, b);
                    if (kc > 0) {
                        const double q = (ca + Lc / 2) / Lc, h = (b - T - feet) / (Hc - feet);
                        cv::Vec3d body(s.cart_bgr[0], s.cart_bgr[1], s.cart_bgr[2]);
                        if (s.textured_cart) {
                            if (std::fmod(q * 9 + 0.3 * std::floor(h * 3), 1.0) < 0.35)
                                body = {220, 220, 230};
                            if (std::hypot(q - 0.5, (h - 0.5) * Hc / Lc) < 0.14)
                                body = {30, 160, 60};
                        } else {
                            body *= 1 + 0.04 * (h - 0.5); // soft top light, no pattern
                        }
                        c = lerp(c, body, kc);
                    }
                    for (int k = 0; k < (s.textured_cart ? 4 : 0); ++k) {
                        const double fa = (-0.4 + 0.8 * k / 3.0) * Lc;
                        const double kf =
                            cover(fa - 1.5 * ppm, fa + 1.5 * ppm, ca) * cover(T, T + feet + 0.5, b);
                        if (kf > 0) c = lerp(c, cv::Vec3d(60, 95, 135), kf);
                    }
                    row[x] = cv::Vec3b(cv::saturate_cast<unsigned char>(c[0]),
                                       cv::saturate_cast<unsigned char>(c[1]),
                                       cv::saturate_cast<unsigned char>(c[2]));
                }
            }
        });
        if (s.hinge_right) cv::flip(f, f, 1);
        finish(f, s.blur_px, s.noise, s.jpeg_quality, rng);
        out.frames.push_back(f);
    }
    return out;
}

PileScene lab_pile_scene(LabPile c, int i, bool full) {
    auto frac = [](double x) { return x - std::floor(x); };
    const double u1 = frac(0.37 * i + 0.13), u2 = frac(0.61 * i + 0.41), u3 = frac(0.83 * i + 0.7);
    PileScene s;
    s.px_per_mm = full ? 12 + 8 * u1 : 5.0;
    const double field_w = full ? 300 : 240, field_h = full ? 220 : 180;
    s.image_size =
        cv::Size(static_cast<int>(field_w * s.px_per_mm), static_cast<int>(field_h * s.px_per_mm));
    s.R_mean_mm = full ? 64 + 12 * u2 : 52 + 8 * u2;
    s.lobes = 0.03 + 0.05 * u3;
    s.deposit_offset_mm = {4 * std::cos(2.1 * i), 4 * std::sin(2.1 * i)};
    s.grain_mm = 1.6 + 0.8 * frac(0.29 * i);
    s.stray_grains = 40 + (i % 4) * 20;
    s.background = Background::card;
    const cv::Scalar papers[] = {
        {238, 240, 241}, {226, 236, 242}, {214, 218, 220}, {205, 228, 238}, {232, 232, 226}};
    s.card_bgr = papers[i % 5];
    switch (c) {
    case LabPile::glass_on_white:
        s.grain = Grain::glass, s.clear_glass = true, s.card_bgr = papers[i % 2];
        break;
    case LabPile::mixture_on_light:
        s.grain = Grain::mixture, s.clear_glass = i % 3 != 2;
        break;
    case LabPile::sand_on_light:
        s.grain = Grain::sand;
        break;
    case LabPile::cut_by_frame:
        s.grain = i % 2 ? Grain::sand : Grain::mixture, s.clear_glass = true;
        break;
    }
    s.light_azimuth_deg = 360 * frac(0.17 * i);
    s.light_gradient = 0.05 + 0.4 * frac(0.53 * i);
    s.shadow = 0.1 + 0.3 * frac(0.71 * i);
    s.shadow_length_mm = 5 + 10 * frac(0.43 * i);
    s.extra_shadow = i % 4 == 1 ? 0.3 : 0.0;
    // straight above, scale and axis given (--px-per-mm, --center), as in the issue
    s.target = Target::none;
    s.tilt_deg = 0;
    s.roll_deg = -6 + 12 * frac(0.67 * i);
    s.blur_px = (0.6 + 1.0 * frac(0.19 * i)) * (full ? 1.6 : 1.0);
    s.noise = 2 + 4 * frac(0.47 * i);
    s.jpeg_quality = 75 + static_cast<int>(20 * frac(0.59 * i));
    if (c == LabPile::cut_by_frame) {
        // the axis near an edge or a corner: the pile runs out of the frame on one or two sides
        const double R = s.R_mean_mm * s.px_per_mm;
        const double ax = i % 2 ? 0.5 * s.image_size.width - 0.75 * R : 0;
        const double ay = i % 2 == 0 || i % 4 == 3 ? 0.5 * s.image_size.height - 0.75 * R : 0;
        s.axis_offset_px = {ax, ay};
    }
    return s;
}

TiltScene lab_tilt_scene(int i, bool full_hd) {
    auto frac = [](double x) { return x - std::floor(x); };
    const double u1 = frac(0.37 * i + 0.11), u2 = frac(0.61 * i + 0.29), u3 = frac(0.83 * i + 0.5);
    TiltScene s;
    s.image_size = full_hd ? cv::Size(1920, 1080) : cv::Size(640, 360);
    s.plate_length_mm = 300;
    s.px_per_mm = 0.72 * s.image_size.width / s.plate_length_mm;
    s.pivot_px = {0.12 * s.image_size.width, 0.8 * s.image_size.height};
    s.fps = 30;
    s.theta_s_deg = 2 + 13 * u1;
    const double rate_deg_s = 1 + 1.5 * u2;
    s.rate_deg_per_frame = rate_deg_s / s.fps;
    s.theta0_deg = std::max(0.0, s.theta_s_deg - rate_deg_s * (1.6 + 0.8 * u3));
    s.mu_k_ratio = 0.6 + 0.35 * frac(0.29 * i + 0.7);
    s.textured_cart = false;
    const cv::Scalar carts[] = {{40, 40, 200}, {200, 90, 30},  {40, 200, 230},  {235, 235, 235},
                                {60, 160, 50}, {30, 120, 240}, {150, 150, 150}, {70, 60, 55}};
    const cv::Scalar plates[] = {{38, 36, 34}, {20, 20, 22}, {70, 40, 30}, {30, 45, 60}};
    const cv::Scalar walls[] = {
        {170, 185, 195}, {200, 215, 225}, {235, 235, 232}, {210, 190, 160}, {140, 140, 140}};
    s.cart_bgr = carts[i % 8];
    s.plate_bgr = plates[(i / 2) % 4];
    s.wall_bgr = walls[(i / 3) % 5];
    s.wall_gradient = 0.3 * frac(0.47 * i);
    s.cart_length_mm = 40 + 20 * frac(0.53 * i);
    s.cart_height_mm = 15 + 15 * frac(0.71 * i);
    s.cart_position_mm = 180 + 60 * frac(0.19 * i);
    s.hinge_right = i % 2 == 1;
    s.cart_stops = i % 3 != 2;               // every third one slides off and out of the picture
    s.frames_after = s.cart_stops ? 25 : 75; // long enough to leave the picture
    s.blur_px = 0.5 + frac(0.23 * i);
    s.noise = 1 + 3 * frac(0.41 * i);
    s.jpeg_quality = i % 4 == 3 ? 85 : 0;
    return s;
}

void write_mjpg(const std::vector<cv::Mat>& frames, const std::string& path, double fps) {
    if (frames.empty()) throw std::runtime_error(path + ": no frames to write");
    cv::VideoWriter w(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps, frames[0].size(),
                      true);
    if (!w.isOpened()) throw std::runtime_error(path + ": cannot open an MJPG video writer");
    for (const auto& f : frames) w.write(f);
}

} // namespace pilelab::vision::synth

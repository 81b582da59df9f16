// SPDX-License-Identifier: MIT
// Camera matrices, projection to pixels and automatic framing.
#include "render/camera.h"

#include <algorithm>
#include <cmath>

namespace pilelab::render {
namespace {

constexpr double kPi = 3.14159265358979323846;

double percentile(std::vector<double>& v, double pct) {
    if (v.empty()) return 0;
    const auto k = static_cast<std::size_t>(
        std::clamp(std::ceil(pct / 100.0 * static_cast<double>(v.size())) - 1, 0.0,
                   static_cast<double>(v.size() - 1)));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
}

} // namespace

void Camera::basis(Vec3& right, Vec3& true_up, Vec3& back) const {
    back = (eye_m - target_m).normalized();
    right = up.cross(back).normalized();
    true_up = back.cross(right);
}

Mat4 Camera::view_matrix() const {
    Vec3 r, u, b;
    basis(r, u, b);
    Mat4 m = Mat4::Identity();
    m.block<1, 3>(0, 0) = r.transpose();
    m.block<1, 3>(1, 0) = u.transpose();
    m.block<1, 3>(2, 0) = b.transpose();
    m(0, 3) = -r.dot(eye_m);
    m(1, 3) = -u.dot(eye_m);
    m(2, 3) = -b.dot(eye_m);
    return m;
}

Mat4 Camera::projection_matrix() const {
    const double aspect = static_cast<double>(width_px) / height_px;
    const double n = near_m, f = far_m;
    Mat4 p = Mat4::Zero();
    if (projection == Projection::perspective) {
        const double t = 1.0 / std::tan(fov_y_rad / 2);
        p(0, 0) = t / aspect;
        p(1, 1) = t;
        p(2, 2) = -(f + n) / (f - n);
        p(2, 3) = -2 * f * n / (f - n);
        p(3, 2) = -1;
    } else {
        p(0, 0) = 1 / (half_height_m * aspect);
        p(1, 1) = 1 / half_height_m;
        p(2, 2) = -2 / (f - n);
        p(2, 3) = -(f + n) / (f - n);
        p(3, 3) = 1;
    }
    return p;
}

Vec3 Camera::project_px(const Vec3& p_m) const {
    const Eigen::Vector4d v = view_matrix() * p_m.homogeneous();
    const Eigen::Vector4d c = projection_matrix() * v;
    const double x = c.x() / c.w(), y = c.y() / c.w();
    return {(x + 1) / 2 * width_px - 0.5, (1 - y) / 2 * height_px - 0.5, -v.z()};
}

double Camera::px_per_m(double depth_m) const {
    if (projection == Projection::perspective)
        return height_px / (2 * std::tan(fov_y_rad / 2) * depth_m);
    return height_px / (2 * half_height_m);
}

BoundsAccumulator::BoundsAccumulator(const SceneStatic& scene, double pct)
    : scene_(scene), pct_(pct) {}

void BoundsAccumulator::add(const Frame& f) {
    const std::size_t n = f.position_m.size();
    tmp_r_.resize(n);
    tmp_z_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        const Vec3& p = f.position_m[i];
        tmp_r_[i] = std::hypot(p.x(), p.y()) + scene_.radius_m[i];
        tmp_z_[i] = p.z() + scene_.radius_m[i];
    }
    if (n == 0) return;
    const double r = percentile(tmp_r_, pct_), z = percentile(tmp_z_, pct_);
    r_max_ = std::max(r_max_, r);
    z_max_ = std::max(z_max_, z);
    // keep the Pareto front of (r, z): drop cylinders inside another one
    for (const auto& [pr, pz] : profile_)
        if (pr >= r && pz >= z) return;
    std::erase_if(profile_, [&](const auto& q) { return q.first <= r && q.second <= z; });
    profile_.emplace_back(r, z);
}

SceneBounds BoundsAccumulator::bounds() const {
    SceneBounds b;
    std::vector<double> d;
    d.reserve(scene_.radius_m.size());
    for (double r : scene_.radius_m) d.push_back(2 * r);
    b.d_median_m = d.empty() ? 0.002 : percentile(d, 50);
    b.r_max_m = r_max_;
    if (!(b.r_max_m > 0)) b.r_max_m = std::isfinite(scene_.R_i_m) ? scene_.R_i_m : 0.01;
    b.z_min_m = scene_.plane_z_m;
    b.z_max_m = std::max(z_max_, b.z_min_m + b.d_median_m);
    // the plate carries the whole rough base (it would float beyond the plate's edge otherwise)
    double fixed_half = 0;
    for (std::size_t i = 0; i < scene_.fixed_radius_m.size(); ++i) {
        const Vec3& p = scene_.fixed_position_m[i];
        fixed_half = std::max(fixed_half, std::max(std::abs(p.x()), std::abs(p.y())) +
                                              scene_.fixed_radius_m[i]);
    }
    b.plate_half_m = std::max(1.25 * b.r_max_m, 1.02 * fixed_half);
    b.profile_m = profile_;
    if (b.profile_m.empty()) b.profile_m.emplace_back(b.r_max_m, b.z_max_m);
    for (auto& [r, z] : b.profile_m) z = std::max(z, b.z_min_m + b.d_median_m);
    return b;
}

Camera frame_camera(const RenderSettings& s, const SceneBounds& b) {
    Camera c;
    c.projection = s.projection;
    c.width_px = s.width_px;
    c.height_px = s.height_px;
    c.fov_y_rad = s.fov_y_deg * kPi / 180;
    const double aspect = static_cast<double>(s.width_px) / s.height_px;
    const double R = b.r_max_m, z0 = b.z_min_m, z1 = b.z_max_m;
    const double size = std::max(R, z1 - z0);

    if (s.view == View::lab) {
        c.projection = Projection::orthographic;
        c.target_m = Vec3(0, 0, z0);
        c.eye_m = Vec3(0, 0, z1 + 2 * size);
        c.up = Vec3(0, 1, 0);
        const double px_per_m =
            s.lab_px_per_mm > 0
                ? 1000 * s.lab_px_per_mm
                : std::min(s.width_px, s.height_px) /
                      (2 * (s.margin * R + std::clamp(6 * b.d_median_m, 0.15 * R, 0.5 * R)));
        // the free band around the pile (6 grains, within 15-50 % of R): measure-pile refuses
        // a direction whose edge lies within ~2 grains + 5 view px of the photo's border
        c.half_height_m = s.height_px / (2 * px_per_m);
        c.near_m = size;
        c.far_m = z1 - z0 + 4 * size;
        return c;
    }

    Vec3 dir, up(0, 0, 1);
    switch (s.view) {
    case View::iso:
        // off the diagonal of the cut quadrant (x > 0, y > 0), so its two faces read as planes
        dir = s.cut == Cut::half ? Vec3(0.45, 1, 0.8) : Vec3(1, 0.45, 0.8);
        break;
    case View::top:
        dir = Vec3(0, 0, 1);
        up = Vec3(0, 1, 0);
        break;
    case View::side:
        dir = Vec3(0, 1, 0.0);
        break;
    default:
        dir = s.custom_dir;
        up = s.custom_up;
        break;
    }
    dir.normalize();
    // points on the cylinders that hold the pile in some frame
    std::vector<Vec3> pts;
    auto profile = b.profile_m;
    if (profile.empty()) profile.emplace_back(R, z1);
    for (const auto& [r, z] : profile)
        for (int k = 0; k < 48; ++k) {
            const double a = 2 * kPi * k / 48;
            for (double zz : {z0, double(z)})
                pts.emplace_back(r * std::cos(a), r * std::sin(a), zz);
        }
    Vec3 centre(0, 0, 0.5 * (z0 + z1));
    c.up = up;
    const double far_extra = 4 * size;
    for (int iter = 0; iter < 4; ++iter) {
        c.target_m = centre;
        c.eye_m = centre + dir * (10 * size);
        Vec3 rt, u, bk;
        c.basis(rt, u, bk);
        double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
        if (c.projection == Projection::orthographic) {
            double zmin = 1e300, zmax = -1e300;
            for (const Vec3& p : pts) {
                const Vec3 q = p - centre;
                x0 = std::min(x0, q.dot(rt));
                x1 = std::max(x1, q.dot(rt));
                y0 = std::min(y0, q.dot(u));
                y1 = std::max(y1, q.dot(u));
                zmin = std::min(zmin, q.dot(bk));
                zmax = std::max(zmax, q.dot(bk));
            }
            centre += rt * (0.5 * (x0 + x1)) + u * (0.5 * (y0 + y1));
            c.half_height_m = s.margin * std::max(0.5 * (y1 - y0), 0.5 * (x1 - x0) / aspect);
            c.target_m = centre;
            c.eye_m = centre + bk * (zmax + size);
            c.near_m = 0.5 * size;
            c.far_m = (zmax - zmin) + size + far_extra;
        } else {
            // distance D along the view axis so that every point is inside the frustum
            const double ty = std::tan(c.fov_y_rad / 2) / s.margin, tx = ty * aspect;
            double D = 0;
            for (const Vec3& p : pts) {
                const Vec3 q = p - centre;
                const double zf = q.dot(bk);
                D = std::max(D, zf + std::abs(q.dot(rt)) / tx);
                D = std::max(D, zf + std::abs(q.dot(u)) / ty);
            }
            c.eye_m = centre + bk * D;
            c.target_m = centre;
            // re-centre on the projected extent
            for (const Vec3& p : pts) {
                const Vec3 q = p - c.eye_m;
                const double depth = -q.dot(bk);
                x0 = std::min(x0, q.dot(rt) / depth);
                x1 = std::max(x1, q.dot(rt) / depth);
                y0 = std::min(y0, q.dot(u) / depth);
                y1 = std::max(y1, q.dot(u) / depth);
            }
            const double dc = (centre - c.eye_m).norm();
            centre += rt * (0.5 * (x0 + x1) * dc) + u * (0.5 * (y0 + y1) * dc);
            c.near_m = std::max(0.05 * D, D - 2 * size);
            c.far_m = D + 2 * size + far_extra;
        }
    }
    if (c.projection == Projection::perspective) {
        Vec3 rt, u, bk;
        c.basis(rt, u, bk);
        const Vec3 e = c.eye_m;
        c.target_m = centre;
        c.eye_m = centre + bk * (e - centre).dot(bk);
    }
    return c;
}

Vec3 key_light_direction(const Camera& c, View view) {
    Vec3 r, u, b;
    c.basis(r, u, b);
    if (view == View::lab || view == View::top)
        return (-0.25 * r + 0.35 * u + 0.9 * b).normalized();
    // from the upper left, in front of the picture; tilted towards world up
    Vec3 l = -0.45 * r + 0.75 * u + 0.5 * b;
    l = (l.normalized() + 0.4 * Vec3(0, 0, 1)).normalized();
    return l;
}

Vec3 fill_light_direction(const Camera& c) {
    Vec3 r, u, b;
    c.basis(r, u, b);
    return (0.7 * r + 0.1 * u + 0.7 * b).normalized();
}

} // namespace pilelab::render

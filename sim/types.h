// SPDX-License-Identifier: MIT
// Basic numeric types of the engine. Everything is SI and double precision.
#pragma once

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pilelab::sim {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

/// True if every component is finite. Written out: Eigen's allFinite() is a comparison
/// reduction that GCC left out of line in the gather loops (6 % of a sphere step, perf).
[[gnu::always_inline]] inline bool all_finite(const Vec3& v) {
    return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

/// Standard gravity used by pilelab (m/s^2); the paper's 981 cm/s^2 in SI.
inline constexpr double g_earth = 9.81;
inline constexpr double pi = 3.14159265358979323846;

/// A setting that is out of range or inconsistent. `key()` is the dotted TOML key
/// ("contact.restitution") so a user knows exactly what to change.
class SettingsError : public std::runtime_error {
public:
    SettingsError(std::string key, const std::string& what)
        : std::runtime_error(key + ": " + what), key_(std::move(key)) {}
    const std::string& key() const { return key_; }

private:
    std::string key_;
};

} // namespace pilelab::sim

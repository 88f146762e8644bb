#pragma once
// Small numeric helpers shared by every module.

#include <Eigen/Core>
#include <chrono>
#include <cmath>

namespace raygrasp {

constexpr double kPi = 3.14159265358979323846;

/// A unit vector perpendicular to `v` (v non-zero): v x e, with e the x axis unless v is within
/// ~25 deg of it, then the y axis. Deterministic, so frames built from it repeat exactly.
inline Eigen::Vector3d anyPerpendicular(const Eigen::Vector3d& v) {
  const Eigen::Vector3d e = std::abs(v.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return v.cross(e).normalized();
}

/// Wall time from a to b in seconds (steady clock).
inline double secondsBetween(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace raygrasp

#pragma once
// The one plane form of raygrasp: support planes, tables and mirror planes in code, files and CLI.

#include <Eigen/Core>

namespace raygrasp {

/// The oriented plane {x : normal . x = d} (issue 17: one form everywhere). `normal` is a unit
/// vector pointing to the free side (up, away from the table or support), so `d` is the plane's
/// signed distance from the frame origin along `normal` and `signedDistance` is the height above it.
/// JSON (DESIGN.md): {"equation": "normal . x = d", "normal": [nx, ny, nz], "d": d}.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0.0;

  double signedDistance(const Eigen::Vector3d& p) const { return normal.dot(p) - d; }

  /// The plane a x + b y + c z + e = 0 (PCL's coefficient order), normalised; (a, b, c) must be
  /// finite and non-zero (the caller checks: this is plain arithmetic).
  static Plane fromCoefficients(double a, double b, double c, double e) {
    const Eigen::Vector3d n(a, b, c);
    const double len = n.norm();
    Plane p;
    p.normal = n / len;
    p.d = -e / len;
    return p;
  }

  /// The same plane with the normal reversed.
  Plane flipped() const {
    Plane p;
    p.normal = -normal;
    p.d = -d;
    return p;
  }
};

/// The equation string every plane's JSON carries.
inline constexpr const char* kPlaneEquation = "normal . x = d";

}  // namespace raygrasp

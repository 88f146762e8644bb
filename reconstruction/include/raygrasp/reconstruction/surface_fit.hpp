#pragma once
// The surface normal a scan's points give at a point, with how far it can be trusted (issue 16):
// a local quadric fitted to the points within a pad's radius (the polynomial fit of moving least
// squares, Alexa et al. 2003, as PCL's MovingLeastSquares), its residual as the tilt a flat pad
// resting on those points can take. A smooth curved surface fits a quadric with no residual, so
// its normal at the point is exact; a crease or an edge under the pad does not, and the fitted
// normal there lies between the faces. A contact's mesh normal comes from one triangle, which at
// a crease, a silhouette or a grazing face of a range triangulation can be far from the surface
// the pad presses on; the points under the pad say so.

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace raygrasp {

/// The quadric fitted to the points within a radius of a query point.
struct LocalSurfaceFit {
  /// At least PointSurface::kMinFitPoints points, spread over the disc in two directions (the
  /// second principal spread at least radius / 5): a surface is defined there. When false
  /// (a pad over a gap between the points: a hole fill, a seam strip, a long grazing triangle),
  /// nothing below is meaningful.
  bool valid = false;
  /// Unit normal of the fitted surface at the query point's foot on it, oriented like the hint.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double rms_m = 0.0;     ///< RMS distance of the points to the fitted surface
  double offset_m = 0.0;  ///< distance of the query point from the fitted surface
  /// atan((2 rms + offset) / radius): the tilt a flat pad of that radius can take on points that
  /// scatter +-2 rms about the surface (a crease, a bump, or noise under the pad), on a surface
  /// `offset` from where the query put the pad.
  double tilt_rad = 0.0;
  int points = 0;  ///< points within the radius
};

/// A k-d tree over a set of points (a completion's seen and mirrored points) answering
/// LocalSurfaceFit queries. Thread-safe for queries; results do not depend on the order of
/// equal queries.
class PointSurface {
 public:
  static constexpr int kMinFitPoints = 10;
  explicit PointSurface(const std::vector<Eigen::Vector3d>& points);
  ~PointSurface();
  PointSurface(const PointSurface&) = delete;
  PointSurface& operator=(const PointSurface&) = delete;

  /// The surface z = h(x, y), h quadratic, of the points within `radius_m` (> 0, the pad's
  /// radius) of `p`, in the frame of their principal axes (z the least spread) with its origin at
  /// `p`; its normal on the side of `hint` (any non-zero vector; the contact's own normal).
  LocalSurfaceFit fit(const Eigen::Vector3d& p, const Eigen::Vector3d& hint, double radius_m) const;
  /// The distance from `p` to the nearest of the points (infinity when there are none): how far a
  /// surface point lies from anything measured or mirrored, the span an interpolated surface
  /// (a hole fill, a seam strip, a hull face) bridges there.
  double nearestDistance(const Eigen::Vector3d& p) const;
  std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace raygrasp

#pragma once
// Ray casting against a triangle mesh through a BVH (Embree 3). Used by the planner (paper §5)
// and by synthetic scans.

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"

namespace raygrasp {

struct RayHit {
  double t = 0.0;                 ///< distance along the (unit) direction, metres
  int triangle = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit outward face normal
  bool entering = false;          ///< ray direction . normal < 0 (outside -> inside)
};

/// Immutable after construction and safe to query from many threads at once.
class RayCaster {
 public:
  explicit RayCaster(const TriangleMesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// First hit with t in (t_min, t_max); false if none.
  bool firstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, RayHit* hit,
                double t_min = 0.0, double t_max = 1e30) const;
  /// All hits along the ray sorted by t (t > t_min).
  std::vector<RayHit> allHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir,
                              double t_min = 0.0, double t_max = 1e30) const;
  const TriangleMesh& mesh() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace raygrasp

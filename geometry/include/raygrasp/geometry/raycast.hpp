#pragma once
// Ray casting against a triangle mesh through a BVH (Embree 3). Used by the planner (paper §5)
// and by synthetic scans.
//
// Meshes of several closed, overlapping pieces (V-HACD decompositions, CAD assemblies; issue 14
// item 4) describe the union of the pieces: a point is inside when it is inside any piece, and
// the faces of one piece that lie inside another are not surface. When the mesh has more than
// one edge-connected piece and every piece is closed, firstHit / allHits report only crossings
// of the union's boundary, inside() is the union's, and isSurface() tells a face point on the
// boundary from an internal one. A single piece (or any open piece) is cast as it is.

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"

namespace raygrasp {

/// Closest point of the mesh to a query point.
struct ClosestPoint {
  double distance = 0.0;  ///< metres
  int triangle = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

struct RayHit {
  double t = 0.0;  ///< distance along the (unit) direction, metres
  int triangle = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< unit outward face normal
  bool entering = false;                             ///< ray direction . normal < 0 (outside -> inside)
};

/// Immutable after construction and safe to query from many threads at once.
class RayCaster {
 public:
  explicit RayCaster(const TriangleMesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// First hit with t in (t_min, t_max); false if none.
  bool firstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, RayHit* hit, double t_min = 0.0,
                double t_max = 1e30) const;
  /// All hits along the ray sorted by t (t > t_min).
  std::vector<RayHit> allHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, double t_min = 0.0,
                              double t_max = 1e30) const;
  const TriangleMesh& mesh() const;

  /// The point of the mesh closest to `p` within max_distance (Embree point query, distance in
  /// double on the double triangles); false if none is that close.
  bool closestPoint(const Eigen::Vector3d& p, ClosestPoint* out, double max_distance = 1e30) const;
  /// Edge-connected pieces of the mesh (1 for a connected mesh).
  int numPieces() const;
  /// True when the union semantics above apply (more than one piece, all closed).
  bool isUnionOfPieces() const;
  /// Inside the solid (any piece when isUnionOfPieces(); else by the nearest crossing along one
  /// ray: meaningful for closed meshes only).
  bool inside(const Eigen::Vector3d& p) const;
  /// A point on `triangle` lies on the solid's boundary: always for one piece; for a union, not
  /// strictly inside another piece.
  bool isSurface(const Eigen::Vector3d& p, int triangle) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace raygrasp

#pragma once
// Collision of the posed hand against the object mesh, a supporting plane and an occupancy map
// (FCL inside; no FCL in this header).
// CONTRACT for the planner (grasping/): extend freely, do not rename.

#include <Eigen/Geometry>
#include <memory>
#include <string>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/hand/hand_model.hpp"

namespace raygrasp {

class OccupancyMap;  // raygrasp/hand/occupancy.hpp

struct CollisionResult {
  bool collision = false;
  std::string first_pair;   ///< e.g. "finger2_link1 vs object" (empty when free)
};

/// Obstacles in W. Immutable once built; check() is safe to call from many threads.
class CollisionWorld {
 public:
  CollisionWorld();
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;

  /// The object being grasped. Fingertip pads may touch it at their contacts (a pad's contact
  /// patch is not a collision); every other hand part may not.
  void setObject(const TriangleMesh& mesh_W);
  /// A supporting plane n.x = d with unit n pointing away from the solid side.
  void addSupportPlane(const Eigen::Vector3d& n_W, double d);
  /// Scene occupancy; unknown cells inside `unknown_as_occupied` count as occupied.
  void addOccupancy(const OccupancyMap& map, const Eigen::AlignedBox3d& unknown_as_occupied);

  CollisionResult check(const HandModel& hand, const HandPose& pose) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The posed hand as a triangle mesh in W (for pictures and PLY export).
TriangleMesh posedHandMesh(const HandModel& hand, const HandPose& pose);

}  // namespace raygrasp

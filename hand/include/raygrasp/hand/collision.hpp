#pragma once
// Collision of the posed hand against the object mesh, a supporting plane and an occupancy map
// (FCL inside; no FCL in this header).

#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/plane.hpp"
#include "raygrasp/hand/hand_model.hpp"

namespace raygrasp {

class OccupancyMap;  // raygrasp/geometry/occupancy.hpp

struct CollisionResult {
  bool collision = false;
  std::string first_pair;  ///< e.g. "finger2_link1 vs object" (empty when free)
};

/// Obstacles in W. Immutable once built; check() is safe to call from many threads (it builds
/// its FCL shapes per call and only reads the shared BVH, halfspaces and octrees).
///
/// What check() tests, in this order (first hit wins, reported in first_pair):
///  1. every hand primitive except the fingertip pads (each tip link's collision geometry and
///     its pad sphere of radius padRadius_m()) against the object's triangles (an AABB tree with
///     FCL's primitive-triangle test, the one fcl::collide uses on a BVH mesh, at the leaves; a
///     primitive wholly inside a closed mesh touches no triangle and is not reported, as in
///     FCL): the pads touch the object at the contacts by design;
///  2. every primitive, pads included, against each support plane (FCL halfspace);
///  3. primitives of different fingers against each other (no palm-finger or same-finger test);
///  4. every primitive against each occupancy map: occupied cells, and unknown cells inside the
///     `unknown_as_occupied` box (precomputed when added), each cell tested as an FCL box.
///     Cells within padRadius_m() + one voxel of a pad centre are the object's own surface at
///     the contact and are ignored (large cells there are split down to voxels first).
class CollisionWorld {
 public:
  CollisionWorld();
  ~CollisionWorld();
  CollisionWorld(CollisionWorld&&) noexcept;
  CollisionWorld& operator=(CollisionWorld&&) noexcept;

  /// The object being grasped. Fingertip pads may touch it at their contacts (a pad's contact
  /// patch is not a collision); every other hand part may not.
  void setObject(const TriangleMesh& mesh_W);
  /// A supporting plane; its normal points away from the solid side (normalised here, so a
  /// non-unit normal scales d with it).
  void addSupportPlane(const Plane& plane_W);
  /// Scene occupancy (copied); unknown cells inside `unknown_as_occupied` count as occupied,
  /// unknown cells elsewhere as free (FCL's OcTree convention). An empty box: unknown = free.
  void addOccupancy(const OccupancyMap& map, const Eigen::AlignedBox3d& unknown_as_occupied);

  CollisionResult check(const HandModel& hand, const HandPose& pose) const;
  /// Tests 1 and 2 of check() for one finger's primitives only (its links but the pad against
  /// the object, all of them against the support planes): the stop test of a closing finger
  /// (raygrasp/hand/finger_closing.hpp).
  CollisionResult checkFinger(const HandModel& hand, const HandPose& pose, int finger) const;

  /// Points on the object surface (set by setObject; empty without an object): every vertex and,
  /// on triangles larger than the spacing, a barycentric grid, thinned to at most one point per
  /// cube of objectSampleSpacing_m(). poseFromContacts uses them to keep the palm out of the
  /// object before the exact check.
  const std::vector<Eigen::Vector3d>& objectSamples_W() const;
  /// The sample spacing: the object's bounding-box diagonal / 50, clamped to [1.5 mm, 10 mm], and
  /// at least sqrt(surface area / 200,000) (a bounded count on a surface of square metres).
  double objectSampleSpacing_m() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The posed hand as a triangle mesh in W (for pictures and PLY export): each collision
/// primitive tessellated as a closed, outward-wound shell (boxes exact; cylinders 20-gons;
/// spheres 16 x 10). Export with raygrasp::writePly.
TriangleMesh posedHandMesh(const HandModel& hand, const HandPose& pose);

}  // namespace raygrasp

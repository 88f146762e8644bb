#pragma once
// Completion of an object's unseen back by mirror symmetry (after Bohg et al., "Mind the gap -
// robotic grasping under incomplete observation", ICRA 2011): the seen points are mirrored about
// planes perpendicular to the table through the object's footprint (several orientations around
// the horizontal viewing direction and several positions behind the seen surface); each
// hypothesis is scored by how many mirrored points would contradict the observation:
//  - the point projects into the depth image in front of the observed surface (it would have
//    been seen),
//  - the point lies in known free space of the occupancy map,
//  - the point lies below the table;
// plus a small preference for compact objects. The best hypothesis is kept unless too many of
// its points contradict the observation; then the partial model stands alone.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/segmentation.hpp"

namespace raygrasp {

class OccupancyMap;

struct CompletionOptions {
  double max_angle_rad = 0.5;       ///< orientations in [-max, max] around the viewing direction
  int angle_steps = 5;              ///< number of orientations (odd: includes the view direction)
  double offset_step_m = 0.004;     ///< plane positions behind the seen centroid
  double max_offset_m = 0.12;       ///< farthest plane position (capped by the object's extent)
  double visibility_tolerance_m = 0.01;  ///< a mirrored point this much in front of the seen depth is a contradiction
  int max_score_points = 600;       ///< mirrored points scored per hypothesis (even subsample)
  double compactness_weight = 0.05; ///< score += weight * offset / max offset
  double max_violation = 0.15;      ///< best hypothesis with more contradicting points: no completion
  /// Join the partial surface and its mirror along the outer boundary with a strip and fill holes
  /// of at most max_hole_edges boundary edges (all flagged completed), so that the model is
  /// closed enough for ray casting.
  bool close_seams = true;
  int max_hole_edges = 200;
  void validate() const;            ///< InputError naming the invalid field
};

/// What the scorer may look at. All optional; with none, only the table constrains.
struct CompletionEvidence {
  const PointCloud* scan = nullptr;     ///< the organized scan (scan frame) for the image test
  CameraIntrinsics camera;              ///< its pinhole model (valid when has_camera)
  bool has_camera = false;
  const OccupancyMap* occupancy = nullptr;  ///< free-space test
};

struct CompletionResult {
  bool completed = false;                   ///< a hypothesis was accepted
  std::string reason;                       ///< why not (empty when completed)
  /// Partial triangles first (same order), then the mirrored copy, seam strip and hole fills
  /// (or the partial model alone).
  TriangleMesh mesh;
  std::vector<std::uint8_t> completed_triangles;  ///< one per triangle: 1 = hypothesised (not seen)
  Eigen::Vector3d plane_point = Eigen::Vector3d::Zero();   ///< the symmetry plane (scan frame)
  Eigen::Vector3d plane_normal = Eigen::Vector3d::UnitX();
  double violation = 1.0;                   ///< fraction of contradicting points of the best hypothesis
  int hypotheses = 0;
};

/// Completes `partial` (scan frame) of the object whose seen points are `object_points`, standing
/// on `table`, seen from `sensor_origin`.
CompletionResult completeBySymmetry(const TriangleMesh& partial, const std::vector<Eigen::Vector3f>& object_points,
                                    const SupportPlane& table, const Eigen::Vector3d& sensor_origin,
                                    const CompletionEvidence& evidence, const CompletionOptions& options = {});

/// The convex hull of `points` as a closed, outward-oriented triangle mesh (Qhull). Optionally the
/// index in `points` of each mesh vertex. InputError when there are fewer than 4 points, a
/// non-finite one, or they are flat.
TriangleMesh convexHullMesh(const std::vector<Eigen::Vector3d>& points, std::vector<int>* point_of_vertex = nullptr);

/// A closed convex planning model from a completion: the hull of its vertices (the first
/// `num_seen_vertices` are the seen ones). A hull triangle counts as seen only when its three
/// vertices are seen points and its edges are at most `max_seen_edge_m` (a longer edge bridges
/// something the sensor did not see: an opening, a handle's gap, the mirrored back).
CompletionResult convexModel(const CompletionResult& completion, std::size_t num_seen_vertices, double max_seen_edge_m);

}  // namespace raygrasp

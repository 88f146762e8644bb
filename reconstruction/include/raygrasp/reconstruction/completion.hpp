#pragma once
// Completion of an object's unseen back by mirror symmetry (after Bohg et al., "Mind the gap -
// robotic grasping under incomplete observation", ICRA 2011): the seen points are mirrored about
// planes perpendicular to the table through the object's footprint (several orientations around
// the horizontal viewing direction and several positions behind the seen surface); each
// hypothesis is scored by how many mirrored points would contradict the observation:
//  - the point projects into the depth image in front of the observed surface, at its pixel and
//    the 8 around it (it would have been seen; one pixel alone may have seen past the object),
//  - the point lies in known free space of the occupancy map,
//  - the point lies below the table;
// plus small priors for compact objects and planes facing the sensor. A hypothesis is checked before it is trusted
// (issue 16): it is rejected when too many of its mirrored points lie in observed free space, go
// below the table or outside the table's extent, or when its mirrored surface reaches farther
// behind the seen surface than the seen surface's own depth (a single view of an object sees at
// least its near half, up to the silhouette). The planes are a fan around the viewing direction
// plus, for an elongated footprint, the plane across its bounding rectangle's side that faces the
// sensor (a box turned to the sensor), plus, for a round object, the plane through its axis (from
// the seen normals) facing the sensor, which wins when it survives. Of the fan's survivors, the
// best by evidence plus priors and the best by evidence alone (the priors breaking only its
// ties) are refined (position, turn), and the second is kept when the first then contradicts the
// observation clearly more; when none survives,
// the model is the seen surface alone, whose unseen space behind stays unknown, which the
// planner's occupancy treats as an obstacle (collision-safe), or with support_prism the alpha
// wrap of the columns under the seen surface down to its lowest seen height (the support prism).
//
// The model of an accepted hypothesis is either the stitched one (partial + mirror + seam strip +
// hole fills, the default) or the alpha wrap (alpha_wrap.hpp) of the seen surface, its mirror
// image and the object's base down to the table: closed, 2-manifold and free of self
// intersections, with alpha and offset in multiples of the scan's resolution (the partial mesh's
// median edge). bench_completion measures both.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "raygrasp/geometry/convex_hull.hpp"  // convexHullMesh, for the convex model
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/segmentation.hpp"

namespace raygrasp {

class OccupancyMap;

/// How the completed model is built from an accepted hypothesis.
enum class CompletionModel {
  AlphaWrap,  ///< alpha wrap of seen + mirrored surface + base (closed, 2-manifold)
  Stitched,   ///< partial + mirrored copy + seam strip + hole fills (open where the seam fails)
  /// No hypothesis accepted (CompletionOptions::support_prism): the alpha wrap of the space under
  /// the seen surface down to its lowest seen height (the columns under it, not their convex
  /// hull), the faces away from the seen surface completed; without a scan resolution, or when
  /// the wrap fails, the convex hull of the seen surface and that projection.
  SupportPrism,
};

struct CompletionOptions {
  double max_angle_rad = 0.5;            ///< orientations in [-max, max] around the viewing direction
  int angle_steps = 5;                   ///< number of orientations (odd: includes the view direction)
  double offset_step_m = 0.004;          ///< plane positions behind the seen centroid
  double max_offset_m = 0.12;            ///< farthest plane position (capped by the object's extent)
  double visibility_tolerance_m = 0.01;  ///< a mirrored point this much in front of the seen depth is a contradiction
  int max_score_points = 600;            ///< mirrored points scored per hypothesis (even subsample)
  double compactness_weight = 0.05;      ///< prior += weight * offset / max offset
  /// prior += weight * |angle| / max_angle_rad. Every vertical plane through a cylinder's axis is a
  /// symmetry the free-space test cannot tell apart; the one facing the sensor mirrors the seen
  /// half onto the unseen back, a turned one partly back onto the seen front (and leaves a gap).
  /// The prior is added to the fraction of mirrored points in seen free space for one candidate
  /// and breaks ties of that count (within its Poisson deviation plus one) for the other.
  double facing_weight = 0.05;
  double max_violation = 0.15;  ///< more mirrored points in observed free space: rejected
  /// A round object (a surface of revolution about the table's normal) is mirrored about the
  /// vertical plane through its axis that faces the sensor, the axis being the least-squares
  /// intersection of the seen sides' horizontal normal lines; it counts as round when those lines
  /// pass within this fraction of its median radius of the axis (RMS). 0: off.
  double revolution_max_rms = 0.1;
  /// After the plane's position is refined, turn it about the table's normal by up to this many
  /// eighths of the fan's angular step either way when the free-space evidence clearly favours
  /// it (issue 16: a plane half a step off a bottle's symmetry puts its mirrored side 5 mm off).
  /// 0 (default): off; on the OSD scenes and the bundled mug scan it turns planes of real, noisy
  /// scans away from the grasps found without it (README, bench_completion `turned`).
  int turn_refinement_steps = 0;
  /// Refine the accepted plane (offset, and turn about the table's normal, within one grid step
  /// either way) so that seen points whose mirror image lands on the seen surface land on it
  /// exactly (point-to-plane least squares on that overlap; issue 16). Not for a round object's
  /// axis plane, which is placed directly.
  bool overlap_refinement = true;
  /// Mirrored points more than table_tolerance_m below the table, or outside the table's extent
  /// (CompletionEvidence::table_polygon) by more than it: a hypothesis with a larger fraction of
  /// either is rejected (an object stands on the table).
  double table_tolerance_m = 0.005;
  double max_below_table_fraction = 0.02;
  double max_off_table_fraction = 0.02;
  /// The farthest mirrored point may lie at most this many times the seen surface's depth
  /// extent (along the horizontal viewing direction) behind the farthest seen point, plus
  /// table_tolerance_m.
  double max_behind_ratio = 1.0;
  /// Stitched by default: on synthetic views of the shared YCB objects the wrap's completed
  /// surface is farther from the truth in the median (bench_completion) and the scan regression
  /// views (synth_test) lose their grasps with it.
  CompletionModel model = CompletionModel::Stitched;
  /// Alpha wrap, in multiples of the scan's resolution r (the partial mesh's median edge length):
  /// alpha = alpha_resolutions * r (gaps narrower than this close: the seam at the silhouettes),
  /// offset = offset_resolutions * r (the wrap's distance outside the measured surface: the
  /// contacts' bias). A wrap triangle within offset + seen_resolutions * r of the seen surface,
  /// facing the same way, counts as seen.
  double alpha_resolutions = 10.0;
  double offset_resolutions = 0.75;
  double seen_resolutions = 1.5;
  /// The lowest band of the object (this many resolutions above its lowest point) is extended
  /// down to the table and its footprint's convex hull closed there: segmentation cuts the
  /// object's foot off with the table, and an open bottom would let the wrap hollow it out.
  double base_band_resolutions = 4.0;
  /// The wrap's input is thinned by vertex clustering on a grid of this many alphas (the wrap
  /// samples its input at about alpha; a denser input only slows its queries down). 0: off.
  double input_cell_alphas = 0.5;
  /// Join the partial surface and its mirror along the outer boundary with a strip and fill holes
  /// of at most max_hole_edges boundary edges (all flagged completed), so that the model is
  /// closed enough for ray casting.
  bool close_seams = true;
  /// When no hypothesis survives, model the object as the space under its seen surface down to
  /// the table (CompletionModel::SupportPrism), not the seen surface alone: an open sheet has no
  /// back for a jaw's second pad. Off by default: on the
  /// OSD scenes some of its grasps rest on hull faces off the object (`scan --support-prism`).
  bool support_prism = false;
  int max_hole_edges = 200;
  void validate() const;  ///< InputError naming the invalid field
};

/// What the scorer may look at. All optional; with none, only the table constrains.
struct CompletionEvidence {
  const PointCloud* scan = nullptr;  ///< the organized scan (scan frame) for the image test
  CameraIntrinsics camera;           ///< its pinhole model (valid when has_camera)
  bool has_camera = false;
  const OccupancyMap* occupancy = nullptr;  ///< free-space test
  /// The table's extent: a convex polygon on the table plane (supportPolygon); empty: unbounded.
  std::vector<Eigen::Vector3d> table_polygon;
};

/// The verdict on one symmetry hypothesis.
struct HypothesisCheck {
  bool accepted = false;
  std::string reason;                ///< why rejected (empty when accepted)
  double free_space_fraction = 0.0;  ///< mirrored points that would have been seen (or lie in free cells)
  double below_table_fraction = 0.0;
  double off_table_fraction = 0.0;
  double behind_m = 0.0;      ///< farthest mirrored point behind the farthest seen point
  double max_behind_m = 0.0;  ///< the plausible limit
};

/// Checks the hypothesis "the object is symmetric about the plane through `plane_point` with unit
/// normal `plane_normal`" for the seen points `seen` (scan frame), as completeBySymmetry does for
/// each of its hypotheses.
HypothesisCheck checkSymmetryHypothesis(const std::vector<Eigen::Vector3d>& seen, const Eigen::Vector3d& plane_point,
                                        const Eigen::Vector3d& plane_normal, const Plane& table,
                                        const Eigen::Vector3d& sensor_origin, const CompletionEvidence& evidence,
                                        const CompletionOptions& options = {});

/// The table's extent from its inlier points (`indices` into `cloud`; every `stride`-th used):
/// their convex hull projected onto the plane, counter-clockwise around the normal.
std::vector<Eigen::Vector3d> supportPolygon(const PointCloud& cloud, const std::vector<int>& indices,
                                            const Plane& table, int stride = 8);

struct CompletionResult {
  bool completed = false;  ///< a hypothesis was accepted
  std::string reason;      ///< why not (empty when completed)
  /// Alpha wrap: the closed wrap. Stitched: partial triangles first (same order), then the
  /// mirrored copy, seam strip and hole fills. Not completed: the partial model alone.
  TriangleMesh mesh;
  /// The seen vertices (the partial mesh's, same order), then their mirror images when completed.
  std::vector<Eigen::Vector3d> points;
  std::vector<std::uint8_t> completed_triangles;          ///< one per triangle: 1 = hypothesised (not seen)
  Eigen::Vector3d plane_point = Eigen::Vector3d::Zero();  ///< the symmetry plane (scan frame)
  Eigen::Vector3d plane_normal = Eigen::Vector3d::UnitX();
  double violation = 1.0;  ///< fraction of contradicting points of the best hypothesis
  int hypotheses = 0;
  /// Hypotheses rejected for each reason (one reason each, in this order of checking).
  int rejected_below_table = 0, rejected_off_table = 0, rejected_behind = 0, rejected_free_space = 0;
  CompletionModel model = CompletionModel::Stitched;  ///< how `mesh` was built (when completed)
  double resolution_m = 0.0;                          ///< the scan's resolution r (median partial edge)
  double alpha_m = 0.0, offset_m = 0.0;               ///< of the wrap (alpha-wrap model)
};

/// Whether `q` (scan frame) lies in space the sensor saw through: with the organized scan and
/// camera, more than `tolerance_m` in front of the measured depth at its pixel and the 8 around
/// it (the hypothesis check's rule); else a free cell
/// of the occupancy map. The completion's own free-space test, for other hypothesised surface
/// (a planned contact on completed surface).
bool inSeenFreeSpace(const Eigen::Vector3d& q, const CompletionEvidence& evidence, const Eigen::Vector3d& sensor_origin,
                     double tolerance_m);

/// Whether `q` (scan frame) lies in space the sensor saw through, judged by the rays around it:
/// with the organized scan and camera, more than `tolerance_m` in front of the measured depth on
/// each of the four rays (pixel centres) around its projection, as the overlap refinement judges
/// a moved plane (a point between a ray that saw the object and one that saw past it, a fraction
/// of a pixel outside a silhouette, is not known to be free); else a free cell of the occupancy
/// map.
bool inSeenFreeSpaceBetweenRays(const Eigen::Vector3d& q, const CompletionEvidence& evidence,
                                const Eigen::Vector3d& sensor_origin, double tolerance_m);

/// The longest edge of a mesh's triangles (0 for none).
double longestEdge(const TriangleMesh& mesh);

/// Per triangle of `model.mesh`, 1 where a completed triangle has an edge longer than
/// `seen_edge_m` (pass the partial mesh's longestEdge): no seen triangle, nor its mirror image,
/// is that long, so it spans space no measurement supports (a seam strip or hole fill across
/// unseen space, a support prism's or convex model's face over it). Its surface is an
/// interpolation whose error no seen point bounds (grasp_ranking.hpp ranks contacts there last).
std::vector<std::uint8_t> bridgingTriangles(const CompletionResult& model, double seen_edge_m);

/// Completes `partial` (scan frame) of the object whose seen points are `object_points`, standing
/// on `table`, seen from `sensor_origin`.
CompletionResult completeBySymmetry(const TriangleMesh& partial, const std::vector<Eigen::Vector3f>& object_points,
                                    const Plane& table, const Eigen::Vector3d& sensor_origin,
                                    const CompletionEvidence& evidence, const CompletionOptions& options = {});

/// Vertex colours for completed.ply: grey where every triangle around the vertex is seen, orange
/// where one is completed.
std::vector<Eigen::Vector3f> completionColours(const CompletionResult& completion);

/// A closed convex planning model from a completion: the hull of its points (`points`, or the
/// mesh vertices when empty; the first `num_seen_vertices` are the seen ones). A hull triangle counts as seen only when
/// its three vertices are seen points and its edges are at most `max_seen_edge_m` (a longer edge bridges something the
/// sensor did not see: an opening, a handle's gap, the mirrored back).
CompletionResult convexModel(const CompletionResult& completion, std::size_t num_seen_vertices, double max_seen_edge_m);

}  // namespace raygrasp

#pragma once
// The scan -> objects -> grasps flow: read a scan (PCD or 16-bit depth PNG), segment the support
// plane and the objects standing on it, build the scene occupancy map once over the table's
// region, then per object (in parallel, each with its own seed) a partial mesh, a symmetry
// completion and the planner; the results are written in object order. Called by
// `raygrasp scan` and by the dataset runner (`raygrasp run`).

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "raygrasp/grasping/planner.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/pipelines/grasp_output.hpp"
#include "raygrasp/perception/segmentation.hpp"
#include "raygrasp/reconstruction/completion.hpp"
#include "raygrasp/reconstruction/partial_mesh.hpp"

namespace raygrasp {

/// The generator a scan plans with: `g` unless Default, then approach for 3+ fingers and
/// antipodal for two (the planner's own defaults).
Generator scanGenerator(Generator g, int fingers);

/// Largest planning shell (m): the hand's own clearance is capped here.
constexpr double kMaxPlanningShell_m = 0.1;

/// The planning occupancy's shell around one object's model (PlanningOccupancyOptions::shell_m):
/// the hand's pad radius plus one cell (the pads touch the model there); around a completed model
/// the open hand's reach past its unseen back instead, half the hand's largest spread plus the
/// pad radius and one cell (at most kMaxPlanningShell_m). The completed model stands in for the
/// unseen part; the fingers of the open hand need the space beside it to close on the back (issue
/// 16: the object's own completed volume must not block its own grasp). A seen surface alone keeps
/// the thin shell: the space behind it is the object's unknown body, an obstacle.
double planningShell_m(const HandModel& hand, bool completed, double cell_m);

/// planGrasps with options.num_candidates; while fewer than min_grasps (at least 1) grasps are
/// found and fewer than max_candidates were drawn, another round of new candidates (a seed stream
/// apart from the earlier rounds', so no candidate is drawn twice), up to max_candidates: with no
/// grasp yet the total grows 4x; with some, the round draws 1.5 times what the yield so far needs
/// for the missing grasps (at least a quarter of the total, at most 3 times it). The result is every round's grasps in
/// round order (candidate indices counted over all rounds), every round's outcomes in order and the summed stats. With
/// `keep`, each round's grasps it refuses are dropped before the round is judged (counted in *dropped when given).
/// With `counts`, only the kept grasps it accepts count towards min_grasps (the others stay in the result): a grasp
/// the ranking puts after every sound one (a contact hidden behind another object) is no alternative to look no
/// further for.
PlanResult escalatingPlan(const TriangleMesh& mesh_W, const HandModel& hand, const PlannerOptions& options,
                          int max_candidates, const std::function<bool(const PlannedGrasp&)>& keep = {},
                          int* dropped = nullptr, int min_grasps = 1,
                          const std::function<bool(const PlannedGrasp&)>& counts = {});

/// Whether `q_W` (scan frame) projects onto the seen silhouette of `object` in the organized scan
/// `scan` (pixels of its image window that hold one of its points), within `tolerance_m` at the
/// point's depth. Every point of an object projects inside its silhouette, so completed surface
/// outside it is not the object's: a mirror or support prism that reaches past the silhouette
/// (into another object's pixels, the table's, or unmeasured ones) is invented there (the visual
/// hull's constraint, Laurentini, PAMI 1994; issue 16). True when there is no image to test
/// (an unorganized scan or no camera).
bool onSeenSilhouette(const Eigen::Vector3d& q_W, const SegmentedObject& object, const PointCloud& scan,
                      const CameraIntrinsics& camera, bool has_camera, double tolerance_m);

/// Whether `q_W` (scan frame) lies hidden behind another segment's seen surface in the organized
/// scan `scan`: its pixel is not one of segment `own`'s, and a pixel within `window_m` of it (at
/// q's depth; at least the pixel itself) holds a point of another segment (`segment_of_pixel`:
/// per pixel of `scan`, its segment, < 0 for none) more than `margin_m` nearer the sensor (depth
/// along the optical axis). The window reaches over the band of missing depth a structured-light
/// or stereo sensor leaves beside a near surface's edge, where the far surface is not measured
/// either. Such surface is unknown space behind an occluder, which no free-space test bounds, and a
/// finger reaching it passes beside the occluder (issue 16); a point behind the object's own seen
/// surface (its unseen back) is not hidden. False when there is no image to test (no camera, an
/// unorganized scan, labels of another size) or the point projects outside it or behind the sensor.
bool hiddenByOtherSurface(const Eigen::Vector3d& q_W, int own, const std::vector<int>& segment_of_pixel,
                          const PointCloud& scan, const CameraIntrinsics& camera, bool has_camera, double window_m,
                          double margin_m);

/// The points a contact's support gap is measured to (ScanFlowOptions::rank_by_support_gap):
/// the seen and mirrored points of a symmetry completion (`model.points`, or its mesh's vertices
/// when it has none), the seen vertices (`partial`) alone of a support prism. A prism's
/// projections onto the table are its premise (the object fills the column under its seen
/// surface down to the table), not a measurement: an object lying on a round side meets the
/// table under its middle, not under its silhouette, and the prism's wall below the silhouette
/// is off its true side by up to about 0.4 of its radius; near the seen silhouette it is not.
std::vector<Eigen::Vector3d> supportGapPoints(const CompletionResult& model, const TriangleMesh& partial);

struct ScanFlowOptions {
  /// Required for depth PNGs: fx fy cx cy (YAML or JSON, perception/camera.hpp) or an OpenCV
  /// calibration file (%YAML:1.0: camera_matrix, distortion_coefficients); a distorted image is
  /// resampled onto its pinhole grid (undistortDepthImage).
  std::string intrinsics_path;
  /// Depth PNG units per metre: 1000 for millimetres (Kinect, RealSense), 5000 for TUM RGB-D.
  double depth_units_per_m = 1000.0;
  /// The sensor's pose in a PCD or PLY scan's frame (`--sensor-pose FILE`), instead of the
  /// file's VIEWPOINT (a PLY's: the origin, looking along +z or -z): for a cloud moved into
  /// another frame whose writer did not move its VIEWPOINT with it (an organized scan's own
  /// camera is found without it: perception/scan_io.hpp).
  std::optional<Eigen::Isometry3d> X_WS;
  /// Metres per unit of a PCD or PLY scan's coordinates (`--scan-scale`): 0.001 for a scan in
  /// millimetres, as industrial structured-light cameras export them. Scales the points and the
  /// VIEWPOINT's (or --sensor-pose's) position.
  double pcd_scale = 1.0;
  /// Built-in hand name or hand YAML file. The parallel jaw by default: the gripper a table-top
  /// robot carries (and the one point-cloud grasp detectors such as GPD plan for).
  std::string hand = "parallel_jaw";
  HandLoadOptions hand_load;  ///< where a hand file's meshes are found (--package-path)
  RobotGraspOptions robot;    ///< moveit_msgs/Grasp fields (--frame-id, --base-from-camera)
  int candidates = 100;       ///< grasp candidates per object
  /// Candidate generator (PlannerOptions::generator); the hand-first ones approach from the
  /// sensor's side and from above the table, never through it (PlannerOptions::view_point_W).
  /// Default in a scan (scanGenerator): approach for hands of 3+ fingers, antipodal for two
  /// (DESIGN.md: on the OSD scenes they grasp more parts than the paper's contacts, in less time).
  Generator generator = Generator::Default;
  /// When an object gets no grasp from `candidates`, rounds of new candidates grow the total 4x
  /// up to this many (escalatingPlan); <= candidates: never escalate.
  int max_candidates = 400;
  /// An object's model plans further rounds (up to max_candidates) while it has fewer than this
  /// many grasps (escalatingPlan's min_grasps): a robot needs alternatives when the best grasp is
  /// unreachable in its arm's workspace or blocked by what the scan did not see (issue 16). Grasps
  /// with a completed contact hidden behind another object do not count.
  int min_grasps = 5;
  /// When the model's rounds give an object no grasp, fallback plans in turn until one finds a
  /// grasp (`scan --no-fallbacks`: none; summary.json completion.fallback names the one used).
  /// When no symmetry hypothesis survives, the support prism (CompletionOptions::support_prism):
  /// a two-finger hand plans on it first (a seen surface alone has no far side to close on), a
  /// hand of 3+ fingers after its seen surface gave no grasp ("support_prism", rounds up to
  /// max_candidates). Then the convex model of the model's points, or of the seen surface for a
  /// prism ("convex", convexModel), with rounds up to max_fallback_candidates.
  bool fallbacks = true;
  int max_fallback_candidates = 100;
  unsigned long seed = 1;         ///< planner seed (objects get seed, seed+1, ...)
  Measure measure = Measure::Q1;  ///< grasp quality measure the planner ranks by
  double friction = 0.5;          ///< Coulomb friction coefficient mu of the contacts
  /// PlannerOptions::contact_model: unset = soft for a hand with pads (the parallel jaw), else point.
  std::optional<ContactModel> contact_model;
  int threads = 0;                 ///< planner threads; 0 = all cores
  int max_grasps_per_object = 10;  ///< best grasps kept per object in the outputs
  /// Grasps rank by the planner's key times this per contact on completed (unseen) surface
  /// (grasping/grasp_ranking.hpp; `scan --completed-weight`). 1: completed contacts count fully.
  double completed_contact_weight = 0.5;
  /// > 0: a two-finger grasp ranks by its antipodal margin with each contact's cone shrunk by the
  /// normal variation of the model within this radius (robustAntipodalMargin); < 0: the same with
  /// the hand's pad contact radius (HandModel::padContactRadius_m); 0 (default): the planner's
  /// margin. Off by default: on the synthetic views of bench_completion (`robust`) it moves the
  /// best grasp off creases onto completed surface that is farther from the truth (README).
  double patch_radius_m = 0.0;
  /// Two-finger grasps: a grasp with a contact whose normal the measured points under the pad
  /// contradict ranks after the others, and a seen contact they do not confirm (no such points,
  /// or a fitted normal within its tilt of the friction cone's edge) or seen at grazing incidence
  /// (> 75 deg) like one on a bridging triangle (RankingOptions::measured_normal: the quadric
  /// fitted to the completion's seen and mirrored points within the pad's contact radius).
  /// false: triangle normals are taken as they are.
  bool check_measured_normals = true;
  /// Grasps rank, after the unsupported key, by their worst contact's distance to the nearest
  /// seen or mirrored point in whole pad contact radii (the pad's radius for a hand without a
  /// contact patch; RankingOptions::support_gap): interpolated surface far from any point may be
  /// far from the truth. false: not ranked by it.
  bool rank_by_support_gap = true;
  /// A grasp with a contact on completed surface that does not project onto its object's seen
  /// silhouette within this (onSeenSilhouette) is dropped before a round is judged, like one
  /// with a contact in seen free space; < 0: no silhouette test.
  double silhouette_tolerance_m = 0.005;
  double occupancy_resolution_m = 0.005;  ///< OctoMap cell size near the objects
  bool completion = true;                 ///< mirror-symmetry completion of the unseen back
  /// Plan on the convex hull of the seen and mirrored points instead of the stitched mesh: closed
  /// and free of the slivers a noisy stereo surface leaves (hull triangles that bridge unseen
  /// space are flagged completed).
  bool convex_model = false;
  /// Contact normals from the pad footprint, not the noisy scan triangle (PlannerOptions::
  /// pad_footprint_normals; `scan --pad-normals`). Closer to the true normal on smooth surface
  /// (synth_test), but off by default: on the synthetic mustard bottle it made the jaw settle for
  /// one marginal pair near an edge (robustness 0.6) that the triangle normals did not pick.
  bool pad_footprint_normals = false;
  bool write_meshes = true;   ///< objects/<id>/partial.ply and completed.ply
  bool write_picture = true;  ///< DIR/scene.png when the picture module is available
  /// Called with one line per stage ("segmented: 3 object(s), 0 off the table", ...), from the
  /// calling thread; empty: silent. The command line prints them on a terminal.
  std::function<void(const std::string&)> on_progress;
  /// The occupancy region: the objects' boxes grown by this (bigger than the hand, so that a
  /// posed hand stays inside it). Inside the region unknown space counts as occupied except an
  /// object's own completed volume and a shell around it (see planningOccupancy); outside it the
  /// scene is not modelled.
  double occupancy_margin_m = 0.08;
  /// Shell around the object's model left to the model itself (the fingertips touch it there);
  /// < 0: planningShell_m.
  double shell_m = -1.0;
  /// Point budget of the scan (`--max-points`): big unorganized clouds are voxel-downsampled on
  /// load, summary.json "downsampled" reports it (perception/scan_io.hpp ScanLoadOptions).
  ScanLoadOptions load;
  /// An unorganized cloud whose points lie on a pixel grid seen from its sensor pose (an
  /// organized scan stored unorganized) is put back on that grid, so it takes the organized path
  /// (perception/camera.hpp organizeSingleView); summary.json "organized_view" says what was
  /// made of it (`--keep-unorganized`: off).
  bool organize_single_view = true;
  SegmentationOptions segmentation;      ///< crop, normals, support plane, objects
  PartialMeshOptions meshing;            ///< partial mesh per object
  CompletionOptions completion_options;  ///< symmetry hypotheses and their scoring

  /// Throws InputError naming the first invalid option.
  void validate() const;
};

struct ScanFlowResult {
  /// 0: every stage ran and at least one object has a grasp; 1: ran, but no object or no grasp
  /// (see `reason`). Bad input throws InputError instead (exit 2 for the command line).
  int exit_status = 0;
  std::string reason;      ///< why exit_status is 1 (empty otherwise)
  nlohmann::json summary;  ///< exactly what DIR/summary.json holds
};

/// Runs the flow on `scan_path` and writes into `out_dir` (created if missing):
/// summary.json, objects/<id>/{partial.ply, completed.ply, grasps.json}, scene.png and scene.bt
/// (the scene occupancy as an OctoMap binary tree, scan frame: octovis, RViz).
/// summary.json lists the planned objects under "objects" and the segments not standing on the
/// table (not planned) under "off_table". Identical for any `threads` apart from timing fields.
/// Every file is written atomically. Throws InputError on a broken/empty/all-NaN scan, a bad
/// intrinsics file, an unknown hand or an unwritable out_dir.
ScanFlowResult runScanFlow(const std::string& scan_path, const ScanFlowOptions& options, const std::string& out_dir);

}  // namespace raygrasp

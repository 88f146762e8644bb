// raygrasp scan: scan -> segmented objects -> partial mesh + occupancy + completion -> grasps
// (pipelines/scan_flow.hpp).
#include <cctype>
#include <unistd.h>

#include <iostream>
#include <memory>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/pipelines/grasp_output.hpp"
#include "raygrasp/pipelines/scan_flow.hpp"

namespace raygrasp::cli {

void addScanCommand(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand(
      "scan",
      "Plan grasps for every object standing on a table in a depth scan: supporting plane, objects segmented by "
      "supervoxels and LCCP (things beyond the table's edge are listed as off_table, not planned), a partial "
      "mesh per object, an OctoMap of the scene (occupied/free/unknown), mirror-symmetry completion of the unseen "
      "back, then the planner (table and unknown space as obstacles). Writes DIR/summary.json, "
      "DIR/objects/<id>/{partial.ply,completed.ply,grasps.json}, DIR/scene.png and DIR/scene.bt (OctoMap; scan frame). "
      "Exit 1 if no "
      "object or no grasp is found.");
  auto scan = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto opt = std::make_shared<ScanFlowOptions>();
  opt->threads = 0;
  sub->add_option(
         "SCAN", *scan,
         "organized or unorganized PCD (ascii/binary/binary_compressed), a PLY point cloud (its vertices; sensor at "
         "the origin looking along +z, or -z when the points lie there), or a 16-bit depth PNG (see --depth-scale)")
      ->required();
  sub->add_option(
      "--intrinsics", opt->intrinsics_path,
      "camera intrinsics for a depth PNG: fx fy cx cy (YAML or JSON), a ROS camera_info, or an OpenCV "
      "calibration file (%YAML:1.0, camera_matrix); a lens distortion (plumb_bob, rational_polynomial, equidistant) "
      "is undistorted onto the pinhole grid");
  sub->add_option("--depth-scale", opt->depth_units_per_m,
                  "depth PNG units per metre (1000: millimetres; TUM RGB-D: 5000)")
      ->capture_default_str();
  sub->add_option_function<std::string>(
      "--sensor-pose", [opt](const std::string& path) { opt->X_WS = loadRigidTransform(path, "--sensor-pose"); },
      "pose of the sensor in the PCD's (or PLY's) frame, instead of its VIEWPOINT (a cloud moved into a robot's frame "
      "without "
      "it): a file with a 4x4 matrix (row-major) or x y z qx qy qz qw");
  sub->add_option("--scan-scale", opt->pcd_scale,
                  "metres per unit of a PCD's or PLY's coordinates (0.001: a scan in millimetres, as structured-light "
                  "cameras export them)")
      ->capture_default_str();
  sub->add_option("--hand", opt->hand,
                  "built-in hand (dlr4, three_finger, parallel_jaw, franka_hand) or a hand YAML file")
      ->capture_default_str();
  sub->add_option_function<std::string>(
         "--generator",
         [opt](const std::string& g) {
           try {
             opt->generator = parseGenerator(g);
           } catch (const InputError&) {
             throw InputError("--generator: expected approach, antipodal, contacts or default, found '" + g + "'");
           }
         },
         "candidate generator: default (approach for 3+ fingers, antipodal for two), contacts (the paper's "
         "section 5), approach (hand first) or antipodal (two fingers); hand-first approaches come from the "
         "sensor's side and from above")
      ->default_str("default");
  sub->add_option("--package-path", opt->hand_load.package_paths,
                  "folder holding ROS packages, for the package:// meshes of a hand's URDF (repeatable; searched "
                  "before ROS_PACKAGE_PATH)");
  addRobotGraspOptions(*sub, opt->robot, true);
  sub->add_option("--candidates", opt->candidates, "grasp candidates per object")
      ->capture_default_str()
      ->check(countIn(1, 1000000));
  sub->add_option("--max-candidates", opt->max_candidates,
                  "while an object has fewer than --min-grasps grasps, add rounds of new candidates, 4x the total "
                  "each, up to this many (<= --candidates: never)")
      ->capture_default_str()
      ->check(countIn(0, 1000000));
  sub->add_option("--min-grasps", opt->min_grasps,
                  "an object's model plans further rounds (up to --max-candidates) while it has fewer grasps than this "
                  "(grasps with a contact hidden behind another object do not count)")
      ->capture_default_str()
      ->check(countIn(1, 1000000));
  sub->add_option("--seed", opt->seed, "planner seed (object k uses seed + k)")
      ->capture_default_str()
      ->check(seedValue());
  sub->add_option_function<std::string>(
         "--measure", [opt](const std::string& m) { opt->measure = parseMeasure(m); },
         "grasp quality measure: q1 (L1, sum of normal forces <= 1) or q2 (L-infinity, each <= 1)")
      ->default_str("q1");
  sub->add_option("--friction", opt->friction, "Coulomb friction coefficient mu (> 0)")->capture_default_str();
  sub->add_option_function<std::string>(
         "--contact-model",
         [opt](const std::string& m) {
           std::string s = m;
           for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
           if (s == "auto")
             opt->contact_model.reset();
           else
             opt->contact_model = parseContactModel(m, "--contact-model");
         },
         "auto (soft when the hand's YAML gives pad_contact_radius_m, else point), point (the paper) or soft")
      ->default_str("auto");
  sub->add_option(
         "--threads", opt->threads,
         "threads for the objects (planned in parallel) and the planner (0 = all cores; never changes the result)")
      ->capture_default_str()
      ->check(countIn(0, 1024));
  sub->add_option("--max-grasps", opt->max_grasps_per_object, "grasps kept per object (best first)")
      ->capture_default_str()
      ->check(countIn(1, 1000000));
  sub->add_option("--resolution", opt->occupancy_resolution_m, "occupancy cell size near the objects (m)")
      ->capture_default_str();
  sub->add_flag("!--no-completion", opt->completion, "plan on the partial mesh alone (no symmetry completion)");
  sub->add_flag("--support-prism", opt->completion_options.support_prism,
                "when no symmetry plane survives its checks, plan on the space under the seen surface down to the "
                "object's lowest seen height (an alpha wrap of it; else on the seen surface alone)");
  sub->add_flag("--convex", opt->convex_model,
                "plan on the convex hull of the seen (and mirrored) points: a closed model without the slivers of a "
                "noisy surface; hull faces over unseen space are flagged completed");
  sub->add_option_function<std::string>(
         "--completion-model",
         [opt](const std::string& m) {
           if (m == "wrap")
             opt->completion_options.model = CompletionModel::AlphaWrap;
           else if (m == "stitched")
             opt->completion_options.model = CompletionModel::Stitched;
           else
             throw InputError("--completion-model must be wrap or stitched, found '" + m + "'");
         },
         "model of an accepted symmetry hypothesis: stitched (partial + mirror + seam strip + hole fills) or wrap "
         "(CGAL alpha wrap of the seen and mirrored surface and the base: closed, 2-manifold)")
      ->default_str("stitched");
  sub->add_option("--completed-weight", opt->completed_contact_weight,
                  "grasps rank by the planner's key times this per contact on completed (unseen) surface, in [0, 1]")
      ->capture_default_str();
  sub->add_option("--silhouette-tolerance", opt->silhouette_tolerance_m,
                  "a grasp with a contact on completed surface that projects farther than this (m) from its "
                  "object's seen silhouette is dropped (< 0: no test)")
      ->capture_default_str();
  sub->add_option("--max-fallback-candidates", opt->max_fallback_candidates,
                  "each fallback plan's escalation limit (as --max-candidates)")
      ->capture_default_str()
      ->check(countIn(1, 1000000));
  sub->add_flag("!--no-fallbacks", opt->fallbacks,
                "no fallback plans for an object without a grasp (the support prism when no symmetry plane "
                "survives, the convex model)");
  sub->add_flag("!--no-picture", opt->write_picture, "do not write DIR/scene.png");
  sub->add_flag("--pad-normals", opt->pad_footprint_normals,
                "contact normals from the pad footprint (plane through the robust-placement circle's hits) "
                "instead of the scan triangle's normal");
  sub->add_option("--max-range", opt->segmentation.max_range_m, "workspace: farthest point from the sensor (m)")
      ->capture_default_str();
  sub->add_option("--min-range", opt->segmentation.min_range_m, "workspace: nearest point from the sensor (m)")
      ->capture_default_str();
  sub->add_option("--cluster-tolerance", opt->segmentation.cluster_tolerance_m,
                  "unused: objects are separated by supervoxels + LCCP (kept for compatibility) (m)")
      ->capture_default_str();
  sub->add_option("--voxel-resolution", opt->segmentation.voxel_resolution_m, "supervoxel octree leaf size (m)")
      ->capture_default_str();
  sub->add_option("--seed-resolution", opt->segmentation.seed_resolution_m, "supervoxel seed spacing (m)")
      ->capture_default_str();
  sub->add_option("--normal-importance", opt->segmentation.normal_importance,
                  "supervoxel weight of normal differences (spatial distance weighs 1)")
      ->capture_default_str();
  sub->add_option("--concavity-tolerance", opt->segmentation.concavity_tolerance_deg,
                  "LCCP: concave edges flatter than this still join two patches (degrees)")
      ->capture_default_str();
  sub->add_option("--lccp-k-factor", opt->segmentation.lccp_k_factor,
                  "LCCP extended convexity: 1 = an edge is convex only if a common neighbour agrees, 0 = off")
      ->capture_default_str();
  sub->add_flag(
      "!--no-lccp-sanity", opt->segmentation.lccp_sanity_check,
      "LCCP without its sanity criterion (by default singular convex edges, patches meeting at a step, do not "
      "join)");
  sub->add_option("--min-segment-supervoxels", opt->segmentation.min_segment_supervoxels,
                  "LCCP segments with fewer supervoxels merge into their largest neighbour")
      ->capture_default_str();
  sub->add_flag("!--no-support-merge", opt->segmentation.support_merge,
                "keep LCCP's segments as they are (by default a segment that neither stands on the table nor rests on "
                "another but hangs on a neighbour's side, or sits on it across a shallow junction, is part of it)");
  sub->add_option("--support-gap", opt->segmentation.support_gap_m,
                  "support reasoning: height tolerance of standing on the table and of one segment's ends against "
                  "another's (twice this) (m)")
      ->capture_default_str();
  sub->add_option("--min-object-points", opt->segmentation.min_object_points, "smallest object (points)")
      ->capture_default_str()
      ->check(countIn(1, 2147483647));
  sub->add_option("--max-object-points", opt->segmentation.max_object_points, "largest object (points)")
      ->capture_default_str()
      ->check(countIn(1, 2147483647));
  sub->add_option(
         "--max-points", opt->load.max_points,
         "point budget: an unorganized cloud with more points is voxel-downsampled on load to at most this many "
         "(summary.json \"downsampled\" gives the factor and cell size); an organized scan with more, or a PCD "
         "with more than 20x as many, is refused. 0 = no limit")
      ->capture_default_str()
      ->check(countIn(0, 1000000000));
  sub->add_flag("!--keep-unorganized", opt->organize_single_view,
                "plan an unorganized cloud as it is (by default an organized scan stored unorganized, its points on "
                "a pixel grid seen from its VIEWPOINT, is put back on that grid, so it is segmented and checked "
                "against seen free space as the organized scan is; summary.json \"organized_view\")");
  sub->add_option("--out", *out, "output folder")->required();
  sub->callback([&action, scan, out, opt] {
    action = [scan, out, opt]() -> int {
      if (isatty(STDERR_FILENO) != 0)
        opt->on_progress = [](const std::string& line) { std::cerr << "raygrasp scan: " << line << "\n"; };
      const ScanFlowResult r = runScanFlow(*scan, *opt, *out);
      if (r.exit_status != 0) std::cerr << "raygrasp scan: " << r.reason << "\n";
      return r.exit_status;
    };
  });
}

}  // namespace raygrasp::cli

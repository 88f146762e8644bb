// The scan -> objects -> grasps flow (scan_flow.hpp).
#include "raygrasp/pipelines/scan_flow.hpp"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/hull2d.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/grasping/grasp_ranking.hpp"
#include "raygrasp/grasping/planner.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/geometry/occupancy.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/perception/segmentation.hpp"
#include "raygrasp/pipelines/json_io.hpp"
#include "raygrasp/pipelines/plan_flow.hpp"
#include "raygrasp/pipelines/render.hpp"
#include "raygrasp/reconstruction/completion.hpp"
#include "raygrasp/reconstruction/partial_mesh.hpp"
#include "raygrasp/reconstruction/scene_occupancy.hpp"
#include "raygrasp/reconstruction/surface_fit.hpp"

namespace raygrasp {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

nlohmann::json boxJson(const Eigen::AlignedBox3d& b) {
  return {{"min", vec3ToJson(b.min())}, {"max", vec3ToJson(b.max())}};
}

Eigen::AlignedBox3d dilate(Eigen::AlignedBox3d b, double m) {
  b.min().array() -= m;
  b.max().array() += m;
  return b;
}

// What the flow puts on disk, removed again unless the flow gets to its summary: a failed scan
// leaves nothing behind. A folder we created goes whole; in a folder that existed before (a
// dataset run's work folder, a re-used output folder) only the files and folders we added go.
class OutputGuard {
 public:
  /// Creates `dir` (and missing parents), remembering the topmost folder it had to create.
  explicit OutputGuard(const fs::path& dir) {
    std::error_code ec;
    for (fs::path p = dir; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
      created_root_ = p;
      if (p == p.parent_path()) break;
    }
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir)) {
      rollback();
      throw InputError(dir.string() + ": cannot create the output folder (" + ec.message() + ")");
    }
  }
  OutputGuard(const OutputGuard&) = delete;
  OutputGuard& operator=(const OutputGuard&) = delete;
  ~OutputGuard() {
    if (!committed_) rollback();
  }
  /// Call before creating `p` (a file or a folder): it is removed on failure if it is new.
  void willCreate(const fs::path& p) {
    std::error_code ec;
    if (created_root_.empty() && !fs::exists(p, ec)) added_.push_back(p);
  }
  void commit() { committed_ = true; }

 private:
  void rollback() {
    std::error_code ec;
    if (!created_root_.empty()) fs::remove_all(created_root_, ec);
    for (auto it = added_.rbegin(); it != added_.rend(); ++it) fs::remove_all(*it, ec);
  }
  fs::path created_root_;
  std::vector<fs::path> added_;
  bool committed_ = false;
};

}  // namespace

void ScanFlowOptions::validate() const {
  if (candidates < 1) throw InputError("--candidates must be >= 1, found " + std::to_string(candidates));
  if (max_candidates > 1000000) throw InputError("--max-candidates must be <= 1000000");
  if (min_grasps < 1) throw InputError("--min-grasps must be >= 1, found " + std::to_string(min_grasps));
  if (max_fallback_candidates > 1000000) throw InputError("--max-fallback-candidates must be <= 1000000");
  if (const std::string e = frictionError(friction); !e.empty()) throw InputError(e);
  if (threads < 0) throw InputError("--threads must be >= 0, found " + std::to_string(threads));
  if (max_grasps_per_object < 1) throw InputError("max grasps per object must be >= 1");
  if (!(completed_contact_weight >= 0 && completed_contact_weight <= 1))
    throw InputError("--completed-weight must be in [0, 1], found " + std::to_string(completed_contact_weight));
  if (!(patch_radius_m <= 0.05))
    throw InputError("patch radius must be <= 0.05 m (< 0: the pad's contact radius), found " +
                     std::to_string(patch_radius_m));
  if (!(shell_m <= 0.1))
    throw InputError("shell must be <= 0.1 m (< 0: pad radius + one cell), found " + std::to_string(shell_m));
  if (!(silhouette_tolerance_m <= 0.05))
    throw InputError("--silhouette-tolerance must be <= 0.05 m (< 0: no test), found " +
                     std::to_string(silhouette_tolerance_m));
  if (!(occupancy_margin_m >= 0)) throw InputError("occupancy margin must be >= 0 m");
  if (!(pcd_scale > 0) || !std::isfinite(pcd_scale))
    throw InputError("--scan-scale must be a finite number > 0 (metres per unit), found " + std::to_string(pcd_scale));
  if (!(depth_units_per_m > 0) || !std::isfinite(depth_units_per_m))
    throw InputError("--depth-scale must be a finite number > 0 (depth units per metre), found " +
                     std::to_string(depth_units_per_m));
  segmentation.validate();
  meshing.validate();
  completion_options.validate();
  SceneOccupancyOptions o;
  o.resolution_m = occupancy_resolution_m;
  o.validate();
}

namespace {

// Everything one object's planning reads: the scene's segmentation and occupancy, shared
// read-only by the objects planned in parallel.
struct SceneContext {
  const PointCloud* scan = nullptr;
  const SceneSegmentation* seg = nullptr;
  const OccupancyMap* occupancy = nullptr;
  Eigen::AlignedBox3d region;
  CameraIntrinsics camera;
  bool has_camera = false;
  const HandModel* hand = nullptr;
  std::vector<Eigen::Vector3d> table_polygon;  ///< the support's outline, for the completion checks
  /// Per pixel of an organized scan: the object (its id) or off-table segment (objects + its
  /// index) whose point it holds, -1 for none (the table, unsegmented, unmeasured).
  std::vector<int> segment_of_pixel;
  RobotGraspOptions robot;
};

// One arena per thread count, kept for the process: with Debian's oneTBB 2021.8 an arena made
// after an earlier one was destroyed may get no worker (see grasping/src/planner.cpp).
tbb::task_arena& objectArena(int threads) {
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  std::lock_guard<std::mutex> lock(mutex);
  auto& a = arenas[threads];
  if (!a) a = std::make_unique<tbb::task_arena>(threads > 0 ? threads : static_cast<int>(tbb::task_arena::automatic));
  return *a;
}

// One object's result, kept until the serializer writes it (in object order).
struct ObjectResult {
  nlohmann::json summary;      ///< the object's entry in summary.json
  nlohmann::json grasps_file;  ///< objects/<id>/grasps.json (null: no partial mesh)
  TriangleMesh partial, model;
  std::vector<Eigen::Vector3f> model_colours;  ///< completed.ply's vertex colours
  bool has_grasp = false;
  RenderGrasp best;
  double mesh_s = 0, completion_s = 0, planning_occupancy_s = 0, plan_s = 0;
};

// A world point's pixel and, as a radius in pixels at its depth, a window of `window_m` (at least
// the pixel it rounds to); false when it does not project.
struct PixelWindow {
  Eigen::Vector3d q_S;
  int u = 0, v = 0, k = 0;
};
bool pixelWindow(const Eigen::Vector3d& q_W, const PointCloud& scan, const CameraIntrinsics& camera, double window_m,
                 PixelWindow* out) {
  const Eigen::Matrix3d R_SW = scan.sensor_orientation.normalized().toRotationMatrix().transpose();
  out->q_S = R_SW * (q_W - scan.sensor_origin);
  double u, v;
  if (!camera.project(out->q_S, &u, &v)) return false;
  out->u = static_cast<int>(std::lround(u));
  out->v = static_cast<int>(std::lround(v));
  out->k = static_cast<int>(std::ceil(std::max(0.0, window_m) * std::max(camera.fx, camera.fy) / out->q_S.z()));
  return true;
}
// Whether `hit(x, y)` holds for a pixel of the disc of radius k about (u, v) inside a w x h image.
template <class Hit>
bool anyInDisc(int u, int v, int k, int w, int h, const Hit& hit) {
  for (int y = std::max(0, v - k); y <= std::min(h - 1, v + k); ++y)
    for (int x = std::max(0, u - k); x <= std::min(w - 1, u + k); ++x)
      if ((x - u) * (x - u) + (y - v) * (y - v) <= k * k && hit(x, y)) return true;
  return false;
}
}  // namespace

bool onSeenSilhouette(const Eigen::Vector3d& q_W, const SegmentedObject& object, const PointCloud& scan,
                      const CameraIntrinsics& camera, bool has_camera, double tolerance_m) {
  if (!has_camera || !scan.organized() || object.cloud.points.empty()) return true;
  PixelWindow p;
  if (!pixelWindow(q_W, scan, camera, tolerance_m, &p)) return false;
  const int w = object.cloud.width, h = static_cast<int>(object.cloud.points.size()) / std::max(1, w);
  return anyInDisc(p.u - object.window_u0, p.v - object.window_v0, p.k, w, h,
                   [&](int x, int y) { return object.cloud.points[static_cast<std::size_t>(y) * w + x].allFinite(); });
}

bool hiddenByOtherSurface(const Eigen::Vector3d& q_W, int own, const std::vector<int>& segment_of_pixel,
                          const PointCloud& scan, const CameraIntrinsics& camera, bool has_camera, double window_m,
                          double margin_m) {
  if (!has_camera || !scan.organized() || segment_of_pixel.size() != scan.points.size()) return false;
  PixelWindow p;
  if (!pixelWindow(q_W, scan, camera, window_m, &p)) return false;
  const int w = scan.width, h = scan.height;
  if (p.u < 0 || p.v < 0 || p.u >= w || p.v >= h) return false;
  if (segment_of_pixel[static_cast<std::size_t>(p.v) * w + p.u] == own) return false;  // its own unseen back
  const Eigen::Matrix3d R_SW = scan.sensor_orientation.normalized().toRotationMatrix().transpose();
  return anyInDisc(p.u, p.v, p.k, w, h, [&](int x, int y) {
    const std::size_t i = static_cast<std::size_t>(y) * w + x;
    if (segment_of_pixel[i] < 0 || segment_of_pixel[i] == own) return false;
    const Eigen::Vector3f& q = scan.points[i];
    return q.allFinite() && (R_SW * (q.cast<double>() - scan.sensor_origin)).z() < p.q_S.z() - margin_m;
  });
}

Generator scanGenerator(Generator g, int fingers) {
  if (g != Generator::Default) return g;
  return fingers >= 3 ? Generator::Approach : Generator::Antipodal;
}

double planningShell_m(const HandModel& hand, bool completed, double cell_m) {
  const double touch = hand.padRadius_m() + cell_m;
  if (!completed) return touch;
  return std::min(kMaxPlanningShell_m, std::max(touch, 0.5 * hand.maxSpread_m() + hand.padRadius_m() + cell_m));
}

std::vector<Eigen::Vector3d> supportGapPoints(const CompletionResult& model, const TriangleMesh& partial) {
  if (!model.completed && model.model == CompletionModel::SupportPrism) return partial.vertices;
  return model.points.empty() ? model.mesh.vertices : model.points;
}

PlanResult escalatingPlan(const TriangleMesh& mesh_W, const HandModel& hand, const PlannerOptions& options,
                          int max_candidates, const std::function<bool(const PlannedGrasp&)>& keep, int* dropped,
                          int min_grasps, const std::function<bool(const PlannedGrasp&)>& counts) {
  if (dropped) *dropped = 0;
  auto filter = [&](PlanResult& p) {
    if (!keep) return;
    const auto end = std::remove_if(p.grasps.begin(), p.grasps.end(), [&](const PlannedGrasp& g) { return !keep(g); });
    if (dropped) *dropped += static_cast<int>(p.grasps.end() - end);
    p.grasps.erase(end, p.grasps.end());
  };
  // Each round's grasps are counted once, when the round is judged.
  auto counted = [&](const PlanResult& p) {
    if (!counts) return p.grasps.size();
    return static_cast<std::size_t>(std::count_if(p.grasps.begin(), p.grasps.end(), counts));
  };
  PlanResult plan = planGrasps(mesh_W, hand, options);
  filter(plan);
  std::size_t have = counted(plan);
  int used = options.num_candidates;
  const std::size_t wanted = static_cast<std::size_t>(std::max(1, min_grasps));
  for (std::uint64_t round = 1; have < wanted && used < max_candidates; ++round) {
    PlannerOptions more = options;
    // Without a counted grasp the total grows 4x. With some, the round draws what the yield so
    // far (counted grasps per candidate) needs for the missing ones, 1.5 times over, at least a
    // quarter of the total and at most 3 times it.
    std::int64_t draw = 3LL * used;
    if (have > 0)
      draw = std::clamp<std::int64_t>(
          static_cast<std::int64_t>(std::ceil(1.5 * static_cast<double>(wanted - have) * used / have)),
          std::max(1, used / 4), draw);
    more.num_candidates = static_cast<int>(std::min<std::int64_t>(max_candidates - used, draw));
    more.seed = options.seed + round * 0x9E3779B97F4A7C15ULL;  // a stream apart from the earlier rounds'
    PlanResult next = planGrasps(mesh_W, hand, more);
    filter(next);
    have += counted(next);
    for (PlannedGrasp& g : next.grasps) g.candidate += used;
    next.grasps.insert(next.grasps.begin(), std::make_move_iterator(plan.grasps.begin()),
                       std::make_move_iterator(plan.grasps.end()));
    next.outcomes.insert(next.outcomes.begin(), plan.outcomes.begin(), plan.outcomes.end());
    next.candidate_quality.insert(next.candidate_quality.begin(), plan.candidate_quality.begin(),
                                  plan.candidate_quality.end());
    next.stats += plan.stats;
    plan = std::move(next);
    used += more.num_candidates;
  }
  return plan;
}

namespace {

// `completion` reduced to the seen surface `partial` (no completed triangle).
CompletionResult seenSurface(const CompletionResult& completion, const TriangleMesh& partial) {
  CompletionResult seen = completion;
  seen.mesh = partial;
  seen.points = partial.vertices;
  seen.completed_triangles.assign(partial.triangles.size(), 0);
  seen.model = CompletionModel::Stitched;
  return seen;
}

// Mesh, completion, planning occupancy and plan of one object. Deterministic whatever runs
// beside it: the planner's seed is seed + object id (its streams are per candidate index).
ObjectResult planObject(const SegmentedObject& obj, const SceneContext& scene, const ScanFlowOptions& options) {
  ObjectResult r;
  nlohmann::json& oj = r.summary;
  oj["id"] = obj.id;
  oj["points"] = obj.indices.size();
  oj["bbox"] = boxJson(obj.bbox);
  oj["centroid"] = vec3ToJson(obj.centroid);

  auto t0 = Clock::now();
  r.partial = buildPartialMesh(obj.cloud, options.meshing);
  auto t = Clock::now();
  r.mesh_s = secondsBetween(t0, t);
  oj["partial_triangles"] = r.partial.triangles.size();
  if (r.partial.triangles.empty()) {
    oj["grasps"] = nlohmann::json::array();
    oj["reason"] = "no partial mesh (too few connected points)";
    return r;
  }

  t0 = Clock::now();
  const SceneSegmentation& seg = *scene.seg;
  CompletionResult completion;
  std::optional<CompletionResult> fallback_prism;  // the support prism, tried after the seen surface
  CompletionEvidence ev;
  ev.scan = scene.scan->organized() ? &seg.cloud : nullptr;
  ev.camera = scene.camera;
  ev.has_camera = scene.has_camera && scene.scan->organized();
  ev.occupancy = scene.occupancy;
  ev.table_polygon = scene.table_polygon;
  if (options.completion) {
    std::vector<Eigen::Vector3f> pts;
    pts.reserve(obj.indices.size());
    for (int i : obj.indices) pts.push_back(seg.cloud.points[i]);
    // With fallbacks the support prism is built when no hypothesis survives. A two-finger hand
    // plans on it (a seen surface alone has no far side to close on); a hand of 3+ fingers plans
    // on the seen surface first, the prism only when that gave no grasp.
    CompletionOptions copt = options.completion_options;
    copt.support_prism = copt.support_prism || options.fallbacks;
    completion = completeBySymmetry(r.partial, pts, seg.plane, scene.scan->sensor_origin, ev, copt);
    if (completion.model == CompletionModel::SupportPrism && !options.completion_options.support_prism &&
        scene.hand->numFingers() >= 3) {
      fallback_prism = std::move(completion);
      completion = seenSurface(*fallback_prism, r.partial);
    }
  } else {
    completion.mesh = r.partial;
    completion.completed_triangles.assign(r.partial.triangles.size(), 0);
    completion.reason = "completion disabled";
  }
  // A hull edge longer than 1.5 cm (3 cells, ~2 pad radii) bridges space the sensor did not see.
  constexpr double kMaxSeenHullEdge_m = 0.015;
  if (options.convex_model) completion = convexModel(completion, r.partial.vertices.size(), kMaxSeenHullEdge_m);
  t = Clock::now();
  r.completion_s = secondsBetween(t0, t);
  nlohmann::json cj;
  cj["completed"] = completion.completed;
  if (completion.completed) {
    cj["plane_point"] = vec3ToJson(completion.plane_point);
    cj["plane_normal"] = vec3ToJson(completion.plane_normal);
  } else {
    cj["reason"] = completion.reason;
  }
  cj["violation"] = completion.violation;
  cj["hypotheses"] = completion.hypotheses;
  cj["rejected"] = {{"below_table", completion.rejected_below_table},
                    {"off_table", completion.rejected_off_table},
                    {"behind", completion.rejected_behind},
                    {"free_space", completion.rejected_free_space}};
  if (!completion.completed && completion.model == CompletionModel::SupportPrism)
    cj["model"] = {{"kind", "support_prism"}};
  if (completion.completed)
    cj["model"] = {{"kind", completion.model == CompletionModel::AlphaWrap ? "alpha_wrap" : "stitched"},
                   {"resolution_m", completion.resolution_m},
                   {"alpha_m", completion.alpha_m},
                   {"offset_m", completion.offset_m}};
  oj["completion"] = cj;

  // Plan on the completed model: the table is an obstacle, unknown space is occupied (but for
  // the object's own model), contacts on the mirrored part are flagged.
  t0 = Clock::now();
  const HandModel& hand = *scene.hand;
  PlannerOptions po;
  po.num_candidates = options.candidates;
  po.generator = scanGenerator(options.generator, hand.numFingers());
  po.view_point_W = scene.scan->sensor_origin;
  po.seed = options.seed + static_cast<std::uint64_t>(obj.id);
  po.threads = options.threads;
  po.measure = options.measure;
  po.friction = options.friction;
  po.contact_model = options.contact_model;
  po.pad_footprint_normals = options.pad_footprint_normals;
  po.support.mode = SupportMode::Plane;
  po.support.plane_W = seg.plane;
  po.unknown_as_occupied = scene.region;
  po.max_grasps = 0;  // all, ranked by seen contacts below
  // A contact on completed surface in space the sensor saw through is not on the object (the
  // completion's own free-space test and tolerance; issue 16), nor one that does not project
  // onto the object's own seen silhouette (onSeenSilhouette). The hand-first generators give
  // such a closing up and go on with the candidate's next point or approach
  // (PlannerOptions::completed_contact_on_object: every closing, the refinement's too, so their
  // grasps never hold one); a grasp of the contacts generator that does is dropped after the
  // plan (on_object), and a round left without grasps escalates.
  const Eigen::Vector3d sensor = scene.scan->sensor_origin;
  const double tolerance = options.completion_options.visibility_tolerance_m;
  auto seen_through_at = [&](const Eigen::Vector3d& p) { return inSeenFreeSpace(p, ev, sensor, tolerance); };
  auto off_silhouette_at = [&](const Eigen::Vector3d& p) {
    return options.silhouette_tolerance_m >= 0 &&
           !onSeenSilhouette(p, obj, *scene.scan, scene.camera, scene.has_camera, options.silhouette_tolerance_m);
  };
  po.completed_contact_on_object = [&](const Eigen::Vector3d& p) {
    return !seen_through_at(p) && !off_silhouette_at(p);
  };
  int seen_through = 0, off_silhouette = 0;
  auto on_object = [&](const PlannedGrasp& g) {
    for (const PlannedContact& c : g.contacts) {
      if (!c.completed) continue;
      if (seen_through_at(c.contact.position)) {
        ++seen_through;
        return false;
      }
      if (off_silhouette_at(c.contact.position)) {
        ++off_silhouette;
        return false;
      }
    }
    return true;
  };
  // A completed contact behind another segment's seen surface (hiddenByOtherSurface: within the
  // silhouette tolerance in the image, nearer by more than the completion's visibility tolerance):
  // surface in unknown space beside an occluder (issue 16). Its grasps rank after the others and
  // do not count towards min_grasps, so the rounds go on looking for grasps without one.
  auto hidden = [&](const PlannedContact& c) {
    return hiddenByOtherSurface(c.contact.position, obj.id, scene.segment_of_pixel, *scene.scan, scene.camera,
                                scene.has_camera, std::max(0.0, options.silhouette_tolerance_m), tolerance);
  };
  auto unhidden = [&](const PlannedGrasp& g) {
    return std::none_of(g.contacts.begin(), g.contacts.end(),
                        [&](const PlannedContact& c) { return c.completed && hidden(c); });
  };
  // One model's plan: its planning occupancy (unknown space in the region is an obstacle, except
  // this model and the shell around it where the fingertips go: the model stands in for them,
  // CollisionWorld object), then the escalating rounds.
  nlohmann::json occupancy_json;
  // `reuse`: plan on the primary model's planning occupancy (a convex model of a completed
  // model: the hull holds the model, and its faces lie within the open hand's shell of it).
  std::optional<PlanningOccupancy> primary_planning;
  auto plan_on = [&](const CompletionResult& model, const PlannerOptions& opts, int max_candidates, bool reuse,
                     int min_grasps) {
    const auto t_occ = Clock::now();
    PlanningOccupancy own;
    const PlanningOccupancy* planning = reuse && primary_planning ? &*primary_planning : nullptr;
    if (!planning) {
      PlanningOccupancyOptions pocc;
      pocc.shell_m = options.shell_m >= 0
                         ? options.shell_m
                         : planningShell_m(hand, model.completed || model.model == CompletionModel::SupportPrism,
                                           options.occupancy_resolution_m);
      own = planningOccupancy(*scene.occupancy, model.mesh, pocc);
      occupancy_json = {
          {"shell_m", pocc.shell_m},
          {"volume_found", own.volume_found},
          {"released_unknown_cells", own.released_unknown},
          {"released_occupied_cells", own.released_occupied},
      };
      if (!primary_planning) {
        primary_planning = std::move(own);
        planning = &*primary_planning;
      } else {
        planning = &own;
      }
    }
    const auto t_plan = Clock::now();
    r.planning_occupancy_s += secondsBetween(t_occ, t_plan);
    PlannerOptions o = opts;
    o.occupancy = &planning->map;
    o.completed_triangles = model.completed_triangles;
    const std::function<bool(const PlannedGrasp&)> keep =
        o.generator == Generator::Contacts ? std::function<bool(const PlannedGrasp&)>(on_object) : nullptr;
    PlanResult p = escalatingPlan(model.mesh, hand, o, max_candidates, keep, nullptr, min_grasps, unhidden);
    r.plan_s += secondsBetween(t_plan, Clock::now());
    return p;
  };
  PlanResult plan = plan_on(completion, po, options.max_candidates, false, options.min_grasps);
  int candidates_used = plan.stats.candidates;
  // Fallbacks while the object has no grasp (ScanFlowOptions::fallbacks): for a seen surface
  // alone the support prism, then the convex model of the same points (closed, without the
  // slivers and holes of a noisy stitched surface).
  auto try_model = [&](CompletionResult&& model, const char* name, int max_candidates, bool reuse) {
    PlanResult p = plan_on(model, po, max_candidates, reuse, 1);
    candidates_used += p.stats.candidates;
    if (p.grasps.empty()) return;
    plan = std::move(p);
    completion = std::move(model);
    oj["completion"]["fallback"] = name;
  };
  if (options.fallbacks && plan.grasps.empty() && fallback_prism)
    try_model(std::move(*fallback_prism), "support_prism", options.max_candidates, false);
  if (options.fallbacks && plan.grasps.empty() && !options.convex_model) {
    // For a prism, the convex model of its seen surface: the hull of the prism's points (its
    // projections onto the table included) would span the space between the object's parts that
    // the prism leaves out.
    const CompletionResult& base =
        completion.model == CompletionModel::SupportPrism ? seenSurface(completion, r.partial) : completion;
    try {
      try_model(convexModel(base, r.partial.vertices.size(), kMaxSeenHullEdge_m), "convex",
                options.max_fallback_candidates, completion.completed);
    } catch (const InputError&) {
      // flat or too few points: no convex model
    }
  }
  oj["occupancy"] = occupancy_json;
  oj["grasps_seen_through"] = seen_through;
  oj["grasps_off_silhouette"] = off_silhouette;
  // Ranking (grasp_ranking.hpp): grasps with fewer contacts on completed triangles longer than
  // the longest seen edge first (those bridge unseen space: a seam strip, a hole fill, a hull
  // face), then by their worst contact's distance to the nearest seen or mirrored point in pad
  // radii (support_gap), then by the key weighted per completed contact; with patch_radius_m,
  // two-finger keys have each friction cone shrunk by the normal variation under the pad.
  RankingOptions ro;
  ro.completed_contact_weight = options.completed_contact_weight;
  ro.max_grasps = options.max_grasps_per_object;
  ro.patch_radius_m = options.patch_radius_m >= 0 ? options.patch_radius_m : hand.padContactRadius_m();
  std::optional<RayCaster> ranking_caster;
  if (ro.patch_radius_m > 0 && hand.numFingers() == 2 && !plan.grasps.empty()) {
    ranking_caster.emplace(completion.mesh);
    ro.model = &*ranking_caster;
  }
  ro.bridging_triangles = bridgingTriangles(completion, longestEdge(r.partial));
  // The measured normal under a two-finger contact (issue 16): the local quadric of the
  // completion's seen and mirrored points within the pad's contact radius (the pad's radius for a
  // hand without a contact patch), reconstruction/surface_fit.hpp. Surface no point lies under
  // (hull faces, hole fills) has none.
  std::optional<PointSurface> measured;
  constexpr double kGrazingIncidence_rad = 75.0 * M_PI / 180.0;
  const double fit_radius = hand.padContactRadius_m() > 0 ? hand.padContactRadius_m() : hand.padRadius_m();
  if (!plan.grasps.empty() && fit_radius > 0 &&
      (options.rank_by_support_gap || (options.check_measured_normals && hand.numFingers() == 2)))
    measured.emplace(completion.points.empty() ? completion.mesh.vertices : completion.points);
  std::optional<PointSurface> gap_points;
  if (options.rank_by_support_gap && measured) {
    const bool prism = !completion.completed && completion.model == CompletionModel::SupportPrism;
    if (prism) gap_points.emplace(supportGapPoints(completion, r.partial));
    const PointSurface* gap = prism ? &*gap_points : &*measured;
    ro.support_gap = [gap](const PlannedContact& c) { return gap->nearestDistance(c.contact.position); };
    ro.support_gap_unit_m = fit_radius;
  }
  if (options.check_measured_normals && hand.numFingers() == 2 && measured) {
    ro.measured_normal = [&](const PlannedContact& c) {
      const LocalSurfaceFit f = measured->fit(c.contact.position, c.contact.normal, fit_radius);
      MeasuredNormal m;
      // A seen triangle the sensor saw at grazing incidence has no normal to trust either: its
      // vertices' depths err along the ray, which there runs nearly along the surface.
      const Eigen::Vector3d ray = (sensor - c.contact.position).normalized();
      m.grazing = !c.completed && std::abs(ray.dot(c.contact.normal.normalized())) < std::cos(kGrazingIncidence_rad);
      m.valid = f.valid;
      m.normal = f.normal;
      m.uncertainty_rad = f.tilt_rad;
      return m;
    };
  }
  ro.occluded = hidden;
  std::vector<RankingFlags> flags;
  rankGrasps(&plan.grasps, ro, &flags);
  oj["candidates_used"] = candidates_used;
  nlohmann::json pj = planResultToJson(plan, "object " + std::to_string(obj.id), hand.name(), po);
  pj.erase("timing");
  addRobotGraspFields(pj["grasps"], plan.grasps, hand, scene.robot, "scan", "object_" + std::to_string(obj.id) + "_");
  if (pj.contains("grasps"))
    for (std::size_t k = 0; k < pj["grasps"].size() && k < flags.size(); ++k) {
      pj["grasps"][k]["contradicted_normals"] = flags[k].contradicted;
      pj["grasps"][k]["occluded_contacts"] = flags[k].occluded;
      pj["grasps"][k]["unsupported_contacts"] = flags[k].unsupported;
      if (ro.support_gap && std::isfinite(flags[k].support_gap_m))
        pj["grasps"][k]["support_gap_m"] = flags[k].support_gap_m;
    }
  oj["grasps"] = pj.contains("grasps") ? pj["grasps"] : nlohmann::json::array();
  if (pj.contains("stats")) oj["stats"] = pj["stats"];
  oj["planner_wall_s"] = plan.stats.total_wall_s;
  oj["timing"] = {{"mesh_s", r.mesh_s},
                  {"completion_s", r.completion_s},
                  {"planning_occupancy_s", r.planning_occupancy_s},
                  {"plan_s", r.plan_s}};
  if (plan.grasps.empty()) {
    oj["reason"] = "no force-closure, reachable, collision-free grasp among the candidates";
  } else {
    r.has_grasp = true;
    r.best = renderGraspsOf(plan.grasps, hand, 1, "object " + std::to_string(obj.id) + ": ").front();
  }
  pj["object"] = obj.id;
  pj["completion"] = oj["completion"];
  r.grasps_file = std::move(pj);
  r.model_colours = completionColours(completion);
  r.model = std::move(completion.mesh);
  return r;
}

// The serializer: one object's files under out_dir/objects/<id>/ (atomic writes).
void writeObject(const ObjectResult& r, int id, const fs::path& out_dir, OutputGuard& guard) {
  if (r.grasps_file.is_null()) return;
  const fs::path odir = out_dir / "objects" / std::to_string(id);
  guard.willCreate(odir.parent_path());
  guard.willCreate(odir);
  for (const char* f : {"partial.ply", "completed.ply", "grasps.json"}) guard.willCreate(odir / f);
  std::error_code ec;
  fs::create_directories(odir, ec);
  if (ec) throw InputError(odir.string() + ": cannot create the object folder (" + ec.message() + ")");
  writePly((odir / "partial.ply").string(), r.partial);
  writePly((odir / "completed.ply").string(), r.model, r.model_colours);
  writeFileAtomic((odir / "grasps.json").string(), r.grasps_file.dump(2) + "\n");
}

// The scan: a PCD, or a depth PNG back-projected with the intrinsics file (a distorted image
// resampled onto its pinhole grid first) and depth_units_per_m.
PointCloud loadScanInput(const std::string& scan_path, const ScanFlowOptions& options, CameraIntrinsics* camera,
                         bool* has_camera, ScanLoadInfo* load_info, nlohmann::json* organized_view) {
  if (isDepthImagePath(scan_path)) {
    if (options.X_WS)
      throw InputError(scan_path +
                       ": --sensor-pose is for PCD and PLY scans (a depth image's points are in its sensor frame)");
    if (options.pcd_scale != 1.0)
      throw InputError(scan_path +
                       ": --scan-scale is for PCD and PLY scans (a depth image's units are --depth-scale's)");
    if (options.intrinsics_path.empty())
      throw InputError(scan_path + ": a depth PNG needs --intrinsics FILE (fx fy cx cy: YAML, JSON or OpenCV YAML)");
    *camera = loadIntrinsics(options.intrinsics_path);
    PointCloud scan = loadDepthPng(scan_path, *camera, 1.0 / options.depth_units_per_m);
    camera->width = scan.width;
    camera->height = scan.height;
    *has_camera = true;
    return scan;
  }
  PointCloud scan = loadScan(scan_path, options.intrinsics_path, options.load, load_info);
  if (options.X_WS) {
    scan.sensor_origin = options.X_WS->translation();
    scan.sensor_orientation = Eigen::Quaterniond(options.X_WS->linear()).normalized();
    load_info->viewpoint_resected = false;
  }
  if (options.pcd_scale != 1.0) {
    const float s = static_cast<float>(options.pcd_scale);
    for (Eigen::Vector3f& p : scan.points) p *= s;
    scan.sensor_origin *= options.pcd_scale;
    load_info->voxel_m *= options.pcd_scale;
  }
  // A scan whose points lie, in median, farther from the sensor than any table-top scene (100x
  // the workspace) is in other units than metres: say so rather than find nothing.
  {
    std::vector<float> range;
    const std::size_t step = std::max<std::size_t>(1, scan.points.size() / 5000);
    for (std::size_t i = 0; i < scan.points.size(); i += step)
      if (scan.points[i].allFinite())
        range.push_back(static_cast<float>((scan.points[i].cast<double>() - scan.sensor_origin).norm()));
    if (!range.empty()) {
      std::nth_element(range.begin(), range.begin() + range.size() / 2, range.end());
      const double median = range[range.size() / 2];
      if (median > 100.0 * options.segmentation.max_range_m)
        throw InputError(scan_path + ": the points lie " + std::to_string(static_cast<long>(std::lround(median))) +
                         " m from the sensor in median: a scan in millimetres? (--scan-scale 0.001)");
    }
  }
  if (!scan.organized() && options.organize_single_view) {
    OrganizeResult o = organizeSingleView(scan);
    *organized_view = {
        {"organized", o.ok}, {"hidden_fraction", o.hidden_fraction}, {"merged_fraction", o.merged_fraction}};
    if (!o.ok) {
      (*organized_view)["reason"] = o.reason;
    } else {
      (*organized_view)["width"] = o.camera.width;
      (*organized_view)["height"] = o.camera.height;
      *camera = o.camera;
      *has_camera = true;
      return std::move(o.organized);
    }
  }
  *has_camera = scan.organized() && estimateIntrinsics(scan, camera);
  return scan;
}

// Points more than depth_m under the supporting plane inside its outline. A sensor above a table
// cannot see there (the table hides it), so a scan with many such points had its plane's up side,
// taken towards the sensor, wrong: its sensor pose is not the scan's.
std::size_t pointsUnderTheTable(const PointCloud& scan, const SceneSegmentation& seg, double depth_m) {
  const Eigen::Vector3d n = seg.plane.normal, e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  std::vector<Eigen::Vector2d> outline;
  for (const Eigen::Vector3d& p : seg.table_hull) outline.emplace_back(e1.dot(p), e2.dot(p));
  std::vector<Eigen::Vector2d> ccw;
  for (int i : convexHull2d(outline)) ccw.push_back(outline[i]);
  std::size_t under = 0;
  for (const Eigen::Vector3f& pf : scan.points) {
    if (!pf.allFinite()) continue;
    const Eigen::Vector3d p = pf.cast<double>();
    if (seg.plane.signedDistance(p) < -depth_m && insideConvexPolygon(ccw, Eigen::Vector2d(e1.dot(p), e2.dot(p)), 0.0))
      ++under;
  }
  return under;
}

// The occupancy region: the objects' boxes grown by the margin, within the table's region (its
// hull's box grown by the margin, from below the plane to the objects' top plus the margin):
// the hand moves there, and rays elsewhere are not traversed.
Eigen::AlignedBox3d occupancyRegion(const SceneSegmentation& seg, double margin_m) {
  Eigen::AlignedBox3d objects;
  objects.setEmpty();
  for (const auto& o : seg.objects) objects.extend(o.bbox);
  Eigen::AlignedBox3d region = dilate(objects, margin_m);
  if (seg.table_hull.size() >= 3) {
    Eigen::AlignedBox3d table;
    table.setEmpty();
    for (const auto& p : seg.table_hull) table.extend(p);
    table.extend(objects);
    region = region.intersection(dilate(table, margin_m));
  }
  return region;
}

}  // namespace

ScanFlowResult runScanFlow(const std::string& scan_path, const ScanFlowOptions& options, const std::string& out_dir) {
  options.validate();
  const auto t_start = Clock::now();
  auto progress = [&](const std::string& line) {
    if (options.on_progress) options.on_progress(line);
  };
  ScanFlowResult result;
  nlohmann::json& summary = result.summary;
  nlohmann::json timing;

  // Inputs first: nothing is written for a broken scan, hand or options.
  const HandModel hand = HandModel::load(options.hand, options.hand_load);
  {
    PlannerOptions contact;  // a soft contact model asked of a hand without pads fails here
    contact.friction = options.friction;
    contact.contact_model = options.contact_model;
    plannedTorsionalFriction_m(hand, contact);
  }
  CameraIntrinsics camera;
  bool has_camera = false;
  ScanLoadInfo load_info;
  nlohmann::json organized_view;
  const PointCloud scan = loadScanInput(scan_path, options, &camera, &has_camera, &load_info, &organized_view);
  auto t = Clock::now();
  timing["load_s"] = secondsBetween(t_start, t);
  progress("loaded " + std::to_string(scan.width) + "x" + std::to_string(scan.height) + " points");

  OutputGuard guard{fs::path(out_dir)};

  auto t0 = Clock::now();
  // Segmentation refuses scans with nothing usable (no finite point in the workspace): name the file.
  SceneSegmentation seg;
  try {
    seg = segmentScene(scan, options.segmentation);
  } catch (const InputError& e) {
    throw InputError(scan_path + ": " + e.what(), e.field());
  }
  t = Clock::now();
  timing["segment_s"] = secondsBetween(t0, t);
  progress("segmented: " + std::to_string(seg.objects.size()) + " object(s), " + std::to_string(seg.off_table.size()) +
           " off the table");

  summary["scan"] = scan_path;
  summary["hand"] = hand.name();
  summary["candidates"] = options.candidates;
  summary["seed"] = options.seed;
  summary["measure"] = measureName(options.measure);
  summary["friction"] = options.friction;
  summary["frame"] = "scan";
  summary["width"] = scan.width;
  summary["height"] = scan.height;
  summary["finite_points"] = seg.finite_points;
  if (!organized_view.is_null()) summary["organized_view"] = organized_view;
  if (load_info.downsampled())
    summary["downsampled"] = {{"points_in_file", load_info.points_in_file},
                              {"points_kept", load_info.points_kept},
                              {"factor", load_info.factor()},
                              {"voxel_m", load_info.voxel_m}};
  summary["sensor_origin"] = vec3ToJson(scan.sensor_origin);
  {
    // Where the sensor pose came from: the file's VIEWPOINT, --sensor-pose, or the resection of
    // an organized scan whose VIEWPOINT did not project its points onto their pixels.
    const Eigen::Quaterniond q = scan.sensor_orientation.normalized();
    const double s = q.w() < 0.0 ? -1.0 : 1.0;
    summary["sensor_pose"] = {
        {"source", options.X_WS ? "option" : (load_info.viewpoint_resected ? "resected" : "viewpoint")},
        {"origin", vec3ToJson(scan.sensor_origin)},
        {"orientation", {s * q.x(), s * q.y(), s * q.z(), s * q.w()}}};
    if (load_info.viewpoint_resected) summary["sensor_pose"]["rms_px"] = load_info.viewpoint_rms_px;
  }
  if (has_camera) summary["camera"] = {{"fx", camera.fx}, {"fy", camera.fy}, {"cx", camera.cx}, {"cy", camera.cy}};
  if (seg.plane_found) {
    summary["support_plane"] = planeToJson(seg.plane);
    summary["support_plane"]["inliers"] = seg.plane_inliers;
  } else
    summary["support_plane"] = nullptr;
  summary["objects"] = nlohmann::json::array();
  summary["off_table"] = nlohmann::json::array();
  for (const OffTableSegment& o : seg.off_table)
    summary["off_table"].push_back({{"points", o.indices.size()},
                                    {"bbox", boxJson(o.bbox)},
                                    {"centroid", vec3ToJson(o.centroid)},
                                    {"reason", o.reason}});

  auto finish = [&](int status, const std::string& reason) {
    result.exit_status = status;
    result.reason = reason;
    summary["status"] = status == 0 ? "ok" : "nothing found";
    if (!reason.empty()) summary["reason"] = reason;
    timing["total_s"] = secondsBetween(t_start, Clock::now());
    summary["timing"] = timing;
    const fs::path summary_path = fs::path(out_dir) / "summary.json";
    guard.willCreate(summary_path);
    writeFileAtomic(summary_path.string(), summary.dump(2) + "\n");
    guard.commit();
    return result;
  };
  if (!seg.plane_found) return finish(1, scan_path + ": no supporting plane found: " + seg.note);
  if (seg.objects.empty()) {
    std::string why = scan_path + ": no object found on the supporting plane: " + seg.note;
    const std::size_t under = pointsUnderTheTable(scan, seg, 0.02);
    if (under >= static_cast<std::size_t>(options.segmentation.min_object_points))
      why += "; " + std::to_string(under) +
             " points lie under it inside its outline, as if the sensor were below the table: is the sensor pose "
             "right (the PCD's VIEWPOINT; --sensor-pose gives it)?";
    return finish(1, why);
  }

  // The scene occupancy, once for all objects, over the table's region. Every measured ray, not
  // only the cropped workspace: a return beyond the workspace (the room behind the table) still
  // proves the space in front of it free, e.g. above the objects.
  t0 = Clock::now();
  SceneContext scene;
  scene.scan = &scan;
  scene.seg = &seg;
  scene.region = occupancyRegion(seg, options.occupancy_margin_m);
  if (scan.organized() && seg.cloud.points.size() == scan.points.size()) {
    scene.segment_of_pixel.assign(scan.points.size(), -1);
    for (const SegmentedObject& o : seg.objects)
      for (int i : o.indices) scene.segment_of_pixel[i] = o.id;
    for (std::size_t j = 0; j < seg.off_table.size(); ++j)
      for (int i : seg.off_table[j].indices) scene.segment_of_pixel[i] = static_cast<int>(seg.objects.size() + j);
  }
  scene.camera = camera;
  scene.has_camera = has_camera;
  scene.hand = &hand;
  scene.table_polygon = supportPolygon(seg.cloud, seg.plane_indices, seg.plane);
  scene.robot = options.robot;
  SceneOccupancyOptions occ_opt;
  occ_opt.resolution_m = options.occupancy_resolution_m;
  OccupancyMap occupancy(options.occupancy_resolution_m);  // its rays in parallel, within --threads
  objectArena(options.threads).execute([&] { occupancy = buildSceneOccupancy(scan, scene.region, occ_opt); });
  scene.occupancy = &occupancy;
  t = Clock::now();
  timing["occupancy_s"] = secondsBetween(t0, t);
  progress("occupancy map built");
  guard.willCreate(fs::path(out_dir) / "scene.bt");
  occupancy.writeBinary((fs::path(out_dir) / "scene.bt").string());  // octovis / RViz (scan frame)

  // The objects in parallel (each planner call shares the same thread budget through TBB's
  // work stealing); results are kept per object and written in object order.
  t0 = Clock::now();
  const std::size_t n_objects = seg.objects.size();
  std::vector<ObjectResult> objects(n_objects);
  auto plan_one = [&](std::size_t k) { objects[k] = planObject(seg.objects[k], scene, options); };
  if (options.threads == 1) {
    for (std::size_t k = 0; k < n_objects; ++k) plan_one(k);
  } else {
    objectArena(options.threads).execute([&] {
      tbb::parallel_for(std::size_t(0), n_objects, std::size_t(1), plan_one);
    });
  }
  t = Clock::now();
  timing["objects_s"] = secondsBetween(t0, t);

  double mesh_s = 0, completion_s = 0, planning_occupancy_s = 0, plan_s = 0;
  int objects_with_grasps = 0;
  std::vector<TriangleMesh> object_meshes;
  std::vector<RenderGrasp> best_grasps;
  t0 = Clock::now();
  for (std::size_t k = 0; k < n_objects; ++k) {
    ObjectResult& r = objects[k];
    mesh_s += r.mesh_s;
    completion_s += r.completion_s;
    planning_occupancy_s += r.planning_occupancy_s;
    plan_s += r.plan_s;
    if (!r.grasps_file.is_null()) object_meshes.push_back(r.model);
    if (r.has_grasp) {
      ++objects_with_grasps;
      best_grasps.push_back(std::move(r.best));
    }
  }
  // The picture is drawn beside the object files' writing (independent outputs; with one thread
  // after it).
  std::string picture_error;
  bool picture_written = false;
  auto picture = [&] {
    try {
      renderScenePng((fs::path(out_dir) / "scene.png").string(), seg.cloud, object_meshes, best_grasps);
      picture_written = true;
    } catch (const InputError& e) {
      picture_error = e.what();
    }
  };
  auto write_objects = [&] {
    for (std::size_t k = 0; k < n_objects; ++k) {
      ObjectResult& r = objects[k];
      if (options.write_meshes) writeObject(r, seg.objects[k].id, fs::path(out_dir), guard);
      summary["objects"].push_back(std::move(r.summary));
      progress("object " + std::to_string(seg.objects[k].id) + ": " +
               std::to_string(summary["objects"].back()["grasps"].size()) + " grasp(s)");
    }
  };
  if (options.write_picture) guard.willCreate(fs::path(out_dir) / "scene.png");
  if (!options.write_picture) {
    write_objects();
  } else if (options.threads == 1) {
    write_objects();
    picture();
  } else {
    objectArena(options.threads).execute([&] {
      tbb::task_group drawing;
      drawing.run(picture);
      try {
        write_objects();
      } catch (...) {
        drawing.wait();
        throw;
      }
      drawing.wait();
    });
  }
  if (picture_written) summary["picture"] = "scene.png";
  if (!picture_error.empty()) summary["picture_error"] = picture_error;
  const double write_s = secondsBetween(t0, Clock::now());
  // Per-stage sums over the objects (CPU-side; with objects in parallel they add up to more
  // than objects_s, the stage's wall time).
  timing["mesh_s"] = mesh_s;
  timing["completion_s"] = completion_s;
  timing["planning_occupancy_s"] = planning_occupancy_s;
  timing["plan_s"] = plan_s;
  timing["write_s"] = write_s;
  if (objects_with_grasps == 0)
    return finish(1, "no grasp found on any of the " + std::to_string(seg.objects.size()) + " object(s)");
  return finish(0, "");
}

}  // namespace raygrasp

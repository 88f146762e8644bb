// Completion quality on synthetic single views of YCB objects with known truth (issue 16): for
// each object and view, in the same run: unchecked hypotheses (`unchecked`: no table, support or
// depth checks, the stitched model partial + mirror + seam strip + hole fills, completed contacts
// ranked like seen ones), the scan flow's defaults (`default`: checked hypotheses, stitched
// model, completed contacts weighted), the alpha wrap (`wrap`: the defaults with the
// alpha-wrapped model), the turn refinement (`turned`: the defaults with the symmetry plane
// also turned where the free-space evidence favours it), and the robust ranking (`robust`: the
// defaults with two-finger grasps ranked by their margin with each friction cone shrunk by the
// model's normal variation under the pad, grasp_ranking.hpp), and the defaults without the
// support-gap ranking key (`nogap`), and the defaults without the plane's overlap refinement
// (`unrefined`).
//
// Counters per object and model:
//   completed_med_mm, completed_p95_mm  distance of the completed-only surface (triangles flagged
//                                       completed, 4,000 area-weighted samples) to the true mesh;
//                                       without a surviving plane, the support prism's (completed 0)
//   completed_cm2                       its area (0 when neither a plane nor the prism gave one)
//   {mirror,seam,fill}_{pct,med_mm,p95_mm}  the stitched model: the same samples by the part they
//                                       fall on (the mirrored copy, the seam strip along the
//                                       silhouette, the hole fills), its share of the completed
//                                       area and its distances (parts without samples: none)
//   grasp_max_mm                        the best grasp's farthest contact from the true mesh
//   grasp_holds                         1: contacts within 3 mm and, for two fingers, antipodal on
//                                       the true normals (force-closure on them otherwise)
//   grasp_completed                     contacts of the best grasp on completed surface
//   grasps, grasps_holding              the object's grasps (up to the flow's 10), and how many of
//                                       them hold (ranking or generation: is any of them good?)
//   margin_deg, true_margin_deg         two fingers: the best grasp's antipodal margin (friction
//                                       cone half-angle minus the larger angle between the
//                                       closing line and a contact normal) on the model's
//                                       normals and on the true mesh's
//   completion_ms                       completeBySymmetry wall time (one thread)
//
// Objects: every .obj in $RAYGRASP_OBJECTS_DIR, default ../shared/datasets/objects beside the
// repository (the 8 shared YCB objects), else the bundled datasets/objects. Views: azimuth 30,
// 150 and 270 deg, or those of $RAYGRASP_BENCH_AZIMUTHS (comma-separated degrees; the benchmark's
// name ends in `az<deg>`), elevation 35 deg, 0.6 m, a table, no
// noise; the scan flow's defaults (parallel jaw, 100 candidates, seed 1, 2 threads). The true surface of a mesh made of
// overlapping closed parts (V-HACD) leaves out the faces inside another part.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <optional>
#include <random>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/perception/segmentation.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"
#include "raygrasp/pipelines/scan_flow.hpp"
#include "raygrasp/reconstruction/completion.hpp"
#include "raygrasp/reconstruction/partial_mesh.hpp"
#include "raygrasp/reconstruction/scene_occupancy.hpp"
#include "raygrasp/reconstruction/surface_fit.hpp"
#include "triangle_distance.hpp"

using namespace raygrasp;
namespace fs = std::filesystem;

namespace {

using raygrasp::test::closestOnTriangle;

// Brute-force closest point on a mesh, with the face normal there.
double closest(const TriangleMesh& m, const Eigen::Vector3d& p, Eigen::Vector3d* normal = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const double d = (closestOnTriangle(p, a, b, c) - p).squaredNorm();
    if (d < best) {
      best = d;
      if (normal) *normal = (b - a).cross(c - a).normalized();
    }
  }
  return std::sqrt(best);
}

// The outer surface of a union of closed parts: drops faces whose centroid lies strictly inside
// another closed, convex connected component (V-HACD pieces). Open components (UV seams of the
// textured YCB meshes) are never occluders.
TriangleMesh outerSurface(const TriangleMesh& m) {
  const int nv = static_cast<int>(m.vertices.size());
  std::vector<int> parent(nv);
  for (int i = 0; i < nv; ++i) parent[i] = i;
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : m.triangles) {
    parent[find(t[0])] = find(t[1]);
    parent[find(t[1])] = find(t[2]);
  }
  std::map<int, TriangleMesh> parts;
  std::map<int, std::vector<int>> faces_of;
  for (std::size_t f = 0; f < m.triangles.size(); ++f) faces_of[find(m.triangles[f][0])].push_back(static_cast<int>(f));
  if (faces_of.size() < 2) return m;
  std::vector<std::pair<int, std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>>> convex;  // root, planes
  for (const auto& [root, faces] : faces_of) {
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> planes;
    TriangleMesh indexed;
    indexed.vertices = m.vertices;
    for (int f : faces) indexed.triangles.push_back(m.triangles[f]);
    if (!computeMassProperties(indexed).closed) continue;
    for (int f : faces) {
      const auto& t = m.triangles[f];
      const Eigen::Vector3d n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
      if (n.norm() > 1e-15) planes.emplace_back(m.vertices[t[0]], n.normalized());
    }
    convex.emplace_back(root, std::move(planes));
  }
  TriangleMesh out;
  out.vertices = m.vertices;
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    const auto& t = m.triangles[f];
    const Eigen::Vector3d c = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0;
    const int own = find(t[0]);
    bool hidden = false;
    for (const auto& [root, planes] : convex) {
      if (root == own) continue;
      bool inside = true;
      for (const auto& [p0, n] : planes)
        if ((c - p0).dot(n) > -1e-5) {
          inside = false;
          break;
        }
      if (inside) {
        hidden = true;
        break;
      }
    }
    if (!hidden) out.triangles.push_back(t);
  }
  return out;
}

fs::path objectsDir() {
  if (const char* env = std::getenv("RAYGRASP_OBJECTS_DIR")) return env;
  const fs::path shared = fs::path(RAYGRASP_DATA_DIR) / ".." / ".." / "shared" / "datasets" / "objects";
  if (fs::is_directory(shared)) return shared;
  return fs::path(RAYGRASP_DATA_DIR) / "objects";
}

struct View {
  SyntheticScan scan;
  TriangleMesh truth_S;  // outer surface, scan frame
  std::string pcd;
};

// The rendered views, their PCD files removed when the benchmark ends.
struct ViewCache {
  std::map<std::string, View> views;
  ~ViewCache() {
    std::error_code ec;
    for (const auto& [key, v] : views) fs::remove(v.pcd, ec);
  }
};

const View& viewOf(const fs::path& mesh_path, int azimuth_deg) {
  static ViewCache views;
  std::map<std::string, View>& cache = views.views;
  const std::string key = mesh_path.string() + "@" + std::to_string(azimuth_deg);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  View v;
  SyntheticView sv;
  sv.azimuth_rad = azimuth_deg * M_PI / 180;
  sv.elevation_rad = 35 * M_PI / 180;
  sv.distance_m = 0.6;
  SyntheticScanOptions so;
  so.table = true;
  const TriangleMesh mesh_O = loadMesh(mesh_path.string());
  v.scan = renderSyntheticScan(mesh_O, sv, so);
  v.truth_S = outerSurface(mesh_O);
  for (auto& p : v.truth_S.vertices) p = v.scan.X_SO * p;
  v.pcd = (fs::temp_directory_path() / ("rg_bench_completion_" + std::to_string(::getpid()) + "_" +
                                        mesh_path.stem().string() + "_" + std::to_string(azimuth_deg) + ".pcd"))
              .string();
  writePcd(v.pcd, v.scan.cloud);
  return cache.emplace(key, std::move(v)).first->second;
}

// Whether a grasp of the flow's JSON holds on the true surface: its contacts within 3 mm of it
// and, for two fingers, antipodal on the true normals (force-closure on them otherwise).
struct GraspVerdict {
  bool holds = false, two_fingers = false;
  double worst_m = 0, true_margin_rad = 0;
  int on_completed = 0;
};

GraspVerdict judgeOnTruth(const nlohmann::json& grasp, const TriangleMesh& truth) {
  GraspVerdict out;
  Grasp g;
  g.friction = grasp["friction"].get<double>();
  for (const auto& ct : grasp["contacts"]) {
    Contact cc;
    cc.position = Eigen::Vector3d(ct["position"][0].get<double>(), ct["position"][1].get<double>(),
                                  ct["position"][2].get<double>());
    out.worst_m = std::max(out.worst_m, closest(truth, cc.position, &cc.normal));
    out.on_completed += ct.value("completed", false) ? 1 : 0;
    g.contacts.push_back(cc);
  }
  if (grasp.contains("torque_origin"))
    for (int k = 0; k < 3; ++k) g.torque_origin[k] = grasp["torque_origin"][k].get<double>();
  if (grasp.contains("torque_scale")) g.torque_scale = grasp["torque_scale"].get<double>();
  out.holds = out.worst_m <= 0.003;
  if (g.contacts.size() == 2) {
    out.two_fingers = true;
    const Eigen::Vector3d line = (g.contacts[1].position - g.contacts[0].position).normalized();
    const double cone = std::atan(g.friction);
    out.true_margin_rad = cone - std::max(std::acos(std::clamp(line.dot(-g.contacts[0].normal), -1.0, 1.0)),
                                          std::acos(std::clamp((-line).dot(-g.contacts[1].normal), -1.0, 1.0)));
    out.holds = out.holds && out.true_margin_rad > 0;
  } else {
    out.holds = out.holds && evaluateQuality(g, Measure::Q1).force_closure;
  }
  return out;
}

// RAYGRASP_BENCH_DUMP=1: every grasp of a view on stderr (RAYGRASP_BENCH_ALL=1: all of them, not
// only the flow's best 10), one line each: whether it holds, its ranking flags (contradicted,
// occluded, support gap, unsupported), its antipodal margin, its width and quality, the depth of
// its closing segment's middle behind the seen surface along the sensor ray, and per
// contact the local fit of the seen and mirrored points under the pad (offset of the contact
// from it, rms, points) and its depth behind the seen surface along the sensor ray; seen (S) or
// completed (C), the distance to the true mesh, the distance to the nearest
// seen vertex and to the nearest seen or mirrored point (`sup`), the horizontal distance within
// the symmetry plane from the plane's point (`lever`: the arm of a turn of the plane), the §7
// robustness, the angle between the model's and the true normal, and the largest angle between
// that true normal and the true faces facing the same way within the pad's 5 mm (a crease or an
// edge under the pad).
// The scan's evidence under a contact, as the scan flow's ranking takes it.
struct DumpEvidence {
  const PointSurface* points;  // the completion's seen and mirrored points
  const RayCaster* seen;       // the partial mesh
  Eigen::Vector3d sensor;
  double pad_radius_m;  // the hand's pad contact radius (its pad radius without one)
};

void dumpGrasp(const std::string& name, int index, const nlohmann::json& grasp, const GraspVerdict& verdict,
               const TriangleMesh& truth, const TriangleMesh& partial, const std::vector<Eigen::Vector3d>& support,
               const Eigen::Vector3d& plane_point, const Eigen::Vector3d& plane_normal, const Eigen::Vector3d& up,
               const DumpEvidence& evidence) {
  const auto vec = [](const nlohmann::json& j) {
    return Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  };
  // A point's depth behind the seen surface along its sensor ray, in mm (negative: in front of
  // it); none when the ray misses the seen surface.
  const auto behindSeen_mm = [&](const Eigen::Vector3d& q) -> std::optional<double> {
    RayHit hit;
    if (!evidence.seen->firstHit(evidence.sensor, (q - evidence.sensor).normalized(), &hit)) return std::nullopt;
    return 1e3 * ((q - evidence.sensor).norm() - hit.t);
  };
  std::fprintf(stderr, "%s g%d holds %d contradicted %d occluded %d gap %.2f unsupported %d margin %.1f true %.1f deg",
               name.c_str(), index, verdict.holds ? 1 : 0, grasp.value("contradicted_normals", -1),
               grasp.value("occluded_contacts", -1), 1e3 * grasp.value("support_gap_m", -1.0),
               grasp.value("unsupported_contacts", -1), grasp.value("antipodal_margin_rad", 0.0) * 180 / M_PI,
               verdict.true_margin_rad * 180 / M_PI);
  if (grasp["contacts"].size() == 2) {
    const Eigen::Vector3d p0 = vec(grasp["contacts"][0]["position"]), p1 = vec(grasp["contacts"][1]["position"]);
    std::fprintf(stderr, " width %.2f mm score %.4f", 1e3 * (p0 - p1).norm(),
                 grasp.contains("quality") ? grasp["quality"].value("value", 0.0) : 0.0);
    // The closing segment's middle behind the seen surface along its sensor ray (negative: in
    // front of it, where the sensor saw past: no material between the pads there).
    std::fprintf(stderr, " midbehind %.2f", behindSeen_mm(0.5 * (p0 + p1)).value_or(-1000.0));
  }
  for (const auto& ct : grasp["contacts"]) {
    const Eigen::Vector3d p = vec(ct["position"]), n_model = vec(ct["normal"]).normalized();
    Eigen::Vector3d n_true;
    const double d = closest(truth, p, &n_true);
    double seen = std::numeric_limits<double>::infinity(), sup = seen;
    for (const auto& q : partial.vertices) seen = std::min(seen, (q - p).norm());
    for (const auto& q : support) sup = std::min(sup, (q - p).norm());
    const Eigen::Vector3d rel = p - plane_point;
    const double lever = (rel - rel.dot(up) * up - rel.dot(plane_normal) * plane_normal).norm();
    double spread = 0;
    for (const auto& t : truth.triangles) {
      const Eigen::Vector3d &a = truth.vertices[t[0]], &b = truth.vertices[t[1]], &c = truth.vertices[t[2]];
      const Eigen::Vector3d n = (b - a).cross(c - a);
      if (n.norm() < 1e-15 || n.dot(n_true) <= 0 || (closestOnTriangle(p, a, b, c) - p).norm() > 0.005) continue;
      spread = std::max(spread, std::acos(std::clamp(n.normalized().dot(n_true), -1.0, 1.0)));
    }
    // The closing line's angle to the nearest true face's inward normal, and to the best-aligned
    // true face within 1 mm (a pad pressing at a crease may press either face).
    double line_nearest = 0, line_best = M_PI;
    if (grasp["contacts"].size() == 2) {
      const Eigen::Vector3d p0 = vec(grasp["contacts"][0]["position"]), p1 = vec(grasp["contacts"][1]["position"]);
      const Eigen::Vector3d into = (&ct == &grasp["contacts"][0] ? 1.0 : -1.0) * (p1 - p0).normalized();
      line_nearest = std::acos(std::clamp(into.dot(-n_true), -1.0, 1.0));
      for (const auto& t : truth.triangles) {
        const Eigen::Vector3d &a = truth.vertices[t[0]], &b = truth.vertices[t[1]], &c = truth.vertices[t[2]];
        const Eigen::Vector3d n = (b - a).cross(c - a);
        if (n.norm() < 1e-15 || (closestOnTriangle(p, a, b, c) - p).norm() > d + 0.001) continue;
        line_best = std::min(line_best, std::acos(std::clamp(into.dot(-n.normalized()), -1.0, 1.0)));
      }
    }
    // What the ranking sees under the pad (scan_flow.cpp's measured normals): the quadric of the
    // seen and mirrored points within the pad's contact radius, and the contact's depth behind
    // the seen surface along its sensor ray (negative: in front of it; none: the ray misses it).
    const LocalSurfaceFit f = evidence.points->fit(p, n_model, evidence.pad_radius_m);
    if (f.valid)
      std::fprintf(stderr, " | fit off %.2f mm rms %.2f mm n %d", 1e3 * f.offset_m, 1e3 * f.rms_m, f.points);
    else
      std::fprintf(stderr, " | no fit n %d", f.points);
    if (const std::optional<double> behind = behindSeen_mm(p))
      std::fprintf(stderr, ", behind seen %.2f mm", *behind);
    else
      std::fprintf(stderr, ", behind seen none");
    std::fprintf(stderr,
                 " | %c %.2f mm, seen %.1f mm, sup %.1f mm, lever %.1f mm, rob %.2f, normal %.1f deg, true spread %.1f "
                 "deg, line to "
                 "true normal "
                 "%.1f (best within 1 mm %.1f) deg",
                 ct.value("completed", false) ? 'C' : 'S', 1e3 * d, 1e3 * seen, 1e3 * sup, 1e3 * lever,
                 ct.value("robustness", -1.0), std::acos(std::clamp(n_model.dot(n_true), -1.0, 1.0)) * 180 / M_PI,
                 spread * 180 / M_PI, line_nearest * 180 / M_PI, line_best * 180 / M_PI);
  }
  std::fprintf(stderr, "\n");
}

enum class Variant {
  Unchecked,  // stitched model, no table/depth checks on the hypotheses, completed contacts count fully
  Default,    // the scan flow's defaults: checked hypotheses, stitched model, completed contacts weighted
  Wrap,       // the defaults with the alpha-wrapped model
  Turned,     // the defaults with the plane's turn refinement (CompletionOptions::turn_refinement_steps 4)
  Robust,     // the defaults with two-finger grasps ranked by robustAntipodalMargin (ScanFlowOptions::patch_radius_m)
  NoGap,      // the defaults without the support-gap ranking key (ScanFlowOptions::rank_by_support_gap false)
  Unrefined,  // the defaults without the plane's overlap refinement (CompletionOptions::overlap_refinement false)
};

void BM_Completion(benchmark::State& state, const fs::path& mesh_path, int azimuth_deg, Variant variant) {
  const View& v = viewOf(mesh_path, azimuth_deg);
  ScanFlowOptions flow;
  flow.threads = 2;
  flow.write_picture = false;
  if (std::getenv("RAYGRASP_BENCH_ALL")) flow.max_grasps_per_object = 1000;
  if (variant == Variant::Robust) flow.patch_radius_m = -1;  // the pad's contact radius
  if (variant == Variant::NoGap) flow.rank_by_support_gap = false;
  flow.completion_options.model = variant == Variant::Wrap ? CompletionModel::AlphaWrap : CompletionModel::Stitched;
  if (variant == Variant::Turned) flow.completion_options.turn_refinement_steps = 4;
  if (variant == Variant::Unrefined) flow.completion_options.overlap_refinement = false;
  if (variant == Variant::Unchecked) {
    flow.completed_contact_weight = 1.0;
    flow.completion_options.max_below_table_fraction = 1.0;
    flow.completion_options.max_off_table_fraction = 1.0;
    flow.completion_options.max_behind_ratio = 1e9;
  }
  for (auto _ : state) {
    // The flow's completion, stage by stage (same evidence as runScanFlow).
    const SceneSegmentation seg = segmentScene(v.scan.cloud, flow.segmentation);
    if (seg.objects.empty()) {
      state.SkipWithError("no object segmented");
      return;
    }
    const SegmentedObject& obj = seg.objects[0];
    const TriangleMesh partial = buildPartialMesh(obj.cloud, flow.meshing);
    Eigen::AlignedBox3d region = obj.bbox;
    region.min().array() -= flow.occupancy_margin_m;
    region.max().array() += flow.occupancy_margin_m;
    SceneOccupancyOptions oo;
    oo.resolution_m = flow.occupancy_resolution_m;
    const OccupancyMap occ = buildSceneOccupancy(v.scan.cloud, region, oo);
    std::vector<Eigen::Vector3f> pts;
    for (int i : obj.indices) pts.push_back(seg.cloud.points[i]);
    CompletionEvidence ev;
    ev.scan = &seg.cloud;
    ev.has_camera = true;  // the synthetic camera (CameraIntrinsics defaults)
    ev.occupancy = &occ;
    ev.table_polygon = supportPolygon(seg.cloud, seg.plane_indices, seg.plane);
    const auto t0 = std::chrono::steady_clock::now();
    // The flow builds the support prism when no hypothesis survives (ScanFlowOptions::fallbacks).
    CompletionOptions copt = flow.completion_options;
    copt.support_prism = copt.support_prism || flow.fallbacks;
    const CompletionResult c = completeBySymmetry(partial, pts, seg.plane, v.scan.cloud.sensor_origin, ev, copt);
    state.counters["completion_ms"] =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

    // Completed-only surface against the truth.
    std::vector<double> cum;
    std::vector<int> tri;
    double area = 0;
    for (std::size_t t = 0; t < c.mesh.triangles.size(); ++t) {
      if (!c.completed_triangles[t]) continue;
      const auto& f = c.mesh.triangles[t];
      area +=
          0.5 *
          (c.mesh.vertices[f[1]] - c.mesh.vertices[f[0]]).cross(c.mesh.vertices[f[2]] - c.mesh.vertices[f[0]]).norm();
      cum.push_back(area);
      tri.push_back(static_cast<int>(t));
    }
    state.counters["completed_cm2"] = area * 1e4;
    state.counters["completed"] = c.completed ? 1 : 0;
    if (area > 0) {
      std::mt19937_64 rng(7);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      std::vector<double> d;
      // The stitched model's completed parts: the mirrored copy [np, 2 np), then seam quads and
      // hole fills (a fill's fan has its centre beyond both copies' vertices, index >= 2 nv).
      const int np = static_cast<int>(partial.triangles.size());
      const int nv = static_cast<int>(partial.vertices.size());
      const bool stitched = c.model == CompletionModel::Stitched;
      std::vector<double> by_part[3];  // mirror, seam, fill
      for (int s = 0; s < 4000; ++s) {
        const std::size_t k = std::lower_bound(cum.begin(), cum.end(), u(rng) * area) - cum.begin();
        const int t = tri[std::min(k, tri.size() - 1)];
        const auto& f = c.mesh.triangles[t];
        double a = u(rng), b = u(rng);
        if (a + b > 1) a = 1 - a, b = 1 - b;
        const Eigen::Vector3d p = c.mesh.vertices[f[0]] + a * (c.mesh.vertices[f[1]] - c.mesh.vertices[f[0]]) +
                                  b * (c.mesh.vertices[f[2]] - c.mesh.vertices[f[0]]);
        d.push_back(closest(v.truth_S, p));
        if (stitched && t >= np)
          by_part[t < 2 * np ? 0 : std::max({f[0], f[1], f[2]}) >= 2 * nv ? 2 : 1].push_back(d.back());
      }
      static const char* kPart[3] = {"mirror", "seam", "fill"};
      for (int q = 0; q < 3; ++q) {
        std::vector<double>& e = by_part[q];
        if (e.empty()) continue;
        std::sort(e.begin(), e.end());
        state.counters[std::string(kPart[q]) + "_pct"] = 100.0 * static_cast<double>(e.size()) / 4000.0;
        state.counters[std::string(kPart[q]) + "_med_mm"] = 1e3 * e[e.size() / 2];
        state.counters[std::string(kPart[q]) + "_p95_mm"] = 1e3 * e[e.size() * 95 / 100];
      }
      std::sort(d.begin(), d.end());
      state.counters["completed_med_mm"] = 1e3 * d[d.size() / 2];
      state.counters["completed_p95_mm"] = 1e3 * d[d.size() * 95 / 100];
    }

    // The whole flow's best grasp against the truth.
    const fs::path out = fs::temp_directory_path() / ("rg_bench_completion_out_" + std::to_string(::getpid()));
    const ScanFlowResult r = runScanFlow(v.pcd, flow, out.string());
    fs::remove_all(out);
    const nlohmann::json& objs = r.summary["objects"];
    state.counters["grasp_holds"] = 0;
    if (objs.empty() || objs[0]["grasps"].empty()) continue;
    const nlohmann::json& grasps = objs[0]["grasps"];
    state.counters["grasps"] = static_cast<double>(grasps.size());
    int holding = 0;
    std::optional<PointSurface> fit_points;
    std::optional<RayCaster> seen_caster;
    std::optional<DumpEvidence> evidence;
    if (std::getenv("RAYGRASP_BENCH_DUMP")) {
      fit_points.emplace(c.points.empty() ? c.mesh.vertices : c.points);
      seen_caster.emplace(partial);
      const HandModel hand = HandModel::load(flow.hand);
      evidence = DumpEvidence{&*fit_points, &*seen_caster, v.scan.cloud.sensor_origin.cast<double>(),
                              hand.padContactRadius_m() > 0 ? hand.padContactRadius_m() : hand.padRadius_m()};
    }
    for (std::size_t gi = 0; gi < grasps.size(); ++gi) {
      const GraspVerdict verdict = judgeOnTruth(grasps[gi], v.truth_S);
      holding += verdict.holds ? 1 : 0;
      if (std::getenv("RAYGRASP_BENCH_DUMP"))
        dumpGrasp(mesh_path.stem().string() + " az" + std::to_string(azimuth_deg), static_cast<int>(gi), grasps[gi],
                  verdict, v.truth_S, partial, c.points, c.plane_point, c.plane_normal, seg.plane.normal, *evidence);
      if (std::getenv("RAYGRASP_BENCH_DUMP") && grasps[gi].contains("triangles")) {
        std::fprintf(stderr, "   parts:");
        for (const auto& t : grasps[gi]["triangles"]) {
          const int tt = t.get<int>();
          const int np = static_cast<int>(partial.triangles.size());
          double edge = 0;
          if (tt >= 0 && tt < static_cast<int>(c.mesh.triangles.size()))
            for (int e = 0; e < 3; ++e)
              edge = std::max(
                  edge, (c.mesh.vertices[c.mesh.triangles[tt][e]] - c.mesh.vertices[c.mesh.triangles[tt][(e + 1) % 3]])
                            .norm());
          std::fprintf(stderr, " %s/%.1f", tt < np ? "seen" : tt < 2 * np ? "mirror" : "seam/fill", 1e3 * edge);
        }
        std::fprintf(stderr, " (model %zu tris)\n", c.mesh.triangles.size());
      }
      if (gi != 0) continue;
      state.counters["grasp_max_mm"] = 1e3 * verdict.worst_m;
      state.counters["grasp_holds"] = verdict.holds ? 1 : 0;
      state.counters["grasp_completed"] = verdict.on_completed;
      if (verdict.two_fingers) {
        state.counters["true_margin_deg"] = verdict.true_margin_rad * 180 / M_PI;
        if (grasps[gi].contains("antipodal_margin_rad"))
          state.counters["margin_deg"] = grasps[gi]["antipodal_margin_rad"].get<double>() * 180 / M_PI;
      }
    }
    state.counters["grasps_holding"] = holding;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<fs::path> meshes;
  for (const auto& e : fs::directory_iterator(objectsDir()))
    if (e.path().extension() == ".obj") meshes.push_back(e.path());
  std::sort(meshes.begin(), meshes.end());
  // RAYGRASP_BENCH_AZIMUTHS: other views (comma-separated degrees), a held-out set.
  std::vector<int> azimuths = {30, 150, 270};
  if (const char* env = std::getenv("RAYGRASP_BENCH_AZIMUTHS")) {
    azimuths.clear();
    for (const char* p = env; *p;) {
      char* end = nullptr;
      const long az = std::strtol(p, &end, 10);
      if (end == p) {
        std::fprintf(stderr, "RAYGRASP_BENCH_AZIMUTHS: expected comma-separated degrees, found '%s'\n", env);
        return 2;
      }
      azimuths.push_back(static_cast<int>(az));
      p = *end == ',' ? end + 1 : end;
    }
  }
  for (const fs::path& m : meshes) {
    const std::string name = m.stem().string();
    for (int az : azimuths)
      for (const auto& [label, variant] :
           {std::make_pair("unchecked", Variant::Unchecked), std::make_pair("default", Variant::Default),
            std::make_pair("wrap", Variant::Wrap), std::make_pair("turned", Variant::Turned),
            std::make_pair("robust", Variant::Robust), std::make_pair("nogap", Variant::NoGap),
            std::make_pair("unrefined", Variant::Unrefined)})
        benchmark::RegisterBenchmark(("BM_Completion/" + name + "/" + label + "/az" + std::to_string(az)).c_str(),
                                     BM_Completion, m, az, variant)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime()
            ->Iterations(1);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

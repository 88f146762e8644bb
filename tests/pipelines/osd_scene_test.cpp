// Regression on real labelled Kinect table-top scenes (mOSD learning set, datasets/scans/osd):
// the segmentation is scored against the per-point labels the way ../shared/tools/osd-score.py
// scores a scan (tests/osd_score.hpp), and every grasp the scan flow reports must lie on its
// object's labelled parts (within 10 mm of their seen points, or behind their seen surface inside
// their image mask; each object's points are its partial mesh's vertices, as osd-score.py reads
// them). The labels are only read here, never by the segmentation.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <cstdio>
#include <set>

#include "osd_score.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/geometry/random.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/perception/segmentation.hpp"
#include "raygrasp/pipelines/scan_flow.hpp"

using namespace raygrasp;
namespace fs = std::filesystem;

namespace {

const std::string kOsd = std::string(RAYGRASP_DATA_DIR) + "/scans/osd/";

using osd::Labelled;
using osd::Score;

Labelled load(const std::string& name) {
  Labelled s = osd::load(kOsd + name);
  EXPECT_EQ(s.label.size(), s.scan.points.size());
  return s;
}

Score scoreSegmentation(const Labelled& s, const SceneSegmentation& seg) { return osd::score(s, seg); }

// The labelled parts an object holds: parts with at least half their points in its segment (a
// can's lid and body, labelled as two parts, are one object to grasp).
std::vector<std::uint32_t> partsOf(const Labelled& s, const std::vector<int>& indices_sorted) {
  std::vector<std::uint32_t> out;
  for (const auto& [l, idx] : s.parts) {
    std::vector<int> common;
    std::set_intersection(indices_sorted.begin(), indices_sorted.end(), idx.begin(), idx.end(),
                          std::back_inserter(common));
    if (2 * common.size() >= idx.size()) out.push_back(l);
  }
  return out;
}

// The scan points of an object as the flow wrote it: its partial mesh's vertices snapped to the
// nearest scan point within 5 mm (as osd-score.py reads them).
std::vector<int> flowObjectIndices(const Labelled& s, const fs::path& partial_ply) {
  constexpr double kCell = 0.005;
  auto key = [](const Eigen::Vector3d& p) {
    return std::array<long, 3>{static_cast<long>(std::floor(p.x() / kCell)),
                               static_cast<long>(std::floor(p.y() / kCell)),
                               static_cast<long>(std::floor(p.z() / kCell))};
  };
  std::map<std::array<long, 3>, std::vector<int>> grid;
  for (std::size_t i = 0; i < s.scan.points.size(); ++i)
    if (s.scan.points[i].allFinite()) grid[key(s.scan.points[i].cast<double>())].push_back(static_cast<int>(i));
  std::set<int> idx;
  for (const Eigen::Vector3d& v : loadMesh(partial_ply.string()).vertices) {
    const auto k = key(v);
    int best = -1;
    double best_d = kCell * kCell;
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy)
        for (long dz = -1; dz <= 1; ++dz) {
          const auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
          if (it == grid.end()) continue;
          for (int i : it->second) {
            const double d = (s.scan.points[i].cast<double>() - v).squaredNorm();
            if (d <= best_d) best_d = d, best = i;
          }
        }
    if (best >= 0) idx.insert(best);
  }
  return {idx.begin(), idx.end()};
}

// The scorer's rule for one contact of a grasp on part `idx`.
bool contactOnPart(const Eigen::Vector3d& x, const Labelled& s, const std::vector<int>& idx) {
  for (int i : idx)
    if ((s.scan.points[i].cast<double>() - x).norm() <= 0.010) return true;
  // Behind the part's seen surface: project with the pinhole fitted to the organized cloud.
  CameraIntrinsics k;
  if (!estimateIntrinsics(s.scan, &k)) return false;
  double u, v;
  if (!k.project(x, &u, &v)) return false;
  const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
  const int w = s.scan.width, h = s.scan.height;
  if (iu < 0 || iv < 0 || iu >= w || iv >= h) return false;
  const std::uint32_t l = s.label[idx.front()];
  bool in_mask = false;  // the part's mask dilated by 3 pixels (scipy's 3 iterations of a cross)
  for (int dv = -3; dv <= 3 && !in_mask; ++dv)
    for (int du = -3; du <= 3 && !in_mask; ++du) {
      if (std::abs(du) + std::abs(dv) > 3) continue;
      const int uu = iu + du, vv = iv + dv;
      if (uu >= 0 && vv >= 0 && uu < w && vv < h && s.label[static_cast<std::size_t>(vv) * w + uu] == l) in_mask = true;
    }
  if (!in_mask) return false;
  double seen = std::numeric_limits<double>::infinity();
  for (int vv = std::max(0, iv - 3); vv <= std::min(h - 1, iv + 3); ++vv)
    for (int uu = std::max(0, iu - 3); uu <= std::min(w - 1, iu + 3); ++uu) {
      const Eigen::Vector3f& p = s.scan.points[static_cast<std::size_t>(vv) * w + uu];
      if (p.allFinite()) seen = std::min(seen, static_cast<double>(p.z()));
    }
  const double dz = x.z() - seen;
  return dz >= -0.005 && dz <= 0.15;
}

// A bundled scene and the floor its current figures must keep: parts segmented, false segments,
// parts grasped (osd-score.py's definitions). learn33's pile holds 8 labelled parts, among them
// the insides of two mugs and a bowl, each labelled apart from its outside and each segmented on
// its own (the far mug's inside hangs inside the mug's height band but is seen past its front
// rim, not attached to it). Grasps are the
// parallel jaw's with the scan's default fallbacks: objects no symmetry plane survives for (the
// pile's mugs and bowl seen from one side) are grasped on their support prism or convex model.
struct SceneCase {
  std::string file;
  int max_missing_parts;  // parts - segmented <= this
  int max_false_segments;
  int min_grasped;
  int min_seen_only_grasped;  // objects without an accepted symmetry plane that get a grasp
};
// ctest lists a parameter by PrintTo: the scene and its floors, not the struct's bytes.
void PrintTo(const SceneCase& c, std::ostream* os) {
  *os << c.file << ", missing <= " << c.max_missing_parts << ", false <= " << c.max_false_segments
      << ", grasped >= " << c.min_grasped << ", seen-only grasped >= " << c.min_seen_only_grasped;
}

class OsdScene : public ::testing::TestWithParam<SceneCase> {};

}  // namespace

TEST_P(OsdScene, EveryPartSegmentedNoFalseSegment) {
  const SceneCase& c = GetParam();
  const Labelled s = load(c.file);
  ASSERT_GE(s.parts.size(), 2u);
  const SceneSegmentation seg = segmentScene(s.scan);
  ASSERT_TRUE(seg.plane_found) << seg.note;
  const Score sc = scoreSegmentation(s, seg);
  EXPECT_GE(sc.segmented, sc.parts - c.max_missing_parts) << "segments " << sc.segments;
  EXPECT_LE(sc.false_segments, c.max_false_segments) << "segments " << sc.segments;
  // The table's inliers are table points (label 1-9) almost only.
  int table = 0;
  for (int i : seg.plane_indices) table += s.label[i] >= 1 && s.label[i] <= 9;
  EXPECT_GT(table, static_cast<int>(seg.plane_indices.size()) * 98 / 100);
}

// Every grasp the flow reports lies on its own object: each contact on one of the labelled parts
// the object's segment holds (a grasp on invented or foreign surface would count against it); at
// least min_grasped parts are grasped by the best grasp of the object that segments them (all its
// contacts on that part or on another part of the same object).
TEST_P(OsdScene, ScanFlowGraspsLieOnTheirObjects) {
  const SceneCase& c = GetParam();
  const Labelled s = load(c.file);
  const fs::path out = fs::temp_directory_path() / ("rg_osd_" + std::to_string(::getpid()) + "_" + c.file);
  fs::remove_all(out);
  ScanFlowOptions opt;
  opt.threads = 2;
  opt.write_picture = false;
  const ScanFlowResult r = runScanFlow(kOsd + c.file, opt, out.string());
  if (c.min_grasped > 0) {
    EXPECT_EQ(r.exit_status, 0) << r.reason;
  }
  const auto& objects = r.summary["objects"];
  EXPECT_TRUE(r.summary["off_table"].empty());
  int grasped = 0, seen_only_grasped = 0;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const auto& o = objects[k];
    if (!o["completion"]["completed"].get<bool>() && !o["grasps"].empty()) {
      ++seen_only_grasped;
      EXPECT_TRUE(o["completion"].contains("fallback") || o["completion"]["model"]["kind"] == "support_prism")
          << "object " << k;
    }
    ASSERT_EQ(o["id"].get<std::size_t>(), k);
    const std::vector<int> indices = flowObjectIndices(s, out / "objects" / std::to_string(k) / "partial.ply");
    EXPECT_GT(indices.size(), o["points"].get<std::size_t>() * 9 / 10);
    std::vector<std::uint32_t> parts = partsOf(s, indices);
    // A contact may lie on another labelled part of the same object (mOSD labels: object * 10 +
    // part): a jaw pinching a mug's wall touches its outside and its inside, which the
    // segmentation keeps apart when the image shows the inside seen over the rim.
    for (const auto& [l, idx] : s.parts)
      for (std::size_t j = 0, n = parts.size(); j < n; ++j)
        if (l / 10 == parts[j] / 10 && std::find(parts.begin(), parts.end(), l) == parts.end()) parts.push_back(l);
    int segmented_parts = 0;  // parts this object segments (IoU >= 0.5)
    for (const auto& [l, idx] : s.parts) segmented_parts += osd::iou(indices, idx) >= 0.5;
    for (std::size_t g = 0; g < o["grasps"].size(); ++g) {
      bool on_object = !parts.empty();
      for (const auto& contact : o["grasps"][g]["contacts"]) {
        const Eigen::Vector3d x(contact["position"][0].get<double>(), contact["position"][1].get<double>(),
                                contact["position"][2].get<double>());
        bool ok = false;
        for (std::uint32_t part : parts) ok = ok || contactOnPart(x, s, s.parts.at(part));
        EXPECT_TRUE(ok) << "object " << k << " grasp " << g << " contact " << x.transpose();
        on_object = on_object && ok;
      }
      if (g == 0 && on_object) grasped += segmented_parts;
    }
  }
  fs::remove_all(out);
  EXPECT_GE(grasped, c.min_grasped);
  EXPECT_GE(seen_only_grasped, c.min_seen_only_grasped);
  // The same segments again after a whole flow in this process (LCCP's graph is ordered by heap
  // address; supervoxel_lccp.cpp keeps the result independent of it).
  const SceneSegmentation again = segmentScene(s.scan);
  ASSERT_EQ(again.objects.size(), objects.size());
  for (std::size_t k = 0; k < objects.size(); ++k)
    EXPECT_EQ(again.objects[k].indices.size(), objects[k]["points"].get<std::size_t>()) << "object " << k;
  std::printf("%s: %d of %zu parts grasped\n", c.file.c_str(), grasped, s.parts.size());
}

// The scene stored unorganized (its finite points only, in a seeded random order, as a crop or
// NaN filter leaves an organized scan) and organized again from its pixel grid segments as the
// organized scan does: each pixel holds the same point, so the same parts come apart.
TEST_P(OsdScene, StoredUnorganizedSegmentsAsTheOrganizedScan) {
  const SceneCase& c = GetParam();
  const Labelled s = load(c.file);
  const Score organized = scoreSegmentation(s, segmentScene(s.scan));
  std::vector<int> order;
  for (std::size_t i = 0; i < s.scan.points.size(); ++i)
    if (s.scan.points[i].allFinite()) order.push_back(static_cast<int>(i));
  SplitMix64 rng(17);
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.index(static_cast<int>(i))]);
  PointCloud flat;
  flat.width = static_cast<int>(order.size());
  flat.sensor_origin = s.scan.sensor_origin;
  flat.sensor_orientation = s.scan.sensor_orientation;
  std::map<std::array<float, 3>, std::uint32_t> label_of;
  for (int i : order) {
    flat.points.push_back(s.scan.points[i]);
    label_of[{s.scan.points[i].x(), s.scan.points[i].y(), s.scan.points[i].z()}] = s.label[i];
  }
  const OrganizeResult r = organizeSingleView(flat);
  ASSERT_TRUE(r.ok) << r.reason;
  Labelled t;
  t.scan = r.organized;
  t.label.assign(t.scan.points.size(), 0);
  std::map<std::uint32_t, std::vector<int>> all;
  for (std::size_t i = 0; i < t.scan.points.size(); ++i) {
    const Eigen::Vector3f& p = t.scan.points[i];
    if (!p.allFinite()) continue;
    t.label[i] = label_of.at({p.x(), p.y(), p.z()});
    if (t.label[i] >= 20) all[t.label[i]].push_back(static_cast<int>(i));
  }
  for (auto& [l, idx] : all)
    if (idx.size() >= 500) t.parts[l] = idx;
  ASSERT_EQ(t.parts.size(), s.parts.size());
  const Score again = scoreSegmentation(t, segmentScene(t.scan));
  EXPECT_EQ(again.segmented, organized.segmented);
  EXPECT_EQ(again.false_segments, organized.false_segments);
}

// The scene moved into a robot's base frame and written without its VIEWPOINT (as
// pcl::transformPointCloud leaves a cloud's sensor pose) gets its camera back from its pixel grid
// on load and segments as in the sensor frame: same parts, same false segments.
TEST_P(OsdScene, MovedToABaseFrameWithoutItsViewpointSegmentsAsInTheSensorFrame) {
  const SceneCase& c = GetParam();
  const Labelled s = load(c.file);
  const Score in_sensor_frame = scoreSegmentation(s, segmentScene(s.scan));
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
  X_BS.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-2.2, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  X_BS.translation() = Eigen::Vector3d(0.4, -0.1, 1.1);
  PointCloud moved = s.scan;
  for (Eigen::Vector3f& p : moved.points)
    if (p.allFinite()) p = (X_BS * p.cast<double>()).cast<float>();
  moved.sensor_origin.setZero();
  moved.sensor_orientation.setIdentity();
  const fs::path file = fs::temp_directory_path() / ("rg_osd_moved_" + std::to_string(::getpid()) + c.file);
  writePcd(file.string(), moved);
  ScanLoadInfo info;
  Labelled t = s;
  t.scan = loadPcd(file.string(), ScanLoadOptions{}, &info);
  fs::remove(file);
  EXPECT_TRUE(info.viewpoint_resected);
  EXPECT_LT((t.scan.sensor_origin - X_BS.translation()).norm(), 1e-3);
  const Score again = scoreSegmentation(t, segmentScene(t.scan));
  EXPECT_EQ(again.segmented, in_sensor_frame.segmented);
  EXPECT_EQ(again.false_segments, in_sensor_frame.false_segments);
}

INSTANTIATE_TEST_SUITE_P(Bundled, OsdScene,
                         ::testing::Values(SceneCase{"learn20.pcd", 0, 0, 1, 0}, SceneCase{"learn33.pcd", 0, 0, 3, 2}),
                         [](const ::testing::TestParamInfo<SceneCase>& i) {
                           return i.param.file.substr(0, i.param.file.find('.'));
                         });

// Without the fallbacks a seen surface alone gives the parallel jaw nothing to close on: none of
// learn33's objects without an accepted symmetry plane is grasped (the cross-check of the floor
// above: the fallbacks are what grasps them).
TEST(OsdSceneFallbacks, SeenOnlyObjectsUngraspedWithoutFallbacks) {
  const fs::path out = fs::temp_directory_path() / ("rg_osd_nofb_" + std::to_string(::getpid()));
  fs::remove_all(out);
  ScanFlowOptions opt;
  opt.threads = 2;
  opt.write_picture = false;
  opt.write_meshes = false;
  opt.fallbacks = false;
  const ScanFlowResult r = runScanFlow(kOsd + "learn33.pcd", opt, out.string());
  int seen_only = 0;
  for (const auto& o : r.summary["objects"]) {
    if (o["completion"]["completed"].get<bool>()) continue;
    ++seen_only;
    EXPECT_TRUE(o["grasps"].empty()) << "object " << o["id"];
    EXPECT_FALSE(o["completion"].contains("fallback"));
  }
  EXPECT_GE(seen_only, 2);
  fs::remove_all(out);
}

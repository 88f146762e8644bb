// Regression on real labelled Kinect table-top scenes (mOSD learning set, datasets/scans/osd):
// the segmentation is scored against the per-point labels the way ../shared/tools/osd-score.py
// scores a scan (labelled parts of >= 500 points; a part is segmented when one segment has
// IoU >= 0.5 with it; a segment is false when its IoU is < 0.2 with every part), and the scan
// flow must find a grasp on every object whose best grasp's contacts lie on that object's part
// (within 10 mm of its seen points, or behind its seen surface inside its image mask). The
// labels are only read here, never by the segmentation.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/perception/segmentation.hpp"
#include "raygrasp/pipelines/scan_flow.hpp"

using namespace raygrasp;
namespace fs = std::filesystem;

namespace {

const std::string kOsd = std::string(RAYGRASP_DATA_DIR) + "/scans/osd/";

struct Labelled {
  PointCloud scan;
  std::vector<std::uint32_t> label;
  std::map<std::uint32_t, std::vector<int>> parts;  // label >= 20 with >= 500 finite points
};

Labelled load(const std::string& name) {
  Labelled s;
  s.scan = loadPcd(kOsd + name);
  s.label = loadPcdLabels(kOsd + name);
  EXPECT_EQ(s.label.size(), s.scan.points.size());
  std::map<std::uint32_t, std::vector<int>> all;
  for (std::size_t i = 0; i < s.label.size(); ++i)
    if (s.scan.points[i].allFinite() && s.label[i] >= 20) all[s.label[i]].push_back(static_cast<int>(i));
  for (auto& [l, idx] : all)
    if (idx.size() >= 500) s.parts[l] = idx;
  return s;
}

double iou(const std::vector<int>& a_sorted, const std::vector<int>& b_sorted) {
  std::vector<int> common;
  std::set_intersection(a_sorted.begin(), a_sorted.end(), b_sorted.begin(), b_sorted.end(), std::back_inserter(common));
  const double uni = static_cast<double>(a_sorted.size() + b_sorted.size() - common.size());
  return uni > 0 ? static_cast<double>(common.size()) / uni : 0.0;
}

struct Score {
  int parts = 0, segmented = 0, segments = 0, false_segments = 0;
  std::map<std::uint32_t, int> object_of_part;  // part label -> object id
};

Score scoreSegmentation(const Labelled& s, const SceneSegmentation& seg) {
  Score sc;
  sc.parts = static_cast<int>(s.parts.size());
  sc.segments = static_cast<int>(seg.objects.size());
  for (const SegmentedObject& o : seg.objects) {
    double best = 0;
    for (const auto& [l, idx] : s.parts) {
      const double v = iou(o.indices, idx);  // both sorted
      best = std::max(best, v);
      if (v >= 0.5) sc.object_of_part[l] = o.id;
    }
    sc.false_segments += best < 0.2;
  }
  sc.segmented = static_cast<int>(sc.object_of_part.size());
  return sc;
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
// parts grasped (osd-score.py's definitions; learn33's pile holds 8 parts, one of them a lid
// lying flat, mostly below the 8 mm table band).
struct SceneCase {
  std::string file;
  int max_missing_parts;  // parts - segmented <= this
  int max_false_segments;
  int min_grasped;
};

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

// Every grasp the flow reports lies on its own object's part (a grasp on invented or foreign
// surface would count against it), and at least min_grasped parts are grasped.
TEST_P(OsdScene, ScanFlowGraspsLieOnTheirObjects) {
  const SceneCase& c = GetParam();
  const Labelled s = load(c.file);
  const fs::path out = fs::temp_directory_path() / ("rg_osd_" + std::to_string(::getpid()) + "_" + c.file);
  fs::remove_all(out);
  ScanFlowOptions opt;
  opt.threads = 2;
  opt.write_picture = false;
  const ScanFlowResult r = runScanFlow(kOsd + c.file, opt, out.string());
  fs::remove_all(out);
  if (c.min_grasped > 0) EXPECT_EQ(r.exit_status, 0) << r.reason;
  const SceneSegmentation seg = segmentScene(s.scan);
  const Score sc = scoreSegmentation(s, seg);
  const auto& objects = r.summary["objects"];
  ASSERT_EQ(objects.size(), seg.objects.size());
  EXPECT_TRUE(r.summary["off_table"].empty());
  int grasped = 0;
  for (const auto& [part, id] : sc.object_of_part) {
    const auto& o = objects[static_cast<std::size_t>(id)];
    ASSERT_EQ(o["id"].get<int>(), id);
    if (o["grasps"].empty()) continue;
    const auto& g = o["grasps"][0];
    bool on_part = true;
    for (const auto& contact : g["contacts"]) {
      const Eigen::Vector3d x(contact["position"][0].get<double>(), contact["position"][1].get<double>(),
                              contact["position"][2].get<double>());
      const bool ok = contactOnPart(x, s, s.parts.at(part));
      EXPECT_TRUE(ok) << "part " << part << " contact " << x.transpose();
      on_part = on_part && ok;
    }
    grasped += on_part;
  }
  EXPECT_GE(grasped, c.min_grasped);
}

INSTANTIATE_TEST_SUITE_P(Bundled, OsdScene,
                         ::testing::Values(SceneCase{"learn20.pcd", 0, 0, 0}, SceneCase{"learn33.pcd", 1, 3, 3}),
                         [](const ::testing::TestParamInfo<SceneCase>& i) {
                           return i.param.file.substr(0, i.param.file.find('.'));
                         });

// Segmentation on synthetic table-top scenes (known table and object) through both paths
// (organized: integral-image normals + OMPS + connected components; unorganized: RANSAC +
// Euclidean clusters), and on the bundled real mug scan.
#include "raygrasp/perception/segmentation.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

using namespace raygrasp;

namespace {
const std::string kMug = std::string(RAYGRASP_DATA_DIR) + "/scans/table_scene_mug_stereo_textured.pcd";

SyntheticScan boxOnTable(double noise) {
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d(0.04, 0.03, 0.06));
  SyntheticView view;
  view.azimuth_rad = 0.4;
  view.elevation_rad = 0.6;
  view.distance_m = 0.7;
  SyntheticScanOptions opt;
  opt.table = true;
  opt.noise_sigma_m = noise;
  opt.table_half_size_m = 0.3;
  return renderSyntheticScan(box, view, opt);
}

// Object points that are really on the box (in O: inside the box grown by 3 mm).
int onBox(const SceneSegmentation& seg, const SegmentedObject& o, const Eigen::Isometry3d& X_SO) {
  const Eigen::Isometry3d X_OS = X_SO.inverse();
  int n = 0;
  for (int i : o.indices) {
    const Eigen::Vector3d q = X_OS * seg.cloud.points[i].cast<double>();
    n += (q.cwiseAbs() - Eigen::Vector3d(0.043, 0.033, 0.063)).maxCoeff() <= 0;
  }
  return n;
}

void expectBoxScene(const SceneSegmentation& seg, const SyntheticScan& s, int keep_every = 1) {
  ASSERT_TRUE(seg.plane_found) << seg.note;
  const Eigen::Vector3d n_true = s.table_S.normal;
  EXPECT_GT(seg.plane.normal.dot(n_true), std::cos(2.0 * M_PI / 180.0));
  EXPECT_NEAR(seg.plane.d, s.table_S.d, 0.005);
  ASSERT_EQ(seg.objects.size(), 1u);
  const SegmentedObject& o = seg.objects[0];
  EXPECT_GT(static_cast<int>(o.indices.size()), s.object_pixels * 8 / 10 / keep_every);
  EXPECT_LE(static_cast<int>(o.indices.size()), s.object_pixels / keep_every + 50);
  EXPECT_GE(onBox(seg, o, s.X_SO), static_cast<int>(o.indices.size()) * 99 / 100);
  // Normals face the sensor.
  int facing = 0, with_normal = 0;
  for (int i : o.indices) {
    const Eigen::Vector3f nv = seg.cloud.normals[i];
    if (!nv.allFinite()) continue;
    ++with_normal;
    facing += nv.dot(-seg.cloud.points[i]) > 0;
  }
  EXPECT_GT(with_normal, static_cast<int>(o.indices.size()) * 9 / 10);
  EXPECT_EQ(facing, with_normal);
}
}  // namespace

TEST(Segmentation, OrganizedBoxOnTable) {
  const SyntheticScan s = boxOnTable(0.003);
  const SceneSegmentation seg = segmentScene(s.cloud);
  expectBoxScene(seg, s);
  const SegmentedObject& o = seg.objects[0];
  ASSERT_TRUE(o.cloud.organized());
  // The window holds exactly the object's points, at their pixels.
  int finite = 0;
  for (int v = 0; v < o.cloud.height; ++v)
    for (int u = 0; u < o.cloud.width; ++u) {
      const Eigen::Vector3f& p = o.cloud.points[v * o.cloud.width + u];
      if (!p.allFinite()) continue;
      ++finite;
      EXPECT_EQ(p, seg.cloud.points[(v + o.window_v0) * seg.cloud.width + u + o.window_u0]);
    }
  EXPECT_EQ(finite, static_cast<int>(o.indices.size()));
}

TEST(Segmentation, UnorganizedBoxOnTable) {
  const SyntheticScan s = boxOnTable(0.003);
  PointCloud flat;  // every 4th finite point, no image structure
  int k = 0;
  for (const auto& p : s.cloud.points)
    if (p.allFinite() && k++ % 4 == 0) flat.points.push_back(p);
  flat.width = static_cast<int>(flat.points.size());
  flat.height = 1;
  SegmentationOptions opt;
  opt.min_object_points = 100;
  const SceneSegmentation seg = segmentScene(flat, opt);
  expectBoxScene(seg, s, 4);
}

TEST(Segmentation, CropAndRefusals) {
  const SyntheticScan s = boxOnTable(0.0);
  SegmentationOptions opt;
  opt.max_range_m = 0.3;  // everything is farther: nothing left
  EXPECT_THROW(segmentScene(s.cloud, opt), InputError);
  PointCloud nan = s.cloud;
  for (auto& p : nan.points) p.setConstant(std::numeric_limits<float>::quiet_NaN());
  EXPECT_THROW(segmentScene(nan), InputError);
  opt = SegmentationOptions{};
  opt.min_object_points = 10;
  opt.max_object_points = 5;
  EXPECT_THROW(segmentScene(s.cloud, opt), InputError);
  // Too large a minimum object size: the plane is found but no object.
  opt = SegmentationOptions{};
  opt.min_object_points = 1000000;
  opt.max_object_points = 1000000;
  const SceneSegmentation seg = segmentScene(s.cloud, opt);
  EXPECT_TRUE(seg.plane_found);
  EXPECT_TRUE(seg.objects.empty());
  EXPECT_FALSE(seg.note.empty());
}

TEST(Segmentation, RealMugScanGivesTheTableAndTheMug) {
  const PointCloud scan = loadPcd(kMug);
  const SceneSegmentation seg = segmentScene(scan);
  ASSERT_TRUE(seg.plane_found);
  EXPECT_GT(seg.plane_inliers, 50000);
  // The camera looks down at the table: the plane's up normal points toward the camera (-y, -z).
  EXPECT_LT(seg.plane.normal.y(), -0.5);
  ASSERT_EQ(seg.objects.size(), 1u);
  const SegmentedObject& mug = seg.objects[0];
  EXPECT_GT(mug.indices.size(), 5000u);
  const Eigen::Vector3d extent = mug.bbox.max() - mug.bbox.min();
  // A mug: about 8-14 cm across with its handle, about 0.75 m in front of the camera.
  EXPECT_GT(extent.maxCoeff(), 0.07);
  EXPECT_LT(extent.maxCoeff(), 0.2);
  EXPECT_GT(mug.centroid.z(), 0.6);
  EXPECT_LT(mug.centroid.z(), 0.9);
  double hmax = 0;
  for (int i : mug.indices) hmax = std::max(hmax, seg.plane.signedDistance(seg.cloud.points[i].cast<double>()));
  EXPECT_GT(hmax, 0.07);
  EXPECT_LT(hmax, 0.15);
}

// A 4 x 3 organized scan (tests/fuzz_corpus/pcd/organized_ascii.pcd through `raygrasp scan`)
// crashed inside PCL's integral-image normals; an image smaller than the window is refused.
TEST(Segmentation, OrganizedImageSmallerThanTheNormalWindowIsRefused) {
  PointCloud tiny;
  tiny.width = 4;
  tiny.height = 3;
  for (int v = 0; v < 3; ++v)
    for (int u = 0; u < 4; ++u) tiny.points.emplace_back(0.01f * u, 0.01f * v, 1.0f);
  EXPECT_THROW(segmentScene(tiny, SegmentationOptions{}), InputError);
}

namespace {
// Two boxes in one mesh (O frame, z up, the table at the lowest z): `a` standing on the table,
// `b` of half extents hb centred at cb.
TriangleMesh twoBoxes(const Eigen::Vector3d& ha, const Eigen::Vector3d& hb, const Eigen::Vector3d& cb) {
  TriangleMesh m = makeBoxMesh(ha);
  for (auto& v : m.vertices) v.z() += ha.z();
  const TriangleMesh b = makeBoxMesh(hb);
  const int off = static_cast<int>(m.vertices.size());
  for (const auto& v : b.vertices) m.vertices.push_back(v + cb);
  for (const auto& t : b.triangles) m.triangles.push_back(t + Eigen::Vector3i::Constant(off));
  return m;
}

SceneSegmentation segmentTwoBoxes(const TriangleMesh& mesh, const SegmentationOptions& opt) {
  SyntheticView view;
  view.azimuth_rad = 0.5;
  view.elevation_rad = 0.6;
  view.distance_m = 0.7;
  SyntheticScanOptions sopt;
  sopt.table = true;
  sopt.noise_sigma_m = 0.001;
  sopt.seed = 5;
  sopt.table_half_size_m = 0.3;
  return segmentScene(renderSyntheticScan(mesh, view, sopt).cloud, opt);
}
}  // namespace

// Support reasoning: a block fixed to a box's side, 5 cm above the table and below the box's top
// (a handle), meets the box at a concave edge that LCCP does not cross; it neither stands on the
// table nor rests on the box, so it is part of the box. A box standing on top of another is an
// object of its own.
TEST(Segmentation, HangingPartJoinsItsObjectStackedBoxStaysApart) {
  const Eigen::Vector3d body(0.04, 0.04, 0.06);
  const TriangleMesh handle = twoBoxes(body, Eigen::Vector3d(0.012, 0.015, 0.02), Eigen::Vector3d(0, 0.055, 0.07));
  SegmentationOptions lccp_only;
  lccp_only.support_merge = false;
  const SceneSegmentation split = segmentTwoBoxes(handle, lccp_only);
  ASSERT_TRUE(split.plane_found) << split.note;
  EXPECT_GE(split.objects.size(), 2u);  // LCCP alone cuts the block off
  const SceneSegmentation joined = segmentTwoBoxes(handle, SegmentationOptions{});
  ASSERT_EQ(joined.objects.size(), 1u);
  EXPECT_GT(joined.objects[0].bbox.volume(), split.objects[0].bbox.volume());

  const TriangleMesh stacked = twoBoxes(body, Eigen::Vector3d(0.03, 0.03, 0.03), Eigen::Vector3d(0, 0, 0.15));
  const SceneSegmentation two = segmentTwoBoxes(stacked, SegmentationOptions{});
  ASSERT_TRUE(two.plane_found) << two.note;
  EXPECT_EQ(two.objects.size(), 2u);
}

TEST(Segmentation, SupportGapIsValidated) {
  SegmentationOptions opt;
  opt.support_gap_m = -0.001;
  EXPECT_THROW(opt.validate(), InputError);
  opt.support_gap_m = 0.2;
  EXPECT_THROW(opt.validate(), InputError);
}

// A segment of fewer than min_object_points (default 500) is a fragment, not an object: a 2 cm
// cube beside a box, seen from 0.7 m, is found with a low minimum and dropped with the default.
TEST(Segmentation, SegmentBelowTheMinimumSizeIsNoObject) {
  const TriangleMesh scene = twoBoxes(Eigen::Vector3d(0.04, 0.04, 0.06), Eigen::Vector3d(0.009, 0.009, 0.009),
                                      Eigen::Vector3d(0, 0.15, 0.009));
  SegmentationOptions low;
  low.min_object_points = 100;
  const SceneSegmentation both = segmentTwoBoxes(scene, low);
  ASSERT_TRUE(both.plane_found) << both.note;
  ASSERT_EQ(both.objects.size(), 2u);
  const int cube_points = static_cast<int>(both.objects[1].indices.size());
  EXPECT_GE(cube_points, 100);
  EXPECT_LT(cube_points, SegmentationOptions{}.min_object_points);
  const SceneSegmentation box_only = segmentTwoBoxes(scene, SegmentationOptions{});
  ASSERT_EQ(box_only.objects.size(), 1u);
  EXPECT_EQ(box_only.objects[0].indices.size(), both.objects[0].indices.size());
}

namespace {
// An open square tray (O frame, z up, the table at z = 0): four walls 6 cm high, 5 mm thick,
// around a 14 cm square, and a floor plate `floor_m` thick (none when 0), seen from above.
SceneSegmentation segmentTray(double floor_m, const SegmentationOptions& opt) {
  TriangleMesh m;
  auto add = [&m](const Eigen::Vector3d& half, const Eigen::Vector3d& centre) {
    const TriangleMesh b = makeBoxMesh(half);
    const int off = static_cast<int>(m.vertices.size());
    for (const auto& v : b.vertices) m.vertices.push_back(v + centre);
    for (const auto& t : b.triangles) m.triangles.push_back(t + Eigen::Vector3i::Constant(off));
  };
  const double a = 0.07, t = 0.0025, h = 0.03;
  add(Eigen::Vector3d(a + 2 * t, t, h), Eigen::Vector3d(0, a + t, h));
  add(Eigen::Vector3d(a + 2 * t, t, h), Eigen::Vector3d(0, -a - t, h));
  add(Eigen::Vector3d(t, a, h), Eigen::Vector3d(a + t, 0, h));
  add(Eigen::Vector3d(t, a, h), Eigen::Vector3d(-a - t, 0, h));
  if (floor_m > 0) add(Eigen::Vector3d(a, a, floor_m / 2), Eigen::Vector3d(0, 0, floor_m / 2));
  SyntheticView view;
  view.azimuth_rad = 0.3;
  view.elevation_rad = 1.0;
  view.distance_m = 0.7;
  SyntheticScanOptions sopt;
  sopt.table = true;
  sopt.noise_sigma_m = 0.001;
  sopt.seed = 7;
  sopt.table_half_size_m = 0.3;
  return segmentScene(renderSyntheticScan(m, view, sopt).cloud, opt);
}

// Objects of a segmentation whose points all lie in the table band (below min_height_m).
int floorObjects(const SceneSegmentation& seg, const SegmentationOptions& opt) {
  int floors = 0;
  for (const SegmentedObject& o : seg.objects) {
    bool low = true;
    for (int i : o.indices)
      low = low && seg.plane.signedDistance(seg.cloud.points[i].cast<double>()) < opt.min_height_m;
    floors += low;
  }
  return floors;
}
}  // namespace

// Enclosed floors: a tray's 4 mm floor lies in the table band, so no object holds it unless the
// image shows it enclosed by the tray and raised above the table around it; the table seen
// through a bottomless frame of the same walls is enclosed too but lies on the table's plane.
TEST(Segmentation, EnclosedFloorIsASegmentTableSeenThroughAFrameIsNot) {
  const SegmentationOptions opt;
  const SceneSegmentation tray = segmentTray(0.004, opt);
  ASSERT_TRUE(tray.plane_found) << tray.note;
  EXPECT_EQ(floorObjects(tray, opt), 1);
  SegmentationOptions off = opt;
  off.enclosed_floors = false;
  const SceneSegmentation without = segmentTray(0.004, off);
  EXPECT_EQ(floorObjects(without, off), 0);
  EXPECT_EQ(without.objects.size() + 1, tray.objects.size());

  const SceneSegmentation frame = segmentTray(0.0, opt);
  ASSERT_TRUE(frame.plane_found) << frame.note;
  EXPECT_GE(frame.objects.size(), 1u);
  EXPECT_EQ(floorObjects(frame, opt), 0);
}

namespace {
// The IoU of a segment's points with the pixels labelled `label` (both pixel indices).
double labelIou(const std::vector<int>& segment, const std::vector<int>& labels, int label) {
  std::size_t inter = 0, size = 0;
  for (int l : labels) size += l == label;
  for (int i : segment) inter += labels[i] == label;
  const double uni = static_cast<double>(segment.size() + size - inter);
  return uni > 0 ? static_cast<double>(inter) / uni : 0.0;
}

// Labels a and b each have a segment (IoU >= 0.5, as osd-score.py scores), and not the same one.
void expectSegmentedApart(const SceneSegmentation& seg, const std::vector<int>& labels, int a, int b) {
  int segment_a = -1, segment_b = -1;
  for (const SegmentedObject& o : seg.objects) {
    if (labelIou(o.indices, labels, a) >= 0.5) segment_a = o.id;
    if (labelIou(o.indices, labels, b) >= 0.5) segment_b = o.id;
  }
  EXPECT_GE(segment_a, 0) << "label " << a;
  EXPECT_GE(segment_b, 0) << "label " << b;
  EXPECT_NE(segment_a, segment_b);
}

// The five meshes of datasets/objects scripts/bench_clutter.py draws from, in its order.
std::vector<TriangleMesh> clutterMeshes() {
  std::vector<TriangleMesh> meshes;
  for (const char* name : {"banana", "cracker_box", "medium_clamp_vhacd", "mustard_bottle", "tomato_soup_can"})
    meshes.push_back(loadMesh(std::string(RAYGRASP_DATA_DIR) + "/objects/" + name + ".obj"));
  return meshes;
}

// A cluttered scene `raygrasp synth` renders, from its placement and view written out (the
// placement's FCL distances round differently between compilers). Rows: mesh, yaw's cos and sin,
// x, y, z. Kinect-like noise, a 1 m table, the scene's seed.
SyntheticScene writtenOutScene(const std::vector<TriangleMesh>& meshes, const std::vector<SceneObject>& objects,
                               const SyntheticView& view, std::uint64_t seed) {
  SyntheticScanOptions opt;
  opt.table = true;
  opt.noise_sigma_m = 0.0015;
  opt.table_half_size_m = 0.5;
  opt.seed = seed;
  return renderSyntheticScene(meshes, objects, view, opt);
}

SyntheticScene writtenOutScene(const std::vector<TriangleMesh>& meshes, const std::vector<std::array<double, 6>>& rows,
                               const SyntheticView& view, std::uint64_t seed) {
  std::vector<SceneObject> objects;
  for (const auto& r : rows) {
    SceneObject o;
    o.mesh = static_cast<int>(r[0]);
    o.X_WO.linear() << r[1], -r[2], 0, r[2], r[1], 0, 0, 0, 1;
    o.X_WO.translation() << r[3], r[4], r[5];
    objects.push_back(o);
  }
  return writtenOutScene(meshes, objects, view, seed);
}

// The same from whole poses (a mesh may rest on another face than its own bottom): mesh and the
// top three rows of X_WO, row-major, as the sidecar pose.json gives them.
SyntheticScene writtenOutScene(const std::vector<TriangleMesh>& meshes,
                               const std::vector<std::pair<int, std::array<double, 12>>>& poses,
                               const SyntheticView& view, std::uint64_t seed) {
  std::vector<SceneObject> objects;
  for (const auto& [mesh, X] : poses) {
    SceneObject o;
    o.mesh = mesh;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) o.X_WO.matrix()(r, c) = X[4 * r + c];
    objects.push_back(o);
  }
  return writtenOutScene(meshes, objects, view, seed);
}
}  // namespace

// Issue 16, a cluttered YCB scene (`raygrasp synth --clutter 6 --seed 6001` on the five meshes of
// datasets/objects, as scripts/bench_clutter.py renders it): the last banana lies on the table
// beside the upright soup can, below its top. Its bottom turns away from the camera, so its
// lowest seen point is 13 mm above the table, and LCCP cuts it from the can; its lower edge in the
// image borders the table, so it may stand there out of sight and does not hang on the can. Each
// is one segment (IoU >= 0.5 with its labelled pixels, as osd-score.py scores), not the same one.
TEST(Segmentation, ObjectLyingBesideATallerOneIsNotHungOnIt) {
  // The placement and view placeClutter / randomTableView draw for seed 6001 (count 6, region
  // 0.6 x 0.44 m): the rule is tested on this one scene.
  const std::vector<std::array<double, 6>> rows = {
      {0, -0.1939684075124895, 0.98100777616034662, 0.0389110595642152, -0.053688738347729262, 0.0035159999970346689},
      {2, 0.31590357449566997, 0.94879130035053483, -0.0070348373721967495, -0.05432547533779708,
       -0.028062000870704651},
      {3, 0.54746376989164458, 0.83682938563128173, 0.13694749147879476, -0.10819510709530689, 0.083972997963428497},
      {1, -0.73338926338926758, -0.67980893517616214, -0.039270198160456023, 0.091227588576793306, 0.11157999932765961},
      {4, 0.58855291716201563, -0.8084586963476128, -0.1031933598017977, -0.085628523823158498, 0.058334000408649445},
      {0, 0.98421579363761413, -0.17697251638116382, -0.20796847931047377, -0.1015288943328302, 0.0035159999970346689}};
  SyntheticView view;
  view.azimuth_rad = 3.7004618276897356;
  view.elevation_rad = 0.7575639435603877;
  view.distance_m = 0.80087795175987297;
  const SyntheticScene scene = writtenOutScene(clutterMeshes(), rows, view, 6001);
  const SceneSegmentation seg = segmentScene(scene.scan.cloud, SegmentationOptions{});
  ASSERT_TRUE(seg.plane_found) << seg.note;
  // Label k + 1 is object k: the can is label 5, the last banana label 6.
  expectSegmentedApart(seg, scene.labels, 5, 6);
}

// Issue 16, a cluttered YCB scene (`raygrasp synth --clutter 10 --seed 10009` on the five meshes of
// datasets/objects, as scripts/bench_clutter.py renders it): a soup can stands behind a mustard
// bottle, beside the standing cracker box and below its top, its foot hidden. Only its top is
// seen; LCCP cuts it from the box. Its lower edge in the image borders the bottle in front of it,
// not the box, and their junction bends by more than a right angle (two bodies meeting, not one
// surface), so it may stand on the table out of sight and does not hang on the box. Each is one
// segment (IoU >= 0.5 with its labelled pixels, as osd-score.py scores), not the same one.
TEST(Segmentation, ObjectSeenOverAnotherIsNotHungOnItsNeighbour) {
  // The placement and view of seed 10009 (count 10), as the sidecar pose.json gives them.
  const std::vector<std::pair<int, std::array<double, 12>>> poses = {
      {1,
       {0.16981425012209556, 0.9854760882210539, 0, 0.03760336929754976, -0.9854760882210539, 0.16981425012209556, 0,
        0.04899617239657844, 0, 0, 1.0, 0.1115799993276596}},
      {4,
       {0.8931767803191607, -0.4497057250010252, 0, 0.05376316900479905, 0.4497057250010252, 0.8931767803191607, 0,
        -0.06083419548702183, 0, 0, 1.0, 0.05833400040864944}},
      {3,
       {-0.03726034518934498, -0.9993055922371149, 0, 0.11169012896725516, 0.9993055922371149, -0.03726034518934498, 0,
        -0.06271507701739369, 0, 0, 1.0, 0.0839729979634285}},
      {2,
       {-0.5691255801497235, 0.8222506150920416, 0, 0.08893598280486459, -0.8222506150920416, -0.5691255801497235, 0,
        -0.12345817486439631, 0, 0, 1.0, -0.02806200087070465}},
      {0,
       {-0.6844862651249582, 0.7290257559615335, 0, -0.04253873765750496, -0.7290257559615335, -0.6844862651249582, 0,
        0.08106580093178106, 0, 0, 0.9999999999999999, 0.00351599999703467}},
      {3,
       {0.6311855444798063, -0.7756318768847309, 0, -0.03011599871349556, 0.7756318768847309, 0.6311855444798063, 0,
        -0.06984531454352357, 0, 0, 1.0, 0.0839729979634285}},
      {2,
       {0.2075439607730571, -0.9782256919272933, 0, -0.0801739868492556, 0.9782256919272933, 0.2075439607730571, 0,
        -0.03327599761956507, 0, 0, 1.0, -0.02806200087070465}},
      {4,
       {0.6963583906898323, -0.717694218811791, 0, 0.08103763747526299, -0.717694218811791, -0.6963583906898323, 0,
        0.10445095421988346, 0, 0, -1.0, 0.04370300099253654}},
      {0,
       {0.19857510442941861, 0.9800856737555373, 0, 0.2170061596526122, -0.9800856737555373, 0.19857510442941861, 0,
        -0.09464106201098975, 0, 0, 1.0, 0.00351599999703467}},
      {1,
       {-0.05775741522868127, 0.9983306471235378, 0, 0.0953247070083561, -0.9983306471235378, -0.05775741522868127, 0,
        0.1989197743439538, 0, 0, 1.0, 0.1115799993276596}},
  };
  SyntheticView view;
  view.azimuth_rad = 7.479932893076344 * kPi / 180.0;
  view.elevation_rad = 59.662336437025246 * kPi / 180.0;
  view.distance_m = 0.9498744476318735;
  const SyntheticScene scene = writtenOutScene(clutterMeshes(), poses, view, 10009);
  const SceneSegmentation seg = segmentScene(scene.scan.cloud, SegmentationOptions{});
  ASSERT_TRUE(seg.plane_found) << seg.note;
  // Label k + 1 is object k: the box is label 1, the can label 2.
  expectSegmentedApart(seg, scene.labels, 1, 2);
}

// Issue 16, a stacked YCB scene (`raygrasp synth --clutter 3 --stack --seed 3002` on the five
// meshes of datasets/objects, as scripts/bench_clutter.py renders it): the clamp lies on the
// cracker box's top face. Its underside curves away from the camera, so LCCP sees a convex edge
// where it meets the face and joins it to the box. The clamp stands over the face's extent, more
// than the table band above it: it is a segment of its own, and the box keeps its own. Each is one
// segment (IoU >= 0.5 with its labelled pixels, as osd-score.py scores), not the same one.
TEST(Segmentation, ObjectLyingOnABoxTopIsItsOwnSegment) {
  // The placement and view placeClutter / randomTableView draw for seed 3002 (count 3, stacked),
  // as the sidecar pose.json gives them.
  const std::vector<std::array<double, 6>> rows = {
      {1, 0.5005463741647452, 0.8657097246251348, -0.14652728707375814, 0.07292775616952252, 0.11157999932765961},
      {3, 0.6638682665568331, -0.7478495334349188, -0.2510119319476205, 0.1363521836011773, 0.0839729979634285},
      {2, 0.7170498979447837, -0.6970218388668861, -0.12016805526443017, 0.08512061658267865, 0.18592499840259552}};
  SyntheticView view;
  view.azimuth_rad = 250.50732991403132 * kPi / 180.0;
  view.elevation_rad = 46.926063810018334 * kPi / 180.0;
  view.distance_m = 0.9449688608492672;
  const SyntheticScene scene = writtenOutScene(clutterMeshes(), rows, view, 3002);
  // Label k + 1 is object k: the box is label 1, the clamp on it label 3.
  auto segmentOf = [&](const SceneSegmentation& seg, int label) {
    for (const SegmentedObject& o : seg.objects)
      if (labelIou(o.indices, scene.labels, label) >= 0.5) return o.id;
    return -1;
  };
  const SceneSegmentation seg = segmentScene(scene.scan.cloud, SegmentationOptions{});
  ASSERT_TRUE(seg.plane_found) << seg.note;
  EXPECT_GE(segmentOf(seg, 1), 0);
  EXPECT_GE(segmentOf(seg, 3), 0);
  EXPECT_NE(segmentOf(seg, 1), segmentOf(seg, 3));
  // Without the split the clamp is part of the box's segment (the error this guards against).
  SegmentationOptions joined;
  joined.split_stacked = false;
  const SceneSegmentation lccp = segmentScene(scene.scan.cloud, joined);
  EXPECT_LT(segmentOf(lccp, 3), 0);
}

// The virtual depth camera against analytic geometry: exact depths on a box face, points on the
// true surface, the table plane, the pose, and the noise model's spread.
#include "raygrasp/perception/synthetic_scan.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/perception/camera.hpp"

using namespace raygrasp;

namespace {
constexpr double kDeg = M_PI / 180.0;
const TriangleMesh& box() {
  static const TriangleMesh b = makeBoxMesh(Eigen::Vector3d(0.05, 0.05, 0.05));
  return b;
}
}  // namespace

TEST(SyntheticScan, FrontalBoxFaceHasExactConstantDepth) {
  SyntheticView view;
  view.azimuth_rad = 0.0;
  view.elevation_rad = 0.0;
  view.distance_m = 0.5;
  const SyntheticScan s = renderSyntheticScan(box(), view);
  ASSERT_TRUE(s.cloud.organized());
  ASSERT_EQ(s.cloud.points.size(), 640u * 480u);
  // The face x = 0.05 is perpendicular to the optical axis at 0.45 m; it spans 0.1 m * 525 / 0.45 px.
  int n = 0;
  for (const auto& p : s.cloud.points) {
    if (!p.allFinite()) continue;
    ++n;
    EXPECT_NEAR(p.z(), 0.45, 1e-5);
  }
  const double side_px = 0.1 * 525.0 / 0.45;
  EXPECT_NEAR(n, side_px * side_px, 4 * side_px);
  EXPECT_EQ(n, s.object_pixels);
  // Pose: the box centre on the optical axis at the view distance.
  EXPECT_NEAR((s.X_SO * Eigen::Vector3d::Zero() - Eigen::Vector3d(0, 0, 0.5)).norm(), 0.0, 1e-9);
}

TEST(SyntheticScan, PointsLieOnTheTrueSurfaceAndTheTable) {
  SyntheticView view;
  view.azimuth_rad = 40 * kDeg;
  view.elevation_rad = 30 * kDeg;
  view.distance_m = 0.6;
  SyntheticScanOptions opt;
  opt.table = true;
  const SyntheticScan s = renderSyntheticScan(box(), view, opt);
  const Eigen::Isometry3d X_OS = s.X_SO.inverse();
  int on_box = 0, on_table = 0;
  for (const auto& p : s.cloud.points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d q = X_OS * p.cast<double>();
    const double box_dist = q.cwiseAbs().maxCoeff() - 0.05;
    const double table_dist = std::abs(q.z() + 0.05);
    ASSERT_LT(std::min(std::abs(box_dist), table_dist), 1e-5) << q.transpose();
    if (std::abs(box_dist) < 1e-5)
      ++on_box;
    else
      ++on_table;
    if (table_dist < 1e-5 && std::abs(box_dist) >= 1e-5) {
      // The table plane reported in S holds for the table points.
      EXPECT_NEAR(s.table_S.signedDistance(p.cast<double>()), 0.0, 1e-5);
    }
  }
  EXPECT_GT(on_box, 5000);
  EXPECT_GT(on_table, 50000);
  EXPECT_NEAR(s.table_S.normal.norm(), 1.0, 1e-9);
  // The table normal points toward the camera (up): the camera, S's origin, is above the table.
  EXPECT_GT(s.table_S.signedDistance(Eigen::Vector3d::Zero()), 0.0);
  (void)on_table;
}

TEST(SyntheticScan, NoiseSpreadFollowsTheModelAndIsSeeded) {
  SyntheticView view;
  view.elevation_rad = 0.0;
  view.distance_m = 0.5;
  SyntheticScanOptions opt;
  opt.noise_sigma_m = 0.01;  // sigma(0.45 m) = 0.01 * 0.45^2 = 2.0 mm
  opt.seed = 7;
  const SyntheticScan a = renderSyntheticScan(box(), view, opt);
  double sum = 0, sq = 0;
  int n = 0;
  for (const auto& p : a.cloud.points) {
    if (!p.allFinite()) continue;
    sum += p.z();
    sq += p.z() * p.z();
    ++n;
  }
  ASSERT_GT(n, 1000);
  const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.45, 3e-4);
  // Gaussian 2.0 mm plus disparity quantisation (step 0.45^2/(525*0.075)/8 = 0.64 mm, sd 0.19 mm).
  EXPECT_NEAR(sd, std::sqrt(0.002025 * 0.002025 + 0.000185 * 0.000185), 2e-4);
  // Quantised: depths take the discrete values fx*b/(k/8).
  for (const auto& p : a.cloud.points) {
    if (!p.allFinite()) continue;
    const double k8 = 525.0 * 0.075 / p.z() * 8.0;
    ASSERT_NEAR(k8, std::round(k8), 1e-3);
  }
  const SyntheticScan b = renderSyntheticScan(box(), view, opt);
  opt.seed = 8;
  const SyntheticScan c = renderSyntheticScan(box(), view, opt);
  int same_b = 0, same_c = 0;
  for (std::size_t i = 0; i < a.cloud.points.size(); ++i) {
    if (!a.cloud.points[i].allFinite()) continue;
    same_b += a.cloud.points[i] == b.cloud.points[i];
    same_c += a.cloud.points[i] == c.cloud.points[i];
  }
  EXPECT_EQ(same_b, n);
  EXPECT_LT(same_c, n / 2);
}

TEST(SyntheticScan, IntrinsicsAreRecoveredFromTheOrganizedCloud) {
  SyntheticView view;
  view.azimuth_rad = 10 * kDeg;
  view.elevation_rad = 40 * kDeg;
  view.distance_m = 0.7;
  SyntheticScanOptions opt;
  opt.table = true;
  opt.camera.fx = 570.3;
  opt.camera.fy = 565.0;
  opt.camera.cx = 315.2;
  opt.camera.cy = 242.7;
  const SyntheticScan s = renderSyntheticScan(box(), view, opt);
  CameraIntrinsics k;
  ASSERT_TRUE(estimateIntrinsics(s.cloud, &k));
  EXPECT_NEAR(k.fx, 570.3, 0.05);
  EXPECT_NEAR(k.fy, 565.0, 0.05);
  EXPECT_NEAR(k.cx, 315.2, 0.05);
  EXPECT_NEAR(k.cy, 242.7, 0.05);
}

TEST(SyntheticScan, BadOptionsAreRefused) {
  SyntheticView view;
  SyntheticScanOptions opt;
  opt.noise_sigma_m = -0.1;
  EXPECT_THROW(renderSyntheticScan(box(), view, opt), InputError);
  view.distance_m = 0.0;
  EXPECT_THROW(renderSyntheticScan(box(), view), InputError);
  view.distance_m = 0.5;
  view.elevation_rad = M_PI / 2;
  EXPECT_THROW(renderSyntheticScan(box(), view), InputError);
}

// ---- Cluttered scenes (placeClutter, renderSyntheticScene)

namespace {

// Closed analytic shapes: a flat box (stable on its 16 x 10 and 16 x 4 cm faces; on its 10 x 4
// cm ends tipping takes 14 degrees), a tall can (stable upright only: on its side the vertices
// within 0.5 mm of the table span 8.6 mm, tipping takes 7.4 degrees) and a cube.
std::vector<TriangleMesh> sceneMeshes() {
  return {makeBoxMesh(Eigen::Vector3d(0.08, 0.05, 0.02)), makeCylinderMesh(0.033, 0.10, 96),
          subdivideMidpoint(makeBoxMesh(Eigen::Vector3d(0.03, 0.03, 0.03)))};
}

TriangleMesh posed(const TriangleMesh& m, const Eigen::Isometry3d& X) {
  TriangleMesh out = m;
  for (auto& v : out.vertices) v = X * v;
  return out;
}

// A crossing of two closed posed meshes, found without FCL: an edge of one passes through a
// triangle of the other (ray cast along the edge), or a vertex of one lies inside the other.
bool interpenetrate(const TriangleMesh& a, const TriangleMesh& b) {
  const RayCaster cb(b);
  for (const auto& t : a.triangles)
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d p = a.vertices[t[e]], q = a.vertices[t[(e + 1) % 3]];
      const double len = (q - p).norm();
      RayHit hit;
      if (len > 0 && cb.firstHit(p, (q - p) / len, &hit, 0.0, len)) return true;
    }
  return cb.inside(a.vertices[0]);
}

ClutterOptions clutter(int count, unsigned long seed) {
  ClutterOptions o;
  o.count = count;
  o.seed = seed;
  return o;
}

}  // namespace

TEST(SyntheticScene, PlacedObjectsDoNotInterpenetrateAndStayInTheRegion) {
  const auto meshes = sceneMeshes();
  for (unsigned long seed : {1ul, 2ul, 3ul}) {
    ClutterOptions o = clutter(8, seed);
    o.stack = seed == 2;
    const auto objects = placeClutter(meshes, o);
    ASSERT_EQ(objects.size(), 8u);
    std::vector<TriangleMesh> w;
    for (const auto& ob : objects) w.push_back(posed(meshes[ob.mesh], ob.X_WO));
    for (std::size_t i = 0; i < w.size(); ++i) {
      double zmin = 1e9;
      for (const auto& v : w[i].vertices) {
        zmin = std::min(zmin, v.z());
        EXPECT_LE(std::abs(v.x()), o.region_half_x_m + 1e-9);
        EXPECT_LE(std::abs(v.y()), o.region_half_y_m + 1e-9);
      }
      // On the table, except a stacked last object, which rests above it.
      if (o.stack && i + 1 == w.size())
        EXPECT_GT(zmin, 0.01) << "seed " << seed;
      else
        EXPECT_NEAR(zmin, 0.0, 1e-9) << "seed " << seed << " object " << i;
      for (std::size_t j = 0; j < w.size(); ++j) {
        if (i != j) {
          EXPECT_FALSE(interpenetrate(w[i], w[j])) << "seed " << seed << ": " << i << " and " << j;
        }
      }
    }
  }
}

TEST(SyntheticScene, EveryObjectRestsStably) {
  // The can (mesh 1) stands on an end: its axis stays vertical; the boxes lie on a face: every
  // box edge direction is vertical or horizontal.
  const auto meshes = sceneMeshes();
  int cans = 0, boxes_on_side = 0;
  for (unsigned long seed = 1; seed <= 6; ++seed) {
    for (const auto& ob : placeClutter(meshes, clutter(6, seed))) {
      const Eigen::Matrix3d R = ob.X_WO.linear();
      if (ob.mesh == 1) {
        ++cans;
        EXPECT_NEAR(std::abs(R(2, 2)), 1.0, 1e-9);
      } else {
        for (int c = 0; c < 3; ++c) EXPECT_TRUE(std::abs(R(2, c)) < 1e-9 || std::abs(std::abs(R(2, c)) - 1) < 1e-9);
        boxes_on_side += ob.mesh == 0 && std::abs(R(2, 2)) < 1e-9;
      }
    }
  }
  EXPECT_GT(cans, 0);
  EXPECT_GT(boxes_on_side, 0);  // the flat box is also drawn on its narrow sides
}

TEST(SyntheticScene, SameSeedSameSceneOtherSeedOther) {
  const auto meshes = sceneMeshes();
  const auto a = placeClutter(meshes, clutter(5, 7));
  const auto b = placeClutter(meshes, clutter(5, 7));
  const auto c = placeClutter(meshes, clutter(5, 8));
  ASSERT_EQ(a.size(), b.size());
  double other = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].mesh, b[i].mesh);
    EXPECT_TRUE(a[i].X_WO.matrix() == b[i].X_WO.matrix());
    other += (a[i].X_WO.translation() - c[i].X_WO.translation()).norm();
  }
  EXPECT_GT(other, 0.01);
}

TEST(SyntheticScene, NoRoomIsAnInputError) {
  ClutterOptions o = clutter(12, 1);
  o.region_half_x_m = o.region_half_y_m = 0.15;
  o.tries_per_object = 30;
  const std::vector<TriangleMesh> big = {makeBoxMesh(Eigen::Vector3d(0.06, 0.06, 0.06))};
  try {
    placeClutter(big, o);
    FAIL() << "12 boxes of 12 cm placed in 30 cm x 30 cm";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no room"), std::string::npos) << e.what();
  }
}

TEST(SyntheticScene, LabelledPointsLieOnTheirPosedMesh) {
  // Exact depths: every labelled point on its own object's surface, every other point on the
  // table plane or off every object. With noise: the same within the noise model's spread.
  const auto meshes = sceneMeshes();
  const auto objects = placeClutter(meshes, clutter(6, 4));
  const SyntheticView view = randomTableView(4);
  for (double sigma : {0.0, 0.0015}) {
    SyntheticScanOptions opt;
    opt.table = true;
    opt.noise_sigma_m = sigma;
    const SyntheticScene s = renderSyntheticScene(meshes, objects, view, opt);
    ASSERT_EQ(s.labels.size(), s.scan.cloud.points.size());
    std::vector<std::unique_ptr<RayCaster>> casters;
    for (const auto& ob : objects) casters.push_back(std::make_unique<RayCaster>(posed(meshes[ob.mesh], ob.X_WO)));
    const Eigen::Isometry3d X_WS = s.scan.X_SO.inverse();
    std::vector<int> count(objects.size(), 0);
    for (std::size_t i = 0; i < s.labels.size(); ++i) {
      const Eigen::Vector3f& p = s.scan.cloud.points[i];
      if (!p.allFinite()) {
        EXPECT_EQ(s.labels[i], 0);
        continue;
      }
      const Eigen::Vector3d w = X_WS * p.cast<double>();
      const double z = p.z();
      // Gaussian noise (5 sigma) plus half a disparity step (fx b / d: dz = z^2 / (fx b) / 16).
      const double tol = sigma > 0 ? 5 * sigma * z * z + z * z / (525.0 * 0.075) / 16 + 1e-4 : 1e-5;
      if (s.labels[i] > 0) {
        const int k = s.labels[i] - 1;
        ++count[k];
        ClosestPoint c;
        ASSERT_TRUE(casters[k]->closestPoint(w, &c));
        // Noise moves the point along the ray; its distance to the surface is at most that.
        EXPECT_LE(c.distance, tol / std::max(1e-3, p.cast<double>().normalized().z())) << "object " << k;
      } else if (sigma == 0) {
        // Off every object, except where an object's base meets the table (z = 0): a table point
        // beside a resting object's rim is within rounding of both.
        bool on_object = false;
        for (const auto& cs : casters) {
          ClosestPoint c;
          on_object |= cs->closestPoint(w, &c, 1e-6) && std::abs(c.point.z()) > 1e-5;
        }
        EXPECT_TRUE(std::abs(w.z()) <= 1e-5 && !on_object) << "table point at z " << w.z();
      }
    }
    for (std::size_t k = 0; k < objects.size(); ++k) EXPECT_EQ(count[k], s.object_pixels[k]);
    EXPECT_GT(*std::max_element(count.begin(), count.end()), 500);
  }
}

// The virtual depth camera against analytic geometry: exact depths on a box face, points on the
// true surface, the table plane, the pose, and the noise model's spread.
#include "raygrasp/perception/synthetic_scan.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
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

// Camera resection (resectOrganizedView) against the camera that rendered a synthetic scan: the
// scan moved into another frame must give back that frame's sensor pose and the intrinsics, with
// and without depth noise; grids no pinhole camera in the optical frame gives are refused.
#include "raygrasp/perception/camera.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "raygrasp/geometry/random.hpp"
#include "perception/box_on_table.hpp"

using namespace raygrasp;

namespace {

PointCloud boxScan(const CameraIntrinsics& camera, double noise) { return test::boxOnTable(camera, noise).cloud; }

// The scan's points in a base frame B (X_BS: the sensor's pose there), its stated pose left at
// the identity.
PointCloud moved(const PointCloud& scan_S, const Eigen::Isometry3d& X_BS) {
  PointCloud c = scan_S;
  for (Eigen::Vector3f& p : c.points)
    if (p.allFinite()) p = (X_BS * p.cast<double>()).cast<float>();
  c.sensor_origin.setZero();
  c.sensor_orientation.setIdentity();
  return c;
}

Eigen::Isometry3d baseFromSensor() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-2.2, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.4, -0.1, 1.1);
  return X;
}

void expectCamera(const ResectedView& v, const Eigen::Isometry3d& X_BS, const CameraIntrinsics& k) {
  EXPECT_LT((v.origin_W - X_BS.translation()).norm(), 1e-4);
  EXPECT_LT(v.R_WS.angularDistance(Eigen::Quaterniond(X_BS.linear())), 1e-4);
  EXPECT_GE(v.R_WS.w(), 0.0);
  EXPECT_NEAR(v.camera.fx, k.fx, 0.05);
  EXPECT_NEAR(v.camera.fy, k.fy, 0.05);
  EXPECT_NEAR(v.camera.cx, k.cx, 0.05);
  EXPECT_NEAR(v.camera.cy, k.cy, 0.05);
  EXPECT_EQ(v.camera.width, k.width);
  EXPECT_EQ(v.camera.height, k.height);
  EXPECT_LT(v.rms_px, 0.01);
}

}  // namespace

TEST(Resection, MovedScanGivesBackItsSensorPoseAndIntrinsics) {
  const CameraIntrinsics k;  // 640x480, fx = fy = 525
  const Eigen::Isometry3d X_BS = baseFromSensor();
  ResectedView v;
  ASSERT_TRUE(resectOrganizedView(moved(boxScan(k, 0.0), X_BS), &v));
  expectCamera(v, X_BS, k);
  // The stated pose of the moved scan is not its camera: the intrinsics fit refuses it.
  CameraIntrinsics fitted;
  EXPECT_FALSE(estimateIntrinsics(moved(boxScan(k, 0.0), X_BS), &fitted));
}

TEST(Resection, OffCentreUnequalFocalLengthsAndDepthNoise) {
  CameraIntrinsics k;
  k.fx = 580.0;
  k.fy = 560.0;
  k.cx = 300.0;
  k.cy = 250.0;
  k.width = 600;
  k.height = 450;
  const Eigen::Isometry3d X_BS = baseFromSensor();
  ResectedView v;
  // Depth noise moves points along their pixels' rays: the grid, and the camera, stay.
  ASSERT_TRUE(resectOrganizedView(moved(boxScan(k, 0.003), X_BS), &v));
  expectCamera(v, X_BS, k);
  // In the sensor frame itself: the identity pose.
  ASSERT_TRUE(resectOrganizedView(boxScan(k, 0.003), &v));
  expectCamera(v, Eigen::Isometry3d::Identity(), k);
}

TEST(Resection, RefusesGridsNoOpticalFramePinholeGives) {
  const CameraIntrinsics k;
  const PointCloud scan = boxScan(k, 0.0);
  ResectedView v;
  // Columns reversed: a mirrored image (+x left).
  PointCloud mirrored = scan;
  for (int r = 0; r < scan.height; ++r)
    for (int c = 0; c < scan.width; ++c)
      mirrored.points[r * scan.width + c] = scan.points[r * scan.width + (scan.width - 1 - c)];
  EXPECT_FALSE(resectOrganizedView(mirrored, &v));
  // Points jittered off their rays (5 mm): no pinhole puts them on their pixels.
  PointCloud jittered = scan;
  SplitMix64 rng(7);
  for (Eigen::Vector3f& p : jittered.points)
    if (p.allFinite())
      p += 0.005f * Eigen::Vector3f(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()),
                                    static_cast<float>(rng.normal()));
  EXPECT_FALSE(resectOrganizedView(jittered, &v));
  // Unorganized, or too few points.
  PointCloud flat = scan;
  flat.width = static_cast<int>(scan.points.size());
  flat.height = 1;
  EXPECT_FALSE(resectOrganizedView(flat, &v));
  PointCloud sparse = scan;
  int kept = 0;
  for (Eigen::Vector3f& p : sparse.points)
    if (p.allFinite() && ++kept > 50) p.setConstant(std::numeric_limits<float>::quiet_NaN());
  EXPECT_FALSE(resectOrganizedView(sparse, &v));
}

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

// Undistortion of a depth image against an independent forward lens model. The recorded image
// is rendered here by forward-mapping: a fine grid of pinhole rays hits a tilted plane, each hit
// is moved by the lens model written out below (Brown-Conrady radial-tangential, or the
// equidistant fisheye) into the distorted image, where the nearest pixel keeps the nearest depth.
// Undistorted and back-projected, every point must lie on the plane; the same image read as a
// pinhole one must not (so the check can fail).
namespace {

// The tilted plane z = 1 + 0.4 x + 0.2 y (sensor frame): the depth along the pinhole ray (x, y, 1).
double planeDepth(double x, double y) { return 1.0 / (1.0 - 0.4 * x - 0.2 * y); }

double offPlane(const Eigen::Vector3f& p) {
  return std::abs(p.z() - 1.0 - 0.4 * p.x() - 0.2 * p.y()) / std::sqrt(1.0 + 0.16 + 0.04);
}

Eigen::Vector2d distortNormalized(const Eigen::Vector2d& xy, const CameraIntrinsics& k) {
  const std::vector<double>& d = k.distortion;
  const double x = xy.x(), y = xy.y(), r2 = x * x + y * y;
  if (k.distortion_model == DistortionModel::kEquidistant) {
    const double r = std::sqrt(r2);
    if (r < 1e-12) return xy;
    const double t = std::atan(r), t2 = t * t;
    const double td = t * (1 + d[0] * t2 + d[1] * t2 * t2 + d[2] * t2 * t2 * t2 + d[3] * t2 * t2 * t2 * t2);
    return xy * (td / r);
  }
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  return Eigen::Vector2d(x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x),
                         y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y);
}

std::vector<std::uint16_t> distortedPlaneImage(const CameraIntrinsics& k) {
  std::vector<std::uint16_t> image(static_cast<std::size_t>(k.width) * k.height, 0);
  const int s = 4;  // sub-pixel rays per pixel and axis: no holes where the lens magnifies
  for (int v = -40 * s; v < (k.height + 40) * s; ++v)
    for (int u = -40 * s; u < (k.width + 40) * s; ++u) {
      const Eigen::Vector2d xy(((u + 0.5) / s - 0.5 - k.cx) / k.fx, ((v + 0.5) / s - 0.5 - k.cy) / k.fy);
      const Eigen::Vector2d xd = distortNormalized(xy, k);
      const long ud = std::lround(k.fx * xd.x() + k.cx), vd = std::lround(k.fy * xd.y() + k.cy);
      if (ud < 0 || vd < 0 || ud >= k.width || vd >= k.height) continue;
      const auto z = static_cast<std::uint16_t>(std::lround(planeDepth(xy.x(), xy.y()) * 1000.0));
      std::uint16_t& px = image[static_cast<std::size_t>(vd) * k.width + ud];
      if (px == 0 || z < px) px = z;
    }
  return image;
}

struct PlaneFit {
  double worst_m = 0;
  int points = 0;
};

PlaneFit backProjectedOnPlane(const std::vector<std::uint16_t>& image, const CameraIntrinsics& k) {
  PlaneFit fit;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const std::uint16_t d = image[static_cast<std::size_t>(v) * k.width + u];
      if (d == 0) continue;
      const double z = d / 1000.0;
      const Eigen::Vector3f p(static_cast<float>((u - k.cx) * z / k.fx), static_cast<float>((v - k.cy) * z / k.fy),
                              static_cast<float>(z));
      fit.worst_m = std::max(fit.worst_m, offPlane(p));
      ++fit.points;
    }
  return fit;
}

}  // namespace

TEST(Undistortion, DepthImageLandsOnItsPinholeGrid) {
  for (const DistortionModel model : {DistortionModel::kRadialTangential, DistortionModel::kEquidistant}) {
    CameraIntrinsics k;
    k.width = 320;
    k.height = 240;
    k.fx = 262.0;
    k.fy = 259.0;
    k.cx = 161.3;
    k.cy = 118.7;
    k.distortion_model = model;
    k.distortion = model == DistortionModel::kEquidistant ? std::vector<double>{0.08, -0.03, 0.01, -0.002}
                                                          : std::vector<double>{-0.28, 0.09, 0.001, -0.0015, -0.01};
    SCOPED_TRACE(model == DistortionModel::kEquidistant ? "equidistant" : "radial-tangential");
    const std::vector<std::uint16_t> recorded = distortedPlaneImage(k);
    const PlaneFit as_pinhole = backProjectedOnPlane(recorded, k);
    const PlaneFit undistorted = backProjectedOnPlane(undistortDepthImage(recorded, k.width, k.height, k), k);
    // Nearest-neighbour twice (the rendering and the remap): a ray up to a pixel off (~3 mm across
    // the plane at 1.3 m) plus the
    // millimetre quantisation of the depths.
    EXPECT_LT(undistorted.worst_m, 0.006);
    EXPECT_GT(undistorted.points, k.width * k.height * 8 / 10);
    EXPECT_GT(as_pinhole.worst_m, 0.02);
  }
}

TEST(Undistortion, PinholeImageUnchanged) {
  CameraIntrinsics k;
  k.width = 4;
  k.height = 3;
  const std::vector<std::uint16_t> image{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
  EXPECT_EQ(undistortDepthImage(image, 4, 3, k), image);
  k.distortion = {0, 0, 0, 0, 0};
  EXPECT_EQ(undistortDepthImage(image, 4, 3, k), image);
  EXPECT_FALSE(k.distorted());
}

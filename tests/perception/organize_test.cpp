// organizeSingleView against the camera that rendered the scan: an organized synthetic scan with
// its NaNs dropped and its points shuffled must come back on its own pixel grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/random.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"
#include "perception/box_on_table.hpp"

using namespace raygrasp;

namespace {

using test::boxOnTable;

// The finite points of an organized cloud in a seeded random order, with their pixels; only
// those in the image window [u0, u1) x [v0, v1).
struct Unorganized {
  PointCloud cloud;
  std::vector<Eigen::Vector2i> pixel;
};

Unorganized dropStructure(const PointCloud& organized, int u0, int v0, int u1, int v1, unsigned long seed) {
  std::vector<int> idx;
  for (int v = v0; v < v1; ++v)
    for (int u = u0; u < u1; ++u) {
      const int i = v * organized.width + u;
      if (organized.points[i].allFinite()) idx.push_back(i);
    }
  SplitMix64 rng(seed);
  for (std::size_t i = idx.size(); i > 1; --i) std::swap(idx[i - 1], idx[rng.index(static_cast<int>(i))]);
  Unorganized out;
  out.cloud.width = static_cast<int>(idx.size());
  out.cloud.height = 1;
  out.cloud.sensor_origin = organized.sensor_origin;
  out.cloud.sensor_orientation = organized.sensor_orientation;
  for (int i : idx) {
    out.cloud.points.push_back(organized.points[i]);
    out.pixel.emplace_back(i % organized.width, i / organized.width);
  }
  return out;
}

// Every point of `u` sits at its original pixel, shifted by the window's corner.
void expectSamePixels(const OrganizeResult& r, const Unorganized& u, int du, int dv) {
  ASSERT_TRUE(r.ok) << r.reason;
  std::size_t found = 0;
  for (std::size_t k = 0; k < u.cloud.points.size(); ++k) {
    const int x = u.pixel[k].x() - du, y = u.pixel[k].y() - dv;
    ASSERT_TRUE(x >= 0 && y >= 0 && x < r.organized.width && y < r.organized.height);
    found += r.organized.points[y * r.organized.width + x] == u.cloud.points[k];
  }
  EXPECT_EQ(found, u.cloud.points.size());
  const std::size_t finite = std::count_if(r.organized.points.begin(), r.organized.points.end(),
                                           [](const Eigen::Vector3f& p) { return p.allFinite(); });
  EXPECT_EQ(finite, u.cloud.points.size());
}

// The image has `camera`'s focal lengths, its principal point shifted by the window's corner (the
// smallest pixel of u's points), and every point at its pixel.
void expectRenderingCamera(const OrganizeResult& r, const CameraIntrinsics& camera, const Unorganized& u) {
  ASSERT_TRUE(r.ok) << r.reason;
  int umin = camera.width, vmin = camera.height;
  for (const auto& p : u.pixel) umin = std::min(umin, p.x()), vmin = std::min(vmin, p.y());
  EXPECT_NEAR(r.camera.fx, camera.fx, 1e-3 * camera.fx);
  EXPECT_NEAR(r.camera.fy, camera.fy, 1e-3 * camera.fy);
  EXPECT_NEAR(r.camera.cx, camera.cx - umin, 0.05);
  EXPECT_NEAR(r.camera.cy, camera.cy - vmin, 0.05);
  expectSamePixels(r, u, umin, vmin);
}

}  // namespace

TEST(OrganizeSingleView, RecoversTheRenderingCameraOfAShuffledScan) {
  const CameraIntrinsics camera;  // 640 x 480, fx = fy = 525
  const SyntheticScan s = boxOnTable(camera, 0.002);
  const Unorganized u = dropStructure(s.cloud, 0, 0, camera.width, camera.height, 3);
  const OrganizeResult r = organizeSingleView(u.cloud);
  expectRenderingCamera(r, camera, u);
  EXPECT_EQ(r.hidden_fraction, 0.0);
  EXPECT_EQ(r.merged_fraction, 0.0);
}

TEST(OrganizeSingleView, RecoversAnOffCentreCropOfACameraWithUnequalFocalLengths) {
  CameraIntrinsics camera;
  camera.fx = 570.0;
  camera.fy = 548.0;
  camera.cx = 331.2;
  camera.cy = 230.7;
  const SyntheticScan s = boxOnTable(camera, 0.0);
  const Unorganized u = dropStructure(s.cloud, 350, 40, 640, 300, 9);  // right half, upper part
  ASSERT_GT(u.cloud.points.size(), 10000u);
  expectRenderingCamera(organizeSingleView(u.cloud), camera, u);
}

TEST(OrganizeSingleView, RefusesScatteredPoints) {
  const SyntheticScan s = boxOnTable(CameraIntrinsics{}, 0.0);
  Unorganized u = dropStructure(s.cloud, 0, 0, 640, 480, 5);
  // Each point moved sideways by up to half a pixel: a voxel-downsampled or laser cloud.
  SplitMix64 rng(11);
  for (auto& p : u.cloud.points) {
    const float z = p.z();
    p.x() += static_cast<float>(rng.uniform(-0.5, 0.5) * z / 525.0);
    p.y() += static_cast<float>(rng.uniform(-0.5, 0.5) * z / 525.0);
  }
  const OrganizeResult r = organizeSingleView(u.cloud);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("grid"), std::string::npos) << r.reason;
}

TEST(OrganizeSingleView, RefusesACloudFromTwoViewpoints) {
  const SyntheticScan s = boxOnTable(CameraIntrinsics{}, 0.0);
  Unorganized u = dropStructure(s.cloud, 0, 0, 640, 480, 5);
  // A tenth of the points again, 10 cm farther along their own rays: on the same pixels, behind.
  const std::size_t n = u.cloud.points.size();
  for (std::size_t i = 0; i < n; i += 10) {
    const Eigen::Vector3f p = u.cloud.points[i];
    u.cloud.points.push_back(p * (1.0f + 0.1f / p.norm()));
  }
  u.cloud.width = static_cast<int>(u.cloud.points.size());
  const OrganizeResult r = organizeSingleView(u.cloud);
  EXPECT_FALSE(r.ok);
  EXPECT_NEAR(r.hidden_fraction, 1.0 / 11.0, 0.01);
  OrganizeOptions lenient;
  lenient.max_hidden_fraction = 0.2;
  const OrganizeResult kept = organizeSingleView(u.cloud, lenient);
  ASSERT_TRUE(kept.ok) << kept.reason;
  // Each pixel keeps its nearest point: the shifted copies are all gone.
  const std::size_t finite = std::count_if(kept.organized.points.begin(), kept.organized.points.end(),
                                           [](const Eigen::Vector3f& p) { return p.allFinite(); });
  EXPECT_EQ(finite, n);
}

TEST(OrganizeSingleView, RefusesOrganizedCloudsAndPointsBehindTheSensor) {
  const SyntheticScan s = boxOnTable(CameraIntrinsics{}, 0.0);
  EXPECT_FALSE(organizeSingleView(s.cloud).ok);
  Unorganized u = dropStructure(s.cloud, 0, 0, 640, 480, 5);
  u.cloud.points.push_back(Eigen::Vector3f(0.1f, 0.0f, -0.5f));
  u.cloud.width = static_cast<int>(u.cloud.points.size());
  const OrganizeResult r = organizeSingleView(u.cloud);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("behind the sensor"), std::string::npos) << r.reason;
}

TEST(OrganizeSingleView, RefusesGridsOverThePixelCapAndDegenerateClouds) {
  const SyntheticScan s = boxOnTable(CameraIntrinsics{}, 0.0);
  const Unorganized u = dropStructure(s.cloud, 0, 0, 640, 480, 5);
  OrganizeOptions small;
  small.max_pixels = 1000;
  const OrganizeResult r = organizeSingleView(u.cloud, small);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.reason.find("larger than 1000 pixels"), std::string::npos) << r.reason;
  // The same point 200 times, and 200 points on one ray-plane line: no grid, no crash.
  PointCloud same, line;
  for (int i = 0; i < 200; ++i) {
    same.points.emplace_back(0.1f, 0.2f, 1.0f);
    line.points.emplace_back(0.001f * static_cast<float>(i), 0.0f, 1.0f);
  }
  same.width = line.width = 200;
  EXPECT_FALSE(organizeSingleView(same).ok);
  EXPECT_FALSE(organizeSingleView(line).ok);
}

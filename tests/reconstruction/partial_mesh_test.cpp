// Partial meshes against analytic geometry: a synthetic box scan (organized), a depth step (no
// shadow faces, organized and scattered), and an unorganized spherical cap (the viewpoint
// Delaunay triangulation).
#include "raygrasp/reconstruction/partial_mesh.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/perception/segmentation.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

using namespace raygrasp;

namespace {
double area(const TriangleMesh& m) {
  double a = 0;
  for (const auto& t : m.triangles)
    a += 0.5 * (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm();
  return a;
}
Eigen::Vector3d faceNormal(const TriangleMesh& m, const Eigen::Vector3i& t) {
  return (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).normalized();
}
// The box both scan tests look at, on a table, from azimuth 0.4, elevation 0.6, 0.7 m.
const Eigen::Vector3d kBoxHalf(0.04, 0.03, 0.06);
SyntheticScan boxOnTableScan(double noise_sigma_m, unsigned long seed = 1) {
  SyntheticView view;
  view.azimuth_rad = 0.4;
  view.elevation_rad = 0.6;
  view.distance_m = 0.7;
  SyntheticScanOptions opt;
  opt.table = true;
  opt.noise_sigma_m = noise_sigma_m;
  opt.seed = seed;
  return renderSyntheticScan(makeBoxMesh(kBoxHalf), view, opt);
}
}  // namespace

TEST(PartialMesh, SyntheticBoxScanGivesTheVisibleFacesFacingTheSensor) {
  const Eigen::Vector3d half = kBoxHalf;
  const SyntheticScan s = boxOnTableScan(0.0);
  const SceneSegmentation seg = segmentScene(s.cloud);
  ASSERT_EQ(seg.objects.size(), 1u);
  PartialMeshOptions raw;
  raw.smoothing_iterations = 0;  // exact depths: the vertices are the measured points
  const TriangleMesh m = buildPartialMesh(seg.objects[0].cloud, raw);
  ASSERT_GT(m.triangles.size(), 1000u);
  const Eigen::Isometry3d X_OS = s.X_SO.inverse();
  for (const auto& v : m.vertices) {
    const Eigen::Vector3d q = X_OS * v;
    ASSERT_NEAR((q.cwiseAbs() - half).maxCoeff(), 0.0, 1e-4) << q.transpose();
  }
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d c = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0;
    ASSERT_GT(faceNormal(m, t).dot(-c.normalized()), 0.0);  // sensor at the origin of S
    // No face bridges the box and anything behind it: centroids stay on the surface.
    const Eigen::Vector3d q = X_OS * c;
    ASSERT_LT(std::abs((q.cwiseAbs() - half).maxCoeff()), 0.004) << q.transpose();
  }
  // Visible: the +x, +y and top faces, minus the strip within min_height of the table.
  const double visible =
      4 * (half.y() * half.z() + half.x() * half.z() + half.x() * half.y()) - 2 * (half.x() + half.y()) * 0.008;
  EXPECT_GT(area(m), 0.85 * visible);
  EXPECT_LT(area(m), 1.02 * visible);
}

TEST(PartialMesh, DepthStepHasNoShadowFaces) {
  PointCloud c;
  c.width = 40;
  c.height = 30;
  for (int v = 0; v < c.height; ++v)
    for (int u = 0; u < c.width; ++u) {
      const double z = u < 20 ? 0.5 : 0.6;
      c.points.emplace_back(static_cast<float>((u - 19.5) * z / 525.0), static_cast<float>((v - 14.5) * z / 525.0),
                            static_cast<float>(z));
    }
  c.points[5 * 40 + 5].setConstant(std::numeric_limits<float>::quiet_NaN());
  const TriangleMesh m = buildPartialMesh(c);
  ASSERT_GT(m.triangles.size(), 1500u);
  for (const auto& t : m.triangles) {
    const double z0 = m.vertices[t[0]].z(), z1 = m.vertices[t[1]].z(), z2 = m.vertices[t[2]].z();
    ASSERT_LT(std::max({z0, z1, z2}) - std::min({z0, z1, z2}), 1e-6) << "a face bridges the depth step";
  }
  EXPECT_LE(m.vertices.size(), 40u * 30u - 1u);  // the NaN pixel is not a vertex
  // Two flat patches, about (20 px * z / f)^2 ... minus the NaN hole.
  const double a = area(m);
  const double px5 = 0.5 / 525.0, px6 = 0.6 / 525.0;
  EXPECT_NEAR(a, 19 * 29 * px5 * px5 + 19 * 29 * px6 * px6, 0.1 * a);
}

TEST(PartialMesh, UnorganizedCapIsTriangulatedFromTheViewpoint) {
  // A spherical cap of radius 5 cm facing a sensor at the origin, 0.5 m away.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  PointCloud c;
  const Eigen::Vector3d centre(0, 0, 0.55);
  const double R = 0.05;
  while (c.points.size() < 3000) {
    Eigen::Vector3d d(U(rng), U(rng), U(rng));
    if (d.norm() > 1 || d.norm() < 0.1) continue;
    d.normalize();
    if (d.z() > -0.5) continue;  // the cap facing the sensor (polar angle < 60 deg)
    c.points.push_back((centre + R * d).cast<float>());
  }
  c.width = static_cast<int>(c.points.size());
  PartialMeshOptions raw;
  raw.smoothing_iterations = 0;
  const TriangleMesh m = buildPartialMesh(c, raw);
  ASSERT_GT(m.triangles.size(), 2000u);
  for (const auto& v : m.vertices) ASSERT_NEAR((v - centre).norm(), R, 1e-5);
  int facing = 0;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d mid = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0;
    facing += faceNormal(m, t).dot(-mid) > 0;
  }
  EXPECT_EQ(facing, static_cast<int>(m.triangles.size()));
  const double cap = 2 * M_PI * R * R * (1 - std::cos(M_PI / 3));
  EXPECT_GT(area(m), 0.95 * cap);  // the random boundary cuts a little off
  EXPECT_LT(area(m), 1.0 * cap);   // inscribed triangles
}

// Scattered points on two planes at different depths whose images meet along a line, seen from
// the origin: no face of the viewpoint triangulation bridges the step, and each plane is covered
// but for its ragged border.
TEST(PartialMesh, UnorganizedDepthStepHasNoBridgingFaces) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  PointCloud c;
  for (int i = 0; i < 4000; ++i) {
    const bool near = i % 2 == 0;
    const double z = near ? 0.5 : 0.6;
    const double a = near ? -0.2 + 0.1 * U(rng) : -0.1 + 0.1 * U(rng);  // image x / z: adjacent strips
    const double b = -0.1 + 0.2 * U(rng);
    c.points.emplace_back(static_cast<float>(a * z), static_cast<float>(b * z), static_cast<float>(z));
  }
  c.width = static_cast<int>(c.points.size());
  PartialMeshOptions raw;
  raw.smoothing_iterations = 0;
  const TriangleMesh m = buildPartialMesh(c, raw);
  ASSERT_GT(m.triangles.size(), 3000u);
  double a_near = 0, a_far = 0;
  for (const auto& t : m.triangles) {
    const double z0 = m.vertices[t[0]].z(), z1 = m.vertices[t[1]].z(), z2 = m.vertices[t[2]].z();
    ASSERT_LT(std::max({z0, z1, z2}) - std::min({z0, z1, z2}), 1e-6) << "a face bridges the depth step";
    const double a = 0.5 * (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm();
    (z0 < 0.55 ? a_near : a_far) += a;
  }
  // Each strip covers 0.1 x 0.2 of the image plane: 0.02 z^2 of its plane.
  EXPECT_NEAR(a_near, 0.02 * 0.25, 0.1 * 0.02 * 0.25);
  EXPECT_NEAR(a_far, 0.02 * 0.36, 0.1 * 0.02 * 0.36);
}

// Taubin smoothing takes sensor noise off a synthetic box scan: the vertices come closer to the
// true faces (analytic distance), and the silhouette does not shrink below the box's footprint
// (the top face is seen whole, so the seen extent is the box's). Three noise realisations.
TEST(PartialMesh, SmoothingBringsNoisyVerticesToTheTrueSurface) {
  const Eigen::Vector3d half = kBoxHalf;
  const double footprint_diagonal = 2 * half.head<2>().norm();
  for (unsigned long seed : {5ul, 6ul, 7ul}) {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    const SyntheticScan s = boxOnTableScan(0.004, seed);
    const SceneSegmentation seg = segmentScene(s.cloud);
    ASSERT_EQ(seg.objects.size(), 1u);
    const Eigen::Isometry3d X_OS = s.X_SO.inverse();
    auto stats = [&](int iterations, double* rms, double* extent) {
      PartialMeshOptions o;
      o.smoothing_iterations = iterations;
      const TriangleMesh m = buildPartialMesh(seg.objects[0].cloud, o);
      ASSERT_GT(m.triangles.size(), 1000u);
      double sum = 0;
      Eigen::AlignedBox3d box;
      for (const auto& v : m.vertices) {
        const Eigen::Vector3d q = X_OS * v;
        const double d = (q.cwiseAbs() - half).maxCoeff();  // distance to the nearest face (off the edges)
        sum += d * d;
        box.extend(q);
      }
      *rms = std::sqrt(sum / m.vertices.size());
      *extent = box.sizes().head<2>().norm();
    };
    double rms_raw, rms_smooth, extent_raw, extent_smooth;
    stats(0, &rms_raw, &extent_raw);
    stats(5, &rms_smooth, &extent_smooth);
    EXPECT_GT(rms_raw, 4e-4);
    EXPECT_LT(rms_smooth, 0.7 * rms_raw) << rms_raw;
    EXPECT_GT(extent_smooth, 0.97 * footprint_diagonal) << "raw extent " << extent_raw;
  }
}

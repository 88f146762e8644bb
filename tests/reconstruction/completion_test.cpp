// Symmetry completion of a synthetic cylinder on a table: the chosen plane passes through the
// true axis and the mirrored surface lies on the true (unseen) back; contradicting evidence makes
// it fall back to the partial model.
#include "raygrasp/reconstruction/completion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"
#include "raygrasp/reconstruction/partial_mesh.hpp"

using namespace raygrasp;

namespace {
constexpr double kR = 0.035, kH = 0.11;

struct Scene {
  SyntheticScan scan;
  SceneSegmentation seg;
  TriangleMesh partial;
  std::vector<Eigen::Vector3f> points;
};

Scene cylinderScene(double noise, double azimuth) {
  Scene s;
  SyntheticView view;
  view.azimuth_rad = azimuth;
  view.elevation_rad = 0.55;
  view.distance_m = 0.65;
  SyntheticScanOptions opt;
  opt.table = true;
  opt.noise_sigma_m = noise;
  s.scan = renderSyntheticScan(makeCylinderMesh(kR, kH, 96), view, opt);
  s.seg = segmentScene(s.scan.cloud);
  EXPECT_EQ(s.seg.objects.size(), 1u);
  if (s.seg.objects.empty()) return s;
  s.partial = buildPartialMesh(s.seg.objects[0].cloud);
  for (int i : s.seg.objects[0].indices) s.points.push_back(s.seg.cloud.points[i]);
  return s;
}

CompletionEvidence imageEvidence(const Scene& s) {
  CompletionEvidence ev;
  ev.scan = &s.seg.cloud;
  ev.camera = CameraIntrinsics{};  // the synthetic camera: 525, 525, 319.5, 239.5
  ev.has_camera = true;
  return ev;
}
}  // namespace

class CylinderCompletion : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(CylinderCompletion, MirroredBackLiesOnTheTrueCylinder) {
  const auto [noise, azimuth] = GetParam();
  const Scene s = cylinderScene(noise, azimuth);
  ASSERT_FALSE(s.partial.triangles.empty());
  const CompletionResult r =
      completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), imageEvidence(s));
  ASSERT_TRUE(r.completed) << r.reason;
  EXPECT_GT(r.hypotheses, 20);
  ASSERT_EQ(r.completed_triangles.size(), r.mesh.triangles.size());
  EXPECT_GT(r.mesh.triangles.size(), 2 * s.partial.triangles.size());  // plus the seam strip
  const Eigen::Isometry3d X_OS = s.scan.X_SO.inverse();
  // The plane is vertical (normal in the table plane) and passes within 6 mm of the axis.
  EXPECT_NEAR(r.plane_normal.dot(s.seg.plane.normal), 0.0, 1e-6);
  const Eigen::Vector3d axis_point = s.scan.X_SO * Eigen::Vector3d::Zero();
  EXPECT_LT(std::abs((axis_point - r.plane_point).dot(r.plane_normal)), 0.006);
  // Mirrored vertices lie on the true surface (side wall or top cap): within 4 mm.
  std::size_t on_back = 0;
  const std::size_t nv = s.partial.vertices.size();
  for (std::size_t i = nv; i < r.mesh.vertices.size(); ++i) {
    const Eigen::Vector3d q = X_OS * r.mesh.vertices[i];
    const double radial = std::hypot(q.x(), q.y());
    const double d_side = std::abs(radial - kR), d_top = std::abs(q.z() - kH / 2) + std::max(0.0, radial - kR);
    ASSERT_LT(std::min(d_side, d_top), 0.004 + 3 * noise) << q.transpose();
    // Mirrored points are on the far side of the axis from the sensor.
    const Eigen::Vector3d s_O = X_OS * Eigen::Vector3d::Zero();
    on_back += Eigen::Vector2d(q.x(), q.y()).dot(Eigen::Vector2d(s_O.x(), s_O.y())) < 0;
  }
  EXPECT_GT(on_back, (r.mesh.vertices.size() - nv) * 8 / 10);
  // Flags: partial triangles 0, mirrored 1.
  for (std::size_t t = 0; t < r.mesh.triangles.size(); ++t)
    ASSERT_EQ(r.completed_triangles[t], t < s.partial.triangles.size() ? 0 : 1);
}

INSTANTIATE_TEST_SUITE_P(Views, CylinderCompletion,
                         ::testing::Values(std::make_pair(0.0, 0.3), std::make_pair(0.002, 2.0)),
                         [](const auto& info) {  // noise in um, view azimuth in mrad
                           return "noise" + std::to_string(static_cast<int>(info.param.first * 1e6)) + "um_az" +
                                  std::to_string(static_cast<int>(info.param.second * 1e3)) + "mrad";
                         });

TEST(Completion, ContradictingEvidenceFallsBackToThePartialModel) {
  const Scene s = cylinderScene(0.0, 0.3);
  ASSERT_FALSE(s.partial.triangles.empty());
  // A "scan" that saw a wall 3 m away in every pixel: any mirrored point would have been seen.
  PointCloud far = s.seg.cloud;
  for (int v = 0; v < far.height; ++v)
    for (int u = 0; u < far.width; ++u)
      far.points[v * far.width + u] = (CameraIntrinsics{}.rayDirection(u, v) * 3.0).cast<float>();
  CompletionEvidence ev;
  ev.scan = &far;
  ev.has_camera = true;
  const CompletionResult r = completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), ev);
  EXPECT_FALSE(r.completed);
  EXPECT_FALSE(r.reason.empty());
  EXPECT_EQ(r.mesh.triangles.size(), s.partial.triangles.size());
  for (auto f : r.completed_triangles) EXPECT_EQ(f, 0);
  EXPECT_GT(r.violation, 0.5);
}

TEST(Completion, BadOptionsAreRefused) {
  CompletionOptions o;
  o.offset_step_m = 0;
  EXPECT_THROW(o.validate(), InputError);
  o = CompletionOptions{};
  o.max_violation = 2;
  EXPECT_THROW(o.validate(), InputError);
}

// The convex planning model: a cube's corners plus points inside and on its faces give the closed,
// outward cube (volume, area, closedness from the independent mass-property code).
TEST(ConvexModel, HullOfACubeWithInnerPointsIsTheClosedOutwardCube) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 8; ++i) pts.emplace_back(0.1 * (i & 1), 0.1 * ((i >> 1) & 1), 0.1 * ((i >> 2) & 1));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 0.1);
  for (int i = 0; i < 200; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  for (int i = 0; i < 50; ++i) pts.emplace_back(u(rng), u(rng), 0.1);  // on the top face
  std::vector<int> src;
  const TriangleMesh hull = convexHullMesh(pts, &src);
  const MeshProperties p = computeMassProperties(hull);
  EXPECT_TRUE(p.closed);
  EXPECT_NEAR(p.volume_m3, 1e-3, 1e-9);  // positive: outward winding
  EXPECT_NEAR(p.area_m2, 0.06, 1e-9);
  ASSERT_EQ(src.size(), hull.vertices.size());
  for (std::size_t v = 0; v < hull.vertices.size(); ++v) EXPECT_EQ((hull.vertices[v] - pts[src[v]]).norm(), 0.0);
}

TEST(ConvexModel, FlagsHullFacesOverUnseenSpaceAsCompleted) {
  // "Seen": the bottom face's corners; "mirrored": the top corners. Only the bottom (two
  // triangles, all vertices seen, edges 10 cm <= 20 cm) counts as seen.
  CompletionResult c;
  for (int i = 0; i < 8; ++i) c.mesh.vertices.emplace_back(0.1 * (i & 1), 0.1 * ((i >> 1) & 1), 0.1 * ((i >> 2) & 1));
  const CompletionResult m = convexModel(c, 4, 0.2);
  ASSERT_EQ(m.completed_triangles.size(), m.mesh.triangles.size());
  int seen = 0;
  for (std::size_t t = 0; t < m.mesh.triangles.size(); ++t)
    if (!m.completed_triangles[t]) {
      ++seen;
      for (int j = 0; j < 3; ++j) EXPECT_EQ(m.mesh.vertices[m.mesh.triangles[t][j]].z(), 0.0);
    }
  EXPECT_EQ(seen, 2);
  const CompletionResult short_edges = convexModel(c, 4, 0.05);  // every edge 10 cm > 5 cm: nothing seen
  EXPECT_EQ(std::count(short_edges.completed_triangles.begin(), short_edges.completed_triangles.end(), 0), 0);
}

TEST(ConvexModel, RefusesFlatOrTooFewPoints) {
  EXPECT_THROW(convexHullMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}), InputError);
  EXPECT_THROW(convexHullMesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.5, 0}}), InputError);
}

namespace {
// An open cup standing on z = 0 (outward CCW winding): outer wall, rim annulus, inner wall
// (facing the axis), inner floor at floor_m and the outer bottom.
TriangleMesh makeCupMesh(double r_out, double r_in, double height, double floor_m, int segments) {
  TriangleMesh m;
  auto ring = [&](double r, double z) {
    const int first = static_cast<int>(m.vertices.size());
    for (int i = 0; i < segments; ++i) {
      const double a = 2.0 * M_PI * i / segments;
      m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
    return first;
  };
  const int ob = ring(r_out, 0.0), ot = ring(r_out, height), it = ring(r_in, height), ib = ring(r_in, floor_m);
  m.vertices.emplace_back(0, 0, 0);
  const int cb = static_cast<int>(m.vertices.size()) - 1;
  m.vertices.emplace_back(0, 0, floor_m);
  const int cf = static_cast<int>(m.vertices.size()) - 1;
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    m.triangles.emplace_back(ob + i, ob + j, ot + j);  // outer wall, normal outward
    m.triangles.emplace_back(ob + i, ot + j, ot + i);
    m.triangles.emplace_back(ot + i, ot + j, it + j);  // rim, normal up
    m.triangles.emplace_back(ot + i, it + j, it + i);
    m.triangles.emplace_back(it + i, it + j, ib + j);  // inner wall, normal toward the axis
    m.triangles.emplace_back(it + i, ib + j, ib + i);
    m.triangles.emplace_back(ib + i, ib + j, cf);      // inner floor, normal up
    m.triangles.emplace_back(ob + j, ob + i, cb);      // bottom, normal down
  }
  return m;
}

// First hit of the segment a -> b with a completed triangle (Moller-Trumbore), as a fraction
// of its length; 2 if none.
double firstCompletedHit(const CompletionResult& r, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  double best = 2.0;
  for (std::size_t t = 0; t < r.mesh.triangles.size(); ++t) {
    if (!r.completed_triangles[t]) continue;
    const Eigen::Vector3d& v0 = r.mesh.vertices[r.mesh.triangles[t][0]];
    const Eigen::Vector3d e1 = r.mesh.vertices[r.mesh.triangles[t][1]] - v0;
    const Eigen::Vector3d e2 = r.mesh.vertices[r.mesh.triangles[t][2]] - v0;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-18) continue;
    const Eigen::Vector3d s = a - v0;
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const double f = e2.dot(q) / det;
    if (f > 0 && f < best) best = f;
  }
  return best;
}
}  // namespace

// The sensor looks down into an open cup and sees its far inner wall through the opening. The
// seam that joins the seen surface to its mirror image must not close the opening with a lid
// (nor fill any gap the sensor saw through): no completed triangle lies between the sensor and
// a seen point.
TEST(Completion, TheSeamDoesNotCloseWhatTheSensorSawThrough) {
  constexpr double kOut = 0.04, kIn = 0.037, kHeight = 0.1;
  const TriangleMesh cup = makeCupMesh(kOut, kIn, kHeight, 0.006, 96);
  SyntheticView view;
  view.azimuth_rad = 0.4;
  view.elevation_rad = 0.7;
  view.distance_m = 0.6;
  SyntheticScanOptions opt;
  opt.table = true;
  const SyntheticScan scan = renderSyntheticScan(cup, view, opt);
  const SceneSegmentation seg = segmentScene(scan.cloud);
  ASSERT_EQ(seg.objects.size(), 1u);
  const TriangleMesh partial = buildPartialMesh(seg.objects[0].cloud);
  std::vector<Eigen::Vector3f> points;
  for (int i : seg.objects[0].indices) points.push_back(seg.cloud.points[i]);
  CompletionEvidence ev;
  ev.scan = &seg.cloud;
  ev.has_camera = true;
  const CompletionResult r = completeBySymmetry(partial, points, seg.plane, Eigen::Vector3d::Zero(), ev);
  ASSERT_TRUE(r.completed) << r.reason;
  // Seen points inside the opening (the far inner wall, seen over the near rim).
  const Eigen::Isometry3d X_OS = scan.X_SO.inverse();
  int inside = 0, blocked = 0;
  for (std::size_t i = 0; i < points.size(); i += 7) {
    const Eigen::Vector3d p = points[i].cast<double>();
    const Eigen::Vector3d q = X_OS * p;
    if (std::hypot(q.x(), q.y()) > 0.5 * (kIn + kOut) || q.z() > kHeight - 0.004) continue;
    ++inside;
    // The segment from the sensor to 5 mm before the point.
    const Eigen::Vector3d stop = p - 0.005 * p.normalized();
    if (firstCompletedHit(r, Eigen::Vector3d::Zero(), stop) <= 1.0) ++blocked;
  }
  ASSERT_GT(inside, 50);
  EXPECT_EQ(blocked, 0) << blocked << " of " << inside << " seen points inside the cup are hidden by completed surface";
}

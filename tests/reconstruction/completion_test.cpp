// Symmetry completion of a synthetic cylinder on a table: the chosen plane passes through the
// true axis and the mirrored surface lies on the true (unseen) back; contradicting evidence makes
// it fall back to the partial model.
#include "raygrasp/reconstruction/completion.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/reconstruction/alpha_wrap.hpp"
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

// Segments the scene's scan and meshes its one object: the partial mesh and its points.
bool segmentTheObject(Scene* s) {
  s->seg = segmentScene(s->scan.cloud);
  EXPECT_EQ(s->seg.objects.size(), 1u);
  if (s->seg.objects.empty()) return false;
  s->partial = buildPartialMesh(s->seg.objects[0].cloud);
  for (int i : s->seg.objects[0].indices) s->points.push_back(s->seg.cloud.points[i]);
  return true;
}

// `mesh` standing on a table, seen from (azimuth, elevation) at `distance_m` (`opt.table` is set).
SyntheticScan scanOnTable(const TriangleMesh& mesh, double azimuth_rad, double elevation_rad, double distance_m,
                          SyntheticScanOptions opt = {}) {
  SyntheticView view;
  view.azimuth_rad = azimuth_rad;
  view.elevation_rad = elevation_rad;
  view.distance_m = distance_m;
  opt.table = true;
  return renderSyntheticScan(mesh, view, opt);
}

Scene cylinderScene(double noise, double azimuth, std::uint64_t seed = 1) {
  Scene s;
  SyntheticScanOptions opt;
  opt.noise_sigma_m = noise;
  opt.seed = seed;
  s.scan = scanOnTable(makeCylinderMesh(kR, kH, 96), azimuth, 0.55, 0.65, opt);
  segmentTheObject(&s);
  return s;
}

// A box of half extents `half` on the table, from `azimuth` (elevation 0.6, 0.7 m, no noise).
Scene boxScene(const Eigen::Vector3d& half, double azimuth) {
  Scene s;
  s.scan = scanOnTable(makeBoxMesh(half), azimuth, 0.6, 0.7);
  segmentTheObject(&s);
  return s;
}

CompletionEvidence imageEvidence(const Scene& s) {
  CompletionEvidence ev;
  ev.scan = &s.seg.cloud;
  ev.camera = CameraIntrinsics{};  // the synthetic camera: 525, 525, 319.5, 239.5
  ev.has_camera = true;
  return ev;
}

// The image evidence with a table that does not hold the object: a 20 cm square 1 m to its side,
// so every symmetry hypothesis is rejected off the table.
CompletionEvidence evidenceWithTableAside(const Scene& s) {
  CompletionEvidence ev = imageEvidence(s);
  const Eigen::Vector3d c = s.scan.X_SO * Eigen::Vector3d::Zero();
  const Eigen::Vector3d up = s.seg.plane.normal, side = up.unitOrthogonal(), side2 = up.cross(side);
  const Eigen::Vector3d far = c - s.seg.plane.signedDistance(c) * up + 1.0 * side;
  ev.table_polygon = {far - 0.1 * side - 0.1 * side2, far + 0.1 * side - 0.1 * side2, far + 0.1 * side + 0.1 * side2,
                      far - 0.1 * side + 0.1 * side2};
  return ev;
}

void expectMirroredBackOnTheCylinder(const Scene& s, double noise) {
  ASSERT_FALSE(s.partial.triangles.empty());
  CompletionOptions stitched;  // the layout below: partial, then its mirror image
  stitched.model = CompletionModel::Stitched;
  const CompletionResult r =
      completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), imageEvidence(s), stitched);
  ASSERT_EQ(r.model, CompletionModel::Stitched);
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
}  // namespace

class CylinderCompletion : public ::testing::TestWithParam<std::pair<double, double>> {};

// Noisy views: three noise realisations, so the test does not rest on one.
TEST_P(CylinderCompletion, MirroredBackLiesOnTheTrueCylinder) {
  const auto [noise, azimuth] = GetParam();
  for (std::uint64_t seed : noise > 0 ? std::vector<std::uint64_t>{1, 2, 3} : std::vector<std::uint64_t>{1}) {
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    expectMirroredBackOnTheCylinder(cylinderScene(noise, azimuth, seed), noise);
  }
}
INSTANTIATE_TEST_SUITE_P(Views, CylinderCompletion,
                         ::testing::Values(std::make_pair(0.0, 0.3), std::make_pair(0.002, 2.0)),
                         [](const auto& info) {  // noise in um, view azimuth in mrad
                           return "noise" + std::to_string(static_cast<int>(info.param.first * 1e6)) + "um_az" +
                                  std::to_string(static_cast<int>(info.param.second * 1e3)) + "mrad";
                         });

// A ball on a table, a quarter of whose pixels see past it to the table: a contradiction needs
// more than one pixel, so the plane through the centre is still accepted and its mirror image
// lies on the true sphere.
TEST(Completion, MirroredBackLiesOnTheTrueBall) {
  constexpr double kBall = 0.032;
  for (const auto& [noise, seed] : {std::make_pair(0.0, 1), std::make_pair(0.002, 1), std::make_pair(0.002, 2)}) {
    SCOPED_TRACE("noise " + std::to_string(noise) + " seed " + std::to_string(seed));
    SyntheticScanOptions opt;
    opt.noise_sigma_m = noise;
    opt.seed = static_cast<std::uint64_t>(seed);
    Scene s;
    s.scan = scanOnTable(makeIcosphereMesh(kBall, 3), 0.5, 35 * M_PI / 180, 0.6, opt);
    // Isolated pixels that see past the object to the table behind it (dropouts to the
    // background, mixed pixels, a mesh with missing faces): one in four of the ball's pixels.
    const Plane& table = s.scan.table_S;
    for (int v = 0; v < s.scan.cloud.height; v += 2)
      for (int u = 0; u < s.scan.cloud.width; u += 2) {
        Eigen::Vector3f& p = s.scan.cloud.points[static_cast<std::size_t>(v) * s.scan.cloud.width + u];
        if (!p.allFinite() || table.signedDistance(p.cast<double>()) < 0.002) continue;
        p *= static_cast<float>(table.d / table.normal.dot(p.cast<double>()));  // along the ray, onto the table
      }
    ASSERT_TRUE(segmentTheObject(&s));
    CompletionOptions stitched;
    stitched.model = CompletionModel::Stitched;
    const CompletionResult r =
        completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), imageEvidence(s), stitched);
    ASSERT_TRUE(r.completed) << r.reason;
    const Eigen::Vector3d centre_S = s.scan.X_SO * Eigen::Vector3d::Zero();
    EXPECT_LT(std::abs((centre_S - r.plane_point).dot(r.plane_normal)), 0.0025 + noise);
    const std::size_t nv = s.partial.vertices.size();
    ASSERT_GT(r.mesh.vertices.size(), nv);
    std::vector<double> off;
    for (std::size_t i = nv; i < r.mesh.vertices.size(); ++i)
      off.push_back(std::abs((r.mesh.vertices[i] - centre_S).norm() - kBall));
    std::sort(off.begin(), off.end());
    // The free-space test cannot see a mirror image inside the object, so the plane errs short of
    // the centre by up to half a coarse step; a mirrored point is off by twice the plane's error.
    EXPECT_LT(off[off.size() / 2], 0.003 + noise);
    EXPECT_LT(off.back(), 0.005 + 3 * noise);
  }
}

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
  CompletionOptions seen_alone;
  seen_alone.support_prism = false;
  const CompletionResult r =
      completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), ev, seen_alone);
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
    m.triangles.emplace_back(ib + i, ib + j, cf);  // inner floor, normal up
    m.triangles.emplace_back(ob + j, ob + i, cb);  // bottom, normal down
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
namespace {
// A cup seen from above at an angle (azimuth 0.4 rad, elevation 0.7 rad, 0.6 m, on a table):
// segmented (one object), meshed and completed with `model`; the seen points of the object.
struct CupView {
  SyntheticScan scan;
  std::vector<Eigen::Vector3f> points;
  CompletionResult r;
};
void completeCupView(const TriangleMesh& cup, CompletionModel model, CupView* out) {
  out->scan = scanOnTable(cup, 0.4, 0.7, 0.6);
  const SceneSegmentation seg = segmentScene(out->scan.cloud);
  ASSERT_EQ(seg.objects.size(), 1u);
  const TriangleMesh partial = buildPartialMesh(seg.objects[0].cloud);
  for (int i : seg.objects[0].indices) out->points.push_back(seg.cloud.points[i]);
  CompletionEvidence ev;
  ev.scan = &seg.cloud;
  ev.has_camera = true;
  CompletionOptions o;
  o.model = model;
  out->r = completeBySymmetry(partial, out->points, seg.plane, Eigen::Vector3d::Zero(), ev, o);
}
}  // namespace

class SeeThrough : public ::testing::TestWithParam<CompletionModel> {};

TEST_P(SeeThrough, TheModelDoesNotCloseWhatTheSensorSawThrough) {
  constexpr double kOut = 0.04, kIn = 0.037, kHeight = 0.1;
  const TriangleMesh cup = makeCupMesh(kOut, kIn, kHeight, 0.006, 96);
  CupView v;
  completeCupView(cup, GetParam(), &v);
  if (HasFatalFailure()) return;
  const SyntheticScan& scan = v.scan;
  const std::vector<Eigen::Vector3f>& points = v.points;
  const CompletionResult& r = v.r;
  ASSERT_TRUE(r.completed) << r.reason;
  ASSERT_EQ(r.model, GetParam());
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
    const double f = firstCompletedHit(r, Eigen::Vector3d::Zero(), stop);
    if (f > 1.0) continue;
    // The wrap is a faceted skin `offset` outside the measured surface, its facets up to ~alpha
    // wide: a sight line grazing a seen edge (the near rim) within half an alpha of a seen point
    // is that skin's chord over the edge, not surface invented across the opening.
    const Eigen::Vector3d hit = f * stop;
    double nearest_seen = std::numeric_limits<double>::infinity();
    for (const auto& q : points) nearest_seen = std::min(nearest_seen, (q.cast<double>() - hit).norm());
    const double skin = r.model == CompletionModel::AlphaWrap ? 0.5 * r.alpha_m : 0.0;
    if (nearest_seen > skin) ++blocked;
  }
  ASSERT_GT(inside, 50);
  EXPECT_EQ(blocked, 0) << blocked << " of " << inside << " seen points inside the cup are hidden by completed surface";
}

INSTANTIATE_TEST_SUITE_P(Models, SeeThrough, ::testing::Values(CompletionModel::Stitched, CompletionModel::AlphaWrap),
                         [](const auto& info) {
                           return info.param == CompletionModel::Stitched ? "stitched" : "wrap";
                         });

namespace {
// Analytic set-up for the hypothesis checks: a table z = 0 (normal up), the sensor at
// (-0.6, 0, 0.4) looking along +x, and the seen front half (x <= 0) of the side wall of a
// cylinder r = 4 cm, h = 10 cm on the axis x = y = 0. Seen depth along the view: 4 cm.
std::vector<Eigen::Vector3d> frontHalfCylinder() {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i <= 36; ++i)
    for (int j = 0; j <= 18; ++j) {
      const double a = M_PI / 2 + M_PI * i / 36.0;
      pts.emplace_back(0.04 * std::cos(a), 0.04 * std::sin(a), 0.01 + 0.09 * j / 18.0);
    }
  return pts;
}
const Eigen::Vector3d kSensor(-0.6, 0.0, 0.4);
Plane floorTable() { return Plane{Eigen::Vector3d::UnitZ(), 0.0}; }
std::vector<Eigen::Vector3d> square(double x0, double x1, double y0, double y1) {
  return {{x0, y0, 0}, {x1, y0, 0}, {x1, y1, 0}, {x0, y1, 0}};
}
}  // namespace

TEST(HypothesisCheck, ThePlaneThroughTheAxisIsAccepted) {
  const HypothesisCheck c =
      checkSymmetryHypothesis(frontHalfCylinder(), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(), floorTable(),
                              kSensor, CompletionEvidence{});
  EXPECT_TRUE(c.accepted) << c.reason;
  EXPECT_NEAR(c.behind_m, 0.04, 1e-9);  // the mirrored back reaches x = 4 cm, the seen surface x = 0
  EXPECT_NEAR(c.max_behind_m, 0.04 + CompletionOptions{}.table_tolerance_m, 1e-9);
  EXPECT_EQ(c.below_table_fraction, 0.0);
}

TEST(HypothesisCheck, AMirrorFarBehindTheObjectIsRejected) {
  // Plane at x = 10 cm: the mirrored wall lies at x in [20, 24] cm, 24 cm behind the seen surface
  // whose own depth is 4 cm (the power-drill case of issue 16).
  const HypothesisCheck c =
      checkSymmetryHypothesis(frontHalfCylinder(), Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d::UnitX(), floorTable(),
                              kSensor, CompletionEvidence{});
  EXPECT_FALSE(c.accepted);
  EXPECT_NEAR(c.behind_m, 0.24, 1e-9);
  EXPECT_NE(c.reason.find("behind"), std::string::npos) << c.reason;
}

TEST(HypothesisCheck, AMirrorBelowTheTableIsRejected) {
  // A plane tilted 45 degrees through (0, 0, 5 cm): points below 5 cm mirror below z = 0 ... and
  // every mirrored point of the wall lands under the table or behind; the table check comes first.
  const HypothesisCheck c =
      checkSymmetryHypothesis(frontHalfCylinder(), Eigen::Vector3d(0, 0, 0.03), Eigen::Vector3d(-1, 0, 1).normalized(),
                              floorTable(), kSensor, CompletionEvidence{});
  EXPECT_FALSE(c.accepted);
  EXPECT_GT(c.below_table_fraction, 0.2);
  EXPECT_NE(c.reason.find("below the table"), std::string::npos) << c.reason;
}

TEST(HypothesisCheck, AMirrorBeyondTheTablesEdgeIsRejected) {
  CompletionEvidence ev;
  ev.table_polygon = square(-0.5, 0.02, -0.5, 0.5);  // the table ends 2 cm behind the axis
  const HypothesisCheck off = checkSymmetryHypothesis(frontHalfCylinder(), Eigen::Vector3d::Zero(),
                                                      Eigen::Vector3d::UnitX(), floorTable(), kSensor, ev);
  EXPECT_FALSE(off.accepted);
  EXPECT_GT(off.off_table_fraction, 0.2);
  EXPECT_NE(off.reason.find("outside the table"), std::string::npos) << off.reason;
  ev.table_polygon = square(-0.5, 0.5, -0.5, 0.5);
  EXPECT_TRUE(checkSymmetryHypothesis(frontHalfCylinder(), Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX(),
                                      floorTable(), kSensor, ev)
                  .accepted);
}

TEST(HypothesisCheck, SupportPolygonIsTheHullOfTheInliers) {
  PointCloud cloud;
  std::vector<int> idx;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 400; ++i) {
    cloud.points.emplace_back(static_cast<float>(0.3 * u(rng)), static_cast<float>(0.2 * u(rng)), 0.0f);
    idx.push_back(i);
  }
  for (const auto& c : square(-0.3, 0.3, -0.2, 0.2)) {
    cloud.points.push_back(c.cast<float>());
    idx.push_back(static_cast<int>(cloud.points.size()) - 1);
  }
  const std::vector<Eigen::Vector3d> poly = supportPolygon(cloud, idx, floorTable(), 1);
  ASSERT_EQ(poly.size(), 4u);
  for (const auto& p : poly) EXPECT_NEAR(std::abs(p.x()) + std::abs(p.y()), 0.5, 1e-6);
}

// When no hypothesis survives (here: the table's extent does not hold the object), the partial
// model stands alone, every triangle seen (the unseen space stays unknown for the planner).
TEST(Completion, NoSurvivingHypothesisFallsBackToTheSeenSurface) {
  const Scene s = cylinderScene(0.0, 0.3);
  ASSERT_FALSE(s.partial.triangles.empty());
  const CompletionEvidence ev = evidenceWithTableAside(s);
  CompletionOptions seen_alone;
  seen_alone.support_prism = false;
  const CompletionResult r =
      completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), ev, seen_alone);
  EXPECT_FALSE(r.completed);
  EXPECT_NE(r.reason.find("no symmetry hypothesis survives"), std::string::npos) << r.reason;
  EXPECT_EQ(r.rejected_off_table, r.hypotheses);
  EXPECT_EQ(r.mesh.triangles.size(), s.partial.triangles.size());
  for (auto f : r.completed_triangles) EXPECT_EQ(f, 0);

  // With support_prism the model is then the space under the seen surface down to its lowest
  // seen height (its alpha wrap): closed, inside the true cylinder, and reaching behind the seen
  // surface to the axis.
  CompletionOptions prism_opt;
  prism_opt.support_prism = true;
  const CompletionResult p =
      completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), ev, prism_opt);
  EXPECT_FALSE(p.completed);
  ASSERT_EQ(p.model, CompletionModel::SupportPrism);
  ASSERT_EQ(p.completed_triangles.size(), p.mesh.triangles.size());
  std::map<std::pair<int, int>, int> edges;
  for (const auto& t : p.mesh.triangles)
    for (int k = 0; k < 3; ++k) ++edges[{std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])}];
  for (const auto& [e, n] : edges) ASSERT_EQ(n, 2);
  const Eigen::Isometry3d X_OS = s.scan.X_SO.inverse();
  const Eigen::Vector3d sensor_O = X_OS * Eigen::Vector3d::Zero();
  const Eigen::Vector2d towards_sensor = Eigen::Vector2d(sensor_O.x(), sensor_O.y()).normalized();
  double deepest = 0.0;
  for (const Eigen::Vector3d& v : p.mesh.vertices) {
    const Eigen::Vector3d q = X_OS * v;
    EXPECT_LT(std::hypot(q.x(), q.y()), kR + 0.002) << q.transpose();
    EXPECT_GT(q.z(), -kH / 2 - 0.002);
    EXPECT_LT(q.z(), kH / 2 + 0.002);
    deepest = std::max(deepest, -Eigen::Vector2d(q.x(), q.y()).dot(towards_sensor));
  }
  EXPECT_GT(deepest, -0.002);  // the seen front half ends at the silhouette, through the axis
  int seen = 0;
  for (auto f : p.completed_triangles) seen += f == 0;
  EXPECT_GT(seen, 0);
  EXPECT_LT(seen, static_cast<int>(p.mesh.triangles.size()));
}

// A U-shaped object (two arms and a back wall, open toward the sensor) whose hypotheses are all
// rejected: the support prism is the space under its seen surface, not the convex hull of it, so
// the U's inside, which the sensor saw down to the table, stays out of the model while the arms
// and the wall are in it. The convex hull of the seen vertices and their projections holds the
// inside (it spans the U's opening): pads closing on that hull rest on its tips.
TEST(Completion, SupportPrismLeavesTheSpaceBetweenAnObjectsPartsOut) {
  constexpr double kArmX = 0.03, kHalfH = 0.015;
  TriangleMesh u;
  const auto add_box = [&](const Eigen::Vector3d& half, const Eigen::Vector3d& centre) {
    const TriangleMesh b = makeBoxMesh(half);
    const int base = static_cast<int>(u.vertices.size());
    for (const auto& v : b.vertices) u.vertices.push_back(v + centre);
    for (const auto& t : b.triangles) u.triangles.emplace_back(t[0] + base, t[1] + base, t[2] + base);
  };
  add_box({0.008, 0.03, kHalfH}, {-kArmX, 0.0, 0.0});
  add_box({0.008, 0.03, kHalfH}, {kArmX, 0.0, 0.0});
  add_box({0.038, 0.008, kHalfH}, {0.0, 0.03, 0.0});
  Scene s;
  s.scan = scanOnTable(u, -M_PI / 2, 0.6, 0.6);  // the sensor on the U's open side
  ASSERT_TRUE(segmentTheObject(&s));
  ASSERT_FALSE(s.partial.triangles.empty());
  const CompletionEvidence ev = evidenceWithTableAside(s);
  CompletionOptions o;
  o.support_prism = true;
  const CompletionResult p = completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), ev, o);
  ASSERT_FALSE(p.completed);
  ASSERT_EQ(p.model, CompletionModel::SupportPrism);
  ASSERT_EQ(p.completed_triangles.size(), p.mesh.triangles.size());
  const RayCaster model(p.mesh);
  const Eigen::Isometry3d& X_SO = s.scan.X_SO;
  // The U's inside at mid-height, halfway in: seen through down to the table.
  const Eigen::Vector3d inside_u = X_SO * Eigen::Vector3d(0.0, -0.005, 0.0);
  EXPECT_FALSE(model.inside(inside_u));
  EXPECT_TRUE(model.inside(X_SO * Eigen::Vector3d(-kArmX, -0.01, 0.0)));  // the arms and the wall
  EXPECT_TRUE(model.inside(X_SO * Eigen::Vector3d(kArmX, -0.01, 0.0)));
  EXPECT_TRUE(model.inside(X_SO * Eigen::Vector3d(0.0, 0.03, 0.0)));
  // The hull of the same points spans the opening.
  CompletionResult hull_input = p;
  hull_input.mesh = s.partial;
  const CompletionResult hull = convexModel(hull_input, s.partial.vertices.size(), 0.015);
  EXPECT_TRUE(RayCaster(hull.mesh).inside(inside_u));
  int seen = 0;
  for (auto f : p.completed_triangles) seen += f == 0;
  EXPECT_GT(seen, 0);
  EXPECT_LT(seen, static_cast<int>(p.mesh.triangles.size()));
}

namespace {
// The support prism of `mesh` (object frame: resting on z = min z, centred on x = y = 0) seen
// across from the +y side, every hypothesis rejected (the table aside); returns the prism's far
// side at mid-height, x = 0: the y of the first hit of a horizontal ray from far behind (-y)
// towards the sensor, in the object frame. NaN when the ray misses.
double prismFarSideAtMidHeight(const TriangleMesh& mesh, double mid_z) {
  Scene s;
  s.scan = scanOnTable(mesh, M_PI / 2 + 0.15, 0.6, 0.6);
  if (!segmentTheObject(&s) || s.partial.triangles.empty()) return std::nan("");
  CompletionOptions o;
  o.support_prism = true;
  const CompletionResult p =
      completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), evidenceWithTableAside(s), o);
  EXPECT_FALSE(p.completed);
  EXPECT_EQ(p.model, CompletionModel::SupportPrism);
  const RayCaster model(p.mesh);
  const Eigen::Isometry3d& X_SO = s.scan.X_SO;
  RayHit hit;
  if (!model.firstHit(X_SO * Eigen::Vector3d(0.0, -0.2, mid_z), X_SO.linear() * Eigen::Vector3d::UnitY(), &hit))
    return std::nan("");
  return (X_SO.inverse() * hit.point).y();
}
}  // namespace

// A lying cylinder's far silhouette is a smooth occluding contour (the seen normal there is
// perpendicular to the ray): its hidden surface turns on past the contour at the seen curvature
// down to where its normal is horizontal, r from the axis, while a wall straight down from the
// contour stands r sin(elevation) from it (17 mm of the true 30). A box's far top edge is a
// crease: its wall stays on the box's far face.
TEST(Completion, SupportPrismFollowsASmoothContourPastTheSilhouetteAndKeepsACreasesWall) {
  constexpr double kRadius = 0.03, kLength = 0.12;
  TriangleMesh lying = makeCylinderMesh(kRadius, kLength, 128);
  for (auto& v : lying.vertices) v = Eigen::Vector3d(v.z(), v.y(), -v.x());  // the axis along x
  const double cylinder = prismFarSideAtMidHeight(lying, 0.0);
  ASSERT_TRUE(std::isfinite(cylinder));
  // The wrap lies offset_m (~1 mm) outside its input.
  EXPECT_NEAR(cylinder, -kRadius, 0.004);
  const Eigen::Vector3d half(0.05, 0.03, 0.03);
  const double box = prismFarSideAtMidHeight(makeBoxMesh(half), 0.0);
  ASSERT_TRUE(std::isfinite(box));
  EXPECT_NEAR(box, -half.y(), 0.0025);
}

namespace {
void expectAlphaWrappedCylinder(std::uint64_t seed) {
  const Scene s = cylinderScene(0.002, 2.0, seed);
  ASSERT_FALSE(s.partial.triangles.empty());
  CompletionOptions o;
  o.model = CompletionModel::AlphaWrap;
  const CompletionResult r =
      completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), imageEvidence(s), o);
  ASSERT_TRUE(r.completed) << r.reason;
  ASSERT_EQ(r.model, CompletionModel::AlphaWrap);
  EXPECT_GT(r.resolution_m, 0.0005);
  EXPECT_LT(r.resolution_m, 0.003);
  EXPECT_NEAR(r.alpha_m, CompletionOptions{}.alpha_resolutions * r.resolution_m, 1e-12);
  ASSERT_EQ(r.completed_triangles.size(), r.mesh.triangles.size());
  const SurfaceCheck c = checkSurface(r.mesh);
  EXPECT_TRUE(c.polygon_mesh);
  EXPECT_TRUE(c.closed);
  EXPECT_FALSE(c.self_intersecting);
  EXPECT_TRUE(c.outward);
  const MeshProperties p = computeMassProperties(r.mesh);
  EXPECT_TRUE(p.closed);
  const double v_true = M_PI * kR * kR * kH;
  EXPECT_GT(p.volume_m3, 0.85 * v_true);
  EXPECT_LT(p.volume_m3, 1.25 * v_true);
  const Eigen::Isometry3d X_OS = s.scan.X_SO.inverse();
  int seen = 0, completed = 0;
  std::vector<double> dist;
  for (std::size_t t = 0; t < r.mesh.triangles.size(); ++t) {
    const auto& f = r.mesh.triangles[t];
    const Eigen::Vector3d q = X_OS * ((r.mesh.vertices[f[0]] + r.mesh.vertices[f[1]] + r.mesh.vertices[f[2]]) / 3.0);
    const double radial = std::hypot(q.x(), q.y());
    const double d_side = std::abs(radial - kR) + std::max(0.0, std::abs(q.z()) - kH / 2);
    const double d_cap = std::abs(std::abs(q.z()) - kH / 2) + std::max(0.0, radial - kR);
    dist.push_back(std::min(d_side, d_cap));
    (r.completed_triangles[t] ? completed : seen)++;
  }
  EXPECT_GT(seen, 50);
  EXPECT_GT(completed, 50);
  std::sort(dist.begin(), dist.end());
  // The wrap lies offset_m (~1.2 mm) outside the noisy points; the plane is placed to a quarter of
  // offset_step_m (1 mm), which puts the mirrored side up to ~2 mm off: 5 mm bounds the tail.
  EXPECT_LT(dist[dist.size() / 2], 0.002);
  EXPECT_LT(dist[dist.size() * 95 / 100], 0.005);
}
}  // namespace

// The alpha-wrap model: the wrap of the seen cylinder, its mirror and its base is closed,
// 2-manifold and free of self intersections (CGAL), closed by edge pairing with about the true
// volume (independent), and its completed surface lies on the true cylinder.
TEST(Completion, AlphaWrappedCylinderIsClosedManifoldAndOnTheTrueSurface) {
  for (std::uint64_t seed : {1, 2, 3}) {  // three noise realisations
    SCOPED_TRACE("noise seed " + std::to_string(seed));
    expectAlphaWrappedCylinder(seed);
  }
}

// A cup seen from above at an angle: the wrap goes into the opening down to the base; no surface
// across the cup ("false floor") above its true 6 mm floor plus the base's band.
TEST(Completion, AlphaWrappedCupHasNoFalseFloor) {
  constexpr double kOut = 0.04, kIn = 0.037, kHeight = 0.1, kFloor = 0.006;
  const TriangleMesh cup = makeCupMesh(kOut, kIn, kHeight, kFloor, 96);
  CupView v;
  completeCupView(cup, CompletionModel::AlphaWrap, &v);
  if (HasFatalFailure()) return;
  const SyntheticScan& scan = v.scan;
  const CompletionResult& r = v.r;
  ASSERT_TRUE(r.completed) << r.reason;
  ASSERT_EQ(r.model, CompletionModel::AlphaWrap);
  EXPECT_TRUE(checkSurface(r.mesh).closed);
  // Vertical rays down the cup from above the rim, within 2 cm of the axis: the first hit is
  // near the bottom, not across the cup.
  TriangleMesh model_O = r.mesh;
  const Eigen::Isometry3d X_OS = scan.X_SO.inverse();
  for (auto& v : model_O.vertices) v = X_OS * v;
  const RayCaster caster(model_O);
  int rays = 0;
  for (double x = -0.02; x <= 0.02 + 1e-9; x += 0.01)
    for (double y = -0.02; y <= 0.02 + 1e-9; y += 0.01) {
      RayHit hit;
      ASSERT_TRUE(caster.firstHit(Eigen::Vector3d(x, y, kHeight + 0.05), -Eigen::Vector3d::UnitZ(), &hit));
      EXPECT_LT(hit.point.z(), kFloor + 0.01) << "surface across the cup at z = " << hit.point.z();
      ++rays;
    }
  EXPECT_EQ(rays, 25);
}

// Issue 16: a box turned about 45 deg to the sensor. No plane of the fan around the viewing
// direction (+-0.5 rad) is one of its symmetries, so every one of them mirrors the seen half
// into a rhombus; the planes across the footprint's principal axes are, and their mirror image
// lies on the true box.
TEST(Completion, TurnedBoxIsMirroredAboutItsFootprintAxes) {
  const Eigen::Vector3d half(0.03, 0.10, 0.06);
  for (double azimuth : {0.785, 2.2}) {
    SCOPED_TRACE("azimuth " + std::to_string(azimuth));
    const Scene s = boxScene(half, azimuth);
    ASSERT_EQ(s.seg.objects.size(), 1u);
    CompletionOptions stitched;
    stitched.model = CompletionModel::Stitched;
    const CompletionResult r =
        completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), imageEvidence(s), stitched);
    ASSERT_TRUE(r.completed) << r.reason;
    const Eigen::Isometry3d X_OS = s.scan.X_SO.inverse();
    // Mirrored vertices on the true box: the distance to its surface under 5 mm for 95 %.
    std::size_t on = 0, n = 0;
    for (std::size_t i = s.partial.vertices.size(); i < r.mesh.vertices.size(); ++i, ++n) {
      const Eigen::Vector3d q = X_OS * r.mesh.vertices[i];
      const Eigen::Vector3d d = q.cwiseAbs() - half;
      const double outside = d.cwiseMax(0.0).norm(), inside = std::min(0.0, d.maxCoeff());
      on += std::abs(outside + inside) < 0.005;
    }
    ASSERT_GT(n, 100u);
    EXPECT_GT(on, n * 95 / 100) << on << " of " << n;
  }
}

// The free-space test on the synthetic cylinder's view: a point on the ray to a seen pixel is
// in seen free space 2 cm in front of the measured point, not at it and not 2 cm behind it.
TEST(Completion, InSeenFreeSpaceIsInFrontOfTheMeasuredDepth) {
  const Scene s = cylinderScene(0.0, 0.3);
  const CompletionEvidence ev = imageEvidence(s);
  int checked = 0;
  for (std::size_t k = 0; k < s.points.size(); k += 97, ++checked) {
    const Eigen::Vector3d p = s.points[k].cast<double>(), ray = p.normalized();
    EXPECT_TRUE(inSeenFreeSpace(p - 0.02 * ray, ev, Eigen::Vector3d::Zero(), 0.01));
    EXPECT_FALSE(inSeenFreeSpace(p, ev, Eigen::Vector3d::Zero(), 0.01));
    EXPECT_FALSE(inSeenFreeSpace(p + 0.02 * ray, ev, Eigen::Vector3d::Zero(), 0.01));
  }
  EXPECT_GT(checked, 10);
}

// The rays-around test at the cylinder's silhouette: on rows where the object's last pixel u is
// followed by pixels that saw the table more than 2 cm farther, a point at the object's range
// projecting to u + 0.7 (nearest pixel: the table's) lies between a ray that saw the object and
// one that saw past it, so it is not known to be free; at u + 1.7 both rays around it saw past
// it, and it is. 2 cm in front of a seen point it is free, at the point it is not.
TEST(Completion, FreeSpaceBetweenRaysNeedsEveryRayAroundThePoint) {
  const Scene s = cylinderScene(0.0, 0.3);
  const CompletionEvidence ev = imageEvidence(s);
  const PointCloud& cloud = s.seg.cloud;
  const int w = cloud.width, h = cloud.height;
  std::vector<std::uint8_t> object(cloud.points.size(), 0);
  for (int i : s.seg.objects[0].indices) object[i] = 1;
  const CameraIntrinsics camera;
  auto range = [&](int u, int v) {
    const Eigen::Vector3f& p = cloud.points[static_cast<std::size_t>(v) * w + u];
    return p.allFinite() ? static_cast<double>(p.norm()) : std::numeric_limits<double>::infinity();
  };
  auto lastObjectPixel = [&](int v) {
    for (int u = w - 4; u >= 0; --u)
      if (object[static_cast<std::size_t>(v) * w + u]) return u;
    return -1;
  };
  int rows = 0;
  for (int v = 1; v + 2 < h; ++v) {
    const int u = lastObjectPixel(v);
    if (u < 0 || u != lastObjectPixel(v + 1)) continue;
    const double r = range(u, v);
    bool background = true;
    for (int dv = 0; dv <= 1; ++dv)
      for (int du = 1; du <= 2; ++du) background = background && range(u + du, v + dv) > r + 0.02;
    if (!background || !(range(u, v + 1) < r + 0.005)) continue;
    const Eigen::Vector3d between = camera.rayDirection(u + 0.7, v + 0.3) * r;
    const Eigen::Vector3d beyond = camera.rayDirection(u + 1.7, v + 0.3) * r;
    EXPECT_FALSE(inSeenFreeSpaceBetweenRays(between, ev, Eigen::Vector3d::Zero(), 0.005)) << "row " << v;
    EXPECT_TRUE(inSeenFreeSpaceBetweenRays(beyond, ev, Eigen::Vector3d::Zero(), 0.005)) << "row " << v;
    ++rows;
  }
  EXPECT_GT(rows, 10);
  int checked = 0;
  for (std::size_t k = 0; k < s.points.size(); k += 97, ++checked) {
    const Eigen::Vector3d p = s.points[k].cast<double>(), ray = p.normalized();
    EXPECT_TRUE(inSeenFreeSpaceBetweenRays(p - 0.02 * ray, ev, Eigen::Vector3d::Zero(), 0.01));
    EXPECT_FALSE(inSeenFreeSpaceBetweenRays(p, ev, Eigen::Vector3d::Zero(), 0.01));
  }
  EXPECT_GT(checked, 10);
}

namespace {
// The angle between a vertical plane's normal and the nearest of the given horizontal unit
// directions (up to sign), in the object frame.
double angleToNearest(const Eigen::Vector3d& normal_O, const std::vector<Eigen::Vector2d>& directions) {
  const Eigen::Vector2d n = Eigen::Vector2d(normal_O.x(), normal_O.y()).normalized();
  double best = M_PI;
  for (const auto& d : directions) best = std::min(best, std::acos(std::min(1.0, std::abs(n.dot(d.normalized())))));
  return best;
}

// One box scene completed with two option sets (both completed), and each plane's angle to the
// nearest of the box's vertical symmetry planes (object frame).
struct TwoPlanes {
  CompletionResult a, b;
  double off_a = 0, off_b = 0;
};
TwoPlanes completeTwice(const Scene& s, const CompletionOptions& oa, const CompletionOptions& ob) {
  const std::vector<Eigen::Vector2d> symmetry{{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  const CompletionEvidence ev = imageEvidence(s);
  const Eigen::Isometry3d X_OS = s.scan.X_SO.inverse();
  TwoPlanes r;
  r.a = completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), ev, oa);
  r.b = completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), ev, ob);
  EXPECT_TRUE(r.a.completed) << r.a.reason;
  EXPECT_TRUE(r.b.completed) << r.b.reason;
  r.off_a = angleToNearest(X_OS.linear() * r.a.plane_normal, symmetry);
  r.off_b = angleToNearest(X_OS.linear() * r.b.plane_normal, symmetry);
  return r;
}
}  // namespace

// Issue 16: a round object's plane from its axis. On views of a cylinder the least-squares
// intersection of the seen sides' normal lines puts the plane within 0.4 mm of the true axis
// (the fan's grid and its refinement by free space alone: 0.8 mm), and its mirrored back within
// 2 mm of the true wall.
TEST(Completion, RoundObjectIsMirroredAboutThePlaneThroughItsAxis) {
  for (double azimuth : {0.3, 1.4, 2.6}) {
    SCOPED_TRACE("azimuth " + std::to_string(azimuth));
    const Scene s = cylinderScene(0.0, azimuth);
    ASSERT_FALSE(s.partial.triangles.empty());
    CompletionOptions o;
    const CompletionResult r =
        completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), imageEvidence(s), o);
    ASSERT_TRUE(r.completed) << r.reason;
    const Eigen::Vector3d axis_point = s.scan.X_SO * Eigen::Vector3d::Zero();
    EXPECT_LT(std::abs((axis_point - r.plane_point).dot(r.plane_normal)), 0.0004);
    const Eigen::Isometry3d X_OS = s.scan.X_SO.inverse();
    std::vector<double> d;
    for (std::size_t i = s.partial.vertices.size(); i < 2 * s.partial.vertices.size(); ++i) {
      const Eigen::Vector3d q = X_OS * r.mesh.vertices[i];
      if (q.z() > kH / 2 - 0.003) continue;  // the top cap
      d.push_back(std::abs(std::hypot(q.x(), q.y()) - kR));
    }
    ASSERT_GT(d.size(), 100u);
    std::sort(d.begin(), d.end());
    EXPECT_LT(d[d.size() * 95 / 100], 0.002);
  }
}

// Issue 16: a square box turned 7 deg off the nearest plane of the fan around the viewing
// direction (its symmetry planes every 45 deg; the others lie outside the fan). With the turn
// refinement the plane comes within 2.5 deg of a symmetry plane of the box; the fan alone stays
// about 7 deg off it.
TEST(Completion, TurnRefinementFindsTheSymmetryBetweenTheFansPlanes) {
  const Eigen::Vector3d half(0.04, 0.04, 0.06);
  for (double azimuth : {0.66, 0.66 + M_PI / 2}) {
    SCOPED_TRACE("azimuth " + std::to_string(azimuth));
    const Scene s = boxScene(half, azimuth);
    ASSERT_EQ(s.seg.objects.size(), 1u);
    CompletionOptions fan, turned;
    fan.overlap_refinement = false;
    turned.overlap_refinement = false;
    turned.turn_refinement_steps = 4;
    const TwoPlanes r = completeTwice(s, fan, turned);
    ASSERT_TRUE(r.a.completed && r.b.completed);
    const double off_fan = r.off_a, off_turned = r.off_b;
    EXPECT_GT(off_fan, 0.09) << off_fan * 180 / M_PI << " deg";
    EXPECT_LT(off_turned, 0.045) << off_turned * 180 / M_PI << " deg";
  }
}

// Issue 16: a square box turned 4-10 deg off the fan's nearest plane, one side face seen
// obliquely. Under the box's symmetry plane parallel to the face in front that side face mirrors
// onto itself, so the overlap refinement turns the plane onto it (within 1 deg) and the mirrored
// copy onto the true box: its vertices' distance to the box's surface, 95th percentile, under
// 2.5 mm (the fan's plane alone: over 1.7 deg off, its 95th percentile over twice the refined
// one's). A box seen corner-on shows no such overlap (its seen faces mirror onto hidden ones) and
// keeps the fan's plane.
TEST(Completion, OverlapRefinementTurnsThePlaneOntoTheBoxsSymmetry) {
  const Eigen::Vector3d half(0.04, 0.04, 0.06);
  for (double azimuth : {0.18, -0.32}) {
    SCOPED_TRACE("azimuth " + std::to_string(azimuth));
    const Scene s = boxScene(half, azimuth);
    ASSERT_EQ(s.seg.objects.size(), 1u);
    const Eigen::Isometry3d X_OS = s.scan.X_SO.inverse();
    CompletionOptions fan, refined;
    fan.overlap_refinement = false;
    fan.model = refined.model = CompletionModel::Stitched;
    const TwoPlanes r = completeTwice(s, fan, refined);
    ASSERT_TRUE(r.a.completed && r.b.completed);
    const CompletionResult &a = r.a, &b = r.b;
    const double off_fan = r.off_a, off_refined = r.off_b;
    EXPECT_GT(off_fan, 0.03) << off_fan * 180 / M_PI << " deg";
    EXPECT_LT(off_refined, 1.0 * M_PI / 180) << off_refined * 180 / M_PI << " deg";
    auto p95 = [&](const CompletionResult& r) {
      std::vector<double> d;
      const std::size_t nv = s.partial.vertices.size();
      for (std::size_t i = nv; i < 2 * nv && i < r.mesh.vertices.size(); ++i) {
        const Eigen::Vector3d q = X_OS * r.mesh.vertices[i];
        const Eigen::Vector3d e = q.cwiseAbs() - half;
        d.push_back(std::abs(e.cwiseMax(0.0).norm() + std::min(0.0, e.maxCoeff())));
      }
      std::sort(d.begin(), d.end());
      return d.empty() ? 1.0 : d[d.size() * 95 / 100];
    };
    EXPECT_LT(p95(b), 0.0025);
    EXPECT_GT(p95(a), 2.0 * p95(b));
  }
}

// Issue 16: an elliptic cylinder (semi-axes 48 x 29 mm, like a bottle's body), its symmetry
// plane across the long axis 25 deg off the horizontal viewing direction, the fan's planes
// 14 deg apart. The planes nearer the sensor's direction mirror more points into seen free
// space, but fewer than the facing prior's weight; ranked by the evidence after refinement, the
// chosen plane lies within 4 deg of a symmetry plane and the mirrored copy on the true surface
// (its vertices below the top cap within 3 mm of it for 95 %). With the prior added to the
// evidence a plane 11 deg off won, its mirrored copy's 95th percentile 8-9 mm off.
TEST(Completion, EvidenceOutranksTheFacingPriorOnAnEllipticCylinder) {
  constexpr double kA = 0.048, kB = 0.029, kHeight = 0.15;
  TriangleMesh ellipse = makeCylinderMesh(1.0, kHeight, 96);
  for (auto& v : ellipse.vertices) v = Eigen::Vector3d(kA * v.x(), kB * v.y(), v.z());
  std::vector<Eigen::Vector2d> outline;  // dense samples of the true cross-section
  for (int k = 0; k < 4000; ++k)
    outline.emplace_back(kA * std::cos(2 * M_PI * k / 4000), kB * std::sin(2 * M_PI * k / 4000));
  for (double azimuth_deg : {25.0, 155.0}) {
    SCOPED_TRACE("azimuth " + std::to_string(azimuth_deg));
    Scene s;
    s.scan = scanOnTable(ellipse, azimuth_deg * M_PI / 180, 35 * M_PI / 180, 0.6);
    ASSERT_TRUE(segmentTheObject(&s));
    CompletionOptions o;
    o.model = CompletionModel::Stitched;
    const CompletionResult r =
        completeBySymmetry(s.partial, s.points, s.seg.plane, Eigen::Vector3d::Zero(), imageEvidence(s), o);
    ASSERT_TRUE(r.completed) << r.reason;
    const Eigen::Isometry3d X_OS = s.scan.X_SO.inverse();
    const double off = angleToNearest(X_OS.linear() * r.plane_normal, {{1, 0}, {0, 1}});
    EXPECT_LT(off, 4 * M_PI / 180) << off * 180 / M_PI << " deg";
    std::vector<double> d;
    for (std::size_t i = s.partial.vertices.size(); i < 2 * s.partial.vertices.size(); ++i) {
      const Eigen::Vector3d q = X_OS * r.mesh.vertices[i];
      if (q.z() > kHeight / 2 - 0.003) continue;  // the top cap
      double nearest = std::numeric_limits<double>::infinity();
      for (const auto& e : outline) nearest = std::min(nearest, (q.head<2>() - e).norm());
      d.push_back(nearest);
    }
    ASSERT_GT(d.size(), 100u);
    std::sort(d.begin(), d.end());
    EXPECT_LT(d[d.size() * 95 / 100], 0.003);
  }
}

TEST(Completion, RevolutionAndTurnOptionsAreChecked) {
  CompletionOptions o;
  o.revolution_max_rms = -0.1;
  EXPECT_THROW(o.validate(), InputError);
  o = CompletionOptions{};
  o.turn_refinement_steps = 9;
  EXPECT_THROW(o.validate(), InputError);
  o.turn_refinement_steps = 0;
  o.revolution_max_rms = 0;
  EXPECT_NO_THROW(o.validate());
}

// Bridging triangles: completed ones with an edge longer than the seen surface's longest. A seen
// triangle of any size, and a completed one no longer than the seen edges, bridge nothing.
TEST(Completion, BridgingTrianglesAreTheCompletedOnesLongerThanAnySeenEdge) {
  CompletionResult c;
  c.mesh.vertices = {{0, 0, 0}, {0.01, 0, 0}, {0, 0.01, 0}, {0.05, 0, 0}, {0, 0.05, 0}, {0.01, 0.01, 0}};
  c.mesh.triangles = {{0, 1, 2},   // seen, 14 mm hypotenuse
                      {1, 5, 2},   // completed, 10 / 10 / 14 mm
                      {0, 3, 4},   // completed, 50 mm legs
                      {0, 3, 4}};  // seen, however long
  c.completed_triangles = {0, 1, 1, 0};
  TriangleMesh seen;
  seen.vertices = c.mesh.vertices;
  seen.triangles = {c.mesh.triangles[0]};
  EXPECT_NEAR(longestEdge(seen), 0.01 * std::sqrt(2.0), 1e-12);
  EXPECT_EQ(bridgingTriangles(c, longestEdge(seen)), (std::vector<std::uint8_t>{0, 0, 1, 0}));
  EXPECT_EQ(bridgingTriangles(c, 0.005), (std::vector<std::uint8_t>{0, 1, 1, 0}));
  EXPECT_EQ(longestEdge(TriangleMesh{}), 0.0);
}

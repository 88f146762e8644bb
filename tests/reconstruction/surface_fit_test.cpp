// Local quadric fits against surfaces whose normals are known in closed form: a tilted plane
// (its normal, no tilt), a sphere (the radial normal at an off-centre query, a residual far below
// the pad's), a roof ridge (a normal between the faces', a tilt that grows with the ridge's
// angle), points on a line or too few (no surface), a query off the surface (its offset), and the
// nearest point's distance against a brute-force search.
// Seeded random samples; independent of the points' order.
#include "raygrasp/reconstruction/surface_fit.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

using namespace raygrasp;

namespace {
constexpr double kPad = 0.005;

// Uniform samples of the disc of radius `half` about the origin of the (u, v) plane, lifted by f.
template <class F>
std::vector<Eigen::Vector3d> sampled(int n, double half, F lift, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-half, half);
  std::vector<Eigen::Vector3d> pts;
  while (static_cast<int>(pts.size()) < n) {
    const double x = u(rng), y = u(rng);
    if (x * x + y * y <= half * half) pts.push_back(lift(x, y));
  }
  return pts;
}

double angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}
}  // namespace

TEST(SurfaceFit, TiltedPlaneGivesItsNormalAndNoTilt) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.4, 0.87).normalized();
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1), o(0.1, 0.2, 0.7);
  const PointSurface s(sampled(
      400, 0.01, [&](double x, double y) { return Eigen::Vector3d(o + x * e1 + y * e2); }, 1));
  const LocalSurfaceFit f = s.fit(o + 0.001 * e1, n, kPad);
  ASSERT_TRUE(f.valid);
  EXPECT_LT(angle(f.normal, n), 1e-6);
  EXPECT_LT(f.rms_m, 1e-9);
  EXPECT_LT(f.tilt_rad, 1e-6);
  // The hint picks the side.
  EXPECT_LT(angle(s.fit(o, -n, kPad).normal, -n), 1e-6);
}

TEST(SurfaceFit, SphereGivesTheRadialNormalOffCentre) {
  const double R = 0.03;
  // A cap of the sphere about +z, sampled by its projection on the xy-plane.
  const std::vector<Eigen::Vector3d> pts = sampled(
      3000, 0.015, [&](double x, double y) { return Eigen::Vector3d(x, y, std::sqrt(R * R - x * x - y * y)); }, 2);
  const PointSurface s(pts);
  const Eigen::Vector3d q = R * Eigen::Vector3d(0.2, -0.15, 1.0).normalized();  // ~7.5 mm off the cap's top
  const LocalSurfaceFit f = s.fit(q, q, kPad);
  ASSERT_TRUE(f.valid);
  // The plane through the pad's points would be off by the mean slope; the quadric follows the
  // curvature: the normal within 0.5 deg of the radius, the residual a few um (a quadric is the
  // sphere to second order), far below the ~0.4 mm sagitta over the pad.
  EXPECT_LT(angle(f.normal, q), 0.5 * M_PI / 180);
  EXPECT_LT(f.rms_m, 5e-6);
  EXPECT_LT(f.tilt_rad, 0.2 * M_PI / 180);
}

TEST(SurfaceFit, RidgeGivesANormalBetweenTheFacesAndATiltGrowingWithTheirAngle) {
  // Two faces meeting along the y axis at z = 0, each sloping down by `slope` (outward normals
  // (+-sin, 0, cos)). At the ridge the surface has no normal: the fitted one lies between the
  // faces' (the mean on a gentle ridge, towards the face with more points under the pad on a
  // sharp one), and the residual of |x| tan(slope), which no quadric follows, says how far a pad
  // there can tilt.
  double last_tilt = 0;
  for (double slope : {0.3, 0.6, 0.9}) {
    const PointSurface s(sampled(
        2000, 0.01, [&](double x, double y) { return Eigen::Vector3d(x, y, -std::abs(x) * std::tan(slope)); }, 3));
    const LocalSurfaceFit f = s.fit(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), kPad);
    ASSERT_TRUE(f.valid);
    EXPECT_LT(angle(f.normal, Eigen::Vector3d::UnitZ()), 0.5 * slope) << slope;
    EXPECT_LT(std::abs(f.normal.y()), 0.01) << slope;
    if (slope < 0.5) {
      EXPECT_LT(angle(f.normal, Eigen::Vector3d::UnitZ()), 1.0 * M_PI / 180) << slope;
    }
    EXPECT_GT(f.rms_m, 0.02 * kPad * std::tan(slope)) << slope;
    EXPECT_GT(f.tilt_rad, last_tilt) << slope;
    last_tilt = f.tilt_rad;
  }
}

TEST(SurfaceFit, QueryOffTheSurfaceCarriesItsOffset) {
  const PointSurface s(sampled(
      400, 0.01, [](double x, double y) { return Eigen::Vector3d(x, y, 0); }, 4));
  const LocalSurfaceFit f = s.fit(Eigen::Vector3d(0, 0, 0.002), Eigen::Vector3d::UnitZ(), kPad);
  ASSERT_TRUE(f.valid);
  EXPECT_NEAR(f.offset_m, 0.002, 1e-9);
  EXPECT_NEAR(f.tilt_rad, std::atan(0.002 / kPad), 1e-6);
}

TEST(SurfaceFit, LineOrTooFewPointsDefineNoSurface) {
  std::vector<Eigen::Vector3d> line;
  for (int i = -20; i <= 20; ++i) line.emplace_back(0.0002 * i, 0, 0);
  EXPECT_FALSE(PointSurface(line).fit(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), kPad).valid);
  const std::vector<Eigen::Vector3d> few = {{0, 0, 0}, {0.001, 0, 0}, {0, 0.001, 0}, {0.001, 0.001, 0}};
  const LocalSurfaceFit f = PointSurface(few).fit(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), kPad);
  EXPECT_FALSE(f.valid);
  EXPECT_EQ(f.points, 4);
  // Points beyond the radius do not count.
  EXPECT_EQ(PointSurface(few).fit(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::UnitZ(), kPad).points, 0);
  EXPECT_FALSE(PointSurface({}).fit(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), kPad).valid);
}

TEST(SurfaceFit, ResultDoesNotDependOnThePointsOrder) {
  std::vector<Eigen::Vector3d> pts = sampled(
      500, 0.01, [](double x, double y) { return Eigen::Vector3d(x, y, 20 * x * x - 10 * x * y); }, 5);
  const LocalSurfaceFit a = PointSurface(pts).fit(Eigen::Vector3d(0.001, 0, 0), Eigen::Vector3d::UnitZ(), kPad);
  std::mt19937_64 rng(6);
  std::shuffle(pts.begin(), pts.end(), rng);
  const LocalSurfaceFit b = PointSurface(pts).fit(Eigen::Vector3d(0.001, 0, 0), Eigen::Vector3d::UnitZ(), kPad);
  ASSERT_TRUE(a.valid && b.valid);
  EXPECT_EQ(a.points, b.points);
  EXPECT_LT(angle(a.normal, b.normal), 1e-9);
  EXPECT_NEAR(a.rms_m, b.rms_m, 1e-12);
}

TEST(SurfaceFit, NearestDistanceIsTheBruteForceMinimum) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 300; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  const PointSurface s(pts);
  for (int q = 0; q < 50; ++q) {
    // Queries inside the cloud's box and well outside it.
    const Eigen::Vector3d p = Eigen::Vector3d(u(rng), u(rng), u(rng)) * (q % 2 ? 1.0 : 4.0);
    double best = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& x : pts) best = std::min(best, (x - p).norm());
    EXPECT_NEAR(s.nearestDistance(p), best, 1e-6) << q;  // the tree searches in float
  }
  EXPECT_EQ(s.nearestDistance(pts[7]), 0.0);
  EXPECT_EQ(PointSurface({}).nearestDistance(Eigen::Vector3d::Zero()), std::numeric_limits<double>::infinity());
}

#include "raygrasp/grasping/candidates.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <set>

#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/raycast.hpp"

using namespace raygrasp;

namespace {
double deg(double rad) { return rad * 180.0 / M_PI; }

// Distance from p to the plane of triangle t plus an inside test: exact-ish "on this triangle".
double distanceToTriangle(const TriangleMesh& m, int t, const Eigen::Vector3d& p) {
  const Eigen::Vector3d a = m.vertices[m.triangles[t][0]], b = m.vertices[m.triangles[t][1]],
                        c = m.vertices[m.triangles[t][2]];
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  const double plane = std::abs(n.dot(p - a));
  // Barycentric inside check (with slack): outside adds the distance to the triangle's plane box.
  const Eigen::Vector3d q = p - n.dot(p - a) * n;
  const double w0 = n.dot((b - q).cross(c - q)), w1 = n.dot((c - q).cross(a - q)), w2 = n.dot((a - q).cross(b - q));
  const double area2 = n.dot((b - a).cross(c - a));
  const double outside = std::max({0.0, -w0, -w1, -w2}) / area2;  // relative, 0 inside
  return plane + outside * (b - a).norm();
}
}  // namespace

TEST(SplitMix64, UniformAndNormalMoments) {
  SplitMix64 rng(42);
  double su = 0, sn = 0, sn2 = 0;
  const int N = 200000;
  for (int i = 0; i < N; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double z = rng.normal();
    sn += z;
    sn2 += z * z;
  }
  EXPECT_NEAR(su / N, 0.5, 0.005);
  EXPECT_NEAR(sn / N, 0.0, 0.01);
  EXPECT_NEAR(sn2 / N, 1.0, 0.02);
  // Same seed, same stream; per-candidate seeds are distinct and reproducible.
  SplitMix64 a(7), b(7);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.next(), b.next());
  std::set<std::uint64_t> seeds;
  for (int i = 0; i < 1000; ++i) seeds.insert(candidateSeed(1, i));
  EXPECT_EQ(seeds.size(), 1000u);
  EXPECT_EQ(candidateSeed(1, 5), candidateSeed(1, 5));
  EXPECT_NE(candidateSeed(1, 5), candidateSeed(2, 5));
}

TEST(SurfaceSampler, AreaUniformOnABox) {
  // Faces of areas 4*0.1*0.2, 4*0.1*0.3, 4*0.2*0.3: the fraction of samples per face axis must match.
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d(0.1, 0.2, 0.3));
  SurfaceSampler s(box);
  SplitMix64 rng(3);
  int count[3] = {0, 0, 0};
  const int N = 60000;
  for (int i = 0; i < N; ++i) {
    int t = -1;
    const Eigen::Vector3d p = s.sample(rng, &t);
    ASSERT_LT(distanceToTriangle(box, t, p), 1e-12);
    // Which axis is the face normal: the coordinate at its extreme.
    if (std::abs(std::abs(p.x()) - 0.1) < 1e-12)
      ++count[0];
    else if (std::abs(std::abs(p.y()) - 0.2) < 1e-12)
      ++count[1];
    else
      ++count[2];
  }
  const double ax = 0.2 * 0.3, ay = 0.1 * 0.3, az = 0.1 * 0.2, tot = ax + ay + az;
  EXPECT_NEAR(count[0] / double(N), ax / tot, 0.01);
  EXPECT_NEAR(count[1] / double(N), ay / tot, 0.01);
  EXPECT_NEAR(count[2] / double(N), az / tot, 0.01);
}

TEST(Candidates, TwoFingerChordTiltFollowsTheFrictionCone) {
  // On a sphere the chord p1 -> p2 makes the drawn tilt with -n1; |N(0, s)| has mean s sqrt(2/pi).
  const double R = 0.05, mu = 0.4;
  const TriangleMesh sphere = makeIcosphereMesh(R, 5);
  RayCaster rc(sphere);
  SurfaceSampler s(rc.mesh());
  double sum = 0.0;
  int ok = 0;
  for (int i = 0; i < 3000; ++i) {
    SplitMix64 rng(candidateSeed(9, i));
    const CandidateContacts c = generateCandidate(rc, s, 2, mu, rng);
    ASSERT_TRUE(c.ok) << c.failure;
    ASSERT_EQ(c.p_W.size(), 2u);
    for (int k = 0; k < 2; ++k) {
      EXPECT_LT(distanceToTriangle(rc.mesh(), c.triangles[k], c.p_W[k]), 1e-9);
      EXPECT_GT(c.n_W[k].dot(c.p_W[k].normalized()), 0.99);  // outward
    }
    const Eigen::Vector3d chord = (c.p_W[1] - c.p_W[0]).normalized();
    sum += std::acos(std::clamp(chord.dot(-c.p_W[0].normalized()), -1.0, 1.0));
    ++ok;
  }
  EXPECT_NEAR(sum / ok, std::atan(mu) * std::sqrt(2.0 / M_PI), 0.03 * std::atan(mu));
}

TEST(Candidates, FourFingerRaysSpanPlanar120PerpendicularAndTetrahedral) {
  const TriangleMesh sphere = makeIcosphereMesh(0.05, 4);
  RayCaster rc(sphere);
  SurfaceSampler s(rc.mesh());
  double min_phi = 1e9, max_phi = -1e9, min_sep = 1e9, max_sep = -1e9;
  for (int i = 0; i < 2000; ++i) {
    SplitMix64 rng(candidateSeed(4, i));
    const CandidateContacts c = generateCandidate(rc, s, 4, 0.5, rng);
    ASSERT_TRUE(c.ok) << c.failure;
    ASSERT_EQ(c.p_W.size(), 4u);
    const Eigen::Vector3d a = (c.p_W[0] - c.p_W[1]).normalized();
    Eigen::Vector3d d[2];
    for (int k = 0; k < 2; ++k) {
      EXPECT_LT(distanceToTriangle(rc.mesh(), c.triangles[2 + k], c.p_W[2 + k]), 1e-9);
      EXPECT_GT(c.n_W[2 + k].dot(c.p_W[2 + k].normalized()), 0.9);
      // Contacts 3 and 4 lie on the rays through the centre point.
      d[k] = (c.p_W[2 + k] - c.center_W).normalized();
      const double phi = deg(std::acos(std::clamp(d[k].dot(a), -1.0, 1.0)));
      min_phi = std::min(min_phi, phi);
      max_phi = std::max(max_phi, phi);
    }
    const Eigen::Vector3d u = (d[0] - d[0].dot(a) * a).normalized(), v = (d[1] - d[1].dot(a) * a).normalized();
    const double sep = deg(std::acos(std::clamp(u.dot(v), -1.0, 1.0)));
    min_sep = std::min(min_sep, sep);
    max_sep = std::max(max_sep, sep);
  }
  EXPECT_GE(min_phi, 90.0 - 1e-6);
  EXPECT_LE(max_phi, 120.0 + 1e-6);
  EXPECT_LT(min_phi, 91.0);  // the whole range is used
  EXPECT_GT(max_phi, 119.0);
  EXPECT_GE(min_sep, 120.0 - 1e-6);
  EXPECT_LE(max_sep, 180.0 + 1e-6);
  EXPECT_LT(min_sep, 122.0);
  EXPECT_GT(max_sep, 178.0);
}

TEST(Candidates, ThreeFingerRayBetweenPlanar120AndPerpendicular) {
  const TriangleMesh sphere = makeIcosphereMesh(0.05, 4);
  RayCaster rc(sphere);
  SurfaceSampler s(rc.mesh());
  double lo = 1e9, hi = -1e9;
  for (int i = 0; i < 2000; ++i) {
    SplitMix64 rng(candidateSeed(5, i));
    const CandidateContacts c = generateCandidate(rc, s, 3, 0.5, rng);
    ASSERT_TRUE(c.ok) << c.failure;
    const Eigen::Vector3d a = (c.p_W[0] - c.p_W[1]).normalized();
    const double phi = deg(std::acos(std::clamp((c.p_W[2] - c.center_W).normalized().dot(a), -1.0, 1.0)));
    lo = std::min(lo, phi);
    hi = std::max(hi, phi);
  }
  EXPECT_GE(lo, 90.0 - 1e-6);
  EXPECT_LE(hi, 120.0 + 1e-6);
  EXPECT_LT(lo, 91.0);
  EXPECT_GT(hi, 119.0);
}

TEST(Candidates, SecondContactIsDrawnAmongAllExitsOnNonConvexObjects) {
  // Two boxes in a row along x; a straight ray from the outer -x face exits box A at x = -0.05
  // and box B at x = 0.15: both must be chosen sometimes.
  TriangleMesh a = makeBoxMesh(Eigen::Vector3d(0.05, 0.05, 0.05)), b = a;
  for (auto& v : a.vertices) v.x() -= 0.1;
  for (auto& v : b.vertices) v.x() += 0.1;
  RayCaster rc(mergeMeshes({a, b}));
  SurfaceSampler s(rc.mesh());
  int near_exit = 0, far_exit = 0;
  for (int i = 0; i < 4000; ++i) {
    SplitMix64 rng(candidateSeed(11, i));
    const CandidateContacts c = generateCandidate(rc, s, 2, 1e-6, rng);  // no tilt
    ASSERT_TRUE(c.ok) << c.failure;
    if (std::abs(c.p_W[0].x() + 0.15) > 1e-12) continue;
    if (std::abs(c.p_W[1].x() + 0.05) < 1e-9)
      ++near_exit;
    else if (std::abs(c.p_W[1].x() - 0.15) < 1e-9)
      ++far_exit;
    else
      ADD_FAILURE() << "unexpected exit x = " << c.p_W[1].x();
  }
  EXPECT_GT(near_exit, 20);
  EXPECT_GT(far_exit, 20);
  EXPECT_NEAR(double(near_exit) / (near_exit + far_exit), 0.5, 0.15);
}

TEST(Candidates, SameSeedSameCandidate) {
  const TriangleMesh sphere = makeIcosphereMesh(0.05, 3);
  RayCaster rc(sphere);
  SurfaceSampler s(rc.mesh());
  SplitMix64 r1(candidateSeed(1, 17)), r2(candidateSeed(1, 17));
  const CandidateContacts a = generateCandidate(rc, s, 4, 0.5, r1), b = generateCandidate(rc, s, 4, 0.5, r2);
  ASSERT_TRUE(a.ok && b.ok);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(a.p_W[k], b.p_W[k]);
}

namespace {

// The closed box [lo, hi] as a mesh (outward faces).
raygrasp::TriangleMesh boxBetween(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  raygrasp::TriangleMesh m = raygrasp::makeBoxMesh(0.5 * (hi - lo));
  for (auto& v : m.vertices) v += 0.5 * (lo + hi);
  return m;
}

}  // namespace

TEST(SurfaceSampler, OverlappingBoxesDrawOnlyTheUnionsBoundaryByArea) {
  // A = [0,2] x [0,1]^2 and B = [1,3] x [0.2,0.8]^2: the union's boundary is A's surface but the
  // 0.6 x 0.6 patch of its face x = 2 inside B (area 10 - 0.36 = 9.64), and B's surface outside
  // A (faces x = 3, and the four sides over x in [2, 3]: 0.36 + 4 * 0.6 = 2.76). Every draw lies
  // on that boundary, and the share on A's part is 9.64 / 12.4.
  raygrasp::TriangleMesh m = boxBetween({0, 0, 0}, {2, 1, 1});
  const raygrasp::TriangleMesh b = boxBetween({1, 0.2, 0.2}, {3, 0.8, 0.8});
  const int offset = static_cast<int>(m.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const auto& t : b.triangles) m.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  const raygrasp::RayCaster caster(m);
  ASSERT_TRUE(caster.isUnionOfPieces());
  const raygrasp::SurfaceSampler s(caster);
  raygrasp::SplitMix64 rng(3);
  auto strictlyInside = [](const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    return (p.array() > lo.array() + 1e-9).all() && (p.array() < hi.array() - 1e-9).all();
  };
  const int n = 20000;
  int on_a = 0;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d p;
    int t = -1;
    ASSERT_TRUE(s.sampleSurface(rng, caster, &p, &t));
    const bool from_a = t < 12;
    EXPECT_FALSE(from_a ? strictlyInside(p, {1, 0.2, 0.2}, {3, 0.8, 0.8}) : strictlyInside(p, {0, 0, 0}, {2, 1, 1}))
        << p.transpose();
    on_a += from_a;
  }
  EXPECT_NEAR(static_cast<double>(on_a) / n, 9.64 / 12.4, 0.03);
}

#include "raygrasp/geometry/raycast.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <random>
#include <thread>

#include "raygrasp/geometry/primitives.hpp"

using namespace raygrasp;

namespace {
// Distance from p to triangle t of mesh (point-triangle distance, Ericson's closest point).
double pointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * vb * denom + ac * vc * denom)).norm();
}
}  // namespace

TEST(RayCaster, BoxHitsMatchAnalyticPlanes) {
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d(0.1, 0.2, 0.3));
  RayCaster rc(box);
  RayHit h;
  ASSERT_TRUE(rc.firstHit(Eigen::Vector3d(-1, 0.01, 0.02), Eigen::Vector3d::UnitX(), &h));
  EXPECT_NEAR(h.t, 0.9, 1e-7);
  EXPECT_NEAR(h.point.x(), -0.1, 1e-12);
  EXPECT_TRUE(h.entering);
  EXPECT_NEAR((h.normal - Eigen::Vector3d(-1, 0, 0)).norm(), 0.0, 1e-12);
  const auto all = rc.allHits(Eigen::Vector3d(-1, 0.01, 0.02), Eigen::Vector3d::UnitX());
  ASSERT_EQ(all.size(), 2u);
  EXPECT_TRUE(all[0].entering);
  EXPECT_FALSE(all[1].entering);
  EXPECT_NEAR(all[1].point.x(), 0.1, 1e-12);
  EXPECT_NEAR((all[1].normal - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  // t range limits and a miss.
  EXPECT_FALSE(rc.firstHit(Eigen::Vector3d(-1, 0.01, 0.02), Eigen::Vector3d::UnitX(), &h, 0.0, 0.5));
  EXPECT_FALSE(rc.firstHit(Eigen::Vector3d(-1, 5, 0), Eigen::Vector3d::UnitX(), &h));
  // From inside: only the exit.
  const auto inside = rc.allHits(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ());
  ASSERT_EQ(inside.size(), 1u);
  EXPECT_NEAR(inside[0].t, 0.3, 1e-7);
  EXPECT_FALSE(inside[0].entering);
}

TEST(RayCaster, RayThroughSharedDiagonalIsOneCrossing) {
  // The box faces are split along a diagonal: a ray through it must still count once per face.
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  RayCaster rc(box);
  const auto hits = rc.allHits(Eigen::Vector3d(0.0, 0.0, -1.0), Eigen::Vector3d::UnitZ());
  ASSERT_EQ(hits.size(), 2u);
  EXPECT_TRUE(hits[0].entering);
  EXPECT_FALSE(hits[1].entering);
}

TEST(RayCaster, SphereHitsAgreeWithAnalyticIntersection) {
  const double R = 0.05;
  const TriangleMesh s = makeIcosphereMesh(R, 5);
  RayCaster rc(s);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  int hits = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d o = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * 0.2;
    const Eigen::Vector3d target = Eigen::Vector3d(g(rng), g(rng), g(rng)) * 0.01;
    const Eigen::Vector3d d = (target - o).normalized();
    const auto all = rc.allHits(o, d);
    // Analytic sphere: |o + t d| = R.
    const double b = o.dot(d), c = o.squaredNorm() - R * R, disc = b * b - c;
    ASSERT_GT(disc, 0.0);
    const double t0 = -b - std::sqrt(disc), t1 = -b + std::sqrt(disc);
    ASSERT_EQ(all.size(), 2u) << "ray " << i;
    hits += 2;
    // A 5-times subdivided icosphere deviates from the sphere by < 0.1 mm at R = 5 cm.
    EXPECT_NEAR(all[0].t, t0, 2e-4);
    EXPECT_NEAR(all[1].t, t1, 2e-4);
    EXPECT_TRUE(all[0].entering);
    EXPECT_FALSE(all[1].entering);
    for (const RayHit& h : all) {
      const Eigen::Vector3i& t = s.triangles[h.triangle];
      EXPECT_LT(pointTriangleDistance(h.point, s.vertices[t[0]], s.vertices[t[1]], s.vertices[t[2]]), 1e-12);
      EXPECT_GT(h.normal.dot(h.point.normalized()), 0.99);  // outward
    }
  }
  EXPECT_EQ(hits, 1000);
}

TEST(RayCaster, AllHitsOnNonConvexMeshCountsEveryCrossing) {
  // Two disjoint boxes along x: four crossings, alternating entering / leaving.
  TriangleMesh a = makeBoxMesh(Eigen::Vector3d(0.05, 0.05, 0.05));
  TriangleMesh b = a;
  for (auto& v : a.vertices) v.x() -= 0.1;
  for (auto& v : b.vertices) v.x() += 0.1;
  RayCaster rc(mergeMeshes({a, b}));
  const auto hits = rc.allHits(Eigen::Vector3d(-1, 0.01, 0.013), Eigen::Vector3d::UnitX());
  ASSERT_EQ(hits.size(), 4u);
  const double xs[4] = {-0.15, -0.05, 0.05, 0.15};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(hits[i].point.x(), xs[i], 1e-12);
    EXPECT_EQ(hits[i].entering, i % 2 == 0);
  }
}

TEST(RayCaster, ConcurrentQueriesGiveTheSameAnswers) {
  const TriangleMesh s = makeIcosphereMesh(0.05, 3);
  RayCaster rc(s);
  auto run = [&rc](int seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> g;
    double sum = 0.0;
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector3d o = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * 0.2;
      RayHit h;
      if (rc.firstHit(o, (-o).normalized(), &h)) sum += h.t;
    }
    return sum;
  };
  const double serial = run(3);
  std::atomic<int> mismatches{0};
  std::vector<std::thread> ts;
  for (int k = 0; k < 4; ++k)
    ts.emplace_back([&] {
      if (run(3) != serial) ++mismatches;
    });
  for (auto& t : ts) t.join();
  EXPECT_EQ(mismatches.load(), 0);
}

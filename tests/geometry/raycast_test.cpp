#include "raygrasp/geometry/raycast.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <cmath>
#include <random>
#include <thread>

#include "raygrasp/geometry/mesh.hpp"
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
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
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

namespace {

raygrasp::TriangleMesh boxAt(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  raygrasp::TriangleMesh m = raygrasp::makeBoxMesh(0.5 * (hi - lo));
  for (auto& v : m.vertices) v += 0.5 * (lo + hi);
  return m;
}

raygrasp::TriangleMesh joined(const std::vector<raygrasp::TriangleMesh>& parts) {
  raygrasp::TriangleMesh out;
  for (const auto& p : parts) {
    const int base = static_cast<int>(out.vertices.size());
    out.vertices.insert(out.vertices.end(), p.vertices.begin(), p.vertices.end());
    for (const auto& t : p.triangles) out.triangles.push_back(t + Eigen::Vector3i::Constant(base));
  }
  return out;
}

}  // namespace

TEST(RayCaster, OverlappingBoxesAreTheirUnion) {
  // A = [0,2] x [0,1]^2 and B = [1,3] x [0.2,0.8]^2 overlap in x in [1, 2]: the union's boundary
  // along the line y = z = 0.5 is crossed at x = 0 and x = 3 only; A's face x = 2 and B's face
  // x = 1 inside it are not surface.
  const raygrasp::TriangleMesh m = joined({boxAt({0, 0, 0}, {2, 1, 1}), boxAt({1, 0.2, 0.2}, {3, 0.8, 0.8})});
  const raygrasp::RayCaster caster(m);
  EXPECT_EQ(caster.numPieces(), 2);
  EXPECT_TRUE(caster.isUnionOfPieces());
  const auto hits = caster.allHits({-1, 0.5, 0.5}, {1, 0, 0});
  ASSERT_EQ(hits.size(), 2u);
  EXPECT_NEAR(hits[0].point.x(), 0.0, 1e-9);
  EXPECT_TRUE(hits[0].entering);
  EXPECT_NEAR(hits[1].point.x(), 3.0, 1e-9);
  EXPECT_FALSE(hits[1].entering);
  // From inside the overlap the first hit is the union's exit, in either direction.
  raygrasp::RayHit h;
  ASSERT_TRUE(caster.firstHit({1.5, 0.5, 0.5}, {1, 0, 0}, &h));
  EXPECT_NEAR(h.point.x(), 3.0, 1e-9);
  EXPECT_FALSE(h.entering);
  ASSERT_TRUE(caster.firstHit({1.5, 0.5, 0.5}, {-1, 0, 0}, &h));
  EXPECT_NEAR(h.point.x(), 0.0, 1e-9);
  // Outside the overlap's cross-section, A's face x = 2 is surface again.
  const auto side = caster.allHits({-1, 0.1, 0.5}, {1, 0, 0});
  ASSERT_EQ(side.size(), 2u);
  EXPECT_NEAR(side[1].point.x(), 2.0, 1e-9);
  EXPECT_TRUE(caster.inside({1.5, 0.5, 0.5}));
  EXPECT_TRUE(caster.inside({2.5, 0.5, 0.5}));
  EXPECT_TRUE(caster.inside({0.5, 0.1, 0.1}));
  EXPECT_FALSE(caster.inside({2.5, 0.1, 0.5}));
  EXPECT_FALSE(caster.inside({-0.5, 0.5, 0.5}));
  // isSurface: a point of A's face x = 2 inside B is internal; one outside B is boundary.
  int face_x2 = -1;  // a triangle of A (the first 12) on x = 2
  for (int t = 0; t < 12 && face_x2 < 0; ++t) {
    const auto& tri = m.triangles[t];
    if (std::abs(m.vertices[tri[0]].x() - 2) < 1e-12 && std::abs(m.vertices[tri[1]].x() - 2) < 1e-12 &&
        std::abs(m.vertices[tri[2]].x() - 2) < 1e-12)
      face_x2 = t;
  }
  ASSERT_GE(face_x2, 0);
  EXPECT_FALSE(caster.isSurface({2.0, 0.5, 0.5}, face_x2));
  EXPECT_TRUE(caster.isSurface({2.0, 0.1, 0.1}, face_x2));
  // Closest point: from outside the union, on its boundary.
  raygrasp::ClosestPoint cp;
  ASSERT_TRUE(caster.closestPoint({3.5, 0.5, 0.5}, &cp));
  EXPECT_NEAR(cp.distance, 0.5, 1e-9);
  EXPECT_NEAR(cp.point.x(), 3.0, 1e-9);
  EXPECT_FALSE(caster.closestPoint({3.5, 0.5, 0.5}, &cp, 0.4));
  // One closed piece is cast as it is.
  const raygrasp::RayCaster single(boxAt({0, 0, 0}, {2, 1, 1}));
  EXPECT_EQ(single.numPieces(), 1);
  EXPECT_FALSE(single.isUnionOfPieces());
  EXPECT_TRUE(single.inside({1, 0.5, 0.5}));
  EXPECT_FALSE(single.inside({3, 0.5, 0.5}));
}

TEST(RayCaster, ClosestPointMatchesBruteForce) {
  const raygrasp::TriangleMesh m = raygrasp::makeIcosphereMesh(0.05, 3);
  const raygrasp::RayCaster caster(m);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    raygrasp::ClosestPoint cp;
    ASSERT_TRUE(caster.closestPoint(p, &cp));
    // Brute force over a dense barycentric grid of every triangle: never closer than the query.
    double best = 1e9;
    for (const auto& t : m.triangles)
      for (int i = 0; i <= 8; ++i)
        for (int j = 0; i + j <= 8; ++j) {
          const Eigen::Vector3d q = m.vertices[t[0]] + (m.vertices[t[1]] - m.vertices[t[0]]) * (i / 8.0) +
                                    (m.vertices[t[2]] - m.vertices[t[0]]) * (j / 8.0);
          best = std::min(best, (q - p).norm());
        }
    EXPECT_LE(cp.distance, best + 1e-12);
    EXPECT_GT(cp.distance, best - 2e-3);  // the grid's spacing
    EXPECT_NEAR((cp.point - p).norm(), cp.distance, 1e-12);
  }
}

TEST(RayCaster, VhacdClampIsTheUnionOfItsConvexPieces) {
  // medium_clamp_vhacd.obj: 33 overlapping convex pieces. Independent inside test: a point is in
  // a convex piece iff it is behind all of the piece's face planes.
  const std::string path = std::string(RAYGRASP_DATA_DIR) + "/objects/medium_clamp_vhacd.obj";
  const raygrasp::TriangleMesh m = raygrasp::loadMesh(path);
  const raygrasp::RayCaster caster(m);
  ASSERT_GE(caster.numPieces(), 2);
  ASSERT_TRUE(caster.isUnionOfPieces());
  // Pieces by connectivity, recomputed here by shared vertices (the pieces share none).
  std::vector<int> parent(m.vertices.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  for (const auto& t : m.triangles) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::map<int, std::vector<int>> faces_of;
  for (int t = 0; t < static_cast<int>(m.triangles.size()); ++t) faces_of[find(m.triangles[t][0])].push_back(t);
  EXPECT_EQ(static_cast<int>(faces_of.size()), caster.numPieces());
  auto insideConvex = [&](const std::vector<int>& faces, const Eigen::Vector3d& p) {
    for (int t : faces) {
      const auto& tri = m.triangles[t];
      const Eigen::Vector3d a = m.vertices[tri[0]];
      const Eigen::Vector3d n = (m.vertices[tri[1]] - a).cross(m.vertices[tri[2]] - a);
      if (n.norm() < 1e-15) continue;
      if (n.normalized().dot(p - a) > 1e-9) return false;
    }
    return true;
  };
  auto insideUnion = [&](const Eigen::Vector3d& p) {
    for (const auto& [root, faces] : faces_of)
      if (insideConvex(faces, p)) return true;
    return false;
  };
  Eigen::AlignedBox3d box;
  for (const auto& v : m.vertices) box.extend(v);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int agree = 0, total = 0, inside = 0;
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector3d p = box.min() + box.sizes().cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const bool ref = insideUnion(p);
    inside += ref;
    agree += caster.inside(p) == ref;
    ++total;
  }
  EXPECT_GT(inside, 20);
  EXPECT_GE(agree, total - 2);  // points within rounding of a face may go either way
  // Union hits alternate entering / leaving, and the midpoints between them are inside exactly
  // when they follow an entering hit.
  int segments = 0, segments_ok = 0;
  for (int k = 0; k < 100; ++k) {
    const Eigen::Vector3d o = box.min() + box.sizes().cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    Eigen::Vector3d d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    d.normalize();
    const Eigen::Vector3d start = o - d;
    const auto hits = caster.allHits(start, d, 0.0, 2.0);
    for (std::size_t j = 0; j < hits.size(); ++j) {
      EXPECT_EQ(hits[j].entering, j % 2 == 0);
      if (j + 1 < hits.size()) {
        ++segments;
        segments_ok += insideUnion(start + 0.5 * (hits[j].t + hits[j + 1].t) * d) == hits[j].entering;
      }
    }
  }
  EXPECT_GT(segments, 50);
  EXPECT_GE(segments_ok, segments - 2);
}

#include "raygrasp/geometry/hull2d.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include "raygrasp/geometry/random.hpp"

using namespace raygrasp;

namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// The hull's counter-clockwise edges by brute force, as point pairs: (a, b) is an edge when no
// point lies to its right and every point on its line lies between a and b (so collinear points
// inside an edge are not vertices).
std::set<std::pair<std::pair<double, double>, std::pair<double, double>>> bruteForceEdges(
    const std::vector<Eigen::Vector2d>& p) {
  std::set<std::pair<std::pair<double, double>, std::pair<double, double>>> edges;
  for (const auto& a : p)
    for (const auto& b : p) {
      if (a == b) continue;
      bool ok = true;
      for (const auto& q : p) {
        const double c = cross(a, b, q);
        if (c < 0 || (c == 0 && ((q - a).dot(b - a) < 0 || (q - b).dot(a - b) < 0))) {
          ok = false;
          break;
        }
      }
      if (ok) edges.insert({{a.x(), a.y()}, {b.x(), b.y()}});
    }
  return edges;
}

}  // namespace

TEST(Hull2d, MatchesBruteForceOnGridPointsWithRepeatsAndCollinearRuns) {
  SplitMix64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 3 + static_cast<int>(rng.next() % 30);
    std::vector<Eigen::Vector2d> p;
    for (int i = 0; i < n; ++i)  // a 6 x 6 grid: many repeated and collinear points
      p.emplace_back(static_cast<double>(rng.next() % 6), static_cast<double>(rng.next() % 6));
    const std::vector<int> h = convexHull2d(p);
    const auto expected = bruteForceEdges(p);
    if (expected.size() < 3) {  // fewer than three distinct points, or all on one line
      EXPECT_TRUE(h.empty()) << "trial " << trial;
      continue;
    }
    std::set<std::pair<std::pair<double, double>, std::pair<double, double>>> got;
    for (std::size_t i = 0; i < h.size(); ++i) {
      const Eigen::Vector2d& a = p[h[i]];
      const Eigen::Vector2d& b = p[h[(i + 1) % h.size()]];
      got.insert({{a.x(), a.y()}, {b.x(), b.y()}});
    }
    EXPECT_EQ(got, expected) << "trial " << trial;
    EXPECT_EQ(got.size(), h.size()) << "trial " << trial;  // no vertex twice
  }
}

TEST(Hull2d, SquareWithInteriorPointsIsItsCornersCounterClockwise) {
  const std::vector<Eigen::Vector2d> p = {{0.5, 0.5}, {1, 1}, {0, 1}, {0.2, 0.7}, {1, 0}, {0, 0}, {0.5, 0}};
  const std::vector<int> h = convexHull2d(p);
  ASSERT_EQ(h.size(), 4u);
  const std::vector<int> expected = {5, 4, 1, 2};  // (0,0) (1,0) (1,1) (0,1)
  EXPECT_EQ(h, expected);
}

TEST(Hull2d, DegenerateInputsHaveNoHull) {
  EXPECT_TRUE(convexHull2d({}).empty());
  EXPECT_TRUE(convexHull2d({{1, 2}, {1, 2}, {1, 2}}).empty());
  EXPECT_TRUE(convexHull2d({{0, 0}, {1, 1}, {2, 2}, {3, 3}}).empty());
}

TEST(Hull2d, InsideConvexPolygonAgainstTheUnitSquare) {
  const std::vector<Eigen::Vector2d> square = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  SplitMix64 rng(3);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector2d q(rng.uniform(-0.5, 1.5), rng.uniform(-0.5, 1.5));
    // How far q lies outside the square's farthest edge line (<= 0: inside).
    const double outside = std::max({-q.x(), q.x() - 1, -q.y(), q.y() - 1});
    EXPECT_EQ(insideConvexPolygon(square, q, 0.0), outside <= 0) << q.transpose();
    if (std::abs(outside - 0.1) > 1e-9) {
      EXPECT_EQ(insideConvexPolygon(square, q, 0.1), outside <= 0.1) << q.transpose();
    }
  }
  EXPECT_FALSE(insideConvexPolygon({{0, 0}, {1, 0}}, {0.5, 0}, 1.0));
}

// The evaluator's incremental 6-D hull against Qhull (an independent implementation): facet
// counts and epsilon on random point sets, a closed and consistently oriented complex after every
// insertion, refusal of flat sets, and the certified evaluator on both hulls against the dense
// 32-edge linearised bracket.

#include "hull_incremental.hpp"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <limits>
#include <random>

#include "hull_qhull.hpp"
#include "grasping/grasp_samples.hpp"
#include "raygrasp/grasping/linearized_quality.hpp"
#include "raygrasp/grasping/quality.hpp"

namespace raygrasp {
namespace {

using detail::IncrementalHull6;
using detail::Vec6;

std::vector<Vec6> spherePoints(std::mt19937& rng, int n, const Vec6& centre = Vec6::Zero()) {
  std::normal_distribution<double> g;
  std::vector<Vec6> pts;
  for (int i = 0; i < n; ++i) {
    Vec6 p;
    for (int k = 0; k < 6; ++k) p[k] = g(rng);
    pts.push_back(centre + p.normalized());
  }
  return pts;
}

const auto kBall = [](const Vec6& u) { return u.norm(); };

TEST(IncrementalHull, RandomPointsMatchQhull) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 6; ++trial) {
    Vec6 centre = Vec6::Zero();
    centre[trial % 6] = 0.2 * trial;  // the origin off-centre but inside
    const auto pts = spherePoints(rng, 14 + 3 * trial, centre);
    IncrementalHull6 hull;
    ASSERT_TRUE(hull.build(pts));
    EXPECT_TRUE(hull.checkComplex());
    EXPECT_LT(hull.maxOutsideDistance(), 1e-12);
    detail::QhullHull6 qh(static_cast<int>(pts.size()));
    ASSERT_TRUE(qh.build(pts));
    // Points in general position: Qhull's facets are simplices too, the same number.
    EXPECT_EQ(hull.numFacets(), qh.numFacets()) << trial;
    double lower = 0.0;
    Vec6 n;
    ASSERT_TRUE(hull.certifiedLower(kBall, &lower, &n));
    bool ok = false;
    const double eps_qhull = detail::hullEpsilon(pts, &ok);
    ASSERT_TRUE(ok);
    EXPECT_LE(lower, eps_qhull * (1 + 1e-12));
    EXPECT_NEAR(lower, eps_qhull, 1e-10);
    // The bound's direction: a facet whose plane is at distance `lower` from the origin.
    EXPECT_NEAR(n.norm(), 1.0, 1e-12);
  }
}

TEST(IncrementalHull, GrowsBeyondTheWeakestFacetAndStaysClosed) {
  std::mt19937 rng(5);
  const auto pts = spherePoints(rng, 10);
  IncrementalHull6 hull;
  ASSERT_TRUE(hull.build(pts));
  std::vector<Vec6> all = pts;
  std::normal_distribution<double> g;
  for (int step = 0; step < 60; ++step) {
    // Weakest facet: smallest offset; add a point on the unit sphere in its normal direction
    // (the support point of the ball), as the evaluator does.
    int best = -1;
    for (int f = 0; f < hull.numFacetSlots(); ++f)
      if (hull.facet(f).alive && (best < 0 || hull.facet(f).offset < hull.facet(best).offset)) best = f;
    ASSERT_GE(best, 0);
    const Vec6 p = hull.facet(best).normal;
    const auto st = hull.add(p, best);
    ASSERT_NE(st, IncrementalHull6::AddStatus::Failed) << step;
    if (st == IncrementalHull6::AddStatus::Added) all.push_back(p);
    ASSERT_TRUE(hull.checkComplex()) << step;
  }
  EXPECT_LT(hull.maxOutsideDistance(), 1e-12);
  double lower = 0.0;
  ASSERT_TRUE(hull.certifiedLower(kBall, &lower, nullptr));
  bool ok = false;
  EXPECT_NEAR(lower, detail::hullEpsilon(all, &ok), 1e-10);
  EXPECT_TRUE(ok);
  EXPECT_GT(lower, 0.5);  // 70 points on the unit sphere, refined where the hull is thinnest
  EXPECT_LT(lower, 1.0);
  // A point inside is refused; the hull is unchanged and still valid.
  const int facets = hull.numFacets();
  EXPECT_EQ(hull.add(Vec6::Zero(), hull.newFacets().front()), IncrementalHull6::AddStatus::NotBeyond);
  EXPECT_EQ(hull.numFacets(), facets);
  EXPECT_TRUE(hull.valid());
}

TEST(IncrementalHull, FarPointsWithLargeVisibleSetsKeepTheComplexClosed) {
  // Points far outside see many facets at once (visible sets of tens of facets, horizons whose
  // ridges pair through long walks around their 4-faces); the result must match Qhull.
  std::mt19937 rng(17);
  const auto pts = spherePoints(rng, 16);
  IncrementalHull6 hull;
  ASSERT_TRUE(hull.build(pts));
  std::vector<Vec6> all = pts;
  for (int step = 0; step < 12; ++step) {
    Vec6 p = spherePoints(rng, 1).front() * (1.3 + 0.25 * step);
    int best = -1;
    double dist = 0.0;
    for (int f = 0; f < hull.numFacetSlots(); ++f) {
      if (!hull.facet(f).alive) continue;
      const double d = hull.facet(f).normal.dot(p) - hull.facet(f).offset;
      if (d > dist) {
        dist = d;
        best = f;
      }
    }
    if (best < 0) continue;
    ASSERT_EQ(hull.add(p, best), IncrementalHull6::AddStatus::Added) << step;
    all.push_back(p);
    ASSERT_TRUE(hull.checkComplex()) << step;
  }
  EXPECT_LT(hull.maxOutsideDistance(), 1e-11);
  detail::QhullHull6 qh(static_cast<int>(all.size()));
  ASSERT_TRUE(qh.build(all));
  EXPECT_EQ(hull.numFacets(), qh.numFacets());
  double lower = 0.0;
  ASSERT_TRUE(hull.certifiedLower(kBall, &lower, nullptr));
  bool ok = false;
  const double eps = detail::hullEpsilon(all, &ok);
  ASSERT_TRUE(ok);
  EXPECT_LE(lower, eps * (1 + 1e-12));
  EXPECT_NEAR(lower, eps, 1e-10);
}

// One hull object serves every grasp of a thread (the evaluator keeps it thread_local): facet
// slots, free list and scratch survive a build. A large hull, then a small one in the same
// object, must be exactly the small set's hull (facet count as Qhull's, closed complex); every
// add reports the slots it freed (dead, disjoint from the new facets, which are alive).
TEST(IncrementalHull, ReusedAcrossBuildsAndReportsRemovedFacets) {
  std::mt19937 rng(99);
  IncrementalHull6 hull;
  const auto big = spherePoints(rng, 40);
  ASSERT_TRUE(hull.build(big));
  const int big_slots = hull.numFacetSlots();
  const auto small = spherePoints(rng, 11);
  ASSERT_TRUE(hull.build(small));
  EXPECT_TRUE(hull.checkComplex());
  EXPECT_LT(hull.numFacetSlots(), big_slots);
  detail::QhullHull6 qh(static_cast<int>(small.size()));
  ASSERT_TRUE(qh.build(small));
  EXPECT_EQ(hull.numFacets(), qh.numFacets());
  for (int step = 0; step < 30; ++step) {
    int best = -1;
    for (int f = 0; f < hull.numFacetSlots(); ++f)
      if (hull.facet(f).alive && (best < 0 || hull.facet(f).offset < hull.facet(best).offset)) best = f;
    ASSERT_GE(best, 0);
    const int before = hull.numFacets();
    ASSERT_EQ(hull.add(hull.facet(best).normal, best), IncrementalHull6::AddStatus::Added) << step;
    int removed = 0;
    std::vector<char> is_new(hull.numFacetSlots(), 0);
    for (const int f : hull.newFacets()) {
      EXPECT_TRUE(hull.facet(f).alive);
      is_new[f] = 1;
    }
    bool has_best = false;
    for (const int f : hull.removedFacets()) {
      ++removed;
      has_best |= f == best;
      EXPECT_FALSE(hull.facet(f).alive) << step;
      EXPECT_FALSE(is_new[f]) << step;
    }
    EXPECT_TRUE(has_best) << "the facet the point was added beyond is removed";
    EXPECT_EQ(hull.numFacets(), before - removed + static_cast<int>(hull.newFacets().size()));
    ASSERT_TRUE(hull.checkComplex()) << step;
  }
  EXPECT_LT(hull.maxOutsideDistance(), 1e-12);
  // Rebuilding the big set in the same object gives its hull again.
  ASSERT_TRUE(hull.build(big));
  EXPECT_TRUE(hull.checkComplex());
  detail::QhullHull6 qb(static_cast<int>(big.size()));
  ASSERT_TRUE(qb.build(big));
  EXPECT_EQ(hull.numFacets(), qb.numFacets());
}

// The certificate counts the degree of the complex around c along one ray and needs an
// orientation determinant only for facets the ray is not proven to miss. Checked against the
// ray's barycentric coordinates in every facet, solved independently in long double: a facet
// the cheap test calls missed must have a negative coordinate, the ray's own facet all positive,
// and a convex hull is met exactly once.
TEST(IncrementalHull, CertificateRayMissesWhatItClaims) {
  std::mt19937 rng(123);
  for (int trial = 0; trial < 4; ++trial) {
    Vec6 centre = Vec6::Zero();
    centre[trial] = 0.3 * trial;
    auto pts = spherePoints(rng, 12, centre);
    IncrementalHull6 hull;
    ASSERT_TRUE(hull.build(pts));
    for (int step = 0; step < 25 * trial; ++step) {  // refined like the evaluator: thin facets
      int best = -1;
      for (int f = 0; f < hull.numFacetSlots(); ++f)
        if (hull.facet(f).alive && (best < 0 || hull.facet(f).offset < hull.facet(best).offset)) best = f;
      ASSERT_NE(hull.add(centre + hull.facet(best).normal, best), IncrementalHull6::AddStatus::Failed);
    }
    Vec6 ray;
    std::vector<int> cls;
    ASSERT_TRUE(hull.rayClassification(&ray, &cls));
    using Mat6L = Eigen::Matrix<long double, 6, 6>;
    int missed = 0, hit = 0, alive = 0;
    for (int f = 0; f < hull.numFacetSlots(); ++f) {
      if (!hull.facet(f).alive) continue;
      ++alive;
      ASSERT_GE(cls[f], 0) << "c beneath every facet";
      Mat6L A;
      for (int j = 0; j < 6; ++j) A.col(j) = (hull.point(hull.facet(f).v[j]) - hull.reference()).cast<long double>();
      const Eigen::Matrix<long double, 6, 1> beta = A.fullPivLu().solve(ray.cast<long double>());
      const bool met = beta.minCoeff() > 0;
      hit += met;
      if (cls[f] == 1) {
        ++missed;
        EXPECT_LT(beta.minCoeff(), 0) << "trial " << trial << " facet " << f;
      }
      if (cls[f] == 2) {
        EXPECT_TRUE(met);
        for (int j = 0; j < 6; ++j) EXPECT_NEAR(static_cast<double>(beta[j] / beta.sum()), 1.0 / 6.0, 1e-9);
      }
    }
    EXPECT_EQ(hit, 1) << "a convex hull is met once by a ray from inside";
    EXPECT_EQ(std::count(cls.begin(), cls.end(), 2), 1);
    // Tilted towards the ray's own facet's normal, the cheap test settles nearly every facet of a
    // convex hull (all but a few near-coplanar neighbours of that facet; ~99.5 % on the
    // evaluator's hulls).
    EXPECT_GE(missed, alive - 1 - alive / 20) << "trial " << trial << ": " << missed << " of " << alive;
    // Arbitrary rays, with an arbitrary second tilt q (q . r > 0) or none: the facet each one
    // meets must never be called missed.
    std::normal_distribution<double> g;
    for (int r = 0; r < 40; ++r) {
      Vec6 dir, tilt;
      for (int k = 0; k < 6; ++k) dir[k] = g(rng), tilt[k] = g(rng);
      if (tilt.dot(dir) < 0) tilt = -tilt;
      if (r % 4 == 3) tilt = dir + 0.01 * tilt;  // nearly the ray itself
      ASSERT_TRUE(hull.rayClassification(&ray, &cls, &dir, r % 2 ? &tilt : nullptr));
      int met_count = 0;
      for (int f = 0; f < hull.numFacetSlots(); ++f) {
        if (!hull.facet(f).alive) continue;
        Mat6L A;
        for (int j = 0; j < 6; ++j) A.col(j) = (hull.point(hull.facet(f).v[j]) - hull.reference()).cast<long double>();
        const Eigen::Matrix<long double, 6, 1> beta = A.fullPivLu().solve(dir.cast<long double>());
        if (beta.minCoeff() >= 0) {
          ++met_count;
          EXPECT_EQ(cls[f], 0) << "trial " << trial << " ray " << r << ": a met facet called missed";
        }
      }
      EXPECT_EQ(met_count, 1);
    }
    double lower = 0.0;
    ASSERT_TRUE(hull.certifiedLower(kBall, &lower, nullptr));
  }
}

TEST(IncrementalHull, FlatOrTinySetsAreRefused) {
  std::mt19937 rng(8);
  auto pts = spherePoints(rng, 20);
  for (Vec6& p : pts) p[5] = 0.0;  // all in a hyperplane
  IncrementalHull6 hull;
  EXPECT_FALSE(hull.build(pts));
  EXPECT_FALSE(hull.valid());
  EXPECT_FALSE(hull.build(spherePoints(rng, 6)));
  // A duplicate-heavy but full-dimensional set still builds and certifies.
  auto dup = spherePoints(rng, 12);
  const auto copy = dup;
  dup.insert(dup.end(), copy.begin(), copy.end());
  for (int i = 0; i < 5; ++i) dup.push_back(copy[i] + Vec6::Constant(1e-15));
  ASSERT_TRUE(hull.build(dup));
  EXPECT_TRUE(hull.checkComplex());
  double lower = 0.0;
  EXPECT_TRUE(hull.certifiedLower(kBall, &lower, nullptr));
  bool ok = false;
  EXPECT_NEAR(lower, detail::hullEpsilon(copy, &ok), 1e-10);
}

TEST(IncrementalHull, EvaluatorAgreesWithQhullPathAndDenseBracket) {
  std::mt19937 rng(2024);
  int fc = 0, incremental = 0;
  for (int s = 0; s < 10; ++s) {
    const Grasp g = testing::randomSphereGrasp(rng, 3 + s % 4, 0.3 + 0.1 * (s % 4));
    QualityOptions a, b;
    a.tolerance = b.tolerance = 1e-3;
    b.hull = QualityHull::Qhull;
    const QualityResult ra = evaluateQuality(g, Measure::Q1, a);
    const QualityResult rb = evaluateQuality(g, Measure::Q1, b);
    EXPECT_EQ(rb.hull_used, QualityHull::Qhull);
    incremental += ra.hull_used == QualityHull::Incremental;
    EXPECT_EQ(ra.force_closure, rb.force_closure) << ra.summary() << " / " << rb.summary();
    // Both intervals contain the true value: they overlap.
    EXPECT_LE(ra.lower, rb.upper * (1 + 1e-12) + 1e-15);
    EXPECT_LE(rb.lower, ra.upper * (1 + 1e-12) + 1e-15);
    if (ra.force_closure) {
      ++fc;
      EXPECT_LE(ra.upper - ra.lower, 1e-3 * ra.upper * (1 + 1e-9));
    }
    // Dense bracket: 32 edges. (256 edges would be the ideal reference, but Qhull needs 5-20 s per
    // pair at 64 edges on 3-5 contacts and fails with precision errors at 128 and 256.)
    if (s < 3) testing::expectInsideLinearisedBracket(g, Measure::Q1, ra, 32);
  }
  EXPECT_GE(fc, 4);
  EXPECT_GE(incremental, 8);  // the custom hull is the normal path, Qhull the rare fallback
}

TEST(IncrementalHull, Q2AndTaskWrenchOnBothHulls) {
  std::mt19937 rng(77);
  for (int s = 0; s < 3; ++s) {
    const Grasp g = testing::randomSphereGrasp(rng, 3, 0.6);
    QualityOptions a, b;
    b.hull = QualityHull::Qhull;
    const QualityResult ra = evaluateQuality(g, Measure::Q2, a);
    const QualityResult rb = evaluateQuality(g, Measure::Q2, b);
    EXPECT_LE(ra.lower, rb.upper * (1 + 1e-12) + 1e-15);
    EXPECT_LE(rb.lower, ra.upper * (1 + 1e-12) + 1e-15);
    testing::expectInsideLinearisedBracket(g, Measure::Q2, ra, 5);
    // Three contacts give six contact-normal supports, too few for a 6-D start: the evaluator
    // falls back to its axis-support start, still on its own hull.
    if (ra.force_closure) {
      EXPECT_EQ(ra.hull_used, QualityHull::Incremental) << ra.summary();
    }
  }
}

}  // namespace
}  // namespace raygrasp

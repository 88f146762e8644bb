// Certified Q1/Q2: hand-derived cases, cross-checks against Qhull on dense inscribed and
// circumscribed pyramids (an independent method), invariances, non-force-closure and degenerate input.

#include "raygrasp/grasping/quality.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>

#include "grasping/grasp_samples.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/grasping/linearized_quality.hpp"

namespace raygrasp {
namespace {

using testing::cubeFaceGrasp;
using testing::expectInsideLinearisedBracket;
using testing::randomSphereGrasp;

TEST(Quality, CubeFacesQ1MatchesHandDerivedDiagonalTorque) {
  // Six contacts at the face centres of a cube, lambda = 1/a. For a pure torque direction
  // u = [0 ; tau], v_i = tau x n_i, so s_i = mu |tau x n_i|; with tau = (1,1,1)/sqrt(3) every face
  // gives mu sqrt(2/3): Q1 <= mu sqrt(2/3), and that direction binds.
  const double mu = 0.5;
  const Grasp g = cubeFaceGrasp(mu);
  Wrench u = Wrench::Zero();
  u.tail<3>() = Eigen::Vector3d(1, 1, 1).normalized();
  EXPECT_NEAR(wrenchSupport(g, Measure::Q1, u), mu * std::sqrt(2.0 / 3.0), 1e-15);
  EXPECT_NEAR(wrenchSupport(g, Measure::Q2, u), 6 * mu * std::sqrt(2.0 / 3.0), 1e-14);
  const double exact = mu * std::sqrt(2.0 / 3.0);
  for (QualityHull hull : {QualityHull::Incremental, QualityHull::Qhull}) {
    QualityOptions o;
    o.hull = hull;
    const QualityResult r = evaluateQuality(g, Measure::Q1, o);
    EXPECT_TRUE(r.force_closure);
    EXPECT_EQ(r.hull_used, hull);
    // The certified interval contains the hand-derived value and is as narrow as asked.
    EXPECT_LE(r.lower, exact * (1 + 1e-12));
    EXPECT_GE(r.upper, exact * (1 - 1e-12));
    EXPECT_NEAR(r.value, exact, 1e-4 * mu);
    EXPECT_LE(r.upper - r.lower, 1e-4 * r.upper * (1 + 1e-9));
    EXPECT_LT(r.weakest_direction.head<3>().norm(), 2e-2);
  }
  const QualityResult r = evaluateQuality(g, Measure::Q1);
  // The binding direction is (nearly) a pure torque along a cube diagonal.
  expectInsideLinearisedBracket(g, Measure::Q1, r, 16);
}

TEST(Quality, CubeFacesQ2HandDerivedAxisTorque) {
  // Pure torque about z: the four side faces give mu each, top and bottom 0 (v = 0): h = 4 mu.
  const double mu = 0.5;
  const Grasp g = cubeFaceGrasp(mu);
  Wrench u = Wrench::Zero();
  u[5] = 1.0;
  EXPECT_NEAR(wrenchSupport(g, Measure::Q2, u), 4 * mu, 1e-15);
  const QualityResult r = evaluateQuality(g, Measure::Q2);
  EXPECT_TRUE(r.force_closure);
  EXPECT_LE(r.upper, 4 * mu + 1e-12);
  // Symmetric Q2 converges slowly here (a 5-D face of the Minkowski sum binds); the interval is
  // still certified.
  EXPECT_GT(r.lower, 0.9 * 4 * mu);
}

TEST(Quality, RandomGraspsAgreeWithDenseLinearisation) {
  std::mt19937 rng(7);
  int force_closure = 0;
  for (int s = 0; s < 8; ++s) {
    const Grasp g = randomSphereGrasp(rng, 4 + s % 2, 0.3 + 0.1 * (s % 5));
    const QualityResult r = evaluateQuality(g, Measure::Q1);
    ASSERT_LE(r.lower, r.upper);
    if (r.force_closure) {
      ++force_closure;
      EXPECT_LE(r.upper - r.lower, 1e-4 * r.upper * (1 + 1e-9)) << r.summary();
      // 24 edges (1 - cos(pi/24) < 0.9 % of mu lost per cone): close, and never above `upper`.
      LinearizedOptions lo;
      lo.edges = 24;
      const double lin = linearizedQuality(g, Measure::Q1, lo).value;
      EXPECT_NEAR(lin, r.value, 5e-2 * r.value + 1e-12);
      EXPECT_LE(lin, r.upper * (1 + 1e-9));
    }
    expectInsideLinearisedBracket(g, Measure::Q1, r, 12);
  }
  EXPECT_GE(force_closure, 4);  // the sample must exercise the force-closure path
}

TEST(Quality, Q2AgreesWithMinkowskiLinearisation) {
  std::mt19937 rng(11);
  for (int s = 0; s < 4; ++s) {
    const Grasp g = randomSphereGrasp(rng, 3, 0.6);
    const QualityResult r = evaluateQuality(g, Measure::Q2);
    ASSERT_LE(r.lower, r.upper);
    expectInsideLinearisedBracket(g, Measure::Q2, r, 5);
  }
}

TEST(Quality, Q1AtMostQ2AtMostKTimesQ1) {
  std::mt19937 rng(3);
  for (int s = 0; s < 8; ++s) {
    const int k = 4 + s % 3;
    const Grasp g = randomSphereGrasp(rng, k);
    const QualityResult q1 = evaluateQuality(g, Measure::Q1);
    const QualityResult q2 = evaluateQuality(g, Measure::Q2);
    EXPECT_LE(q1.lower, q2.upper * (1 + 1e-12));
    EXPECT_LE(q2.lower, k * q1.upper * (1 + 1e-12));
    EXPECT_EQ(q1.force_closure, q2.force_closure) << q1.summary() << " / " << q2.summary();
  }
}

TEST(Quality, InvariantUnderRigidMotion) {
  std::mt19937 rng(5);
  for (int s = 0; s < 4; ++s) {
    const Grasp g = randomSphereGrasp(rng, 4);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.3 + s, Eigen::Vector3d(1, 2 - s, 0.5).normalized()).toRotationMatrix();
    const Eigen::Vector3d t(0.3, -1.2, 0.07 * s);
    Grasp h = g;
    h.torque_origin = R * g.torque_origin + t;
    for (Contact& c : h.contacts) {
      c.position = R * c.position + t;
      c.normal = R * c.normal;
    }
    for (Measure m : {Measure::Q1, Measure::Q2}) {
      const QualityResult a = evaluateQuality(g, m), b = evaluateQuality(h, m);
      EXPECT_EQ(a.force_closure, b.force_closure);
      // Both intervals contain the same true value.
      EXPECT_LE(a.lower, b.upper * (1 + 1e-9) + 1e-15);
      EXPECT_LE(b.lower, a.upper * (1 + 1e-9) + 1e-15);
      EXPECT_NEAR(a.value, b.value, std::max(a.upper - a.lower, b.upper - b.lower) + 1e-4 * a.upper + 1e-12);
    }
  }
}

TEST(Quality, AllNormalsInAHalfSpaceIsNotForceClosure) {
  // n_z >= 0.6 > mu / sqrt(1 + mu^2): no finger can push along +z (u = +z force: every s_i < 0).
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> ang(0, 2 * M_PI), z(0.6, 1.0);
  for (int s = 0; s < 5; ++s) {
    Grasp g;
    g.friction = 0.5;
    g.torque_scale = 20;
    for (int i = 0; i < 5; ++i) {
      const double zz = z(rng), a = ang(rng), rr = std::sqrt(1 - zz * zz);
      const Eigen::Vector3d n(rr * std::cos(a), rr * std::sin(a), zz);
      g.contacts.push_back({0.05 * n, n});
    }
    for (Measure m : {Measure::Q1, Measure::Q2}) {
      const QualityResult r = evaluateQuality(g, m);
      EXPECT_FALSE(r.force_closure);
      EXPECT_EQ(r.value, 0.0);
      EXPECT_EQ(r.lower, 0.0);
      EXPECT_LE(r.upper, 1e-6);
    }
  }
}

TEST(Quality, TwoContactsAreNeverForceClosure) {
  Grasp g;
  g.friction = 2.0;  // even with huge friction: no torque about the contact line
  g.torque_scale = 10;
  g.torque_origin = Eigen::Vector3d(0.01, 0.02, 0.0);
  g.contacts = {{{0.1, 0, 0}, {1, 0, 0}}, {{-0.1, 0, 0}, {-1, 0, 0}}};
  for (Measure m : {Measure::Q1, Measure::Q2}) {
    const QualityResult r = evaluateQuality(g, m);
    EXPECT_FALSE(r.force_closure);
    EXPECT_EQ(r.value, 0.0);
    EXPECT_LE(r.upper, 1e-12);
    EXPECT_NEAR(wrenchSupport(g, m, r.weakest_direction), 0.0, 1e-12);
  }
}

TEST(Quality, ContactsOnOneFlatFaceAreNotForceClosure) {
  Grasp g;
  g.friction = 0.8;
  g.torque_scale = 10;
  for (int i = 0; i < 4; ++i) {
    const double a = i * M_PI / 2;
    g.contacts.push_back({{0.05 * std::cos(a), 0.05 * std::sin(a), 0.05}, {0, 0, 1}});
  }
  const QualityResult r = evaluateQuality(g, Measure::Q1);
  EXPECT_FALSE(r.force_closure);
  EXPECT_LE(r.upper, 1e-6);
}

TEST(Quality, CoplanarRimContactsMatchLinearisation) {
  // Four contacts on the rim of a disc (coplanar points, in-plane normals): force-closure thanks
  // to friction; a geometrically degenerate but valid input.
  Grasp g;
  g.friction = 0.5;
  g.torque_scale = 20;
  for (int i = 0; i < 4; ++i) {
    const double a = i * M_PI / 2 + 0.3 * (i % 2);
    const Eigen::Vector3d n(std::cos(a), std::sin(a), 0);
    g.contacts.push_back({0.05 * n, n});
  }
  for (Measure m : {Measure::Q1, Measure::Q2}) {
    const QualityResult r = evaluateQuality(g, m);
    EXPECT_LE(r.lower, r.upper);
    expectInsideLinearisedBracket(g, m, r, m == Measure::Q1 ? 16 : 4);
  }
}

TEST(Quality, DegenerateInputNeverThrowsNorOverstates) {
  std::mt19937 rng(21);
  std::vector<Grasp> cases;
  Grasp base = randomSphereGrasp(rng, 4);
  Grasp dup = base;
  dup.contacts[3] = dup.contacts[2];  // exact duplicate contact
  cases.push_back(dup);
  Grasp near = base;
  near.contacts.push_back(base.contacts[1]);
  near.contacts.back().position += Eigen::Vector3d(1e-13, -1e-13, 0);  // near-duplicate
  cases.push_back(near);
  Grasp at_origin = base;
  at_origin.torque_origin = base.contacts[0].position;  // contact at the torque origin
  cases.push_back(at_origin);
  Grasp low_mu = base;
  low_mu.friction = 1e-9;
  cases.push_back(low_mu);
  Grasp same_point = base;
  for (Contact& c : same_point.contacts) c.position = base.contacts[0].position;
  cases.push_back(same_point);
  cases.push_back(cubeFaceGrasp(1e-6));
  Grasp high_mu = base;
  high_mu.friction = 1e6;  // cones nearly half-spaces: huge, thin wrench sets
  cases.push_back(high_mu);
  Grasp coplanar = base;  // all four contacts on one great circle, normals in its plane
  for (int i = 0; i < 4; ++i) {
    const double a = 0.4 + 1.7 * i;
    const Eigen::Vector3d d(std::cos(a), std::sin(a), 0.0);
    coplanar.contacts[i] = {0.05 * d, d};
  }
  cases.push_back(coplanar);
  for (const Grasp& g : cases) {
    for (Measure m : {Measure::Q1, Measure::Q2}) {
      QualityResult r;
      ASSERT_NO_THROW(r = evaluateQuality(g, m));
      EXPECT_LE(r.lower, r.upper);
      EXPECT_GE(r.lower, 0.0);
      if (m == Measure::Q1) expectInsideLinearisedBracket(g, m, r, 8);
    }
  }
}

TEST(Quality, WeakGraspWithSliverFacetsStaysOnTheIncrementalHull) {
  // bench_quality grasp 69: a weak grasp (Q1 ~ 6.1e-4) whose refined hull has a facet with an
  // orientation determinant below the double-precision margin; the long-double re-test certifies
  // it, so the evaluator neither gives up nor hands the grasp to Qhull.
  Grasp g;
  g.friction = 0.5;
  g.torque_scale = 20.0;
  g.contacts = {{{-0.0013166062736564667, -0.024676855561196542, -0.04346630128653705},
                 {-0.026332125473129332, -0.49353711122393079, -0.86932602573074091}},
                {{-0.02220451066254478, -0.044739156980250584, -0.0023167949700892789},
                 {-0.44409021325089554, -0.89478313960501166, -0.046335899401785577}},
                {{-0.036023198310742417, 0.02948233976671329, 0.018251597884705911},
                 {-0.72046396621484832, 0.58964679533426578, 0.36503195769411817}},
                {{-0.018673242901881212, -0.045943179959194391, -0.0063666486289430521},
                 {-0.37346485803762419, -0.91886359918388782, -0.12733297257886103}}};
  QualityOptions o;
  o.tolerance = 1e-3;
  const QualityResult r = evaluateQuality(g, Measure::Q1, o);
  ASSERT_TRUE(r.force_closure) << r.summary();
  EXPECT_LE(r.upper - r.lower, 1e-3 * r.upper * (1 + 1e-9));
  if (std::numeric_limits<long double>::epsilon() < 1e-3 * std::numeric_limits<double>::epsilon()) {
    EXPECT_EQ(r.hull_used, QualityHull::Incremental);
  }
  QualityOptions q = o;
  q.hull = QualityHull::Qhull;
  const QualityResult rq = evaluateQuality(g, Measure::Q1, q);
  EXPECT_LE(r.lower, rq.upper * (1 + 1e-12));
  EXPECT_LE(rq.lower, r.upper * (1 + 1e-12));
  expectInsideLinearisedBracket(g, Measure::Q1, r, 16);
}

// The bench_quality generator's first grasps (seed 2026): the incremental hull's certificate
// (one-ray degree count, hull_incremental.cpp) against the Qhull-only path, both measures at the
// bench's gap. Certified intervals of the same quantity must overlap, and the incremental one
// must be closed to the gap without handing the grasp to Qhull.
TEST(Quality, BenchGraspsAgreeWithTheQhullPath) {
  std::mt19937 rng(2026);
  std::normal_distribution<double> gauss;
  int fc = 0;
  for (int s = 0; s < 12; ++s) {
    Grasp g;
    g.friction = 0.5;
    g.torque_scale = 20.0;
    for (int i = 0; i < 4; ++i) {
      Eigen::Vector3d d(gauss(rng), gauss(rng), gauss(rng));
      d.normalize();
      g.contacts.push_back({0.05 * d, d});
    }
    for (Measure m : {Measure::Q1, Measure::Q2}) {
      QualityOptions a, b;
      a.tolerance = b.tolerance = 1e-3;
      b.hull = QualityHull::Qhull;
      const QualityResult ra = evaluateQuality(g, m, a);
      const QualityResult rb = evaluateQuality(g, m, b);
      EXPECT_EQ(ra.hull_used, QualityHull::Incremental) << s << " " << measureName(m);
      EXPECT_LE(ra.lower, rb.upper * (1 + 1e-12) + 1e-15) << s << " " << measureName(m);
      EXPECT_LE(rb.lower, ra.upper * (1 + 1e-12) + 1e-15) << s << " " << measureName(m);
      if (ra.force_closure) {
        fc += m == Measure::Q1;
        EXPECT_LE(ra.upper - ra.lower, 1e-3 * ra.upper * (1 + 1e-9));
      }
    }
  }
  EXPECT_GE(fc, 5);
}

TEST(Quality, BadInputThrowsInputError) {
  Grasp g = cubeFaceGrasp(0.5);
  Grasp nan = g;
  nan.contacts[0].position.x() = std::nan("");
  EXPECT_THROW(evaluateQuality(nan, Measure::Q1), InputError);
  Grasp zero = g;
  zero.contacts[1].normal.setZero();
  EXPECT_THROW(evaluateQuality(zero, Measure::Q1), InputError);
  Grasp mu = g;
  mu.friction = 0.0;
  EXPECT_THROW(evaluateQuality(mu, Measure::Q2), InputError);
  Grasp one = g;
  one.contacts.resize(1);
  EXPECT_THROW(evaluateQuality(one, Measure::Q1), InputError);
  Grasp seven = g;
  seven.contacts.push_back(g.contacts[0]);
  EXPECT_THROW(evaluateQuality(seven, Measure::Q1), InputError);
  QualityOptions bad;
  bad.tolerance = 0.0;
  EXPECT_THROW(evaluateQuality(g, Measure::Q1, bad), InputError);
  // An absurd step count is refused up front (it used to overflow the Qhull path's buffer size).
  for (const int steps : {-1, 1000001, std::numeric_limits<int>::max()}) {
    QualityOptions many;
    many.max_iterations = steps;
    many.hull = QualityHull::Qhull;
    EXPECT_THROW(evaluateQuality(g, Measure::Q1, many), InputError) << steps;
  }
  EXPECT_THROW(parseMeasure("q3"), InputError);
  EXPECT_EQ(parseMeasure("Q2"), Measure::Q2);
}

TEST(Quality, CoarseToleranceStillBracketsTheFineValue) {
  std::mt19937 rng(13);
  const Grasp g = randomSphereGrasp(rng, 5);
  QualityOptions coarse;
  coarse.tolerance = 0.05;
  const QualityResult a = evaluateQuality(g, Measure::Q1, coarse);
  const QualityResult b = evaluateQuality(g, Measure::Q1);
  EXPECT_LE(a.lower, b.upper * (1 + 1e-12));
  EXPECT_GE(a.upper, b.lower * (1 - 1e-12));
  EXPECT_LE(a.iterations, b.iterations);
}

}  // namespace
}  // namespace raygrasp

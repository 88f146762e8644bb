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
using testing::randomSoftSphereGrasp;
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

// stop_below (the planner's refinement asks only whether a grasp can beat a score): with the
// target above a grasp's quality the evaluation stops early with an upper bound under the target
// and an interval that still brackets the full evaluation's; with the target below it (or 0) the
// result is the full evaluation's.
TEST(Quality, StopBelowStopsEarlyAndStaysCertified) {
  std::mt19937 rng(29);
  int stopped_early = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Grasp g = randomSphereGrasp(rng, 4);
    const QualityResult full = evaluateQuality(g, Measure::Q1);
    if (!full.force_closure) continue;
    QualityOptions above;
    above.stop_below = 2.0 * full.upper;
    const QualityResult a = evaluateQuality(g, Measure::Q1, above);
    EXPECT_LT(a.upper, above.stop_below);
    EXPECT_LE(a.lower, full.upper * (1 + 1e-12));
    EXPECT_GE(a.upper, full.lower * (1 - 1e-12));
    EXPECT_LE(a.iterations, full.iterations);
    stopped_early += a.iterations < full.iterations ? 1 : 0;
    QualityOptions below;
    below.stop_below = 0.5 * full.lower;
    const QualityResult b = evaluateQuality(g, Measure::Q1, below);
    EXPECT_EQ(b.lower, full.lower);
    EXPECT_EQ(b.upper, full.upper);
    EXPECT_EQ(b.iterations, full.iterations);
  }
  EXPECT_GT(stopped_early, 5);
  QualityOptions bad;
  bad.stop_below = -1.0;
  EXPECT_THROW(bad.validate(), InputError);
}

// ---- Soft-finger contacts (Murray, Li & Sastry §5.2.1): cone plus |tau_n| <= gamma f_n. ----

// Two opposed soft contacts on a sphere of radius R (p = +-R x, outward normals +-x, lambda = 1/R).
// With u = [a ; b] and g = lambda gamma, v_1 = a + b x e_x, v_2 = a - b x e_x, so with P = (a_y, a_z)
// and B = (b_z, -b_y): s_1 = -a_x + mu |P + B| + g |b_x|, s_2 = a_x + mu |P - B| + g |b_x|.
// max(s_1, s_2) >= max(|a_x|, mu m) + g |b_x| with m = max(|P|, |B|) (triangle inequality; the
// a_x that balances s_1 = s_2 is at most mu min(|P|, |B|)), while |u|^2 <= a_x^2 + 2 m^2 + b_x^2.
// With t = max(|a_x|, mu m): 1 <= (1 + 2/mu^2) t^2 + b_x^2, and t + g |b_x| is concave along that
// ellipse, so the minimum is at an end: Q1 = min(mu / sqrt(2 + mu^2), g), attained by P = B,
// a_x = mu |P| (a force along y with the torque about z that cancels it at one contact) or by
// the pure torque about the contact line.
double opposedSoftQ1(double mu, double gamma_m, double radius_m) {
  return std::min(mu / std::sqrt(2.0 + mu * mu), gamma_m / radius_m);
}

Grasp opposedSoftGrasp(double mu, double gamma_m, double radius_m) {
  Grasp g;
  g.friction = mu;
  g.torque_scale = 1.0 / radius_m;
  g.contact_model = ContactModel::Soft;
  g.torsional_friction_m = gamma_m;
  g.contacts = {{{radius_m, 0, 0}, {1, 0, 0}}, {{-radius_m, 0, 0}, {-1, 0, 0}}};
  return g;
}

TEST(SoftContact, SupportFunctionIsTheMaximumOverTheCylinder) {
  // h_i(u) against brute force over the set's extreme points: the cone circle at tau = +-gamma.
  std::mt19937 rng(31);
  std::normal_distribution<double> gauss;
  for (int s = 0; s < 20; ++s) {
    Grasp g = randomSoftSphereGrasp(rng, 3, 0.4 + 0.05 * (s % 5), 0.002 + 0.001 * (s % 7));
    g.contacts[1].model = ContactModel::Point;  // a mixed grasp: contact 1 has no torsion
    Wrench u;
    for (int j = 0; j < 6; ++j) u[j] = gauss(rng);
    double brute = 0.0;  // Q1: max(0, max over contacts and extreme points)
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d n = g.contacts[i].normal;
      const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
      const Eigen::Vector3d r = g.torque_scale * (g.contacts[i].position - g.torque_origin);
      const double gamma = i == 1 ? 0.0 : g.torsional_friction_m;
      for (int k = 0; k < 20000; ++k) {
        const double a = 2 * M_PI * k / 20000;
        const Eigen::Vector3d f = -n + g.friction * (std::cos(a) * t1 + std::sin(a) * t2);
        for (double tau : {gamma, -gamma}) {
          Wrench w;
          w.head<3>() = f;
          w.tail<3>() = r.cross(f) + g.torque_scale * tau * n;
          brute = std::max(brute, u.dot(w));
        }
      }
    }
    Wrench p;
    const double h = wrenchSupport(g, Measure::Q1, u, &p);
    EXPECT_GE(h, brute - 1e-12);
    EXPECT_LE(h, brute + 1e-6 * u.norm());      // the 20,000-gon misses at most ~1.2e-8 of mu |v_t|
    EXPECT_NEAR(u.dot(p), h, 1e-12 * (1 + h));  // the maximiser attains it
  }
}

TEST(SoftContact, TwoOpposedSoftContactsOnASphereMatchTheHandDerivedValue) {
  const double R = 0.05;
  for (const auto& [mu, gamma] :
       {std::pair{0.5, 0.002}, std::pair{0.5, 0.05}, std::pair{0.8, 0.01}, std::pair{0.3, 1.0}}) {
    const double exact = opposedSoftQ1(mu, gamma, R);
    const Grasp g = opposedSoftGrasp(mu, gamma, R);
    for (QualityHull hull : {QualityHull::Incremental, QualityHull::Qhull}) {
      QualityOptions o;
      o.tolerance = 1e-3;
      o.hull = hull;
      const QualityResult r = evaluateQuality(g, Measure::Q1, o);
      SCOPED_TRACE(std::to_string(mu) + " " + std::to_string(gamma) + " " + r.summary());
      ASSERT_TRUE(r.force_closure);
      EXPECT_LE(r.lower, exact * (1 + 1e-12));
      EXPECT_GE(r.upper, exact * (1 - 1e-12));
      // Torsion-limited: a flat face of the set binds and the interval closes. Force-limited: the
      // minimum is attained on a whole circle of directions (P = B turned about x), which a
      // polytope approaches slowly; the interval stays certified, only wider.
      const bool torsion_limited = gamma / R < mu / std::sqrt(2.0 + mu * mu);
      EXPECT_LE(r.upper - r.lower, (torsion_limited ? 1e-3 : 1e-2) * r.upper * (1 + 1e-9));
    }
    // The point-contact pair is never force-closure; a soft pair with gamma = 0 is the same grasp.
    Grasp point = g;
    point.contact_model = ContactModel::Point;
    EXPECT_FALSE(evaluateQuality(point, Measure::Q1).force_closure);
    Grasp zero = g;
    zero.torsional_friction_m = 0.0;
    EXPECT_FALSE(evaluateQuality(zero, Measure::Q1).force_closure);
  }
  // The two branches: torsion-limited (pure torque about the contact line binds) and force-limited.
  Wrench torsion = Wrench::Zero();
  torsion[3] = 1.0;
  EXPECT_NEAR(wrenchSupport(opposedSoftGrasp(0.5, 0.002, R), Measure::Q1, torsion), 0.002 / R, 1e-15);
  Wrench mixed = Wrench::Zero();
  const double mu = 0.5, p = 1.0 / std::sqrt(2.0 + mu * mu);
  mixed << mu * p, p, 0, 0, 0, p;
  EXPECT_NEAR(wrenchSupport(opposedSoftGrasp(mu, 0.05, R), Measure::Q1, mixed), mu * p, 1e-15);
}

TEST(SoftContact, RandomGraspsStayInsideTheLinearisedBracket) {
  // Inscribed k-gon x {+-gamma} lies inside each soft set, circumscribed k-gon x {+-gamma}
  // contains it: Qhull on them brackets the certified interval, for 2, 3 and 4 contacts.
  std::mt19937 rng(41);
  int force_closure = 0;
  for (int s = 0; s < 18; ++s) {
    const int n = 2 + s % 3;
    const Grasp g = randomSoftSphereGrasp(rng, n, 0.3 + 0.1 * (s % 5), 0.001 + 0.002 * (s % 6));
    for (Measure m : {Measure::Q1, Measure::Q2}) {
      if (m == Measure::Q2 && n == 4) continue;  // (2k+1)^4 Minkowski points: too many for a unit test
      QualityOptions o;
      o.tolerance = 1e-3;
      const QualityResult r = evaluateQuality(g, m, o);
      SCOPED_TRACE(std::to_string(s) + " " + measureName(m) + " " + r.summary());
      ASSERT_LE(r.lower, r.upper);
      force_closure += r.force_closure && m == Measure::Q1;
      if (r.force_closure) {
        EXPECT_LE(r.upper - r.lower, 1e-3 * r.upper * (1 + 1e-9));
      }
      expectInsideLinearisedBracket(g, m, r, m == Measure::Q1 ? 12 : 4);
    }
  }
  EXPECT_GE(force_closure, 8);
}

TEST(SoftContact, TaskWrenchAndGravityStayInsideTheLinearisedBracket) {
  std::mt19937 rng(43);
  std::normal_distribution<double> gauss;
  for (int s = 0; s < 9; ++s) {
    const int n = 2 + s % 3;
    const Grasp g = randomSoftSphereGrasp(rng, n, 0.5, 0.004);
    TaskWrenchSpace tws;
    for (int v = 0; v < 3; ++v) {
      Wrench w;
      for (int j = 0; j < 6; ++j) w[j] = gauss(rng);
      tws.vertices.push_back(w);
    }
    tws.ball_radius = 0.2;
    for (Measure m : {Measure::Q1}) {
      QualityOptions o;
      o.tolerance = 1e-3;
      const QualityResult r = evaluateTaskQuality(g, m, tws, o);
      ASSERT_LE(r.lower, r.upper);
      LinearizedOptions in, out;
      in.edges = out.edges = 16;
      out.circumscribed = true;
      const LinearizedResult li = linearizedTaskQuality(g, m, tws, in), lo = linearizedTaskQuality(g, m, tws, out);
      EXPECT_LE(li.value, r.upper * (1 + 1e-9) + 1e-12) << s;
      if (lo.hull_ok) {
        EXPECT_LE(r.lower, lo.value * (1 + 1e-9) + 1e-12) << s;
      }
      // Gravity: resisting -m g is the task wrench space {-m g}.
      GravityLoad load;
      load.mass_kg = 0.2;
      const GravityResult gr = evaluateGravity(g, m, load, o);
      const TaskWrenchSpace counter = TaskWrenchSpace::polytope({-gravityWrench(load)});
      const LinearizedResult gi = linearizedTaskQuality(g, m, counter, in),
                             go = linearizedTaskQuality(g, m, counter, out);
      EXPECT_LE(gi.value, gr.resist.upper * (1 + 1e-9) + 1e-12) << s;
      if (go.hull_ok) {
        EXPECT_LE(gr.resist.lower, go.value * (1 + 1e-9) + 1e-12) << s;
      }
    }
  }
}

TEST(SoftContact, OpposedSoftPinchHoldsAgainstGravity) {
  // The pinch of TwoOpposedSoftContacts... with gravity along -z: the fingers' friction carries
  // the weight, so the grasp resists it (point contacts do too: a pure force needs no torsion).
  const Grasp g = opposedSoftGrasp(0.5, 0.003, 0.05);
  GravityLoad load;
  load.mass_kg = 0.3;
  const GravityResult r = evaluateGravity(g, Measure::Q1, load);
  EXPECT_TRUE(r.resist.force_closure);
  EXPECT_TRUE(r.with_disturbance.force_closure);
  // Q1 budget: sum of normal forces 1 -> friction force 2 * mu * 1/2 = mu at best: s <= mu / (m g).
  EXPECT_LE(r.resist.lower, 0.5 / (0.3 * 9.81) * (1 + 1e-9));
  EXPECT_GE(r.resist.upper, 0.5 / (0.3 * 9.81) * (1 - 1e-9));
}

TEST(SoftContact, ZeroTorsionIsThePointContactModel) {
  std::mt19937 rng(47);
  for (int s = 0; s < 4; ++s) {
    Grasp point = randomSphereGrasp(rng, 4);
    Grasp soft = point;
    soft.contact_model = ContactModel::Soft;  // gamma 0
    for (Measure m : {Measure::Q1, Measure::Q2}) {
      const QualityResult a = evaluateQuality(point, m), b = evaluateQuality(soft, m);
      EXPECT_EQ(a.lower, b.lower);
      EXPECT_EQ(a.upper, b.upper);
      EXPECT_EQ(a.iterations, b.iterations);
    }
  }
}

TEST(SoftContact, TorsionNeverLowersTheQuality) {
  // W_i(point) is inside W_i(soft): the soft lower bound may not undercut... rather, the point
  // value is a lower bound of the soft value, so soft.upper >= point.lower always.
  std::mt19937 rng(53);
  for (int s = 0; s < 8; ++s) {
    Grasp point = randomSphereGrasp(rng, 3 + s % 2);
    Grasp soft = point;
    soft.contact_model = ContactModel::Soft;
    soft.torsional_friction_m = 0.003;
    const QualityResult a = evaluateQuality(point, Measure::Q1), b = evaluateQuality(soft, Measure::Q1);
    EXPECT_GE(b.upper, a.lower * (1 - 1e-12));
    if (a.force_closure) {
      EXPECT_TRUE(b.force_closure);
    }
  }
}

TEST(SoftContact, PerContactModelOverridesTheGrasp) {
  Grasp g = opposedSoftGrasp(0.5, 0.002, 0.05);
  EXPECT_NEAR(contactTorsionalFriction_m(g, 0), 0.002, 0);
  g.contacts[0].model = ContactModel::Point;
  g.contacts[1].torsional_friction_m = 0.004;
  EXPECT_EQ(contactTorsionalFriction_m(g, 0), 0.0);
  EXPECT_EQ(contactTorsionalFriction_m(g, 1), 0.004);
  // One soft contact of the opposed pair is enough to resist torque about the contact line.
  const QualityResult r = evaluateQuality(g, Measure::Q1);
  EXPECT_TRUE(r.force_closure);
  EXPECT_LE(r.lower, 0.004 / 0.05 * (1 + 1e-12));
  g.contacts[1].model = ContactModel::Point;
  EXPECT_FALSE(hasSoftContact(g));
  EXPECT_FALSE(evaluateQuality(g, Measure::Q1).force_closure);
}

TEST(SoftContact, BadTorsionalFrictionThrowsInputError) {
  Grasp g = opposedSoftGrasp(0.5, 0.002, 0.05);
  for (double bad : {-1e-3, std::nan(""), std::numeric_limits<double>::infinity(), 1e300}) {
    Grasp a = g;
    a.torsional_friction_m = bad;
    EXPECT_THROW(evaluateQuality(a, Measure::Q1), InputError) << bad;
    Grasp b = g;
    b.contacts[1].torsional_friction_m = bad;
    EXPECT_THROW(evaluateQuality(b, Measure::Q1), InputError) << bad;
  }
  EXPECT_THROW(parseContactModel("rigid"), InputError);
  EXPECT_EQ(parseContactModel("SOFT"), ContactModel::Soft);
  EXPECT_NEAR(patchTorsionalFriction_m(0.5, 0.006), 0.002, 1e-18);
  EXPECT_THROW(patchTorsionalFriction_m(0.5, -1.0), InputError);
}

}  // namespace
}  // namespace raygrasp

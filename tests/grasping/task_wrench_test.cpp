// Task wrench space and gravity: hand-derived cube cases and cross-checks with the ball quality
// and with Qhull on linearised cones.

#include "raygrasp/grasping/task_wrench.hpp"

#include <gtest/gtest.h>

#include <random>

#include "grasping/grasp_samples.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/grasping/linearized_quality.hpp"

namespace raygrasp {
namespace {

TEST(TaskWrench, BallAndEllipsoidOfRadiusRScaleTheEpsilon) {
  const Grasp g = testing::cubeFaceGrasp(0.4);
  const QualityResult q = evaluateQuality(g, Measure::Q1);
  ASSERT_TRUE(q.force_closure);
  const QualityResult b = evaluateTaskQuality(g, Measure::Q1, TaskWrenchSpace::ball(2.0));
  EXPECT_LE(b.lower, q.upper / 2 * (1 + 1e-9));
  EXPECT_GE(b.upper, q.lower / 2 * (1 - 1e-9));
  const QualityResult e = evaluateTaskQuality(
      g, Measure::Q1, TaskWrenchSpace::ellipsoidShape(4.0 * Eigen::Matrix<double, 6, 6>::Identity()));
  EXPECT_NEAR(e.value, q.value / 2, 2e-4 * q.value);
}

TEST(TaskWrench, PolytopeAgreesWithLinearisedBracket) {
  std::mt19937 rng(23);
  std::vector<Wrench> verts;
  std::normal_distribution<double> n;
  for (int j = 0; j < 8; ++j) {
    Wrench w;
    for (int k = 0; k < 6; ++k) w[k] = n(rng);
    verts.push_back(0.1 * w);
  }
  const TaskWrenchSpace tws = TaskWrenchSpace::polytope(verts);
  for (int s = 0; s < 3; ++s) {
    const Grasp g = testing::randomSphereGrasp(rng, 4);
    const QualityResult r = evaluateTaskQuality(g, Measure::Q1, tws);
    ASSERT_LE(r.lower, r.upper);
    LinearizedOptions in;
    in.edges = 12;
    LinearizedOptions out = in;
    out.circumscribed = true;
    EXPECT_LE(linearizedTaskQuality(g, Measure::Q1, tws, in).value, r.upper * (1 + 1e-9) + 1e-12);
    EXPECT_LE(r.lower, linearizedTaskQuality(g, Measure::Q1, tws, out).value * (1 + 1e-9) + 1e-12);
  }
}

TEST(TaskWrench, CubeGravityHandDerived) {
  // Cube with six face-centre contacts, gravity -z. Q1: the bottom contact pushes [e_z ; 0] with
  // unit normal force, and h([e_z ; 0]) = max(1 (bottom), mu (sides)) = 1, so exactly one unit of
  // normal force holds m g: s = 1 / (m g). Q2: bottom + four sides each pushing (-n + mu e_z) give
  // [(1 + 4 mu) e_z ; 0] (side torques cancel in pairs) and h = 1 + 4 mu: s = (1 + 4 mu) / (m g).
  const double mu = 0.5, m = 0.3, g0 = 9.81;
  const Grasp g = testing::cubeFaceGrasp(mu);
  GravityLoad load;
  load.mass_kg = m;
  load.gravity_mps2 = Eigen::Vector3d(0, 0, -g0);
  const GravityResult q1 = evaluateGravity(g, Measure::Q1, load);
  EXPECT_NEAR(q1.resist.value, 1.0 / (m * g0), 1e-4 / (m * g0));
  EXPECT_LE(q1.resist.lower, 1.0 / (m * g0) * (1 + 1e-12));
  EXPECT_GE(q1.resist.upper, 1.0 / (m * g0) * (1 - 1e-12));
  const GravityResult q2 = evaluateGravity(g, Measure::Q2, load);
  EXPECT_NEAR(q2.resist.value, (1 + 4 * mu) / (m * g0), 1e-4 * (1 + 4 * mu) / (m * g0));
  // Adding a disturbance ball can only lower the multiple.
  EXPECT_LT(q1.with_disturbance.upper, q1.resist.lower);
  EXPECT_GT(q1.with_disturbance.lower, 0.0);
  EXPECT_NEAR(q1.disturbance, m * g0, 1e-12);
}

TEST(TaskWrench, BadInput) {
  EXPECT_THROW(TaskWrenchSpace::polytope({Wrench::Zero()}).validate(), InputError);
  Eigen::Matrix<double, 6, 6> S = Eigen::Matrix<double, 6, 6>::Identity();
  S(0, 0) = -1;
  EXPECT_THROW(TaskWrenchSpace::ellipsoidShape(S).validate(), InputError);
  GravityLoad load;
  load.mass_kg = 0;
  EXPECT_THROW(load.validate(), InputError);
  load.mass_kg = 1;
  load.gravity_mps2.setZero();
  EXPECT_THROW(load.validate(), InputError);
}

}  // namespace
}  // namespace raygrasp

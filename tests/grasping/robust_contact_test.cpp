#include "raygrasp/grasping/robust_contact.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"

using namespace raygrasp;

TEST(RobustContact, FlatFaceCentreIsFullyRobustAndStays) {
  RayCaster rc(makeBoxMesh(Eigen::Vector3d(0.05, 0.05, 0.05)));
  RobustnessOptions o;
  o.radius_m = 0.01;
  o.height_m = 0.01;
  const RobustnessProbe p = probeRobustness(rc, Eigen::Vector3d(0, 0, 0.05), Eigen::Vector3d::UnitZ(), o);
  EXPECT_NEAR(p.robustness, 1.0, 1e-6);
  EXPECT_EQ(p.rays, 8);
  const PlacedContact c = placeRobustly(rc, Eigen::Vector3d(0, 0, 0.05), Eigen::Vector3d::UnitZ(), 0, o);
  EXPECT_FALSE(c.moved);
  EXPECT_EQ(c.p_W, Eigen::Vector3d(0, 0, 0.05));
}

TEST(RobustContact, ContactNearAnEdgeMovesInwardByR) {
  RayCaster rc(makeBoxMesh(Eigen::Vector3d(0.05, 0.05, 0.05)));
  RobustnessOptions o;
  o.radius_m = 0.01;
  o.height_m = 0.01;
  const Eigen::Vector3d p(0.045, 0.0, 0.05);  // 5 mm from the +x edge of the top face
  const RobustnessProbe before = probeRobustness(rc, p, Eigen::Vector3d::UnitZ(), o);
  EXPECT_NEAR(before.robustness, 0.0, 1e-9);   // rays past the edge miss the face
  EXPECT_LT(before.smoother_dir_W.x(), -0.9);  // smoother toward -x
  const PlacedContact c = placeRobustly(rc, p, Eigen::Vector3d::UnitZ(), -1, o);
  EXPECT_TRUE(c.moved);
  EXPECT_NEAR(c.p_W.z(), 0.05, 1e-12);  // still on the top face
  EXPECT_NEAR((c.p_W - p).norm(), 0.01, 1e-9);
  EXPECT_NEAR(c.p_W.x(), 0.035, 1e-6);
  EXPECT_GT(c.robustness, before.robustness);
  EXPECT_NEAR(c.robustness, 1.0, 1e-6);  // 15 mm from the edge: every ray hits the face
}

TEST(RobustContact, SphereMatchesTheAnalyticSag) {
  // On a sphere of radius R the surface at distance r from the contact lies R - sqrt(R^2 - r^2)
  // below the tangent plane, so robustness = 1 - sag / r.
  const double R = 0.05, r = 0.01;
  RayCaster rc(makeIcosphereMesh(R, 6));
  RobustnessOptions o;
  o.radius_m = r;
  o.height_m = r;
  o.rays = 16;
  const Eigen::Vector3d dir = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  RayHit h;
  ASSERT_TRUE(rc.firstHit(dir * 1.0, -dir, &h));
  const RobustnessProbe p = probeRobustness(rc, h.point, h.normal, o);
  const double sag = R - std::sqrt(R * R - r * r);
  EXPECT_NEAR(p.max_deviation_m, sag, 0.2 * sag);
  EXPECT_NEAR(p.robustness, 1.0 - sag / r, 0.02);
  // A smaller sphere is less robust at the same r.
  RayCaster small(makeIcosphereMesh(0.02, 6));
  ASSERT_TRUE(small.firstHit(dir * 1.0, -dir, &h));
  EXPECT_LT(probeRobustness(small, h.point, h.normal, o).robustness, p.robustness);
}

TEST(RobustContact, OptionsAreValidated) {
  RobustnessOptions o;
  o.radius_m = 0.0;
  EXPECT_THROW(o.validate(), InputError);
  o.radius_m = 0.01;
  o.rays = 2;
  EXPECT_THROW(o.validate(), InputError);
  o.rays = 8;
  EXPECT_NO_THROW(o.validate());
}

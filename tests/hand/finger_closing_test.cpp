#include "raygrasp/hand/finger_closing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/random.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/kinematics.hpp"

using namespace raygrasp;

namespace {

TriangleMesh translated(TriangleMesh m, const Eigen::Vector3d& t) {
  for (auto& v : m.vertices) v += t;
  return m;
}

}  // namespace

TEST(FingerClosing, JawPadStopsOnABoxFaceAtItsHalfWidth) {
  // The jaw at the origin (fingers along y, pad surface at y = q for finger 1); a box of half
  // width w between the fingers: finger 1 closes from q = 40 mm until its pad touches y = w.
  const HandModel hand = HandModel::load("parallel_jaw");
  const std::vector<Eigen::VectorXd> open = hand.preshapeJoints("open");
  const Eigen::Vector3d pad_H = fingertipFK(hand, 0, open[0]).p_H;
  for (double w : {0.012, 0.025, 0.033}) {
    SCOPED_TRACE(w);
    // A box of half width w in y, centred at the pads' height.
    const TriangleMesh box = translated(subdivideMidpoint(makeBoxMesh(Eigen::Vector3d(0.03, w, 0.03))),
                                        Eigen::Vector3d(0.0, 0.0, pad_H.z()));
    const RayCaster caster(box);
    ClosingScene scene;
    scene.object = &caster;
    const FingerClosing fc = closeFinger(hand, 0, Eigen::Isometry3d::Identity(), open[0], scene);
    ASSERT_EQ(fc.stop, FingerStop::Contact);
    const double r = hand.padRadius_m();
    // The pad centre is at y = q + r, its surface at y = q (parallel_jaw.urdf).
    EXPECT_NEAR(fc.q[0], w, 2e-4);
    EXPECT_NEAR(fc.p_W.y(), w, 1e-9);
    EXPECT_NEAR(fc.p_W.x(), 0.0, 1e-9);
    EXPECT_NEAR(fc.p_W.z(), pad_H.z(), 1e-9);
    EXPECT_NEAR(fc.n_W.dot(Eigen::Vector3d::UnitY()), 1.0, 1e-9);
    const Eigen::Vector3d c = fingertipFK(hand, 0, fc.q).p_H;
    EXPECT_NEAR((c - fc.p_W).norm(), r, 2e-4);
    EXPECT_GE((c - fc.p_W).norm(), r);  // never inside
    EXPECT_GT(fc.t, 0.0);
    EXPECT_LT(fc.t, 1.0);
  }
}

TEST(FingerClosing, DlrFingerMeetsASphereWhereADenseWalkOfThePathFirstTouchesIt) {
  // Independent reference: walk the closing path in 1e-5 steps of t with forward kinematics and
  // the analytic sphere distance; the first t where the pad sphere touches the ball.
  const HandModel hand = HandModel::load("dlr4");
  const int finger = 1;  // index
  const Eigen::VectorXd q0 = hand.preshapeJoints("cylindrical")[finger];
  const double r = hand.padRadius_m();
  // A ball on the palmar side of the extended finger.
  const Eigen::Vector3d pad0 = fingertipFK(hand, finger, q0).p_H;
  for (double R : {0.015, 0.03}) {
    SCOPED_TRACE(R);
    const Eigen::Vector3d centre = pad0 + Eigen::Vector3d(-0.05 - R, 0.0, -0.03);
    const TriangleMesh ball = translated(makeIcosphereMesh(R, 5), centre);
    // The icosphere's faces lie up to the sagitta inside the sphere: reference on the mesh's
    // inscribed radius range.
    double r_min = 1e9;
    for (const auto& t : ball.triangles) {
      const Eigen::Vector3d m = (ball.vertices[t[0]] + ball.vertices[t[1]] + ball.vertices[t[2]]) / 3.0;
      r_min = std::min(r_min, (m - centre).norm());
    }
    double t_ref_lo = -1.0, t_ref_hi = -1.0;
    for (int s = 0; s <= 100000; ++s) {
      const double t = s * 1e-5;
      const Eigen::Vector3d c = fingertipFK(hand, finger, closingPath(hand, finger, q0, t)).p_H;
      const double d = (c - centre).norm();
      if (t_ref_hi < 0.0 && d <= R + r) t_ref_hi = t;
      if (t_ref_lo < 0.0 && d <= r_min + r) t_ref_lo = t;
    }
    ASSERT_GT(t_ref_hi, 0.0) << "the ball must lie on the path";
    const RayCaster caster(ball);
    ClosingScene scene;
    scene.object = &caster;
    const FingerClosing fc = closeFinger(hand, finger, Eigen::Isometry3d::Identity(), q0, scene);
    ASSERT_EQ(fc.stop, FingerStop::Contact);
    EXPECT_GE(fc.t, t_ref_hi - 1e-3);  // the pad stops within contact_tolerance_m (0.1 mm) of touching
    EXPECT_LE(fc.t, t_ref_lo + 2e-5);
    // The contact is on the ball, its normal radial, the pad touching it.
    const Eigen::Vector3d c = fingertipFK(hand, finger, fc.q).p_H;
    EXPECT_NEAR((fc.p_W - centre).norm(), R, R - r_min + 1e-9);
    EXPECT_GT(fc.n_W.dot((c - centre).normalized()), 0.999);
    EXPECT_NEAR((c - fc.p_W).norm(), r, 2e-4);
  }
}

TEST(FingerClosing, AFingerThatMeetsNothingClosesFullyAndCoupledJointsFollow) {
  const HandModel hand = HandModel::load("dlr4");
  const TriangleMesh far_box = translated(makeBoxMesh(Eigen::Vector3d::Constant(0.02)), Eigen::Vector3d(1.0, 1.0, 1.0));
  const RayCaster caster(far_box);
  ClosingScene scene;
  scene.object = &caster;
  const Eigen::VectorXd q0 = hand.preshapeJoints("spherical")[2];
  const FingerClosing fc = closeFinger(hand, 2, Eigen::Isometry3d::Identity(), q0, scene);
  EXPECT_EQ(fc.stop, FingerStop::Open);
  EXPECT_EQ(fc.t, 1.0);
  const Eigen::VectorXd close = hand.closingJoints(2);
  for (Eigen::Index d = 0; d < q0.size(); ++d) {
    if (std::isfinite(close[d])) {
      EXPECT_DOUBLE_EQ(fc.q[d], close[d]);
    } else {
      EXPECT_EQ(fc.q[d], q0[d]);  // abduction does not move
    }
  }
}

TEST(FingerClosing, ALinkHittingFirstStopsTheFingerWithoutPadContactAndReportsWhereItTouches) {
  // A slab below the jaw's pads (z 60..80 mm; pad spheres span z 95..111 mm) reaching y = 10 mm:
  // finger 1's box (inner face at y = q + 8 mm, z 58..108 mm) meets it at q = 2 mm, the pad never.
  const HandModel hand = HandModel::load("parallel_jaw");
  const std::vector<Eigen::VectorXd> open = hand.preshapeJoints("open");
  const TriangleMesh slab =
      translated(makeBoxMesh(Eigen::Vector3d(0.005, 0.01, 0.01)), Eigen::Vector3d(0.0, 0.0, 0.07));
  const RayCaster caster(slab);
  CollisionWorld world;
  world.setObject(slab);
  ClosingScene scene;
  scene.object = &caster;
  scene.world = &world;
  const FingerClosing fc = closeFinger(hand, 0, Eigen::Isometry3d::Identity(), open[0], scene);
  EXPECT_EQ(fc.stop, FingerStop::Link);
  EXPECT_NEAR(fc.q[0], 0.002, 3e-4);
  EXPECT_GE(fc.q[0], 0.002 - 1e-9);  // the last free opening
  // Where it stopped, the finger is free.
  HandPose pose;
  pose.X_WH = Eigen::Isometry3d::Identity();
  pose.joint_angles = open;
  pose.joint_angles[0] = fc.q;
  EXPECT_FALSE(world.checkFinger(hand, pose, 0).collision);
  EXPECT_TRUE(fc.link.empty());
  // With link contacts the stop reports where the finger's box touches the slab: on its face
  // y = 10 mm (x within +-5 mm, z 60..80 mm), the face's normal +y.
  FingerClosingOptions with_links;
  with_links.link_contacts = true;
  const FingerClosing lc = closeFinger(hand, 0, Eigen::Isometry3d::Identity(), open[0], scene, with_links);
  EXPECT_EQ(lc.stop, FingerStop::Link);
  EXPECT_FALSE(lc.link.empty());
  EXPECT_NEAR(lc.p_W.y(), 0.01, 1e-9);
  EXPECT_LE(std::abs(lc.p_W.x()), 0.005 + 1e-9);
  EXPECT_GE(lc.p_W.z(), 0.06 - 1e-9);
  EXPECT_LE(lc.p_W.z(), 0.08 + 1e-9);
  EXPECT_NEAR(lc.n_W.y(), 1.0, 1e-9);
  EXPECT_GE(lc.triangle, 0);
  EXPECT_NEAR(lc.q[0], 0.002, 3e-4);
  // Without the exact link test only the pad is traced: it closes on nothing.
  scene.world = nullptr;
  EXPECT_EQ(closeFinger(hand, 0, Eigen::Isometry3d::Identity(), open[0], scene).stop, FingerStop::Open);
}

TEST(FingerClosing, PadStopsAtTheSupportPlane) {
  const HandModel hand = HandModel::load("parallel_jaw");
  const std::vector<Eigen::VectorXd> open = hand.preshapeJoints("open");
  const TriangleMesh far_box = translated(makeBoxMesh(Eigen::Vector3d::Constant(0.02)), Eigen::Vector3d(1.0, 1.0, 1.0));
  const RayCaster caster(far_box);
  ClosingScene scene;
  scene.object = &caster;
  // Planes n.x = d, free where n.x >= d. Finger 1's pad centre starts at y = 48 mm and moves
  // towards -y.
  scene.has_support = true;
  scene.support_W = Plane{-Eigen::Vector3d::UnitY(), -0.03};  // free where y <= 0.03
  // The pad centre starts at y = 0.048 > 0.03: in the solid side already: stops at once.
  EXPECT_EQ(closeFinger(hand, 0, Eigen::Isometry3d::Identity(), open[0], scene).stop, FingerStop::Support);
  scene.support_W = Plane{Eigen::Vector3d::UnitY(),
                          0.02};  // free where y >= 0.02: the pad (radius 8 mm) stops with its centre at 0.028
  const FingerClosing fc = closeFinger(hand, 0, Eigen::Isometry3d::Identity(), open[0], scene);
  EXPECT_EQ(fc.stop, FingerStop::Support);
  EXPECT_NEAR(fingertipFK(hand, 0, fc.q).p_H.y(), 0.02 + hand.padRadius_m(), 2e-4);
}

TEST(FingerClosing, ApproachDistanceIsTheGapBetweenTheLowestHandPointAndTheTableTop) {
  // The open jaw pointing down (approach axis z_H -> -z) with its flange at z = 0.3 above a wide
  // box whose top is z = 0: the pad spheres' lowest points are lowest.
  const HandModel hand = HandModel::load("parallel_jaw");
  const std::vector<Eigen::VectorXd> open = hand.preshapeJoints("open");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.0, 0.0, 0.3);
  const TriangleMesh box = translated(makeBoxMesh(Eigen::Vector3d(0.2, 0.2, 0.05)), Eigen::Vector3d(0.0, 0.0, -0.05));
  const RayCaster caster(box);
  ClosingScene scene;
  scene.object = &caster;
  double lowest = 1e9;
  HandPose pose;
  pose.X_WH = X;
  pose.joint_angles = open;
  for (const HandShape& s : posedHandShapes(hand, pose)) {
    if (s.type == HandShape::Type::Sphere) lowest = std::min(lowest, s.X_WS.translation().z() - s.size.x());
  }
  int rays = 0;
  const double d = approachDistance(hand, X, open, -Eigen::Vector3d::UnitZ(), scene, 1.0, 0.01, &rays);
  EXPECT_NEAR(d, lowest, 1e-9);
  EXPECT_GT(rays, 10);
  // A support plane above the box top stops the hand first.
  scene.has_support = true;
  scene.support_W = Plane{Eigen::Vector3d::UnitZ(), 0.05};
  EXPECT_NEAR(approachDistance(hand, X, open, -Eigen::Vector3d::UnitZ(), scene, 1.0), lowest - 0.05, 1e-9);
  // Nothing within reach: infinite.
  ClosingScene noSupport;
  noSupport.object = &caster;
  EXPECT_TRUE(std::isinf(approachDistance(hand, X, open, Eigen::Vector3d::UnitZ(), noSupport, 1.0)));
}

// A link given as a mesh sweeps its front too: the Franka Hand's body (its collision STL) moving
// along its approach axis onto a wide slab stops where its foremost vertex meets the slab, for
// the palm alone and, tilted, for the whole hand (the body or a finger first, whichever is ahead).
TEST(FingerClosing, ApproachDistanceSweepsMeshLinks) {
  const HandModel hand = HandModel::load("franka_hand");
  const std::vector<Eigen::VectorXd> open = {Eigen::VectorXd::Constant(1, 0.04), Eigen::VectorXd::Constant(1, 0.04)};
  const TriangleMesh slab = translated(makeBoxMesh(Eigen::Vector3d(0.5, 0.5, 0.05)), Eigen::Vector3d(0, 0, 0.35));
  const RayCaster caster(slab);
  ClosingScene scene;
  scene.object = &caster;
  for (const double tilt : {0.0, 0.3}) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
    HandPose pose;
    pose.X_WH = X;
    pose.joint_angles = open;
    double body_front = -1e9, front = -1e9;
    for (const HandShape& s : posedHandShapes(hand, pose)) {
      double shape_front = -1e9;
      if (s.type == HandShape::Type::Mesh) {
        for (const auto& v : s.mesh->vertices) shape_front = std::max(shape_front, (s.X_WS * v).z());
        body_front = shape_front;
      } else if (s.type == HandShape::Type::Box) {
        for (int k = 0; k < 8; ++k) {
          const Eigen::Vector3d c(((k & 1) ? 0.5 : -0.5) * s.size.x(), ((k & 2) ? 0.5 : -0.5) * s.size.y(),
                                  ((k & 4) ? 0.5 : -0.5) * s.size.z());
          shape_front = std::max(shape_front, (s.X_WS * c).z());
        }
      }
      front = std::max(front, shape_front);
    }
    ASSERT_GT(body_front, -1e9) << "the built-in franka_hand's body is a mesh";
    const Eigen::Vector3d a = Eigen::Vector3d::UnitZ();
    EXPECT_NEAR(approachDistance(hand, X, open, a, scene, 2.0, 0.01, nullptr, nullptr, nullptr, true), 0.3 - body_front,
                1e-9)
        << "tilt " << tilt;
    EXPECT_NEAR(approachDistance(hand, X, open, a, scene, 2.0, 0.01), 0.3 - front, 1e-9) << "tilt " << tilt;
  }
}

// The scene of the approach tests: the 80 x 120 mm can `caster` casts (centred at the origin),
// its box, and a support plane z = support_z.
namespace {
ClosingScene canScene(const RayCaster& caster, double support_z) {
  ClosingScene scene;
  scene.object = &caster;
  scene.object_box = Eigen::AlignedBox3d(Eigen::Vector3d(-0.04, -0.04, -0.06), Eigen::Vector3d(0.04, 0.04, 0.06));
  scene.has_support = true;
  scene.support_W = Plane{Eigen::Vector3d::UnitZ(), support_z};
  return scene;
}
}  // namespace

// The front sampled once per preshape (approachFront, the planner's path) and placed per pose
// gives what sampling it in the pose gives: distance, object distance and first hit, for dlr4
// (primitives) and franka_hand (a mesh body) approaching a can from random poses (seeded).
TEST(FingerClosing, ApproachFrontPlacedPerPoseEqualsSamplingInThePose) {
  const TriangleMesh can = makeCylinderMesh(0.04, 0.12, 32);
  const RayCaster caster(can);
  const ClosingScene scene = canScene(caster, -0.06);
  for (const std::string name : {"dlr4", "franka_hand"}) {
    const HandModel hand = HandModel::load(name);
    const std::vector<Eigen::VectorXd> open =
        name == "dlr4"
            ? hand.preshapeJoints("spherical")
            : std::vector<Eigen::VectorXd>{Eigen::VectorXd::Constant(1, 0.04), Eigen::VectorXd::Constant(1, 0.04)};
    const Eigen::Vector3d a_H = hand.approachAxis_H();
    const ApproachFront front = approachFront(hand, open, a_H, 0.01);
    SplitMix64 rng(11);
    int finite = 0;
    for (int trial = 0; trial < 40; ++trial) {
      const Eigen::Vector3d a_W = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal() - 1.5).normalized();
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = (Eigen::AngleAxisd(rng.uniform(-M_PI, M_PI), a_W) * Eigen::Quaterniond::FromTwoVectors(a_H, a_W))
                       .toRotationMatrix();
      X.translation() = Eigen::Vector3d(rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), 0.0) - 0.4 * a_W;
      double obj_a = 0, obj_b = 0;
      ApproachHit hit_a, hit_b;
      const double d_a = approachDistance(hand, X, open, a_W, scene, 1.0, 0.01, nullptr, &obj_a, &hit_a);
      const double d_b = approachDistance(front, X, a_W, scene, 1.0, nullptr, &obj_b, &hit_b);
      SCOPED_TRACE(name + " trial " + std::to_string(trial));
      EXPECT_NEAR(d_a, d_b, 1e-9);
      if (std::isfinite(obj_a) || std::isfinite(obj_b)) {
        EXPECT_NEAR(obj_a, obj_b, 1e-9);
      }
      EXPECT_EQ(hit_a.triangle, hit_b.triangle);
      // Adjacent links of one finger share the sample points around their joint: a first hit
      // there, at the same distance on the same triangle, may be reported on either of them
      // (which one depends on the last bit of the two rays' arithmetic).
      if (hit_a.link != hit_b.link) {
        EXPECT_EQ(hit_a.finger, hit_b.finger) << hit_a.link << " / " << hit_b.link;
        EXPECT_NE(hit_a.finger, -1) << hit_a.link << " / " << hit_b.link;
      }
      finite += std::isfinite(obj_a) ? 1 : 0;
    }
    EXPECT_GT(finite, 10) << name;
  }
}

// A tilted approach to a box on a table (issue 14's approach generator: the hand travels along
// its own tilted axis): the open jaw, turned 35 deg off straight down, moves along its approach
// axis onto a box (400 x 400 x 40 mm, wider than the jaw's reach around the aim) standing on the
// table z = 0. The front sampled once along
// the hand's axis and placed in the tilted pose gives the distance at which the foremost corner of
// the jaw's box parts along that direction, or a pad sphere, first meets the box top or the table
// (computed here from the shapes' lowest points, independently of the sampling), and travelling along any
// other direction with that front is refused.
TEST(FingerClosing, ATiltedApproachOntoABoxOnATableIsMeasuredAlongTheTravel) {
  const HandModel hand = HandModel::load("parallel_jaw");
  const std::vector<Eigen::VectorXd> open = hand.preshapeJoints("open");
  const Eigen::Vector3d a_H = hand.approachAxis_H();
  const ApproachFront front = approachFront(hand, open, a_H, 0.01);
  const TriangleMesh box = translated(makeBoxMesh(Eigen::Vector3d(0.2, 0.2, 0.02)), Eigen::Vector3d(0.0, 0.0, 0.02));
  const RayCaster caster(box);
  ClosingScene scene;
  scene.object = &caster;
  scene.object_box = Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, 0.0), Eigen::Vector3d(0.2, 0.2, 0.04));
  scene.has_support = true;
  scene.support_W = Plane{Eigen::Vector3d::UnitZ(), 0.0};
  const double tilt = 35.0 * M_PI / 180.0;
  const Eigen::Vector3d a_W = Eigen::Vector3d(std::sin(tilt), 0.0, -std::cos(tilt));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond::FromTwoVectors(a_H, a_W).toRotationMatrix();
  // The jaw's pads 0.25 m up the approach line through the box top's centre.
  X.translation() = Eigen::Vector3d(0.0, 0.0, 0.04) - 0.25 * a_W;
  HandPose pose;
  pose.X_WH = X;
  pose.joint_angles = open;
  // Exact first touch along a_W of the hand's parts with the box top (z = 0.04, |x|, |y| <= 0.2)
  // or the table: box parts by their corners, spheres by their lowest point; every touch lands
  // well inside the top (checked), so the box's sides play no part.
  double expected = std::numeric_limits<double>::infinity();
  auto touch = [&](const Eigen::Vector3d& q, double lowest_offset) {
    const double t_top = (q.z() - lowest_offset - 0.04) / -a_W.z();
    const Eigen::Vector3d at = q + t_top * a_W;
    if (t_top >= 0.0) {
      EXPECT_LT(at.head<2>().cwiseAbs().maxCoeff(), 0.15);
      expected = std::min(expected, t_top);
    }
    expected = std::min(expected, (q.z() - lowest_offset) / -a_W.z());  // the table
  };
  int parts = 0;
  for (const HandShape& s : posedHandShapes(hand, pose)) {
    if (s.type == HandShape::Type::Sphere) {
      touch(s.X_WS.translation(), s.size.x());
      ++parts;
    } else if (s.type == HandShape::Type::Cylinder) {
      // Radius size.x, length size.y along the shape's z: its lowest point lies below its centre
      // by half the length times |axis.z| plus the radius times the axis's horizontal share.
      const double az = std::abs(s.X_WS.linear().col(2).z());
      touch(s.X_WS.translation(), 0.5 * s.size.y() * az + s.size.x() * std::sqrt(std::max(0.0, 1.0 - az * az)));
      ++parts;
    } else if (s.type == HandShape::Type::Mesh) {
      for (const Eigen::Vector3d& v : s.mesh->vertices) touch(s.X_WS * v, 0.0);
      ++parts;
    } else if (s.type == HandShape::Type::Box) {
      for (int k = 0; k < 8; ++k)
        touch(s.X_WS * Eigen::Vector3d(((k & 1) ? 0.5 : -0.5) * s.size.x(), ((k & 2) ? 0.5 : -0.5) * s.size.y(),
                                       ((k & 4) ? 0.5 : -0.5) * s.size.z()),
              0.0);
      ++parts;
    }
  }
  ASSERT_GT(parts, 0);
  double object_m = 0.0;
  const double d = approachDistance(front, X, a_W, scene, 1.0, nullptr, &object_m);
  // A sphere's front is sampled (its point along a_W and two rings), not its exact lowest point:
  // within the sampling's sag for a 35 deg tilt (a pad of radius r: r (1 - cos 35 deg) < 2 mm).
  EXPECT_LE(d, expected + 2e-3);
  EXPECT_GE(d, expected - 1e-9);
  EXPECT_NEAR(d, approachDistance(hand, X, open, a_W, scene, 1.0, 0.01), 1e-9);
  EXPECT_TRUE(std::isfinite(object_m));
  // The untilted axis (straight down) is not this front's travel.
  EXPECT_THROW(approachDistance(front, X, -Eigen::Vector3d::UnitZ(), scene, 1.0), InputError);
}

TEST(FingerClosing, ApproachDistanceWithTheObjectBoxCastsWhatMatters) {
  // The object's box lets approachDistance skip rays that miss it and stop once the rest enter
  // it beyond the nearest hit: against the same scene without a box (every ray cast, in order),
  // the distances, the object distance and the first hit are the same, with fewer rays, for
  // dlr4 approaching a cylinder from random poses (seeded).
  const HandModel hand = HandModel::load("dlr4");
  const std::vector<Eigen::VectorXd> open = hand.preshapeJoints("spherical");
  const TriangleMesh can = makeCylinderMesh(0.04, 0.12, 32);
  const RayCaster caster(can);
  const ClosingScene boxed = canScene(caster, 0.06);
  ClosingScene plain = boxed;
  plain.object_box = Eigen::AlignedBox3d();
  SplitMix64 rng(7);
  int met = 0, fewer = 0;
  for (int k = 0; k < 40; ++k) {
    const Eigen::Vector3d a = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = (Eigen::Quaterniond::FromTwoVectors(hand.approachAxis_H(), a) *
                  Eigen::AngleAxisd(rng.uniform(0.0, 2.0 * M_PI), hand.approachAxis_H()))
                     .toRotationMatrix();
    X.translation() = -0.4 * a + 0.03 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    int rays_boxed = 0, rays_plain = 0;
    double object_boxed = 0.0, object_plain = 0.0;
    ApproachHit first_boxed, first_plain;
    const double d_boxed =
        approachDistance(hand, X, open, a, boxed, 1.0, 0.01, &rays_boxed, &object_boxed, &first_boxed);
    const double d_plain =
        approachDistance(hand, X, open, a, plain, 1.0, 0.01, &rays_plain, &object_plain, &first_plain);
    EXPECT_EQ(d_boxed, d_plain) << k;
    EXPECT_EQ(object_boxed, object_plain) << k;
    EXPECT_EQ(first_boxed.triangle, first_plain.triangle) << k;
    EXPECT_EQ(first_boxed.link, first_plain.link) << k;
    EXPECT_EQ(first_boxed.p_W, first_plain.p_W) << k;
    EXPECT_LE(rays_boxed, rays_plain) << k;
    met += std::isfinite(object_plain) ? 1 : 0;
    fewer += rays_boxed < rays_plain ? 1 : 0;
  }
  EXPECT_GE(met, 10);  // the poses do meet the can
  EXPECT_GE(fewer, 10);
}

TEST(FingerClosing, RejectsBadInput) {
  const HandModel hand = HandModel::load("dlr4");
  const RayCaster caster(makeBoxMesh(Eigen::Vector3d::Constant(0.02)));
  ClosingScene scene;
  EXPECT_THROW(closeFinger(hand, 0, Eigen::Isometry3d::Identity(), hand.nominalJoints(0), scene), InputError);
  scene.object = &caster;
  EXPECT_THROW(closeFinger(hand, 7, Eigen::Isometry3d::Identity(), hand.nominalJoints(0), scene), InputError);
  EXPECT_THROW(closeFinger(hand, 0, Eigen::Isometry3d::Identity(), Eigen::VectorXd::Zero(1), scene), InputError);
}

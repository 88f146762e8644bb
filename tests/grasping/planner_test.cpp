#include "raygrasp/grasping/planner.hpp"

#include <gtest/gtest.h>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>
#include <unistd.h>

#include "grasping/grasp_samples.hpp"
#include "hand/leaning_three_finger.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/random.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/hand/kinematics.hpp"

using namespace raygrasp;

namespace {

double distanceToTriangle(const TriangleMesh& m, int t, const Eigen::Vector3d& p) {
  const Eigen::Vector3d a = m.vertices[m.triangles[t][0]], b = m.vertices[m.triangles[t][1]],
                        c = m.vertices[m.triangles[t][2]];
  const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
  const Eigen::Vector3d q = p - n.dot(p - a) * n;
  const double w0 = n.dot((b - q).cross(c - q)), w1 = n.dot((c - q).cross(a - q)), w2 = n.dot((a - q).cross(b - q));
  const double area2 = n.dot((b - a).cross(c - a));
  return std::abs(n.dot(p - a)) + std::max({0.0, -w0, -w1, -w2}) / area2 * (b - a).norm();
}

PlannerOptions contactOnly(int n = 100) {
  PlannerOptions o;
  o.generator = Generator::Contacts;  // the paper's §5 contacts
  o.num_candidates = n;
  o.check_collision = false;
  o.support.mode = SupportMode::None;
  return o;
}

void expectCountsAddUp(const PlanResult& r) {
  const PlannerStats& s = r.stats;
  EXPECT_EQ(s.generation_failed + s.spread + s.support + s.reach + s.collision + s.not_force_closure + s.accepted +
                s.approach + s.friction_cone + s.palm_collision + s.few_contacts + s.off_object,
            s.candidates);
  ASSERT_EQ(static_cast<int>(r.outcomes.size()), s.candidates);
  int accepted = 0;
  for (CandidateOutcome o : r.outcomes) accepted += o == CandidateOutcome::Accepted;
  EXPECT_EQ(accepted, s.accepted);
}

Grasp analyticGrasp(const std::vector<Eigen::Vector3d>& normals, double R, const PlanResult& r, double mu) {
  Grasp g;
  g.friction = mu;
  g.torque_origin = r.torque_origin;
  g.torque_scale = r.torque_scale;
  for (const auto& n : normals) {
    Contact c;
    c.position = R * n.normalized();
    c.normal = n.normalized();
    g.contacts.push_back(c);
  }
  return g;
}

}  // namespace

TEST(Planner, SphereFourFingersContactsOnSurfaceAndQualityBelowTheTetrahedralOptimum) {
  const double R = 0.04;
  const TriangleMesh sphere = makeIcosphereMesh(R, 4);
  const HandModel hand = HandModel::load("dlr4");
  const PlanResult r = planGrasps(sphere, hand, contactOnly(60));
  expectCountsAddUp(r);
  ASSERT_GT(r.stats.accepted, 5);
  ASSERT_FALSE(r.grasps.empty());
  for (std::size_t j = 0; j < r.grasps.size(); ++j) {
    const PlannedGrasp& g = r.grasps[j];
    ASSERT_EQ(g.contacts.size(), 4u);
    if (j > 0) {
      EXPECT_GE(r.grasps[j - 1].quality.value, g.quality.value);
    }
    for (std::size_t c = 0; c < 4; ++c) {
      EXPECT_LT(distanceToTriangle(sphere, g.contacts[c].triangle, g.contacts[c].contact.position), 1e-6);
      EXPECT_NEAR(g.contacts[c].contact.normal.norm(), 1.0, 1e-12);
      EXPECT_GT(g.contacts[c].contact.normal.dot(g.contacts[c].contact.position.normalized()), 0.98);
      EXPECT_GE(g.contacts[c].robustness, 0.0);
      EXPECT_LE(g.contacts[c].robustness, 1.0);
    }
    // The reported quality is the evaluator's on exactly these contacts (certified interval).
    const QualityResult q = evaluateQuality(g.grasp(), Measure::Q1, PlannerOptions().quality);
    EXPECT_NEAR(q.value, g.quality.value, 1e-12);
    EXPECT_LE(g.quality.lower, g.quality.upper);
  }
  // Independent reference: the regular tetrahedron of contacts on the same sphere (same mu,
  // torque origin and scale). Random candidates cannot beat it by more than the tessellation
  // error, and the best of 100 comes reasonably close.
  const double s = 1.0 / std::sqrt(3.0);
  const Grasp tetra = analyticGrasp({{s, s, s}, {s, -s, -s}, {-s, s, -s}, {-s, -s, s}}, R, r, 0.5);
  const QualityResult qt = evaluateQuality(tetra, Measure::Q1);
  ASSERT_TRUE(qt.force_closure);
  EXPECT_LE(r.grasps.front().quality.value, qt.upper * 1.05);
  EXPECT_GT(r.grasps.front().quality.value, 0.4 * qt.value);
  // The torque scale is 1 / max radius (DESIGN.md), the origin the centre.
  EXPECT_NEAR(r.torque_scale, 1.0 / R, 1e-9 / R);
  EXPECT_LT(r.torque_origin.norm(), 1e-12);
}

TEST(Planner, CubeThreeFingersOpposingFacesAndAnalyticQuality) {
  const double h = 0.03;
  const TriangleMesh cube = subdivideMidpoint(subdivideMidpoint(makeBoxMesh(Eigen::Vector3d::Constant(h))));
  const HandModel hand = HandModel::load("three_finger");
  PlannerOptions o = contactOnly(100);
  o.friction = 0.3;
  const PlanResult r = planGrasps(cube, hand, o);
  expectCountsAddUp(r);
  ASSERT_FALSE(r.grasps.empty());
  // Ray 2 deviates from -n1 by a Gaussian of std atan(0.3) ~ 17 deg: on a cube it leaves through
  // the opposite face in most candidates, so most kept grasps have anti-parallel n1, n2.
  int opposite = 0;
  for (const PlannedGrasp& g : r.grasps) {
    for (const PlannedContact& pc : g.contacts) EXPECT_NEAR(pc.contact.position.cwiseAbs().maxCoeff(), h, 1e-9);
    if (g.contacts[0].contact.normal.dot(g.contacts[1].contact.normal) < -0.999) ++opposite;
  }
  EXPECT_GE(opposite, static_cast<int>(r.grasps.size()) / 2);
  // Cross-check against the evaluator on a hand-made cube grasp: two opposite face centres
  // plus a third face centre is a symmetric, force-closure grasp; the planner's best (found at
  // random) must not exceed the best of this family by more than 50 %, and must be positive.
  Grasp g;
  g.friction = 0.3;
  g.torque_origin = r.torque_origin;
  g.torque_scale = r.torque_scale;
  g.contacts = {{Eigen::Vector3d(h, 0, 0), Eigen::Vector3d::UnitX()},
                {Eigen::Vector3d(-h, 0, 0), -Eigen::Vector3d::UnitX()},
                {Eigen::Vector3d(0, h, 0), Eigen::Vector3d::UnitY()}};
  const QualityResult q = evaluateQuality(g, Measure::Q1);
  EXPECT_GT(r.grasps.front().quality.value, 0.0);
  EXPECT_LT(r.grasps.front().quality.value, 1.5 * q.upper + 1e-9);
}

TEST(Planner, IdenticalForAnyThreadCount) {
  const TriangleMesh sphere = makeIcosphereMesh(0.04, 3);
  const HandModel hand = HandModel::load("dlr4");
  PlannerOptions o = contactOnly(30);
  o.max_grasps = 0;
  o.threads = 1;
  const PlanResult a = planGrasps(sphere, hand, o);
  for (int threads : {2, 4}) {
    o.threads = threads;
    const PlanResult b = planGrasps(sphere, hand, o);
    ASSERT_EQ(a.grasps.size(), b.grasps.size());
    EXPECT_EQ(a.outcomes, b.outcomes);
    EXPECT_EQ(a.candidate_quality, b.candidate_quality);
    for (std::size_t j = 0; j < a.grasps.size(); ++j) {
      EXPECT_EQ(a.grasps[j].candidate, b.grasps[j].candidate);
      EXPECT_EQ(a.grasps[j].quality.value, b.grasps[j].quality.value);
      for (std::size_t c = 0; c < a.grasps[j].contacts.size(); ++c)
        EXPECT_EQ(a.grasps[j].contacts[c].contact.position, b.grasps[j].contacts[c].contact.position);
    }
  }
}

TEST(Planner, ContactsCandidatePrefixDoesNotDependOnN) {
  // Candidate i depends on (seed, i) only: the Fig. 7 experiment relies on this.
  const TriangleMesh sphere = makeIcosphereMesh(0.04, 3);
  const HandModel hand = HandModel::load("three_finger");
  const PlanResult a = planGrasps(sphere, hand, contactOnly(15));
  const PlanResult b = planGrasps(sphere, hand, contactOnly(30));
  for (int i = 0; i < 15; ++i) {
    EXPECT_EQ(a.outcomes[i], b.outcomes[i]);
    EXPECT_EQ(a.candidate_quality[i], b.candidate_quality[i]);
  }
  PlannerOptions other = contactOnly(15);
  other.seed = 2;
  EXPECT_NE(planGrasps(sphere, hand, other).candidate_quality, a.candidate_quality);
}

TEST(Planner, SupportFilterKeepsContactsAwayFromTheTable) {
  const TriangleMesh sphere = makeIcosphereMesh(0.04, 3);
  const HandModel hand = HandModel::load("three_finger");
  PlannerOptions o = contactOnly(100);
  o.support.mode = SupportMode::Auto;  // z = -0.04, normal +z
  o.support_clearance_m = 0.03;
  o.max_grasps = 0;
  const PlanResult r = planGrasps(sphere, hand, o);
  expectCountsAddUp(r);
  EXPECT_TRUE(r.has_support);
  EXPECT_NEAR(r.support_W.d, -0.04, 1e-12);
  EXPECT_GT(r.stats.support, 0);
  for (const PlannedGrasp& g : r.grasps)
    for (const PlannedContact& pc : g.contacts) EXPECT_GE(pc.contact.position.z() + 0.04, 0.03);
  // An explicit plane n.x = d (normalised on the way).
  o.support.mode = SupportMode::Plane;
  o.support.plane_W = Plane{Eigen::Vector3d(0, 0, 2), 0.0};  // z = 0: the lower half is within clearance or below
  const PlanResult p = planGrasps(sphere, hand, o);
  for (const PlannedGrasp& g : p.grasps)
    for (const PlannedContact& pc : g.contacts) EXPECT_GE(pc.contact.position.z(), 0.03);
}

TEST(Planner, CompletedSurfaceIsFlagged) {
  const TriangleMesh sphere = makeIcosphereMesh(0.04, 3);
  const HandModel hand = HandModel::load("dlr4");
  PlannerOptions o = contactOnly(40);
  o.max_grasps = 0;
  o.completed_triangles.resize(sphere.triangles.size());
  for (std::size_t t = 0; t < sphere.triangles.size(); ++t) {
    const Eigen::Vector3d c = (sphere.vertices[sphere.triangles[t][0]] + sphere.vertices[sphere.triangles[t][1]] +
                               sphere.vertices[sphere.triangles[t][2]]) /
                              3.0;
    o.completed_triangles[t] = c.x() > 0.0;
  }
  const PlanResult r = planGrasps(sphere, hand, o);
  int flagged = 0, total = 0;
  for (const PlannedGrasp& g : r.grasps)
    for (const PlannedContact& c : g.contacts) {
      EXPECT_EQ(c.completed, o.completed_triangles[c.triangle] != 0);
      flagged += c.completed;
      ++total;
    }
  EXPECT_GT(flagged, 0);
  EXPECT_LT(flagged, total);
  o.completed_triangles.pop_back();
  EXPECT_THROW(planGrasps(sphere, hand, o), InputError);
}

TEST(Planner, TwoFingerHandRanksAntipodalPairs) {
  const TriangleMesh sphere = makeIcosphereMesh(0.03, 3);
  const HandModel hand = HandModel::load("parallel_jaw");
  PlannerOptions o = contactOnly(50);
  o.contact_model = ContactModel::Point;  // the paper's model: pairs rank by their margin
  const PlanResult r = planGrasps(sphere, hand, o);
  expectCountsAddUp(r);
  ASSERT_FALSE(r.grasps.empty());
  for (std::size_t j = 0; j < r.grasps.size(); ++j) {
    EXPECT_GT(r.grasps[j].antipodal_margin_rad, 0.0);
    EXPECT_LE(r.grasps[j].antipodal_margin_rad, std::atan(o.friction));
    if (j > 0) {
      EXPECT_GE(r.grasps[j - 1].antipodal_margin_rad, r.grasps[j].antipodal_margin_rad);
    }
  }
}

TEST(Planner, SoftJawGraspsRankByTheirCertifiedQuality) {
  // The jaw's YAML gives a pad patch: soft contacts by default, gamma = (2/3) mu a.
  const TriangleMesh sphere = makeIcosphereMesh(0.03, 3);
  const HandModel hand = HandModel::load("parallel_jaw");
  ASSERT_GT(hand.padContactRadius_m(), 0.0);
  PlannerOptions o = contactOnly(50);
  const double gamma = 2.0 / 3.0 * o.friction * hand.padContactRadius_m();
  EXPECT_NEAR(plannedTorsionalFriction_m(hand, o), gamma, 1e-18);
  const PlanResult r = planGrasps(sphere, hand, o);
  expectCountsAddUp(r);
  ASSERT_FALSE(r.grasps.empty());
  for (std::size_t j = 0; j < r.grasps.size(); ++j) {
    const PlannedGrasp& g = r.grasps[j];
    EXPECT_EQ(g.contact_model, ContactModel::Soft);
    EXPECT_NEAR(g.torsional_friction_m, gamma, 1e-18);
    EXPECT_TRUE(g.quality.force_closure) << g.quality.summary();
    EXPECT_TRUE(std::isfinite(g.antipodal_margin_rad));  // reported; soft pairs rank by quality
    // Inside the bracket of the linearised soft sets (inscribed / circumscribed 12-gons x {+-gamma}).
    raygrasp::testing::expectInsideLinearisedBracket(g.grasp(), o.measure, g.quality, 12);
    if (j > 0) {
      EXPECT_GE(r.grasps[j - 1].quality.value, g.quality.value);
    }
  }
  // The point model reproduces the paper: the same candidates, Q = 0, ranked by the margin.
  o.contact_model = ContactModel::Point;
  const PlanResult p = planGrasps(sphere, hand, o);
  ASSERT_FALSE(p.grasps.empty());
  EXPECT_EQ(p.grasps.front().contact_model, ContactModel::Point);
  EXPECT_EQ(p.grasps.front().quality.value, 0.0);
  // Soft contacts asked of a hand without pads are refused.
  PlannerOptions soft = contactOnly(5);
  soft.contact_model = ContactModel::Soft;
  EXPECT_THROW(planGrasps(sphere, HandModel::load("dlr4"), soft), InputError);
  EXPECT_EQ(plannedTorsionalFriction_m(HandModel::load("dlr4"), contactOnly(5)), 0.0);
}

TEST(Planner, WithTheHandEveryAcceptedGraspHasAPose) {
  const TriangleMesh box = subdivideMidpoint(makeBoxMesh(Eigen::Vector3d(0.025, 0.025, 0.05)));
  const HandModel hand = HandModel::load("dlr4");
  PlannerOptions o;
  o.generator = Generator::Contacts;
  o.num_candidates = 40;
  const PlanResult r = planGrasps(box, hand, o);
  expectCountsAddUp(r);
  EXPECT_GT(r.stats.reach + r.stats.collision + r.stats.accepted + r.stats.not_force_closure, 0);
  for (const PlannedGrasp& g : r.grasps) {
    EXPECT_EQ(g.joint_angles.size(), 4u);
    EXPECT_TRUE(g.X_WH.matrix().allFinite());
  }
}

TEST(Planner, RejectsBadInput) {
  const HandModel hand = HandModel::load("dlr4");
  TriangleMesh bad = makeBoxMesh(Eigen::Vector3d::Constant(0.05));
  bad.vertices[0].x() = std::nan("");
  EXPECT_THROW(planGrasps(bad, hand, contactOnly(5)), InputError);
  EXPECT_THROW(planGrasps(TriangleMesh{}, hand, contactOnly(5)), InputError);
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d::Constant(0.05));
  PlannerOptions o = contactOnly(0);
  EXPECT_THROW(planGrasps(box, hand, o), InputError);
  o = contactOnly(5);
  o.friction = -1.0;
  EXPECT_THROW(planGrasps(box, hand, o), InputError);
  o = contactOnly(5);
  o.robust_rays = 1;
  EXPECT_THROW(planGrasps(box, hand, o), InputError);
}

namespace {

std::shared_ptr<fcl::CollisionGeometryd> fclShape(const HandShape& s) {
  switch (s.type) {
    case HandShape::Type::Box:
      return std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
    case HandShape::Type::Cylinder:
      return std::make_shared<fcl::Cylinderd>(s.size.x(), s.size.y());
    case HandShape::Type::Sphere:
      return std::make_shared<fcl::Sphered>(s.size.x());
    case HandShape::Type::Mesh: {
      // Built here from the shape's triangles, not the model's own BVH.
      auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      bvh->beginModel();
      for (const auto& t : s.mesh->triangles)
        bvh->addTriangle(s.mesh->vertices[t[0]], s.mesh->vertices[t[1]], s.mesh->vertices[t[2]]);
      bvh->endModel();
      return bvh;
    }
  }
  return nullptr;
}

// Checks every accepted grasp's posed hand with FCL directly (independent of the planner's own
// collision code): no non-pad primitive within -1e-4 m of the object (FCL distance on an OBBRSS
// BVH), nothing below the support plane, each finger's pad centre on p + r n of its contact (the
// planner's reach tolerance, 1 mm), every contact on its triangle.
void expectPosedGraspsValid(const TriangleMesh& mesh, const HandModel& hand, const PlanResult& r) {
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  bvh->beginModel();
  for (const auto& t : mesh.triangles) bvh->addTriangle(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
  bvh->endModel();
  const fcl::Halfspaced table(r.support_W.normal, r.support_W.d);
  for (const PlannedGrasp& g : r.grasps) {
    HandPose pose;
    pose.X_WH = g.X_WH;
    pose.joint_angles = g.joint_angles;
    ASSERT_EQ(static_cast<int>(g.joint_angles.size()), hand.numFingers());
    for (const HandShape& s : posedHandShapes(hand, pose)) {
      const auto geom = fclShape(s);
      if (!s.pad) {
        fcl::DistanceRequestd req;
        fcl::DistanceResultd res;
        const double d =
            fcl::distance(geom.get(), fcl::Transform3d(s.X_WS), bvh.get(), fcl::Transform3d::Identity(), req, res);
        EXPECT_GE(d, -1e-4) << "candidate " << g.candidate << ": " << s.link << " penetrates the object";
      }
      if (r.has_support) {
        fcl::CollisionRequestd req;
        fcl::CollisionResultd res;
        EXPECT_EQ(fcl::collide(geom.get(), fcl::Transform3d(s.X_WS), &table, fcl::Transform3d::Identity(), req, res),
                  0u)
            << "candidate " << g.candidate << ": " << s.link << " below the support plane";
      }
    }
    for (std::size_t j = 0; j < g.contacts.size(); ++j) {
      const int f = g.contacts[j].finger;
      const Contact& c = g.contacts[j].contact;
      EXPECT_LT(distanceToTriangle(mesh, g.contacts[j].triangle, c.position), 1e-6);
      if (!g.contacts[j].link.empty()) {
        // A power grasp's link or palm contact: that link is within 1 mm of the contact point.
        ASSERT_GE(f, -1);
        ASSERT_LT(f, hand.numFingers());
        if (f < 0) {
          EXPECT_EQ(j + 1, g.contacts.size()) << "the palm contact comes last";
        }
        double nearest = 1e9;
        const fcl::Sphered point(1e-9);
        for (const HandShape& s : posedHandShapes(hand, pose)) {
          if (s.link != g.contacts[j].link) continue;
          fcl::DistanceRequestd req;
          fcl::DistanceResultd res;
          nearest = std::min(nearest, fcl::distance(fclShape(s).get(), fcl::Transform3d(s.X_WS), &point,
                                                    fcl::Transform3d(Eigen::Translation3d(c.position)), req, res));
        }
        EXPECT_LT(nearest, 1e-3) << "candidate " << g.candidate << ", link " << g.contacts[j].link;
        continue;
      }
      ASSERT_GE(f, 0);
      ASSERT_LT(f, hand.numFingers());
      if (j > 0) {
        EXPECT_GT(f, g.contacts[j - 1].finger) << "contacts in finger order";
      }
      const Eigen::Vector3d pad_W = g.X_WH * fingertipFK(hand, f, g.joint_angles[f]).p_H;
      EXPECT_LT((pad_W - (c.position + hand.padRadius_m() * c.normal)).norm(), 1e-3 + 1e-9)
          << "candidate " << g.candidate << ", finger " << f;
    }
  }
}

// Every grasp accepted of 100 approach candidates on `mesh` (max_grasps 0), its counts and posed
// hands checked (expectCountsAddUp, expectPosedGraspsValid).
PlanResult planApproachChecked(const TriangleMesh& mesh, const HandModel& hand) {
  PlannerOptions o;
  o.generator = Generator::Approach;
  o.num_candidates = 100;
  o.max_grasps = 0;
  const PlanResult r = planGrasps(mesh, hand, o);
  expectCountsAddUp(r);
  expectPosedGraspsValid(mesh, hand, r);
  return r;
}

}  // namespace

class EveryGenerator : public ::testing::TestWithParam<Generator> {};

TEST_P(EveryGenerator, EveryBuiltinHandGraspsASphereAndABoxWithoutPenetration) {
  // The sphere held in the air (no support: the hand may come from any side), the box on a table.
  const TriangleMesh sphere = makeIcosphereMesh(0.04, 3);
  const TriangleMesh box = subdivideMidpoint(subdivideMidpoint(makeBoxMesh(Eigen::Vector3d(0.025, 0.025, 0.04))));
  for (const std::string& name : HandModel::builtinNames()) {
    const HandModel hand = HandModel::load(name);
    for (const TriangleMesh* mesh : {&sphere, &box}) {
      SCOPED_TRACE(name + (mesh == &sphere ? " sphere" : " box"));
      PlannerOptions o;
      o.generator = GetParam();
      o.num_candidates = 80;
      o.max_grasps = 0;
      if (mesh == &sphere) o.support.mode = SupportMode::None;
      const PlanResult r = planGrasps(*mesh, hand, o);
      expectCountsAddUp(r);
      expectPosedGraspsValid(*mesh, hand, r);
      // Every pairing must find grasps.
      EXPECT_GT(r.stats.accepted, 0) << r.summary();
      // The antipodal generator accepts far more than the §5 contacts.
      if (GetParam() == Generator::Default && name == "parallel_jaw") {
        EXPECT_GE(r.stats.accepted, r.stats.candidates / 5) << r.summary();
      }
    }
  }
}

TEST_P(EveryGenerator, PosedGraspsIdenticalForAnyThreadCount) {
  const TriangleMesh box = subdivideMidpoint(makeBoxMesh(Eigen::Vector3d(0.03, 0.025, 0.04)));
  for (const char* name : {"dlr4", "parallel_jaw"}) {
    SCOPED_TRACE(name);
    const HandModel hand = HandModel::load(name);
    PlannerOptions o;
    o.generator = GetParam();
    o.num_candidates = 40;
    o.max_grasps = 0;
    o.threads = 1;
    const PlanResult a = planGrasps(box, hand, o);
    for (int threads : {2, 3}) {
      SCOPED_TRACE("threads " + std::to_string(threads));
      o.threads = threads;
      const PlanResult b = planGrasps(box, hand, o);
      ASSERT_EQ(a.outcomes, b.outcomes);
      ASSERT_EQ(a.grasps.size(), b.grasps.size());
      ASSERT_GT(a.grasps.size(), 0u) << a.summary();
      for (std::size_t j = 0; j < a.grasps.size(); ++j) {
        EXPECT_EQ(a.grasps[j].candidate, b.grasps[j].candidate);
        EXPECT_EQ(a.grasps[j].X_WH.matrix(), b.grasps[j].X_WH.matrix());
        for (std::size_t f = 0; f < a.grasps[j].joint_angles.size(); ++f)
          EXPECT_EQ(a.grasps[j].joint_angles[f], b.grasps[j].joint_angles[f]);
        ASSERT_EQ(a.grasps[j].contacts.size(), b.grasps[j].contacts.size());
        for (std::size_t c = 0; c < a.grasps[j].contacts.size(); ++c)
          EXPECT_EQ(a.grasps[j].contacts[c].contact.position, b.grasps[j].contacts[c].contact.position);
        EXPECT_EQ(a.grasps[j].quality.value, b.grasps[j].quality.value);
      }
    }
  }
}

TEST_P(EveryGenerator, CandidatePrefixDoesNotDependOnN) {
  // Candidate i depends on (seed, i) only (issue 14 keeps it for every generator).
  const TriangleMesh box = subdivideMidpoint(makeBoxMesh(Eigen::Vector3d(0.03, 0.025, 0.04)));
  const HandModel hand = HandModel::load("three_finger");
  PlannerOptions o;
  o.generator = GetParam();
  o.num_candidates = 12;
  const PlanResult a = planGrasps(box, hand, o);
  o.num_candidates = 25;
  const PlanResult b = planGrasps(box, hand, o);
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(a.outcomes[i], b.outcomes[i]);
    EXPECT_EQ(a.candidate_quality[i], b.candidate_quality[i]);
  }
}

TEST(Planner, RefinementRaisesOnlyTheRunningBestAndKeepsThePrefix) {
  // The approach generator's local refinement (issue 14) against the same plan without it:
  // every outcome is the same, a candidate's score changes only when fewer than refine_top
  // accepted candidates before it scored at least as high in the unrefined plan (counted here
  // over all pairs) and then never drops; on a soup-can-sized cylinder some of them rise (the
  // refinement does something); and a plan of 40 candidates is the first 40 of a plan of 100.
  const HandModel hand = HandModel::load("dlr4");
  const TriangleMesh can = makeCylinderMesh(0.033, 0.1, 48);
  PlannerOptions o;
  o.generator = Generator::Approach;
  o.num_candidates = 100;
  o.refine = false;
  const PlanResult plain = planGrasps(can, hand, o);
  for (int top : {1, 2, 3}) {
    SCOPED_TRACE(top);
    o.num_candidates = 100;
    o.refine = true;
    o.refine_top = top;
    const PlanResult refined = planGrasps(can, hand, o);
    ASSERT_EQ(plain.outcomes.size(), refined.outcomes.size());
    int raised = 0, leaders = 0;
    for (std::size_t i = 0; i < plain.outcomes.size(); ++i) {
      EXPECT_EQ(plain.outcomes[i], refined.outcomes[i]) << i;
      const double before = plain.candidate_quality[i], after = refined.candidate_quality[i];
      int at_least_as_high = 0;
      for (std::size_t j = 0; j < i; ++j)
        at_least_as_high +=
            plain.outcomes[j] == CandidateOutcome::Accepted && plain.candidate_quality[j] >= before ? 1 : 0;
      const bool leads = plain.outcomes[i] == CandidateOutcome::Accepted && at_least_as_high < top;
      if (!leads) {
        EXPECT_EQ(before, after) << i;
        continue;
      }
      ++leaders;
      EXPECT_GE(after, before) << i;
      raised += after > before ? 1 : 0;
    }
    EXPECT_GE(raised, 1);
    EXPECT_GE(leaders, top);  // the first refine_top accepted candidates lead
    o.num_candidates = 40;
    const PlanResult prefix = planGrasps(can, hand, o);
    for (int i = 0; i < 40; ++i) {
      EXPECT_EQ(prefix.outcomes[i], refined.outcomes[i]) << i;
      EXPECT_EQ(prefix.candidate_quality[i], refined.candidate_quality[i]) << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Generators, EveryGenerator, ::testing::Values(Generator::Contacts, Generator::Default),
                         [](const ::testing::TestParamInfo<Generator>& info) {
                           return std::string(generatorName(info.param));
                         });

TEST(Planner, GeneratorNamesAndDefaults) {
  EXPECT_EQ(parseGenerator("Approach"), Generator::Approach);
  EXPECT_EQ(parseGenerator("antipodal"), Generator::Antipodal);
  EXPECT_EQ(parseGenerator("contacts"), Generator::Contacts);
  EXPECT_THROW(parseGenerator("grid"), InputError);
  EXPECT_EQ(resolveGenerator(Generator::Default, 2), Generator::Antipodal);
  EXPECT_EQ(resolveGenerator(Generator::Default, 3), Generator::Approach);
  EXPECT_EQ(resolveGenerator(Generator::Default, 4), Generator::Approach);
  EXPECT_EQ(resolveGenerator(Generator::Contacts, 2), Generator::Contacts);
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d::Constant(0.03));
  PlannerOptions o;
  o.num_candidates = 5;
  o.generator = Generator::Antipodal;
  EXPECT_THROW(planGrasps(box, HandModel::load("dlr4"), o), InputError);  // needs two fingers
  o.generator = Generator::Approach;
  o.preshape = "no_such_preshape";
  EXPECT_THROW(planGrasps(box, HandModel::load("dlr4"), o), InputError);
}

TEST(Planner, AntipodalPairOnABoxHasTheBoxWidth) {
  // A 50 x 60 x 120 mm box standing on the table: every antipodal pair the jaw accepts spans two
  // opposite side faces (the 120 mm height exceeds the 80 mm stroke), so its width is 50 or
  // 60 mm, and the contacts' normals are opposite.
  // The Franka Hand's fingers are one coupled (mimic) coordinate: both stay equal.
  const Eigen::Vector3d half(0.025, 0.03, 0.06);
  const TriangleMesh box = subdivideMidpoint(subdivideMidpoint(makeBoxMesh(half)));
  for (const char* name : {"parallel_jaw", "franka_hand"}) {
    SCOPED_TRACE(name);
    const HandModel hand = HandModel::load(name);
    PlannerOptions o;
    o.num_candidates = 60;
    o.max_grasps = 0;
    const PlanResult r = planGrasps(box, hand, o);
    expectCountsAddUp(r);
    EXPECT_EQ(r.generator, Generator::Antipodal);
    ASSERT_GT(r.grasps.size(), 10u) << r.summary();
    for (const PlannedGrasp& g : r.grasps) {
      ASSERT_EQ(g.contacts.size(), 2u);
      const Contact& a = g.contacts[0].contact;
      const Contact& b = g.contacts[1].contact;
      // The pads rest on opposite side faces: their separation across them is the box's width
      // (the jaw axis follows the drawn pair, tilted within the cone, so the feet may be offset
      // along the faces; a pad resting on a vertical edge lies on two faces, and its normal
      // leans between them).
      const bool across_x = std::abs(std::abs(a.position.x() - b.position.x()) - 2 * half.x()) < 1e-6;
      const bool across_y = std::abs(std::abs(a.position.y() - b.position.y()) - 2 * half.y()) < 1e-6;
      EXPECT_TRUE(across_x || across_y) << "candidate " << g.candidate << ": " << a.position.transpose() << " / "
                                        << b.position.transpose();
      EXPECT_LT(a.normal.dot(b.normal), -0.95);  // a pad resting on a face's edge leans off its normal
      EXPECT_GT(g.antipodal_margin_rad, 0.0);
      EXPECT_EQ(g.preshape, "open");
      for (const auto& k : hand.fingerCouplings())
        EXPECT_NEAR(g.joint_angles[k.finger][k.dof], k.ratio * g.joint_angles[k.master_finger][k.master_dof] + k.offset,
                    1e-12);
    }
  }
}

TEST(Planner, HandFirstClosingsOnRefutedCompletedSurfaceAreRedrawn) {
  // A 50 x 60 x 120 mm box standing on the table, its x > 0 half "completed", of which the
  // scan refutes y > 0 (completed_contact_on_object). No accepted grasp may have a completed
  // contact there, and a candidate whose closing lands there goes on with its next point or
  // approach: at least as many grasps are accepted as the unchecked plan keeps once filtered.
  const Eigen::Vector3d half(0.025, 0.03, 0.06);
  const TriangleMesh box = subdivideMidpoint(subdivideMidpoint(makeBoxMesh(half)));
  std::vector<std::uint8_t> completed(box.triangles.size());
  for (std::size_t t = 0; t < box.triangles.size(); ++t) {
    const Eigen::Vector3i& f = box.triangles[t];
    completed[t] = (box.vertices[f[0]] + box.vertices[f[1]] + box.vertices[f[2]]).x() > 0.0;
  }
  auto refuted = [](const Eigen::Vector3d& p) { return p.y() > 1e-9; };
  auto kept = [&](const PlannedGrasp& g) {
    return std::none_of(g.contacts.begin(), g.contacts.end(),
                        [&](const PlannedContact& c) { return c.completed && refuted(c.contact.position); });
  };
  for (const char* name : {"parallel_jaw", "dlr4"}) {
    SCOPED_TRACE(name);
    const HandModel hand = HandModel::load(name);
    PlannerOptions o;
    o.num_candidates = 60;
    o.max_grasps = 0;
    o.seed = 5;
    o.completed_triangles = completed;
    const PlanResult unchecked = planGrasps(box, hand, o);
    const auto survivors = std::count_if(unchecked.grasps.begin(), unchecked.grasps.end(), kept);
    ASSERT_LT(survivors, static_cast<long>(unchecked.grasps.size())) << "the refuted part is never touched";
    o.completed_contact_on_object = [&](const Eigen::Vector3d& p) { return !refuted(p); };
    const PlanResult r = planGrasps(box, hand, o);
    expectCountsAddUp(r);
    for (const PlannedGrasp& g : r.grasps) EXPECT_TRUE(kept(g)) << "candidate " << g.candidate;
    EXPECT_GE(static_cast<long>(r.grasps.size()), survivors) << r.summary();
    EXPECT_GT(r.grasps.size(), 0u) << r.summary();
  }
}

TEST(Planner, AntipodalCandidatesRedrawPointsWhosePairTheJawCannotHold) {
  // A free-floating 40 x 150 x 150 mm plate: only the two large faces (65 % of the area) give
  // a pair within the 80 mm stroke; a point on a narrow face spans 150 mm. A candidate redraws
  // such points (up to 8), so it ends at the spread test only when all its points fall on the
  // narrow faces (0.35^8 < 1e-3), and far more than 65 % of the candidates close on the plate,
  // always across its 40 mm.
  const Eigen::Vector3d half(0.02, 0.075, 0.075);
  const TriangleMesh plate = subdivideMidpoint(subdivideMidpoint(makeBoxMesh(half)));
  const HandModel hand = HandModel::load("parallel_jaw");
  PlannerOptions o;
  o.num_candidates = 100;
  o.max_grasps = 0;
  o.seed = 3;
  o.support.mode = SupportMode::None;
  const PlanResult r = planGrasps(plate, hand, o);
  expectCountsAddUp(r);
  EXPECT_LE(r.stats.spread, 1) << r.summary();
  EXPECT_GE(r.stats.accepted, 85) << r.summary();
  for (const PlannedGrasp& g : r.grasps) {
    ASSERT_EQ(g.contacts.size(), 2u);
    const Contact& a = g.contacts[0].contact;
    const Contact& b = g.contacts[1].contact;
    EXPECT_NEAR(std::abs(a.position.x()), half.x(), 1e-6) << "candidate " << g.candidate;
    EXPECT_NEAR(std::abs((a.position - b.position).dot(a.normal)), 2 * half.x(), 1e-6);
  }
}

TEST(Planner, AntipodalJawGoesInAsDeepAsItsPalmAllows) {
  // A 60 x 150 x 200 mm box on the table: the jaw takes it only across its 60 mm width, and its
  // palm front is 45 mm behind the pads (parallel_jaw.urdf: pads at 103.4 mm, palm at 58.4 mm),
  // so the pads reach at most 45 mm below the top or in from an end face. A pair drawn deeper
  // is taken at that depth on the same section line (issue 16): most candidates on the wide
  // faces become grasps, each with its pads within reach of the top or an end.
  const Eigen::Vector3d half(0.03, 0.075, 0.10);
  const TriangleMesh box = subdivideMidpoint(subdivideMidpoint(makeBoxMesh(half)));
  const HandModel hand = HandModel::load("parallel_jaw");
  PlannerOptions o;
  o.num_candidates = 200;
  o.max_grasps = 0;
  const PlanResult r = planGrasps(box, hand, o);
  expectCountsAddUp(r);
  // The wide faces (2 x 150 x 200 mm) are 59 % of the area and pair across the width; a jaw
  // placed only with its pads at the drawn pair's midpoint takes 54 of the 200 candidates.
  EXPECT_GT(r.grasps.size(), 70u) << r.summary();
  const double reach = 0.045 + hand.padRadius_m() + 1e-3;
  for (const PlannedGrasp& g : r.grasps) {
    ASSERT_EQ(g.contacts.size(), 2u);
    for (const PlannedContact& c : g.contacts) {
      const Eigen::Vector3d p = c.contact.position;
      EXPECT_NEAR(std::abs(p.x()), half.x(), 1e-6) << "candidate " << g.candidate;
      const bool below_top = half.z() - p.z() <= reach, near_end = half.y() - std::abs(p.y()) <= reach;
      EXPECT_TRUE(below_top || near_end) << "candidate " << g.candidate << " at " << p.transpose();
    }
  }
}

TEST(Planner, AntipodalPairsOnACylinderSpanItsDiameterWithinTheCone) {
  // A 50 mm cylinder, 150 mm tall (taller than the 80 mm stroke): every accepted pair is a chord
  // between two side points whose radial normals are within the friction cone of the chord, so
  // its length is in [2 R cos(atan mu), 2 R] and its midpoint on the axis' plane of symmetry.
  const double R = 0.025, mu = 0.5;
  const TriangleMesh cyl = makeCylinderMesh(R, 0.15, 96);
  for (const char* name : {"parallel_jaw", "franka_hand"}) {
    SCOPED_TRACE(name);
    const HandModel hand = HandModel::load(name);
    PlannerOptions o;
    o.num_candidates = 60;
    o.max_grasps = 0;
    o.friction = mu;
    const PlanResult r = planGrasps(cyl, hand, o);
    ASSERT_GT(r.grasps.size(), 5u) << r.summary();
    for (const PlannedGrasp& g : r.grasps) {
      ASSERT_EQ(g.contacts.size(), 2u);
      const Eigen::Vector3d a = g.contacts[0].contact.position, b = g.contacts[1].contact.position;
      const double chord = Eigen::Vector2d(a.x() - b.x(), a.y() - b.y()).norm();
      EXPECT_LE(chord, 2 * R + 1e-6) << "candidate " << g.candidate;
      EXPECT_GE(chord, 2 * R * std::cos(std::atan(mu)) * std::cos(M_PI / 96) - 1e-6) << "candidate " << g.candidate;
    }
  }
}

TEST(Planner, AntipodalJawClosesLevelOnACylinderLyingOnTheTable) {
  // A 30 mm cylinder, 120 mm long, lying on the table (issue 16: a can or a banana lying down):
  // the open jaw's pads are 40 mm either side of the pair's midpoint on its line, and a pad
  // sphere must clear the table by its radius (8 mm) and the jaw's 1 mm, so a pair through a
  // section 15 mm high is placed as drawn only when its line is within asin(6 / 40) = 8.6 deg of
  // level (for a chord through the axis). Every other pair whose normals keep a level line
  // inside both friction cones (the whole section: a chord's normals lean from it by at most the
  // ray's tilt, half the cone) closes along a line turned towards level through its midpoint;
  // the two end caps are 120 mm apart (past the stroke). So nearly every candidate closes on the
  // side; a jaw that takes the pairs only as drawn closes on 63 of these 100.
  const double R = 0.015, L = 0.12, mu = 0.5;
  TriangleMesh cyl = makeCylinderMesh(R, L, 96);
  const Eigen::Matrix3d lay = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (auto& v : cyl.vertices) v = lay * v;  // the axis along x, on z = 0
  const HandModel hand = HandModel::load("parallel_jaw");
  PlannerOptions o;
  o.num_candidates = 100;
  o.max_grasps = 0;
  o.friction = mu;
  o.support.mode = SupportMode::Plane;
  o.support.plane_W = Plane{Eigen::Vector3d::UnitZ(), -R};
  const PlanResult r = planGrasps(cyl, hand, o);
  expectCountsAddUp(r);
  // The side is L / (L + R) = 89 % of the area, and a candidate draws up to 32 points.
  EXPECT_GE(r.stats.accepted, 80) << r.summary();
  const double sag = R * (1.0 - std::cos(M_PI / 96));  // the facets' depth under the circle
  for (const PlannedGrasp& g : r.grasps) {
    ASSERT_EQ(g.contacts.size(), 2u);
    const Eigen::Vector3d a = g.contacts[0].contact.position, b = g.contacts[1].contact.position;
    for (const Eigen::Vector3d& p : {a, b}) {
      const double radial = Eigen::Vector2d(p.y(), p.z()).norm();
      EXPECT_LE(radial, R + 1e-6) << "candidate " << g.candidate;
      EXPECT_GE(radial, R - sag - 1e-6) << "candidate " << g.candidate;
    }
    // The open jaw (the preshape it closed from, both fingers 40 mm out) on the same pose: its
    // pads clear the table by their radius.
    for (int f = 0; f < 2; ++f) {
      const Eigen::Vector3d open = g.X_WH * fingertipFK(hand, f, Eigen::VectorXd::Constant(1, 0.04)).p_H;
      EXPECT_GE(open.z() + R, hand.padRadius_m() - 1e-9) << "candidate " << g.candidate;
    }
  }
}

TEST(Planner, ApproachContactsAreWherePadsTouch) {
  // On a sphere, each contact of an approach grasp is on the surface, its normal radial, and the
  // finger's pad sphere touches there (pad centre at distance R + r from the centre).
  const double R = 0.035;
  const TriangleMesh sphere = makeIcosphereMesh(R, 4);
  for (const char* name : {"dlr4", "three_finger"}) {
    SCOPED_TRACE(name);
    const HandModel hand = HandModel::load(name);
    PlannerOptions o;
    o.num_candidates = 40;
    o.max_grasps = 0;
    o.support.mode = SupportMode::None;
    const PlanResult r = planGrasps(sphere, hand, o);
    EXPECT_EQ(r.generator, Generator::Approach);
    ASSERT_FALSE(r.grasps.empty()) << r.summary();
    for (const PlannedGrasp& g : r.grasps) {
      EXPECT_GE(g.contacts.size(), 3u);
      EXPECT_TRUE(g.quality.force_closure);
      for (std::size_t j = 0; j < g.contacts.size(); ++j) {
        const Contact& c = g.contacts[j].contact;
        EXPECT_NEAR(c.position.norm(), R, 1.5e-3);  // the icosphere's chord error
        EXPECT_GT(c.normal.dot(c.position.normalized()), 0.99);
        if (!g.contacts[j].link.empty()) continue;  // a power grasp's link or palm contact
        const Eigen::Vector3d pad_W =
            g.X_WH * fingertipFK(hand, g.contacts[j].finger, g.joint_angles[g.contacts[j].finger]).p_H;
        EXPECT_NEAR((pad_W - c.position).norm(), hand.padRadius_m(), 2e-4);
      }
    }
  }
}

TEST(Planner, ApproachGraspsUprightCylindersWhereThePadsMeetTheirSide) {
  // Upright cylinders on a table, 30 to 60 mm across. The hand is placed where its pads, closing
  // along their paths, meet a round section of that width (they sink towards the palm as they
  // close in), so most approaches end in a grasp: dlr4 accepts at least 75 of 100 from 36 mm
  // across (a placement at the open pads' depth accepts 58 and 66 at 36 and 40 mm). three_finger
  // (the BH8-282's kinematics, whose preshapes open its pads 110 to 200 mm apart) also takes a
  // soda can (66 mm) and a 100 mm can with its fingertips: at least 30 of 100 each, and at least
  // one from 30 mm. Every accepted grasp is force-closure, its contacts on the surface (side
  // within the facets' chord error, or a cap), its posed hand out of the object and the table (FCL).
  for (const char* name : {"dlr4", "three_finger"}) {
    const HandModel hand = HandModel::load(name);
    const bool barrett = std::string(name) == "three_finger";
    for (double R :
         barrett ? std::vector<double>{0.015, 0.02, 0.033, 0.05} : std::vector<double>{0.015, 0.018, 0.02, 0.03}) {
      SCOPED_TRACE(std::string(name) + " R " + std::to_string(R));
      const double H = 0.12;
      const TriangleMesh can = makeCylinderMesh(R, H, 48);
      const PlanResult r = planApproachChecked(can, hand);
      if (!barrett && R > 0.015) {
        EXPECT_GE(r.stats.accepted, 75) << r.summary();
      } else if (barrett && R > 0.03) {
        EXPECT_GE(r.stats.accepted, 30) << r.summary();
      } else {
        EXPECT_GE(r.stats.accepted, 1) << r.summary();
      }
      for (const PlannedGrasp& g : r.grasps) {
        EXPECT_TRUE(g.quality.force_closure);
        EXPECT_GE(g.contacts.size(), 3u);
        for (const PlannedContact& pc : g.contacts) {
          const Contact& c = pc.contact;
          const double radial = std::hypot(c.position.x(), c.position.y());
          const bool on_side = radial > R * std::cos(M_PI / 48) - 1e-6 && radial < R + 1e-6;
          const bool on_cap = std::abs(std::abs(c.position.z()) - 0.5 * H) < 1e-6 && radial < R + 1e-6;
          EXPECT_TRUE(on_side || on_cap) << "candidate " << g.candidate << " contact at " << c.position.transpose();
        }
      }
    }
  }
}

TEST(Planner, ApproachDrawsPreshapesWhosePadsMeetALowSlabBeforeTheTable) {
  // Boxes lying flat on a table (support: the lowest z), seen from above as slabs: 36 mm and
  // 150 mm wide, 240 mm long, 30 and 40 mm high. dlr4's preshapes open its pads 50 to 210 mm
  // apart; `wide` (the base joints extended) swings its pads up to ~14 mm deeper along the
  // approach as they close and, tilted with the approach, puts one side's pads lower, so at a
  // low slab's mid-height its pads can reach the table before the slab's sides. A slab's
  // preshape is drawn and placed by its slab fit (the pads at the section's depth where they
  // touch its two faces), and a placement whose pads would meet the table first is redrawn
  // before it closes: so at most 8 of 100 candidates end with too few pads touching and at
  // least 80 are accepted (a draw by opening alone, placed at the open pads' depth, ends 19 in
  // few_contacts on the 36 mm box and accepts 70), and the 150 mm box, which only `wide` opens
  // to, is still taken by it.
  // Every accepted grasp is force-closure, its posed hand out of the box and the table (FCL), its
  // contacts on the box's surface.
  const HandModel hand = HandModel::load("dlr4");
  for (double half_width : {0.018, 0.075}) {
    SCOPED_TRACE("width " + std::to_string(2.0 * half_width));
    const Eigen::Vector3d h(half_width, 0.12, half_width < 0.05 ? 0.015 : 0.02);
    const TriangleMesh box = makeBoxMesh(h);
    const PlanResult r = planApproachChecked(box, hand);
    EXPECT_LE(r.stats.few_contacts, 8) << r.summary();
    EXPECT_GE(r.stats.accepted, 80) << r.summary();
    for (const PlannedGrasp& g : r.grasps) {
      EXPECT_TRUE(g.quality.force_closure);
      if (half_width > 0.05) {
        EXPECT_EQ(g.preshape, "wide");
      }
      for (const PlannedContact& pc : g.contacts) {
        const Eigen::Vector3d q = pc.contact.position.cwiseAbs();
        EXPECT_TRUE((q - h).maxCoeff() < 1e-6 && (h - q).minCoeff() < 1e-6) << pc.contact.position.transpose();
      }
    }
  }
}

namespace {

// Force closure checked independently of the planner's quality code: the contacts' friction
// cones replaced by 8-sided pyramids, inscribed (a closure found holds for the true cones) or
// circumscribed (a failure found holds for them: a marginal grasp, closed within the true cones
// but not within the inscribed ones, is not a planner error), and the origin strictly inside
// the convex hull of the primitive wrenches iff every direction w in R^6 has some wrench with
// w . g > 0; w from 20000 seeded random directions and the 12 axis directions.
bool forceClosureBySampling(const PlannedGrasp& g, double mu, bool circumscribed = false) {
  std::vector<Eigen::Matrix<double, 6, 1>> wrenches;
  const double mu_in = circumscribed ? mu / std::cos(M_PI / 8.0) : mu * std::cos(M_PI / 8.0);
  for (const PlannedContact& pc : g.contacts) {
    const Eigen::Vector3d n = pc.contact.normal.normalized();
    const Eigen::Vector3d t = n.unitOrthogonal(), b = n.cross(t);
    for (int e = 0; e < 8; ++e) {
      const double th = 2.0 * M_PI * e / 8.0;
      const Eigen::Vector3d f = -n + mu_in * (std::cos(th) * t + std::sin(th) * b);
      Eigen::Matrix<double, 6, 1> w;
      w << f, g.torque_scale * (pc.contact.position - g.torque_origin).cross(f);
      wrenches.push_back(w);
    }
  }
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int s = 0; s < 20012; ++s) {
    Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Zero();
    if (s < 12)
      w[s / 2] = s % 2 == 0 ? 1.0 : -1.0;
    else
      for (int k = 0; k < 6; ++k) w[k] = normal(rng);
    double best = -1e9;
    for (const auto& g_i : wrenches) best = std::max(best, w.normalized().dot(g_i));
    if (best <= 1e-9) return false;
  }
  return true;
}

}  // namespace

TEST(Planner, LeaningThreeFingerHoldsA40mmCylinderInAPowerGrasp) {
  // A Barrett-like hand whose open fingertips lean inwards to 28 mm apart closes round no
  // section wider than ~24 mm with its pads (leaning_three_finger.hpp), so a 40 mm cylinder is
  // held by a power grasp: the palm where the approach stops it, the fingers' links where their
  // closing stops them (issue 14). Upright on a table, 100 candidates: at least one accepted
  // grasp has a link or palm contact; every grasp's contacts lie on the true cylinder (side within
  // the facets' chord error, or a cap), its posed hand is out of the object and the table, and it
  // is force-closure by an independent test (forceClosureBySampling; a marginal grasp within the
  // circumscribed pyramids only).
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("rg_planner_leaning_" + std::to_string(::getpid()));
  const HandModel hand = HandModel::load(raygrasp::test::writeLeaningThreeFinger(dir));
  std::filesystem::remove_all(dir);
  const double R = 0.02, H = 0.12;
  const TriangleMesh can = makeCylinderMesh(R, H, 48);
  const PlanResult r = planApproachChecked(can, hand);
  int power = 0;
  for (const PlannedGrasp& g : r.grasps) {
    SCOPED_TRACE(g.candidate);
    EXPECT_TRUE(g.quality.force_closure);
    EXPECT_TRUE(forceClosureBySampling(g, g.friction, /*circumscribed=*/true)) << g.quality.summary();
    // A grasp with a clear margin holds within the inscribed pyramids too.
    if (g.quality.lower > 0.01) {
      EXPECT_TRUE(forceClosureBySampling(g, g.friction)) << g.quality.summary();
    }
    bool link = false;
    for (const PlannedContact& pc : g.contacts) {
      const Eigen::Vector3d& x = pc.contact.position;
      const double radial = std::hypot(x.x(), x.y());
      const bool on_side = radial > R * std::cos(M_PI / 48) - 1e-6 && radial < R + 1e-6;
      const bool on_cap = std::abs(std::abs(x.z()) - 0.5 * H) < 1e-6 && radial < R + 1e-6;
      EXPECT_TRUE(on_side || on_cap) << x.transpose();
      link = link || !pc.link.empty();
    }
    power += link ? 1 : 0;
  }
  EXPECT_GE(power, 1) << r.summary();
}

namespace {
Grasp sphereGrasp(const std::vector<Eigen::Vector3d>& directions, double R, double mu, bool soft) {
  Grasp g;
  g.friction = mu;
  g.torque_scale = 1.0 / R;
  if (soft) {
    g.contact_model = ContactModel::Soft;
    g.torsional_friction_m = 0.003;
  }
  for (const auto& d : directions) {
    Contact c;
    c.position = R * d.normalized();
    c.normal = d.normalized();
    g.contacts.push_back(c);
  }
  return g;
}
}  // namespace

TEST(Planner, NotForceClosureCertificateOnAnalyticGrasps) {
  // Three pads on a sphere's cap, 30 deg from its pole: each pushes down within tan 30 deg <
  // 1 / mu of the pole, so nothing pushes the sphere up (h(+z force) < 0).
  const double R = 0.04, s = std::sin(M_PI / 6), c = std::cos(M_PI / 6);
  std::vector<Eigen::Vector3d> cap;
  for (int k = 0; k < 3; ++k) cap.emplace_back(s * std::cos(2 * M_PI * k / 3), s * std::sin(2 * M_PI * k / 3), c);
  for (bool soft : {false, true}) {
    const Grasp g = sphereGrasp(cap, R, 0.5, soft);
    EXPECT_TRUE(provablyNotForceClosure(g, Measure::Q1));
    EXPECT_FALSE(evaluateQuality(g, Measure::Q1).force_closure);
  }
  // Four pads at a regular tetrahedron's vertices: force-closure with any friction.
  const std::vector<Eigen::Vector3d> tetra = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  for (bool soft : {false, true}) {
    const Grasp g = sphereGrasp(tetra, R, 0.5, soft);
    ASSERT_TRUE(evaluateQuality(g, Measure::Q1).force_closure);
    EXPECT_FALSE(provablyNotForceClosure(g, Measure::Q1));
    EXPECT_FALSE(provablyNotForceClosure(g, Measure::Q2));
  }
}

TEST(Planner, NotForceClosureCertificateAgreesWithTheCertifiedQuality) {
  // Random 3- and 4-pad grasps on a sphere (seeded): the certificate never rejects a grasp the
  // certified quality finds force-closure, and catches most of those it does not.
  SplitMix64 rng(17);
  int nfc = 0, caught = 0, fc = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Eigen::Vector3d> d(3 + trial % 2);
    for (auto& v : d) v = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    const Grasp g = sphereGrasp(d, 0.04, 0.3 + 0.4 * rng.uniform(), trial % 3 == 0);
    const bool closure = evaluateQuality(g, Measure::Q1).force_closure;
    const bool proven = provablyNotForceClosure(g, Measure::Q1);
    if (closure) {
      ++fc;
      EXPECT_FALSE(proven) << "trial " << trial;
    } else {
      ++nfc;
      caught += proven;
    }
  }
  ASSERT_GT(fc, 30);
  ASSERT_GT(nfc, 30);
  EXPECT_GE(caught, 0.8 * nfc) << caught << " of " << nfc;
}

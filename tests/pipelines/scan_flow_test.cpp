// The scan flow's per-object planning rules (scan_flow.hpp): the planning shell a hand gets
// around its object's model, the escalating plan's rounds, and the silhouette test of completed
// contacts.
#include "raygrasp/pipelines/scan_flow.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/hand/hand_model.hpp"

using namespace raygrasp;

// The figures of the hands' YAML files: the jaw's pads 8 mm, its stroke 80 mm; dlr4's largest
// spread 190 mm.
TEST(ScanFlow, PlanningShellIsThePadAroundASeenSurfaceAndTheOpenHandAroundACompletedModel) {
  const HandModel jaw = HandModel::load("parallel_jaw");
  EXPECT_NEAR(planningShell_m(jaw, false, 0.005), 0.008 + 0.005, 1e-12);
  EXPECT_NEAR(planningShell_m(jaw, true, 0.005), 0.5 * 0.08 + 0.008 + 0.005, 1e-12);
  const HandModel dlr4 = HandModel::load("dlr4");
  EXPECT_NEAR(planningShell_m(dlr4, false, 0.005), dlr4.padRadius_m() + 0.005, 1e-12);
  EXPECT_DOUBLE_EQ(planningShell_m(dlr4, true, 0.005), kMaxPlanningShell_m);  // 95 mm + pad + cell, capped
}

// A 30 cm cube: wider than the jaw's 80 mm stroke every way, so no candidate becomes a grasp.
// Every round runs: 10, then 30 more (40), then 120 more (160), each candidate counted once in
// one bucket and one outcome.
TEST(ScanFlow, EscalatingPlanDrawsEachRoundsNewCandidatesOnly) {
  const HandModel jaw = HandModel::load("parallel_jaw");
  const TriangleMesh cube = makeBoxMesh(Eigen::Vector3d(0.15, 0.15, 0.15));
  PlannerOptions po;
  po.num_candidates = 10;
  po.seed = 3;
  po.threads = 1;
  const PlanResult r = escalatingPlan(cube, jaw, po, 160);
  EXPECT_TRUE(r.grasps.empty());
  EXPECT_EQ(r.stats.candidates, 160);
  EXPECT_EQ(r.outcomes.size(), 160u);
  const PlannerStats& s = r.stats;
  EXPECT_EQ(s.generation_failed + s.spread + s.support + s.reach + s.collision + s.not_force_closure + s.accepted +
                s.approach + s.friction_cone + s.palm_collision + s.few_contacts,
            160);
  // The first round is the plain plan's.
  po.num_candidates = 10;
  const PlanResult first = planGrasps(cube, jaw, po);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(r.outcomes[i], first.outcomes[i]) << "candidate " << i;
}

// A 4 cm cube fits the jaw: the first round finds grasps and no other round runs.
TEST(ScanFlow, EscalatingPlanStopsAtTheFirstRoundWithAGrasp) {
  const HandModel jaw = HandModel::load("parallel_jaw");
  const TriangleMesh cube = makeBoxMesh(Eigen::Vector3d(0.02, 0.02, 0.02));
  PlannerOptions po;
  po.num_candidates = 50;
  po.seed = 1;
  po.threads = 1;
  po.check_collision = false;
  const PlanResult r = escalatingPlan(cube, jaw, po, 400);
  ASSERT_FALSE(r.grasps.empty());
  EXPECT_EQ(r.stats.candidates, 50);
  EXPECT_EQ(r.outcomes.size(), 50u);
}

// The same 4 cm cube with a filter that refuses grasps touching its top face (z = 20 mm): each
// round's refused grasps are dropped before the round is judged, so a round left with none
// escalates, and the kept grasps are exactly the first round's others.
TEST(ScanFlow, EscalatingPlanDropsRefusedGraspsBeforeJudgingARound) {
  const HandModel jaw = HandModel::load("parallel_jaw");
  const TriangleMesh cube = makeBoxMesh(Eigen::Vector3d(0.02, 0.02, 0.02));
  PlannerOptions po;
  po.num_candidates = 50;
  po.seed = 1;
  po.threads = 1;
  po.check_collision = false;
  po.max_grasps = 0;
  auto off_top = [](const PlannedGrasp& g) {
    for (const PlannedContact& c : g.contacts)
      if (c.contact.position.z() > 0.02 - 1e-6) return false;
    return true;
  };
  const PlanResult all = planGrasps(cube, jaw, po);
  int touching_top = 0;
  for (const PlannedGrasp& g : all.grasps) touching_top += !off_top(g);
  ASSERT_GT(touching_top, 0);
  ASSERT_LT(touching_top, static_cast<int>(all.grasps.size()));
  int dropped = -1;
  const PlanResult r = escalatingPlan(cube, jaw, po, 400, off_top, &dropped);
  EXPECT_EQ(dropped, touching_top);
  EXPECT_EQ(r.grasps.size(), all.grasps.size() - touching_top);
  for (const PlannedGrasp& g : r.grasps) EXPECT_TRUE(off_top(g));
  // Refusing every grasp: all rounds run and none is kept.
  const PlanResult none = escalatingPlan(
      cube, jaw, po, 400, [](const PlannedGrasp&) { return false; }, &dropped);
  EXPECT_TRUE(none.grasps.empty());
  EXPECT_EQ(none.stats.candidates, 400);
  EXPECT_GT(dropped, touching_top);
}

// The same 4 cm cube asking for more grasps than its first round gives: further rounds run (each
// 4x the total) until there are enough or the limit is reached, and every round's grasps are kept,
// the first round's first and unchanged, later ones with the candidate indices of their rounds.
TEST(ScanFlow, EscalatingPlanKeepsEveryRoundsGraspsWhileFewerThanTheMinimum) {
  const HandModel jaw = HandModel::load("parallel_jaw");
  const TriangleMesh cube = makeBoxMesh(Eigen::Vector3d(0.02, 0.02, 0.02));
  PlannerOptions po;
  po.num_candidates = 20;
  po.seed = 1;
  po.threads = 1;
  po.check_collision = false;
  po.max_grasps = 0;
  const PlanResult first = planGrasps(cube, jaw, po);
  const int n_first = static_cast<int>(first.grasps.size());
  ASSERT_GT(n_first, 0);
  const PlanResult r = escalatingPlan(cube, jaw, po, 320, {}, nullptr, n_first + 1);
  // 20, then what the first round's yield needs for one more grasp, 1.5 times over, but at least
  // a quarter of the total: 5 (on this cube most candidates hold, so one round is enough).
  const int second = std::max(20 / 4, static_cast<int>(std::ceil(1.5 * 20 / n_first)));
  EXPECT_EQ(r.stats.candidates, 20 + second);
  EXPECT_EQ(r.outcomes.size(), static_cast<std::size_t>(20 + second));
  ASSERT_GT(static_cast<int>(r.grasps.size()), n_first);
  for (int i = 0; i < n_first; ++i) EXPECT_EQ(r.grasps[i].candidate, first.grasps[i].candidate);
  std::set<int> seen;
  for (std::size_t i = 0; i < r.grasps.size(); ++i) {
    const int c = r.grasps[i].candidate;
    EXPECT_TRUE(seen.insert(c).second) << "candidate " << c << " twice";
    EXPECT_EQ(r.outcomes[c], CandidateOutcome::Accepted) << "candidate " << c;
    if (static_cast<int>(i) >= n_first) {
      EXPECT_GE(c, 20);
    }
  }
  int accepted = 0;
  for (CandidateOutcome o : r.outcomes) accepted += o == CandidateOutcome::Accepted;
  EXPECT_EQ(accepted, static_cast<int>(r.grasps.size()));
  // A minimum no round can reach: every round runs, up to the limit.
  EXPECT_EQ(escalatingPlan(cube, jaw, po, 320, {}, nullptr, 1000).stats.candidates, 320);
}

namespace raygrasp {
namespace {

// A 40 x 30 pixel object window at pixel (300, 200) of a 640 x 480 scan, 0.8 m from a sensor at
// the origin looking down +z (identity orientation), pinhole fx = fy = 500, principal point
// (320, 240); the window's left half holds the object's points, the right half is NaN.
struct SilhouetteCase {
  PointCloud scan;
  SegmentedObject object;
  CameraIntrinsics camera;
  SilhouetteCase() {
    camera.fx = camera.fy = 500;
    camera.cx = 320;
    camera.cy = 240;
    scan.width = 640;
    scan.height = 480;
    scan.points.assign(640 * 480, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    object.window_u0 = 300;
    object.window_v0 = 200;
    object.cloud.width = 40;
    object.cloud.height = 30;
    object.cloud.points.assign(40 * 30, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    for (int v = 0; v < 30; ++v)
      for (int u = 0; u < 20; ++u) object.cloud.points[v * 40 + u] = pixelPoint(300 + u, 200 + v, 0.8).cast<float>();
  }
  // The point at depth z (m) that projects onto pixel (u, v).
  Eigen::Vector3d pixelPoint(double u, double v, double z) const {
    return {(u - camera.cx) * z / camera.fx, (v - camera.cy) * z / camera.fy, z};
  }
};

}  // namespace

TEST(ScanFlow, OnSeenSilhouetteIsTheObjectsPixelsGrownByTheToleranceAtThePointsDepth) {
  const SilhouetteCase c;
  // Inside the object's pixels, at any depth behind them (the unseen back projects there).
  EXPECT_TRUE(onSeenSilhouette(c.pixelPoint(310, 215, 0.8), c.object, c.scan, c.camera, true, 0.0));
  EXPECT_TRUE(onSeenSilhouette(c.pixelPoint(310, 215, 0.9), c.object, c.scan, c.camera, true, 0.0));
  // The window's NaN half (another thing's pixels) is outside; 5 px right of the last object
  // column (u = 319) at 0.8 m is 8 mm: a 10 mm tolerance reaches it, a 5 mm one does not.
  EXPECT_FALSE(onSeenSilhouette(c.pixelPoint(330, 215, 0.8), c.object, c.scan, c.camera, true, 0.0));
  EXPECT_FALSE(onSeenSilhouette(c.pixelPoint(324, 215, 0.8), c.object, c.scan, c.camera, true, 0.005));
  EXPECT_TRUE(onSeenSilhouette(c.pixelPoint(324, 215, 0.8), c.object, c.scan, c.camera, true, 0.010));
  // Far outside the window, and behind the sensor.
  EXPECT_FALSE(onSeenSilhouette(c.pixelPoint(100, 100, 0.8), c.object, c.scan, c.camera, true, 0.01));
  EXPECT_FALSE(onSeenSilhouette(Eigen::Vector3d(0, 0, -0.5), c.object, c.scan, c.camera, true, 0.01));
  // Without an image there is nothing to test.
  EXPECT_TRUE(onSeenSilhouette(c.pixelPoint(100, 100, 0.8), c.object, c.scan, c.camera, false, 0.01));
  PointCloud unorganized = c.scan;
  unorganized.width = static_cast<int>(unorganized.points.size());
  unorganized.height = 1;
  EXPECT_TRUE(onSeenSilhouette(c.pixelPoint(100, 100, 0.8), c.object, unorganized, c.camera, true, 0.01));
}

TEST(ScanFlow, OnSeenSilhouetteFollowsTheSensorPose) {
  // The same scene with the sensor moved to (1, 2, 3) and turned 90 degrees about its z axis: a
  // point given in the scan frame is tested in the sensor frame.
  SilhouetteCase c;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  c.scan.sensor_origin = Eigen::Vector3d(1, 2, 3);
  c.scan.sensor_orientation = q;
  auto to_scan = [&](const Eigen::Vector3d& p_S) { return Eigen::Vector3d(q * p_S + c.scan.sensor_origin); };
  EXPECT_TRUE(onSeenSilhouette(to_scan(c.pixelPoint(310, 215, 0.8)), c.object, c.scan, c.camera, true, 0.0));
  EXPECT_FALSE(onSeenSilhouette(c.pixelPoint(310, 215, 0.8), c.object, c.scan, c.camera, true, 0.0));
  EXPECT_FALSE(onSeenSilhouette(to_scan(c.pixelPoint(330, 215, 0.8)), c.object, c.scan, c.camera, true, 0.0));
}

}  // namespace raygrasp

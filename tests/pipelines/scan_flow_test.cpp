// The scan flow's per-object planning rules (scan_flow.hpp): the planning shell a hand gets
// around its object's model, and the escalating plan's rounds.
#include "raygrasp/pipelines/scan_flow.hpp"

#include <gtest/gtest.h>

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

// Ranking by seen contacts: the key is the planner's key times weight^(completed contacts), worked
// out by hand for a few grasps; weight 1 keeps the planner's order, 0 puts every grasp with a
// completed contact last.
#include "raygrasp/grasping/grasp_ranking.hpp"

#include <gtest/gtest.h>

#include "raygrasp/geometry/error.hpp"

using namespace raygrasp;

namespace {
PlannedGrasp jaw(int id, double margin, bool c0, bool c1) {
  PlannedGrasp g;
  g.candidate = id;
  g.contacts.resize(2);
  g.contacts[0].completed = c0;
  g.contacts[1].completed = c1;
  g.antipodal_margin_rad = margin;
  return g;
}
PlannedGrasp hand4(int id, double q, int completed) {
  PlannedGrasp g;
  g.candidate = id;
  g.contacts.resize(4);
  for (int i = 0; i < completed; ++i) g.contacts[i].completed = true;
  g.quality.value = q;
  return g;
}
std::vector<int> ids(const std::vector<PlannedGrasp>& gs) {
  std::vector<int> out;
  for (const auto& g : gs) out.push_back(g.candidate);
  return out;
}
}  // namespace

TEST(GraspRanking, KeyIsThePlannersKeyTimesWeightPerCompletedContact) {
  EXPECT_DOUBLE_EQ(seenWeightedScore(jaw(0, 0.3, true, true), 0.5), 0.075);
  EXPECT_DOUBLE_EQ(seenWeightedScore(jaw(0, 0.3, false, true), 0.5), 0.15);
  EXPECT_DOUBLE_EQ(seenWeightedScore(jaw(0, 0.3, false, false), 0.5), 0.3);
  EXPECT_DOUBLE_EQ(seenWeightedScore(hand4(0, 0.08, 3), 0.5), 0.01);
  EXPECT_DOUBLE_EQ(seenWeightedScore(hand4(0, 0.08, 0), 0.0), 0.08);
}

TEST(GraspRanking, SeenContactsRiseAndTheListIsCut) {
  // Planner order (by margin): 0.40 (both completed), 0.30 (one), 0.12 (none), 0.10 (one).
  std::vector<PlannedGrasp> gs = {jaw(0, 0.40, true, true), jaw(1, 0.30, true, false), jaw(2, 0.12, false, false),
                                  jaw(3, 0.10, false, true)};
  std::vector<PlannedGrasp> w1 = gs;
  rankBySeenContacts(&w1, 1.0, 0);
  EXPECT_EQ(ids(w1), (std::vector<int>{0, 1, 2, 3}));
  std::vector<PlannedGrasp> half = gs;  // keys 0.10, 0.15, 0.12, 0.05
  rankBySeenContacts(&half, 0.5, 0);
  EXPECT_EQ(ids(half), (std::vector<int>{1, 2, 0, 3}));
  std::vector<PlannedGrasp> zero = gs;  // keys 0, 0, 0.12, 0: the seen pair first, then planner order
  rankBySeenContacts(&zero, 0.0, 3);
  EXPECT_EQ(ids(zero), (std::vector<int>{2, 0, 1}));
}

TEST(GraspRanking, WeightOutsideZeroOneIsRefused) {
  std::vector<PlannedGrasp> gs = {jaw(0, 0.1, false, false)};
  EXPECT_THROW(rankBySeenContacts(&gs, 1.5, 0), InputError);
  EXPECT_THROW(rankBySeenContacts(&gs, -0.1, 0), InputError);
}

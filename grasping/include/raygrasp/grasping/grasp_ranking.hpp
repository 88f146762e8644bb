#pragma once
// Ranking of planned grasps by how much of them rests on measured surface (issue 16): a contact on
// completed (hypothesised, unseen) surface counts for less, because the surface it presses on may
// not be where the completion put it.

#include <vector>

#include "raygrasp/grasping/planner.hpp"

namespace raygrasp {

/// The ranking key of a planned grasp: the planner's own key (the quality value; the antipodal
/// margin for two fingers, whose point-contact quality is 0) times
/// completed_contact_weight ^ (number of contacts on completed surface).
double seenWeightedScore(const PlannedGrasp& grasp, double completed_contact_weight);

/// Sorts `grasps` by seenWeightedScore, best first (stable: equal keys keep the planner's order),
/// and keeps the first `max_grasps` (<= 0: all). A weight of 1 keeps the planner's order; 0 puts
/// every grasp with a contact on completed surface after every grasp without one. InputError when
/// the weight is outside [0, 1].
void rankBySeenContacts(std::vector<PlannedGrasp>* grasps, double completed_contact_weight, int max_grasps);

}  // namespace raygrasp

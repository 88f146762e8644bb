// Seen-surface-weighted ranking of planned grasps (grasp_ranking.hpp).
#include "raygrasp/grasping/grasp_ranking.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

double seenWeightedScore(const PlannedGrasp& g, double w) {
  const double key = g.contacts.size() == 2 ? g.antipodal_margin_rad : g.quality.value;
  int completed = 0;
  for (const PlannedContact& c : g.contacts) completed += c.completed ? 1 : 0;
  // A negative key (never for accepted grasps) would rise when weighted: leave it as it is.
  return key > 0 ? key * std::pow(w, completed) : key;
}

void rankBySeenContacts(std::vector<PlannedGrasp>* grasps, double w, int max_grasps) {
  if (!(w >= 0 && w <= 1)) throw InputError("completed contact weight must be in [0, 1], found " + std::to_string(w));
  std::vector<std::pair<double, std::size_t>> keys;
  keys.reserve(grasps->size());
  for (std::size_t i = 0; i < grasps->size(); ++i) keys.emplace_back(seenWeightedScore((*grasps)[i], w), i);
  std::stable_sort(keys.begin(), keys.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<PlannedGrasp> out;
  const std::size_t keep = max_grasps > 0 ? std::min<std::size_t>(keys.size(), max_grasps) : keys.size();
  out.reserve(keep);
  for (std::size_t j = 0; j < keep; ++j) out.push_back(std::move((*grasps)[keys[j].second]));
  grasps->swap(out);
}

}  // namespace raygrasp

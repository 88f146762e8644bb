// Seen-surface-weighted ranking of planned grasps (grasp_ranking.hpp).
#include "raygrasp/grasping/grasp_ranking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/grasping/robust_contact.hpp"

namespace raygrasp {

double contactNormalVariation(const RayCaster& model, const PlannedContact& contact, double radius_m, int rays) {
  if (!(radius_m > 0)) return 0.0;
  RobustnessOptions o;
  o.radius_m = radius_m;
  o.height_m = radius_m;
  o.rays = rays;
  o.footprint_plane = true;
  o.validate();
  const Eigen::Vector3d n = contact.contact.normal.normalized();
  const RobustnessProbe probe = probeRobustness(model, contact.contact.position, n, o);
  if (probe.footprint_hits < 3) return M_PI / 2;
  const Eigen::Vector3d& m = probe.footprint_normal_W;
  const double tilt = std::acos(std::clamp(m.dot(n), -1.0, 1.0));
  // The footprint plane passes through the contact: its hits' distances from it, as the probe
  // measured them, are in max_deviation_m only when every ray hit the sheet; re-measure from
  // the hits alone.
  const Eigen::Vector3d helper = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = n.cross(helper).normalized(), e2 = n.cross(e1);
  double farthest = 0.0;
  for (int k = 0; k < rays; ++k) {
    const double a = 2.0 * M_PI * k / rays;
    const Eigen::Vector3d dir = std::cos(a) * e1 + std::sin(a) * e2;
    RayHit hit;
    if (!model.firstHit(contact.contact.position + radius_m * n + radius_m * dir, -n, &hit, 0.0, 2 * radius_m))
      continue;
    if (std::abs(hit.t - radius_m) >= radius_m) continue;  // another sheet
    farthest = std::max(farthest, std::abs(m.dot(hit.point - contact.contact.position)));
  }
  return std::max(tilt, std::atan(farthest / radius_m));
}

double robustAntipodalMargin(const RayCaster& model, const PlannedGrasp& g, double radius_m) {
  if (g.contacts.size() != 2 || !(radius_m > 0)) return g.antipodal_margin_rad;
  const Eigen::Vector3d d = g.contacts[1].contact.position - g.contacts[0].contact.position;
  if (!(d.norm() > 0)) return g.antipodal_margin_rad;
  // The closing line points into the object at contact 0 and out of it at contact 1: it must lie
  // in contact 0's cone about its inward normal and, reversed, in contact 1's.
  const Eigen::Vector3d into[2] = {d.normalized(), -d.normalized()};
  double worst = 0.0;
  for (int i = 0; i < 2; ++i) {
    const Contact& c = g.contacts[i].contact;
    const double angle = std::acos(std::clamp(into[i].dot(-c.normal.normalized()), -1.0, 1.0));
    worst = std::max(worst, angle + contactNormalVariation(model, g.contacts[i], radius_m));
  }
  return std::atan(g.friction) - worst;
}

namespace {

// The angles between the closing line at contact i of a two-finger grasp and the inward
// contact and measured normals; false when there is no such line or measurement.
bool closingAngles(const PlannedGrasp& g, int i, const MeasuredNormal& m, double* contact_rad, double* measured_rad) {
  if (g.contacts.size() != 2 || i < 0 || i > 1 || !m.valid) return false;
  const Eigen::Vector3d d = g.contacts[1].contact.position - g.contacts[0].contact.position;
  if (!(d.norm() > 0)) return false;
  // As robustAntipodalMargin: the closing line points into the object at contact 0 and out of it
  // at contact 1.
  const Eigen::Vector3d into = (i == 0 ? 1.0 : -1.0) * d.normalized();
  const auto angle = [&](const Eigen::Vector3d& n) {
    return std::acos(std::clamp(into.dot(-n.normalized()), -1.0, 1.0));
  };
  *contact_rad = angle(g.contacts[i].contact.normal);
  *measured_rad = angle(m.normal);
  return true;
}

}  // namespace

bool normalSupportsClosing(const PlannedGrasp& g, int i, const MeasuredNormal& m) {
  double contact = 0, measured = 0;
  if (!closingAngles(g, i, m, &contact, &measured)) return false;
  const double cone = std::atan(g.friction);
  return contact < cone && measured + m.uncertainty_rad < cone;
}

bool normalContradictsClosing(const PlannedGrasp& g, int i, const MeasuredNormal& m) {
  double contact = 0, measured = 0;
  if (!closingAngles(g, i, m, &contact, &measured)) return false;
  const double cone = std::atan(g.friction);
  return contact >= cone || measured >= cone;
}

RankingFlags rankingFlags(const PlannedGrasp& g, const RankingOptions& o) {
  const bool check = o.measured_normal && g.contacts.size() == 2;
  RankingFlags f;
  for (std::size_t i = 0; i < g.contacts.size(); ++i) {
    const PlannedContact& c = g.contacts[i];
    const bool bridging = c.triangle >= 0 && static_cast<std::size_t>(c.triangle) < o.bridging_triangles.size() &&
                          o.bridging_triangles[c.triangle] != 0;
    bool poorly_seen = false;
    if (check) {
      const MeasuredNormal m = o.measured_normal(c);
      const int k = static_cast<int>(i);
      const bool contradicted = normalContradictsClosing(g, k, m);
      f.contradicted += contradicted ? 1 : 0;
      poorly_seen = !c.completed && (m.grazing || (!contradicted && !normalSupportsClosing(g, k, m)));
    }
    f.unsupported += bridging || poorly_seen ? 1 : 0;
    f.occluded += o.occluded && c.completed && o.occluded(c) ? 1 : 0;
    if (o.support_gap) f.support_gap_m = std::max(f.support_gap_m, o.support_gap(c));
  }
  if (o.support_gap && o.support_gap_unit_m > 0) {
    // Capped: a contact with no point anywhere (an infinite gap) ranks with the farthest.
    constexpr double kMaxUnits = 1e6;
    f.support_gap_units = static_cast<int>(std::floor(std::min(f.support_gap_m / o.support_gap_unit_m, kMaxUnits)));
  }
  return f;
}

int unsupportedContacts(const PlannedGrasp& g, const RankingOptions& o) { return rankingFlags(g, o).unsupported; }

int contradictedNormals(const PlannedGrasp& g, const RankingOptions& o) { return rankingFlags(g, o).contradicted; }

int occludedContacts(const PlannedGrasp& g, const RankingOptions& o) { return rankingFlags(g, o).occluded; }

double seenWeightedScore(const PlannedGrasp& g, double w) {
  const double key = g.contacts.size() == 2 ? g.antipodal_margin_rad : g.quality.value;
  int completed = 0;
  for (const PlannedContact& c : g.contacts) completed += c.completed ? 1 : 0;
  const double factor = std::pow(w, completed);
  if (key >= 0) return key * factor;
  return factor > 0 ? key / factor : -std::numeric_limits<double>::infinity();
}

void rankGrasps(std::vector<PlannedGrasp>* grasps, const RankingOptions& o, std::vector<RankingFlags>* kept_flags) {
  const double w = o.completed_contact_weight;
  if (!(w >= 0 && w <= 1)) throw InputError("completed contact weight must be in [0, 1], found " + std::to_string(w));
  if (!(o.patch_radius_m >= 0))
    throw InputError("patch radius must be >= 0 m, found " + std::to_string(o.patch_radius_m));
  if (o.support_gap && !(o.support_gap_unit_m > 0))
    throw InputError("support gap unit must be > 0 m, found " + std::to_string(o.support_gap_unit_m));
  struct Key {
    RankingFlags flags;
    double score;
    std::size_t index;
  };
  std::vector<Key> keys;
  keys.reserve(grasps->size());
  for (std::size_t i = 0; i < grasps->size(); ++i) {
    const PlannedGrasp& g = (*grasps)[i];
    double score = seenWeightedScore(g, w);
    if (o.model && o.patch_radius_m > 0 && g.contacts.size() == 2) {
      PlannedGrasp robust = g;
      robust.antipodal_margin_rad = robustAntipodalMargin(*o.model, g, o.patch_radius_m);
      score = seenWeightedScore(robust, w);
    }
    keys.push_back({rankingFlags(g, o), score, i});
  }
  std::stable_sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    if (a.flags.contradicted != b.flags.contradicted) return a.flags.contradicted < b.flags.contradicted;
    if (a.flags.occluded != b.flags.occluded) return a.flags.occluded < b.flags.occluded;
    if (a.flags.unsupported != b.flags.unsupported) return a.flags.unsupported < b.flags.unsupported;
    if (a.flags.support_gap_units != b.flags.support_gap_units)
      return a.flags.support_gap_units < b.flags.support_gap_units;
    return a.score > b.score;
  });
  std::vector<PlannedGrasp> out;
  const std::size_t keep = o.max_grasps > 0 ? std::min<std::size_t>(keys.size(), o.max_grasps) : keys.size();
  out.reserve(keep);
  for (std::size_t j = 0; j < keep; ++j) out.push_back(std::move((*grasps)[keys[j].index]));
  grasps->swap(out);
  if (kept_flags) {
    kept_flags->clear();
    for (std::size_t j = 0; j < keep; ++j) kept_flags->push_back(keys[j].flags);
  }
}

void rankBySeenContacts(std::vector<PlannedGrasp>* grasps, double w, int max_grasps, const RayCaster* model,
                        double patch_radius_m) {
  RankingOptions o;
  o.completed_contact_weight = w;
  o.max_grasps = max_grasps;
  o.model = model;
  o.patch_radius_m = patch_radius_m;
  rankGrasps(grasps, o);
}

}  // namespace raygrasp

// Ranking by seen contacts: the key is the planner's key times weight^(completed contacts), worked
// out by hand for a few grasps; weight 1 keeps the planner's order, 0 puts every grasp with a
// completed contact last. The robust margin's normal variation against surfaces whose normals
// are known in closed form: a plane (0), a roof of slope theta seen from its ridge (theta), a
// sphere (atan of its sagitta over the radius).
#include "raygrasp/grasping/grasp_ranking.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"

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
// A square sheet of side 2 * half at height z (normal +z), split into a fine grid so that no
// triangle edge happens to sit under the contact.
TriangleMesh sheet(double half, double z) {
  TriangleMesh m;
  const int n = 8;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) m.vertices.emplace_back(-half + 2 * half * i / n, -half + 2 * half * j / n, z);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + n + 1;
      m.triangles.push_back({a, b, b + 1});
      m.triangles.push_back({a, b + 1, a + 1});
    }
  return m;
}
// A roof along y with its ridge at z = 0, each side sloping down at `slope` rad (outward normals up
// and to the side), 2 * half wide.
TriangleMesh roof(double half, double slope) {
  TriangleMesh m;
  const double drop = half * std::tan(slope);
  m.vertices = {{-half, -half, -drop}, {0, -half, 0}, {half, -half, -drop},
                {-half, half, -drop},  {0, half, 0},  {half, half, -drop}};
  m.triangles = {{0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}};
  return m;
}
PlannedContact at(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  PlannedContact c;
  c.contact.position = p;
  c.contact.normal = n.normalized();
  return c;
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

TEST(GraspRanking, NegativeKeysFallFurtherPerCompletedContact) {
  EXPECT_DOUBLE_EQ(seenWeightedScore(jaw(0, -0.1, false, true), 0.5), -0.2);
  EXPECT_DOUBLE_EQ(seenWeightedScore(jaw(0, -0.1, false, false), 0.5), -0.1);
  EXPECT_EQ(seenWeightedScore(jaw(0, -0.1, true, false), 0.0), -std::numeric_limits<double>::infinity());
}

TEST(GraspRanking, NormalVariationIsZeroOnAPlane) {
  const RayCaster box(makeBoxMesh(Eigen::Vector3d(0.05, 0.05, 0.05)));
  EXPECT_NEAR(contactNormalVariation(box, at({0.001, 0.002, 0.05}, Eigen::Vector3d::UnitZ()), 0.005), 0.0, 1e-9);
  // Radius 0: the contact's own normal is trusted.
  EXPECT_EQ(contactNormalVariation(box, at({0, 0, 0.05}, Eigen::Vector3d::UnitZ()), 0.0), 0.0);
}

TEST(GraspRanking, NormalVariationOnARidgeIsTheSlope) {
  // On the ridge with the mean (vertical) normal, the pad's circle spans both sides: the farthest
  // hit lies r tan(slope) below the horizontal plane through the contact, the true normals are
  // +-slope off the vertical.
  for (double slope : {0.2, 0.5}) {
    const RayCaster ridge(roof(0.05, slope));
    EXPECT_NEAR(contactNormalVariation(ridge, at({0, 0.001, 0}, Eigen::Vector3d::UnitZ()), 0.005), slope, 1e-6)
        << slope;
  }
}

TEST(GraspRanking, NormalVariationOnASphereIsItsSagittaOverTheRadius) {
  const double R = 0.03, r = 0.005;
  const RayCaster ball(subdivideMidpoint(makeIcosphereMesh(R, 5)));
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 0.93).normalized();
  const double expected = std::atan((R - std::sqrt(R * R - r * r)) / r);  // ~4.8 deg
  EXPECT_NEAR(contactNormalVariation(ball, at(R * n, n), r), expected, 0.01);
}

TEST(GraspRanking, NormalVariationWithoutASheetAroundIsARightAngle) {
  // On a 2 mm cube every ray of the 5 mm circle misses: no footprint plane to trust the normal by.
  const RayCaster tiny(makeBoxMesh(Eigen::Vector3d(0.001, 0.001, 0.001)));
  EXPECT_DOUBLE_EQ(contactNormalVariation(tiny, at({0, 0, 0.001}, Eigen::Vector3d::UnitZ()), 0.005), M_PI / 2);
}

TEST(GraspRanking, RobustMarginShrinksTheConeByTheVariation) {
  // A slab: a sheet on top (z = 0.02, normal up), a ridge below it (the roof turned over, normal
  // down at its ridge). The closing line is vertical: the planner's margin is atan(mu) at both
  // contacts; the ridge's variation takes its slope off.
  const double slope = 0.3, mu = 0.5;
  TriangleMesh m = sheet(0.05, 0.02);
  TriangleMesh under = roof(0.05, slope);
  const int base = static_cast<int>(m.vertices.size());
  for (auto v : under.vertices) m.vertices.emplace_back(v.x(), v.y(), -v.z());  // ridge at z = 0, pointing down
  for (auto t : under.triangles) m.triangles.push_back({base + t[0], base + t[2], base + t[1]});
  const RayCaster slab(m);
  PlannedGrasp g;
  g.friction = mu;
  g.contacts = {at({0, 0.001, 0.02}, Eigen::Vector3d::UnitZ()), at({0, 0.001, 0}, -Eigen::Vector3d::UnitZ())};
  g.antipodal_margin_rad = std::atan(mu);
  EXPECT_NEAR(robustAntipodalMargin(slab, g, 0.005), std::atan(mu) - slope, 1e-6);
  EXPECT_DOUBLE_EQ(robustAntipodalMargin(slab, g, 0.0), std::atan(mu));

  // Ranked with the model, a flat pair with a smaller planner margin beats the ridge pair.
  PlannedGrasp flat = g;
  flat.candidate = 1;
  flat.contacts = {at({0.03, 0.001, 0.02}, Eigen::Vector3d::UnitZ()),
                   at({0.03, 0.001, 0.02 - 0.01}, -Eigen::Vector3d::UnitZ())};
  g.candidate = 0;
  // The flat pair's lower contact on a sheet of its own at z = 0.01 under x = 0.03.
  TriangleMesh both = m;
  TriangleMesh low = sheet(0.004, 0.0);
  const int b2 = static_cast<int>(both.vertices.size());
  for (auto v : low.vertices) both.vertices.emplace_back(v.x() + 0.03, v.y(), 0.01);
  for (auto t : low.triangles) both.triangles.push_back({b2 + t[0], b2 + t[2], b2 + t[1]});
  const RayCaster model(both);
  flat.antipodal_margin_rad = std::atan(mu) - 0.1;
  flat.contacts[1].contact.position.z() = 0.01;
  std::vector<PlannedGrasp> gs = {g, flat};
  std::vector<PlannedGrasp> plain = gs;
  rankBySeenContacts(&plain, 0.5, 0);
  EXPECT_EQ(ids(plain), (std::vector<int>{0, 1}));
  rankBySeenContacts(&gs, 0.5, 0, &model, 0.003);
  EXPECT_EQ(ids(gs), (std::vector<int>{1, 0}));
  EXPECT_THROW(rankBySeenContacts(&gs, 0.5, 0, &model, -0.001), InputError);
}

TEST(GraspRanking, ContactsOnBridgingTrianglesRankLastWhateverTheKey) {
  // Triangles 0-3; 2 and 3 bridge unseen space. Keys (weight 0.5): 0.40 * 0.25 = 0.10 with both
  // contacts on bridging triangles, 0.30 * 0.5 = 0.15 with one, 0.05 on seen triangles only.
  auto on = [](int id, double margin, int t0, int t1, bool c0, bool c1) {
    PlannedGrasp g = jaw(id, margin, c0, c1);
    g.contacts[0].triangle = t0;
    g.contacts[1].triangle = t1;
    return g;
  };
  std::vector<PlannedGrasp> gs = {on(0, 0.40, 2, 3, true, true), on(1, 0.30, 0, 2, false, true),
                                  on(2, 0.05, 0, 1, false, false), on(3, 0.20, 1, -1, false, false)};
  RankingOptions o;
  o.completed_contact_weight = 0.5;
  o.bridging_triangles = {0, 0, 1, 1};
  std::vector<PlannedGrasp> tiers = gs;
  rankGrasps(&tiers, o);
  EXPECT_EQ(ids(tiers), (std::vector<int>{3, 2, 1, 0}));  // a contact without a triangle bridges nothing
  o.bridging_triangles.clear();                           // without flags: by key, 0.20, 0.15, 0.10, 0.05
  rankGrasps(&gs, o);
  EXPECT_EQ(ids(gs), (std::vector<int>{3, 1, 0, 2}));
}

namespace {
// A jaw closing along +x between (0,0,0) and (0.05,0,0) on outward normals -x and +x (friction
// 0.5: cone half-angle atan(0.5) = 26.6 deg), contact 1's normal turned by `tilt1` about z.
PlannedGrasp closing(int id, double margin, double tilt1 = 0.0) {
  PlannedGrasp g = jaw(id, margin, false, false);
  g.friction = 0.5;
  g.contacts[0] = at({0, 0, 0}, -Eigen::Vector3d::UnitX());
  g.contacts[1] = at({0.05, 0, 0}, Eigen::Vector3d(std::cos(tilt1), std::sin(tilt1), 0));
  g.contacts[0].triangle = 0;
  g.contacts[1].triangle = 1;
  return g;
}
MeasuredNormal measured(const Eigen::Vector3d& n, double uncertainty, bool valid = true) {
  MeasuredNormal m;
  m.valid = valid;
  m.normal = n.normalized();
  m.uncertainty_rad = uncertainty;
  return m;
}
Eigen::Vector3d turned(double a) { return Eigen::Vector3d(std::cos(a), std::sin(a), 0); }
// Five jaw grasps in the planner's order by margin (0.40 down to 0.10); contact 1 of grasp k
// lies on triangle 10 + k, contact 0 on triangle 0.
std::vector<PlannedGrasp> fiveClosings() {
  std::vector<PlannedGrasp> gs = {closing(0, 0.40), closing(1, 0.30), closing(2, 0.20), closing(3, 0.15),
                                  closing(4, 0.10)};
  for (PlannedGrasp& g : gs) g.contacts[1].triangle = 10 + g.candidate;
  return gs;
}
// Weight 1 and a measured normal per contact: contact 0 (triangle 0) measured flat, contact 1 of
// grasp k as `contact1(k)` says.
RankingOptions measuredOptions(std::function<MeasuredNormal(int)> contact1) {
  RankingOptions o;
  o.completed_contact_weight = 1.0;
  o.measured_normal = [contact1](const PlannedContact& c) {
    return c.triangle == 0 ? measured(-turned(0), 0.0) : contact1(c.triangle - 10);
  };
  return o;
}

}  // namespace

TEST(GraspRanking, MeasuredNormalSupportsTheClosingLineInsideTheShrunkCone) {
  const double cone = std::atan(0.5), deg = M_PI / 180;
  const PlannedGrasp g = closing(0, cone);
  // Contact 1 (closing line -x out of it, normal +x): a measured normal 20 deg off with 5 deg of
  // tilt is inside the 26.6 deg cone, with 10 deg it is not.
  EXPECT_TRUE(normalSupportsClosing(g, 1, measured(turned(20 * deg), 5 * deg)));
  EXPECT_FALSE(normalSupportsClosing(g, 1, measured(turned(20 * deg), 10 * deg)));
  EXPECT_FALSE(normalSupportsClosing(g, 1, measured(turned(30 * deg), 0)));
  // Contact 0's inward direction is +x, its outward normal -x.
  EXPECT_TRUE(normalSupportsClosing(g, 0, measured(-turned(10 * deg), 0)));
  EXPECT_FALSE(normalSupportsClosing(g, 0, measured(turned(0), 0)));  // the wrong side
  // No measurement, or the model's own normal outside the cone: not supported.
  EXPECT_FALSE(normalSupportsClosing(g, 1, measured(turned(0), 0, false)));
  EXPECT_FALSE(normalSupportsClosing(closing(1, -0.1, 30 * deg), 1, measured(turned(0), 0)));
  // Not a two-finger grasp.
  EXPECT_FALSE(normalSupportsClosing(hand4(2, 0.1, 0), 0, measured(turned(0), 0)));
}

TEST(GraspRanking, MeasuredNormalContradictsTheClosingLineOutsideTheConeItself) {
  const double cone = std::atan(0.5), deg = M_PI / 180;
  const PlannedGrasp g = closing(0, cone);
  // Contact 1: a measured normal 20 deg off with 10 deg of tilt neither supports the line (20 +
  // 10 > 26.6) nor contradicts it (20 < 26.6); 30 deg off contradicts it whatever the tilt.
  EXPECT_FALSE(normalSupportsClosing(g, 1, measured(turned(20 * deg), 10 * deg)));
  EXPECT_FALSE(normalContradictsClosing(g, 1, measured(turned(20 * deg), 10 * deg)));
  EXPECT_FALSE(normalContradictsClosing(g, 1, measured(turned(20 * deg), 0)));
  EXPECT_TRUE(normalContradictsClosing(g, 1, measured(turned(30 * deg), 0)));
  EXPECT_TRUE(normalContradictsClosing(g, 1, measured(turned(30 * deg), 20 * deg)));
  // Contact 0's inward direction is +x: its outward normal -x, the wrong side +x.
  EXPECT_FALSE(normalContradictsClosing(g, 0, measured(-turned(10 * deg), 0)));
  EXPECT_TRUE(normalContradictsClosing(g, 0, measured(turned(0), 0)));
  // The model's own normal outside the cone: contradicted by a valid measurement.
  EXPECT_TRUE(normalContradictsClosing(closing(1, -0.1, 30 * deg), 1, measured(turned(0), 0)));
  // No measurement, or not a two-finger grasp: nothing to contradict.
  EXPECT_FALSE(normalContradictsClosing(g, 1, measured(turned(40 * deg), 0, false)));
  EXPECT_FALSE(normalContradictsClosing(hand4(2, 0.1, 0), 0, measured(turned(90 * deg), 0)));
}

TEST(GraspRanking, AnUnconfirmedNormalCountsAsUnsupportedOnSeenSurfaceNotAsContradicted) {
  // Planner order by margin: 0 (contact 1 seen, measured 40 deg off: contradicted), 1 (contact 1
  // seen, measured 20 deg off with 10 deg of tilt: unconfirmed), 2 (contact 1 completed,
  // measured likewise), 3 (contact 1 seen without points under the pad), 4 (measured flat).
  const double deg = M_PI / 180;
  std::vector<PlannedGrasp> gs = fiveClosings();
  gs[2].contacts[1].completed = true;
  RankingOptions o = measuredOptions([&](int k) {
    if (k == 0) return measured(turned(40 * deg), 0.0);
    if (k == 1 || k == 2) return measured(turned(20 * deg), 10 * deg);
    return measured(turned(0), 0.0, k != 3);
  });
  const std::vector<PlannedGrasp> planned = gs;
  const int contradicted[5] = {1, 0, 0, 0, 0}, unsupported[5] = {0, 1, 0, 1, 0};
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(contradictedNormals(planned[k], o), contradicted[k]) << k;
    EXPECT_EQ(unsupportedContacts(planned[k], o), unsupported[k]) << k;
  }
  rankGrasps(&gs, o);
  EXPECT_EQ(ids(gs), (std::vector<int>{2, 4, 1, 3, 0}));
}

TEST(GraspRanking, ContradictedNormalsRankLastAndPoorlySeenContactsLikeBridgingOnes) {
  // Planner order by margin: 0 (contact 1's measured normal 40 deg off: a crease under the pad),
  // 1 (contact 1 seen without points under its pad), 2 (contact 1 completed without points under
  // it), 3 (contact 1 seen at grazing incidence), 4 (both measured flat). Contact 0 lies on
  // triangle 0, measured flat; contact 1 of grasp k on triangle 10 + k.
  const double deg = M_PI / 180;
  std::vector<PlannedGrasp> gs = fiveClosings();
  gs[2].contacts[1].completed = true;
  RankingOptions o = measuredOptions([&](int k) {
    MeasuredNormal m = measured(turned(0), 0.0);
    if (k == 0) m = measured(turned(40 * deg), 0.0);
    if (k == 1 || k == 2) m.valid = false;
    if (k == 3) m.grazing = true;
    return m;
  });
  const std::vector<PlannedGrasp> planned = gs;
  EXPECT_EQ(contradictedNormals(planned[0], o), 1);
  EXPECT_EQ(unsupportedContacts(planned[0], o), 0);
  EXPECT_EQ(unsupportedContacts(planned[1], o), 1);  // seen, no points under the pad
  EXPECT_EQ(unsupportedContacts(planned[2], o), 0);  // completed: weighted as such, not here
  EXPECT_EQ(unsupportedContacts(planned[3], o), 1);  // seen at grazing incidence
  EXPECT_EQ(contradictedNormals(planned[4], o), 0);
  EXPECT_EQ(unsupportedContacts(planned[4], o), 0);
  rankGrasps(&gs, o);
  EXPECT_EQ(ids(gs), (std::vector<int>{2, 4, 1, 3, 0}));
  // A bridging triangle under grasp 4's contact 1 puts it with the poorly seen ones, after them
  // by its key.
  std::vector<PlannedGrasp> bridged = planned;
  o.bridging_triangles.assign(20, 0);
  o.bridging_triangles[14] = 1;
  rankGrasps(&bridged, o);
  EXPECT_EQ(ids(bridged), (std::vector<int>{2, 1, 3, 4, 0}));
  // Without the measurements the planner's order is kept (weight 1, no bridging).
  std::vector<PlannedGrasp> plain = planned;
  RankingOptions none;
  none.completed_contact_weight = 1.0;
  rankGrasps(&plain, none);
  EXPECT_EQ(ids(plain), (std::vector<int>{0, 1, 2, 3, 4}));
}

TEST(GraspRanking, OccludedContactsRankAfterContradictedNormalsAndBeforeUnsupportedOnes) {
  // Planner order by margin: 0 (contact 1 completed and occluded), 1 (contact 1 seen, its
  // triangle flagged occluded: only completed contacts count), 2 (contact 1 on a bridging
  // triangle), 3 (contact 1's measured normal contradicts the closing line), 4 (plain). Contact
  // 1 of grasp k lies on triangle 10 + k; weight 1.
  std::vector<PlannedGrasp> gs = fiveClosings();
  gs[0].contacts[1].completed = true;
  RankingOptions o;
  o.completed_contact_weight = 1.0;
  o.bridging_triangles.assign(20, 0);
  o.bridging_triangles[12] = 1;
  o.measured_normal = [&](const PlannedContact& c) {
    if (c.triangle == 13) return measured(turned(40 * M_PI / 180), 0.0);
    return measured(c.triangle == 0 ? -turned(0) : turned(0), 0.0);
  };
  o.occluded = [](const PlannedContact& c) { return c.triangle == 10 || c.triangle == 11; };
  const std::vector<PlannedGrasp> planned = gs;
  EXPECT_EQ(occludedContacts(planned[0], o), 1);
  EXPECT_EQ(occludedContacts(planned[1], o), 0);  // seen surface is never hidden surface
  for (int k = 2; k < 5; ++k) EXPECT_EQ(occludedContacts(planned[k], o), 0) << k;
  EXPECT_EQ(contradictedNormals(planned[3], o), 1);
  rankGrasps(&gs, o);
  EXPECT_EQ(ids(gs), (std::vector<int>{1, 4, 2, 0, 3}));
  // Without the test the occluded grasp keeps its place by its key.
  std::vector<PlannedGrasp> unchecked = planned;
  o.occluded = nullptr;
  EXPECT_EQ(occludedContacts(planned[0], o), 0);
  rankGrasps(&unchecked, o);
  EXPECT_EQ(ids(unchecked), (std::vector<int>{0, 1, 4, 2, 3}));
}

TEST(GraspRanking, SupportGapRanksInWholePadRadiiAfterUnsupportedContacts) {
  // Planner order by margin: 0.40 .. 0.10. Contact 1 of grasp k (triangle 10 + k) lies these
  // distances from the nearest seen or mirrored point; contact 0 (triangle 0) 1 mm. With a 5 mm
  // unit: grasp 0 two units, 3 one, the others none (4.9 mm is less than one unit).
  std::vector<PlannedGrasp> gs = fiveClosings();
  const double gap[5] = {0.012, 0.002, 0.0049, 0.006, 0.0};
  RankingOptions o;
  o.completed_contact_weight = 1.0;
  o.support_gap = [&](const PlannedContact& c) { return c.triangle == 0 ? 0.001 : gap[c.triangle - 10]; };
  o.support_gap_unit_m = 0.005;
  const std::vector<PlannedGrasp> planned = gs;
  const RankingFlags f0 = rankingFlags(planned[0], o), f4 = rankingFlags(planned[4], o);
  EXPECT_DOUBLE_EQ(f0.support_gap_m, 0.012);  // the worst contact's
  EXPECT_EQ(f0.support_gap_units, 2);
  EXPECT_DOUBLE_EQ(f4.support_gap_m, 0.001);
  EXPECT_EQ(f4.support_gap_units, 0);
  std::vector<RankingFlags> kept;
  rankGrasps(&gs, o, &kept);
  EXPECT_EQ(ids(gs), (std::vector<int>{1, 2, 4, 3, 0}));
  ASSERT_EQ(kept.size(), 5u);
  EXPECT_EQ(kept[3].support_gap_units, 1);
  EXPECT_EQ(kept[4].support_gap_units, 2);
  // An unsupported contact (a bridging triangle) ranks before the gap: grasp 4 falls behind all.
  gs = planned;
  o.bridging_triangles.assign(20, 0);
  o.bridging_triangles[14] = 1;
  rankGrasps(&gs, o);
  EXPECT_EQ(ids(gs), (std::vector<int>{1, 2, 3, 0, 4}));
  // A contact with no point anywhere ranks with the farthest, after the finite gaps.
  gs = planned;
  o.bridging_triangles.clear();
  o.support_gap = [&](const PlannedContact& c) {
    return c.triangle == 11 ? std::numeric_limits<double>::infinity() : 0.001;
  };
  rankGrasps(&gs, o);
  EXPECT_EQ(ids(gs), (std::vector<int>{0, 2, 3, 4, 1}));
  // Without the gap, the planner's order; a gap without a positive unit is refused.
  gs = planned;
  o.support_gap = nullptr;
  rankGrasps(&gs, o);
  EXPECT_EQ(ids(gs), (std::vector<int>{0, 1, 2, 3, 4}));
  o.support_gap = [](const PlannedContact&) { return 0.0; };
  o.support_gap_unit_m = 0.0;
  EXPECT_THROW(rankGrasps(&gs, o), InputError);
}

TEST(GraspRanking, MoreContradictedContactsRankAfterFewerWhateverTheLaterKeys) {
  // Planner order by margin: 0 (both contacts' measured normals contradict the closing line:
  // contact 0 on triangle 5 measured facing the wrong way, contact 1 measured 40 deg off), 1
  // (contact 1 measured 40 deg off and on a bridging triangle: one contradicted, one
  // unsupported), 2 (measured flat). Contact 1 of grasp k lies on triangle 10 + k; weight 1.
  std::vector<PlannedGrasp> gs = {closing(0, 0.40), closing(1, 0.30), closing(2, 0.20)};
  for (PlannedGrasp& g : gs) g.contacts[1].triangle = 10 + g.candidate;
  gs[0].contacts[0].triangle = 5;
  RankingOptions o;
  o.completed_contact_weight = 1.0;
  o.bridging_triangles.assign(20, 0);
  o.bridging_triangles[11] = 1;
  o.measured_normal = [](const PlannedContact& c) {
    if (c.triangle == 5) return measured(turned(0), 0.0);
    if (c.triangle == 10 || c.triangle == 11) return measured(turned(40 * M_PI / 180), 0.0);
    return measured(c.triangle == 0 ? -turned(0) : turned(0), 0.0);
  };
  const std::vector<PlannedGrasp> planned = gs;
  const int contradicted[3] = {2, 1, 0}, unsupported[3] = {0, 1, 0};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(contradictedNormals(planned[k], o), contradicted[k]) << k;
    EXPECT_EQ(unsupportedContacts(planned[k], o), unsupported[k]) << k;
  }
  std::vector<RankingFlags> kept;
  rankGrasps(&gs, o, &kept);
  EXPECT_EQ(ids(gs), (std::vector<int>{2, 1, 0}));
  ASSERT_EQ(kept.size(), 3u);
  EXPECT_EQ(kept[2].contradicted, 2);
}

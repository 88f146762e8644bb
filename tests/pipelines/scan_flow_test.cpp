// The scan flow's per-object planning rules (scan_flow.hpp): the planning shell a hand gets
// around its object's model, the escalating plan's rounds, and the silhouette test of completed
// contacts.
#include "raygrasp/pipelines/scan_flow.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <utility>

#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

using namespace raygrasp;

// The figures of the hands' YAML files: the jaw's pads 8 mm, its stroke 80 mm; dlr4's largest
// spread, sampled from its kinematics, ~360 mm.
TEST(ScanFlow, PlanningShellIsThePadAroundASeenSurfaceAndTheOpenHandAroundACompletedModel) {
  const HandModel jaw = HandModel::load("parallel_jaw");
  EXPECT_NEAR(planningShell_m(jaw, false, 0.005), 0.008 + 0.005, 1e-12);
  EXPECT_NEAR(planningShell_m(jaw, true, 0.005), 0.5 * 0.08 + 0.008 + 0.005, 1e-12);
  const HandModel dlr4 = HandModel::load("dlr4");
  EXPECT_NEAR(planningShell_m(dlr4, false, 0.005), dlr4.padRadius_m() + 0.005, 1e-12);
  EXPECT_DOUBLE_EQ(planningShell_m(dlr4, true, 0.005), kMaxPlanningShell_m);  // ~180 mm + pad + cell, capped
}

// A 30 cm cube: wider than the jaw's 80 mm stroke every way, so no candidate becomes a grasp.
// Every round runs: 10, then 30 more (40), then 120 more (160), each candidate counted once in
// one bucket and one outcome.
// The support gap of a support prism's contacts is measured to its seen vertices, not to its
// projections onto the table (its premise); a symmetry completion's to its seen and mirrored points.
TEST(ScanFlow, SupportGapPointsAreMeasuredOrMirroredNotAPrismsProjections) {
  TriangleMesh partial;
  partial.vertices = {{0, 0, 0.05}, {0.01, 0, 0.05}, {0, 0.01, 0.05}};
  partial.triangles = {{0, 1, 2}};
  CompletionResult prism;
  prism.model = CompletionModel::SupportPrism;
  prism.completed = false;
  prism.points = partial.vertices;
  for (const auto& v : partial.vertices) prism.points.emplace_back(v.x(), v.y(), 0.0);
  prism.mesh = makeBoxMesh(Eigen::Vector3d(0.02, 0.02, 0.03));
  const std::vector<Eigen::Vector3d> seen = supportGapPoints(prism, partial);
  ASSERT_EQ(seen.size(), partial.vertices.size());
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], partial.vertices[i]);

  CompletionResult mirrored = prism;
  mirrored.model = CompletionModel::Stitched;
  mirrored.completed = true;
  EXPECT_EQ(supportGapPoints(mirrored, partial).size(), prism.points.size());
  mirrored.points.clear();
  EXPECT_EQ(supportGapPoints(mirrored, partial).size(), mirrored.mesh.vertices.size());
}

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
                s.approach + s.friction_cone + s.palm_collision + s.few_contacts + s.off_object,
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

namespace {
// A 4 cm cube, which fits the jaw, and a plan on it without collision checks that keeps all
// its grasps; `offTop`: a grasp none of whose contacts lies on the cube's top face (z = 20 mm).
const TriangleMesh& smallCube() {
  static const TriangleMesh cube = makeBoxMesh(Eigen::Vector3d(0.02, 0.02, 0.02));
  return cube;
}
PlannerOptions allGraspsOnTheCube(int candidates) {
  PlannerOptions po;
  po.num_candidates = candidates;
  po.seed = 1;
  po.threads = 1;
  po.check_collision = false;
  po.max_grasps = 0;
  return po;
}
bool offTop(const PlannedGrasp& g) {
  for (const PlannedContact& c : g.contacts)
    if (c.contact.position.z() > 0.02 - 1e-6) return false;
  return true;
}
}  // namespace

// The same 4 cm cube with a filter that refuses grasps touching its top face (z = 20 mm): each
// round's refused grasps are dropped before the round is judged, so a round left with none
// escalates, and the kept grasps are exactly the first round's others.
TEST(ScanFlow, EscalatingPlanDropsRefusedGraspsBeforeJudgingARound) {
  const HandModel jaw = HandModel::load("parallel_jaw");
  const TriangleMesh& cube = smallCube();
  const PlannerOptions po = allGraspsOnTheCube(50);
  const PlanResult all = planGrasps(cube, jaw, po);
  int touching_top = 0;
  for (const PlannedGrasp& g : all.grasps) touching_top += !offTop(g);
  ASSERT_GT(touching_top, 0);
  ASSERT_LT(touching_top, static_cast<int>(all.grasps.size()));
  int dropped = -1;
  const PlanResult r = escalatingPlan(cube, jaw, po, 400, offTop, &dropped);
  EXPECT_EQ(dropped, touching_top);
  EXPECT_EQ(r.grasps.size(), all.grasps.size() - touching_top);
  for (const PlannedGrasp& g : r.grasps) EXPECT_TRUE(offTop(g));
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
  const TriangleMesh& cube = smallCube();
  const PlannerOptions po = allGraspsOnTheCube(20);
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

// The same 4 cm cube with `counts` refusing grasps that touch its top face: they stay in the
// result (unlike `keep`'s refusals) but do not count towards the minimum, so the rounds go on
// while fewer than it are off the top, and the first round's grasps are all kept, in order.
TEST(ScanFlow, EscalatingPlanCountsOnlyTheGraspsCountsAccepts) {
  const HandModel jaw = HandModel::load("parallel_jaw");
  const TriangleMesh& cube = smallCube();
  const PlannerOptions po = allGraspsOnTheCube(20);
  const PlanResult first = planGrasps(cube, jaw, po);
  const int n_first = static_cast<int>(first.grasps.size());
  int off_top_first = 0;
  for (const PlannedGrasp& g : first.grasps) off_top_first += offTop(g);
  ASSERT_GT(n_first - off_top_first, 0);  // some touch the top
  ASSERT_GT(off_top_first, 0);
  // Asking for as many grasps as the first round gives in all: enough without `counts`.
  EXPECT_EQ(escalatingPlan(cube, jaw, po, 320, {}, nullptr, n_first).stats.candidates, 20);
  const PlanResult r = escalatingPlan(cube, jaw, po, 320, {}, nullptr, n_first, offTop);
  EXPECT_GT(r.stats.candidates, 20);
  ASSERT_GE(static_cast<int>(r.grasps.size()), n_first);
  for (int i = 0; i < n_first; ++i) EXPECT_EQ(r.grasps[i].candidate, first.grasps[i].candidate);
  int counted = 0;
  for (const PlannedGrasp& g : r.grasps) counted += offTop(g);
  EXPECT_TRUE(counted >= n_first || r.stats.candidates == 320) << counted << " off the top";
  // Counting none: every round runs, and every grasp is still returned.
  const PlanResult none = escalatingPlan(cube, jaw, po, 320, {}, nullptr, 1, [](const PlannedGrasp&) { return false; });
  EXPECT_EQ(none.stats.candidates, 320);
  int accepted = 0;
  for (CandidateOutcome o : none.outcomes) accepted += o == CandidateOutcome::Accepted;
  EXPECT_EQ(accepted, static_cast<int>(none.grasps.size()));
  EXPECT_GT(accepted, n_first);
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

namespace raygrasp {
namespace {

// SilhouetteCase's image with segment labels: the object (segment 0) holds its window's left half
// (u 300..319) at 0.8 m, an occluder (segment 1) the columns u 322..331 at 0.5 m (a 2 px band of
// missing depth between them), the table (-1) the columns u 340..359 at 0.6 m; rows 200..229.
struct OcclusionCase : SilhouetteCase {
  std::vector<int> labels;
  OcclusionCase() {
    labels.assign(scan.points.size(), -1);
    for (int v = 200; v < 230; ++v) {
      for (int u = 300; u < 320; ++u) set(u, v, 0.8, 0);
      for (int u = 322; u < 332; ++u) set(u, v, 0.5, 1);
      for (int u = 340; u < 360; ++u) set(u, v, 0.6, -1);
    }
  }
  void set(int u, int v, double z, int label) {
    scan.points[v * 640 + u] = pixelPoint(u, v, z).cast<float>();
    labels[v * 640 + u] = label;
  }
  bool hidden(double u, double v, double z, double window_m, double margin_m = 0.01) const {
    return hiddenByOtherSurface(pixelPoint(u, v, z), 0, labels, scan, camera, true, window_m, margin_m);
  }
};

}  // namespace

TEST(ScanFlow, HiddenByOtherSurfaceIsBehindAnotherSegmentsPixelsGrownByTheWindow) {
  const OcclusionCase c;
  // Behind the occluder's pixels, by more than the margin: hidden; in front of them, or within the
  // margin (0.5 m + 8 mm), not.
  EXPECT_TRUE(c.hidden(326, 215, 0.9, 0.0));
  EXPECT_FALSE(c.hidden(326, 215, 0.45, 0.0));
  EXPECT_FALSE(c.hidden(326, 215, 0.508, 0.0));
  EXPECT_TRUE(c.hidden(326, 215, 0.508, 0.0, 0.005));
  // The object's own pixels: its unseen back, never hidden, even with the occluder within the
  // window (u 319 to 322 is 3 px = 4.8 mm at 0.8 m).
  EXPECT_FALSE(c.hidden(319, 215, 1.0, 0.01));
  EXPECT_FALSE(c.hidden(310, 215, 1.0, 0.01));
  // The band of missing depth between them (u 321): 1 px from the occluder. 1 px at 0.8 m is
  // 1.6 mm: a window of 2 mm reaches it, none does not.
  EXPECT_FALSE(c.hidden(321, 215, 0.8, 0.0));
  EXPECT_TRUE(c.hidden(321, 215, 0.8, 0.002));
  // Behind the table's pixels (no segment): not hidden by another object.
  EXPECT_FALSE(c.hidden(350, 215, 0.9, 0.01));
  // Outside the image, behind the sensor, without a camera or with labels of another size.
  EXPECT_FALSE(hiddenByOtherSurface(Eigen::Vector3d(0, 0, -0.5), 0, c.labels, c.scan, c.camera, true, 0.01, 0.01));
  EXPECT_FALSE(hiddenByOtherSurface(c.pixelPoint(700, 215, 0.9), 0, c.labels, c.scan, c.camera, true, 0.01, 0.01));
  EXPECT_FALSE(hiddenByOtherSurface(c.pixelPoint(326, 215, 0.9), 0, c.labels, c.scan, c.camera, false, 0.0, 0.01));
  EXPECT_FALSE(hiddenByOtherSurface(c.pixelPoint(326, 215, 0.9), 0, {}, c.scan, c.camera, true, 0.0, 0.01));
  // Another object's own back is hidden by the object it is seen behind.
  EXPECT_TRUE(hiddenByOtherSurface(c.pixelPoint(310, 215, 0.9), 1, c.labels, c.scan, c.camera, true, 0.0, 0.01));
}

TEST(ScanFlow, HiddenByOtherSurfaceAgreesWithRayCastingOnASyntheticScanOfTwoBoxes) {
  // A small box in front of a taller one, both on z = 0, seen from 0.8 m at 20 deg elevation
  // along -x: the front box hides part of the rear box's front face and its far sides. Points
  // on the rear box's six faces are hidden (window 0) exactly where the ray from the sensor to
  // them passes through the front box more than the margin before them; points whose pixel
  // rays 1 px either way disagree (the front box's silhouette) are not compared.
  TriangleMesh front = makeBoxMesh({0.03, 0.03, 0.05}), rear = makeBoxMesh({0.05, 0.05, 0.08});
  for (auto& p : front.vertices) p += Eigen::Vector3d(0.12, 0.03, 0.05);
  for (auto& p : rear.vertices) p += Eigen::Vector3d(-0.08, -0.02, 0.08);
  TriangleMesh both = front;
  const int nf = static_cast<int>(front.triangles.size()), nv = static_cast<int>(front.vertices.size());
  for (const auto& p : rear.vertices) both.vertices.push_back(p);
  for (const auto& t : rear.triangles) both.triangles.push_back(t + Eigen::Vector3i::Constant(nv));
  SyntheticView view;
  view.azimuth_rad = 0.0;
  view.elevation_rad = 20 * M_PI / 180;
  view.distance_m = 0.8;
  std::vector<int> tri;
  const SyntheticScan s = renderSyntheticScan(both, view, {}, &tri);
  std::vector<int> labels(tri.size(), -1);
  for (std::size_t i = 0; i < tri.size(); ++i)
    if (tri[i] >= 0) labels[i] = tri[i] < nf ? 1 : 0;
  TriangleMesh front_S = front;
  for (auto& p : front_S.vertices) p = s.X_SO * p;
  const RayCaster caster(front_S);
  const CameraIntrinsics& cam = SyntheticScanOptions().camera;
  const double margin = 0.01;
  auto truth = [&](const Eigen::Vector3d& q_S, double du, double dv, bool* hidden) {
    double u, v;
    if (!cam.project(q_S, &u, &v)) return false;
    const Eigen::Vector3d d = cam.rayDirection(std::lround(u) + du, std::lround(v) + dv);
    RayHit hit;
    // The ray through the pixel meets the front box more than the margin (in depth) before q.
    *hidden = caster.firstHit(Eigen::Vector3d::Zero(), d, &hit) && hit.point.z() < q_S.z() - margin;
    return true;
  };
  int compared[2] = {0, 0};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < 3000; ++k) {
    // A point on a random face of the rear box.
    Eigen::Vector3d p(unit(rng), unit(rng), unit(rng));
    const int axis = k % 3;
    p[axis] = p[axis] < 0 ? -1.0 : 1.0;
    const Eigen::Vector3d q_O = Eigen::Vector3d(-0.08, -0.02, 0.08) + p.cwiseProduct(Eigen::Vector3d(0.05, 0.05, 0.08));
    const Eigen::Vector3d q_S = s.X_SO * q_O;
    bool t0 = false, agree = true;
    if (!truth(q_S, 0, 0, &t0)) continue;
    for (const auto& [du, dv] : {std::pair{-1.0, 0.0}, {1.0, 0.0}, {0.0, -1.0}, {0.0, 1.0}}) {
      bool t = false;
      agree = agree && truth(q_S, du, dv, &t) && t == t0;
    }
    if (!agree) continue;
    double u, v;
    ASSERT_TRUE(cam.project(q_S, &u, &v));
    // Hidden behind the front box, or on the rear box's pixels (its own unseen back, or seen).
    const bool own = labels[static_cast<std::size_t>(std::lround(v)) * 640 + std::lround(u)] == 0;
    EXPECT_EQ(hiddenByOtherSurface(q_S, 0, labels, s.cloud, cam, true, 0.0, margin), t0 && !own)
        << q_O.transpose() << " at (" << u << ", " << v << ")";
    ++compared[t0 && !own ? 1 : 0];
  }
  EXPECT_GT(compared[0], 100);
  EXPECT_GT(compared[1], 100);
}

}  // namespace raygrasp

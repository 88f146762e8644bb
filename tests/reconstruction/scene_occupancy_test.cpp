// Scene occupancy from a synthetic scan of a box on a table: free in front of the seen
// surface, occupied on it, unknown behind it and under the table.
#include "raygrasp/reconstruction/scene_occupancy.hpp"

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <cmath>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

using namespace raygrasp;

TEST(SceneOccupancy, FreeOccupiedUnknownAroundASyntheticBox) {
  SyntheticView view;
  view.azimuth_rad = 0.0;
  view.elevation_rad = 0.5;
  view.distance_m = 0.6;
  SyntheticScanOptions opt;
  opt.table = true;
  const SyntheticScan s = renderSyntheticScan(makeBoxMesh(Eigen::Vector3d(0.05, 0.05, 0.05)), view, opt);
  Eigen::AlignedBox3d region;
  region.setEmpty();
  const Eigen::Isometry3d& X = s.X_SO;
  for (double x : {-0.2, 0.2})
    for (double y : {-0.2, 0.2})
      for (double z : {-0.06, 0.2}) region.extend(X * Eigen::Vector3d(x, y, z));
  SceneOccupancyOptions o;
  o.resolution_m = 0.005;
  const OccupancyMap map = buildSceneOccupancy(s.cloud, region, o);
  EXPECT_DOUBLE_EQ(map.resolution_m(), 0.005);
  const Eigen::Vector3d sensor_O = X.inverse() * Eigen::Vector3d::Zero();
  auto at = [&](const Eigen::Vector3d& p_O) { return map.query(X * p_O); };
  // In front of the +x face, toward the sensor: seen through, free.
  const Eigen::Vector3d face(0.05, 0.0, 0.0);
  EXPECT_EQ(at(face + 0.03 * (sensor_O - face).normalized()), Occupancy::Free);
  // On the top face (seen): occupied. Just inside it: occupied or unknown, never free.
  EXPECT_EQ(at(Eigen::Vector3d(0.0, 0.0, 0.0495)), Occupancy::Occupied);
  EXPECT_NE(at(Eigen::Vector3d(0.0, 0.0, 0.04)), Occupancy::Free);
  // Behind the box (the hidden -x half, and the table's shadow): unknown.
  EXPECT_EQ(at(Eigen::Vector3d(-0.02, 0.0, 0.0)), Occupancy::Unknown);
  EXPECT_EQ(at(Eigen::Vector3d(-0.08, 0.0, -0.04)), Occupancy::Unknown);
  // Under the table: unknown.
  EXPECT_EQ(at(Eigen::Vector3d(0.12, 0.1, -0.1)), Occupancy::Unknown);
  // Above the table beside the box: free.
  EXPECT_EQ(at(Eigen::Vector3d(0.12, 0.1, 0.02)), Occupancy::Free);
}

TEST(SceneOccupancy, BadResolutionIsRefused) {
  SceneOccupancyOptions o;
  o.resolution_m = 0.0;
  EXPECT_THROW(o.validate(), InputError);
}

namespace {

// A 10 cm cube standing on a table at the origin of O (z up), and a second, 6 cm cube 16 cm to
// its side, seen from the +x side: the scene and the frames of the tests below.
struct TwoBoxScene {
  TriangleMesh box_O, other_O, scene_O;
  SyntheticScan scan;
  Eigen::AlignedBox3d region_S;
  TwoBoxScene() {
    box_O = makeBoxMesh(Eigen::Vector3d(0.05, 0.05, 0.05));
    other_O = makeBoxMesh(Eigen::Vector3d(0.03, 0.03, 0.03));
    for (auto& v : other_O.vertices) v += Eigen::Vector3d(0.0, 0.16, -0.02);
    scene_O = mergeMeshes({box_O, other_O});
    SyntheticView view;
    view.azimuth_rad = 0.0;
    view.elevation_rad = 0.5;
    view.distance_m = 0.7;
    SyntheticScanOptions opt;
    opt.table = true;
    scan = renderSyntheticScan(scene_O, view, opt);
    // The region hugs the objects: the table points behind them are outside it.
    region_S.setEmpty();
    for (double x : {-0.12, 0.12})
      for (double y : {-0.1, 0.25})
        for (double z : {-0.06, 0.12}) region_S.extend(scan.X_SO * Eigen::Vector3d(x, y, z));
  }
  TriangleMesh boxInS() const {
    TriangleMesh m = box_O;
    for (auto& v : m.vertices) v = scan.X_SO * v;
    return m;
  }
};

}  // namespace

TEST(SceneOccupancy, RaysToPointsBeyondTheRegionClearTheCellsTheyCross) {
  const TwoBoxScene s;
  const OccupancyMap map = buildSceneOccupancy(s.scan.cloud, s.region_S);
  auto at = [&](const Eigen::Vector3d& p_O) { return map.query(s.scan.X_SO * p_O); };
  // Above the cube and above the table behind it: the sensor saw through these cells to the
  // table beyond the region.
  EXPECT_EQ(at(Eigen::Vector3d(0.0, 0.0, 0.09)), Occupancy::Free);
  EXPECT_EQ(at(Eigen::Vector3d(-0.1, -0.05, 0.06)), Occupancy::Free);
  // The cube's back and the shadow right behind it were not seen.
  EXPECT_EQ(at(Eigen::Vector3d(-0.03, 0.0, 0.0)), Occupancy::Unknown);
  EXPECT_EQ(at(Eigen::Vector3d(-0.07, 0.0, -0.03)), Occupancy::Unknown);
  // The table surface inside the region in front of the cube is occupied.
  EXPECT_EQ(at(Eigen::Vector3d(0.1, -0.05, -0.05)), Occupancy::Occupied);
}

TEST(SceneOccupancy, PlanningOccupancyReleasesOnlyTheObjectsOwnVolumeAndShell) {
  const TwoBoxScene s;
  const OccupancyMap scene = buildSceneOccupancy(s.scan.cloud, s.region_S);
  PlanningOccupancyOptions po;
  po.shell_m = 0.015;
  const PlanningOccupancy plan = planningOccupancy(scene, s.boxInS(), po);
  EXPECT_TRUE(plan.volume_found);
  EXPECT_GT(plan.released_unknown, 0);
  EXPECT_GT(plan.released_occupied, 0);
  auto before = [&](const Eigen::Vector3d& p_O) { return scene.query(s.scan.X_SO * p_O); };
  auto after = [&](const Eigen::Vector3d& p_O) { return plan.map.query(s.scan.X_SO * p_O); };
  struct Probe {
    Eigen::Vector3d p_O;
    Occupancy scene, planning;
    const char* what;
  };
  const std::vector<Probe> probes = {
      // The cube's hidden inside and its hidden back face: unknown in the scene, the model's.
      {{-0.02, 0.0, 0.0}, Occupancy::Unknown, Occupancy::Free, "inside the cube"},
      {{-0.0525, 0.0, 0.0}, Occupancy::Unknown, Occupancy::Free, "at the cube's back face"},
      // Within the shell behind the back face: where a fingertip pad goes.
      {{-0.0625, 0.0, 0.0}, Occupancy::Unknown, Occupancy::Free, "1 cm behind the back face"},
      // Farther back in the cube's shadow: still unknown (an obstacle for the hand).
      {{-0.09, 0.0, -0.03}, Occupancy::Unknown, Occupancy::Unknown, "4 cm behind the back face"},
      // The seen front face: occupied in the scene, represented by the model.
      {{0.05, 0.0, 0.0}, Occupancy::Occupied, Occupancy::Free, "on the seen front face"},
      // Seen free space stays free.
      {{0.09, 0.0, 0.0}, Occupancy::Free, Occupancy::Free, "in front of the cube"},
      // The other object keeps its seen surface and its hidden back.
      {{0.0325, 0.16, -0.02}, Occupancy::Occupied, Occupancy::Occupied, "the other cube's front face"},
      {{-0.01, 0.16, -0.02}, Occupancy::Unknown, Occupancy::Unknown, "inside the other cube"},
  };
  for (const Probe& p : probes) {
    EXPECT_EQ(before(p.p_O), p.scene) << p.what;
    EXPECT_EQ(after(p.p_O), p.planning) << p.what;
  }
}

TEST(SceneOccupancy, APartialModelReleasesOnlyItsShell) {
  const TwoBoxScene s;
  const OccupancyMap scene = buildSceneOccupancy(s.scan.cloud, s.region_S);
  // Only the seen +x face of the cube (two triangles): no inside can be told from the outside,
  // so the unseen volume behind the shell stays unknown.
  const TriangleMesh cube = s.boxInS();
  TriangleMesh face;
  face.vertices = cube.vertices;
  for (const auto& t : cube.triangles) {
    bool front = true;
    for (int k = 0; k < 3; ++k) front = front && (s.scan.X_SO.inverse() * cube.vertices[t[k]]).x() > 0.049;
    if (front) face.triangles.push_back(t);
  }
  ASSERT_EQ(face.triangles.size(), 2u);
  const PlanningOccupancy plan = planningOccupancy(scene, face);
  EXPECT_FALSE(plan.volume_found);
  auto after = [&](const Eigen::Vector3d& p_O) { return plan.map.query(s.scan.X_SO * p_O); };
  EXPECT_EQ(after(Eigen::Vector3d(0.045, 0.0, 0.0)), Occupancy::Free);   // within the shell
  EXPECT_EQ(after(Eigen::Vector3d(0.0, 0.0, 0.0)), Occupancy::Unknown);  // hidden, beyond it
  EXPECT_EQ(after(Eigen::Vector3d(0.05, 0.0, 0.0)), Occupancy::Free);    // the face itself
}

TEST(SceneOccupancy, PlanningOccupancyRefusesABadShellOrModel) {
  const OccupancyMap scene(0.005);
  PlanningOccupancyOptions po;
  po.shell_m = -0.01;
  EXPECT_THROW(po.validate(), InputError);
  EXPECT_THROW(planningOccupancy(scene, TriangleMesh{}), InputError);
}

// Two rays from the sensor that enter the region within 2.5 mm of each other and then diverge
// into different cells: each cell either crosses is free (no ray may be thinned away), a cell
// neither crosses stays unknown, and the cell a point inside the region ends in is occupied.
TEST(SceneOccupancy, EveryRayClearsTheCellsItCrosses) {
  PointCloud cloud;
  cloud.points = {Eigen::Vector3f(3.0f, 0.003f, 0.0003f),    // slope 0.001: y-cell 0 all the way
                  Eigen::Vector3f(3.0f, 0.0135f, 0.0003f),   // slope 0.0045: enters at y = 2.25 mm, leaves at 9 mm
                  Eigen::Vector3f(1.5f, 0.0412f, 0.0001f)};  // ends inside the region
  const Eigen::AlignedBox3d region(Eigen::Vector3d(0.5, -0.05, -0.05), Eigen::Vector3d(2.0, 0.05, 0.05));
  SceneOccupancyOptions o;
  o.resolution_m = 0.005;
  const OccupancyMap map = buildSceneOccupancy(cloud, region, o);
  EXPECT_EQ(map.query(Eigen::Vector3d(1.8, 0.0025, 0.0025)), Occupancy::Free);  // ray 1
  EXPECT_EQ(map.query(Eigen::Vector3d(1.8, 0.0075, 0.0025)), Occupancy::Free);  // only ray 2
  EXPECT_EQ(map.query(Eigen::Vector3d(0.6, 0.0025, 0.0025)), Occupancy::Free);  // both, near the entry
  EXPECT_EQ(map.query(Eigen::Vector3d(1.8, 0.0325, 0.0025)), Occupancy::Unknown);
  EXPECT_EQ(map.query(Eigen::Vector3d(1.2, 0.0325, 0.0025)), Occupancy::Free);      // ray 3 on its way
  EXPECT_EQ(map.query(Eigen::Vector3d(1.5, 0.0412, 0.0001)), Occupancy::Occupied);  // ray 3's end
  EXPECT_EQ(map.query(Eigen::Vector3d(1.8, 0.048, 0.0025)), Occupancy::Unknown);    // behind ray 3's end
}

// A shell of many cells (the open hand's reach around a completed model, distance-propagated)
// against the analytic distance to a box: in a scene where nothing is known, every cell whose
// centre lies within the shell of the box's surface is released, and none beyond it (the surface
// cells' and the distance propagation's rounding: up to one cell diagonal).
TEST(SceneOccupancy, AWideShellReleasesTheCellsWithinItsDistanceOfTheModel) {
  const OccupancyMap scene(0.005);  // all unknown
  const Eigen::Vector3d half(0.04, 0.03, 0.05), centre(0.3, -0.2, 0.7);
  TriangleMesh box = makeBoxMesh(half);
  for (auto& v : box.vertices) v += centre;
  PlanningOccupancyOptions po;
  po.shell_m = 0.053;
  const PlanningOccupancy plan = planningOccupancy(scene, box, po);
  const double res = 0.005, slack = std::sqrt(3.0) * res;
  int inside_checked = 0, beyond_checked = 0;
  for (double x = -0.11; x <= 0.11; x += res)
    for (double y = -0.1; y <= 0.1; y += res)
      for (double z = -0.12; z <= 0.12; z += res) {
        const Eigen::Vector3d p = centre + Eigen::Vector3d(x, y, z);
        const Eigen::Vector3d c = ((p / res).array().floor() + 0.5) * res;  // the cell's centre
        const Eigen::Vector3d q = (c - centre).cwiseAbs();
        const double outside = (q - half).cwiseMax(0.0).norm();  // 0 inside the box
        const Occupancy st = plan.map.query(c);
        if (outside <= po.shell_m - slack) {
          EXPECT_EQ(st, Occupancy::Free) << "cell " << (c - centre).transpose() << " at " << outside << " m";
          ++inside_checked;
        } else if (outside >= po.shell_m + slack) {
          EXPECT_EQ(st, Occupancy::Unknown) << "cell " << (c - centre).transpose() << " at " << outside << " m";
          ++beyond_checked;
        }
      }
  EXPECT_GT(inside_checked, 10000);
  EXPECT_GT(beyond_checked, 1000);
}

// The shell against the analytic distance, at radii on both sides of four cells: models smaller
// than a cell (one surface cell each) in a scene where nothing is known release exactly the
// cells whose centre is within shell + half a cell of a surface cell's centre (no inside: balls
// enclose nothing), one ball or the union of two overlapping ones.
TEST(SceneOccupancy, TheShellIsTheExactBallAroundTheSurfaceCellsAtAnyRadius) {
  const double res = 0.005;
  const OccupancyMap scene(res);  // all unknown
  const Eigen::Vector3i a(20, -10, 60), b(27, -7, 61);
  const auto tiny = [&](const Eigen::Vector3i& cell, TriangleMesh* m) {
    const Eigen::Vector3d c = (cell.cast<double>().array() + 0.5) * res;
    const int k = static_cast<int>(m->vertices.size());
    m->vertices.push_back(c + Eigen::Vector3d(-0.001, -0.001, -0.001));  // a tetrahedron
    m->vertices.push_back(c + Eigen::Vector3d(0.001, -0.001, -0.001));
    m->vertices.push_back(c + Eigen::Vector3d(0, 0.001, -0.001));
    m->vertices.push_back(c + Eigen::Vector3d(0, 0, 0.001));
    m->triangles.emplace_back(k, k + 2, k + 1);
    m->triangles.emplace_back(k, k + 1, k + 3);
    m->triangles.emplace_back(k + 1, k + 2, k + 3);
    m->triangles.emplace_back(k + 2, k, k + 3);
  };
  TriangleMesh one, two;
  tiny(a, &one);
  tiny(a, &two);
  tiny(b, &two);
  for (const double shell : {0.0, 0.003, 0.0075, 0.012, 0.0149, 0.0176, 0.026}) {
    PlanningOccupancyOptions po;
    po.shell_m = shell;
    const double r = shell / res + 0.5;  // in cells
    for (const TriangleMesh* m : {&one, &two}) {
      std::vector<Eigen::Vector3i> sites{a};
      if (m == &two) sites.push_back(b);
      const PlanningOccupancy plan = planningOccupancy(scene, *m, po);
      long long expected = 0;
      const int reach = static_cast<int>(r) + 2;
      for (int z = a.z() - reach; z <= b.z() + reach; ++z)
        for (int y = a.y() - reach; y <= b.y() + reach; ++y)
          for (int x = a.x() - reach; x <= b.x() + reach; ++x) {
            const Eigen::Vector3i c(x, y, z);
            int d2 = 1 << 30;
            for (const auto& s : sites) d2 = std::min(d2, (c - s).squaredNorm());
            const bool in = d2 <= r * r + 1e-9;
            expected += in;
            ASSERT_EQ(plan.map.query((c.cast<double>().array() + 0.5) * res), in ? Occupancy::Free : Occupancy::Unknown)
                << "shell " << shell << " m, cell " << c.transpose() << ", " << sites.size() << " site(s)";
          }
      EXPECT_EQ(plan.released_unknown, expected) << "shell " << shell;
      EXPECT_FALSE(plan.volume_found);
    }
  }
}

// The rays are traversed in parallel: one thread and four give the same map, cell for cell, and
// it has all three states.
TEST(SceneOccupancy, AnyThreadCountGivesTheSameMap) {
  SyntheticView view;
  view.azimuth_rad = 0.4;
  view.elevation_rad = 0.6;
  view.distance_m = 0.6;
  SyntheticScanOptions opt;
  opt.table = true;
  const SyntheticScan s = renderSyntheticScan(makeBoxMesh(Eigen::Vector3d(0.04, 0.05, 0.06)), view, opt);
  Eigen::AlignedBox3d region;
  region.setEmpty();
  for (double x : {-0.2, 0.2})
    for (double y : {-0.2, 0.2})
      for (double z : {-0.06, 0.2}) region.extend(s.X_SO * Eigen::Vector3d(x, y, z));
  SceneOccupancyOptions o;
  o.resolution_m = 0.004;
  OccupancyMap one(o.resolution_m), four(o.resolution_m);
  tbb::task_arena(1).execute([&] { one = buildSceneOccupancy(s.cloud, region, o); });
  tbb::task_arena(4).execute([&] { four = buildSceneOccupancy(s.cloud, region, o); });
  const Eigen::Vector3i i0 = (region.min().array() / o.resolution_m).floor().cast<int>() - 2;
  const Eigen::Vector3i n = (region.sizes().array() / o.resolution_m).ceil().cast<int>() + 5;
  const std::vector<std::uint8_t> a = one.toGrid(i0, n), b = four.toGrid(i0, n);
  EXPECT_EQ(a, b);
  std::size_t count[3] = {0, 0, 0};
  for (std::uint8_t v : a) ++count[v];
  EXPECT_GT(count[0], 1000u);
  EXPECT_GT(count[1], 1000u);
  EXPECT_GT(count[2], 1000u);
}

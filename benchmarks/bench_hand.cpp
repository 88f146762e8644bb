// Hand pose from contacts and collision checks for dlr4 (and the parallel jaw) on a box and on
// the YCB banana. Baselines in the same run: a single initial guess (max_seeds = 1) for the pose,
// and the mesh-only check for the occupancy checks.
#include <benchmark/benchmark.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/hand/kinematics.hpp"
#include "raygrasp/geometry/occupancy.hpp"

using namespace raygrasp;

namespace {

// Minimal OBJ reader (v / f lines, polygons fanned) so the benchmark does not depend on loadMesh.
TriangleMesh readObj(const std::string& path) {
  TriangleMesh m;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "v") {
      Eigen::Vector3d v;
      ls >> v.x() >> v.y() >> v.z();
      m.vertices.push_back(v);
    } else if (tag == "f") {
      std::vector<int> idx;
      std::string tok;
      while (ls >> tok) idx.push_back(std::stoi(tok.substr(0, tok.find('/'))) - 1);
      for (std::size_t k = 2; k < idx.size(); ++k) m.triangles.emplace_back(idx[0], idx[k - 1], idx[k]);
    }
  }
  return m;
}

TriangleMesh boxMesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.triangles.emplace_back(t[0], t[1], t[2]);
  return m;
}

// dlr4 pinch on a 6 cm cube on the table: thumb on -x, three fingers on +x.
std::vector<FingertipTarget> boxContacts() {
  std::vector<FingertipTarget> t(4);
  t[0] = {Eigen::Vector3d(-0.03, 0.0, 0.04), Eigen::Vector3d(-1, 0, 0)};
  t[1] = {Eigen::Vector3d(0.03, -0.025, 0.04), Eigen::Vector3d(1, 0, 0)};
  t[2] = {Eigen::Vector3d(0.03, 0.0, 0.04), Eigen::Vector3d(1, 0, 0)};
  t[3] = {Eigen::Vector3d(0.03, 0.025, 0.04), Eigen::Vector3d(1, 0, 0)};
  return t;
}

// dlr4 pinch across the banana's width: the vertices farthest along +/- the middle principal
// axis in three slices along the long axis (fingers) and the middle slice (thumb), with
// area-weighted vertex normals.
std::vector<FingertipTarget> bananaContacts(const TriangleMesh& m) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& v : m.vertices) c += v / double(m.vertices.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& v : m.vertices) C += (v - c) * (v - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  const Eigen::Vector3d longax = es.eigenvectors().col(2), mid = es.eigenvectors().col(1);
  std::vector<Eigen::Vector3d> vn(m.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) vn[t[k]] += n;
  }
  auto extreme = [&](double s, double sign) {
    int best = -1;
    double best_d = -1e9;
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      const Eigen::Vector3d d = m.vertices[i] - c;
      if (std::abs(d.dot(longax) - s) > 0.005) continue;
      if (sign * d.dot(mid) > best_d) {
        best_d = sign * d.dot(mid);
        best = static_cast<int>(i);
      }
    }
    return FingertipTarget{m.vertices[best], vn[best].normalized()};
  };
  return {extreme(0.0, -1.0), extreme(-0.02, 1.0), extreme(0.0, 1.0), extreme(0.02, 1.0)};
}

const TriangleMesh& banana() {
  static const TriangleMesh m = readObj(std::string(RAYGRASP_DATA_DIR) + "/objects/banana.obj");
  return m;
}

void reportPose(benchmark::State& state, const HandPose& p) {
  state.counters["reachable"] = p.reachable;
  state.counters["residual_mm"] = p.residual_m * 1e3;
}

void BM_PoseFromContacts_Dlr4_Box(benchmark::State& state) {
  const HandModel h = HandModel::builtin("dlr4");
  const auto t = boxContacts();
  HandPoseOptions opt;
  opt.max_seeds = static_cast<int>(state.range(0));
  HandPose p;
  for (auto _ : state) benchmark::DoNotOptimize(p = poseFromContacts(h, t, opt));
  reportPose(state, p);
}
BENCHMARK(BM_PoseFromContacts_Dlr4_Box)->Arg(1)->Arg(6)->Unit(benchmark::kMicrosecond);

void BM_PoseFromContacts_Dlr4_Banana(benchmark::State& state) {
  const HandModel h = HandModel::builtin("dlr4");
  const auto t = bananaContacts(banana());
  HandPoseOptions opt;
  opt.max_seeds = static_cast<int>(state.range(0));
  HandPose p;
  for (auto _ : state) benchmark::DoNotOptimize(p = poseFromContacts(h, t, opt));
  reportPose(state, p);
}
BENCHMARK(BM_PoseFromContacts_Dlr4_Banana)->Arg(1)->Arg(6)->Unit(benchmark::kMicrosecond);

// Random 4-contact sets on the banana (what the planner feeds before its filters): mostly
// unreachable, so every initial guess is tried: the worst case.
void BM_PoseFromContacts_Dlr4_BananaRandom(benchmark::State& state) {
  const HandModel h = HandModel::builtin("dlr4");
  const TriangleMesh& m = banana();
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int> tri(0, static_cast<int>(m.triangles.size()) - 1);
  std::vector<std::vector<FingertipTarget>> sets(64);
  for (auto& s : sets)
    for (int f = 0; f < 4; ++f) {
      const auto& t = m.triangles[tri(rng)];
      const Eigen::Vector3d a = m.vertices[t[0]], b = m.vertices[t[1]], c = m.vertices[t[2]];
      s.push_back({(a + b + c) / 3.0, (b - a).cross(c - a).normalized()});
    }
  std::size_t i = 0, reachable = 0, n = 0;
  for (auto _ : state) {
    const HandPose p = poseFromContacts(h, sets[i++ % sets.size()]);
    reachable += p.reachable;
    ++n;
  }
  state.counters["reachable_frac"] = double(reachable) / double(n);
}
BENCHMARK(BM_PoseFromContacts_Dlr4_BananaRandom)->Unit(benchmark::kMicrosecond);

void BM_Collision_Dlr4(benchmark::State& state, bool on_banana, bool with_octree) {
  const HandModel h = HandModel::builtin("dlr4");
  const TriangleMesh mesh =
      on_banana ? banana() : boxMesh(Eigen::Vector3d(-0.03, -0.03, 0.01), Eigen::Vector3d(0.03, 0.03, 0.07));
  const auto t = on_banana ? bananaContacts(mesh) : boxContacts();
  HandPoseOptions opt;
  opt.approach_hint_W = -Eigen::Vector3d::UnitZ();  // from above: the object lies on a table
  const HandPose pose = poseFromContacts(h, t, opt);
  CollisionWorld world;
  world.setObject(mesh);
  Eigen::AlignedBox3d bb;
  for (const auto& v : mesh.vertices) bb.extend(v);
  world.addSupportPlane(Plane{Eigen::Vector3d::UnitZ(), bb.min().z() - 0.001});
  if (with_octree) {
    // The object's voxels occupied, a known-free shell around it, unknown beyond (explicit mode).
    OccupancyMap map(0.005);
    Eigen::AlignedBox3d shell = bb;
    shell.extend(bb.min() - Eigen::Vector3d::Constant(0.1));
    shell.extend(bb.max() + Eigen::Vector3d::Constant(0.1));
    map.setBox(shell, Occupancy::Free);
    for (const auto& v : mesh.vertices) map.setCell(v, Occupancy::Occupied);
    Eigen::AlignedBox3d explicit_box = bb;
    explicit_box.extend(bb.min() - Eigen::Vector3d::Constant(0.3));
    explicit_box.extend(bb.max() + Eigen::Vector3d::Constant(0.3));
    world.addOccupancy(map, explicit_box);
  }
  CollisionResult r;
  for (auto _ : state) benchmark::DoNotOptimize(r = world.check(h, pose));
  state.counters["pose_reachable"] = pose.reachable;
  state.counters["collision"] = r.collision;
}
BENCHMARK_CAPTURE(BM_Collision_Dlr4, box_mesh, false, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Collision_Dlr4, box_mesh_octree, false, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Collision_Dlr4, banana_mesh, true, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Collision_Dlr4, banana_mesh_octree, true, true)->Unit(benchmark::kMicrosecond);

// A collision-free configuration (every stage runs to the end): the parallel jaw from above on
// a 4 cm cube on the table; baseline mesh + plane, then with a 5 mm octree in explicit mode.
void BM_Collision_JawBox(benchmark::State& state, bool with_octree) {
  const HandModel h = HandModel::builtin("parallel_jaw");
  const Eigen::Vector3d lo(-0.02, -0.02, 0.0), hi(0.02, 0.02, 0.04);
  std::vector<FingertipTarget> t = {{Eigen::Vector3d(0.02, 0, 0.02), Eigen::Vector3d(1, 0, 0)},
                                    {Eigen::Vector3d(-0.02, 0, 0.02), Eigen::Vector3d(-1, 0, 0)}};
  HandPoseOptions opt;
  opt.approach_hint_W = -Eigen::Vector3d::UnitZ();
  const HandPose pose = poseFromContacts(h, t, opt);
  CollisionWorld world;
  world.setObject(boxMesh(lo, hi));
  world.addSupportPlane(Plane{Eigen::Vector3d::UnitZ(), 0.0});
  if (with_octree) {
    OccupancyMap map(0.005);
    map.setBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.15, -0.15, 0), Eigen::Vector3d(0.15, 0.15, 0.2)),
               Occupancy::Free);
    map.setBox(Eigen::AlignedBox3d(lo, hi), Occupancy::Occupied);
    world.addOccupancy(map, Eigen::AlignedBox3d(Eigen::Vector3d(-0.3, -0.3, 0), Eigen::Vector3d(0.3, 0.3, 0.4)));
  }
  CollisionResult r;
  for (auto _ : state) benchmark::DoNotOptimize(r = world.check(h, pose));
  state.counters["collision"] = r.collision;
}
BENCHMARK_CAPTURE(BM_Collision_JawBox, mesh_plane, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Collision_JawBox, mesh_plane_octree, true)->Unit(benchmark::kMicrosecond);

void BM_FingertipIK_Dlr4(benchmark::State& state) {
  const HandModel h = HandModel::builtin("dlr4");
  Eigen::VectorXd q(3);
  q << 0.1, 0.6, 0.5;
  const PadFrame pf = fingertipFK(h, 1, q);
  const FingertipTarget t{pf.p_H + h.padRadius_m() * pf.n_H, -pf.n_H};
  FingerIKResult r;
  for (auto _ : state) benchmark::DoNotOptimize(r = fingertipIK(h, 1, t));
  state.counters["reachable"] = r.reachable;
}
BENCHMARK(BM_FingertipIK_Dlr4)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();

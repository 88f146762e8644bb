// Planner speed (paper §8): time per stage and total for 100 candidates on the bundled YCB
// objects with dlr4, 1 vs 2 threads; ray casting rate; plan time against mesh size and n.
// Counters: *_ms are per plan (stage times summed over threads), rays_per_s from the ray bench.
// The YCB and contacts-only plans run 5 repetitions of one plan each: read the _median rows.
// Baseline in the same run: BM_PlanYcbContactsOnly (no hand pose / collision).
// BM_Generators (issue 14): the 8 shared YCB objects x dlr4 / three_finger / parallel_jaw /
// franka_hand, 100 candidates, one thread, seed 1, for the hand's default generator (approach /
// antipodal) and the paper's contacts generator as the same-run baseline: accepted share,
// grasps, ms per plan.
// Objects from RAYGRASP_SHARED_OBJECTS (default: ../shared/datasets/objects next to the tree).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <map>
#include <random>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/grasping/planner.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/hand_model.hpp"

using namespace raygrasp;

namespace {

const char* kObjects[] = {"banana", "mustard_bottle", "cracker_box", "tomato_soup_can"};

const TriangleMesh& object(const std::string& name) {
  static std::map<std::string, TriangleMesh> cache;
  auto it = cache.find(name);
  if (it == cache.end())
    it = cache.emplace(name, loadMesh(std::string(RAYGRASP_DATA_DIR) + "/objects/" + name + ".obj")).first;
  return it->second;
}

const HandModel& dlr4() {
  static const HandModel hand = HandModel::load("dlr4");
  return hand;
}

void report(benchmark::State& state, const PlanResult& r, double plans) {
  const PlannerStats& s = r.stats;
  auto ms = [plans](double sum_s) { return benchmark::Counter(1e3 * sum_s / plans); };
  state.counters["setup_ms"] = ms(s.setup_s);
  state.counters["generation_ms"] = ms(s.generation_s);
  state.counters["robust_ms"] = ms(s.robust_s);
  state.counters["filters_ms"] = ms(s.filter_s);
  state.counters["collision_ms"] = ms(s.collision_s);
  state.counters["quality_ms"] = ms(s.quality_s + s.refine_s);
  state.counters["candidates_wall_ms"] = ms(s.loop_wall_s);
  state.counters["accepted"] = s.accepted;
}

// Stage accumulators over the iterations of one benchmark.
struct Acc {
  PlanResult sum;
  int n = 0;
  void add(const PlanResult& r) {
    PlannerStats& a = sum.stats;
    const PlannerStats& b = r.stats;
    a.setup_s += b.setup_s;
    a.generation_s += b.generation_s;
    a.robust_s += b.robust_s;
    a.filter_s += b.filter_s;
    a.collision_s += b.collision_s;
    a.quality_s += b.quality_s;
    a.refine_s += b.refine_s;
    a.loop_wall_s += b.loop_wall_s;
    a.accepted = b.accepted;
    ++n;
  }
};

// 100 dlr4 candidates on a bundled object; range(0) = object, range(1) = threads.
void planYcb(benchmark::State& state, bool check_collision, const std::string& label) {
  const std::string name = kObjects[state.range(0)];
  const TriangleMesh& mesh = object(name);
  PlannerOptions o;
  o.num_candidates = 100;
  o.threads = static_cast<int>(state.range(1));
  o.check_collision = check_collision;
  Acc acc;
  for (auto _ : state) {
    const PlanResult r = planGrasps(mesh, dlr4(), o);
    benchmark::DoNotOptimize(r.grasps.data());
    acc.add(r);
  }
  state.SetLabel(name + label);
  report(state, acc.sum, acc.n);
}

void BM_PlanYcb(benchmark::State& state) { planYcb(state, true, " dlr4 n=100"); }

const char* kSharedObjects[] = {"banana",     "cracker_box",      "medium_clamp_vhacd", "mustard_bottle",
                                "pear_vhacd", "strawberry_vhacd", "tennis_ball_vhacd",  "tomato_soup_can"};
const char* kHands[] = {"dlr4", "three_finger", "parallel_jaw", "franka_hand"};

const TriangleMesh& sharedObject(const std::string& name) {
  static std::map<std::string, TriangleMesh> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    const char* env = std::getenv("RAYGRASP_SHARED_OBJECTS");
    const std::string dir = env != nullptr ? env : std::string(RAYGRASP_DATA_DIR) + "/../../shared/datasets/objects";
    it = cache.emplace(name, loadMesh(dir + "/" + name + ".obj")).first;
  }
  return it->second;
}

// range(0) = object, range(1) = hand, range(2) = 0: the hand's default generator, 1: contacts.
void BM_Generators(benchmark::State& state) {
  const std::string name = kSharedObjects[state.range(0)];
  const TriangleMesh& mesh = sharedObject(name);
  static std::map<std::string, HandModel> hands;
  const std::string hand_name = kHands[state.range(1)];
  if (!hands.count(hand_name)) hands.emplace(hand_name, HandModel::load(hand_name));
  const HandModel& hand = hands.at(hand_name);
  PlannerOptions o;
  o.num_candidates = 100;
  o.threads = 1;
  o.max_grasps = 0;
  o.generator = state.range(2) == 0 ? Generator::Default : Generator::Contacts;
  Acc acc;
  PlanResult last;
  for (auto _ : state) {
    last = planGrasps(mesh, hand, o);
    acc.add(last);
  }
  state.SetLabel(name + " " + hand_name + " " + generatorName(last.generator));
  report(state, acc.sum, acc.n);
  state.counters["accepted_share"] = static_cast<double>(last.stats.accepted) / last.stats.candidates;
  state.counters["grasps"] = static_cast<double>(last.grasps.size());
  state.counters["plan_ms"] = 1e3 * last.stats.total_wall_s;
}
BENCHMARK(BM_Generators)
    ->ArgsProduct({{0, 1, 2, 3, 4, 5, 6, 7}, {0, 1, 2, 3}, {0, 1}})
    ->ArgNames({"object", "hand", "contacts"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);
// Contacts only (no hand pose / collision): the planner's own stages.
void BM_PlanYcbContactsOnly(benchmark::State& state) { planYcb(state, false, " dlr4 n=100, no hand pose/collision"); }
void ycbArgs(benchmark::internal::Benchmark* b) {
  b->ArgsProduct({{0, 1, 2, 3}, {1, 2}})
      ->ArgNames({"object", "threads"})
      ->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Iterations(1)
      ->Repetitions(5)
      ->ReportAggregatesOnly(true);
}
BENCHMARK(BM_PlanYcb)->Apply(ycbArgs);
BENCHMARK(BM_PlanYcbContactsOnly)->Apply(ycbArgs);

// The 2-thread speed-up, from pairs: each iteration plans with 1 thread and with 2 (the order
// alternates, so neither always finds the caches warm), and the ratio is taken per pair. On a
// shared machine the load drifts between separate runs; within a pair both plans see about the
// same load, so the median of the pair ratios is the fair figure. The time column is the sum
// of both plans; on a machine with one core the "2-thread" plan runs on one (the planner caps
// threads at the cores).
void BM_ThreadSpeedup(benchmark::State& state) {
  const std::string name = kObjects[state.range(0)];
  const TriangleMesh& mesh = object(name);
  PlannerOptions o;
  o.num_candidates = 100;
  o.generator = state.range(1) == 0 ? Generator::Default : Generator::Contacts;
  std::vector<double> t1, t2, ratio;
  auto wall = [&](int threads) {
    o.threads = threads;
    const auto t0 = std::chrono::steady_clock::now();
    const PlanResult r = planGrasps(mesh, dlr4(), o);
    benchmark::DoNotOptimize(r.grasps.data());
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  wall(2);  // warm the arenas and caches
  for (auto _ : state) {
    double a = 0.0, b = 0.0;
    if (t1.size() % 2 == 0) {
      a = wall(1);
      b = wall(2);
    } else {
      b = wall(2);
      a = wall(1);
    }
    t1.push_back(a);
    t2.push_back(b);
    ratio.push_back(a / b);
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
  };
  state.counters["t1_ms"] = median(t1);
  state.counters["t2_ms"] = median(t2);
  state.counters["speedup"] = median(ratio);
  state.SetLabel(name + " dlr4 n=100, " + (state.range(1) == 0 ? "approach" : "contacts") + ", median of " +
                 std::to_string(ratio.size()) + " pairs");
}
BENCHMARK(BM_ThreadSpeedup)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"object", "contacts"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(21);

void BM_RayCast(benchmark::State& state) {
  const TriangleMesh& mesh = object("banana");
  static const RayCaster caster(mesh);
  const MeshProperties p = computeMassProperties(mesh);
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> rays(4096);
  for (auto& r : rays) {
    r.first = p.center_of_mass + Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * 0.3;
    r.second = (p.center_of_mass + 0.02 * Eigen::Vector3d(g(rng), g(rng), g(rng)) - r.first).normalized();
  }
  const bool all = state.range(0) == 1;
  std::size_t i = 0, hits = 0;
  for (auto _ : state) {
    const auto& r = rays[i++ & 4095];
    if (all)
      hits += caster.allHits(r.first, r.second).size();
    else {
      RayHit h;
      hits += caster.firstHit(r.first, r.second, &h);
    }
  }
  benchmark::DoNotOptimize(hits);
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(all ? "banana allHits" : "banana firstHit");
}
BENCHMARK(BM_RayCast)->Arg(0)->Arg(1)->ArgName("all_hits");

// Plan time against mesh size: the banana subdivided 0..3 times (15.7k .. 1M triangles).
void BM_PlanVsMeshSize(benchmark::State& state) {
  static std::map<int, TriangleMesh> meshes;
  const int level = static_cast<int>(state.range(0));
  if (!meshes.count(level)) {
    TriangleMesh m = object("banana");
    for (int i = 0; i < level; ++i) m = subdivideMidpoint(m);
    meshes[level] = std::move(m);
  }
  const TriangleMesh& mesh = meshes[level];
  PlannerOptions o;
  o.num_candidates = 100;
  o.check_collision = state.range(1) == 1;
  Acc acc;
  for (auto _ : state) acc.add(planGrasps(mesh, dlr4(), o));
  state.SetLabel(std::to_string(mesh.triangles.size()) + " triangles" + (o.check_collision ? "" : ", no collision"));
  report(state, acc.sum, acc.n);
}
BENCHMARK(BM_PlanVsMeshSize)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1}})
    ->ArgNames({"subdiv", "collision"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

// The low end of the size range: an icosphere (r = 4 cm, a ball in the hand) subdivided 3..8
// times, 1.3k .. 1.3M triangles, with all filters (one plan each: the largest takes seconds;
// the meshes stay cached for the run).
void BM_PlanVsSphereSize(benchmark::State& state) {
  static std::map<int, TriangleMesh> meshes;
  const int level = static_cast<int>(state.range(0));
  if (!meshes.count(level)) meshes[level] = makeIcosphereMesh(0.04, level);
  const TriangleMesh& mesh = meshes[level];
  PlannerOptions o;
  o.num_candidates = 100;
  Acc acc;
  for (auto _ : state) acc.add(planGrasps(mesh, dlr4(), o));
  state.SetLabel(std::to_string(mesh.triangles.size()) + " triangles, icosphere");
  report(state, acc.sum, acc.n);
}
BENCHMARK(BM_PlanVsSphereSize)
    ->DenseRange(3, 8)
    ->ArgName("subdiv")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

void BM_PlanVsN(benchmark::State& state) {
  PlannerOptions o;
  o.num_candidates = static_cast<int>(state.range(0));
  Acc acc;
  for (auto _ : state) acc.add(planGrasps(object("banana"), dlr4(), o));
  state.SetLabel("banana dlr4");
  report(state, acc.sum, acc.n);
}
BENCHMARK(BM_PlanVsN)
    ->Arg(10)
    ->Arg(50)
    ->Arg(100)
    ->Arg(200)
    ->Arg(400)
    ->ArgName("n")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);

// The planner's set-up pieces on the banana, one at a time (CPU time). With several threads the
// BVH is built while a worker builds the collision world and mass properties, and the
// candidates' first stage starts when the BVH is in; setup_ms then counts the BVH only.
void BM_SetupMassProperties(benchmark::State& state) {
  const TriangleMesh& mesh = object("banana");
  for (auto _ : state) benchmark::DoNotOptimize(computeMassProperties(mesh).center_of_mass);
}
void BM_SetupRayCaster(benchmark::State& state) {
  const TriangleMesh& mesh = object("banana");
  for (auto _ : state) {
    RayCaster caster(mesh);
    benchmark::DoNotOptimize(&caster);
  }
}
void BM_SetupCollisionWorld(benchmark::State& state) {
  const TriangleMesh& mesh = object("banana");
  for (auto _ : state) {
    CollisionWorld world;
    world.setObject(mesh);
    benchmark::DoNotOptimize(world.objectSamples_W().data());
  }
}
BENCHMARK(BM_SetupMassProperties)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SetupRayCaster)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SetupCollisionWorld)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

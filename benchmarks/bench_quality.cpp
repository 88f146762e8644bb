// Certified Q1/Q2 vs the field's linearised Qhull baseline (4, 8, 16 edges), on one fixed seeded
// set of random 4-contact grasps on a sphere (mu 0.5, lambda = 1/radius). Each benchmark reports
// the median microseconds per grasp (median_us) and, for the baselines, the median and max
// relative error of the linearised Q1 against the certified value (force-closure grasps only).
// Certified runs: the incremental hull (counter qhull_fallbacks: grasps where it handed over to
// Qhull) and Qhull only, gap <= 1e-3, with the median refinement steps of the force-closure
// grasps (median_iterations). Argument: number of grasps (1000). BM_CertifiedSoft: the same for
// soft-finger contacts on 2-, 3- and 4-contact grasps (softGraspSet).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <cmath>
#include <random>
#include <vector>

#include "raygrasp/grasping/linearized_quality.hpp"
#include "raygrasp/grasping/quality.hpp"

namespace {

using namespace raygrasp;

std::vector<Grasp> graspSet(int n) {
  std::mt19937 rng(2026);
  std::normal_distribution<double> g;
  std::vector<Grasp> out;
  const double radius = 0.05;
  for (int s = 0; s < n; ++s) {
    Grasp grasp;
    grasp.friction = 0.5;
    grasp.torque_scale = 1.0 / radius;
    for (int i = 0; i < 4; ++i) {
      Eigen::Vector3d d(g(rng), g(rng), g(rng));
      d.normalize();
      grasp.contacts.push_back({radius * d, d});
    }
    out.push_back(grasp);
  }
  return out;
}

// Per-grasp times are this thread's CPU time (CLOCK_THREAD_CPUTIME_ID): on a shared machine wall
// time per grasp also counts the time the thread was descheduled.
double threadMicros() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e6 + ts.tv_nsec * 1e-3;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

const std::vector<QualityResult>& certifiedQ1(const std::vector<Grasp>& set) {
  static std::vector<QualityResult> cache;
  if (cache.size() != set.size()) {
    cache.clear();
    QualityOptions o;
    o.tolerance = 1e-3;
    for (const Grasp& g : set) cache.push_back(evaluateQuality(g, Measure::Q1, o));
  }
  return cache;
}

// Soft-finger grasps (issue 15's goal set): 1,000 seeded grasps of 2, 3 and 4 contacts in turn on
// the same sphere, mu 0.5, gamma 2 mm (a 6 mm pad patch: (2/3) mu a); the 2-contact grasps are
// near-antipodal pairs (a jaw's), the others uniform.
std::vector<Grasp> softGraspSet(int n) {
  std::mt19937 rng(2027);
  std::normal_distribution<double> g;
  std::vector<Grasp> out;
  const double radius = 0.05;
  for (int s = 0; s < n; ++s) {
    const int k = 2 + s % 3;
    Grasp grasp;
    grasp.friction = 0.5;
    grasp.torque_scale = 1.0 / radius;
    grasp.contact_model = ContactModel::Soft;
    grasp.torsional_friction_m = 0.002;
    for (int i = 0; i < k; ++i) {
      Eigen::Vector3d d(g(rng), g(rng), g(rng));
      if (k == 2 && i == 1) d = -grasp.contacts[0].normal + 0.15 * d;
      d.normalize();
      grasp.contacts.push_back({radius * d, d});
    }
    out.push_back(grasp);
  }
  return out;
}

void BM_CertifiedSoft(benchmark::State& state, Measure m, QualityHull hull) {
  const auto set = softGraspSet(static_cast<int>(state.range(0)));
  QualityOptions o;
  o.tolerance = 1e-3;
  o.hull = hull;
  std::vector<double> us, us_fc, iterations;
  double gap = 0.0;
  int fallback = 0, fc = 0;
  for (auto _ : state) {
    us.clear();
    us_fc.clear();
    iterations.clear();
    fallback = fc = 0;
    for (const Grasp& g : set) {
      const double t0 = threadMicros();
      const QualityResult r = evaluateQuality(g, m, o);
      us.push_back(threadMicros() - t0);
      if (r.force_closure) {
        ++fc;
        us_fc.push_back(us.back());
        gap = std::max(gap, (r.upper - r.lower) / r.upper);
        iterations.push_back(r.iterations);
      }
      fallback += hull == QualityHull::Incremental && r.hull_used == QualityHull::Qhull;
      benchmark::DoNotOptimize(r.value);
    }
  }
  state.counters["median_us"] = median(us);
  std::sort(us.begin(), us.end());
  state.counters["p90_us"] = us.empty() ? 0.0 : us[us.size() * 9 / 10];
  state.counters["max_rel_gap"] = gap;
  state.counters["force_closure"] = fc;
  state.counters["median_fc_us"] = median(us_fc);  // the force-closure grasps only
  state.counters["median_iterations"] = median(iterations);
  state.counters["qhull_fallbacks"] = fallback;
}

// hull: the evaluator's own incremental hull (with its Qhull fallback) or Qhull only.
void BM_Certified(benchmark::State& state, Measure m, QualityHull hull) {
  const auto set = graspSet(static_cast<int>(state.range(0)));
  QualityOptions o;
  o.tolerance = 1e-3;
  o.hull = hull;
  std::vector<double> us, iterations;
  double gap = 0.0;
  int fallback = 0;
  for (auto _ : state) {
    us.clear();
    iterations.clear();
    fallback = 0;
    for (const Grasp& g : set) {
      const double t0 = threadMicros();
      const QualityResult r = evaluateQuality(g, m, o);
      us.push_back(threadMicros() - t0);
      if (r.force_closure) {
        gap = std::max(gap, (r.upper - r.lower) / r.upper);
        iterations.push_back(r.iterations);
      }
      fallback += hull == QualityHull::Incremental && r.hull_used == QualityHull::Qhull;
      benchmark::DoNotOptimize(r.value);
    }
  }
  state.counters["median_us"] = median(us);
  std::sort(us.begin(), us.end());
  state.counters["p90_us"] = us.empty() ? 0.0 : us[us.size() * 9 / 10];
  state.counters["max_rel_gap"] = gap;
  state.counters["median_iterations"] = median(iterations);  // force-closure grasps
  state.counters["qhull_fallbacks"] = fallback;
}

void BM_Linearized(benchmark::State& state, int edges) {
  const auto set = graspSet(static_cast<int>(state.range(0)));
  const auto& exact = certifiedQ1(set);
  LinearizedOptions lo;
  lo.edges = edges;
  std::vector<double> us, err;
  for (auto _ : state) {
    us.clear();
    err.clear();
    for (size_t i = 0; i < set.size(); ++i) {
      const double t0 = threadMicros();
      const LinearizedResult r = linearizedQuality(set[i], Measure::Q1, lo);
      us.push_back(threadMicros() - t0);
      if (exact[i].force_closure) err.push_back(std::abs(r.value - exact[i].value) / exact[i].value);
    }
  }
  state.counters["median_us"] = median(us);
  state.counters["median_rel_err"] = median(err);
  state.counters["max_rel_err"] = err.empty() ? 0.0 : *std::max_element(err.begin(), err.end());
}

BENCHMARK_CAPTURE(BM_Certified, q1_incremental, Measure::Q1, QualityHull::Incremental)
    ->Arg(1000)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Certified, q1_qhull, Measure::Q1, QualityHull::Qhull)
    ->Arg(1000)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Certified, q2_incremental, Measure::Q2, QualityHull::Incremental)
    ->Arg(1000)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Certified, q2_qhull, Measure::Q2, QualityHull::Qhull)
    ->Arg(1000)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CertifiedSoft, q1_soft_incremental, Measure::Q1, QualityHull::Incremental)
    ->Arg(1000)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CertifiedSoft, q2_soft_incremental, Measure::Q2, QualityHull::Incremental)
    ->Arg(1000)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Linearized, q1_4_edges, 4)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Linearized, q1_8_edges, 8)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Linearized, q1_16_edges, 16)->Arg(1000)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

// raygrasp experiment candidates MESH: the paper's Fig. 7, best and worst quality of the best of n
// candidates over many trials, against n.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/pipelines/plan_flow.hpp"
#include "raygrasp/pipelines/plot.hpp"

namespace raygrasp::cli {

namespace {

struct ExperimentArgs {
  std::string mesh, out_dir;
  int trials = 100, max_candidates = 200, step = 10;
  PlanFlowOptions plan;
};

int runCandidatesExperiment(const ExperimentArgs& a) {
  if (a.step < 1 || a.step > a.max_candidates)
    throw InputError("--step: expected 1..--max-candidates, found " + std::to_string(a.step));
  std::error_code ec;
  std::filesystem::create_directories(a.out_dir, ec);
  if (ec || !std::filesystem::is_directory(a.out_dir))
    throw InputError(a.out_dir + ": cannot create output folder (" + ec.message() + ")");
  const TriangleMesh mesh = loadMesh(a.mesh);
  const HandModel hand = HandModel::load(a.plan.hand, a.plan.hand_load);
  PlannerOptions po = a.plan.planner;
  po.num_candidates = a.max_candidates;
  po.max_grasps = 1;
  // Candidate i depends only on (seed, i): the best of the first n candidates of a plan with
  // max_candidates is exactly the result of planning with n candidates and the same seed.
  std::vector<int> ns;
  for (int n = a.step; n <= a.max_candidates; n += a.step) ns.push_back(n);
  std::vector<std::vector<double>> best_of_n(ns.size(), std::vector<double>(a.trials, 0.0));
  const bool progress = isatty(STDERR_FILENO);
  for (int t = 0; t < a.trials; ++t) {
    po.seed = a.plan.planner.seed + static_cast<std::uint64_t>(t);
    const PlanResult r = planGrasps(mesh, hand, po);
    double running = 0.0;
    std::size_t j = 0;
    for (int i = 0; i < a.max_candidates && j < ns.size(); ++i) {
      running = std::max(running, r.candidate_quality[i]);
      if (i + 1 == ns[j]) best_of_n[j++][t] = running;
    }
    if (progress) std::cerr << "\rraygrasp experiment: trial " << t + 1 << "/" << a.trials << std::flush;
  }
  if (progress) std::cerr << "\n";

  std::ostringstream csv;
  csv << "n,best,worst,mean,worst_over_best\n" << std::setprecision(10);
  PlotSeries best{"best of " + std::to_string(a.trials) + " trials", {}, {}, false};
  PlotSeries worst{"worst of " + std::to_string(a.trials) + " trials", {}, {}, false};
  PlotSeries mean{"mean", {}, {}, false};
  for (std::size_t j = 0; j < ns.size(); ++j) {
    const auto& v = best_of_n[j];
    const double b = *std::max_element(v.begin(), v.end()), w = *std::min_element(v.begin(), v.end());
    double m = 0.0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    csv << ns[j] << "," << b << "," << w << "," << m << "," << (b > 0.0 ? w / b : 0.0) << "\n";
    best.x.push_back(ns[j]);
    best.y.push_back(b);
    worst.x.push_back(ns[j]);
    worst.y.push_back(w);
    mean.x.push_back(ns[j]);
    mean.y.push_back(m);
  }
  const std::string dir = std::filesystem::path(a.out_dir).string();
  writeFileAtomic(dir + "/candidates.csv", csv.str());
  PlotOptions plot;
  plot.title = std::filesystem::path(a.mesh).filename().string() + ": quality of the best of n candidates (" +
               hand.name() + ", " + measureName(po.measure) + ")";
  plot.x_label = "candidates n";
  plot.y_label = std::string("quality ") + measureName(po.measure);
  writePlotPng(dir + "/candidates.png", {best, mean, worst}, plot);
  return 0;
}

}  // namespace

void addRotationExperiment(CLI::App& experiment, Action& action);  // cmd_experiment_rotation.cpp (Fig. 4)

void addExperimentCommand(CLI::App& app, Action& action) {
  auto* sub = app.add_subcommand("experiment", "Experiments that reproduce the paper's figures.");
  sub->require_subcommand(1, 1);
  auto* cand = sub->add_subcommand(
      "candidates",
      "Paper Fig. 7: for n = step..max, plan `trials` times (seeds seed, seed+1, ...) and record the best "
      "and worst (and mean) quality of the best of n. Writes DIR/candidates.csv and DIR/candidates.png.");
  auto args = std::make_shared<ExperimentArgs>();
  args->plan.planner.threads = 0;
  cand->add_option("MESH", args->mesh, "object mesh file (metres, z up)")->required();
  cand->add_option("--trials", args->trials, "plans per n (different seeds)")
      ->capture_default_str()
      ->check(countIn(1, 100000));
  cand->add_option("--max-candidates", args->max_candidates, "largest n")
      ->capture_default_str()
      ->check(countIn(1, 1000000));
  cand->add_option("--step", args->step, "n goes step, 2 step, ... max")->capture_default_str()->check(countIn(1, 1000000));
  cand->add_option("--out", args->out_dir, "output folder (created if missing)")->required();
  addPlanFlowOptions(*cand, args->plan);
  cand->callback([&action, args] { action = [args]() -> int { return runCandidatesExperiment(*args); }; });
  addRotationExperiment(*sub, action);
}

}  // namespace raygrasp::cli

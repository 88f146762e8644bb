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
  const TriangleMesh mesh = loadMeshInMetres(a.mesh, a.plan.mesh_scale);
  const HandModel hand = HandModel::load(a.plan.hand, a.plan.hand_load);
  checkGeneratorOptions(hand, a.plan.planner);
  PlannerOptions po = a.plan.planner;
  po.num_candidates = a.max_candidates;
  po.max_grasps = 1;
  // Both generators side by side (issue 14): the one asked for, and the paper's §5 contacts
  // generator as the baseline (alone when it is the one asked for).
  std::vector<Generator> generators{resolveGenerator(po.generator, hand.numFingers())};
  if (generators.front() != Generator::Contacts) generators.push_back(Generator::Contacts);
  // Candidate i depends only on (seed, i): the best of the first n candidates of a plan with
  // max_candidates is exactly the result of planning with n candidates and the same seed.
  std::vector<int> ns;
  for (int n = a.step; n <= a.max_candidates; n += a.step) ns.push_back(n);
  std::vector<std::vector<std::vector<double>>> best_of_n(
      generators.size(), std::vector<std::vector<double>>(ns.size(), std::vector<double>(a.trials, 0.0)));
  const bool progress = isatty(STDERR_FILENO);
  for (std::size_t gi = 0; gi < generators.size(); ++gi) {
    po.generator = generators[gi];
    for (int t = 0; t < a.trials; ++t) {
      po.seed = a.plan.planner.seed + static_cast<std::uint64_t>(t);
      const PlanResult r = planGrasps(mesh, hand, po);
      double running = 0.0;
      std::size_t j = 0;
      for (int i = 0; i < a.max_candidates && j < ns.size(); ++i) {
        running = std::max(running, r.candidate_quality[i]);
        if (i + 1 == ns[j]) best_of_n[gi][j++][t] = running;
      }
      if (progress)
        std::cerr << "\rraygrasp experiment: " << generatorName(generators[gi]) << " trial " << t + 1 << "/" << a.trials
                  << std::flush;
    }
  }
  if (progress) std::cerr << "\n";

  // Columns: n, then best/worst/mean/worst_over_best of the generator asked for (the layout of a
  // single-generator run), then the same prefixed with each further generator's name.
  std::ostringstream csv;
  csv << "n,best,worst,mean,worst_over_best";
  for (std::size_t gi = 1; gi < generators.size(); ++gi) {
    const std::string g = generatorName(generators[gi]);
    csv << "," << g << "_best," << g << "_worst," << g << "_mean," << g << "_worst_over_best";
  }
  csv << "\n" << std::setprecision(10);
  std::vector<PlotSeries> series;
  for (std::size_t gi = 0; gi < generators.size(); ++gi) {
    const std::string g = generatorName(generators[gi]);
    series.push_back({g + ": best of " + std::to_string(a.trials) + " trials", {}, {}, false});
    series.push_back({g + ": mean", {}, {}, false});
    series.push_back({g + ": worst of " + std::to_string(a.trials) + " trials", {}, {}, false});
  }
  for (std::size_t j = 0; j < ns.size(); ++j) {
    csv << ns[j];
    for (std::size_t gi = 0; gi < generators.size(); ++gi) {
      const auto& v = best_of_n[gi][j];
      const double b = *std::max_element(v.begin(), v.end()), w = *std::min_element(v.begin(), v.end());
      double m = 0.0;
      for (double x : v) m += x;
      m /= static_cast<double>(v.size());
      csv << "," << b << "," << w << "," << m << "," << (b > 0.0 ? w / b : 0.0);
      for (int s = 0; s < 3; ++s) series[3 * gi + s].x.push_back(ns[j]);
      series[3 * gi].y.push_back(b);
      series[3 * gi + 1].y.push_back(m);
      series[3 * gi + 2].y.push_back(w);
    }
    csv << "\n";
  }
  const std::string dir = std::filesystem::path(a.out_dir).string();
  writeFileAtomic(dir + "/candidates.csv", csv.str());
  PlotOptions plot;
  plot.title = std::filesystem::path(a.mesh).filename().string() + ": quality of the best of n candidates (" +
               hand.name() + ", " + measureName(po.measure) + ")";
  plot.x_label = "candidates n";
  plot.y_label = std::string("quality ") + measureName(po.measure);
  writePlotPng(dir + "/candidates.png", series, plot);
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
      "and worst (and mean) quality of the best of n, for --generator and the paper's contacts generator side "
      "by side. Writes DIR/candidates.csv and DIR/candidates.png.");
  auto args = std::make_shared<ExperimentArgs>();
  args->plan.planner.threads = 0;
  cand->add_option("MESH", args->mesh, "object mesh file (metres, z up)")->required();
  cand->add_option("--trials", args->trials, "plans per n (different seeds)")
      ->capture_default_str()
      ->check(countIn(1, 100000));
  cand->add_option("--max-candidates", args->max_candidates, "largest n")
      ->capture_default_str()
      ->check(countIn(1, 1000000));
  cand->add_option("--step", args->step, "n goes step, 2 step, ... max")
      ->capture_default_str()
      ->check(countIn(1, 1000000));
  cand->add_option("--out", args->out_dir, "output folder (created if missing)")->required();
  addPlanFlowOptions(*cand, args->plan);
  cand->callback([&action, args] { action = [args]() -> int { return runCandidatesExperiment(*args); }; });
  addRotationExperiment(*sub, action);
}

}  // namespace raygrasp::cli

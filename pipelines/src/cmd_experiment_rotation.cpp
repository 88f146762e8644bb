// raygrasp experiment rotation: the paper's Fig. 4. Q1 of a grasp whose friction cones are
// linearised by 4- and 8-edge pyramids depends on how the pyramids are turned about the contact
// normals; the certified evaluator gives the one true value. For a few seeded random
// force-closure grasps, the pyramids (all contacts together) are turned in S steps over one
// symmetry period 2 pi / k, and the linearised Q1 is written next to the certified interval.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/random.hpp"
#include "raygrasp/grasping/linearized_quality.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/pipelines/plot.hpp"

namespace raygrasp::cli {

namespace {

struct RotationArgs {
  std::string out_dir;
  int grasps = 3;
  int steps = 32;
  int contacts = 4;
  unsigned seed = 1;
  double friction = 0.5;
  double min_quality = 0.05;
};

// n contacts uniformly on a sphere of radius 5 cm with outward normals, lambda = 1 / radius.
Grasp sphereGrasp(SplitMix64& rng, int n, double mu) {
  const double radius = 0.05;
  Grasp grasp;
  grasp.friction = mu;
  grasp.torque_scale = 1.0 / radius;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d d;
    for (int k = 0; k < 3; ++k) d[k] = rng.normal();
    d.normalize();
    grasp.contacts.push_back({radius * d, d});
  }
  return grasp;
}

int runRotationExperiment(const RotationArgs& a) {
  if (!(a.min_quality >= 0.0) || !std::isfinite(a.min_quality))
    throw InputError("--min-quality: expected a finite number >= 0, found " + std::to_string(a.min_quality));
  if (!(a.friction > 0.0) || !std::isfinite(a.friction))
    throw InputError("--friction: expected a finite number > 0, found " + std::to_string(a.friction));
  std::error_code ec;
  std::filesystem::create_directories(a.out_dir, ec);
  if (ec || !std::filesystem::is_directory(a.out_dir))
    throw InputError(a.out_dir + ": cannot create output folder (" + ec.message() + ")");
  const std::string dir = std::filesystem::path(a.out_dir).string();

  SplitMix64 rng(a.seed);
  QualityOptions certified_options;  // default tolerance 1e-4: far finer than the spread
  const bool progress = isatty(STDERR_FILENO);
  std::ostringstream csv;
  csv << std::setprecision(10);
  csv << "grasp,edges,step,rotation_rad,rotation_fraction,linearized_q1,certified_lower,certified_upper,"
         "relative_error\n";
  nlohmann::json summary = nlohmann::json::array();
  std::vector<PlotSeries> series;
  int found = 0, tried = 0;
  const int max_tries = 1000 * a.grasps;
  while (found < a.grasps && tried < max_tries) {
    ++tried;
    const Grasp g = sphereGrasp(rng, a.contacts, a.friction);
    const QualityResult exact = evaluateQuality(g, Measure::Q1, certified_options);
    if (!exact.force_closure || exact.lower < a.min_quality) continue;
    ++found;
    nlohmann::json item;
    item["grasp"] = found;
    item["certified"] = {{"value", exact.value}, {"lower", exact.lower}, {"upper", exact.upper}};
    for (const int k : {4, 8}) {
      PlotSeries s;
      s.label = "grasp " + std::to_string(found) + ", " + std::to_string(k) + " edges";
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int j = 0; j < a.steps; ++j) {
        LinearizedOptions lo_opt;
        lo_opt.edges = k;
        const double period = 2.0 * M_PI / k;
        lo_opt.rotation_rad = period * j / a.steps;
        const LinearizedResult r = linearizedQuality(g, Measure::Q1, lo_opt);
        const double rel = (r.value - exact.value) / exact.value;
        csv << found << "," << k << "," << j << "," << lo_opt.rotation_rad << "," << static_cast<double>(j) / a.steps
            << "," << r.value << "," << exact.lower << "," << exact.upper << "," << rel << "\n";
        s.x.push_back(static_cast<double>(j) / a.steps);
        s.y.push_back(r.value / exact.value);
        lo = std::min(lo, r.value);
        hi = std::max(hi, r.value);
      }
      item[std::to_string(k) + "_edges"] = {{"min", lo},
                                            {"max", hi},
                                            {"spread_relative", (hi - lo) / exact.value},
                                            {"max_error_relative", (exact.value - lo) / exact.value}};
      series.push_back(std::move(s));
    }
    summary.push_back(item);
    if (progress) std::cerr << "\rraygrasp experiment rotation: grasp " << found << "/" << a.grasps << std::flush;
  }
  if (progress) std::cerr << "\n";
  if (found == 0) {
    std::cout << nlohmann::json{{"grasps", 0}, {"tried", tried}}.dump() << "\n";
    return 1;
  }
  PlotSeries one{"certified Q1 (exact cones)", {0.0, 1.0}, {1.0, 1.0}, false};
  series.push_back(one);
  writeFileAtomic(dir + "/rotation.csv", csv.str());
  PlotOptions plot;
  plot.title = "Fig. 4: linearised Q1 under rotation of the pyramids, " + std::to_string(a.contacts) +
               "-contact grasps, mu " + [&] {
                 std::ostringstream os;
                 os << a.friction;
                 return os.str();
               }();
  plot.x_label = "pyramid rotation / symmetry period (2 pi / edges)";
  plot.y_label = "linearised Q1 / certified Q1";
  plot.y_min = 0.0;  // inscribed pyramids never exceed the certified value: the ratio is in [0, 1]
  plot.y_max = 1.1;
  writePlotPng(dir + "/rotation.png", series, plot);
  nlohmann::json out{{"grasps", found}, {"tried", tried}, {"steps", a.steps}, {"results", summary}};
  writeFileAtomic(dir + "/rotation.json", out.dump(2) + "\n");
  std::cout << out.dump() << "\n";
  return 0;
}

}  // namespace

void addRotationExperiment(CLI::App& experiment, Action& action) {
  auto* rot = experiment.add_subcommand(
      "rotation",
      "Paper Fig. 4: Q1 of seeded random force-closure grasps (certified Q1 >= --min-quality) with 4- and 8-edge "
      "pyramids turned (all "
      "contacts together) in --steps steps over one symmetry period, against the certified Q1 on the "
      "exact cones. Writes DIR/rotation.csv, DIR/rotation.png (linearised / certified) and "
      "DIR/rotation.json (per grasp and pyramid: min, max, relative spread).");
  auto args = std::make_shared<RotationArgs>();
  rot->add_option("--grasps", args->grasps, "number of force-closure grasps")
      ->capture_default_str()
      ->check(countIn(1, 1000));
  rot->add_option("--steps", args->steps, "rotation steps per symmetry period")
      ->capture_default_str()
      ->check(countIn(2, 10000));
  rot->add_option("--contacts", args->contacts, "contacts per grasp (random on a 5 cm sphere)")
      ->capture_default_str()
      ->check(countIn(3, 6));
  rot->add_option("--seed", args->seed, "random seed of the grasps")
      ->capture_default_str()
      ->check(countIn(0, 4294967295ULL));
  rot->add_option("--friction", args->friction, "Coulomb friction coefficient mu")->capture_default_str();
  rot->add_option("--min-quality", args->min_quality,
                  "skip grasps whose certified Q1 is below this (near-degenerate grasps, where every "
                  "pyramid gives 0)")
      ->capture_default_str();
  rot->add_option("--out", args->out_dir, "output folder (created if missing)")->required();
  rot->callback([&action, args] { action = [args]() -> int { return runRotationExperiment(*args); }; });
}

}  // namespace raygrasp::cli

// raygrasp quality: certified Q1/Q2 (and task-wrench / gravity) quality of grasp files.
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/grasping/task_wrench.hpp"
#include "raygrasp/pipelines/json_io.hpp"

namespace raygrasp::cli {
namespace {

struct QualityArgs {
  std::string file;
  std::string measure = "both";
  double tolerance = 1e-4;
  int max_iterations = 300;
  std::string tws_file;
  double mass_kg = 0.0;
  std::string gravity = "0,0,-9.81";
  double disturbance = 0.0;
  std::string hull = "incremental";
};

Eigen::Vector3d parseVec3(const std::string& text, const std::string& what) {
  std::string s = text;
  for (char& c : s)
    if (c == ',') c = ' ';
  std::istringstream is(s);
  Eigen::Vector3d v;
  std::string extra;
  if (!(is >> v.x() >> v.y() >> v.z()) || (is >> extra))
    throw InputError(what + ": expected three numbers X,Y,Z, found '" + text + "'");
  return v;
}

int runQuality(const QualityArgs& a, bool have_mass, bool have_gravity) {
  QualityOptions opt;
  opt.tolerance = a.tolerance;
  opt.max_iterations = a.max_iterations;
  std::string hull = a.hull;
  for (char& ch : hull) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  opt.hull = hull == "qhull" ? QualityHull::Qhull : QualityHull::Incremental;
  opt.validate();
  std::vector<Measure> measures;
  if (a.measure == "both") measures = {Measure::Q1, Measure::Q2};
  else measures = {parseMeasure(a.measure)};
  std::optional<TaskWrenchSpace> tws;
  if (!a.tws_file.empty()) tws = readTaskWrenchSpace(a.tws_file);
  if (have_gravity && !have_mass) throw InputError("--gravity needs --mass KG");
  std::optional<GravityLoad> load;
  if (have_mass) {
    GravityLoad l;
    l.mass_kg = a.mass_kg;
    l.gravity_mps2 = parseVec3(a.gravity, "--gravity");
    l.disturbance = a.disturbance;
    l.validate();
    load = l;
  }
  const bool progress = isatty(fileno(stderr));
  int count = 0, any_fc = 0;
  forEachGraspInFile(a.file, [&](const Grasp& g, const std::string&) {
    nlohmann::json out = nlohmann::json::object();
    for (Measure m : measures) {
      const QualityResult r = evaluateQuality(g, m, opt);
      any_fc += r.force_closure;
      out[measureName(m)] = qualityToJson(r);
      if (tws) out["tws"][measureName(m)] = qualityToJson(evaluateTaskQuality(g, m, *tws, opt));
      if (load) out["gravity"][measureName(m)] = gravityToJson(evaluateGravity(g, m, *load, opt));
    }
    std::cout << out.dump() << '\n' << std::flush;
    ++count;
    if (progress && count % 100 == 0) std::cerr << "\rquality: " << count << " grasps" << std::flush;
  });
  if (progress && count >= 100) std::cerr << "\n";
  return any_fc > 0 ? 0 : 1;
}

}  // namespace

void addQualityCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<QualityArgs>();
  auto* sub = app.add_subcommand(
      "quality",
      "Certified Ferrari-Canny quality (exact friction cones) of a grasp JSON file or a JSON Lines "
      "file (one grasp per line, one result line each). Prints JSON on stdout; exit 1 if no grasp "
      "is force-closure.");
  sub->add_option("file", args->file, "grasp JSON (DESIGN.md) or JSON Lines file")->required();
  sub->add_option("--measure", args->measure, "q1 (L1), q2 (L-infinity) or both")
      ->check(CLI::IsMember({"q1", "q2", "both"}, CLI::ignore_case))
      ->capture_default_str();
  sub->add_option("--tolerance", args->tolerance, "stop when (upper - lower) / upper <= REL")->capture_default_str();
  sub->add_option("--max-iterations", args->max_iterations, "refinement steps per evaluation; force_closure means lower > 0 was proven, "
                  "which a small count may leave undone")
      ->capture_default_str()
      ->check(cli::countIn(0, 100000));
  sub->add_option("--hull", args->hull,
                  "6-D hull of the refinement: incremental (the evaluator's own, falls back to Qhull when it "
                  "cannot certify) or qhull (Qhull only, the cross-check)")
      ->check(CLI::IsMember({"incremental", "qhull"}, CLI::ignore_case))
      ->capture_default_str();
  sub->add_option("--tws", args->tws_file,
                  "task wrench space JSON: {\"vertices\": [[6]...]} / {\"ellipsoid\": 6x6} / {\"ball_radius\": r}; "
                  "adds the largest s with s*TWS inside the GWS");
  auto* mass = sub->add_option("--mass", args->mass_kg, "object mass in kg (torque_origin = centre of mass); adds a gravity block");
  auto* grav = sub->add_option("--gravity", args->gravity, "gravity vector X,Y,Z in m/s^2 in the grasp frame")->capture_default_str();
  sub->add_option("--disturbance", args->disturbance,
                  "disturbance ball radius added to gravity (wrench units); default m*|g|");
  sub->callback([&action, args, mass, grav] {
    const bool have_mass = mass->count() > 0, have_gravity = grav->count() > 0;
    action = [args, have_mass, have_gravity]() -> int { return runQuality(*args, have_mass, have_gravity); };
  });
}

}  // namespace raygrasp::cli

// raygrasp quality: certified Q1/Q2 (and task-wrench / gravity) quality of grasp files.
#include <unistd.h>

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/grasping/linearized_quality.hpp"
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
  std::string contact_model = "file";
  double torsional_friction_m = 0.0;
  int threads = 1;
  int linearized_edges = 0;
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

// --contact-model / --torsional-friction applied to one grasp of the file.
struct ContactOverride {
  enum class Mode { File, Point, Soft } mode = Mode::File;
  bool has_gamma = false;
  double gamma_m = 0.0;

  Grasp apply(Grasp g, const std::string& source) const {
    if (has_gamma) {
      g.torsional_friction_m = gamma_m;
      for (Contact& c : g.contacts) c.torsional_friction_m.reset();
    }
    if (mode == Mode::File) return g;
    g.contact_model = mode == Mode::Soft ? ContactModel::Soft : ContactModel::Point;
    for (Contact& c : g.contacts) c.model.reset();
    if (mode == Mode::Soft)
      for (int i = 0; i < static_cast<int>(g.contacts.size()); ++i)
        if (!(contactTorsionalFriction_m(g, i) > 0.0))
          throw InputError("--contact-model soft: " + source + " contacts[" + std::to_string(i) +
                           "] has no torsional_friction > 0 (give --torsional-friction M)");
    return g;
  }
};

ContactOverride parseOverride(const QualityArgs& a, bool have_gamma) {
  ContactOverride o;
  std::string m = a.contact_model;
  for (char& ch : m) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (m == "file")
    o.mode = ContactOverride::Mode::File;
  else
    o.mode = parseContactModel(m, "--contact-model") == ContactModel::Soft ? ContactOverride::Mode::Soft
                                                                           : ContactOverride::Mode::Point;
  if (have_gamma) {
    if (!std::isfinite(a.torsional_friction_m) || a.torsional_friction_m < 0.0) {
      std::ostringstream os;
      os << "--torsional-friction must be a finite number >= 0 (metres), found " << a.torsional_friction_m;
      throw InputError(os.str());
    }
    o.has_gamma = true;
    o.gamma_m = a.torsional_friction_m;
  }
  return o;
}

// One grasp of the file in flight: its input, then its output line or the exception it raised.
struct Slot {
  Grasp grasp;
  std::string source;
  std::string line;
  bool force_closure = false;
  std::exception_ptr error;
};

int runQuality(const QualityArgs& a, bool have_mass, bool have_gravity, bool have_gamma) {
  QualityOptions opt;
  opt.tolerance = a.tolerance;
  opt.max_iterations = a.max_iterations;
  std::string hull = a.hull;
  for (char& ch : hull) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  opt.hull = hull == "qhull" ? QualityHull::Qhull : QualityHull::Incremental;
  opt.validate();
  const ContactOverride contact = parseOverride(a, have_gamma);
  std::vector<Measure> measures;
  if (a.measure == "both")
    measures = {Measure::Q1, Measure::Q2};
  else
    measures = {parseMeasure(a.measure)};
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
  if (a.linearized_edges > 0 && a.linearized_edges < 3)
    throw InputError("--linearized: expected 0 (off) or K >= 3 pyramid edges, found " +
                     std::to_string(a.linearized_edges));
  if (a.linearized_edges > 0 && (tws || load))
    throw InputError("--linearized: not with --tws or --mass (plain Q1/Q2 only)");
  LinearizedOptions lin;
  lin.edges = a.linearized_edges;

  // One output line per grasp, built without a JSON document in the common case (the same bytes
  // as nlohmann's dump of {"contact_model"?, "q1"?, "q2"?}: keys in sorted order).
  const auto evaluate = [&](Slot& s) {
    try {
      const Grasp g = contact.apply(std::move(s.grasp), s.source);
      std::string& o = s.line;
      o.clear();
      const bool soft = hasSoftContact(g);
      if (a.linearized_edges > 0 || tws || load) {
        nlohmann::json out = nlohmann::json::object();
        if (soft) out["contact_model"] = "soft";
        for (Measure m : measures) {
          if (a.linearized_edges > 0) {
            const LinearizedResult r = linearizedQuality(g, m, lin);
            s.force_closure = s.force_closure || r.value > 0.0;
            out[measureName(m)] = {{"value", r.value}, {"hull_ok", r.hull_ok}, {"linearized_edges", lin.edges}};
            continue;
          }
          const QualityResult r = evaluateQuality(g, m, opt);
          s.force_closure = s.force_closure || r.force_closure;
          out[measureName(m)] = qualityToJson(r);
          if (tws) out["tws"][measureName(m)] = qualityToJson(evaluateTaskQuality(g, m, *tws, opt));
          if (load) out["gravity"][measureName(m)] = gravityToJson(evaluateGravity(g, m, *load, opt));
        }
        o = out.dump();
      } else {
        o.push_back('{');
        if (soft) o.append("\"contact_model\":\"soft\",");
        for (size_t k = 0; k < measures.size(); ++k) {
          const QualityResult r = evaluateQuality(g, measures[k], opt);
          s.force_closure = s.force_closure || r.force_closure;
          if (k) o.push_back(',');
          o.push_back('"');
          o.append(measureName(measures[k]));
          o.append("\":");
          appendQualityJson(&o, r);
        }
        o.push_back('}');
      }
      o.push_back('\n');
    } catch (...) {
      s.error = std::current_exception();
    }
  };

  // Grasps are read in order and evaluated in batches (in parallel with --threads); each batch is
  // written in input order and flushed, and an error stops the output at the grasp that raised it
  // (the earlier grasps' lines are all written first), as a one-grasp-at-a-time loop would.
  // At most the cores TBB sees (asking an arena for more workers makes TBB warn on stderr).
  const int cores = std::max(1, tbb::info::default_concurrency());
  const int threads = a.threads > 0 ? std::min(a.threads, cores) : cores;
  std::unique_ptr<tbb::task_arena> arena;
  if (threads > 1) arena = std::make_unique<tbb::task_arena>(threads);
  const size_t batch_size = threads > 1 ? 64 * static_cast<size_t>(threads) : 64;
  std::vector<Slot> batch(batch_size);
  size_t pending = 0;
  const bool progress = isatty(fileno(stderr));
  int count = 0, any_fc = 0;
  std::string buffer;
  const auto flush = [&]() {
    if (arena) {
      arena->execute([&] {
        tbb::parallel_for(tbb::blocked_range<size_t>(0, pending, 1), [&](const tbb::blocked_range<size_t>& r) {
          for (size_t i = r.begin(); i != r.end(); ++i) evaluate(batch[i]);
        });
      });
    } else {
      for (size_t i = 0; i < pending; ++i) evaluate(batch[i]);
    }
    buffer.clear();
    std::exception_ptr error;
    for (size_t i = 0; i < pending && !error; ++i) {
      Slot& s = batch[i];
      if (s.error) {
        error = s.error;
        break;
      }
      buffer += s.line;
      any_fc += s.force_closure;
      ++count;
      if (progress && count % 100 == 0) std::cerr << "\rquality: " << count << " grasps" << std::flush;
    }
    std::cout.write(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    std::cout.flush();
    for (size_t i = 0; i < pending; ++i) {
      batch[i].error = nullptr;
      batch[i].force_closure = false;
    }
    pending = 0;
    if (error) std::rethrow_exception(error);
  };
  try {
    forEachGraspInFile(a.file, [&](const Grasp& g, const std::string& source) {
      Slot& s = batch[pending++];
      s.grasp = g;
      s.source = source;
      if (pending == batch.size()) flush();
    });
  } catch (const InputError&) {
    flush();  // the grasps before the bad one, then its error
    throw;
  }
  flush();
  if (progress && count >= 100) std::cerr << "\n";
  return any_fc > 0 ? 0 : 1;
}

}  // namespace

void addQualityCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<QualityArgs>();
  auto* sub =
      app.add_subcommand("quality",
                         "Certified Ferrari-Canny quality (exact friction cones) of a grasp JSON file or a JSON Lines "
                         "file (one grasp per line, one result line each). Prints JSON on stdout; exit 1 if no grasp "
                         "is force-closure.");
  sub->add_option("file", args->file, "grasp JSON (DESIGN.md) or JSON Lines file")->required();
  sub->add_option("--measure", args->measure, "q1 (L1), q2 (L-infinity) or both")
      ->check(CLI::IsMember({"q1", "q2", "both"}, CLI::ignore_case))
      ->capture_default_str();
  sub->add_option("--tolerance", args->tolerance, "stop when (upper - lower) / upper <= REL")->capture_default_str();
  sub->add_option("--max-iterations", args->max_iterations,
                  "refinement steps per evaluation; force_closure means lower > 0 was proven, "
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
  auto* mass = sub->add_option("--mass", args->mass_kg,
                               "object mass in kg (torque_origin = centre of mass); adds a gravity block");
  auto* grav = sub->add_option("--gravity", args->gravity, "gravity vector X,Y,Z in m/s^2 in the grasp frame")
                   ->capture_default_str();
  sub->add_option("--disturbance", args->disturbance,
                  "disturbance ball radius added to gravity (wrench units); default m*|g|");
  sub->add_option("--contact-model", args->contact_model,
                  "file (as each grasp says), point (friction cones only: the paper's model) or soft (cones plus "
                  "torsional friction |tau_n| <= gamma f_n about each normal)")
      ->check(CLI::IsMember({"file", "point", "soft"}, CLI::ignore_case))
      ->capture_default_str();
  auto* gamma = sub->add_option("--torsional-friction", args->torsional_friction_m,
                                "gamma in metres for every soft contact (replaces the file's)");
  sub->add_option("--threads", args->threads,
                  "grasps of a JSON Lines file evaluated in parallel (0 = all cores); output stays in input order")
      ->capture_default_str()
      ->check(cli::countIn(0, 1024));
  sub->add_option("--linearized", args->linearized_edges,
                  "uncertified baseline instead (GraspIt!-style): Qhull on K-edge pyramids, {\"value\",\"hull_ok\"} "
                  "per measure; 0 = off")
      ->check(cli::countIn(0, 64));
  sub->callback([&action, args, mass, grav, gamma] {
    const bool have_mass = mass->count() > 0, have_gravity = grav->count() > 0, have_gamma = gamma->count() > 0;
    action = [args, have_mass, have_gravity, have_gamma]() -> int {
      return runQuality(*args, have_mass, have_gravity, have_gamma);
    };
  });
}

}  // namespace raygrasp::cli

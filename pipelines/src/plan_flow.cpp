// The mesh -> grasps flow shared by `raygrasp plan`, `raygrasp run` and `raygrasp experiment`.
#include "raygrasp/pipelines/plan_flow.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "cli_checks.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/pipelines/json_io.hpp"
#include "raygrasp/pipelines/render.hpp"

namespace raygrasp {

namespace {
std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

void PlanFlowOptions::setMeasure(const std::string& name) {
  const std::string m = lower(name);
  if (m == "q1")
    planner.measure = Measure::Q1;
  else if (m == "q2")
    planner.measure = Measure::Q2;
  else
    throw InputError("--measure: expected q1 or q2, found '" + name + "'");
}

void PlanFlowOptions::setGenerator(const std::string& name) {
  try {
    planner.generator = parseGenerator(name);
  } catch (const InputError&) {
    throw InputError("--generator: expected approach, antipodal, contacts or default, found '" + name + "'");
  }
}

void PlanFlowOptions::setContactModel(const std::string& name) {
  std::string m = name;
  for (char& c : m) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (m == "auto")
    planner.contact_model.reset();
  else
    planner.contact_model = parseContactModel(name, "--contact-model");
}

void PlanFlowOptions::setSupport(const std::string& spec) {
  const std::string s = lower(spec);
  if (s == "auto") {
    planner.support.mode = SupportMode::Auto;
    return;
  }
  if (s == "none") {
    planner.support.mode = SupportMode::None;
    return;
  }
  std::istringstream is(spec);
  double a, b, c, d;
  std::string rest;
  if (!(is >> a >> b >> c >> d) || (is >> rest) || !std::isfinite(a) || !std::isfinite(b) || !std::isfinite(c) ||
      !std::isfinite(d) || !(Eigen::Vector3d(a, b, c).norm() > 0.0))
    throw InputError(
        "--support: expected auto, none or \"a b c d\" (plane a x + b y + c z + d = 0, (a,b,c) "
        "non-zero, pointing up), found '" +
        spec + "'");
  planner.support.mode = SupportMode::Plane;
  planner.support.plane_W = Plane::fromCoefficients(a, b, c, d);
}

nlohmann::json planResultToJson(const PlanResult& r, const std::string& mesh_name, const std::string& hand_name,
                                const PlannerOptions& o) {
  using nlohmann::json;
  json out;
  out["mesh"] = mesh_name;
  out["hand"] = hand_name;
  out["measure"] = measureName(o.measure);
  out["seed"] = o.seed;
  out["generator"] = generatorName(r.generator);
  out["friction"] = o.friction;
  out["torque_origin"] = vec3ToJson(r.torque_origin);
  out["torque_scale"] = r.torque_scale;
  const MeshProperties& p = r.mesh_properties;
  out["mesh_properties"] = {{"closed", p.closed},
                            {"area_m2", p.area_m2},
                            {"volume_m3", p.volume_m3},
                            {"center_of_mass", vec3ToJson(p.center_of_mass)},
                            {"bbox_min", vec3ToJson(p.bbox_min)},
                            {"bbox_max", vec3ToJson(p.bbox_max)},
                            {"max_radius_m", p.max_radius_m}};
  if (r.has_support) {
    out["support"] = planeToJson(r.support_W);
    out["support"]["mode"] = o.support.mode == SupportMode::Auto ? "auto" : "plane";
  } else
    out["support"] = {{"mode", "none"}};
  // Soft contacts (the hand's pads): the model and gamma every grasp below carries. Point-contact
  // plans keep the original keys only.
  if (!r.grasps.empty() && r.grasps.front().contact_model == ContactModel::Soft) {
    out["contact_model"] = contactModelName(ContactModel::Soft);
    out["torsional_friction"] = r.grasps.front().torsional_friction_m;
  }
  json grasps = json::array();
  for (const PlannedGrasp& g : r.grasps) {
    json jg = graspToJson(g.grasp());
    json q = qualityToJson(g.quality);
    q["measure"] = measureName(o.measure);
    jg["quality"] = q;
    json rob = json::array(), comp = json::array(), moved = json::array(), tris = json::array();
    for (const PlannedContact& c : g.contacts) {
      rob.push_back(c.robustness);
      comp.push_back(c.completed);
      moved.push_back(c.moved);
      tris.push_back(c.triangle);
    }
    // Per contact, also inside each contact object, so either layout can be read.
    for (std::size_t i = 0; i < g.contacts.size() && i < jg["contacts"].size(); ++i) {
      jg["contacts"][i]["robustness"] = g.contacts[i].robustness;
      jg["contacts"][i]["completed"] = g.contacts[i].completed;
      if (!g.contacts[i].link.empty()) jg["contacts"][i]["link"] = g.contacts[i].link;
    }
    jg["robustness"] = rob;
    jg["completed"] = comp;
    jg["moved"] = moved;
    jg["triangles"] = tris;
    json X = json::array();
    for (int i = 0; i < 4; ++i) {
      json row = json::array();
      for (int j = 0; j < 4; ++j) row.push_back(g.X_WH.matrix()(i, j));
      X.push_back(row);
    }
    jg["X_WH"] = X;
    json ja = json::array();
    for (const Eigen::VectorXd& q_f : g.joint_angles)
      ja.push_back(std::vector<double>(q_f.data(), q_f.data() + q_f.size()));
    jg["joint_angles"] = ja;
    jg["candidate"] = g.candidate;
    json fingers = json::array();
    for (const PlannedContact& c : g.contacts) fingers.push_back(c.finger);
    jg["fingers"] = fingers;
    if (!g.preshape.empty()) jg["preshape"] = g.preshape;
    if (g.contacts.size() == 2) jg["antipodal_margin_rad"] = g.antipodal_margin_rad;
    grasps.push_back(jg);
  }
  out["grasps"] = grasps;
  const PlannerStats& s = r.stats;
  out["stats"] = {{"candidates", s.candidates},
                  {"accepted", s.accepted},
                  {"rejected",
                   {{"generation_failed", s.generation_failed},
                    {"spread", s.spread},
                    {"support", s.support},
                    {"reach", s.reach},
                    {"collision", s.collision},
                    {"not_force_closure", s.not_force_closure},
                    {"approach", s.approach},
                    {"friction_cone", s.friction_cone},
                    {"palm_collision", s.palm_collision},
                    {"few_contacts", s.few_contacts},
                    {"off_object", s.off_object}}},
                  {"rays_cast", s.rays_cast}};
  out["timing"] = {{"threads", o.threads},
                   {"setup_s", s.setup_s},
                   {"generation_s", s.generation_s},
                   {"robust_placement_s", s.robust_s},
                   {"filters_s", s.filter_s},
                   {"collision_s", s.collision_s},
                   {"quality_s", s.quality_s},
                   {"refine_quality_s", s.refine_s},
                   {"candidates_wall_s", s.loop_wall_s},
                   {"total_wall_s", s.total_wall_s}};
  return out;
}

void checkGeneratorOptions(const HandModel& hand, const PlannerOptions& planner) {
  const auto names = hand.preshapeNames();
  if (!planner.preshape.empty() && std::find(names.begin(), names.end(), planner.preshape) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InputError("--preshape: hand '" + hand.name() + "' has no preshape '" + planner.preshape +
                     "' (expected one of: " + list + ")");
  }
  if (planner.generator == Generator::Antipodal && hand.numFingers() != 2)
    throw InputError("--generator: antipodal needs a two-finger hand, '" + hand.name() + "' has " +
                     std::to_string(hand.numFingers()) + " fingers");
}

PlanFlowResult runPlanFlowOnMesh(const TriangleMesh& mesh_W, const std::string& mesh_name,
                                 const PlanFlowOptions& options, const MeshRepairReport* repair) {
  options.planner.validate();
  const HandModel hand = HandModel::load(options.hand, options.hand_load);
  checkGeneratorOptions(hand, options.planner);
  const PlanResult plan = planGrasps(mesh_W, hand, options.planner);
  PlanFlowResult res;
  res.output = planResultToJson(plan, mesh_name, hand.name(), options.planner);
  addRobotGraspFields(res.output["grasps"], plan.grasps, hand, options.robot, "object");
  if (repair)
    res.output["mesh_repair"] = {{"needed", repair->needed},
                                 {"points_merged", repair->points_merged},
                                 {"faces_removed", repair->faces_removed},
                                 {"points_duplicated", repair->points_duplicated},
                                 {"oriented", repair->oriented},
                                 {"flipped", repair->flipped},
                                 {"closed_after", repair->closed_after},
                                 {"summary", repair->summary()}};
  if (plan.grasps.empty()) {
    res.exit_status = 1;
    res.reason = "no grasp found on " + mesh_name + ": " + plan.summary();
  }
  // Pictures first: an unwritable picture path fails before the JSON lands.
  if (!options.render_path.empty() || !options.scene_ply_path.empty()) {
    const std::vector<RenderGrasp> pictures = renderGraspsOf(plan.grasps, hand, 3);
    if (!options.render_path.empty()) {
      RenderOptions ro;
      ro.title = mesh_name + "  (" + hand.name() + ", " + measureName(options.planner.measure) + ")";
      renderGraspPng(options.render_path, mesh_W, pictures, ro);
    }
    if (!options.scene_ply_path.empty()) writeScenePly(options.scene_ply_path, mesh_W, pictures);
  }
  if (!options.out_path.empty()) writeFileAtomic(options.out_path, res.output.dump(2) + "\n");
  return res;
}

std::vector<RenderGrasp> renderGraspsOf(const std::vector<PlannedGrasp>& grasps, const HandModel& hand, int max_grasps,
                                        const std::string& label_prefix) {
  std::vector<RenderGrasp> out;
  for (std::size_t i = 0; i < grasps.size() && (max_grasps <= 0 || static_cast<int>(i) < max_grasps); ++i) {
    const PlannedGrasp& g = grasps[i];
    RenderGrasp rg;
    for (const PlannedContact& c : g.contacts)
      rg.contacts.push_back({c.contact.position, c.contact.normal, c.completed});
    rg.friction = g.friction;
    rg.quality = g.quality.value;
    rg.quality_lower = g.quality.lower;
    rg.quality_upper = g.quality.upper;
    rg.soft = hasSoftContact(g.grasp());
    rg.label = label_prefix + (i == 0 ? "best" : "#" + std::to_string(i + 1));
    // Two contacts: the antipodal margin too (two point contacts have Q = 0 and rank by it).
    if (g.contacts.size() == 2)
      rg.label += " (antipodal margin " +
                  std::to_string(static_cast<int>(std::lround(g.antipodal_margin_rad * 180.0 / kPi))) + " deg)";
    if (!g.joint_angles.empty()) {
      HandPose pose;
      pose.reachable = true;
      pose.X_WH = g.X_WH;
      pose.joint_angles = g.joint_angles;
      rg.hand_W = posedHandMesh(hand, pose);
    }
    out.push_back(std::move(rg));
  }
  return out;
}

TriangleMesh loadMeshInMetres(const std::string& mesh_path, double mesh_scale) {
  if (!(mesh_scale > 0) || !std::isfinite(mesh_scale))
    throw InputError("--mesh-scale must be a finite number > 0 (metres per unit), found " + std::to_string(mesh_scale));
  TriangleMesh mesh = loadMesh(mesh_path);
  if (mesh_scale != 1.0)
    for (Eigen::Vector3d& v : mesh.vertices) v *= mesh_scale;
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : mesh.vertices) box.extend(v);
  const double diagonal_m = box.isEmpty() ? 0.0 : box.diagonal().norm();
  if (diagonal_m > kMaxMeshDiagonal_m) {
    char size[64];
    std::snprintf(size, sizeof size, "%.4g", diagonal_m);
    throw InputError(mesh_path + ": the mesh is " + size +
                     " m across (bounding-box diagonal), larger than any object a hand grasps; raygrasp reads "
                     "metres: for a mesh in millimetres pass --mesh-scale 0.001");
  }
  return mesh;
}

PlanFlowResult runPlanFlow(const std::string& mesh_path, const PlanFlowOptions& options) {
  // Scaled before the repair, whose tolerances are in metres.
  TriangleMesh mesh = loadMeshInMetres(mesh_path, options.mesh_scale);
  const MeshRepairReport repair = repairMesh(mesh, mesh_path);
  return runPlanFlowOnMesh(mesh, mesh_path, options, &repair);
}

void addPlanFlowOptions(CLI::App& app, PlanFlowOptions& o) {
  app.add_option("--hand", o.hand,
                 "hand: built-in name (dlr4, three_finger, parallel_jaw, franka_hand) or a hand YAML file")
      ->capture_default_str();
  app.add_option("--package-path", o.hand_load.package_paths,
                 "folder holding ROS packages, for the package:// meshes of a hand's URDF (repeatable; searched "
                 "before ROS_PACKAGE_PATH)");
  addRobotGraspOptions(app, o.robot, false);
  app.add_option("--mesh-scale", o.mesh_scale,
                 "metres per unit of the mesh file's coordinates (0.001: a CAD export in millimetres); outputs are "
                 "in metres")
      ->capture_default_str();
  app.add_option("--candidates", o.planner.num_candidates, "number of grasp candidates n (best of n)")
      ->capture_default_str()
      ->check(cli::countIn(1, 10000000));
  app.add_option("--seed", o.planner.seed, "random seed; the result depends only on it, never on --threads")
      ->capture_default_str()
      ->check(cli::seedValue());
  app.add_option("--threads", o.planner.threads, "worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(cli::countIn(0, 1024));
  app.add_option_function<std::string>(
         "--measure", [&o](const std::string& s) { o.setMeasure(s); },
         "grasp quality: q1 (sum of normal forces <= 1, default) or q2 (each normal force <= 1)")
      ->default_str("q1");
  app.add_option("--friction", o.planner.friction, "Coulomb friction coefficient mu")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 10.0));
  app.add_option_function<std::string>(
         "--contact-model", [&o](const std::string& s) { o.setContactModel(s); },
         "auto (soft when the hand's YAML gives pad_contact_radius_m, else point), point (friction cones only: "
         "the paper) or soft (plus torsional friction gamma = (2/3) mu a of the pad patch radius a)")
      ->default_str("auto");
  app.add_option_function<std::string>(
         "--support", [&o](const std::string& s) { o.setSupport(s); },
         "supporting surface: auto (the mesh's lowest z, normal +z), none, or \"a b c d\" (plane "
         "ax+by+cz+d=0, normal (a,b,c) pointing up); contacts within the pad radius of it are rejected")
      ->default_str("auto");
  app.add_flag_callback(
      "--no-robust", [&o] { o.planner.robust_placement = false; },
      "do not move contacts toward smoother surface (robustness is still reported)");
  app.add_option("--robust-radius", o.planner.robust_radius_m,
                 "robust placement circle radius r in metres (default: the hand's pad radius)");
  app.add_option("--robust-height", o.planner.robust_height_m,
                 "robust placement circle height h in metres (default: the hand's pad radius)");
  app.add_option("--max-grasps", o.planner.max_grasps, "grasps kept in the output, best first (0 = all)")
      ->capture_default_str()
      ->check(cli::countIn(0, 10000000));
  app.add_flag_callback(
      "--no-collision", [&o] { o.planner.check_collision = false; },
      "skip hand pose and collision filters (contacts only)");
  app.add_option_function<std::string>(
         "--generator", [&o](const std::string& s) { o.setGenerator(s); },
         "candidate generator: approach (hand first: approach along a surface normal in a preshape and close the "
         "fingers; default for 3+ fingers), antipodal (antipodal pairs, the open jaw closed across them; default "
         "for two fingers) or contacts (the paper's section 5 ray-cast contacts)")
      ->default_str("default");
  app.add_option("--preshape", o.planner.preshape,
                 "hand-first generators: start every candidate from this preshape of the hand YAML (default: drawn "
                 "among all of the hand's preshapes)");
}

}  // namespace raygrasp

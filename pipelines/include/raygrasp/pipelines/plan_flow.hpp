#pragma once
// The mesh -> grasps flow: load a mesh, plan grasps for a hand (grasping/planner.hpp), build the
// output JSON and optionally write it and a picture. Called by `raygrasp plan`, by the dataset
// runner (`raygrasp run`) and by `raygrasp experiment candidates`.

#include <nlohmann/json.hpp>
#include <string>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/mesh_repair.hpp"
#include "raygrasp/grasping/planner.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/pipelines/grasp_output.hpp"
#include "raygrasp/pipelines/render.hpp"

namespace CLI {
class App;
}

namespace raygrasp {

struct PlanFlowOptions {
  std::string hand = "dlr4";   ///< built-in hand name or hand YAML file
  PlannerOptions planner;      ///< candidates, seed, threads, measure, friction, support, ...
  std::string out_path;        ///< grasps JSON (atomic); empty: not written (caller prints)
  std::string render_path;     ///< PNG picture of the best grasp; empty: none
  std::string scene_ply_path;  ///< PLY scene (object + hands + contacts + cones); empty: none
  HandLoadOptions hand_load;   ///< where a hand file's meshes are found (--package-path)
  RobotGraspOptions robot;     ///< the moveit_msgs/Grasp fields of each grasp (--frame-id)
  /// Metres per unit of the mesh file's coordinates (--mesh-scale; 0.001: a CAD export in
  /// millimetres). The mesh is scaled on load; every output is in metres.
  double mesh_scale = 1.0;

  /// "q1" | "q2" (case-insensitive); InputError otherwise.
  void setMeasure(const std::string& name);
  /// "approach" | "antipodal" | "contacts" | "default" (case-insensitive); InputError naming
  /// --generator otherwise.
  void setGenerator(const std::string& name);
  /// "auto" (from the hand) | "point" | "soft" (case-insensitive); InputError otherwise.
  void setContactModel(const std::string& name);
  /// "auto" | "none" | "a b c d" (plane a x + b y + c z + d = 0, (a,b,c) pointing away from the
  /// solid side; normalised). InputError otherwise.
  void setSupport(const std::string& spec);
};

struct PlanFlowResult {
  int exit_status = 0;  ///< 0: grasps found; 1: ran, no candidate survived (see reason)
  std::string reason;   ///< one line, why exit_status is 1
  /// {"mesh", "hand", "measure", "seed", "grasps": [...best first...], "stats": {...},
  ///  "timing": {...}}. Each grasp holds graspToJson keys (a valid `raygrasp quality` input)
  /// plus "quality", "robustness", "completed", "X_WH" (4x4 row-major), "joint_angles",
  /// "candidate" ("antipodal_margin_rad" for two-finger hands), "fingers" (the finger at each
  /// contact) and, from the hand-first generators, "preshape". Top level: "generator" (the one
  /// used) and stats.rejected per stage, the hand-first stages included. With check_collision off no hand
  /// pose is computed: "X_WH" is the identity and "joint_angles" empty. Everything but "timing"
  /// is deterministic for a given seed, whatever the thread count.
  nlohmann::json output;
};

/// Largest object a mesh may describe (bounding-box diagonal after mesh_scale): no hand grasps
/// anything near this size, and a mesh past it is almost always in millimetres.
constexpr double kMaxMeshDiagonal_m = 10.0;

/// loadMesh, its vertices times `mesh_scale` (metres per unit). InputError on a scale that is not
/// finite and > 0, or when the bounding-box diagonal exceeds kMaxMeshDiagonal_m (the message names
/// the file and --mesh-scale).
TriangleMesh loadMeshInMetres(const std::string& mesh_path, double mesh_scale);

/// Loads `mesh_path` (loadMeshInMetres with options.mesh_scale), repairs it when it is not closed and
/// consistently wound (repairMesh; reported under "mesh_repair"), plans and writes the outputs that
/// `options` names. Throws InputError on bad options, unknown hand, or unwritable outputs.
PlanFlowResult runPlanFlow(const std::string& mesh_path, const PlanFlowOptions& options);

/// Same on an already loaded mesh; `mesh_name` goes into the JSON "mesh" field, and `repair`
/// (when given) into "mesh_repair".
PlanFlowResult runPlanFlowOnMesh(const TriangleMesh& mesh_W, const std::string& mesh_name,
                                 const PlanFlowOptions& options, const MeshRepairReport* repair = nullptr);

/// The JSON of a plan result (what runPlanFlow puts in `output`).
nlohmann::json planResultToJson(const PlanResult& result, const std::string& mesh_name, const std::string& hand_name,
                                const PlannerOptions& options);

class HandModel;
/// InputError naming --preshape / --generator when the hand has no such preshape or the
/// generator does not fit the hand (antipodal needs two fingers).
void checkGeneratorOptions(const HandModel& hand, const PlannerOptions& planner);

/// The first `max_grasps` planned grasps (all when <= 0) as pictures' grasps: contacts with their
/// completed flags, friction, quality, label ("best", "#2", ... after `label_prefix`; two-finger
/// grasps add their antipodal margin) and the posed hand mesh when the grasp has a hand pose.
std::vector<RenderGrasp> renderGraspsOf(const std::vector<PlannedGrasp>& grasps, const HandModel& hand, int max_grasps,
                                        const std::string& label_prefix = "");

/// Registers the shared planner options on a CLI11 (sub)command: --hand, --candidates, --seed,
/// --threads, --measure, --friction, --contact-model, --support, --no-robust, --robust-radius, --robust-height,
/// --max-grasps, --no-collision, --generator, --preshape, --package-path, --frame-id. Values land in `options` after
/// parsing (strings are converted by a parse callback, so call nothing else).
void addPlanFlowOptions(CLI::App& app, PlanFlowOptions& options);

}  // namespace raygrasp

#pragma once
// Grasp and quality results as JSON (DESIGN.md "The grasp file"). nlohmann/json is allowed in
// pipelines headers.

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "raygrasp/grasping/grasp.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/grasping/task_wrench.hpp"

namespace raygrasp {

/// A grasp from its JSON object: "friction", "contacts" [{"position","normal"}], optional
/// "torque_origin" (default 0), "torque_scale" (default 1), "contact_model" ("point" default or
/// "soft") and "torsional_friction" (gamma, metres; required by soft contacts); each contact may
/// override the last two. Other keys are ignored. The result
/// is validated (validatedGrasp). Throws InputError "source: what is wrong (expected vs found)".
Grasp graspFromJson(const nlohmann::json& j, const std::string& source);

/// One JSON Lines line as a grasp: the same grasp and the same InputError as
/// graspFromJson(json::parse(line)) (a parse failure: "source: malformed JSON (...)"), through a
/// fast path that builds no JSON document for plain lines.
Grasp graspFromJsonLine(std::string_view line, const std::string& source);

/// A grasp JSON file (one object, possibly spanning several lines) or JSON Lines (one grasp
/// object per non-empty line). InputError names the path (and line for JSON Lines).
std::vector<Grasp> readGraspFile(const std::string& path);

/// Streams the grasps of a file (same formats as readGraspFile) to `fn(grasp, source)` with
/// constant memory for JSON Lines; `source` is "path" or "path:line". A bad line throws
/// InputError after the earlier lines were delivered.
void forEachGraspInFile(const std::string& path,
                        const std::function<void(const Grasp&, const std::string& source)>& fn);

/// [x, y, z].
nlohmann::json vec3ToJson(const Eigen::Vector3d& v);

/// DESIGN.md grasp-file keys: friction, torque_origin, torque_scale, contacts; contact_model and
/// torsional_friction when soft (and per contact when a contact overrides them).
nlohmann::json graspToJson(const Grasp& g);

/// {"value","lower","upper","force_closure","iterations","weakest_direction"}.
nlohmann::json qualityToJson(const QualityResult& r);
/// Appends qualityToJson(r).dump() to *out (the same bytes, without building the document).
void appendQualityJson(std::string* out, const QualityResult& r);

/// A task wrench space: {"vertices": [[6 numbers], ...]} and/or {"ellipsoid": 6x6 rows} and/or
/// {"ball_radius": r} (their Minkowski sum; see TaskWrenchSpace). InputError "source: problem".
TaskWrenchSpace taskWrenchSpaceFromJson(const nlohmann::json& j, const std::string& source);
TaskWrenchSpace readTaskWrenchSpace(const std::string& path);

/// {"resist": quality, "with_disturbance": quality, "disturbance": r,
///  "required_normal_force_N": 1 / resist.lower (null when it cannot be held)}.
nlohmann::json gravityToJson(const GravityResult& r);

}  // namespace raygrasp

#include "raygrasp/pipelines/json_io.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "json_fast.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp {
namespace {

using nlohmann::json;

const char* typeName(const json& j) { return j.type_name(); }

double getNumber(const json& j, const std::string& key, const std::string& source) {
  if (!j.is_number()) {
    throw InputError(source + ": \"" + key + "\" must be a number, found " + typeName(j));
  }
  return j.get<double>();
}

Eigen::Vector3d getVec3(const json& j, const std::string& key, const std::string& source) {
  if (!j.is_array() || j.size() != 3) {
    throw InputError(source + ": \"" + key + "\" must be an array of 3 numbers, found " +
                     (j.is_array() ? "an array of " + std::to_string(j.size()) : std::string(typeName(j))));
  }
  Eigen::Vector3d v;
  for (int k = 0; k < 3; ++k) v[k] = getNumber(j[k], key + "[" + std::to_string(k) + "]", source);
  return v;
}

ContactModel getContactModel(const json& j, const std::string& key, const std::string& source) {
  if (!j.is_string())
    throw InputError(source + ": \"" + key + "\" must be \"point\" or \"soft\", found " + typeName(j));
  return parseContactModel(j.get<std::string>(), source + ": \"" + key + "\"");
}

// Reads the first non-blank line; returns false at end of file.
bool nextNonBlank(std::istream& in, std::string* line, int* line_no) {
  while (std::getline(in, *line)) {
    ++*line_no;
    if (line->find_first_not_of(" \t\r\n") != std::string::npos) return true;
  }
  return false;
}

// The checks after extraction, shared by the nlohmann and the fast path: every soft contact has a
// gamma, then validatedGrasp.
Grasp finishGrasp(Grasp g, bool has_gamma, const std::string& source) {
  for (std::size_t i = 0; i < g.contacts.size(); ++i) {
    const Contact& c = g.contacts[i];
    if (c.model.value_or(g.contact_model) == ContactModel::Soft && !c.torsional_friction_m && !has_gamma)
      throw InputError(source + ": contacts[" + std::to_string(i) +
                       "] is a soft contact without \"torsional_friction\" "
                       "(expected gamma in metres, in the grasp or the contact)");
  }
  try {
    return validatedGrasp(std::move(g));
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what(), e.field());
  }
}

}  // namespace

json vec3ToJson(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json planeToJson(const Plane& p) {
  return {{"equation", kPlaneEquation}, {"normal", vec3ToJson(p.normal)}, {"d", p.d}};
}

Grasp graspFromJson(const json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source + ": expected a grasp JSON object, found " + typeName(j));
  Grasp g;
  if (!j.contains("friction")) throw InputError(source + ": missing \"friction\" (expected a number > 0)");
  g.friction = getNumber(j.at("friction"), "friction", source);
  if (j.contains("torque_origin")) g.torque_origin = getVec3(j.at("torque_origin"), "torque_origin", source);
  if (j.contains("torque_scale")) g.torque_scale = getNumber(j.at("torque_scale"), "torque_scale", source);
  if (j.contains("contact_model")) g.contact_model = getContactModel(j.at("contact_model"), "contact_model", source);
  const bool has_gamma = j.contains("torsional_friction");
  if (has_gamma) g.torsional_friction_m = getNumber(j.at("torsional_friction"), "torsional_friction", source);
  if (!j.contains("contacts")) throw InputError(source + ": missing \"contacts\" (expected an array of contacts)");
  const json& cs = j.at("contacts");
  if (!cs.is_array()) throw InputError(source + ": \"contacts\" must be an array, found " + typeName(cs));
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const std::string key = "contacts[" + std::to_string(i) + "]";
    const json& c = cs[i];
    if (!c.is_object()) throw InputError(source + ": " + key + " must be an object, found " + typeName(c));
    if (!c.contains("position")) throw InputError(source + ": " + key + " is missing \"position\"");
    if (!c.contains("normal")) throw InputError(source + ": " + key + " is missing \"normal\"");
    Contact contact;
    contact.position = getVec3(c.at("position"), key + ".position", source);
    contact.normal = getVec3(c.at("normal"), key + ".normal", source);
    if (c.contains("contact_model"))
      contact.model = getContactModel(c.at("contact_model"), key + ".contact_model", source);
    if (c.contains("torsional_friction"))
      contact.torsional_friction_m = getNumber(c.at("torsional_friction"), key + ".torsional_friction", source);
    g.contacts.push_back(contact);
  }
  return finishGrasp(std::move(g), has_gamma, source);
}

Grasp graspFromJsonLine(std::string_view line, const std::string& source) {
  detail::RawGrasp raw;
  if (detail::fastGraspLine(line, &raw)) return finishGrasp(std::move(raw.grasp), raw.has_gamma, source);
  json item;
  try {
    item = json::parse(line);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e999
    throw InputError(source + ": malformed JSON (" + e.what() + ")");
  }
  return graspFromJson(item, source);
}

void forEachGraspInFile(const std::string& path, const std::function<void(const Grasp&, const std::string&)>& fn) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open grasp file (missing or unreadable)");
  std::string first;
  int line_no = 0;
  if (!nextNonBlank(in, &first, &line_no)) throw InputError(path + ": empty grasp file (expected a grasp JSON object)");
  const int first_line = line_no;
  detail::RawGrasp probe;
  if (detail::fastGraspLine(first, &probe) || !json::parse(first, nullptr, /*allow_exceptions=*/false).is_discarded()) {
    // JSON Lines (or a whole document on its first line): one grasp per non-blank line, streamed.
    std::string line = std::move(first);
    int at = first_line;
    bool have = true;
    while (have) {
      const std::string source = path + ":" + std::to_string(at);
      fn(graspFromJsonLine(line, source), source);
      have = nextNonBlank(in, &line, &line_no);
      at = line_no;
    }
    return;
  }
  // A (pretty-printed) single JSON document.
  std::ostringstream rest;
  rest << first << '\n' << in.rdbuf();
  json doc;
  try {
    doc = json::parse(rest.str());
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e999
    throw InputError(path + ": malformed JSON (" + e.what() + ")");
  }
  if (doc.is_array()) {
    for (std::size_t i = 0; i < doc.size(); ++i) {
      const std::string source = path + "[" + std::to_string(i) + "]";
      fn(graspFromJson(doc[i], source), source);
    }
    return;
  }
  fn(graspFromJson(doc, path), path);
}

std::vector<Grasp> readGraspFile(const std::string& path) {
  std::vector<Grasp> out;
  forEachGraspInFile(path, [&out](const Grasp& g, const std::string&) { out.push_back(g); });
  return out;
}

json graspToJson(const Grasp& g) {
  json cs = json::array();
  for (const Contact& c : g.contacts) {
    json jc = {{"position", vec3ToJson(c.position)}, {"normal", vec3ToJson(c.normal)}};
    if (c.model) jc["contact_model"] = contactModelName(*c.model);
    if (c.torsional_friction_m) jc["torsional_friction"] = *c.torsional_friction_m;
    cs.push_back(std::move(jc));
  }
  json out = {{"friction", g.friction},
              {"torque_origin", vec3ToJson(g.torque_origin)},
              {"torque_scale", g.torque_scale},
              {"contacts", cs}};
  // Point-contact grasps keep the original keys only (files identical to the point-only format).
  if (g.contact_model == ContactModel::Soft) {
    out["contact_model"] = contactModelName(g.contact_model);
    out["torsional_friction"] = g.torsional_friction_m;
  }
  return out;
}

json qualityToJson(const QualityResult& r) {
  json w = json::array();
  for (int k = 0; k < 6; ++k) w.push_back(r.weakest_direction[k]);
  return {{"value", r.value},           {"lower", r.lower},      {"upper", r.upper}, {"force_closure", r.force_closure},
          {"iterations", r.iterations}, {"weakest_direction", w}};
}

TaskWrenchSpace taskWrenchSpaceFromJson(const json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source + ": expected a task wrench space JSON object, found " + typeName(j));
  if (!j.contains("vertices") && !j.contains("ellipsoid") && !j.contains("ball_radius"))
    throw InputError(source + ": expected \"vertices\", \"ellipsoid\" or \"ball_radius\" in the task wrench space");
  TaskWrenchSpace t;
  if (j.contains("vertices")) {
    const json& vs = j.at("vertices");
    if (!vs.is_array() || vs.empty())
      throw InputError(source + ": \"vertices\" must be a non-empty array of 6-vectors");
    for (std::size_t i = 0; i < vs.size(); ++i) {
      const std::string key = "vertices[" + std::to_string(i) + "]";
      if (!vs[i].is_array() || vs[i].size() != 6)
        throw InputError(source + ": " + key + " must be an array of 6 numbers");
      Wrench w;
      for (int k = 0; k < 6; ++k) w[k] = getNumber(vs[i][k], key, source);
      t.vertices.push_back(w);
    }
  }
  if (j.contains("ellipsoid")) {
    const json& e = j.at("ellipsoid");
    if (!e.is_array() || e.size() != 6) throw InputError(source + ": \"ellipsoid\" must be 6 rows of 6 numbers");
    for (int r = 0; r < 6; ++r) {
      if (!e[r].is_array() || e[r].size() != 6)
        throw InputError(source + ": \"ellipsoid\" row " + std::to_string(r) + " must have 6 numbers");
      for (int c = 0; c < 6; ++c) t.ellipsoid(r, c) = getNumber(e[r][c], "ellipsoid", source);
    }
  }
  if (j.contains("ball_radius")) t.ball_radius = getNumber(j.at("ball_radius"), "ball_radius", source);
  try {
    t.validate();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what(), e.field());
  }
  return t;
}

TaskWrenchSpace readTaskWrenchSpace(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open task wrench space file (missing or unreadable)");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for numbers like 1e999
    throw InputError(path + ": malformed JSON (" + e.what() + ")");
  }
  return taskWrenchSpaceFromJson(j, path);
}

json gravityToJson(const GravityResult& r) {
  json out = {{"resist", qualityToJson(r.resist)},
              {"with_disturbance", qualityToJson(r.with_disturbance)},
              {"disturbance", r.disturbance}};
  out["required_normal_force_N"] = r.resist.lower > 0.0 ? json(1.0 / r.resist.lower) : json(nullptr);
  return out;
}

void appendQualityJson(std::string* out, const QualityResult& r) { detail::appendQualityJson(out, r); }

}  // namespace raygrasp

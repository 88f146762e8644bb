// Strict YAML manifest parsing (see manifest.hpp).
#include "raygrasp/pipelines/manifest.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/grasping/planner.hpp"
#include "raygrasp/grasping/grasp.hpp"
#include "raygrasp/hand/hand_model.hpp"

namespace fs = std::filesystem;

namespace raygrasp {
namespace {

const std::set<std::string> kSettingKeys = {"hand",          "candidates",   "seed",        "measure",
                                            "friction",      "render",       "intrinsics",  "generator",
                                            "contact_model", "item_timeout", "sensor_pose", "scale"};

struct Ctx {
  std::string source;    // manifest name for messages
  std::string base_dir;  // relative paths resolve here

  [[noreturn]] void fail(const YAML::Node& node, const std::string& where, const std::string& what) const {
    std::string msg = source;
    if (node.IsDefined() && node.Mark().line >= 0) msg += ":" + std::to_string(node.Mark().line + 1);
    msg += ": ";
    if (!where.empty()) msg += where + ": ";
    throw InputError(msg + what);
  }

  std::string resolve(const std::string& p) const {
    const fs::path path(p);
    if (path.is_absolute() || base_dir.empty()) return path.lexically_normal().string();
    return (fs::path(base_dir) / path).lexically_normal().string();
  }
};

std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar:
      return "'" + n.Scalar() + "'";
    default:
      return "nothing";
  }
}

std::string scalarString(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& key) {
  if (!n.IsScalar() || n.Scalar().empty())
    c.fail(n, where, "'" + key + "' must be a non-empty string, found " + describe(n));
  return n.Scalar();
}

long long scalarInt(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& key, long long lo,
                    long long hi) {
  const std::string expected = "'" + key + "' must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
  if (!n.IsScalar()) c.fail(n, where, expected + ", found " + describe(n));
  const std::string& s = n.Scalar();
  size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
  bool digits = i < s.size();
  for (size_t k = i; k < s.size(); ++k) digits = digits && std::isdigit(static_cast<unsigned char>(s[k]));
  if (!digits) c.fail(n, where, expected + ", found '" + s + "'");
  errno = 0;
  const long long v = std::strtoll(s.c_str(), nullptr, 10);
  if (errno == ERANGE || v < lo || v > hi) c.fail(n, where, expected + ", found " + s);
  return v;
}

double scalarDouble(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& key) {
  const std::string expected = "'" + key + "' must be a finite number > 0";
  if (!n.IsScalar() || n.Scalar().empty()) c.fail(n, where, expected + ", found " + describe(n));
  const std::string& s = n.Scalar();
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v) || !(v > 0)) c.fail(n, where, expected + ", found '" + s + "'");
  return v;
}

bool scalarBool(const Ctx& c, const YAML::Node& n, const std::string& where, const std::string& key) {
  if (n.IsScalar()) {
    const std::string& s = n.Scalar();
    if (s == "true" || s == "True" || s == "TRUE") return true;
    if (s == "false" || s == "False" || s == "FALSE") return false;
  }
  c.fail(n, where, "'" + key + "' must be true or false, found " + describe(n));
}

/// Keys of a mapping, refusing duplicates (yaml-cpp silently keeps one) and non-string keys.
std::vector<std::pair<std::string, YAML::Node>> entries(const Ctx& c, const YAML::Node& map, const std::string& where) {
  std::vector<std::pair<std::string, YAML::Node>> out;
  std::set<std::string> seen;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) c.fail(kv.first, where, "keys must be plain names, found " + describe(kv.first));
    const std::string key = kv.first.Scalar();
    if (!seen.insert(key).second) c.fail(kv.first, where, "duplicate key '" + key + "'");
    out.emplace_back(key, kv.second);
  }
  return out;
}

/// Applies one setting key; false if `key` is not a setting.
bool applySetting(const Ctx& c, ItemSettings& s, const std::string& key, const YAML::Node& v,
                  const std::string& where) {
  if (!kSettingKeys.count(key)) return false;
  if (key == "hand") {
    const std::string h = scalarString(c, v, where, key);
    const bool is_file = h.find('/') != std::string::npos || (h.size() > 5 && h.substr(h.size() - 5) == ".yaml") ||
                         (h.size() > 4 && h.substr(h.size() - 4) == ".yml");
    if (!is_file) {
      // Refused here, like a bad friction: an unknown name would otherwise be a failed item at run time.
      const auto names = HandModel::builtinNames();
      if (std::find(names.begin(), names.end(), h) == names.end()) {
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
        c.fail(v, where,
               "unknown hand '" + h + "' (expected a built-in hand: " + list +
                   ", or a hand YAML file: a path with '/' or ending in .yaml)");
      }
    }
    s.hand = is_file ? c.resolve(h) : h;
  } else if (key == "candidates") {
    s.candidates = static_cast<int>(scalarInt(c, v, where, key, 1, 1000000));
  } else if (key == "seed") {
    s.seed = static_cast<std::uint64_t>(scalarInt(c, v, where, key, 0, 9007199254740991LL));  // 2^53 - 1: exact in JSON
  } else if (key == "measure") {
    std::string m = scalarString(c, v, where, key);
    for (auto& ch : m) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (m != "q1" && m != "q2") c.fail(v, where, "'measure' must be q1 or q2, found '" + v.Scalar() + "'");
    s.measure = parseMeasure(m);
  } else if (key == "friction") {
    s.friction = scalarDouble(c, v, where, key);
    // The planner's range, so an absurd value is a bad manifest, not a failed item at run time.
    if (const std::string e = frictionError(s.friction); !e.empty()) c.fail(v, where, e);
  } else if (key == "contact_model") {
    std::string m = scalarString(c, v, where, key);
    for (auto& ch : m) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (m != "auto" && m != "point" && m != "soft")
      c.fail(v, where, "'contact_model' must be auto, point or soft, found '" + v.Scalar() + "'");
    if (m == "auto")
      s.contact_model.reset();
    else
      s.contact_model = parseContactModel(m, "contact_model");
  } else if (key == "render") {
    s.render = scalarBool(c, v, where, key);
  } else if (key == "generator") {
    const std::string g = scalarString(c, v, where, key);
    try {
      s.generator = parseGenerator(g);
    } catch (const InputError&) {
      c.fail(v, where, "'generator' must be approach, antipodal, contacts or default, found '" + g + "'");
    }
  } else if (key == "intrinsics") {
    s.intrinsics = c.resolve(scalarString(c, v, where, key));
  } else if (key == "sensor_pose") {
    s.sensor_pose = c.resolve(scalarString(c, v, where, key));
  } else if (key == "scale") {
    s.scale = scalarDouble(c, v, where, key);  // metres per unit
  } else if (key == "item_timeout") {
    s.item_timeout_s = scalarDouble(c, v, where, key);
    if (!(s.item_timeout_s <= 1e6))
      c.fail(v, where, "'item_timeout' must be in (0, 1e6] seconds, found '" + v.Scalar() + "'");
  }
  return true;
}

std::string allowedKeys(bool item) {
  std::string s = item ? "id, mesh, scan" : "items";
  for (const auto& k : kSettingKeys) s += ", " + k;
  return s;
}

}  // namespace

const char* itemKindName(ItemKind k) { return k == ItemKind::Mesh ? "mesh" : "scan"; }

bool isSafeItemId(const std::string& id) {
  if (id.empty() || id.size() > 100 || id[0] == '.') return false;
  for (char ch : id)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.')) return false;
  return true;
}

Manifest parseManifest(const std::string& yaml_text, const std::string& source_name, const std::string& base_dir) {
  const Ctx c{source_name, base_dir};
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(source_name + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML (" + e.msg + ")");
  }
  if (!root.IsMap())
    throw InputError(source_name + ": expected a YAML mapping with 'items' (and optional defaults), found " +
                     describe(root));
  Manifest m;
  m.path = source_name;
  YAML::Node items;
  bool has_items = false;
  for (const auto& [key, value] : entries(c, root, "")) {
    if (key == "items") {
      items = value;
      has_items = true;
    } else if (!applySetting(c, m.defaults, key, value, "")) {
      c.fail(value, "", "unknown key '" + key + "' (allowed: " + allowedKeys(false) + ")");
    }
  }
  if (!has_items) c.fail(root, "", "missing 'items' (a list of {id, mesh|scan})");
  if (!items.IsSequence() || items.size() == 0)
    c.fail(items, "", "'items' must be a non-empty list, found " + describe(items));

  std::set<std::string> ids;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const YAML::Node node = items[i];
    std::string where = "item " + std::to_string(i);
    if (!node.IsMap()) c.fail(node, where, "expected a mapping {id, mesh|scan, ...}, found " + describe(node));
    const YAML::Node id_node = node["id"];
    if (!id_node.IsDefined()) c.fail(node, where, "missing 'id'");
    ManifestItem item;
    item.index = i;
    item.id = scalarString(c, id_node, where, "id");
    where += " (id '" + item.id + "')";
    if (!isSafeItemId(item.id))
      c.fail(id_node, where,
             "id is not a safe file name (expected 1..100 characters from A-Z a-z 0-9 _ . -, "
             "not starting with '.')");
    if (!ids.insert(item.id).second) c.fail(id_node, where, "duplicate id '" + item.id + "'");
    item.settings = m.defaults;
    bool has_source = false;
    for (const auto& [key, value] : entries(c, node, where)) {
      if (key == "id") continue;
      if (key == "mesh" || key == "scan") {
        if (has_source) c.fail(value, where, "has both 'mesh' and 'scan' (expected exactly one)");
        has_source = true;
        item.kind = key == "mesh" ? ItemKind::Mesh : ItemKind::Scan;
        item.source = scalarString(c, value, where, key);
        item.path = c.resolve(item.source);
      } else if (!applySetting(c, item.settings, key, value, where)) {
        c.fail(value, where, "unknown key '" + key + "' (allowed: " + allowedKeys(true) + ")");
      }
    }
    if (!has_source) c.fail(node, where, "needs 'mesh' or 'scan' (a file path relative to the manifest)");
    m.items.push_back(std::move(item));
  }
  return m;
}

Manifest loadManifest(const std::string& path) {
  const std::string text = readFile(path);
  const fs::path p(path);
  return parseManifest(text, path, p.has_parent_path() ? p.parent_path().string() : std::string("."));
}

Shard parseShard(const std::string& text) {
  const std::string expected = "--shard: expected K/N with integers 0 <= K < N (K is 0-based), found '" + text + "'";
  const auto slash = text.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 >= text.size()) throw InputError(expected);
  auto parse = [&](const std::string& s) {
    if (s.empty() || s.size() > 9) throw InputError(expected);
    for (char ch : s)
      if (!std::isdigit(static_cast<unsigned char>(ch))) throw InputError(expected);
    return std::stoi(s);
  };
  Shard sh;
  sh.index = parse(text.substr(0, slash));
  sh.count = parse(text.substr(slash + 1));
  if (sh.count < 1 || sh.index >= sh.count) throw InputError(expected);
  return sh;
}

std::vector<std::size_t> shardIndices(std::size_t n, const Shard& shard) {
  RAYGRASP_CHECK(shard.count >= 1 && shard.index >= 0 && shard.index < shard.count, "bad shard");
  std::vector<std::size_t> out;
  for (std::size_t i = static_cast<std::size_t>(shard.index); i < n; i += static_cast<std::size_t>(shard.count))
    out.push_back(i);
  return out;
}

}  // namespace raygrasp

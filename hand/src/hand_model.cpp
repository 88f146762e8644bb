// Loading and validating hand descriptions: URDF (urdfdom) + YAML sidecar (yaml-cpp).
#include "raygrasp/hand/hand_model.hpp"

#include <yaml-cpp/yaml.h>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "embedded_hands.hpp"
#include "hand_impl.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

// urdfdom reports problems through console_bridge (to stderr by default). Library code must not
// print, and the message belongs in the InputError, so capture it while parsing.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

urdf::ModelInterfaceSharedPtr parseUrdf(const std::string& xml, const std::string& what) {
  static std::mutex mutex;  // console_bridge's handler is process-global
  std::lock_guard<std::mutex> lock(mutex);
  CaptureHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    console_bridge::restorePreviousOutputHandler();
    throw InputError(what + ": URDF parse error: " + e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    throw InputError(what + ": URDF parse error: " +
                     (handler.messages.empty() ? std::string("not a valid URDF robot") : handler.messages));
  }
  return model;
}

Eigen::Isometry3d toIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  X.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return X;
}

bool finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// ---- YAML helpers: every error names the file and the key -----------------------------------
struct Yaml {
  std::string file;

  [[noreturn]] void fail(const std::string& msg) const { throw InputError(file + ": " + msg); }

  YAML::Node need(const YAML::Node& n, const std::string& key, const std::string& where = "") const {
    if (!n.IsMap() || !n[key]) fail("missing key '" + where + key + "'");
    return n[key];
  }
  double number(const YAML::Node& n, const std::string& key) const {
    try {
      double v = n.as<double>();
      if (!std::isfinite(v)) fail("'" + key + "' must be a finite number");
      return v;
    } catch (const YAML::Exception&) {
      fail("'" + key + "' must be a number, found '" + (n.IsScalar() ? n.Scalar() : std::string("<not a scalar>")) + "'");
    }
  }
  std::string string(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar() || n.Scalar().empty()) fail("'" + key + "' must be a non-empty string");
    return n.Scalar();
  }
  Eigen::Vector3d vec3(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence() || n.size() != 3) fail("'" + key + "' must be a list of 3 numbers");
    return Eigen::Vector3d(number(n[0], key), number(n[1], key), number(n[2], key));
  }
  Eigen::Vector3d unit3(const YAML::Node& n, const std::string& key) const {
    Eigen::Vector3d v = vec3(n, key);
    if (v.norm() < 1e-9) fail("'" + key + "' must be a non-zero vector");
    return v.normalized();
  }
  void onlyKeys(const YAML::Node& n, const std::set<std::string>& allowed, const std::string& where) const {
    for (const auto& kv : n) {
      // A non-scalar key (or a list where a mapping belongs) made as<std::string>() throw a
      // YAML::TypedBadConversion past fromFile (fuzz_hand).
      if (!kv.first.IsScalar())
        fail((where.empty() ? std::string("the hand file") : "'" + where + "'") + " must be a mapping with plain key names");
      const std::string k = kv.first.Scalar();
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail("unknown key '" + where + k + "' (expected one of: " + list + ")");
      }
    }
  }
};

struct Coupling {
  std::string joint, master;
  double ratio = 1.0, offset = 0.0;
};

// Independent coordinate (finger, dof) named `joint`, for the closing and preshapes blocks.
std::pair<int, int> dofOfJoint(const Yaml& y, const HandModel::Impl& m, const std::string& joint,
                               const std::string& where) {
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    if (m.joints[j].name != joint) continue;
    const HandJoint& J = m.joints[j];
    if (J.finger < 0 || J.dof < 0) y.fail(where + "joint '" + joint + "' is not a finger joint");
    const HandFinger& f = m.fingers[J.finger];
    if (f.dof_joints[J.dof] != static_cast<int>(j))
      y.fail(where + "joint '" + joint + "' is coupled to '" + m.joints[f.dof_joints[J.dof]].name +
             "' (give the master joint)");
    return {J.finger, J.dof};
  }
  y.fail(where + "joint '" + joint + "' is not a joint of the hand");
}

// The closing motion (`closing`: independent joint -> the value it closes towards; without the
// key, each coordinate whose pad motion points at the other fingers closes to that limit) and
// the named preshapes (`preshapes`: [{name, joints: {joint: value}}], values within the joint
// limits; unnamed coordinates take the "open" value). Issue 14: the hand-first generators start
// from a preshape and close along this motion.
void parsePreshapes(const Yaml& y, const YAML::Node& root, HandModel::Impl& m) {
  const int F = static_cast<int>(m.fingers.size());
  m.closing.assign(F, Eigen::VectorXd());
  for (int f = 0; f < F; ++f)
    m.closing[f] = Eigen::VectorXd::Constant(m.fingers[f].lower.size(), std::numeric_limits<double>::quiet_NaN());
  auto checkLimits = [&](int f, int d, double v, const std::string& what) {
    const HandFinger& hf = m.fingers[f];
    const double tol = 1e-9 * (1.0 + std::abs(hf.upper[d] - hf.lower[d]));
    if (!(v >= hf.lower[d] - tol && v <= hf.upper[d] + tol))
      y.fail(what + " = " + fmt(v) + " is outside the joint limits [" + fmt(hf.lower[d]) + ", " + fmt(hf.upper[d]) +
             "]");
  };
  if (root["closing"]) {
    const YAML::Node c = root["closing"];
    if (!c.IsMap()) y.fail("'closing' must be a mapping from joint names to the values they close towards");
    for (const auto& kv : c) {
      if (!kv.first.IsScalar()) y.fail("'closing' must be a mapping with plain joint names");
      const std::string joint = kv.first.Scalar();
      const auto [f, d] = dofOfJoint(y, m, joint, "closing: ");
      const double v = y.number(kv.second, "closing." + joint);
      checkLimits(f, d, v, "closing." + joint);
      m.closing[f][d] = v;
    }
  } else {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const HandFinger& hf : m.fingers) centroid += hf.nominal_pad_H / F;
    for (int f = 0; f < F; ++f) {
      const HandFinger& hf = m.fingers[f];
      Eigen::Matrix<double, 3, Eigen::Dynamic> Jp;
      fingerTipPose_H(m, f, hf.nominal, &Jp, nullptr);
      Eigen::Vector3d u = centroid - hf.nominal_pad_H;
      u -= u.dot(m.approach_H) * m.approach_H;  // across the approach axis
      if (u.norm() < 1e-9) continue;
      u.normalize();
      int best = -1;
      double best_cos = 0.0;
      for (int d = 0; d < Jp.cols(); ++d) {
        const double len = Jp.col(d).norm();
        if (len < 1e-12) continue;
        const double cos = Jp.col(d).dot(u) / len;
        if (std::abs(cos) >= 0.5) m.closing[f][d] = cos > 0.0 ? hf.upper[d] : hf.lower[d];
        if (std::abs(cos) > std::abs(best_cos)) {
          best_cos = cos;
          best = d;
        }
      }
      if (best >= 0 && !m.closing[f].array().isFinite().any())
        m.closing[f][best] = best_cos > 0.0 ? hf.upper[best] : hf.lower[best];
    }
  }
  // "open": every closing coordinate at the limit it closes away from, the others mid-range.
  HandPreshape open;
  open.name = "open";
  for (int f = 0; f < F; ++f) {
    const HandFinger& hf = m.fingers[f];
    Eigen::VectorXd q = hf.nominal;
    for (Eigen::Index d = 0; d < q.size(); ++d)
      if (std::isfinite(m.closing[f][d])) q[d] = m.closing[f][d] > hf.nominal[d] ? hf.lower[d] : hf.upper[d];
    open.q.push_back(q);
  }
  m.preshapes.clear();
  if (!root["preshapes"]) {
    m.preshapes.push_back(open);
    return;
  }
  const YAML::Node ps = root["preshapes"];
  if (!ps.IsSequence() || ps.size() == 0) y.fail("'preshapes' must be a non-empty list of {name, joints}");
  std::set<std::string> names;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const std::string where = "preshapes[" + std::to_string(i) + "]";
    if (!ps[i].IsMap()) y.fail("'" + where + "' must be a mapping with name and joints");
    y.onlyKeys(ps[i], {"name", "joints"}, where + ".");
    HandPreshape p = open;
    p.name = y.string(y.need(ps[i], "name", where + "."), where + ".name");
    if (!names.insert(p.name).second) y.fail("preshape '" + p.name + "' is named twice");
    if (ps[i]["joints"]) {
      const YAML::Node js = ps[i]["joints"];
      if (!js.IsMap()) y.fail("preshape '" + p.name + "': 'joints' must be a mapping from joint names to values");
      for (const auto& kv : js) {
        if (!kv.first.IsScalar()) y.fail("preshape '" + p.name + "': 'joints' must have plain joint names");
        const std::string joint = kv.first.Scalar();
        const auto [f, d] = dofOfJoint(y, m, joint, "preshape '" + p.name + "': ");
        const std::string what = "preshape '" + p.name + "': joint '" + joint + "'";
        const double v = y.number(kv.second, what);
        checkLimits(f, d, v, what);
        p.q[f][d] = std::clamp(v, m.fingers[f].lower[d], m.fingers[f].upper[d]);
      }
    }
    m.preshapes.push_back(p);
  }
}

// Builds the model from parsed inputs. `yaml_what`/`urdf_what` name the files in messages.
std::unique_ptr<HandModel::Impl> buildModel(const std::string& yaml_text, const std::string& yaml_what,
                                            const std::string& yaml_dir,
                                            const std::function<std::pair<std::string, std::string>(const std::string&)>& read_urdf) {
  Yaml y{yaml_what};
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    y.fail("YAML parse error: " + std::string(e.what()));
  }
  if (!root.IsMap()) y.fail("expected a YAML mapping with keys urdf, palm_link, fingers, ...");
  y.onlyKeys(root, {"name", "urdf", "palm_link", "approach_axis", "pad_radius_m", "pad_normal_axis",
                    "max_pad_angle_deg", "spread", "fingers", "couplings", "closing", "preshapes"}, "");

  auto m = std::make_unique<HandModel::Impl>();
  const std::string urdf_rel = y.string(y.need(root, "urdf"), "urdf");
  m->name = root["name"] ? y.string(root["name"], "name")
                         : std::filesystem::path(yaml_what).stem().string();
  m->pad_radius_m = y.number(y.need(root, "pad_radius_m"), "pad_radius_m");
  if (!(m->pad_radius_m > 0.0)) y.fail("pad_radius_m must be > 0, found " + fmt(m->pad_radius_m));
  m->approach_H = root["approach_axis"] ? y.unit3(root["approach_axis"], "approach_axis")
                                        : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d pad_normal_default = y.unit3(y.need(root, "pad_normal_axis"), "pad_normal_axis");
  const double max_angle_deg =
      root["max_pad_angle_deg"] ? y.number(root["max_pad_angle_deg"], "max_pad_angle_deg") : 60.0;
  if (!(max_angle_deg > 0.0 && max_angle_deg <= 180.0))
    y.fail("max_pad_angle_deg must be in (0, 180], found " + fmt(max_angle_deg));
  m->max_pad_angle_rad = max_angle_deg * kPi / 180.0;
  const YAML::Node spread = y.need(root, "spread");
  y.onlyKeys(spread, {"min_m", "max_m"}, "spread.");
  m->min_spread_m = y.number(y.need(spread, "min_m", "spread."), "spread.min_m");
  m->max_spread_m = y.number(y.need(spread, "max_m", "spread."), "spread.max_m");
  if (!(m->min_spread_m >= 0.0 && m->min_spread_m < m->max_spread_m))
    y.fail("spread limits must satisfy 0 <= min_m < max_m, found min_m=" + fmt(m->min_spread_m) +
           " max_m=" + fmt(m->max_spread_m));
  const std::string palm_name = y.string(y.need(root, "palm_link"), "palm_link");

  // ---- URDF ----
  const auto [urdf_xml, urdf_what] = read_urdf(urdf_rel);
  urdf::ModelInterfaceSharedPtr urdf_model = parseUrdf(urdf_xml, urdf_what);
  Yaml u{urdf_what};
  if (!urdf_model->getRoot()) u.fail("URDF has no root link");

  // Links in breadth-first order from the root, joints with them.
  std::map<std::string, int> link_index, joint_index;
  std::vector<urdf::LinkConstSharedPtr> order{urdf_model->getRoot()};
  for (std::size_t i = 0; i < order.size(); ++i)
    for (const auto& c : order[i]->child_links) order.push_back(c);
  for (const auto& l : order) {
    HandLink hl;
    hl.name = l->name;
    std::vector<urdf::CollisionSharedPtr> cols = l->collision_array;
    if (cols.empty() && l->collision) cols.push_back(l->collision);
    for (const auto& c : cols) {
      if (!c || !c->geometry) continue;
      LinkShape s;
      s.X_LS = toIsometry(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          auto b = std::static_pointer_cast<urdf::Box>(c->geometry);
          s.type = HandShape::Type::Box;
          s.size = Eigen::Vector3d(b->dim.x, b->dim.y, b->dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          auto cy = std::static_pointer_cast<urdf::Cylinder>(c->geometry);
          s.type = HandShape::Type::Cylinder;
          s.size = Eigen::Vector3d(cy->radius, cy->length, 0.0);
          break;
        }
        case urdf::Geometry::SPHERE: {
          auto sp = std::static_pointer_cast<urdf::Sphere>(c->geometry);
          s.type = HandShape::Type::Sphere;
          s.size = Eigen::Vector3d(sp->radius, 0.0, 0.0);
          break;
        }
        default:
          u.fail("link '" + l->name + "': mesh collision geometry is not supported (use box, cylinder or sphere)");
      }
      if (!finite3(s.size) || (s.size.array() < 0.0).any() || s.size.maxCoeff() <= 0.0)
        u.fail("link '" + l->name + "': collision geometry needs positive finite dimensions");
      hl.shapes.push_back(s);
    }
    link_index[l->name] = static_cast<int>(m->links.size());
    m->links.push_back(hl);
  }
  for (std::size_t li = 0; li < order.size(); ++li) {
    const auto& j = order[li]->parent_joint;
    if (!j) continue;
    HandJoint hj;
    hj.name = j->name;
    hj.parent_link = link_index.at(j->parent_link_name);
    hj.child_link = static_cast<int>(li);
    hj.X_PJ = toIsometry(j->parent_to_joint_origin_transform);
    hj.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
    switch (j->type) {
      case urdf::Joint::FIXED: hj.type = HandJoint::Type::Fixed; break;
      case urdf::Joint::REVOLUTE: hj.type = HandJoint::Type::Revolute; break;
      case urdf::Joint::CONTINUOUS: hj.type = HandJoint::Type::Revolute; break;
      case urdf::Joint::PRISMATIC: hj.type = HandJoint::Type::Prismatic; break;
      default: u.fail("joint '" + j->name + "': only fixed, revolute, continuous and prismatic joints are supported");
    }
    if (hj.type != HandJoint::Type::Fixed) {
      if (!finite3(hj.axis) || hj.axis.norm() < 1e-9) u.fail("joint '" + j->name + "': axis must be a non-zero vector");
      hj.axis.normalize();
      if (j->type == urdf::Joint::CONTINUOUS) {
        hj.lower = -kPi;
        hj.upper = kPi;
      } else {
        if (!j->limits) u.fail("joint '" + j->name + "': missing <limit>");
        hj.lower = j->limits->lower;
        hj.upper = j->limits->upper;
        if (!std::isfinite(hj.lower) || !std::isfinite(hj.upper) || !(hj.lower < hj.upper))
          u.fail("joint '" + j->name + "': limits must satisfy lower < upper, found lower=" + fmt(hj.lower) +
                 " upper=" + fmt(hj.upper));
      }
      hj.rest = std::clamp(0.0, hj.lower, hj.upper);
    }
    joint_index[hj.name] = static_cast<int>(m->joints.size());
    m->links[li].parent_joint = static_cast<int>(m->joints.size());
    m->joints.push_back(hj);
  }

  auto palm_it = link_index.find(palm_name);
  if (palm_it == link_index.end()) y.fail("palm_link '" + palm_name + "' is not a link of " + urdf_what);
  m->palm_link = palm_it->second;

  // ---- Fingers ----
  const YAML::Node fingers = y.need(root, "fingers");
  if (!fingers.IsSequence() || fingers.size() < 2 || fingers.size() > kMaxFingers)
    y.fail("'fingers' must be a list of 2 to " + std::to_string(kMaxFingers) + " fingers, found " +
           (fingers.IsSequence() ? std::to_string(fingers.size()) : std::string("no list")));
  std::set<int> used_joints;
  for (std::size_t fi = 0; fi < fingers.size(); ++fi) {
    const YAML::Node f = fingers[fi];
    const std::string where = "fingers[" + std::to_string(fi) + "].";
    if (!f.IsMap()) y.fail("'" + where.substr(0, where.size() - 1) + "' must be a mapping with name and tip_link");
    y.onlyKeys(f, {"name", "tip_link", "pad_normal_axis"}, where);
    HandFinger hf;
    hf.name = f["name"] ? y.string(f["name"], where + "name") : "finger" + std::to_string(fi);
    const std::string tip = y.string(y.need(f, "tip_link", where), where + "tip_link");
    auto tip_it = link_index.find(tip);
    if (tip_it == link_index.end()) y.fail(where + "tip_link '" + tip + "' is not a link of " + urdf_what);
    hf.tip_link = tip_it->second;
    hf.pad_normal_T = f["pad_normal_axis"] ? y.unit3(f["pad_normal_axis"], where + "pad_normal_axis")
                                           : pad_normal_default;
    // Walk up from the tip to the palm.
    int l = hf.tip_link;
    std::vector<int> chain;
    while (l != m->palm_link) {
      const int j = m->links[l].parent_joint;
      if (j < 0) y.fail(where + "tip_link '" + tip + "' is not below palm_link '" + palm_name + "' in " + urdf_what);
      chain.push_back(j);
      l = m->joints[j].parent_link;
    }
    std::reverse(chain.begin(), chain.end());
    hf.chain = chain;
    for (int j : chain) {
      if (m->joints[j].type == HandJoint::Type::Fixed) continue;
      if (!used_joints.insert(j).second)
        y.fail(where + "joint '" + m->joints[j].name + "' is shared with another finger (fingers must be separate chains)");
      m->joints[j].finger = static_cast<int>(fi);
    }
    for (int j : chain) m->links[m->joints[j].child_link].finger = static_cast<int>(fi);
    m->links[hf.tip_link].pad = true;
    m->fingers.push_back(hf);
  }

  // ---- Couplings (YAML, and URDF <mimic>) ----
  std::vector<Coupling> couplings;
  if (root["couplings"]) {
    const YAML::Node cs = root["couplings"];
    if (!cs.IsSequence()) y.fail("'couplings' must be a list");
    for (std::size_t ci = 0; ci < cs.size(); ++ci) {
      const std::string where = "couplings[" + std::to_string(ci) + "].";
      if (!cs[ci].IsMap()) y.fail("'" + where.substr(0, where.size() - 1) + "' must be a mapping");
      y.onlyKeys(cs[ci], {"joint", "master", "ratio", "offset"}, where);
      Coupling c;
      c.joint = y.string(y.need(cs[ci], "joint", where), where + "joint");
      c.master = y.string(y.need(cs[ci], "master", where), where + "master");
      c.ratio = cs[ci]["ratio"] ? y.number(cs[ci]["ratio"], where + "ratio") : 1.0;
      c.offset = cs[ci]["offset"] ? y.number(cs[ci]["offset"], where + "offset") : 0.0;
      couplings.push_back(c);
    }
  }
  for (const auto& l : order) {
    const auto& j = l->parent_joint;
    if (j && j->mimic) couplings.push_back({j->name, j->mimic->joint_name, j->mimic->multiplier, j->mimic->offset});
  }
  std::set<std::string> coupled;
  for (const auto& c : couplings) {
    auto ji = joint_index.find(c.joint), mi = joint_index.find(c.master);
    if (ji == joint_index.end()) y.fail("coupling: joint '" + c.joint + "' is not a joint of " + urdf_what);
    if (mi == joint_index.end()) y.fail("coupling: master '" + c.master + "' is not a joint of " + urdf_what);
    HandJoint& J = m->joints[ji->second];
    const HandJoint& M = m->joints[mi->second];
    if (J.type == HandJoint::Type::Fixed || M.type == HandJoint::Type::Fixed)
      y.fail("coupling '" + c.joint + "' -> '" + c.master + "': both joints must be movable");
    if (J.finger < 0 || J.finger != M.finger)
      y.fail("coupling '" + c.joint + "' -> '" + c.master + "': both joints must be on the same finger");
    if (!coupled.insert(c.joint).second) y.fail("joint '" + c.joint + "' is coupled twice");
    if (c.ratio == 0.0) y.fail("coupling '" + c.joint + "': ratio must be non-zero");
    J.ratio = c.ratio;
    J.offset = c.offset;
    J.dof = -2;  // marker: coupled, master resolved below
  }
  for (const auto& c : couplings)
    if (coupled.count(c.master)) y.fail("coupling: master '" + c.master + "' is itself coupled");

  // Independent coordinates per finger, effective limits (a master's range shrinks so every joint
  // coupled to it stays within its own limits).
  for (std::size_t fi = 0; fi < m->fingers.size(); ++fi) {
    HandFinger& hf = m->fingers[fi];
    for (int j : hf.chain) {
      HandJoint& J = m->joints[j];
      if (J.type == HandJoint::Type::Fixed || J.dof == -2) continue;
      J.dof = static_cast<int>(hf.dof_joints.size());
      hf.dof_joints.push_back(j);
    }
    if (hf.dof_joints.empty()) y.fail("finger '" + hf.name + "' has no independent joint between the palm and its tip");
    const int n = static_cast<int>(hf.dof_joints.size());
    hf.lower.resize(n);
    hf.upper.resize(n);
    for (int d = 0; d < n; ++d) {
      hf.lower[d] = m->joints[hf.dof_joints[d]].lower;
      hf.upper[d] = m->joints[hf.dof_joints[d]].upper;
    }
  }
  for (const auto& c : couplings) {
    HandJoint& J = m->joints[joint_index.at(c.joint)];
    const HandJoint& M = m->joints[joint_index.at(c.master)];
    J.dof = M.dof;
    HandFinger& hf = m->fingers[J.finger];
    double a = (J.lower - J.offset) / J.ratio, b = (J.upper - J.offset) / J.ratio;
    if (a > b) std::swap(a, b);
    hf.lower[J.dof] = std::max(hf.lower[J.dof], a);
    hf.upper[J.dof] = std::min(hf.upper[J.dof], b);
    if (!(hf.lower[J.dof] < hf.upper[J.dof]))
      y.fail("coupling '" + c.joint + "' -> '" + c.master + "': no master value keeps both joints within their limits");
  }
  for (std::size_t fi = 0; fi < m->fingers.size(); ++fi) {
    HandFinger& hf = m->fingers[fi];
    hf.nominal = 0.5 * (hf.lower + hf.upper);
    const Eigen::Isometry3d X_HT = fingerTipPose_H(*m, static_cast<int>(fi), hf.nominal);
    hf.nominal_pad_H = X_HT.translation();
    // Base: origin of the first movable joint at the nominal joints.
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (int j : hf.chain) {
      const HandJoint& J = m->joints[j];
      X = X * J.X_PJ;
      if (J.type != HandJoint::Type::Fixed) break;
    }
    hf.base_H = X.translation();
    hf.reach_D_m = (hf.nominal_pad_H - hf.base_H).norm();
  }
  parsePreshapes(y, root, *m);
  (void)yaml_dir;
  return m;
}

const detail::EmbeddedFile* findEmbedded(const std::string& name) {
  for (const auto& f : detail::embeddedHandFiles())
    if (name == f.name) return &f;
  return nullptr;
}

}  // namespace

HandModel::HandModel() = default;
HandModel::HandModel(const HandModel& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
HandModel& HandModel::operator=(const HandModel& o) {
  if (this != &o) impl_ = std::make_unique<Impl>(*o.impl_);
  return *this;
}
HandModel::HandModel(HandModel&&) noexcept = default;
HandModel& HandModel::operator=(HandModel&&) noexcept = default;
HandModel::~HandModel() = default;

std::vector<std::string> HandModel::builtinNames() {
  std::vector<std::string> names;
  for (const auto& f : detail::embeddedHandFiles()) {
    const std::string n = f.name;
    if (n.size() > 5 && n.substr(n.size() - 5) == ".yaml") names.push_back(n.substr(0, n.size() - 5));
  }
  return names;
}

HandModel HandModel::builtin(const std::string& name) {
  const detail::EmbeddedFile* yaml = findEmbedded(name + ".yaml");
  if (!yaml) {
    std::string list;
    for (const auto& n : builtinNames()) list += (list.empty() ? "" : ", ") + n;
    throw InputError("unknown built-in hand '" + name + "' (expected one of: " + list + ")");
  }
  HandModel h;
  h.impl_ = buildModel(yaml->content, "builtin:" + name + ".yaml", "", [](const std::string& rel) {
    const detail::EmbeddedFile* f = findEmbedded(rel);
    if (!f) throw InputError("built-in hand file '" + rel + "' is missing from the library");
    return std::make_pair(std::string(f->content), "builtin:" + rel);
  });
  h.impl_->source = "builtin:" + name;
  return h;
}

HandModel HandModel::fromFile(const std::string& yaml_path) {
  const std::string text = readFile(yaml_path);
  const std::filesystem::path dir = std::filesystem::path(yaml_path).parent_path();
  HandModel h;
  h.impl_ = buildModel(text, yaml_path, dir.string(), [&](const std::string& rel) {
    std::filesystem::path p(rel);
    if (p.is_relative()) p = dir / p;
    std::string xml;
    try {
      xml = readFile(p.string());
    } catch (const InputError& e) {
      throw InputError(yaml_path + ": cannot read the URDF it names: " + e.what());
    }
    return std::make_pair(xml, p.string());
  });
  h.impl_->source = yaml_path;
  return h;
}

HandModel HandModel::load(const std::string& name_or_path) {
  const auto names = builtinNames();
  if (std::find(names.begin(), names.end(), name_or_path) != names.end()) return builtin(name_or_path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(name_or_path, ec)) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InputError("hand '" + name_or_path + "': not a built-in hand (" + list + ") and no such file");
  }
  return fromFile(name_or_path);
}

const std::string& HandModel::name() const { return impl_->name; }
int HandModel::numFingers() const { return static_cast<int>(impl_->fingers.size()); }
double HandModel::padRadius_m() const { return impl_->pad_radius_m; }
double HandModel::minSpread_m() const { return impl_->min_spread_m; }
double HandModel::maxSpread_m() const { return impl_->max_spread_m; }
const std::string& HandModel::source() const { return impl_->source; }

namespace {
const HandFinger& fingerOf(const HandModel::Impl& m, int finger) {
  if (finger < 0 || finger >= static_cast<int>(m.fingers.size()))
    throw InputError("hand '" + m.name + "': finger index " + std::to_string(finger) + " out of range [0, " +
                     std::to_string(m.fingers.size()) + ")");
  return m.fingers[finger];
}
}  // namespace

const std::string& HandModel::fingerName(int finger) const { return fingerOf(*impl_, finger).name; }
int HandModel::fingerDofs(int finger) const {
  return static_cast<int>(fingerOf(*impl_, finger).dof_joints.size());
}
std::vector<std::string> HandModel::fingerJointNames(int finger) const {
  std::vector<std::string> names;
  for (int j : fingerOf(*impl_, finger).dof_joints) names.push_back(impl_->joints[j].name);
  return names;
}
Eigen::VectorXd HandModel::jointLower(int finger) const { return fingerOf(*impl_, finger).lower; }
Eigen::VectorXd HandModel::jointUpper(int finger) const { return fingerOf(*impl_, finger).upper; }
Eigen::VectorXd HandModel::nominalJoints(int finger) const { return fingerOf(*impl_, finger).nominal; }
Eigen::Vector3d HandModel::approachAxis_H() const { return impl_->approach_H; }
double HandModel::maxPadAngle_rad() const { return impl_->max_pad_angle_rad; }

std::vector<std::string> HandModel::preshapeNames() const {
  std::vector<std::string> names;
  for (const auto& p : impl_->preshapes) names.push_back(p.name);
  return names;
}

std::vector<Eigen::VectorXd> HandModel::preshapeJoints(const std::string& name) const {
  for (const auto& p : impl_->preshapes)
    if (p.name == name) return p.q;
  std::string list;
  for (const auto& p : impl_->preshapes) list += (list.empty() ? "" : ", ") + p.name;
  throw InputError("hand '" + impl_->name + "': unknown preshape '" + name + "' (expected one of: " + list + ")");
}

Eigen::VectorXd HandModel::closingJoints(int finger) const {
  fingerOf(*impl_, finger);
  return impl_->closing[finger];
}

}  // namespace raygrasp

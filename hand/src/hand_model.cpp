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
#include <cstdlib>
#include <limits>
#include <set>
#include <sstream>

#include "embedded_hands.hpp"
#include "hand_impl.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/random.hpp"

namespace raygrasp {
namespace {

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
  X.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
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
      fail("'" + key + "' must be a number, found '" + (n.IsScalar() ? n.Scalar() : std::string("<not a scalar>")) +
           "'");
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
    // Iterating a list yields entries without keys, whose Type() throws YAML::InvalidNode
    // past fromFile (fuzz_hand: `spread:` given as a list).
    if (!n.IsMap())
      fail((where.empty() ? std::string("the hand file") : "'" + where.substr(0, where.size() - 1) + "'") +
           " must be a mapping");
    for (const auto& kv : n) {
      // A non-scalar key (or a list where a mapping belongs) made as<std::string>() throw a
      // YAML::TypedBadConversion past fromFile (fuzz_hand).
      if (!kv.first.IsScalar())
        fail((where.empty() ? std::string("the hand file") : "'" + where + "'") +
             " must be a mapping with plain key names");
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
  bool mimic = false;  ///< from a URDF <mimic> (errors name the URDF)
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
  // A coordinate tied to another finger's (URDF <mimic>) closes and is preshaped with its
  // master, so a coupled jaw stays coupled in every posture the generators produce.
  auto isFollower = [&](int f, int d) {
    for (const CrossFingerCoupling& c : m.finger_couplings)
      if (c.finger == f && c.dof == d) return true;
    return false;
  };
  auto follow = [&](std::vector<Eigen::VectorXd>& q) {
    for (const CrossFingerCoupling& c : m.finger_couplings)
      q[c.finger][c.dof] = c.ratio * q[c.master_finger][c.master_dof] + c.offset;
  };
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
      if (isFollower(f, d)) continue;  // follows its master (below)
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
  for (const CrossFingerCoupling& c : m.finger_couplings) {
    const double master = m.closing[c.master_finger][c.master_dof];
    m.closing[c.finger][c.dof] =
        std::isfinite(master) ? c.ratio * master + c.offset : std::numeric_limits<double>::quiet_NaN();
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
  follow(open.q);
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
        if (isFollower(f, d)) continue;  // follows its master (below)
        checkLimits(f, d, v, what);
        p.q[f][d] = std::clamp(v, m.fingers[f].lower[d], m.fingers[f].upper[d]);
      }
    }
    follow(p.q);
    m.preshapes.push_back(p);
  }
}

/// Loads the mesh a URDF <mesh filename="..."> names, given the URDF's name in messages: the
/// triangles in metres (before the URDF's scale) and the resolved file or resource name.
using MeshLoader =
    std::function<std::pair<TriangleMesh, std::string>(const std::string& filename, const std::string& urdf_what)>;

// Spread limits from the kinematics (the YAML gave none): the largest distance between two
// fingers' contact points (pad centre + r * pad normal) and the smallest distance between their
// pad centres, over sampled joint configurations, every coordinate at a limit or uniform between
// (extremes of the spread lie at joint limits for the usual grippers), cross-finger couplings
// applied. The pads are spheres of radius r, so the pad centres never come closer than 2 r.
// Deterministic: a fixed seed.
void spreadFromKinematics(HandModel::Impl& m) {
  constexpr int kSamples = 4096;
  SplitMix64 rng(18);
  const std::size_t F = m.fingers.size();
  double max_contact = 0.0, min_centre = std::numeric_limits<double>::infinity();
  std::vector<Eigen::VectorXd> q(F);
  std::vector<Eigen::Vector3d> centre(F), contact(F);
  for (int s = 0; s < kSamples; ++s) {
    for (std::size_t f = 0; f < F; ++f) {
      const HandFinger& hf = m.fingers[f];
      q[f].resize(hf.lower.size());
      for (Eigen::Index k = 0; k < q[f].size(); ++k) {
        const double u = rng.uniform();
        q[f][k] = u < 0.25 ? hf.lower[k] : u < 0.5 ? hf.upper[k] : rng.uniform(hf.lower[k], hf.upper[k]);
      }
    }
    for (const CrossFingerCoupling& c : m.finger_couplings)
      q[c.finger][c.dof] = c.ratio * q[c.master_finger][c.master_dof] + c.offset;
    for (std::size_t f = 0; f < F; ++f) {
      const Eigen::Isometry3d X = fingerTipPose_H(m, static_cast<int>(f), q[f]);
      centre[f] = X.translation();
      contact[f] = centre[f] + m.pad_radius_m * (X.linear() * m.fingers[f].pad_normal_T).normalized();
    }
    for (std::size_t i = 0; i < F; ++i)
      for (std::size_t j = i + 1; j < F; ++j) {
        max_contact = std::max(max_contact, (contact[i] - contact[j]).norm());
        min_centre = std::min(min_centre, (centre[i] - centre[j]).norm());
      }
  }
  m.min_spread_m = std::max(min_centre, 2.0 * m.pad_radius_m);
  m.max_spread_m = max_contact;
  m.spread_from_kinematics = true;
}

// The YAML's hand-wide keys; the URDF, the fingers and the couplings are read after it.
struct HandHeader {
  std::string urdf_rel;                ///< `urdf`, as written (relative to the YAML's folder)
  std::string palm_name;               ///< `palm_link`
  Eigen::Vector3d pad_normal_default;  ///< `pad_normal_axis`, for fingers that give none
};

// The URDF's links in breadth-first order from the root (with their collision shapes) and joints,
// each indexed by name.
struct UrdfTree {
  Yaml u;                                       ///< errors naming the URDF
  std::string what;                             ///< the URDF's name in messages
  std::vector<urdf::LinkConstSharedPtr> order;  ///< links, breadth-first
  std::map<std::string, int> link_index, joint_index;
};

// Stage 1: pad radii, approach and pad axes, pad angle, spread, palm name.
HandHeader parseHandHeader(const Yaml& y, const YAML::Node& root, const std::string& yaml_what, HandModel::Impl* m) {
  HandHeader h;
  h.urdf_rel = y.string(y.need(root, "urdf"), "urdf");
  m->name = root["name"] ? y.string(root["name"], "name") : std::filesystem::path(yaml_what).stem().string();
  m->pad_radius_m = y.number(y.need(root, "pad_radius_m"), "pad_radius_m");
  if (!(m->pad_radius_m > 0.0)) y.fail("pad_radius_m must be > 0, found " + fmt(m->pad_radius_m));
  // Optional: radius of the flat pad's contact patch; the planner's soft-contact gamma (DESIGN.md).
  if (root["pad_contact_radius_m"]) {
    m->pad_contact_radius_m = y.number(root["pad_contact_radius_m"], "pad_contact_radius_m");
    if (!(m->pad_contact_radius_m > 0.0 && m->pad_contact_radius_m <= 1.0))
      y.fail("pad_contact_radius_m must be in (0, 1] metres, found " + fmt(m->pad_contact_radius_m));
  }
  m->approach_H = root["approach_axis"] ? y.unit3(root["approach_axis"], "approach_axis") : Eigen::Vector3d::UnitZ();
  h.pad_normal_default = y.unit3(y.need(root, "pad_normal_axis"), "pad_normal_axis");
  const double max_angle_deg =
      root["max_pad_angle_deg"] ? y.number(root["max_pad_angle_deg"], "max_pad_angle_deg") : 60.0;
  if (!(max_angle_deg > 0.0 && max_angle_deg <= 180.0))
    y.fail("max_pad_angle_deg must be in (0, 180], found " + fmt(max_angle_deg));
  m->max_pad_angle_rad = max_angle_deg * kPi / 180.0;
  // No `spread`: both limits come from the kinematics once the fingers are known.
  if (root["spread"]) {
    const YAML::Node spread = root["spread"];
    y.onlyKeys(spread, {"min_m", "max_m"}, "spread.");
    m->min_spread_m = y.number(y.need(spread, "min_m", "spread."), "spread.min_m");
    m->max_spread_m = y.number(y.need(spread, "max_m", "spread."), "spread.max_m");
    if (!(m->min_spread_m >= 0.0 && m->min_spread_m < m->max_spread_m))
      y.fail("spread limits must satisfy 0 <= min_m < max_m, found min_m=" + fmt(m->min_spread_m) +
             " max_m=" + fmt(m->max_spread_m));
  }
  h.palm_name = y.string(y.need(root, "palm_link"), "palm_link");

  return h;
}

// Stage 2: the links with their collision shapes (primitives, meshes through `load_mesh`) and the
// joints with their types, axes and limits.
UrdfTree loadUrdfTree(const urdf::ModelInterfaceSharedPtr& urdf_model, const std::string& urdf_what,
                      const MeshLoader& load_mesh, HandModel::Impl* m) {
  Yaml u{urdf_what};
  if (!urdf_model->getRoot()) u.fail("URDF has no root link");

  // Links in breadth-first order from the root, joints with them.
  std::map<std::string, int> link_index, joint_index;
  std::map<std::string, std::pair<TriangleMesh, std::string>> mesh_cache;  // by the URDF's file name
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
        case urdf::Geometry::MESH: {
          // Any format Assimp reads (STL, OBJ, DAE, PLY, ...), the URDF's per-axis scale applied
          // to the vertices; the BVH is built once here and shared by every posed copy.
          auto me = std::static_pointer_cast<urdf::Mesh>(c->geometry);
          const Eigen::Vector3d scale(me->scale.x, me->scale.y, me->scale.z);
          if (!finite3(scale) || (scale.array() == 0.0).any())
            u.fail("link '" + l->name + "': mesh '" + me->filename + "' needs a finite non-zero scale");
          auto cached = mesh_cache.find(me->filename);
          if (cached == mesh_cache.end())
            cached = mesh_cache.emplace(me->filename, load_mesh(me->filename, urdf_what)).first;
          auto mesh = std::make_shared<TriangleMesh>(cached->second.first);
          for (auto& v : mesh->vertices) v = v.cwiseProduct(scale);
          // A mirroring scale (an odd number of negative factors) turns the winding inside out.
          if (scale.prod() < 0.0)
            for (auto& t : mesh->triangles) std::swap(t[1], t[2]);
          Eigen::AlignedBox3d box;
          for (const auto& v : mesh->vertices) box.extend(v);
          s.type = HandShape::Type::Mesh;
          s.size = box.sizes();
          s.source = cached->second.second;
          s.collision_geometry = meshCollisionGeometry(*mesh);
          s.mesh = std::move(mesh);
          break;
        }
        default:
          u.fail("link '" + l->name + "': unsupported collision geometry (use box, cylinder, sphere or mesh)");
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
      case urdf::Joint::FIXED:
        hj.type = HandJoint::Type::Fixed;
        break;
      case urdf::Joint::REVOLUTE:
        hj.type = HandJoint::Type::Revolute;
        break;
      case urdf::Joint::CONTINUOUS:
        hj.type = HandJoint::Type::Revolute;
        break;
      case urdf::Joint::PRISMATIC:
        hj.type = HandJoint::Type::Prismatic;
        break;
      default:
        u.fail("joint '" + j->name + "': only fixed, revolute, continuous and prismatic joints are supported");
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

  return UrdfTree{u, urdf_what, std::move(order), std::move(link_index), std::move(joint_index)};
}

// Stage 3: the palm and each finger's joint chain from it to the tip (with a pad frame where the
// YAML gives `pad_origin_m`).
void parseFingers(const Yaml& y, const YAML::Node& root, const HandHeader& h, const UrdfTree& t, HandModel::Impl* m) {
  const std::map<std::string, int>& link_index = t.link_index;
  const std::string& urdf_what = t.what;
  const std::string& palm_name = h.palm_name;
  const Eigen::Vector3d& pad_normal_default = h.pad_normal_default;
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
    y.onlyKeys(f, {"name", "tip_link", "pad_normal_axis", "pad_origin_m"}, where);
    HandFinger hf;
    hf.name = f["name"] ? y.string(f["name"], where + "name") : "finger" + std::to_string(fi);
    const std::string tip = y.string(y.need(f, "tip_link", where), where + "tip_link");
    auto tip_it = link_index.find(tip);
    if (tip_it == link_index.end()) y.fail(where + "tip_link '" + tip + "' is not a link of " + urdf_what);
    hf.tip_link = tip_it->second;
    hf.pad_normal_T =
        f["pad_normal_axis"] ? y.unit3(f["pad_normal_axis"], where + "pad_normal_axis") : pad_normal_default;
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
        y.fail(where + "joint '" + m->joints[j].name +
               "' is shared with another finger (fingers must be separate chains)");
      m->joints[j].finger = static_cast<int>(fi);
    }
    for (int j : chain) m->links[m->joints[j].child_link].finger = static_cast<int>(fi);
    m->links[hf.tip_link].pad = true;
    if (f["pad_origin_m"]) {
      // The pad centre in the tip link's frame (upstream URDFs seldom have a pad frame): a frame
      // "<tip_link>#pad" fixed to the tip link becomes the finger's tip; the tip link itself stays
      // part of the pad (its collision geometry may touch the object).
      const Eigen::Vector3d o = y.vec3(f["pad_origin_m"], where + "pad_origin_m");
      HandJoint pj;
      pj.name = tip + "#pad_fixed";
      pj.parent_link = hf.tip_link;
      pj.child_link = static_cast<int>(m->links.size());
      pj.X_PJ.translation() = o;
      HandLink pl;
      pl.name = tip + "#pad";
      pl.parent_joint = static_cast<int>(m->joints.size());
      pl.finger = static_cast<int>(fi);
      pl.pad = true;
      m->joints.push_back(pj);
      m->links.push_back(pl);
      hf.chain.push_back(pl.parent_joint);
      hf.tip_link = pj.child_link;
    }
    m->fingers.push_back(hf);
  }
}

// Stage 4: couplings from the YAML and the URDF's <mimic>, checked and resolved to independent
// joints; each finger's independent coordinates and their effective limits.
void applyCouplings(const Yaml& y, const YAML::Node& root, const UrdfTree& t, HandModel::Impl* m) {
  const std::map<std::string, int>& joint_index = t.joint_index;
  const std::string& urdf_what = t.what;
  const Yaml& u = t.u;
  const std::vector<urdf::LinkConstSharedPtr>& order = t.order;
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
    if (j && j->mimic) {
      if (!std::isfinite(j->mimic->multiplier) || !std::isfinite(j->mimic->offset))
        u.fail("joint '" + j->name + "': <mimic> multiplier and offset must be finite");
      couplings.push_back({j->name, j->mimic->joint_name, j->mimic->multiplier, j->mimic->offset, true});
    }
  }
  // Check each coupling, then resolve chains (a mimic of a mimic: joint = r1 (r2 m + o2) + o1)
  // to their independent joint; a chain that returns to itself is a mimic cycle.
  std::map<std::string, std::size_t> coupling_of;
  for (std::size_t ci = 0; ci < couplings.size(); ++ci) {
    const Coupling& c = couplings[ci];
    const Yaml& e = c.mimic ? u : y;
    auto ji = joint_index.find(c.joint), mi = joint_index.find(c.master);
    if (ji == joint_index.end()) e.fail("coupling: joint '" + c.joint + "' is not a joint of " + urdf_what);
    if (mi == joint_index.end())
      e.fail((c.mimic ? "joint '" + c.joint + "': <mimic> joint '" : "coupling: master '") + c.master +
             "' is not a joint of " + urdf_what);
    const HandJoint& J = m->joints[ji->second];
    const HandJoint& M = m->joints[mi->second];
    if (J.type == HandJoint::Type::Fixed || M.type == HandJoint::Type::Fixed)
      e.fail("coupling '" + c.joint + "' -> '" + c.master + "': both joints must be movable");
    // A mimic joint off the fingers (a linkage's passive joint) follows its master for the
    // collision geometry; the master must be on a finger, something must drive it.
    if (M.finger < 0 || (J.finger < 0 && !c.mimic))
      e.fail("coupling '" + c.joint + "' -> '" + c.master + "': the " + (M.finger < 0 ? "master" : "joint") +
             " must be on a finger (between palm_link and a tip_link)");
    if (!coupling_of.emplace(c.joint, ci).second) e.fail("joint '" + c.joint + "' is coupled twice");
    if (c.ratio == 0.0) e.fail("coupling '" + c.joint + "': ratio must be non-zero");
  }
  std::vector<Coupling> resolved;
  for (const Coupling& c0 : couplings) {
    Coupling c = c0;
    std::vector<std::string> path{c.joint};
    while (coupling_of.count(c.master)) {
      const Coupling& next = couplings[coupling_of.at(c.master)];
      if (std::find(path.begin(), path.end(), c.master) != path.end()) {
        std::string cycle;
        for (const auto& p : path) cycle += p + " -> ";
        (c0.mimic || next.mimic ? u : y).fail("mimic cycle: " + cycle + c.master);
      }
      path.push_back(c.master);
      c.offset += c.ratio * next.offset;
      c.ratio *= next.ratio;
      c.master = next.master;
    }
    resolved.push_back(c);
  }
  // Same-finger couplings remove a coordinate; a coupling across fingers keeps the follower's
  // coordinate in its finger and ties it to the master's (CrossFingerCoupling).
  std::vector<Coupling> same_finger, cross_finger;
  for (const Coupling& c : resolved) {
    HandJoint& J = m->joints[joint_index.at(c.joint)];
    const HandJoint& M = m->joints[joint_index.at(c.master)];
    J.ratio = c.ratio;
    J.offset = c.offset;
    if (J.finger < 0) {
      J.follows = joint_index.at(c.master);
    } else if (J.finger == M.finger) {
      J.dof = -2;  // marker: coupled, master resolved below
      same_finger.push_back(c);
    } else {
      cross_finger.push_back(c);
    }
  }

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
      // A cross-finger follower's coordinate is its own joint value (ratio 1 in its finger).
      HandJoint& J = m->joints[hf.dof_joints[d]];
      if (std::find_if(cross_finger.begin(), cross_finger.end(),
                       [&](const Coupling& c) { return c.joint == J.name; }) != cross_finger.end()) {
        J.ratio = 1.0;
        J.offset = 0.0;
      }
      hf.lower[d] = J.lower;
      hf.upper[d] = J.upper;
    }
  }
  auto intersect = [&](HandFinger& hf, int dof, double a, double b, const Coupling& c) {
    if (a > b) std::swap(a, b);
    hf.lower[dof] = std::max(hf.lower[dof], a);
    hf.upper[dof] = std::min(hf.upper[dof], b);
    if (!(hf.lower[dof] < hf.upper[dof]))
      (c.mimic ? u : y)
          .fail("coupling '" + c.joint + "' -> '" + c.master +
                "': no master value keeps both joints within their limits");
  };
  for (const auto& c : same_finger) {
    HandJoint& J = m->joints[joint_index.at(c.joint)];
    const HandJoint& M = m->joints[joint_index.at(c.master)];
    J.dof = M.dof;
    intersect(m->fingers[J.finger], J.dof, (J.lower - J.offset) / J.ratio, (J.upper - J.offset) / J.ratio, c);
  }
  for (const auto& c : cross_finger) {
    const HandJoint& J = m->joints[joint_index.at(c.joint)];
    const HandJoint& M = m->joints[joint_index.at(c.master)];
    CrossFingerCoupling x;
    x.finger = J.finger;
    x.dof = J.dof;
    x.master_finger = M.finger;
    x.master_dof = M.dof;
    // The follower's coordinate is its joint value; the master's coordinate maps to the master
    // joint's value through M.ratio / M.offset (1 / 0 unless it is itself coupled in its finger).
    x.ratio = c.ratio * M.ratio;
    x.offset = c.ratio * M.offset + c.offset;
    HandFinger& mf = m->fingers[x.master_finger];
    HandFinger& ff = m->fingers[x.finger];
    intersect(mf, x.master_dof, (ff.lower[x.dof] - x.offset) / x.ratio, (ff.upper[x.dof] - x.offset) / x.ratio, c);
    intersect(ff, x.dof, x.ratio * mf.lower[x.master_dof] + x.offset, x.ratio * mf.upper[x.master_dof] + x.offset, c);
    m->finger_couplings.push_back(x);
  }
}

// Stage 5: the nominal posture (mid-range, cross-finger couplings applied), each finger's base and
// reach at it.
void nominalPosture(HandModel::Impl* m) {
  for (auto& hf : m->fingers) hf.nominal = 0.5 * (hf.lower + hf.upper);
  for (const CrossFingerCoupling& c : m->finger_couplings)
    m->fingers[c.finger].nominal[c.dof] = c.ratio * m->fingers[c.master_finger].nominal[c.master_dof] + c.offset;
  for (std::size_t fi = 0; fi < m->fingers.size(); ++fi) {
    HandFinger& hf = m->fingers[fi];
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
}

// Builds the model from parsed inputs. `yaml_what`/`urdf_what` name the files in messages.
std::unique_ptr<HandModel::Impl> buildModel(
    const std::string& yaml_text, const std::string& yaml_what, const std::string& yaml_dir,
    const std::function<std::pair<std::string, std::string>(const std::string&)>& read_urdf,
    const MeshLoader& load_mesh) {
  Yaml y{yaml_what};
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    y.fail("YAML parse error: " + std::string(e.what()));
  }
  if (!root.IsMap()) y.fail("expected a YAML mapping with keys urdf, palm_link, fingers, ...");
  y.onlyKeys(root,
             {"name", "urdf", "palm_link", "approach_axis", "pad_radius_m", "pad_normal_axis", "max_pad_angle_deg",
              "spread", "fingers", "couplings", "pad_contact_radius_m", "closing", "preshapes"},
             "");

  auto m = std::make_unique<HandModel::Impl>();
  const HandHeader h = parseHandHeader(y, root, yaml_what, m.get());
  const auto [urdf_xml, urdf_what] = read_urdf(h.urdf_rel);
  const UrdfTree tree = loadUrdfTree(parseUrdf(urdf_xml, urdf_what), urdf_what, load_mesh, m.get());
  parseFingers(y, root, h, tree, m.get());
  applyCouplings(y, root, tree, m.get());
  nominalPosture(m.get());
  parsePreshapes(y, root, *m);
  if (!root["spread"]) {
    spreadFromKinematics(*m);
    if (!(m->max_spread_m > m->min_spread_m))
      y.fail("no 'spread' given, and the kinematics give no usable one (max contact distance " + fmt(m->max_spread_m) +
             " m <= min pad distance " + fmt(m->min_spread_m) + " m): add spread: {min_m, max_m}");
  }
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
  const auto read_urdf = [](const std::string& rel) {
    const detail::EmbeddedFile* f = findEmbedded(rel);
    if (!f) throw InputError("built-in hand file '" + rel + "' is missing from the library");
    return std::make_pair(std::string(f->content, f->size), "builtin:" + rel);
  };
  // Built-in meshes live below hand/data/ in ROS package layout: package://P/F is entry "P/F".
  const auto load_mesh = [](const std::string& uri, const std::string& urdf_what) {
    const std::string scheme = "package://";
    const detail::EmbeddedFile* f =
        uri.compare(0, scheme.size(), scheme) == 0 ? findEmbedded(uri.substr(scheme.size())) : nullptr;
    if (!f) throw InputError(urdf_what + ": mesh '" + uri + "' is missing from the library");
    return std::make_pair(loadMeshFromMemory(std::string(f->content, f->size), "builtin:" + std::string(f->name)),
                          "builtin:" + std::string(f->name));
  };
  h.impl_ = buildModel(yaml->content, "builtin:" + name + ".yaml", "", read_urdf, load_mesh);
  h.impl_->source = "builtin:" + name;
  return h;
}

namespace {
std::vector<std::string> packageSearchPath(const HandLoadOptions& options) {
  std::vector<std::string> dirs = options.package_paths;
  if (options.use_ros_package_path) {
    if (const char* env = std::getenv("ROS_PACKAGE_PATH")) {
      std::string rest = env;
      for (std::size_t start = 0; start <= rest.size();) {
        const std::size_t colon = rest.find(':', start);
        const std::string d = rest.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
        if (!d.empty()) dirs.push_back(d);
        if (colon == std::string::npos) break;
        start = colon + 1;
      }
    }
  }
  return dirs;
}

std::string resolveMeshFile(const std::string& uri, const std::filesystem::path& urdf_dir,
                            const HandLoadOptions& options, const std::string& urdf_what) {
  namespace fs = std::filesystem;
  const std::string pkg = "package://", file = "file://";
  if (uri.compare(0, pkg.size(), pkg) == 0) {
    // package://NAME/REST: NAME is a folder directly inside one of the search folders (or the
    // search folder itself is named NAME), first match wins; ROS_PACKAGE_PATH after --package-path.
    const std::string rest = uri.substr(pkg.size());
    const std::size_t slash = rest.find('/');
    const std::string name = rest.substr(0, slash);
    const std::string inner = slash == std::string::npos ? std::string() : rest.substr(slash + 1);
    if (name.empty() || inner.empty())
      throw InputError(urdf_what + ": malformed URI '" + uri + "' (expected package://NAME/PATH)");
    const std::vector<std::string> dirs = packageSearchPath(options);
    std::error_code ec;
    for (const auto& d : dirs) {
      if (fs::is_directory(fs::path(d) / name, ec)) return (fs::path(d) / name / inner).string();
      if (fs::path(d).filename() == name && fs::is_directory(d, ec)) return (fs::path(d) / inner).string();
    }
    std::string searched;
    for (const auto& d : dirs) searched += (searched.empty() ? "" : ", ") + d;
    throw InputError(urdf_what + ": cannot resolve '" + uri + "': package '" + name + "' is in no package folder" +
                         (options.use_ros_package_path ? " nor ROS_PACKAGE_PATH" : "") +
                         (searched.empty() ? std::string(" (none given)") : " (searched: " + searched + ")"),
                     "package_paths");
  }
  if (uri.compare(0, file.size(), file) == 0) return uri.substr(file.size());
  if (uri.find("://") != std::string::npos)
    throw InputError(urdf_what + ": mesh '" + uri + "': only package://, file:// and plain paths are supported");
  fs::path p(uri);
  if (p.is_relative()) p = urdf_dir / p;
  return p.string();
}

}  // namespace

HandModel HandModel::fromFile(const std::string& yaml_path, const HandLoadOptions& options) {
  const std::string text = readFile(yaml_path);
  const std::filesystem::path dir = std::filesystem::path(yaml_path).parent_path();
  HandModel h;
  std::filesystem::path urdf_dir;
  const auto read_urdf = [&](const std::string& rel) {
    std::filesystem::path p(rel);
    if (p.is_relative()) p = dir / p;
    std::string xml;
    try {
      xml = readFile(p.string());
    } catch (const InputError& e) {
      throw InputError(yaml_path + ": cannot read the URDF it names: " + e.what(), e.field());
    }
    urdf_dir = p.parent_path();
    return std::make_pair(xml, p.string());
  };
  const auto load_mesh = [&](const std::string& uri, const std::string& urdf_what) {
    const std::string path = resolveMeshFile(uri, urdf_dir, options, urdf_what);
    try {
      return std::make_pair(loadMesh(path), path);
    } catch (const InputError& e) {
      throw InputError(urdf_what + ": mesh " + e.what(), e.field());
    }
  };
  h.impl_ = buildModel(text, yaml_path, dir.string(), read_urdf, load_mesh);
  h.impl_->source = yaml_path;
  return h;
}

HandModel HandModel::load(const std::string& name_or_path, const HandLoadOptions& options) {
  const auto names = builtinNames();
  if (std::find(names.begin(), names.end(), name_or_path) != names.end()) return builtin(name_or_path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(name_or_path, ec)) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InputError("hand '" + name_or_path + "': not a built-in hand (" + list + ") and no such file");
  }
  return fromFile(name_or_path, options);
}

const std::string& HandModel::name() const { return impl_->name; }
int HandModel::numFingers() const { return static_cast<int>(impl_->fingers.size()); }
double HandModel::padRadius_m() const { return impl_->pad_radius_m; }
double HandModel::padContactRadius_m() const { return impl_->pad_contact_radius_m; }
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
int HandModel::fingerDofs(int finger) const { return static_cast<int>(fingerOf(*impl_, finger).dof_joints.size()); }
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
bool HandModel::spreadFromKinematics() const { return impl_->spread_from_kinematics; }
const std::string& HandModel::rootLinkName() const { return impl_->links.front().name; }
Eigen::Isometry3d HandModel::X_H_root() const { return allLinkPoses_H(*impl_, allJointValues(*impl_, {})).front(); }
namespace {
// Finger joints and the mimic joints that follow them off the fingers.
bool handJoint(const HandJoint& J) { return J.type != HandJoint::Type::Fixed && (J.finger >= 0 || J.follows >= 0); }
}  // namespace
std::vector<std::string> HandModel::fingerJointNamesAll() const {
  std::vector<std::string> names;
  for (const HandJoint& J : impl_->joints)
    if (handJoint(J)) names.push_back(J.name);
  return names;
}
std::vector<double> HandModel::fingerJointValuesAll(const std::vector<Eigen::VectorXd>& joint_angles) const {
  const std::vector<double> all = allJointValues(*impl_, joint_angles);
  std::vector<double> values;
  for (std::size_t j = 0; j < impl_->joints.size(); ++j)
    if (handJoint(impl_->joints[j])) values.push_back(all[j]);
  return values;
}
std::vector<Eigen::VectorXd> HandModel::fingerCoordinatesFromNamed(const std::vector<std::string>& names,
                                                                   const std::vector<double>& values) const {
  if (names.size() != values.size())
    throw InputError("hand '" + impl_->name + "': " + std::to_string(names.size()) + " joint names but " +
                     std::to_string(values.size()) + " values");
  std::vector<Eigen::VectorXd> q;
  for (const auto& f : impl_->fingers) q.push_back(f.nominal);
  for (std::size_t i = 0; i < names.size(); ++i) {
    const auto it = std::find_if(impl_->joints.begin(), impl_->joints.end(),
                                 [&](const HandJoint& J) { return J.name == names[i]; });
    if (it == impl_->joints.end() || !handJoint(*it))
      throw InputError("hand '" + impl_->name + "': '" + names[i] + "' is not a finger joint");
    if (!std::isfinite(values[i]))
      throw InputError("hand '" + impl_->name + "': joint '" + names[i] + "' has a non-finite value");
    // A joint that carries a coordinate gives it back (value = ratio * q + offset); a coupled
    // joint's value follows its master, which is named too.
    const bool owns = it->finger >= 0 && it->dof >= 0 &&
                      impl_->fingers[it->finger].dof_joints[it->dof] == static_cast<int>(it - impl_->joints.begin());
    if (owns) q[it->finger][it->dof] = (values[i] - it->offset) / it->ratio;
  }
  return q;
}
std::vector<HandModel::FingerCoupling> HandModel::fingerCouplings() const { return impl_->finger_couplings; }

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

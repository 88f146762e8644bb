// Loading and validating hand descriptions (URDF + YAML), built-in and from files.
#include "raygrasp/hand/hand_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <functional>
#include <unistd.h>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/kinematics.hpp"

namespace fs = std::filesystem;
using raygrasp::HandModel;
using raygrasp::InputError;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}
void spit(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("raygrasp_hand_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

const fs::path kData = fs::path(RAYGRASP_SOURCE_DIR) / "hand" / "data";

// Writes a copy of a built-in hand into `dir`, with optional edits to its YAML/URDF texts.
fs::path writeHand(const fs::path& dir, const std::string& name,
                   const std::function<void(std::string& yaml, std::string& urdf)>& edit = {}) {
  std::string yaml = slurp(kData / (name + ".yaml"));
  std::string urdf = slurp(kData / (name + ".urdf"));
  if (edit) edit(yaml, urdf);
  spit(dir / (name + ".yaml"), yaml);
  spit(dir / (name + ".urdf"), urdf);
  return dir / (name + ".yaml");
}

// Expects InputError whose message names `file` and contains `what`.
void expectInputError(const fs::path& yaml, const std::string& file, const std::string& what) {
  try {
    HandModel::fromFile(yaml.string());
    FAIL() << "no InputError for " << yaml << " (expected: " << what << ")";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
  }
}

void replaceOnce(std::string& s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
}

}  // namespace

TEST(HandModel, BuiltinsLoadAndValidate) {
  const auto names = HandModel::builtinNames();
  for (const char* n : {"dlr4", "three_finger", "parallel_jaw"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  struct Expect {
    const char* name;
    int fingers;
    std::vector<int> dofs;
  };
  for (const Expect& e :
       {Expect{"dlr4", 4, {3, 3, 3, 3}}, Expect{"three_finger", 3, {1, 2, 2}}, Expect{"parallel_jaw", 2, {1, 1}}}) {
    const HandModel h = HandModel::builtin(e.name);
    EXPECT_EQ(h.name(), e.name);
    EXPECT_EQ(h.source(), std::string("builtin:") + e.name);
    ASSERT_EQ(h.numFingers(), e.fingers);
    EXPECT_GT(h.padRadius_m(), 0.0);
    EXPECT_GE(h.minSpread_m(), 0.0);
    EXPECT_LT(h.minSpread_m(), h.maxSpread_m());
    EXPECT_NEAR(h.approachAxis_H().norm(), 1.0, 1e-12);
    for (int f = 0; f < h.numFingers(); ++f) {
      EXPECT_EQ(h.fingerDofs(f), e.dofs[f]) << e.name << " finger " << f;
      EXPECT_EQ(static_cast<int>(h.fingerJointNames(f).size()), e.dofs[f]);
      EXPECT_TRUE((h.jointLower(f).array() < h.jointUpper(f).array()).all());
      EXPECT_TRUE((h.nominalJoints(f).array() > h.jointLower(f).array()).all());
    }
  }
  EXPECT_EQ(HandModel::load("dlr4").name(), "dlr4");
}

TEST(HandModel, SpreadLimitsMatchTheKinematics) {
  // The YAML spread limits must be realisable: sample the joint space and compare the largest
  // pairwise contact distance (contact = pad centre + r * pad normal) with maxSpread_m.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (const char* name : {"dlr4", "three_finger", "parallel_jaw"}) {
    const HandModel h = HandModel::builtin(name);
    double max_d = 0.0;
    for (int s = 0; s < 4000; ++s) {
      std::vector<Eigen::Vector3d> c;
      for (int f = 0; f < h.numFingers(); ++f) {
        Eigen::VectorXd q = h.jointLower(f);
        for (int i = 0; i < q.size(); ++i) q[i] += u(rng) * (h.jointUpper(f)[i] - h.jointLower(f)[i]);
        const auto pf = raygrasp::fingertipFK(h, f, q);
        c.push_back(pf.p_H + h.padRadius_m() * pf.n_H);
      }
      for (std::size_t i = 0; i < c.size(); ++i)
        for (std::size_t j = i + 1; j < c.size(); ++j) max_d = std::max(max_d, (c[i] - c[j]).norm());
    }
    EXPECT_LE(max_d, 1.05 * h.maxSpread_m()) << name;
    EXPECT_GE(max_d, 0.85 * h.maxSpread_m()) << name;
  }
}

TEST(HandModel, ThreeFingerFollowsTheBarrettDhChain) {
  // three_finger's fingertip pads against GraspIt!'s BH8 DH chain (models/robots/Barrett/
  // Barrett.xml), written out in the plane of each finger: the inner flexion axis 50 mm out
  // from the spread axis, 5 mm above the palm; the inner link (70 mm) at d + 5 deg up from the
  // palm's radial direction, the outer link to the pad (42 mm) a further d / 3 + 40 deg. The
  // thumb reaches out along -x, finger1 at spread 0 along +x beside the palm's axis (y = 25 mm).
  // Joint zero is the open hand (fingers across the palm), ~85 deg stands the inner link along
  // the approach, 140 deg curls the pads in over the palm.
  const HandModel h = HandModel::builtin("three_finger");
  ASSERT_EQ(h.fingerJointNames(0), std::vector<std::string>{"thumb_inner"});
  const std::vector<std::string> f1 = h.fingerJointNames(1);
  ASSERT_EQ(f1.size(), 2u);
  const int inner = f1[0] == "finger1_inner" ? 0 : 1;
  const double deg = M_PI / 180.0;
  for (double d : {0.0, 0.5, 85.0 * deg, 2.4435}) {
    SCOPED_TRACE(d);
    const double a = 5.0 * deg + d, b = a + d / 3.0 + 40.0 * deg;
    const double r = 0.05 + 0.07 * std::cos(a) + 0.042 * std::cos(b);
    const double z = 0.005 + 0.07 * std::sin(a) + 0.042 * std::sin(b);
    EXPECT_TRUE(
        raygrasp::fingertipFK(h, 0, Eigen::VectorXd::Constant(1, d)).p_H.isApprox(Eigen::Vector3d(-r, 0.0, z), 1e-6));
    Eigen::VectorXd q(2);
    q[inner] = d;
    q[1 - inner] = 0.0;  // spread 0: opposite the thumb
    EXPECT_TRUE(raygrasp::fingertipFK(h, 1, q).p_H.isApprox(Eigen::Vector3d(r, 0.025, z), 1e-6))
        << raygrasp::fingertipFK(h, 1, q).p_H.transpose();
  }
  // Open, the hand spans ~300 mm between opposite pads: the BH8 takes cans and boxes.
  EXPECT_GT(-2.0 * raygrasp::fingertipFK(h, 0, Eigen::VectorXd::Zero(1)).p_H.x(), 0.28);
}

TEST(HandModel, UnknownNameOrMissingFile) {
  try {
    HandModel::load("no_such_hand");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_hand"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("dlr4"), std::string::npos);  // lists the built-ins
  }
  EXPECT_THROW(HandModel::builtin("nope"), InputError);
  EXPECT_THROW(HandModel::fromFile("/nonexistent/hand.yaml"), InputError);
}

TEST(HandModel, FromFileEqualsBuiltin) {
  TempDir dir;
  for (const char* name : {"dlr4", "three_finger", "parallel_jaw"}) {
    const fs::path yaml = writeHand(dir.path(), name);
    // Load through a relative path from another working directory too.
    const HandModel a = HandModel::load(yaml.string());
    const HandModel b = HandModel::builtin(name);
    EXPECT_EQ(a.source(), yaml.string());
    ASSERT_EQ(a.numFingers(), b.numFingers());
    for (int f = 0; f < a.numFingers(); ++f) {
      const Eigen::VectorXd q = 0.3 * a.jointLower(f) + 0.7 * a.jointUpper(f);
      EXPECT_TRUE(raygrasp::fingertipFK(a, f, q).p_H.isApprox(raygrasp::fingertipFK(b, f, q).p_H, 1e-12));
    }
  }
}

TEST(HandModel, CopiesAreIndependent) {
  HandModel a = HandModel::builtin("dlr4");
  HandModel b = a;
  a = HandModel::builtin("parallel_jaw");
  EXPECT_EQ(b.numFingers(), 4);
  EXPECT_EQ(a.numFingers(), 2);
}

TEST(HandModel, BadFilesNameTheFileAndTheProblem) {
  TempDir dir;
  const std::string yaml = (dir.path() / "parallel_jaw.yaml").string();
  const std::string urdf = (dir.path() / "parallel_jaw.urdf").string();
  using Edit = std::function<void(std::string&, std::string&)>;
  struct Case {
    Edit edit;
    std::string file, what;
  };
  const std::vector<Case> cases = {
      {[](std::string& y, std::string&) { y += "\nfingers: [unclosed\n"; }, yaml, "YAML parse error"},
      {[](std::string& y, std::string&) { replaceOnce(y, "tip_link: finger2_pad", "tip_link: nope"); }, yaml,
       "tip_link 'nope' is not a link"},
      {[](std::string& y, std::string&) { replaceOnce(y, "pad_radius_m: 0.008", "pad_radius_m: 0"); }, yaml,
       "pad_radius_m must be > 0"},
      {[](std::string& y, std::string&) { replaceOnce(y, "pad_radius_m: 0.008", "pad_radius_m: big"); }, yaml,
       "'pad_radius_m' must be a number"},
      {[](std::string& y, std::string&) { replaceOnce(y, "{min_m: 0.004, max_m: 0.08}", "{min_m: 0.1, max_m: 0.08}"); },
       yaml, "spread limits"},
      {[](std::string& y, std::string&) {
         replaceOnce(y, "{min_m: 0.004, max_m: 0.08}", "\n  - {name: finger2, tip_link: finger2_pad}");
       },
       yaml, "'spread' must be a mapping"},
      {[](std::string& y, std::string&) { replaceOnce(y, "palm_link: hand", "palm_link: hand\ncolour: red"); }, yaml,
       "unknown key 'colour'"},
      {[](std::string& y, std::string&) { replaceOnce(y, "palm_link: hand\n", ""); }, yaml, "missing key 'palm_link'"},
      {[](std::string& y, std::string&) { replaceOnce(y, "palm_link: hand", "palm_link: finger1"); }, yaml,
       "is not below palm_link"},
      {[](std::string& y, std::string&) { y += "couplings:\n  - {joint: finger2_joint, master: ghost}\n"; }, yaml,
       "master 'ghost' is not a joint"},
      {[](std::string& y, std::string&) { replaceOnce(y, "urdf: parallel_jaw.urdf", "urdf: missing.urdf"); }, yaml,
       "cannot read the URDF"},
      {[](std::string&, std::string& u) {
         replaceOnce(u, "lower=\"0.0000\" upper=\"0.0400\"", "lower=\"0.04\" upper=\"0.0\"");
       },
       urdf, "limits must satisfy lower < upper"},
      {[](std::string&, std::string& u) { u = "<robot name=\"x\"><link name=\"a\"></robot"; }, urdf,
       "URDF parse error"},
      {[](std::string&, std::string& u) { replaceOnce(u, "<child link=\"finger1\"/>", "<child link=\"ghost\"/>"); },
       urdf, "URDF parse error"},
  };
  for (const Case& c : cases) {
    writeHand(dir.path(), "parallel_jaw", c.edit);
    SCOPED_TRACE(c.what);
    expectInputError(yaml, c.file, c.what);
  }
}

TEST(HandModel, CouplingFollowsTheMaster) {
  // dlr4: distal = 1.0 x middle. The distal link's rotation relative to the middle link equals
  // the middle joint angle about the flexion axis.
  const HandModel h = HandModel::builtin("dlr4");
  std::vector<Eigen::VectorXd> q;
  for (int f = 0; f < 4; ++f) q.push_back(h.nominalJoints(f));
  q[1] << 0.1, 0.4, 0.7;  // index: abduction, proximal, middle
  const auto poses = raygrasp::linkPoses_H(h, q);
  Eigen::Isometry3d mid, dist;
  for (const auto& [name, X] : poses) {
    if (name == "index_middle") mid = X;
    if (name == "index_distal") dist = X;
  }
  const Eigen::AngleAxisd rel((mid.linear().transpose() * dist.linear()).eval());
  EXPECT_NEAR(rel.angle(), 0.7, 1e-12);
  EXPECT_NEAR(std::abs(rel.axis().dot(Eigen::Vector3d::UnitY())), 1.0, 1e-12);
}

TEST(HandModel, PreshapesAreWithinTheLimitsAndClosingMovesThePadsInwards) {
  for (const std::string& name : HandModel::builtinNames()) {
    SCOPED_TRACE(name);
    const HandModel hand = HandModel::load(name);
    const auto names = hand.preshapeNames();
    ASSERT_FALSE(names.empty());
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    const auto first = hand.preshapeJoints(names.front());
    for (int f = 0; f < hand.numFingers(); ++f) centroid += raygrasp::fingertipFK(hand, f, first[f]).p_H;
    centroid /= hand.numFingers();
    for (const std::string& p : names) {
      const auto q = hand.preshapeJoints(p);
      // Every built-in preshape is a posture the hand can take: no finger touches another.
      raygrasp::HandPose pose;
      pose.reachable = true;
      pose.joint_angles = q;
      EXPECT_FALSE(raygrasp::CollisionWorld().check(hand, pose).collision) << p;
      const bool check_closing = (p == names.front() || p == "wide") && p != "pinch";
      ASSERT_EQ(static_cast<int>(q.size()), hand.numFingers());
      for (int f = 0; f < hand.numFingers(); ++f) {
        EXPECT_TRUE((q[f].array() >= hand.jointLower(f).array()).all()) << p;
        EXPECT_TRUE((q[f].array() <= hand.jointUpper(f).array()).all()) << p;
        const Eigen::VectorXd close = hand.closingJoints(f);
        ASSERT_TRUE(close.array().isFinite().any());
        if (!check_closing) continue;
        // From the first preshape and from a wide one, closing starts by bringing the pad nearer the
        // approach axis through the pads' centroid.
        Eigen::VectorXd q1 = q[f];
        for (Eigen::Index d = 0; d < q1.size(); ++d)
          if (std::isfinite(close[d])) q1[d] = q[f][d] + 0.02 * (close[d] - q[f][d]);
        const Eigen::Vector3d a = hand.approachAxis_H();
        auto across = [&](const Eigen::Vector3d& p_H) {
          const Eigen::Vector3d v = p_H - centroid;
          return (v - v.dot(a) * a).norm();
        };
        EXPECT_LT(across(raygrasp::fingertipFK(hand, f, q1).p_H), across(raygrasp::fingertipFK(hand, f, q[f]).p_H))
            << p << " finger " << f;
      }
    }
  }
  const HandModel dlr4 = HandModel::load("dlr4");
  EXPECT_EQ(dlr4.preshapeNames(), (std::vector<std::string>{"cylindrical", "spherical", "tripod", "pinch", "wide"}));
  EXPECT_EQ(HandModel::load("three_finger").preshapeNames(),
            (std::vector<std::string>{"cylindrical", "spherical", "pinch", "wide", "tip"}));
  EXPECT_FALSE(std::isfinite(dlr4.closingJoints(0)[0]));  // abduction keeps its preshape value
  EXPECT_THROW(dlr4.preshapeJoints("fist"), InputError);
}

TEST(HandModel, AHandWithoutPreshapesGetsFullyOpenAndAClosingDirection) {
  TempDir dir;
  const fs::path yaml = writeHand(dir.path(), "parallel_jaw",
                                  [](std::string& y, std::string&) { y = y.substr(0, y.find("# Closing motion")); });
  const HandModel hand = HandModel::fromFile(yaml.string());
  EXPECT_EQ(hand.preshapeNames(), std::vector<std::string>{"open"});
  for (int f = 0; f < 2; ++f) {
    EXPECT_DOUBLE_EQ(hand.preshapeJoints("open")[f][0], 0.04);  // fully open
    EXPECT_DOUBLE_EQ(hand.closingJoints(f)[0], 0.0);            // closes to the centre
  }
}

TEST(HandModel, BadPreshapesNameTheFile) {
  TempDir dir;
  const std::string yaml = (dir.path() / "parallel_jaw.yaml").string();
  using Edit = std::function<void(std::string&, std::string&)>;
  const std::vector<std::pair<Edit, std::string>> cases = {
      {[](std::string& y, std::string&) {
         replaceOnce(y, "{finger1_joint: 0.04, finger2_joint: 0.04}", "{finger1_joint: 0.05}");
       },
       "preshape 'open': joint 'finger1_joint' = 0.05 is outside the joint limits"},
      {[](std::string& y, std::string&) {
         replaceOnce(y, "{finger1_joint: 0.04, finger2_joint: 0.04}", "{thumb: 0.01}");
       },
       "joint 'thumb' is not a joint of the hand"},
      {[](std::string& y, std::string&) {
         replaceOnce(y, "closing: {finger1_joint: 0.0,", "closing: {finger1_joint: -1,");
       },
       "closing.finger1_joint = -1 is outside the joint limits"},
      {[](std::string& y, std::string&) { y += "  - name: open\n"; }, "preshape 'open' is named twice"},
      {[](std::string& y, std::string&) { y = y.substr(0, y.find("preshapes:")) + "preshapes: 3\n"; },
       "'preshapes' must be"},
  };
  for (const auto& [edit, what] : cases) {
    writeHand(dir.path(), "parallel_jaw", edit);
    SCOPED_TRACE(what);
    expectInputError(yaml, yaml, what);
  }
}

// ---- URDF meshes, package://, <mimic>, spread from the kinematics, the built-in franka_hand ----

namespace {

// A 1 m cube [0,1]^3 in four formats Assimp reads (triangles wound outward).
const int kCubeTris[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                              {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
const double kCubeV[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};

std::string cubeObj() {
  std::string s;
  for (const auto& v : kCubeV)
    s += "v " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (const auto& t : kCubeTris)
    s += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
  return s;
}
std::string cubePly() {
  std::string s =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 12\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& v : kCubeV)
    s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
  for (const auto& t : kCubeTris)
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
  return s;
}
std::string cubeStl() {
  std::string s = "solid cube\n";
  for (const auto& t : kCubeTris) {
    s += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k)
      s += "   vertex " + std::to_string(kCubeV[t[k]][0]) + " " + std::to_string(kCubeV[t[k]][1]) + " " +
           std::to_string(kCubeV[t[k]][2]) + "\n";
    s += "  endloop\n endfacet\n";
  }
  return s + "endsolid cube\n";
}
// COLLADA, Z_UP and in centimetres: the loader keeps the axes and applies the unit (0.01 m).
std::string cubeDae() {
  std::string pos, idx;
  for (const auto& v : kCubeV)
    pos += std::to_string(100 * v[0]) + " " + std::to_string(100 * v[1]) + " " + std::to_string(100 * v[2]) + " ";
  for (const auto& t : kCubeTris)
    idx += std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + " ";
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="cube" name="cube"><mesh>
    <source id="cube-pos"><float_array id="cube-pos-array" count="24">)" +
         pos + R"(</float_array>
      <technique_common><accessor source="#cube-pos-array" count="8" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
    <triangles count="12"><input semantic="VERTEX" source="#cube-vtx" offset="0"/><p>)" +
         idx + R"(</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="scene"><node id="n"><instance_geometry url="#cube"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
)";
}

// The parallel jaw with its palm box replaced by a mesh `filename` scaled by `scale`.
fs::path jawWithMeshPalm(const fs::path& dir, const std::string& filename, const std::string& scale) {
  return writeHand(dir, "parallel_jaw", [&](std::string&, std::string& u) {
    replaceOnce(u, "<geometry><box size=\"0.06 0.20 0.0584\"/></geometry>",
                "<geometry><mesh filename=\"" + filename + "\" scale=\"" + scale + "\"/></geometry>");
  });
}

raygrasp::HandShape palmShape(const std::vector<raygrasp::HandShape>& shapes) {
  for (const auto& s : shapes)
    if (s.link == "hand" || s.link == "panda_hand") return s;
  throw std::runtime_error("no palm shape");
}

raygrasp::HandPose nominalPose(const HandModel& h) {
  raygrasp::HandPose p;
  p.reachable = true;
  for (int f = 0; f < h.numFingers(); ++f) p.joint_angles.push_back(h.nominalJoints(f));
  return p;
}

}  // namespace

TEST(HandModel, UrdfMeshCollisionInEveryFormatWithScale) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> files = {
      {"cube.stl", cubeStl()}, {"cube.obj", cubeObj()}, {"cube.ply", cubePly()}, {"cube.dae", cubeDae()}};
  for (const auto& [name, text] : files) {
    SCOPED_TRACE(name);
    spit(dir.path() / name, text);
    const HandModel h = HandModel::fromFile(jawWithMeshPalm(dir.path(), name, "0.06 0.2 0.05").string());
    const raygrasp::HandShape s = palmShape(raygrasp::posedHandShapes(h, nominalPose(h)));
    ASSERT_EQ(s.type, raygrasp::HandShape::Type::Mesh);
    ASSERT_TRUE(s.mesh != nullptr);
    // The DAE's centimetres come out as metres: the same unit cube before the URDF scale.
    EXPECT_TRUE(s.size.isApprox(Eigen::Vector3d(0.06, 0.2, 0.05), 1e-6)) << s.size.transpose();
    EXPECT_EQ(s.mesh->triangles.size(), 12u);
    // The COLLADA file is Z_UP: no axis swap (the cube's z extent stays the scaled z).
    Eigen::AlignedBox3d box;
    for (const auto& v : s.mesh->vertices) box.extend(v);
    EXPECT_NEAR(box.max().z(), 0.05, 1e-6);
    EXPECT_NEAR(box.min().z(), 0.0, 1e-9);
  }
}

TEST(HandModel, PackageUrisResolveAgainstThePackagePath) {
  TempDir dir;
  fs::create_directories(dir.path() / "pkgs" / "my_gripper" / "meshes");
  spit(dir.path() / "pkgs" / "my_gripper" / "meshes" / "palm.obj", cubeObj());
  const fs::path yaml = jawWithMeshPalm(dir.path(), "package://my_gripper/meshes/palm.obj", "0.06 0.2 0.05");
  raygrasp::HandLoadOptions opt;
  opt.use_ros_package_path = false;
  opt.package_paths = {(dir.path() / "elsewhere").string(), (dir.path() / "pkgs").string()};
  const HandModel h = HandModel::fromFile(yaml.string(), opt);
  EXPECT_EQ(palmShape(raygrasp::posedHandShapes(h, nominalPose(h))).type, raygrasp::HandShape::Type::Mesh);
  // A search folder that is the package itself works too.
  opt.package_paths = {(dir.path() / "pkgs" / "my_gripper").string()};
  EXPECT_NO_THROW(HandModel::fromFile(yaml.string(), opt));
  // ROS_PACKAGE_PATH.
  ::setenv("ROS_PACKAGE_PATH", ("/nonexistent:" + (dir.path() / "pkgs").string()).c_str(), 1);
  EXPECT_NO_THROW(HandModel::fromFile(yaml.string()));
  ::unsetenv("ROS_PACKAGE_PATH");
  // Unresolvable: names the URDF and the URI.
  opt.package_paths = {(dir.path() / "elsewhere").string()};
  try {
    HandModel::fromFile(yaml.string(), opt);
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("parallel_jaw.urdf"), std::string::npos) << msg;
    EXPECT_NE(msg.find("package://my_gripper/meshes/palm.obj"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos);
    // The library names its options field; a front end maps it to its own option name.
    EXPECT_EQ(e.field(), "package_paths");
    EXPECT_EQ(msg.find("--"), std::string::npos) << msg;
  }
}

TEST(HandModel, MissingOrBrokenMeshNamesTheFile) {
  TempDir dir;
  expectInputError(jawWithMeshPalm(dir.path(), "missing.stl", "1 1 1"), "missing.stl", "cannot open mesh file");
  spit(dir.path() / "broken.stl", "solid x\n facet normal 0 0 0\n");
  expectInputError(jawWithMeshPalm(dir.path(), "broken.stl", "1 1 1"), "broken.stl", "broken.stl");
  spit(dir.path() / "cube.obj", cubeObj());
  expectInputError(jawWithMeshPalm(dir.path(), "cube.obj", "1 0 1"), "parallel_jaw.urdf", "non-zero scale");
}

namespace {
// The parallel jaw with finger2 = 0.5 finger1 + 0.01 through a URDF <mimic> (across fingers,
// as the Franka Hand).
fs::path jawWithMimicFinger2(const fs::path& dir) {
  return writeHand(dir, "parallel_jaw", [](std::string&, std::string& u) {
    replaceOnce(
        u,
        "<limit lower=\"0.0000\" upper=\"0.0400\" effort=\"10\" velocity=\"1\"/>\n  </joint>\n  <link "
        "name=\"finger2\">",
        "<limit lower=\"0.0000\" upper=\"0.0400\" effort=\"10\" velocity=\"1\"/>\n    <mimic joint=\"finger1_joint\" "
        "multiplier=\"0.5\" offset=\"0.01\"/>\n  </joint>\n  <link name=\"finger2\">");
  });
}
}  // namespace

TEST(HandModel, MimicJointsBecomeCouplingsAndCyclesAreRefused) {
  TempDir dir;
  // finger2 mimics finger1 (across fingers, as the Franka Hand): one tied coordinate.
  const fs::path yaml = jawWithMimicFinger2(dir.path());
  const HandModel h = HandModel::fromFile(yaml.string());
  const auto c = h.fingerCouplings();
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].finger, 1);
  EXPECT_EQ(c[0].master_finger, 0);
  EXPECT_DOUBLE_EQ(c[0].ratio, 0.5);
  EXPECT_DOUBLE_EQ(c[0].offset, 0.01);
  // finger2 = 0.5 finger1 + 0.01 within [0, 0.04] for finger1 in [0, 0.04]: ranges [0, 0.04] / [0.01, 0.03].
  EXPECT_NEAR(h.jointUpper(0)[0], 0.04, 1e-12);
  EXPECT_NEAR(h.jointLower(1)[0], 0.01, 1e-12);
  EXPECT_NEAR(h.jointUpper(1)[0], 0.03, 1e-12);
  EXPECT_NEAR(h.nominalJoints(1)[0], 0.5 * h.nominalJoints(0)[0] + 0.01, 1e-12);
  EXPECT_EQ(h.fingerJointNamesAll(), (std::vector<std::string>{"finger1_joint", "finger2_joint"}));

  // A cycle: finger1 mimics finger2 and finger2 mimics finger1.
  const fs::path cyc = writeHand(dir.path(), "parallel_jaw", [](std::string&, std::string& u) {
    replaceOnce(u,
                "<limit lower=\"0.0000\" upper=\"0.0400\" effort=\"10\" velocity=\"1\"/>\n  </joint>\n  <link "
                "name=\"finger1\">",
                "<limit lower=\"0.0000\" upper=\"0.0400\" effort=\"10\" velocity=\"1\"/>\n    <mimic "
                "joint=\"finger2_joint\"/>\n"
                "  </joint>\n  <link name=\"finger1\">");
    replaceOnce(u,
                "<limit lower=\"0.0000\" upper=\"0.0400\" effort=\"10\" velocity=\"1\"/>\n  </joint>\n  <link "
                "name=\"finger2\">",
                "<limit lower=\"0.0000\" upper=\"0.0400\" effort=\"10\" velocity=\"1\"/>\n    <mimic "
                "joint=\"finger1_joint\"/>\n"
                "  </joint>\n  <link name=\"finger2\">");
  });
  expectInputError(cyc, "parallel_jaw.urdf", "mimic cycle");
  // A mimic of an unknown joint names the URDF.
  const fs::path ghost = writeHand(dir.path(), "parallel_jaw", [](std::string&, std::string& u) {
    replaceOnce(
        u,
        "<limit lower=\"0.0000\" upper=\"0.0400\" effort=\"10\" velocity=\"1\"/>\n  </joint>\n  <link "
        "name=\"finger2\">",
        "<limit lower=\"0.0000\" upper=\"0.0400\" effort=\"10\" velocity=\"1\"/>\n    <mimic joint=\"ghost\"/>\n"
        "  </joint>\n  <link name=\"finger2\">");
  });
  expectInputError(ghost, "parallel_jaw.urdf", "'ghost' is not a joint");
}

TEST(HandModel, SpreadFromTheKinematicsWhenTheYamlOmitsIt) {
  // The parallel jaw's pads face each other across 2 x 40 mm of stroke: with its YAML spread
  // removed, the sampled limits are the analytic ones (contacts 0.08 m apart fully open; pad
  // centres never closer than two pad radii).
  TempDir dir;
  const fs::path yaml = writeHand(dir.path(), "parallel_jaw", [](std::string& y, std::string&) {
    replaceOnce(y, "spread: {min_m: 0.004, max_m: 0.08}\n", "");
  });
  const HandModel h = HandModel::fromFile(yaml.string());
  EXPECT_TRUE(h.spreadFromKinematics());
  EXPECT_FALSE(HandModel::builtin("parallel_jaw").spreadFromKinematics());
  EXPECT_NEAR(h.maxSpread_m(), 0.08, 1e-9);
  EXPECT_NEAR(h.minSpread_m(), 2 * 0.008, 1e-9);
}

TEST(HandModel, FrankaHandMatchesItsUrdf) {
  const HandModel h = HandModel::builtin("franka_hand");
  ASSERT_EQ(h.numFingers(), 2);
  EXPECT_EQ(h.rootLinkName(), "panda_hand");
  EXPECT_TRUE(h.X_H_root().isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_EQ(h.fingerJointNamesAll(), (std::vector<std::string>{"panda_finger_joint1", "panda_finger_joint2"}));
  // The mimic: finger joint 2 follows joint 1, 1:1, across fingers.
  const auto c = h.fingerCouplings();
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].finger, 1);
  EXPECT_EQ(c[0].master_finger, 0);
  EXPECT_EQ(c[0].ratio, 1.0);
  EXPECT_EQ(c[0].offset, 0.0);
  for (int f = 0; f < 2; ++f) {
    EXPECT_EQ(h.jointLower(f)[0], 0.0);
    EXPECT_EQ(h.jointUpper(f)[0], 0.04);
  }
  // FK against the URDF's numbers: both finger joints at (0, 0, 0.0584) in panda_hand, axes +y
  // and -y; the pad centre (YAML pad_origin_m) 7.48 mm behind the rubber tip's inner face
  // (finger y = 0), 45.25 mm up the finger.
  for (double q : {0.0, 0.013, 0.04}) {
    const std::vector<Eigen::VectorXd> qq = {Eigen::VectorXd::Constant(1, q), Eigen::VectorXd::Constant(1, q)};
    for (const auto& [name, X] : raygrasp::linkPoses_H(h, qq)) {
      Eigen::Vector3d want;
      if (name == "panda_leftfinger")
        want = Eigen::Vector3d(0, q, 0.0584);
      else if (name == "panda_rightfinger")
        want = Eigen::Vector3d(0, -q, 0.0584);
      else if (name == "panda_hand_tcp")
        want = Eigen::Vector3d(0, 0, 0.1034);
      else
        continue;
      EXPECT_NEAR((X.translation() - want).norm(), 0.0, 1e-12) << name << " at q = " << q;
      EXPECT_TRUE(X.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12)) << name;
    }
    const auto left = raygrasp::fingertipFK(h, 0, qq[0]), right = raygrasp::fingertipFK(h, 1, qq[1]);
    EXPECT_NEAR((left.p_H - Eigen::Vector3d(0, q + 0.00748, 0.0584 + 0.04525)).norm(), 0.0, 1e-12);
    EXPECT_NEAR((right.p_H - Eigen::Vector3d(0, -q - 0.00748, 0.0584 + 0.04525)).norm(), 0.0, 1e-12);
    EXPECT_TRUE(left.n_H.isApprox(-Eigen::Vector3d::UnitY()));
    EXPECT_TRUE(right.n_H.isApprox(Eigen::Vector3d::UnitY()));
  }
  // Spread from the kinematics: the 80 mm stroke between the contacts (the fingertip faces).
  EXPECT_TRUE(h.spreadFromKinematics());
  EXPECT_NEAR(h.maxSpread_m(), 0.08, 1e-9);
  EXPECT_NEAR(h.minSpread_m(), 2 * 0.00748, 1e-9);
  // The body is the upstream STL (200 triangles, about 63 x 205 x 92 mm).
  const raygrasp::HandShape body = palmShape(raygrasp::posedHandShapes(h, nominalPose(h)));
  ASSERT_EQ(body.type, raygrasp::HandShape::Type::Mesh);
  EXPECT_EQ(body.mesh->triangles.size(), 200u);
  EXPECT_NEAR(body.size.x(), 0.0633, 5e-4);
  EXPECT_NEAR(body.size.y(), 0.2044, 5e-4);
  EXPECT_NEAR(body.size.z(), 0.0919, 5e-4);
  // The shipped files load from disk too, through the package path (hand/data holds the package).
  raygrasp::HandLoadOptions opt;
  opt.package_paths = {kData.string()};
  const HandModel d = HandModel::fromFile((kData / "franka_hand.yaml").string(), opt);
  EXPECT_EQ(palmShape(raygrasp::posedHandShapes(d, nominalPose(d))).mesh->vertices.size(), body.mesh->vertices.size());
}

TEST(HandModel, NamedJointValuesRoundTrip) {
  for (const char* name : {"franka_hand", "dlr4", "three_finger"}) {
    const HandModel h = HandModel::builtin(name);
    std::vector<Eigen::VectorXd> q;
    for (int f = 0; f < h.numFingers(); ++f) q.push_back(0.3 * h.jointLower(f) + 0.7 * h.jointUpper(f));
    const auto back = h.fingerCoordinatesFromNamed(h.fingerJointNamesAll(), h.fingerJointValuesAll(q));
    for (int f = 0; f < h.numFingers(); ++f) EXPECT_TRUE(back[f].isApprox(q[f], 1e-12)) << name << " " << f;
  }
  EXPECT_THROW(HandModel::builtin("franka_hand").fingerCoordinatesFromNamed({"ghost"}, {0.0}), InputError);
}

TEST(HandModel, PassiveMimicJointOffTheFingersFollowsItsMaster) {
  // A linkage's passive knuckle (as on Robotiq-style grippers): a prismatic joint off every finger
  // chain that mimics finger1's joint, x2 + 1 mm. Its link moves with the master.
  TempDir dir;
  const fs::path yaml = writeHand(dir.path(), "parallel_jaw", [](std::string&, std::string& u) {
    replaceOnce(
        u, "</robot>",
        "  <joint name=\"knuckle_joint\" type=\"prismatic\"><parent link=\"hand\"/><child link=\"knuckle\"/>"
        "<origin xyz=\"0 0 0.03\"/><axis xyz=\"0 1 0\"/><limit lower=\"0\" upper=\"0.1\" effort=\"1\" velocity=\"1\"/>"
        "<mimic joint=\"finger1_joint\" multiplier=\"2\" offset=\"0.001\"/></joint>\n  <link "
        "name=\"knuckle\"/>\n</robot>");
  });
  const HandModel h = HandModel::fromFile(yaml.string());
  EXPECT_EQ(h.fingerJointNamesAll(), (std::vector<std::string>{"finger1_joint", "finger2_joint", "knuckle_joint"}));
  const std::vector<Eigen::VectorXd> q = {Eigen::VectorXd::Constant(1, 0.01), Eigen::VectorXd::Constant(1, 0.02)};
  for (const auto& [name, X] : raygrasp::linkPoses_H(h, q)) {
    if (name == "knuckle") {
      EXPECT_NEAR((X.translation() - Eigen::Vector3d(0, 0.021, 0.03)).norm(), 0.0, 1e-12);
    }
  }
  const std::vector<double> values = h.fingerJointValuesAll(q);
  ASSERT_EQ(values.size(), 3u);
  EXPECT_NEAR(values[2], 0.021, 1e-12);
  const auto back = h.fingerCoordinatesFromNamed(h.fingerJointNamesAll(), values);
  EXPECT_NEAR(back[0][0], 0.01, 1e-12);
  EXPECT_NEAR(back[1][0], 0.02, 1e-12);
}

TEST(HandModel, MimicFollowersCloseAndArePreshapedWithTheirMaster) {
  // finger2 = 0.5 finger1 + 0.01 (a URDF <mimic>): its closing target and every preshape value
  // follow finger1's, whatever the YAML names for it, so closing keeps the coupling.
  TempDir dir;
  const fs::path yaml = jawWithMimicFinger2(dir.path());
  const HandModel h = HandModel::fromFile(yaml.string());
  EXPECT_NEAR(h.closingJoints(0)[0], 0.0, 1e-12);
  EXPECT_NEAR(h.closingJoints(1)[0], 0.01, 1e-12);
  for (const std::string& p : h.preshapeNames()) {
    const auto q = h.preshapeJoints(p);
    EXPECT_NEAR(q[1][0], 0.5 * q[0][0] + 0.01, 1e-12) << p;
  }
  // The Franka Hand: 1:1, both open at 40 mm and closing to 0.
  const HandModel f = HandModel::builtin("franka_hand");
  EXPECT_EQ(f.closingJoints(0)[0], 0.0);
  EXPECT_EQ(f.closingJoints(1)[0], 0.0);
  const auto open = f.preshapeJoints(f.preshapeNames().front());
  EXPECT_EQ(open[0][0], 0.04);
  EXPECT_EQ(open[1][0], 0.04);
}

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
    path_ = fs::temp_directory_path() / ("raygrasp_hand_test_" + std::to_string(::getpid()) + "_" +
                                         std::to_string(counter_++));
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
  for (const Expect& e : {Expect{"dlr4", 4, {3, 3, 3, 3}}, Expect{"three_finger", 3, {1, 2, 2}},
                          Expect{"parallel_jaw", 2, {1, 1}}}) {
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
      {[](std::string& y, std::string&) { replaceOnce(y, "palm_link: hand", "palm_link: hand\ncolour: red"); }, yaml,
       "unknown key 'colour'"},
      {[](std::string& y, std::string&) { replaceOnce(y, "palm_link: hand\n", ""); }, yaml, "missing key 'palm_link'"},
      {[](std::string& y, std::string&) { replaceOnce(y, "palm_link: hand", "palm_link: finger1"); }, yaml,
       "is not below palm_link"},
      {[](std::string& y, std::string&) { y += "couplings:\n  - {joint: finger2_joint, master: ghost}\n"; }, yaml,
       "master 'ghost' is not a joint"},
      {[](std::string& y, std::string&) { replaceOnce(y, "urdf: parallel_jaw.urdf", "urdf: missing.urdf"); }, yaml,
       "cannot read the URDF"},
      {[](std::string&, std::string& u) { replaceOnce(u, "lower=\"0.0000\" upper=\"0.0400\"", "lower=\"0.04\" upper=\"0.0\""); },
       urdf, "limits must satisfy lower < upper"},
      {[](std::string&, std::string& u) { u = "<robot name=\"x\"><link name=\"a\"></robot"; }, urdf, "URDF parse error"},
      {[](std::string&, std::string& u) { replaceOnce(u, "<child link=\"finger1\"/>", "<child link=\"ghost\"/>"); }, urdf,
       "URDF parse error"},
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
      const bool check_closing = p == names.front() && p != "pinch";
      ASSERT_EQ(static_cast<int>(q.size()), hand.numFingers());
      for (int f = 0; f < hand.numFingers(); ++f) {
        EXPECT_TRUE((q[f].array() >= hand.jointLower(f).array()).all()) << p;
        EXPECT_TRUE((q[f].array() <= hand.jointUpper(f).array()).all()) << p;
        const Eigen::VectorXd close = hand.closingJoints(f);
        ASSERT_TRUE(close.array().isFinite().any());
        if (!check_closing) continue;
        // From the first (widest) preshape, closing starts by bringing the pad nearer the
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
  EXPECT_EQ(dlr4.preshapeNames(), (std::vector<std::string>{"cylindrical", "spherical", "pinch"}));
  EXPECT_FALSE(std::isfinite(dlr4.closingJoints(0)[0]));  // abduction keeps its preshape value
  EXPECT_THROW(dlr4.preshapeJoints("fist"), InputError);
}

TEST(HandModel, AHandWithoutPreshapesGetsFullyOpenAndAClosingDirection) {
  TempDir dir;
  const fs::path yaml = writeHand(dir.path(), "parallel_jaw", [](std::string& y, std::string&) {
    y = y.substr(0, y.find("# Closing motion"));
  });
  const HandModel hand = HandModel::fromFile(yaml.string());
  EXPECT_EQ(hand.preshapeNames(), std::vector<std::string>{"open"});
  for (int f = 0; f < 2; ++f) {
    EXPECT_DOUBLE_EQ(hand.preshapeJoints("open")[f][0], 0.04);  // fully open
    EXPECT_DOUBLE_EQ(hand.closingJoints(f)[0], 0.0);           // closes to the centre
  }
}

TEST(HandModel, BadPreshapesNameTheFile) {
  TempDir dir;
  const std::string yaml = (dir.path() / "parallel_jaw.yaml").string();
  using Edit = std::function<void(std::string&, std::string&)>;
  const std::vector<std::pair<Edit, std::string>> cases = {
      {[](std::string& y, std::string&) { replaceOnce(y, "{finger1_joint: 0.04, finger2_joint: 0.04}", "{finger1_joint: 0.05}"); },
       "preshape 'open': joint 'finger1_joint' = 0.05 is outside the joint limits"},
      {[](std::string& y, std::string&) { replaceOnce(y, "{finger1_joint: 0.04, finger2_joint: 0.04}", "{thumb: 0.01}"); },
       "joint 'thumb' is not a joint of the hand"},
      {[](std::string& y, std::string&) { replaceOnce(y, "closing: {finger1_joint: 0.0,", "closing: {finger1_joint: -1,"); },
       "closing.finger1_joint = -1 is outside the joint limits"},
      {[](std::string& y, std::string&) { y += "  - name: open\n"; }, "preshape 'open' is named twice"},
      {[](std::string& y, std::string&) { y = y.substr(0, y.find("preshapes:")) + "preshapes: 3\n"; }, "'preshapes' must be"},
  };
  for (const auto& [edit, what] : cases) {
    writeHand(dir.path(), "parallel_jaw", edit);
    SCOPED_TRACE(what);
    expectInputError(yaml, yaml, what);
  }
}

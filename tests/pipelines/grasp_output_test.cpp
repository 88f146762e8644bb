// moveit_msgs/Grasp fields of planned grasps: every field against the posed hand, the posed hand
// rebuilt from grasp_pose and grasp_posture alone, base-frame output, rigid-transform files.
#include "raygrasp/pipelines/grasp_output.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/hand/kinematics.hpp"
#include "raygrasp/pipelines/plan_flow.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using raygrasp::HandModel;

namespace {

Eigen::Vector3d v3(const json& j) {
  return Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}

raygrasp::PlanFlowResult planOn(const raygrasp::TriangleMesh& mesh, const std::string& hand, int candidates,
                                const raygrasp::RobotGraspOptions& robot = {}) {
  raygrasp::PlanFlowOptions o;
  o.hand = hand;
  o.planner.num_candidates = candidates;
  o.planner.threads = 1;
  o.planner.max_grasps = 0;
  o.robot = robot;
  return raygrasp::runPlanFlowOnMesh(mesh, "box", o);
}

// The hand rebuilt from the robot-stack fields alone: X_WH from grasp_pose (the root link's
// pose) and the finger coordinates from grasp_posture's named joint values.
raygrasp::HandPose rebuild(const HandModel& h, const json& g, const Eigen::Isometry3d& X_WB) {
  const json& gp = g["grasp_pose"];
  const json& o = gp["orientation"];
  Eigen::Isometry3d X_BR = Eigen::Isometry3d::Identity();
  X_BR.linear() = Eigen::Quaterniond(o[3].get<double>(), o[0].get<double>(), o[1].get<double>(), o[2].get<double>())
                      .toRotationMatrix();
  X_BR.translation() = v3(gp["position"]);
  raygrasp::HandPose p;
  p.reachable = true;
  p.X_WH = X_WB * X_BR * h.X_H_root().inverse();
  p.joint_angles = h.fingerCoordinatesFromNamed(g["grasp_posture"]["joint_names"].get<std::vector<std::string>>(),
                                                g["grasp_posture"]["positions"].get<std::vector<double>>());
  return p;
}

// Checks every robot-stack field of one grasp against its contacts (from the ray caster, not the
// hand's kinematics): the rebuilt hand's pads touch them with their faces towards the object.
void checkGrasp(const HandModel& h, const json& g, const Eigen::Isometry3d& X_WB, const std::string& frame) {
  for (const char* key : {"id", "grasp_pose", "pre_grasp_approach", "post_grasp_retreat", "pre_grasp_posture",
                          "grasp_posture", "grasp_quality"})
    ASSERT_TRUE(g.contains(key)) << key;
  EXPECT_EQ(g["grasp_pose"]["frame_id"], frame);
  const json& o = g["grasp_pose"]["orientation"];
  const Eigen::Vector4d q(o[0].get<double>(), o[1].get<double>(), o[2].get<double>(), o[3].get<double>());
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  EXPECT_GE(q[3], 0.0);
  EXPECT_EQ(g["grasp_quality"].get<double>(), g["quality"]["value"].get<double>());
  const std::vector<std::string> names = g["grasp_posture"]["joint_names"];
  EXPECT_EQ(names, h.fingerJointNamesAll());
  EXPECT_EQ(g["pre_grasp_posture"]["joint_names"], g["grasp_posture"]["joint_names"]);

  const raygrasp::HandPose p = rebuild(h, g, X_WB);
  const json& contacts = g["contacts"];
  // Every finger touches (contacts generator), or at least min(3, fingers) do (hand-first: a
  // finger that closes on nothing adds no contact); "fingers" names each contact's finger.
  ASSERT_LE(static_cast<int>(contacts.size()), h.numFingers());
  ASSERT_GE(static_cast<int>(contacts.size()), std::min(3, h.numFingers()));
  ASSERT_EQ(g["fingers"].size(), contacts.size());
  for (std::size_t j = 0; j < contacts.size(); ++j) {
    const int f = g["fingers"][j].get<int>();
    ASSERT_GE(f, 0);
    ASSERT_LT(f, h.numFingers());
    const raygrasp::PadFrame pad = raygrasp::fingertipFK(h, f, p.joint_angles[f]);
    // The pad sphere touches its contact: its centre one pad radius out along the surface
    // normal (within the planner's reach tolerance, PlannerOptions::hand_pose: 1 mm), its face
    // within the allowed angle of the inward normal.
    const Eigen::Vector3d c = v3(contacts[j]["position"]), n = v3(contacts[j]["normal"]).normalized();
    EXPECT_LT((p.X_WH * pad.p_H - (c + h.padRadius_m() * n)).norm(), 1e-3 + 1e-9) << "finger " << f;
    EXPECT_LT(std::acos(std::clamp((p.X_WH.linear() * pad.n_H).dot(-n), -1.0, 1.0)), h.maxPadAngle_rad() + 1e-6);
  }
  // Joint limits and mimic couplings hold in the posture.
  for (int f = 0; f < h.numFingers(); ++f) {
    EXPECT_TRUE((p.joint_angles[f].array() >= h.jointLower(f).array() - 1e-9).all());
    EXPECT_TRUE((p.joint_angles[f].array() <= h.jointUpper(f).array() + 1e-9).all());
  }
  for (const auto& k : h.fingerCouplings())
    EXPECT_NEAR(p.joint_angles[k.finger][k.dof], k.ratio * p.joint_angles[k.master_finger][k.master_dof] + k.offset,
                1e-9);
  // The same posed hand as the planner's own X_WH and joint angles.
  Eigen::Matrix4d X_plan;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) X_plan(r, c) = g["X_WH"][r][c].get<double>();
  EXPECT_TRUE(p.X_WH.matrix().isApprox(X_plan, 1e-9));

  // Approach: the hand's approach axis in the root frame; the retreat its opposite.
  const json& ap = g["pre_grasp_approach"];
  EXPECT_EQ(ap["direction"]["frame_id"], h.rootLinkName());
  const Eigen::Vector3d a_R = v3(ap["direction"]["vector"]);
  EXPECT_TRUE((h.X_H_root().linear() * a_R).isApprox(h.approachAxis_H(), 1e-12));
  EXPECT_TRUE(v3(g["post_grasp_retreat"]["direction"]["vector"]).isApprox(-a_R, 1e-12));
  EXPECT_GT(ap["desired_distance"].get<double>(), ap["min_distance"].get<double>());
  EXPECT_GT(ap["min_distance"].get<double>(), 0.0);

  // Pre-grasp posture: open, every pad farther from its contact along the pad normal.
  raygrasp::HandPose open = p;
  open.joint_angles =
      h.fingerCoordinatesFromNamed(g["pre_grasp_posture"]["joint_names"].get<std::vector<std::string>>(),
                                   g["pre_grasp_posture"]["positions"].get<std::vector<double>>());
  // (A hand-first grasp's pre-grasp posture is the preshape it closed from, checked free.)
  if (g.contains("preshape")) {
    const auto pre = h.preshapeJoints(g["preshape"].get<std::string>());
    for (int f = 0; f < h.numFingers(); ++f)
      EXPECT_TRUE(open.joint_angles[f].isApprox(pre[f], 1e-12)) << "finger " << f;
    EXPECT_FALSE(raygrasp::CollisionWorld().check(h, open).collision);
  } else {
    for (int f = 0; f < h.numFingers(); ++f) {
      const raygrasp::PadFrame a = raygrasp::fingertipFK(h, f, p.joint_angles[f]);
      const raygrasp::PadFrame b = raygrasp::fingertipFK(h, f, open.joint_angles[f]);
      EXPECT_LE((b.p_H - a.p_H).dot(a.n_H), 1e-12) << "finger " << f << " closes in the pre-grasp posture";
    }
  }
  if (h.numFingers() == 2) {
    EXPECT_NEAR(g["width"].get<double>(), (v3(contacts[0]["position"]) - v3(contacts[1]["position"])).norm(), 1e-12);
  }
}

}  // namespace

TEST(GraspOutput, EveryFieldMatchesThePosedHand) {
  const raygrasp::TriangleMesh box = raygrasp::makeBoxMesh(Eigen::Vector3d(0.03, 0.025, 0.04));
  for (const char* hand : {"franka_hand", "parallel_jaw", "dlr4"}) {
    SCOPED_TRACE(hand);
    const HandModel h = HandModel::builtin(hand);
    const raygrasp::PlanFlowResult r = planOn(box, hand, std::string(hand) == "dlr4" ? 300 : 60);
    ASSERT_EQ(r.exit_status, 0) << r.reason;
    const json& grasps = r.output["grasps"];
    ASSERT_FALSE(grasps.empty());
    for (std::size_t i = 0; i < grasps.size(); ++i) {
      EXPECT_EQ(grasps[i]["id"], "grasp_" + std::to_string(i));
      checkGrasp(h, grasps[i], Eigen::Isometry3d::Identity(), "object");
    }
  }
}

TEST(GraspOutput, BaseFrameAndFrameId) {
  const raygrasp::TriangleMesh box = raygrasp::makeBoxMesh(Eigen::Vector3d(0.03, 0.025, 0.04));
  const HandModel h = HandModel::builtin("franka_hand");
  raygrasp::RobotGraspOptions robot;
  robot.has_base = true;
  robot.X_BW = Eigen::Translation3d(0.4, -0.1, 0.7) * Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized());
  const raygrasp::PlanFlowResult r = planOn(box, "franka_hand", 40, robot);
  ASSERT_EQ(r.exit_status, 0) << r.reason;
  for (const json& g : r.output["grasps"]) checkGrasp(h, g, robot.X_BW.inverse(), "base");
  robot.frame_id = "panda_link0";
  const raygrasp::PlanFlowResult named = planOn(box, "franka_hand", 40, robot);
  EXPECT_EQ(named.output["grasps"][0]["grasp_pose"]["frame_id"], "panda_link0");
}

TEST(GraspOutput, RigidTransformFiles) {
  const fs::path dir = fs::temp_directory_path() / ("raygrasp_grasp_output_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  const Eigen::Isometry3d X = Eigen::Translation3d(0.1, 0.2, 0.3) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ());
  std::ostringstream m;
  m.precision(17);
  m << "# base from camera\n";
  for (int r = 0; r < 4; ++r)
    m << X.matrix()(r, 0) << " " << X.matrix()(r, 1) << " " << X.matrix()(r, 2) << " " << X.matrix()(r, 3) << "\n";
  EXPECT_TRUE(raygrasp::loadRigidTransform(write("m.txt", m.str())).isApprox(X, 1e-12));
  const Eigen::Quaterniond q(X.linear());
  std::ostringstream y;
  y.precision(17);
  y << "translation: [0.1, 0.2, 0.3]\nrotation: {x: " << q.x() << ", y: " << q.y() << ", z: " << q.z()
    << ", w: " << q.w() << "}\n";
  EXPECT_TRUE(raygrasp::loadRigidTransform(write("q.yaml", y.str())).isApprox(X, 1e-12));
  EXPECT_TRUE(raygrasp::loadRigidTransform(write("q.json", "[0.1, 0.2, 0.3, " + std::to_string(q.x()) + ", " +
                                                               std::to_string(q.y()) + ", " + std::to_string(q.z()) +
                                                               ", " + std::to_string(q.w()) + "]"))
                  .isApprox(X, 1e-5));
  for (const auto& [name, text] :
       std::vector<std::pair<std::string, std::string>>{{"scaled.txt", "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n"},
                                                        {"mirror.txt", "-1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"},
                                                        {"row.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 1 1\n"},
                                                        {"quat.txt", "0 0 0 0 0 0 2\n"},
                                                        {"count.txt", "1 2 3\n"}}) {
    try {
      raygrasp::loadRigidTransform(write(name, text));
      ADD_FAILURE() << name;
    } catch (const raygrasp::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}

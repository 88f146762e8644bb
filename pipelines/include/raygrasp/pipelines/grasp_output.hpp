#pragma once
// Grasps as a robot stack takes them: the fields of moveit_msgs/Grasp (MoveIt and the
// pick-and-place stacks built on it), written as JSON next to each grasp's planner fields.
// Frames: W = the flow's frame (the object mesh's for `plan`, the scan's for `scan`), B = the
// frame the robot-stack fields are written in (W unless a base transform X_BW is given), R = the
// hand's URDF root link, H = its palm frame.

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "raygrasp/grasping/planner.hpp"

namespace CLI {
class App;
}

namespace raygrasp {

class HandModel;

struct RobotGraspOptions {
  /// grasp_pose.frame_id; empty: the flow's default ("object" for plan, "scan" for scan, "base"
  /// when a base transform is given).
  std::string frame_id;
  /// Pose of the flow's frame W in the robot base frame B (`--base-from-camera FILE`).
  bool has_base = false;
  Eigen::Isometry3d X_BW = Eigen::Isometry3d::Identity();
  /// pre_grasp_approach / post_grasp_retreat distances along the approach axis (m).
  double approach_desired_m = 0.10, approach_min_m = 0.05;
  double retreat_desired_m = 0.10, retreat_min_m = 0.05;
  /// The frame the fields are written in (frame_id or the flow's default, as described above).
  std::string frameId(const std::string& flow_default) const;
};

/// Adds to grasps_json[i] (the planner's JSON of grasps[i]) the moveit_msgs/Grasp fields:
///  - "id": id_prefix + "grasp_" + i;
///  - "grasp_pose": {"frame_id", "position": [x, y, z], "orientation": [x, y, z, w]}: X_BR, the
///    root link's pose (quaternion with w >= 0);
///  - "pre_grasp_approach" / "post_grasp_retreat": {"direction": {"frame_id": root link,
///    "vector": unit [x, y, z] in R}, "desired_distance", "min_distance"}: the approach axis,
///    and its opposite for the retreat (back out the way the hand came);
///  - "pre_grasp_posture" / "grasp_posture": {"joint_names", "positions"}: every finger joint,
///    mimic joints included (HandModel::fingerJointNamesAll). The grasp posture is the planned
///    one; the pre-grasp posture opens it: each coordinate goes to the limit that moves its pad
///    away from the contact (n . dp/dq sign), couplings kept;
///  - "grasp_quality": the planner's quality value;
///  - "width" (two-finger hands): the distance between the two contacts (m).
/// Grasps without a hand pose (planning with --no-collision) get only id and grasp_quality.
void addRobotGraspFields(nlohmann::json& grasps_json, const std::vector<PlannedGrasp>& grasps, const HandModel& hand,
                         const RobotGraspOptions& options, const std::string& flow_frame,
                         const std::string& id_prefix = "");

/// Reads a rigid transform from a text file (JSON, YAML or plain): the numbers it holds, in
/// order, are either a 4x4 matrix (16 numbers, row-major) or a position and a quaternion
/// (7 numbers: x y z qx qy qz qw). InputError naming the file unless it is rigid (rotation
/// orthonormal with det +1 and last row 0 0 0 1 within 1e-4; a unit quaternion within 1e-3);
/// `option` is the command-line option its messages name.
Eigen::Isometry3d loadRigidTransform(const std::string& path, const std::string& option = "--base-from-camera");

/// Registers --frame-id on a command and, when `with_base`, --base-from-camera.
void addRobotGraspOptions(CLI::App& app, RobotGraspOptions& options, bool with_base);

}  // namespace raygrasp

// moveit_msgs/Grasp fields for planned grasps (grasp_output.hpp).
#include "raygrasp/pipelines/grasp_output.hpp"

#include <CLI/CLI.hpp>
#include <Eigen/SVD>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/hand/kinematics.hpp"
#include "raygrasp/pipelines/json_io.hpp"

namespace raygrasp {

namespace {

nlohmann::json posture(const HandModel& hand, const std::vector<Eigen::VectorXd>& q) {
  return {{"joint_names", hand.fingerJointNamesAll()}, {"positions", hand.fingerJointValuesAll(q)}};
}

// Each coordinate at the limit that moves its pad away from the contact: the sign of
// n . dp/dq_k (n the pad normal, towards the object) says which way closes; a coordinate that
// does not move the pad along n (a spread joint) keeps its grasp value. Followers of
// cross-finger couplings are then set from their masters.
std::vector<Eigen::VectorXd> openPosture(const HandModel& hand, const std::vector<Eigen::VectorXd>& q) {
  std::vector<Eigen::VectorXd> open = q;
  for (int f = 0; f < hand.numFingers(); ++f) {
    Eigen::Matrix<double, 3, Eigen::Dynamic> Jp, Jn;
    fingertipJacobian(hand, f, q[f], &Jp, &Jn);
    const Eigen::Vector3d n = fingertipFK(hand, f, q[f]).n_H;
    const Eigen::VectorXd lo = hand.jointLower(f), hi = hand.jointUpper(f);
    for (Eigen::Index k = 0; k < q[f].size(); ++k) {
      const double s = n.dot(Jp.col(k));
      const double scale = std::max(Jp.col(k).norm(), 1e-12);
      if (std::abs(s) < 1e-3 * scale) continue;
      open[f][k] = s > 0.0 ? lo[k] : hi[k];
    }
  }
  for (const auto& c : hand.fingerCouplings())
    open[c.finger][c.dof] = c.ratio * open[c.master_finger][c.master_dof] + c.offset;
  return open;
}
}  // namespace

std::string RobotGraspOptions::frameId(const std::string& flow_default) const {
  if (!frame_id.empty()) return frame_id;
  return has_base ? "base" : flow_default;
}

void addRobotGraspFields(nlohmann::json& grasps_json, const std::vector<PlannedGrasp>& grasps, const HandModel& hand,
                         const RobotGraspOptions& options, const std::string& flow_frame,
                         const std::string& id_prefix) {
  const std::string frame = options.frameId(flow_frame);
  const Eigen::Isometry3d X_HR = hand.X_H_root();
  const Eigen::Vector3d approach_R = (X_HR.linear().transpose() * hand.approachAxis_H()).normalized();
  for (std::size_t i = 0; i < grasps.size() && i < grasps_json.size(); ++i) {
    const PlannedGrasp& g = grasps[i];
    nlohmann::json& jg = grasps_json[i];
    jg["id"] = id_prefix + "grasp_" + std::to_string(i);
    jg["grasp_quality"] = g.quality.value;
    if (g.contacts.size() == 2) jg["width"] = (g.contacts[0].contact.position - g.contacts[1].contact.position).norm();
    if (g.joint_angles.empty()) continue;  // no hand pose was computed (contacts only)
    const Eigen::Isometry3d X_BR = options.X_BW * g.X_WH * X_HR;
    Eigen::Quaterniond quat(X_BR.linear());
    quat.normalize();
    if (quat.w() < 0.0) quat.coeffs() = -quat.coeffs();
    jg["grasp_pose"] = {{"frame_id", frame},
                        {"position", vec3ToJson(X_BR.translation())},
                        {"orientation", {quat.x(), quat.y(), quat.z(), quat.w()}}};
    jg["pre_grasp_approach"] = {{"direction", {{"frame_id", hand.rootLinkName()}, {"vector", vec3ToJson(approach_R)}}},
                                {"desired_distance", options.approach_desired_m},
                                {"min_distance", options.approach_min_m}};
    jg["post_grasp_retreat"] = {{"direction", {{"frame_id", hand.rootLinkName()}, {"vector", vec3ToJson(-approach_R)}}},
                                {"desired_distance", options.retreat_desired_m},
                                {"min_distance", options.retreat_min_m}};
    // A hand-first grasp opens to the preshape its fingers closed from (the posture the planner
    // found free at X_WH); a contacts-generator grasp to the limits that move its pads away.
    jg["pre_grasp_posture"] =
        posture(hand, g.preshape.empty() ? openPosture(hand, g.joint_angles) : hand.preshapeJoints(g.preshape));
    jg["grasp_posture"] = posture(hand, g.joint_angles);
  }
}

Eigen::Isometry3d loadRigidTransform(const std::string& path, const std::string& option) {
  const std::string text = readFile(path);
  // Every number in the file, in order (brackets, commas, keys and comments skipped).
  std::vector<double> v;
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    const bool starts = (c >= '0' && c <= '9') || ((c == '-' || c == '+' || c == '.') && i + 1 < text.size() &&
                                                   ((text[i + 1] >= '0' && text[i + 1] <= '9') || text[i + 1] == '.'));
    const bool in_word = i > 0 && (std::isalpha(static_cast<unsigned char>(text[i - 1])) || text[i - 1] == '_');
    if (starts && !in_word) {
      char* end = nullptr;
      const double x = std::strtod(text.c_str() + i, &end);
      if (end != text.c_str() + i) {
        v.push_back(x);
        i = static_cast<std::size_t>(end - text.c_str());
        continue;
      }
    }
    if (c == '#') {  // YAML / shell comment: to the end of the line
      while (i < text.size() && text[i] != '\n') ++i;
      continue;
    }
    ++i;
  }
  for (double x : v)
    if (!std::isfinite(x)) throw InputError(path + ": " + option + ": non-finite number");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (v.size() == 16) {
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = v[4 * r + c];
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    const double bottom = (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
    if (orth > 1e-4 || bottom > 1e-4 || R.determinant() < 0.0) {
      std::ostringstream os;
      os << path << ": " << option << " is not a rigid transform (|R^T R - I| = " << orth
         << ", det R = " << R.determinant() << ", last row off by " << bottom << ")";
      throw InputError(os.str());
    }
    // The nearest rotation (polar decomposition) absorbs the printed digits' rounding.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    X.linear() = svd.matrixU() * svd.matrixV().transpose();
    X.translation() = M.topRightCorner<3, 1>();
  } else if (v.size() == 7) {
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      std::ostringstream os;
      os << path << ": " << option << " is not a rigid transform (quaternion norm " << q.norm() << ", expected 1)";
      throw InputError(os.str());
    }
    X.linear() = q.normalized().toRotationMatrix();
    X.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  } else {
    throw InputError(path + ": " + option +
                     ": expected a 4x4 matrix (16 numbers) or x y z qx qy qz qw (7 numbers), found " +
                     std::to_string(v.size()) + " numbers");
  }
  return X;
}

void addRobotGraspOptions(CLI::App& app, RobotGraspOptions& o, bool with_base) {
  app.add_option("--frame-id", o.frame_id,
                 "frame_id of each grasp's grasp_pose (default: the input's frame, \"object\" or \"scan\"; \"base\" "
                 "with --base-from-camera)");
  if (with_base)
    app.add_option_function<std::string>(
        "--base-from-camera",
        [&o](const std::string& path) {
          o.X_BW = loadRigidTransform(path);
          o.has_base = true;
        },
        "pose of the scan (camera) frame in the robot base frame: a file with a 4x4 matrix (row-major) or x y z qx qy "
        "qz qw; grasp_pose is then written in the base frame");
}

}  // namespace raygrasp

#pragma once
// Hand descriptions (URDF + YAML sidecar), kinematics and the hand pose from contacts.
// Pinocchio-style: HandModel is const after loading.
// CONTRACT for the planner (grasping/): the names declared here are used by grasping/; extend
// freely, do not rename.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

namespace raygrasp {

/// A target for one fingertip: the contact point and the object's OUTWARD surface normal there,
/// in the world/object frame W.
struct FingertipTarget {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();
};

class HandModel {
 public:
  /// Built-in hands: "dlr4", "three_finger", "parallel_jaw".
  static HandModel builtin(const std::string& name);
  /// A hand from a YAML sidecar file that names its URDF (relative to the YAML file).
  static HandModel fromFile(const std::string& yaml_path);
  /// builtin(name) if `name_or_path` is a built-in name, else fromFile. InputError otherwise.
  static HandModel load(const std::string& name_or_path);
  static std::vector<std::string> builtinNames();

  const std::string& name() const;
  int numFingers() const;              ///< 2, 3 or 4: the planner's number of contacts
  double padRadius_m() const;          ///< fingertip pad radius
  double minSpread_m() const;          ///< min distance between any two fingertip contacts
  double maxSpread_m() const;          ///< max distance between any two fingertip contacts

  HandModel(const HandModel&);
  HandModel& operator=(const HandModel&);
  HandModel(HandModel&&) noexcept;
  HandModel& operator=(HandModel&&) noexcept;
  ~HandModel();

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  HandModel();
  std::unique_ptr<Impl> impl_;
};

/// Cheap first filter (paper §6): are the pairwise contact distances within the hand's spread?
bool spreadFeasible(const HandModel& hand, const std::vector<FingertipTarget>& targets);

struct HandPoseOptions {
  int max_iterations = 30;
  double tolerance_m = 1e-4;
};

/// Hand pose from contacts: the paper's heuristic as the initial guess, then least-squares palm
/// refinement with per-finger IK. Finger i is assigned to targets[i].
struct HandPose {
  bool reachable = false;
  std::string reason;                          ///< why not reachable (empty if reachable)
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();  ///< palm frame H in W
  std::vector<Eigen::VectorXd> joint_angles;   ///< per finger, radians
  double residual_m = 0.0;                     ///< max fingertip-to-target distance
};

HandPose poseFromContacts(const HandModel& hand, const std::vector<FingertipTarget>& targets,
                          const HandPoseOptions& options = {});

}  // namespace raygrasp

#pragma once
// Hand descriptions (URDF + YAML sidecar), kinematics and the hand pose from contacts.
// Pinocchio-style: HandModel is const after loading.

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

/// Where a hand file's URDF finds the meshes it names.
struct HandLoadOptions {
  /// Folders searched for package://NAME/... (NAME a folder inside one of them, or the folder
  /// itself named NAME), in order, before ROS_PACKAGE_PATH (`--package-path DIR`, repeatable).
  std::vector<std::string> package_paths;
  bool use_ros_package_path = true;  ///< also search ROS_PACKAGE_PATH (':'-separated)
};

class HandModel {
 public:
  /// Built-in hands: "dlr4", "three_finger", "parallel_jaw", "franka_hand".
  static HandModel builtin(const std::string& name);
  /// A hand from a YAML sidecar file that names its URDF (relative to the YAML file). The URDF's
  /// collision meshes (STL, OBJ, DAE, PLY; `scale` applied) are found by `options`: package://
  /// URIs through the package path, file:// and plain paths as files (relative to the URDF).
  /// InputError naming the file on an unresolvable URI, a missing/unreadable mesh, a mimic cycle.
  static HandModel fromFile(const std::string& yaml_path, const HandLoadOptions& options = {});
  /// builtin(name) if `name_or_path` is a built-in name, else fromFile. InputError otherwise.
  static HandModel load(const std::string& name_or_path, const HandLoadOptions& options = {});
  static std::vector<std::string> builtinNames();

  const std::string& name() const;
  int numFingers() const;      ///< 2, 3 or 4: the planner's number of contacts
  double padRadius_m() const;  ///< fingertip pad radius
  /// Radius of a flat pad's contact patch (YAML pad_contact_radius_m); 0 when the YAML gives none.
  /// Hands with a patch plan with soft contacts, gamma = (2/3) mu a (patchTorsionalFriction_m).
  double padContactRadius_m() const;
  double minSpread_m() const;  ///< min distance between any two fingertip contacts
  double maxSpread_m() const;  ///< max distance between any two fingertip contacts

  /// "builtin:<name>" or the YAML path the hand was loaded from.
  const std::string& source() const;
  const std::string& fingerName(int finger) const;
  /// Independent joint coordinates of a finger (coupled joints follow their master).
  int fingerDofs(int finger) const;
  std::vector<std::string> fingerJointNames(int finger) const;
  Eigen::VectorXd jointLower(int finger) const;  ///< effective limits (couplings included), rad or m
  Eigen::VectorXd jointUpper(int finger) const;
  Eigen::VectorXd nominalJoints(int finger) const;  ///< mid-range: IK seed and heuristic preshape
  /// Palm normal in H: from the palm towards the object (the approach direction).
  Eigen::Vector3d approachAxis_H() const;
  /// A contact is reachable only if the pad normal is within this angle of -n (the inward normal).
  double maxPadAngle_rad() const;
  /// Named preshapes of the hand YAML (`preshapes`), in file order; "open" (every closing
  /// coordinate at the limit it closes away from, the others mid-range) when it names none.
  std::vector<std::string> preshapeNames() const;
  /// Joint coordinates per finger of a preshape; InputError naming the hand and its preshapes
  /// when `name` is not one of them.
  std::vector<Eigen::VectorXd> preshapeJoints(const std::string& name) const;
  /// Per independent coordinate of `finger`, the value it closes towards (hand YAML `closing`,
  /// else the limit that moves the pad towards the other fingers); NaN: the coordinate does not
  /// move while the finger closes (e.g. abduction).
  Eigen::VectorXd closingJoints(int finger) const;
  /// True when the YAML gave no `spread` and minSpread_m / maxSpread_m were sampled from the
  /// kinematics (largest contact distance, smallest pad-centre distance, at least 2 pad radii).
  bool spreadFromKinematics() const;
  /// The URDF's root link (the frame a robot stack attaches the hand by) and its pose in H.
  const std::string& rootLinkName() const;
  Eigen::Isometry3d X_H_root() const;
  /// Every movable URDF joint on a finger, mimic joints included (also a linkage's passive mimic
  /// joints off the finger chains), in URDF (breadth-first) order, and their values for
  /// per-finger coordinates `joint_angles` (empty: nominal).
  std::vector<std::string> fingerJointNamesAll() const;
  std::vector<double> fingerJointValuesAll(const std::vector<Eigen::VectorXd>& joint_angles) const;
  /// The per-finger coordinates for named joint values (names as fingerJointNamesAll; joints
  /// not named keep their nominal values). InputError on an unknown name or a size mismatch.
  std::vector<Eigen::VectorXd> fingerCoordinatesFromNamed(const std::vector<std::string>& names,
                                                          const std::vector<double>& values) const;
  /// Coordinates tied across fingers (a URDF <mimic> whose master is on another finger):
  /// q[finger][dof] = ratio * q[master_finger][master_dof] + offset.
  struct FingerCoupling {
    int finger = -1, dof = -1, master_finger = -1, master_dof = -1;
    double ratio = 1.0, offset = 0.0;
  };
  std::vector<FingerCoupling> fingerCouplings() const;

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

/// Cheap first filter (paper §6): contacts at most maxSpread_m apart, and pad centres
/// (p + pad radius * n) at least minSpread_m apart. InputError on a wrong count or zero normal.
bool spreadFeasible(const HandModel& hand, const std::vector<FingertipTarget>& targets);

struct HandPoseOptions {
  int max_iterations = 30;
  double tolerance_m = 1e-4;
  /// Preferred approach direction in W (palm towards object), e.g. -support-plane normal. Zero:
  /// none. It orders the initial guesses; the solution may still approach from elsewhere.
  Eigen::Vector3d approach_hint_W = Eigen::Vector3d::Zero();
  /// Initial palm guesses tried (heuristic placements with different approach directions/signs);
  /// the first reachable solution is returned, else the one with the smallest residual.
  int max_seeds = 6;
  /// Weight of the pad-normal error (metres per unit of |n_pad + n|) in the first solver phase,
  /// which looks for a pose where positions and pad normals are both good; the second phase
  /// then meets the positions exactly.
  double normal_weight_m = 0.01;
  /// Search the finger-to-contact assignment (see poseFromContacts); false: finger i -> targets[i].
  bool search_assignments = true;
  /// Optional obstacles (raygrasp/hand/collision.hpp): when set, a reachable pose that collides
  /// does not end the search; the first reachable collision-free one is returned, else the
  /// first reachable one (with HandPose::collision set).
  const class CollisionWorld* collision_world = nullptr;
  /// Seeds solved side by side (TBB, in the caller's task arena; 1: one after another). The pose
  /// is the same for any value; more than 1 only costs work when an early seed succeeds.
  int seed_batch = 1;
  /// Throws InputError unless the values are usable.
  void validate() const;
};

/// Hand pose from contacts: the paper's heuristic as the initial guess, then least-squares palm
/// refinement with per-finger IK. Finger i is assigned to targets[i] when
/// HandPoseOptions::search_assignments is false (contacts in the hand's canonical finger order,
/// thumb first). By default the assignment is searched: for each initial guess the permutation
/// whose heuristic palm placement fits the contacts best is used, and HandPose::target_of_finger
/// reports it (finger i touches targets[target_of_finger[i]]).
///
/// Each pad centre is driven to p + r_pad * n (the pad sphere touches the surface at p) with the
/// highest priority; the pad normals are brought towards -n in the remaining freedom. The
/// initial guess (Borst et al. 1999): palm normal along the approach direction (the normal of
/// the contacts' plane, facing the side the surface normals point to; for two contacts, a
/// direction perpendicular to the contact line), twisted about it so the nominal fingertip
/// layout matches the contacts (2-D Procrustes; for a parallel jaw this puts the jaw axis along
/// the contact line), at the height where each finger base is about D_i from its contact (D_i:
/// base-to-pad distance at the nominal joints). Then damped Gauss-Newton over the palm pose
/// (6 DoF) and all finger joints together, clamped to the joint limits. reachable is false
/// (with a reason) when residual_m > tolerance_m or a pad normal is more than
/// maxPadAngle_rad() from -n.
struct HandPose {
  bool reachable = false;
  std::string reason;                                      ///< why not reachable (empty if reachable)
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();  ///< palm frame H in W
  std::vector<Eigen::VectorXd> joint_angles;               ///< per finger, radians
  double residual_m = 0.0;                                 ///< max fingertip-to-target distance
  std::vector<double> pad_angle_rad;                       ///< per finger: angle between pad normal and -n
  std::vector<int> target_of_finger;                       ///< finger i touches targets[target_of_finger[i]]
  bool collision = false;                                  ///< only with HandPoseOptions::collision_world
  std::string collision_pair;                              ///< CollisionResult::first_pair when collision
};

HandPose poseFromContacts(const HandModel& hand, const std::vector<FingertipTarget>& targets,
                          const HandPoseOptions& options = {});

/// One initial guess's solve in a PoseSearch.
struct PoseSeed {
  HandPose pose;
  double excess_m = 0.0;  ///< residual beyond tolerance (+ 0.01 m per radian of pad-angle excess)
};

/// poseFromContacts split into its seeds, for callers that schedule seeds themselves (the
/// planner solves the seeds of all its candidates in one parallel loop). With outcomes[s] =
/// solveSeed(s) for s = 0, 1, ... up to the first seed that endsSearch() (or all of them),
/// choose(outcomes) is poseFromContacts(hand, targets, options). seed_batch is ignored here.
class PoseSearch {
 public:
  /// Validates like poseFromContacts (InputError). Keeps references to hand and to
  /// options.collision_world: both must outlive the search.
  PoseSearch(const HandModel& hand, const std::vector<FingertipTarget>& targets, const HandPoseOptions& options = {});
  PoseSearch(PoseSearch&&) noexcept;
  PoseSearch& operator=(PoseSearch&&) noexcept;
  ~PoseSearch();

  int numSeeds() const;
  /// Seed s, 0 <= s < numSeeds(). Thread-safe: seeds share nothing mutable.
  PoseSeed solveSeed(int s) const;
  /// True when later seeds cannot change the choice (reachable and collision-free).
  static bool endsSearch(const PoseSeed& seed);
  /// The first reachable collision-free pose, else the first reachable one, else the one with
  /// the smallest excess, walking the outcomes in seed order.
  static HandPose choose(const std::vector<PoseSeed>& outcomes);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace raygrasp

#pragma once
// Finger kinematics of a HandModel: forward kinematics of the fingertip pads, inverse kinematics
// placing a pad on a contact, and the posed hand's collision primitives.
// Frames: H = palm frame of the hand (the URDF palm link), W = world. Joint vectors are a
// finger's independent coordinates (HandModel::fingerDofs), radians or metres.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/hand/hand_model.hpp"

namespace raygrasp {

/// Fingertip pad of one finger in H: the pad sphere's centre and the unit direction it faces.
struct PadFrame {
  Eigen::Vector3d p_H = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_H = Eigen::Vector3d::UnitZ();
};

/// Forward kinematics of finger `finger` at joint coordinates q (size fingerDofs). InputError on
/// a bad finger index or size.
PadFrame fingertipFK(const HandModel& hand, int finger, const Eigen::VectorXd& q);

/// d p_H / d q (3 x dofs) and d n_H / d q (3 x dofs) at q, couplings included.
void fingertipJacobian(const HandModel& hand, int finger, const Eigen::VectorXd& q,
                       Eigen::Matrix<double, 3, Eigen::Dynamic>* J_p, Eigen::Matrix<double, 3, Eigen::Dynamic>* J_n);

struct FingerIKOptions {
  int max_iterations = 100;   ///< per seed
  int num_seeds = 8;          ///< the nominal joints (or `initial`), then uniform random seeds
  double tolerance_m = 1e-6;  ///< reachable if the pad centre is this close to its target
  std::uint64_t seed = 1;     ///< for the random seeds
  Eigen::VectorXd initial;    ///< first seed (empty: nominal joints)
  void validate() const;
};

struct FingerIKResult {
  bool reachable = false;
  std::string reason;             ///< why not (empty if reachable)
  Eigen::VectorXd q;              ///< best joint coordinates found (always within the limits)
  double position_error_m = 0.0;  ///< |pad centre - (p + r n)|
  double pad_angle_rad = 0.0;     ///< angle between the pad normal and -n
};

/// Places finger `finger`'s pad on a contact given in H: pad centre at p + r_pad * n (position
/// first, solved to machine precision when reachable), pad normal towards -n in the remaining
/// freedom. Damped least squares with clamping to the joint limits, several seeds.
/// Unreachable (with a reason) when the position cannot be met within the limits or the pad
/// normal ends more than maxPadAngle_rad() from -n.
FingerIKResult fingertipIK(const HandModel& hand, int finger, const FingertipTarget& target_H,
                           const FingerIKOptions& options = {});

/// One collision primitive of the posed hand (from the URDF collision elements; each tip link
/// also carries the pad sphere of radius padRadius_m()).
struct HandShape {
  enum class Type { Box, Cylinder, Sphere, Mesh };
  Type type = Type::Sphere;
  /// box: full extents; cylinder: (radius, length, 0) along z; sphere: (radius, 0, 0); mesh: the
  /// full extents of the mesh's bounding box in its own frame (which need not be centred).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  /// Mesh shapes: the triangles in the shape frame S (URDF scale applied), shared with the model.
  std::shared_ptr<const TriangleMesh> mesh;
  /// Mesh shapes: the model's collision geometry of `mesh` (an FCL BVH, built once when the hand
  /// is loaded; opaque here so that no FCL type appears in this header). CollisionWorld uses it.
  std::shared_ptr<const void> collision_geometry;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  std::string link;
  int finger = -1;   ///< -1: palm (or any link that is not on a finger chain)
  bool pad = false;  ///< part of the fingertip pad (the tip link): may touch the object
};

/// Pose of every URDF link in H for the given joint coordinates (one vector per finger).
std::vector<std::pair<std::string, Eigen::Isometry3d>> linkPoses_H(const HandModel& hand,
                                                                   const std::vector<Eigen::VectorXd>& joint_angles);

/// All collision primitives of the hand at `pose` (X_WH and joint angles), in W.
std::vector<HandShape> posedHandShapes(const HandModel& hand, const HandPose& pose);

}  // namespace raygrasp

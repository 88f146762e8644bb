#pragma once
// HandModel::Impl: the kinematic tree loaded from URDF + YAML (private to hand/).
#include <cstddef>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/hand/kinematics.hpp"

namespace raygrasp {

struct HandJoint {
  enum class Type { Fixed, Revolute, Prismatic };
  std::string name;
  Type type = Type::Fixed;
  int parent_link = -1;
  int child_link = -1;
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();  ///< parent link -> joint frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         ///< unit, in the joint frame
  double lower = 0.0, upper = 0.0;                         ///< URDF limits
  // Coordinate mapping: value = ratio * q_finger[dof] + offset (dof < 0: held at `rest`).
  int finger = -1;
  int dof = -1;
  double ratio = 1.0, offset = 0.0;
  double rest = 0.0;
  /// A <mimic> joint off every finger chain (a linkage's passive knuckle): its value is
  /// ratio * value(joint `follows`) + offset, `follows` an independent finger joint; -1: none.
  int follows = -1;
};

struct LinkShape {
  HandShape::Type type = HandShape::Type::Sphere;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();  ///< link -> shape
  std::shared_ptr<const TriangleMesh> mesh;                ///< Mesh: triangles in S, scale applied
  std::shared_ptr<const void> collision_geometry;          ///< Mesh: meshCollisionGeometry(*mesh)
  std::string source;                                      ///< Mesh: the file it came from
};

/// The FCL BVH (OBBRSS) of a mesh in its own frame, and the mesh as an FCL convex polytope when
/// it is a closed convex one, built once per loaded hand (collision.cpp: the only place FCL types
/// are complete). InputError on an empty mesh.
std::shared_ptr<const void> meshCollisionGeometry(const TriangleMesh& mesh);

/// Whether a mesh shape is checked as a convex polytope (meshCollisionGeometry found it convex).
bool meshIsConvexPolytope(const HandShape& s);

struct HandLink {
  std::string name;
  int parent_joint = -1;  ///< -1 for the root
  std::vector<LinkShape> shapes;
  int finger = -1;
  bool pad = false;
};

struct HandFinger {
  std::string name;
  int tip_link = -1;
  std::vector<int> chain;       ///< joint indices from the palm down to the tip link
  std::vector<int> dof_joints;  ///< master joint of each independent coordinate
  Eigen::VectorXd lower, upper, nominal;
  Eigen::Vector3d pad_normal_T = Eigen::Vector3d::UnitZ();  ///< in the tip link frame
  Eigen::Vector3d base_H = Eigen::Vector3d::Zero();         ///< first movable joint's origin (nominal)
  double reach_D_m = 0.0;                                   ///< |pad centre - base| at the nominal joints
  Eigen::Vector3d nominal_pad_H = Eigen::Vector3d::Zero();
};

/// A named hand preshape (hand YAML `preshapes`): independent joint coordinates per finger.
struct HandPreshape {
  std::string name;
  std::vector<Eigen::VectorXd> q;
};

/// Fingers a hand may have (the hand file reader refuses more; the pose search sizes by it).
constexpr std::size_t kMaxFingers = 5;

/// A coupling between fingers (a URDF <mimic> whose master is on another finger, as on a
/// parallel gripper whose second finger mirrors the first). Both coordinates stay in their
/// fingers' joint vectors; the pose search keeps them tied.
using CrossFingerCoupling = HandModel::FingerCoupling;

struct HandModel::Impl {
  std::string name;
  std::string source;
  std::vector<HandLink> links;  ///< topological order: a parent before its children
  std::vector<HandJoint> joints;
  int palm_link = -1;
  std::vector<HandFinger> fingers;
  double pad_radius_m = 0.0;
  double pad_contact_radius_m = 0.0;  ///< 0: no pad patch given (point contacts)
  double min_spread_m = 0.0, max_spread_m = 0.0;
  Eigen::Vector3d approach_H = Eigen::Vector3d::UnitZ();
  double max_pad_angle_rad = 0.0;
  /// Preshapes in file order ("open" alone when the file names none).
  std::vector<HandPreshape> preshapes;
  /// Per finger, the value each independent coordinate closes towards (hand YAML `closing`);
  /// NaN: the coordinate keeps its preshape value while the finger closes.
  std::vector<Eigen::VectorXd> closing;
  std::vector<CrossFingerCoupling> finger_couplings;
  bool spread_from_kinematics = false;  ///< the YAML gave no spread: sampled from the kinematics
};

/// Motion of a joint at value v (joint frame -> child link frame).
Eigen::Isometry3d jointMotion(const HandJoint& j, double v);
/// Joint values of all URDF joints from per-finger coordinates (empty vector: nominal).
std::vector<double> allJointValues(const HandModel::Impl& m, const std::vector<Eigen::VectorXd>& q);
/// X_H_link for every link (index as in m.links).
std::vector<Eigen::Isometry3d> allLinkPoses_H(const HandModel::Impl& m, const std::vector<double>& values);
/// The finger's tip link pose in H at q (chain only) and, optionally, the Jacobians of the pad
/// centre and pad normal.
/// q is a Ref so a segment of the pose solver's state binds without a copy.
Eigen::Isometry3d fingerTipPose_H(const HandModel::Impl& m, int finger, const Eigen::Ref<const Eigen::VectorXd>& q,
                                  Eigen::Matrix<double, 3, Eigen::Dynamic>* J_p = nullptr,
                                  Eigen::Matrix<double, 3, Eigen::Dynamic>* J_n = nullptr);

}  // namespace raygrasp

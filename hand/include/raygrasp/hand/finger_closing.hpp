#pragma once
// Hand-first grasping (issue 14; GraspIt!'s auto-grasp, Miller & Allen 2004; Simox GraspStudio's
// approach movements): move the hand in a preshape along an approach direction until it touches
// the object, then close every finger along its joint path (HandModel::closingJoints, coupled
// joints together) until its pad touches the object.
//
// The pad's first contact is found by sphere tracing along the joint path against the ray
// caster's closest-point query: a step never moves the pad centre farther than its clearance (or
// a quarter pad radius when closer), so it cannot pass through a surface; the touching point is
// then bisected to contact_tolerance_m. The finger's other links are tested exactly (FCL,
// CollisionWorld::checkFinger) where the pad stops, or at the end of the path when it touches
// nothing; if they collide there, the finger stops where they first touch (bisected) and adds no
// contact of its pad; with FingerClosingOptions::link_contacts it reports where that link
// touches the object (the power grasp's contact on a finger link, issue 14). A link that passes through a thin part and
// out again before that is not seen; the planner's final check of the closed hand judges the grasp itself.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "raygrasp/geometry/plane.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/hand/hand_model.hpp"

namespace raygrasp {

class CollisionWorld;  // raygrasp/hand/collision.hpp

/// What the fingers close against, in W.
struct ClosingScene {
  const RayCaster* object = nullptr;  ///< required: the object's surface
  bool has_support = false;           ///< a supporting plane (normal up, into free space)
  Plane support_W;
  /// Optional: the exact stop test of the finger's links (object and support planes). Without
  /// it only the pad is traced.
  const CollisionWorld* world = nullptr;
  /// Optional: a box holding the whole object (empty: unknown). approachDistance casts no ray
  /// whose segment misses it (such a ray cannot meet the object), which saves most of the rays
  /// of a hand larger than the object.
  Eigen::AlignedBox3d object_box;
};

struct FingerClosingOptions {
  double contact_tolerance_m = 1e-4;  ///< the pad touches when its clearance is below this
  int max_steps = 256;                ///< trace steps along the joint path
  /// At most this many halvings of the stop's bracket (twice as many probes: false-position
  /// probes alternate with bisections); they end once the pad's bracket is under 1 % of the tolerance.
  int bisection_steps = 20;
  /// With a world: a finger stopped by one of its links on the object reports where that link
  /// touches (FingerClosing::link, p_W, n_W, triangle; nearestPartContact at the stop).
  bool link_contacts = false;
  void validate() const;  ///< InputError unless usable
};

enum class FingerStop {
  Contact,  ///< the pad touches the object
  Link,     ///< another link of the finger would hit the object or the support first
  Support,  ///< the pad would hit the supporting plane first
  Open,     ///< closed to the end of its path without touching anything
};

struct FingerClosing {
  FingerStop stop = FingerStop::Open;
  double t = 1.0;     ///< where along the path (0: preshape, 1: fully closed)
  Eigen::VectorXd q;  ///< joint coordinates there
  /// Contact only: the object's closest point to the pad centre, the outward normal there
  /// (from the point to the pad centre: a sphere's contact normal), its triangle.
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();
  int triangle = -1;
  /// Link stops with FingerClosingOptions::link_contacts: the link that touches the object
  /// (empty when it is the support, or no object point is within the tolerance); p_W, n_W and
  /// triangle are then that link's contact.
  std::string link;
  int queries = 0;  ///< closest-point queries made
};

/// Where a posed hand part touches the object: the object's surface point nearest the part, the
/// object's outward normal there, and the gap between them.
struct PartContact {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();
  int triangle = -1;
  double gap_m = 0.0;
  std::string link;
};

/// The object point nearest the posed primitives of `finger` (-1: the parts off the fingers,
/// the palm) on link `link` (empty: any), pads excluded, if within max_gap_m of their surface.
/// Spheres and cylinders are measured from their centre or axis (a cylinder as its capsule,
/// the axis sampled at a quarter radius and refined; the normal is then the common normal from
/// the surface point to the axis); boxes and meshes from points on their surface spaced <= 2 mm
/// (box faces) or their vertices, the normal then the object's face normal. False when none is
/// near.
bool nearestPartContact(const HandModel& hand, const HandPose& pose, int finger, const std::string& link,
                        const RayCaster& object, double max_gap_m, PartContact* out);

/// The joint coordinates of `finger` at fraction t of its closing path from q_preshape.
Eigen::VectorXd closingPath(const HandModel& hand, int finger, const Eigen::VectorXd& q_preshape, double t);

/// Closes `finger` of the hand at X_WH from q_preshape (InputError on a bad finger, size or scene).
FingerClosing closeFinger(const HandModel& hand, int finger, const Eigen::Isometry3d& X_WH,
                          const Eigen::VectorXd& q_preshape, const ClosingScene& scene,
                          const FingerClosingOptions& options = {});

/// How far the hand at X_WH with `joint_angles` can translate along unit a_W before a part
/// touches the object or the support plane: the smallest hit distance of rays cast along a_W
/// from points on the front of every collision primitive and pad (spaced <= spacing_m). +inf if
/// no ray hits within max_m. `rays` (optional) counts the rays cast; `object_m` (optional) gets
/// the distance to the object alone (+inf if no ray meets it), so a caller can tell a hand that
/// would meet the support plane first.
/// `palm_only`: rays from the parts off the fingers only (where the palm alone would meet it).
/// `first` (optional) gets the object hit of the ray that meets the object first (hit point,
/// outward face normal, triangle; link and finger of the part it was cast from; unchanged when
/// no ray meets it).
struct ApproachHit {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();
  int triangle = -1;
  int finger = -1;  ///< -1: a part off the fingers (the palm)
  bool pad = false;
  std::string link;
};
double approachDistance(const HandModel& hand, const Eigen::Isometry3d& X_WH,
                        const std::vector<Eigen::VectorXd>& joint_angles, const Eigen::Vector3d& a_W,
                        const ClosingScene& scene, double max_m, double spacing_m = 0.01, int* rays = nullptr,
                        double* object_m = nullptr, ApproachHit* first = nullptr, bool palm_only = false);

/// approachDistance's ray origins for a hand at `joint_angles` moving along a_H of its own frame,
/// in the hand frame: a hand that approaches along the same axis of its frame in the same
/// posture many times (the approach generator, one per preshape) computes them once and places
/// them per approach (the overload below). `parts[part[i]]` names the part point i lies on
/// (its finger, pad and link; the other members unused).
struct ApproachFront {
  Eigen::Vector3d a_H = Eigen::Vector3d::UnitZ();
  std::vector<Eigen::Vector3d> p_H;
  std::vector<int> part;
  std::vector<ApproachHit> parts;
};
ApproachFront approachFront(const HandModel& hand, const std::vector<Eigen::VectorXd>& joint_angles,
                            const Eigen::Vector3d& a_H, double spacing_m = 0.01, bool palm_only = false);
/// approachDistance of `front` placed at X_WH, moving along a_W, which must be X_WH's rotation of
/// front.a_H (within 1e-6; InputError otherwise: the front was sampled for that direction only).
double approachDistance(const ApproachFront& front, const Eigen::Isometry3d& X_WH, const Eigen::Vector3d& a_W,
                        const ClosingScene& scene, double max_m, int* rays = nullptr, double* object_m = nullptr,
                        ApproachHit* first = nullptr);

}  // namespace raygrasp

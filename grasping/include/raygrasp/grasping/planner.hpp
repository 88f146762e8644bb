#pragma once
// The ray-cast grasp planner of Borst, Fischer & Hirzinger (ICRA 1999): random candidates, a
// filter hierarchy in order of cost (§6), robust contact placement (§7), the wrench-space
// quality (§3-4) and the best of n candidates. Three candidate generators (issue 14):
//  - contacts: the paper's §5 ray-cast contacts, then the hand pose from contacts (reach) and
//    the posed hand's collision;
//  - approach (default for 3+ fingers): hand first, as GraspIt!'s auto-grasp and Simox's
//    approach movements: an area-uniform surface point, approach along its inward normal in a
//    preshape that fits the object's width, centred on it, until the pads are at a sampled depth
//    into its cross-section (or the hand is about to touch), close every finger until its pad
//    touches (raygrasp/hand/finger_closing.hpp); the contacts are where the pads stop;
//  - antipodal (default for two fingers, as Dex-Net and GPD): a surface point, a ray into the
//    object inside the friction cone to its exit, the pair kept when its width fits the stroke
//    and both normals are inside the cone; the open jaw is placed across it at a sampled roll
//    and closed.
//
// Per-candidate random streams are derived from (seed, candidate index), so a plan is identical
// for any number of threads, and candidate i of a plan with n candidates is candidate i of any
// plan with more candidates and the same seed.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/plane.hpp"
#include "raygrasp/grasping/grasp.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/hand/hand_model.hpp"

namespace raygrasp {

class OccupancyMap;  // raygrasp/geometry/occupancy.hpp

/// How the supporting surface (table) is chosen.
enum class SupportMode {
  Auto,   ///< the mesh's resting plane: z = lowest vertex z, normal +z (meshes are z-up)
  None,   ///< no supporting surface
  Plane,  ///< the explicit plane in SupportSpec
};

/// The supporting plane; its normal points away from the solid side (up, into free space) and is
/// normalised by the planner.
struct SupportSpec {
  SupportMode mode = SupportMode::Auto;
  Plane plane_W;
};

/// The candidate generator (see the top of this file).
enum class Generator {
  Default,    ///< approach for 3+ fingers, antipodal for two
  Contacts,   ///< the paper's §5 ray-cast contacts
  Approach,   ///< approach along a surface normal in a preshape and close the fingers
  Antipodal,  ///< antipodal pairs for two-finger hands
};
const char* generatorName(Generator g);  ///< "default", "contacts", "approach", "antipodal"
/// "approach" | "antipodal" | "contacts" | "default" (case-insensitive); InputError naming the
/// option and the expected values otherwise.
Generator parseGenerator(const std::string& name);
/// The generator a plan with `g` uses for a hand with `fingers` fingers.
Generator resolveGenerator(Generator g, int fingers);

struct PlannerOptions {
  int num_candidates = 100;  ///< n of "best of n"
  Generator generator = Generator::Default;
  /// Hand-first generators: the preshape every candidate starts from (a name of
  /// HandModel::preshapeNames()); empty: drawn per candidate among all of the hand's.
  std::string preshape;
  /// Approach generator: the approach direction is the inward surface normal tilted by
  /// |N(0, approach_tilt_rad)| (capped at 3 sigma), so flat faces are met from several angles.
  double approach_tilt_rad = 0.15;
  /// Approach generator: a hand that would touch the object before its pads reach their depth
  /// stops U[2 mm, standoff_max_m] short of touching; <= 0: 0.3 of how far the open fingertips
  /// reach beyond the palm origin.
  double standoff_max_m = -1.0;
  /// Approach generator: local refinement of the running best (GraspIt!-style hill climbing,
  /// issue 14): every accepted candidate that ranks above all but at most refine_top - 1 of the
  /// accepted candidates before it (among the refine_top best so far) is re-placed refine_steps times per round (the
  /// hand turned about the approach and tilted about the contacts' centroid, shifted across and along the approach; the
  /// steps halve each round), closed again from the same preshape, and the best closing that ranks higher replaces it.
  /// Which candidates are refined depends on the candidates before them only, so candidate i
  /// still depends on (seed, i) alone. false: off.
  bool refine = true;
  int refine_steps = 6;
  int refine_rounds = 3;
  /// Refining the second best so far as well gives a plan a second basin to climb in: the worst
  /// of 100 seeds' best of 100 (Fig. 7) ends nearer the best for ~10 % more plan time.
  int refine_top = 2;
  /// Antipodal generator: rolls of the jaw about the pair's axis tried per candidate (evenly
  /// spaced from a random one), the first whose open jaw is free is closed. A roll whose palm
  /// would be inside the object (the ray from the pair's midpoint towards the palm leaves the
  /// object behind the palm's front) costs one ray, not a collision test.
  int jaw_rolls = 8;
  /// Hand-first generators in a scan: the sensor position. Approaches then come from the
  /// sensor's side of the object or from above the table (within 45 deg of straight down), never
  /// from below the table. NaN: no sensor (only "never from below the table" applies).
  Eigen::Vector3d view_point_W = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  std::uint64_t seed = 1;
  int threads = 1;  ///< TBB worker count; 0 = all cores. Never changes the result.
  Measure measure = Measure::Q1;
  double friction = 0.5;  ///< Coulomb mu; the ray-2 deviation std dev is atan(mu)
  /// Contact model of the planned grasps. Unset: soft when the hand's YAML gives a pad contact
  /// patch (HandModel::padContactRadius_m), else point. Soft contacts have gamma = (2/3) mu a
  /// (patchTorsionalFriction_m); two soft contacts can be force-closure, so jaw grasps then rank
  /// by their certified quality. Point reproduces the paper.
  std::optional<ContactModel> contact_model;
  /// Quality of the grasps kept in the result (certified to this tolerance).
  QualityOptions quality;
  /// Ranking pass over every surviving candidate: cheaper (looser tolerance, fewer iterations);
  /// a candidate whose lower bound is still 0 after it counts as not force-closure. The kept
  /// grasps are then re-evaluated with `quality` and re-sorted.
  QualityOptions ranking_quality = [] {
    QualityOptions q;
    q.tolerance = 1e-2;
    q.max_iterations = 60;
    return q;
  }();
  /// Hand pose from contacts (reach filter). The fingertip must come within tolerance_m of its
  /// target; 1 mm by default (pad compliance), the hand module's default is 0.1 mm. The planner
  /// sets collision_world itself (object + support + occupancy) when check_collision is on, so
  /// the pose search keeps the palm out of the object and skips colliding seeds. More seeds than
  /// the hand module's default (the ring of approaches around the thumb axis) and a stronger
  /// pad-normal weight in the first solver phase: measured to find more collision-free poses.
  /// seed_batch is not used: the planner schedules the seeds of all its candidates itself.
  HandPoseOptions hand_pose = [] {
    HandPoseOptions o;
    o.tolerance_m = 1e-3;
    o.max_seeds = 12;
    o.normal_weight_m = 0.03;
    return o;
  }();

  SupportSpec support;
  /// Contacts closer than this to the support plane are rejected; < 0: the hand's pad radius.
  double support_clearance_m = -1.0;
  /// Pose the hand (reach) and check it against object/support/occupancy. The pose search keeps
  /// the palm out of the object (CollisionWorld::objectSamples_W) and returns the first
  /// reachable collision-free seed: no hand part but the pads touches the object's triangles.
  bool check_collision = true;

  /// Robust contact placement (§7). r and h < 0: the hand's pad radius.
  bool robust_placement = true;
  double robust_radius_m = -1.0;
  double robust_height_m = -1.0;
  int robust_rays = 8;  ///< rays on the circle around each contact normal
  /// Contact normals from the pad footprint (RobustnessProbe::footprint_normal_W: the plane
  /// through the §7 circle's hits) instead of the contact triangle's normal. For scanned
  /// surfaces, whose triangle normals scatter with the sensor noise; a flat pad rests on the
  /// surface over its footprint. Off by default (CAD meshes: the triangle normal is exact).
  bool pad_footprint_normals = false;

  /// Scan pipeline: optional scene occupancy for the collision check (not owned; must outlive
  /// the call). Unknown cells inside `unknown_as_occupied` count as occupied.
  const OccupancyMap* occupancy = nullptr;
  Eigen::AlignedBox3d unknown_as_occupied;  ///< empty box: unknown counts as free
  /// Per-triangle flags (empty, or one per triangle): 1 = "completed" (hypothesised, unseen)
  /// surface. Contacts on such triangles are flagged in the result.
  std::vector<std::uint8_t> completed_triangles;
  /// Scan pipeline: whether a contact at p_W on completed surface may lie on the object (the
  /// scan's own evidence, e.g. not in space the sensor saw through, inside the object's seen
  /// silhouette). A hand-first closing with a completed contact it refuses is given up as one
  /// that closed on too little: the candidate goes on with its next point or approach
  /// (CandidateOutcome::OffObject when none is left). Called from any thread; empty: every
  /// contact may. The contacts generator does not consult it.
  std::function<bool(const Eigen::Vector3d& p_W)> completed_contact_on_object;
  /// Torque origin / scale of the wrench map; NaN origin or scale <= 0: from the mesh
  /// (centre of mass, 1 / max radius: DESIGN.md).
  Eigen::Vector3d torque_origin = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  double torque_scale = -1.0;

  int max_grasps = 10;  ///< grasps kept in the result (best first); <= 0: all

  /// Throws InputError naming the bad option (expected vs found).
  void validate() const;
};

/// One planned contact: the evaluator's contact and where it came from.
struct PlannedContact {
  Contact contact;          ///< position and (inward-facing) normal, as evaluateQuality takes it
  int triangle = -1;        ///< mesh triangle the contact lies on
  double robustness = 0.0;  ///< §7 smoothness in [0, 1]: 1 - max deviation / r (1 = flat)
  bool moved = false;       ///< robust placement moved it
  bool completed = false;   ///< lies on "completed" (unseen, hypothesised) surface
  int finger = -1;          ///< the hand's finger touching there (-1: no hand pose, or the palm)
  /// Empty: the finger's pad touches. A power grasp's link contact (issue 14): the hand link
  /// touching there (a finger's link, finger >= 0, or a palm link, finger -1).
  std::string link;
};

struct PlannedGrasp {
  int candidate = -1;  ///< index of the candidate that produced it
  /// In finger order. The contacts generator gives one contact per finger; the hand-first
  /// generators one per finger whose pad touches (a four-finger hand may hold with three),
  /// PlannedContact::finger names it.
  std::vector<PlannedContact> contacts;
  /// The grasp-wide part of the evaluator's Grasp (see grasp.hpp); grasp() joins it to the contacts.
  double friction = 0.5;
  ContactModel contact_model = ContactModel::Point;
  double torsional_friction_m = 0.0;
  Eigen::Vector3d torque_origin = Eigen::Vector3d::Zero();
  double torque_scale = 1.0;
  /// The grasp as evaluateQuality and `raygrasp quality` take it (contacts in the same order).
  Grasp grasp() const;
  std::string preshape;  ///< hand-first generators: the preshape closed from
  QualityResult quality;
  /// Two-finger hands only: atan(mu) minus the larger angle between the contact line and an
  /// inward normal (> 0: antipodal). Two point contacts have quality 0, so pairs then rank by
  /// this; soft pairs rank by their quality.
  double antipodal_margin_rad = 0.0;
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  std::vector<Eigen::VectorXd> joint_angles;
};

/// What happened to each candidate; every candidate ends in exactly one bucket.
enum class CandidateOutcome {
  Pending,           ///< not decided yet (never in a PlanResult)
  GenerationFailed,  ///< a ray missed / no exit point (degenerate or open surface)
  Approach,          ///< hand-first: the approach comes from below the table or the sensor's far side
  FrictionCone,      ///< antipodal: a normal of the pair is outside the friction cone
  PalmCollision,     ///< hand-first: the hand placed in its preshape collides
  FewContacts,       ///< hand-first: fewer pads touch than a grasp needs (3; 2 for two fingers)
  Spread,            ///< contacts farther apart than the hand's maxSpread_m, or pad centres
                     ///< p + r n closer than its minSpread_m (pads cannot overlap)
  Support,           ///< a contact too close to the supporting surface
  Reach,             ///< no hand pose reaches the contacts
  Collision,         ///< the posed (closed) hand collides with object, support or occupied space
  NotForceClosure,   ///< quality 0 (two fingers: not antipodal)
  OffObject,         ///< hand-first: a contact on completed surface the scan refutes
                     ///< (PlannerOptions::completed_contact_on_object)
  Accepted,
};
const char* candidateOutcomeName(CandidateOutcome o);

struct PlannerStats {
  int candidates = 0;
  int generation_failed = 0, spread = 0, support = 0, reach = 0, collision = 0, not_force_closure = 0, accepted = 0;
  int approach = 0, friction_cone = 0, palm_collision = 0, few_contacts = 0;  ///< hand-first stages
  int off_object = 0;  ///< hand-first: closings on completed surface the scan refutes, none left
  /// Seconds summed over threads per stage (CPU time of the stage), and wall time. collision_s
  /// is the hand filter: the pose searches' set-up and every seed solved (with several threads
  /// a seed may be solved before an earlier one is known to end its search).
  double generation_s = 0.0, robust_s = 0.0, filter_s = 0.0, collision_s = 0.0, quality_s = 0.0;
  double refine_s = 0.0;  ///< wall: re-evaluating the kept grasps with PlannerOptions::quality
  /// wall: until the candidates can start (validation and the ray caster's BVH; with one thread
  /// also the mass properties and the collision world, which with several threads are built
  /// while the candidates' first stage runs, inside loop_wall_s)
  double setup_s = 0.0;
  double loop_wall_s = 0.0;  ///< wall: from the end of setup_s to the last candidate's verdict
  double total_wall_s = 0.0;
  long long rays_cast = 0;
  /// Adds another plan's counts and times (rounds of candidates over one object).
  PlannerStats& operator+=(const PlannerStats& s);
};

struct PlanResult {
  /// Best first (ties: lower candidate index first), at most max_grasps. With 3-4 fingers or soft
  /// contacts, accepted = force-closure; with 2 point-contact fingers, accepted = antipodal (see
  /// antipodal_margin_rad).
  std::vector<PlannedGrasp> grasps;
  std::vector<CandidateOutcome> outcomes;  ///< per candidate
  /// Per candidate, 0 unless Accepted: the ranking-pass quality (antipodal margin for two fingers).
  std::vector<double> candidate_quality;
  PlannerStats stats;
  Generator generator = Generator::Contacts;  ///< the generator used (never Default)
  MeshProperties mesh_properties;
  bool has_support = false;
  Plane support_W;  ///< unit normal; meaningful when has_support
  Eigen::Vector3d torque_origin = Eigen::Vector3d::Zero();
  double torque_scale = 1.0;
  std::string summary() const;
};

/// The torsional friction gamma (metres) of the grasps planGrasps(., hand, options) makes: 0 for
/// point contacts. InputError "contact_model soft: ..." when soft contacts are asked of a hand
/// whose YAML gives no pad_contact_radius_m.
double plannedTorsionalFriction_m(const HandModel& hand, const PlannerOptions& options);

/// True when a wrench direction u with h(u) <= 0 is found (h: the exact support function of the
/// grasp's wrench space, wrenchSupport): no contact force pushes the object along u, so the grasp
/// is certainly not force-closure. A cheap search (axis and fixed spread starts, then subgradient
/// steps), used by the approach generator (issue 14) to give up a closing before its certified
/// quality; false proves nothing (the certified quality decides). `grasp` must be valid.
bool provablyNotForceClosure(const Grasp& grasp, Measure measure);

/// Plans grasps on `mesh_W` (validated; InputError if broken) for `hand`.
PlanResult planGrasps(const TriangleMesh& mesh_W, const HandModel& hand, const PlannerOptions& options = {});

}  // namespace raygrasp

#pragma once
// Ranking of planned grasps by how much of them rests on measured surface (issue 16): a contact on
// completed (hypothesised, unseen) surface counts for less, because the surface it presses on may
// not be where the completion put it. Two-finger grasps rank by their antipodal margin with each
// contact's friction cone shrunk by the normal variation of the surface its pad presses on
// (Borst, Fischer & Hirzinger 1999, §7): the normal of the one triangle under a contact is
// trusted only as far as the surface within the pad's radius is flat.

#include <cstdint>
#include <functional>
#include <vector>

#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/grasping/planner.hpp"

namespace raygrasp {

/// How far the normal of the surface around a contact may differ from its triangle's (radians):
/// the larger of the angle between the contact's normal and the pad-footprint plane's
/// (probeRobustness with footprint_plane: the least-squares plane through the contact and the
/// hits of `rays` rays cast back along the normal from a circle of radius `radius_m`) and the
/// tilt atan(d / radius_m) of the farthest of those hits from that plane (d). Hits farther than
/// the radius from the tangent plane belong to another sheet and misses to no surface: neither
/// counts (they are the §7 robustness's business). 0 on a plane; pi / 2 when fewer than 3 rays
/// hit the contact's sheet (no plane to trust the normal by).
double contactNormalVariation(const RayCaster& model, const PlannedContact& contact, double radius_m, int rays = 8);

/// The antipodal margin of a two-finger grasp with each contact's friction cone shrunk by its
/// contactNormalVariation: atan(mu) minus the largest over the two contacts of (angle between the
/// closing line and the inward normal + the variation). Equal to the planner's
/// antipodal_margin_rad on flat patches; with radius 0, the planner's margin.
double robustAntipodalMargin(const RayCaster& model, const PlannedGrasp& grasp, double radius_m);

/// The ranking key of a planned grasp: the planner's own key (the quality value; the antipodal
/// margin for two fingers, whose point-contact quality is 0) times
/// completed_contact_weight ^ (number of contacts on completed surface); a negative key is divided
/// by that factor instead (it falls further), -infinity when the factor is 0.
double seenWeightedScore(const PlannedGrasp& grasp, double completed_contact_weight);

/// A contact's surface normal as the measured points under its pad give it (a local plane fit,
/// reconstruction/surface_fit.hpp), with how far it may tilt.
struct MeasuredNormal {
  bool valid = false;  ///< false: no measured points define a plane there (the normal is unsupported)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, same sign convention as Contact::normal
  double uncertainty_rad = 0.0;                       ///< the surface's possible tilt under the pad
  /// The seen surface there was measured at grazing incidence (its triangle's normal near
  /// perpendicular to the viewing ray): its depths err nearly along the surface.
  bool grazing = false;
};

/// Whether the closing line of a two-finger grasp lies, at contact i, inside the friction cone
/// (half-angle atan(mu)) about both the contact's own normal and the measured one, with the
/// measured normal's uncertainty taken off the cone: the grasp is antipodal on every surface
/// the measurements allow under the pad, and on the model's triangle. False when the measurement
/// is not valid, and for grasps of other than two contacts (i in {0, 1}).
bool normalSupportsClosing(const PlannedGrasp& grasp, int i, const MeasuredNormal& measured);

/// Whether the measurement at contact i of a two-finger grasp contradicts its closing line: the
/// line lies outside the friction cone about the contact's own normal or about the measured
/// normal itself (the measurement's best estimate of the surface under the pad). A measured
/// normal inside the cone but within its uncertainty of the cone's edge neither supports
/// (normalSupportsClosing) nor contradicts the line: the points under the pad do not tell.
/// False when the measurement is not valid, and for grasps of other than two contacts.
bool normalContradictsClosing(const PlannedGrasp& grasp, int i, const MeasuredNormal& measured);

/// How rankGrasps orders an object's grasps.
struct RankingOptions {
  /// Per contact on completed surface, the key is multiplied by this (seenWeightedScore).
  double completed_contact_weight = 0.5;
  int max_grasps = 0;  ///< kept, best first (<= 0: all)
  /// The mesh the grasps were planned on, and a radius > 0: a two-finger grasp's key is its
  /// robustAntipodalMargin instead of the planner's margin.
  const RayCaster* model = nullptr;
  double patch_radius_m = 0.0;
  /// Per triangle of that mesh, 1 where it bridges space no measurement supports (a completed
  /// triangle longer than any seen one: a seam strip or hole fill across unseen space, a hull face
  /// over it). A grasp with fewer contacts on such triangles ranks first, whatever its key: the
  /// surface there is an interpolation, off the true one by up to its sagitta, which no seen or
  /// mirrored point bounds. Empty: none.
  std::vector<std::uint8_t> bridging_triangles;
  /// Two-finger grasps: the measured normal under a contact (empty: not checked). Grasps rank
  /// first by how many of their contacts have a measured normal that contradicts the closing
  /// line (normalContradictsClosing), fewest first: such a pad presses on a crease, an edge or a
  /// silhouette the triangle's normal does not show, so the grasp may slip although its model
  /// margin is positive, and each contradicted contact is a further way for it to slip (a grasp
  /// contradicted at both pads ranks after one contradicted at one, whatever its other keys). A
  /// contact on seen surface that the measurement does not confirm (no valid measurement: too few
  /// points under the pad, a long triangle at the seen surface's boundary; measured at grazing
  /// incidence; or a measured normal within its uncertainty of the cone's edge,
  /// normalSupportsClosing false) counts like one on a bridging triangle: the seen surface
  /// is measured densely everywhere else. (A completed contact the measurement does not confirm,
  /// on a hole fill, a seam strip or where the seen and mirrored points disagree, already counts
  /// for less by completed_contact_weight, and by bridging_triangles when long.)
  std::function<MeasuredNormal(const PlannedContact&)> measured_normal;
  /// Whether a contact on completed surface lies hidden behind another thing's seen surface: its
  /// pixel holds a measurement nearer the sensor that is not its object's own (empty: not
  /// checked). A grasp with fewer such contacts ranks first, after the contradicted-normal key:
  /// completed surface behind another object is unknown space no free-space test bounds, and the
  /// finger reaching it must pass beside that object (issue 16). Contacts on the object's own
  /// unseen back (self-hidden) are not counted.
  std::function<bool(const PlannedContact&)> occluded;
  /// The distance from a contact to the nearest seen or mirrored point of the model (empty: not
  /// checked), compared in whole multiples of support_gap_unit_m (> 0: the pad's contact radius).
  /// After the unsupported key, grasps rank by their worst contact's gap in those units, fewest
  /// first (issue 16): a surface interpolated across unseen space (a hole fill over a box's
  /// face, a seam strip around a curved back) is pinned to the truth only at the measured or
  /// mirrored points it joins, and is off a curved or non-planar true surface by more the
  /// farther from them it is (its sagitta grows with the span). Gaps within the same multiple of
  /// the pad's radius are not told apart: the patch the pad presses on is that wide.
  std::function<double(const PlannedContact&)> support_gap;
  double support_gap_unit_m = 0.0;
};

/// The contacts of `grasp` on surface no measurement supports: on options.bridging_triangles or,
/// with options.measured_normal and two contacts, on seen surface measured at grazing incidence
/// or whose measured normal does not support the closing line (normalSupportsClosing false:
/// none valid, or within its uncertainty of the cone's edge) without contradicting it.
int unsupportedContacts(const PlannedGrasp& grasp, const RankingOptions& options);
/// With options.measured_normal and two contacts, the contacts whose measured normal contradicts
/// the closing line (normalContradictsClosing); 0 otherwise.
int contradictedNormals(const PlannedGrasp& grasp, const RankingOptions& options);
/// With options.occluded, the contacts on completed surface it calls occluded; 0 otherwise.
int occludedContacts(const PlannedGrasp& grasp, const RankingOptions& options);

/// The three counts rankGrasps orders by, with each contact's measured normal taken once.
struct RankingFlags {
  int contradicted = 0;  ///< contradictedNormals
  int occluded = 0;      ///< occludedContacts
  int unsupported = 0;   ///< unsupportedContacts
  /// With options.support_gap: the largest over the contacts of that gap (metres), and it in
  /// whole support_gap_unit_m (floor); 0 otherwise.
  double support_gap_m = 0.0;
  int support_gap_units = 0;
};
RankingFlags rankingFlags(const PlannedGrasp& grasp, const RankingOptions& options);

/// Sorts `grasps` best first: fewest contradicted normals (contradictedNormals), then
/// fewest occluded contacts (occludedContacts), then fewest unsupported contacts (unsupportedContacts), then the
/// fewest support_gap_units (RankingFlags), then the largest seenWeightedScore (stable: equal keys keep the planner's
/// order), and keeps the first `max_grasps`. With no bridging flags and no model, a weight of 1 keeps the planner's
/// order; 0 puts every grasp with a contact on completed surface after every grasp without one. InputError when the
/// weight is outside [0, 1], the radius negative, or a support_gap given without a positive unit. `kept_flags`
/// (optional) receives the kept grasps' rankingFlags, in their new order.
void rankGrasps(std::vector<PlannedGrasp>* grasps, const RankingOptions& options,
                std::vector<RankingFlags>* kept_flags = nullptr);

/// rankGrasps with these options and no bridging triangles.
void rankBySeenContacts(std::vector<PlannedGrasp>* grasps, double completed_contact_weight, int max_grasps,
                        const RayCaster* model = nullptr, double patch_radius_m = 0.0);

}  // namespace raygrasp

#pragma once
// Robust contact placement (Borst, Fischer & Hirzinger 1999, §7): a contact on a smooth, flat
// patch tolerates positioning errors of the finger; one next to an edge or a bump does not.

#include <Eigen/Core>

#include "raygrasp/geometry/raycast.hpp"

namespace raygrasp {

struct RobustnessOptions {
  double radius_m = 0.01;  ///< r: circle radius around the contact (default: the pad radius)
  double height_m = 0.01;  ///< h: height of the circle above the tangent plane
  int rays = 8;            ///< rays on the circle
  /// Deviations measured from the pad-footprint plane (footprint_normal_W through the hits)
  /// instead of the tangent plane of the contact's normal, and placement along that normal: on a
  /// noisy scanned surface the tangent plane of one triangle is tilted by the noise, so every
  /// contact looks rough and moves by r in a random direction (for a two-finger pair that breaks
  /// the opposition); the footprint plane leaves only real edges and bumps.
  bool footprint_plane = false;
  void validate() const;  ///< InputError unless r > 0, h > 0 finite and 3 <= rays <= 256
};

struct RobustnessProbe {
  double robustness = 0.0;                                   ///< 1 - min(1, max deviation / r), in [0, 1]; 1 = flat
  double max_deviation_m = 0.0;                              ///< largest |distance of a hit to the tangent plane|
  Eigen::Vector3d smoother_dir_W = Eigen::Vector3d::Zero();  ///< unit tangent toward smaller
                                                             ///< deviations (0 if symmetric)
  int rays = 0;
  /// Normal of the plane a flat pad of radius r would rest on: the least-squares plane through
  /// p and the circle's hits that lie within r of the tangent plane, oriented like n. On a noisy
  /// scanned surface one triangle's normal scatters by tens of degrees; the pad touches the
  /// surface over its footprint. Fitted only with RobustnessOptions::footprint_plane; equals n
  /// otherwise, or when fewer than 3 circle rays hit (or they are collinear).
  Eigen::Vector3d footprint_normal_W = Eigen::Vector3d::UnitZ();
  int footprint_hits = 0;  ///< circle hits the plane was fitted to (0: footprint_normal_W = n)
};

/// Casts `rays` rays from the circle of radius r at height h above the tangent plane at p (outward
/// normal n) back along -n; each ray's deviation is |t - h| (a miss within h + r counts as r).
/// With footprint_plane, also fits the pad-footprint plane to the hits (footprint_normal_W).
RobustnessProbe probeRobustness(const RayCaster& caster, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W,
                                const RobustnessOptions& options);

struct PlacedContact {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();
  int triangle = -1;
  double robustness = 0.0;
  bool moved = false;
  int rays = 0;
  Eigen::Vector3d footprint_n_W = Eigen::Vector3d::UnitZ();  ///< the probe's footprint normal at p_W
};

/// Moves the contact by r toward its smoother side (re-projected onto the surface along -n) and
/// keeps the move only if the robustness improved.
PlacedContact placeRobustly(const RayCaster& caster, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W,
                            int triangle, const RobustnessOptions& options);

}  // namespace raygrasp

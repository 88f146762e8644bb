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
  void validate() const;   ///< InputError unless r > 0, h > 0 finite and 3 <= rays <= 256
};

struct RobustnessProbe {
  double robustness = 0.0;               ///< 1 - min(1, max deviation / r), in [0, 1]; 1 = flat
  double max_deviation_m = 0.0;          ///< largest |distance of a hit to the tangent plane|
  Eigen::Vector3d smoother_dir_W = Eigen::Vector3d::Zero();  ///< unit tangent toward smaller
                                                             ///< deviations (0 if symmetric)
  int rays = 0;
};

/// Casts `rays` rays from the circle of radius r at height h above the tangent plane at p (outward
/// normal n) back along -n; each ray's deviation is |t - h| (a miss within h + r counts as r).
RobustnessProbe probeRobustness(const RayCaster& caster, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W,
                                const RobustnessOptions& options);

struct PlacedContact {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();
  int triangle = -1;
  double robustness = 0.0;
  bool moved = false;
  int rays = 0;
};

/// Moves the contact by r toward its smoother side (re-projected onto the surface along -n) and
/// keeps the move only if the robustness improved.
PlacedContact placeRobustly(const RayCaster& caster, const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W,
                            int triangle, const RobustnessOptions& options);

}  // namespace raygrasp

#pragma once
// The field's standard baseline (GraspIt!, Simox, Dex-Net): each friction cone replaced by a
// k-edge pyramid and the GWS hull computed by Qhull. Used by tests (inscribed pyramids bound the
// exact value from below, circumscribed ones from above) and by the benchmarks.

#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/grasping/task_wrench.hpp"

namespace raygrasp {

struct LinearizedOptions {
  int edges = 8;              ///< k >= 3 pyramid edges per cone
  double rotation_rad = 0.0;  ///< rotation of every pyramid about its contact normal
  /// Edges scaled by 1/cos(pi/k) so the pyramid contains the exact cone (an upper bound).
  bool circumscribed = false;
  /// Q2 only: most Minkowski-sum points kept (after hull pruning) before giving up.
  int max_points = 200000;
};

struct LinearizedResult {
  double value = 0.0;    ///< epsilon of the linearised GWS (0 if the origin is not interior)
  bool hull_ok = false;  ///< Qhull built the hull (false: degenerate set, value 0)
  int num_points = 0;    ///< points given to the final hull
};

/// Q1: conv of k edges per cone (+ 0); a soft contact contributes each edge shifted by
/// +-lambda gamma n in torque (2k points). Q2: Minkowski sum of conv(0, edges_i), built cone by cone
/// with hull-vertex pruning; (k+1)^n points before pruning, so keep k and n small.
/// Throws InputError on an invalid grasp or options.
LinearizedResult linearizedQuality(const Grasp& grasp, Measure measure, const LinearizedOptions& options = {});

/// The same linearised GWS, scored against a task wrench space: the largest s with s * TWS inside
/// it (min over hull facets of offset / h_T(normal)).
LinearizedResult linearizedTaskQuality(const Grasp& grasp, Measure measure, const TaskWrenchSpace& tws,
                                       const LinearizedOptions& options = {});

}  // namespace raygrasp

#pragma once
// Ferrari–Canny grasp quality on the exact circular friction cones, certified (DESIGN.md).
// The evaluator refines an inner polytope of exact cone wrenches at its weakest facet
// (paper §4): `lower` is that polytope's epsilon, `upper` the minimum of the exact support
// function over the directions visited, so lower <= true value <= upper always holds.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "raygrasp/grasping/grasp.hpp"

namespace raygrasp {

using Wrench = Eigen::Matrix<double, 6, 1>;

enum class Measure { Q1, Q2 };  ///< Q1: L1 (sum of normal forces <= 1); Q2: L-infinity (each <= 1)

const char* measureName(Measure m);
/// "q1" / "q2" (case-insensitive); InputError otherwise.
Measure parseMeasure(const std::string& name);

/// Which 6-D hull the refinement grows. Incremental: the evaluator's own simplicial hull (fast;
/// whenever it cannot certify its complex it falls back to Qhull by itself). Qhull: Qhull's
/// libqhull_r only (the cross-check).
enum class QualityHull { Incremental, Qhull };

struct QualityOptions {
  double tolerance = 1e-4;   ///< stop when (upper - lower) / upper <= tolerance
  int max_iterations = 300;  ///< refinement steps before giving up (interval still valid); 0..1000000
  /// Stop refining once the inner polytope has this many facets (6-D hulls grow fast near a
  /// slowly converging facet); the interval is still certified, only wider.
  int max_facets = 20000;
  /// An upper bound below zero_tolerance * (wrench-set size) counts as "not force-closure".
  double zero_tolerance = 1e-7;
  /// Stop refining once the upper bound falls below this (0: never): the caller only asks
  /// whether the grasp can reach it (the planner's refinement, against the grasp it would
  /// replace). The interval is still certified, only wider.
  double stop_below = 0.0;
  QualityHull hull = QualityHull::Incremental;
  /// Throws InputError unless 0 < tolerance < 1, max_iterations >= 0, max_facets >= 1, 0 <= zero_tolerance < 1e-3,
  /// stop_below finite and >= 0.
  void validate() const;
};

struct QualityResult {
  double value = 0.0;          ///< best estimate (lower bound when certified), 0 if not force-closure
  double lower = 0.0;          ///< certified lower bound
  double upper = 0.0;          ///< certified upper bound
  bool force_closure = false;  ///< lower > 0 (for a task wrench space: the grasp resists it)
  int iterations = 0;
  Wrench weakest_direction = Wrench::Zero();  ///< unit wrench direction of the binding facet
  /// The hull that produced `lower` (Qhull when the incremental hull fell back, or was not asked).
  QualityHull hull_used = QualityHull::Incremental;
  std::string summary() const;
};

/// Quality of `grasp` under `measure`. Preconditions as validatedGrasp (throws InputError).
/// Two contacts are never force-closure for point contacts: quality 0, no error.
QualityResult evaluateQuality(const Grasp& grasp, Measure measure, const QualityOptions& options = {});

/// The exact support function of the grasp wrench space in direction u (any non-zero 6-vector):
/// h(u) = max over w in GWS of u.w, with GWS containing 0. Q1: max(0, max_i s_i(u)); Q2:
/// sum_i max(0, s_i(u)), where s_i(u) = v.(-n_i) + mu |v - (v.n_i) n_i|, v = G_i^T u. If
/// `point` is given it receives a maximiser (a wrench on the exact set). `grasp` must be valid.
double wrenchSupport(const Grasp& grasp, Measure measure, const Wrench& u, Wrench* point = nullptr);

/// G_i: the 6x3 map from a contact force at contact i to its wrench [f ; lambda (p_i - c) x f].
Eigen::Matrix<double, 6, 3> contactWrenchMap(const Grasp& grasp, int i);

}  // namespace raygrasp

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

struct QualityOptions {
  double tolerance = 1e-4;   ///< stop when (upper - lower) / upper <= tolerance
  int max_iterations = 500;  ///< refinement steps before giving up (interval still valid)
};

struct QualityResult {
  double value = 0.0;            ///< best estimate (lower bound when certified), 0 if not force-closure
  double lower = 0.0;            ///< certified lower bound
  double upper = 0.0;            ///< certified upper bound
  bool force_closure = false;
  int iterations = 0;
  Wrench weakest_direction = Wrench::Zero();  ///< unit wrench direction of the binding facet
  std::string summary() const;
};

/// Quality of `grasp` under `measure`. Preconditions as validatedGrasp (throws InputError).
/// Two contacts are never force-closure for point contacts: quality 0, no error.
QualityResult evaluateQuality(const Grasp& grasp, Measure measure, const QualityOptions& options = {});

}  // namespace raygrasp

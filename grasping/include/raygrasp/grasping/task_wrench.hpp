#pragma once
// Quality against a task wrench space (the paper's d2'/d2) and against gravity.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "raygrasp/grasping/quality.hpp"

namespace raygrasp {

/// A convex task wrench space TWS = conv(vertices) (+) E (+) ball_radius * B, where E is the
/// ellipsoid { S^(1/2) z : |z| <= 1 } for a symmetric positive semi-definite 6x6 S (zero: no
/// ellipsoid) and B the unit ball. Its support function is
/// h_T(u) = max_j u.t_j + sqrt(u^T S u) + ball_radius |u| (the first term is 0 without vertices).
struct TaskWrenchSpace {
  std::vector<Wrench> vertices;
  Eigen::Matrix<double, 6, 6> ellipsoid = Eigen::Matrix<double, 6, 6>::Zero();
  double ball_radius = 0.0;

  static TaskWrenchSpace ball(double radius = 1.0);
  static TaskWrenchSpace polytope(std::vector<Wrench> vertices);
  static TaskWrenchSpace ellipsoidShape(const Eigen::Matrix<double, 6, 6>& S);

  double support(const Wrench& u) const;
  /// Throws InputError (prefixed with `what`) on non-finite data, a non-symmetric or indefinite
  /// S, a negative radius, or an empty set {0}.
  void validate(const std::string& what = "task wrench space") const;
};

/// The largest s with s * TWS inside the GWS, certified: [lower, upper] as for evaluateQuality
/// (the unit ball gives exactly evaluateQuality). `force_closure` here means lower > 0: the grasp
/// can resist some positive multiple of the whole TWS. The GWS contains 0, so s >= 0 always.
QualityResult evaluateTaskQuality(const Grasp& grasp, Measure measure, const TaskWrenchSpace& tws,
                                  const QualityOptions& options = {});

/// Gravity on the object: mass, gravity vector (m/s^2, in the grasp frame) and an optional
/// disturbance ball radius (wrench units, i.e. N for forces, torque_scale * N m for torques).
/// The grasp's torque_origin must be the centre of mass.
struct GravityLoad {
  double mass_kg = 1.0;
  Eigen::Vector3d gravity_mps2 = Eigen::Vector3d(0.0, 0.0, -9.81);
  double disturbance = 0.0;  ///< radius of the extra disturbance ball; <= 0: mass * |g|
  void validate() const;     ///< InputError on mass <= 0, non-finite or zero gravity
};

/// The wrench gravity exerts on the object about its centre of mass: [m g ; 0].
Wrench gravityWrench(const GravityLoad& load);

struct GravityResult {
  /// Largest s such that the grasp applies s * (-gravityWrench) (cancelling s times gravity) with
  /// the measure's unit normal-force budget; 1/s is the normal force needed to hold the object.
  QualityResult resist;
  /// Largest s with s * ({-w_g} (+) disturbance * B) inside the GWS: holding s times gravity
  /// while resisting any extra wrench of norm s * disturbance.
  QualityResult with_disturbance;
  double disturbance = 0.0;  ///< the radius used
};

GravityResult evaluateGravity(const Grasp& grasp, Measure measure, const GravityLoad& load,
                              const QualityOptions& options = {});

}  // namespace raygrasp

#pragma once
// Internal: the exact wrench sets of a grasp and the certified refinement shared by
// evaluateQuality and evaluateTaskQuality.

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "raygrasp/grasping/quality.hpp"

namespace raygrasp::detail {

/// The exact contact wrench sets of a validated grasp, with the wrench maps G_i precomputed.
/// Contact i's unit-normal-force set is W_i = { G_i f + [0 ; tau n_i] : f in cone i, f.(-n_i) = 1,
/// |tau| <= torsion[i] }, torsion[i] = lambda gamma_i (0 for a point contact): the convex hull of
/// the cone's circle shifted by +-lambda gamma_i n_i in torque (Murray, Li & Sastry §5.2.1).
struct ConeSet {
  double mu = 0.5;
  std::vector<Eigen::Matrix<double, 6, 3>> G;
  std::vector<Eigen::Vector3d> n, t1, t2;  ///< outward normal, orthonormal tangents
  std::vector<double> torsion;             ///< lambda * gamma_i, >= 0
  bool soft = false;                       ///< some torsion[i] > 0
  int size() const { return static_cast<int>(G.size()); }
};

ConeSet makeCones(const Grasp& validated);

/// s_i(u) = max over w in W_i of u.w = v.(-n_i) + mu |v_t| + torsion_i |u_tau . n_i| (v = G_i^T u,
/// u_tau the torque half of u); *point = a maximiser.
double coneSupport(const ConeSet& c, int i, const Wrench& u, Wrench* point);

/// Support function of the Q1 / Q2 grasp wrench space (which contains 0).
double gwsSupport(const ConeSet& c, Measure m, const Wrench& u, Wrench* point);

/// The wrench of the force -n + mu (cos a t1 + sin a t2) at contact i (a cone boundary ray, no
/// torsion: inside W_i for a soft contact too).
Wrench coneRay(const ConeSet& c, int i, double angle_rad, double tangent_scale = 1.0);

/// Largest s with s * T inside the GWS, T given by its support function h_T (positively
/// homogeneous). `is_ball`: h_T(u) = |u| (the plain epsilon quality).
QualityResult refine(const ConeSet& c, Measure m, const std::function<double(const Wrench&)>& tws_support, bool is_ball,
                     const QualityOptions& options);

}  // namespace raygrasp::detail

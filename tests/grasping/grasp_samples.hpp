#pragma once
// Test helpers: seeded random grasps on a sphere and hand-built symmetric grasps.

#include <Eigen/Core>
#include <cmath>
#include <random>

#include "raygrasp/grasping/grasp.hpp"

namespace raygrasp::testing {

/// n contacts uniformly on a sphere of `radius` about `centre`, outward normals, lambda = 1/radius.
inline Grasp randomSphereGrasp(std::mt19937& rng, int n, double mu = 0.5, double radius = 0.05,
                               const Eigen::Vector3d& centre = Eigen::Vector3d::Zero()) {
  std::normal_distribution<double> g;
  Grasp grasp;
  grasp.friction = mu;
  grasp.torque_origin = centre;
  grasp.torque_scale = 1.0 / radius;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d d(g(rng), g(rng), g(rng));
    d.normalize();
    grasp.contacts.push_back({centre + radius * d, d});
  }
  return grasp;
}

/// Contacts at the centres of the six faces of a cube of half-width a, lambda = 1/a.
inline Grasp cubeFaceGrasp(double mu, double a = 0.04) {
  Grasp g;
  g.friction = mu;
  g.torque_scale = 1.0 / a;
  for (int k = 0; k < 3; ++k)
    for (double s : {1.0, -1.0}) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[k] = s;
      g.contacts.push_back({a * n, n});
    }
  return g;
}

}  // namespace raygrasp::testing

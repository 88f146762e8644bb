#pragma once
// Test helpers: seeded random grasps on a sphere, hand-built symmetric grasps, and the
// linearised bracket every certified interval must respect.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>

#include "raygrasp/grasping/grasp.hpp"
#include "raygrasp/grasping/linearized_quality.hpp"
#include "raygrasp/grasping/quality.hpp"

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

/// n soft contacts (gamma in metres) on a sphere; for n = 2 the second contact is near the
/// antipode of the first (within ~0.15 rad), so most pairs are force-closure.
inline Grasp randomSoftSphereGrasp(std::mt19937& rng, int n, double mu, double gamma_m, double radius = 0.05) {
  Grasp grasp = randomSphereGrasp(rng, n, mu, radius);
  if (n == 2) {
    std::normal_distribution<double> g;
    Eigen::Vector3d d = -grasp.contacts[0].normal + 0.1 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    d.normalize();
    grasp.contacts[1] = {radius * d, d};
  }
  grasp.contact_model = ContactModel::Soft;
  grasp.torsional_friction_m = gamma_m;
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

/// Inscribed k-pyramids lie inside the exact cones (value <= true <= upper); circumscribed ones
/// contain them (lower <= true <= value). Both are Qhull on linearised cones, no shared code path
/// with the refinement except the wrench map.
inline void expectInsideLinearisedBracket(const Grasp& g, Measure m, const QualityResult& r, int edges) {
  LinearizedOptions in;
  in.edges = edges;
  LinearizedOptions out = in;
  out.circumscribed = true;
  const LinearizedResult inner = linearizedQuality(g, m, in);
  const LinearizedResult outer = linearizedQuality(g, m, out);
  EXPECT_LE(inner.value, r.upper * (1 + 1e-9) + 1e-12) << "inscribed " << edges << " edges";
  // A failed Qhull run (QH6154 / QH6271 on the linearised points) reports 0, which bounds nothing.
  if (outer.hull_ok) {
    EXPECT_LE(r.lower, outer.value * (1 + 1e-9) + 1e-12) << "circumscribed " << edges << " edges";
  }
}

}  // namespace raygrasp::testing

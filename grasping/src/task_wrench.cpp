#include "raygrasp/grasping/task_wrench.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

#include "quality_core.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

TaskWrenchSpace TaskWrenchSpace::ball(double radius) {
  TaskWrenchSpace t;
  t.ball_radius = radius;
  return t;
}

TaskWrenchSpace TaskWrenchSpace::polytope(std::vector<Wrench> vertices) {
  TaskWrenchSpace t;
  t.vertices = std::move(vertices);
  return t;
}

TaskWrenchSpace TaskWrenchSpace::ellipsoidShape(const Eigen::Matrix<double, 6, 6>& S) {
  TaskWrenchSpace t;
  t.ellipsoid = S;
  return t;
}

double TaskWrenchSpace::support(const Wrench& u) const {
  double h = 0.0;
  if (!vertices.empty()) {
    h = vertices[0].dot(u);
    for (const Wrench& v : vertices) h = std::max(h, v.dot(u));
  }
  const double q = u.dot(ellipsoid * u);
  if (q > 0.0) h += std::sqrt(q);
  if (ball_radius > 0.0) h += ball_radius * u.norm();
  return h;
}

void TaskWrenchSpace::validate(const std::string& what) const {
  for (size_t j = 0; j < vertices.size(); ++j)
    if (!vertices[j].allFinite()) throw InputError(what + ": vertex " + std::to_string(j) + " is not finite");
  if (!ellipsoid.allFinite()) throw InputError(what + ": ellipsoid matrix is not finite");
  const double sym = (ellipsoid - ellipsoid.transpose()).cwiseAbs().maxCoeff();
  const double mag = ellipsoid.cwiseAbs().maxCoeff();
  if (sym > 1e-9 * std::max(mag, 1.0)) throw InputError(what + ": ellipsoid matrix is not symmetric");
  if (mag > 0.0) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(ellipsoid);
    if (es.eigenvalues().minCoeff() < -1e-9 * mag) {
      std::ostringstream os;
      os << what << ": ellipsoid matrix must be positive semi-definite, found eigenvalue "
         << es.eigenvalues().minCoeff();
      throw InputError(os.str());
    }
  }
  if (!std::isfinite(ball_radius) || ball_radius < 0.0)
    throw InputError(what + ": ball radius must be finite and >= 0");
  bool nonzero = ball_radius > 0.0 || mag > 0.0;
  for (const Wrench& v : vertices) nonzero = nonzero || v.squaredNorm() > 0.0;
  if (!nonzero) throw InputError(what + ": is the single point 0 (expected a set with a non-zero wrench)");
}

QualityResult evaluateTaskQuality(const Grasp& grasp_in, Measure measure, const TaskWrenchSpace& tws,
                                  const QualityOptions& options) {
  options.validate();
  tws.validate();
  const Grasp grasp = validatedGrasp(grasp_in);
  const detail::ConeSet cones = detail::makeCones(grasp);
  return detail::refine(
      cones, measure, [&tws](const Wrench& u) { return tws.support(u); }, false, options);
}

void GravityLoad::validate() const {
  if (!std::isfinite(mass_kg) || !(mass_kg > 0.0)) {
    std::ostringstream os;
    os << "mass must be a finite number > 0 kg, found " << mass_kg;
    throw InputError(os.str());
  }
  if (!gravity_mps2.allFinite() || !(gravity_mps2.norm() > 0.0))
    throw InputError("gravity must be a finite non-zero vector (m/s^2)");
  if (!std::isfinite(disturbance)) throw InputError("disturbance radius must be finite");
}

Wrench gravityWrench(const GravityLoad& load) {
  Wrench w = Wrench::Zero();
  w.head<3>() = load.mass_kg * load.gravity_mps2;
  return w;
}

GravityResult evaluateGravity(const Grasp& grasp, Measure measure, const GravityLoad& load,
                              const QualityOptions& options) {
  load.validate();
  GravityResult r;
  const Wrench counter = -gravityWrench(load);  // what the fingers must apply
  r.resist = evaluateTaskQuality(grasp, measure, TaskWrenchSpace::polytope({counter}), options);
  r.disturbance = load.disturbance > 0.0 ? load.disturbance : counter.norm();
  TaskWrenchSpace t = TaskWrenchSpace::polytope({counter});
  t.ball_radius = r.disturbance;
  r.with_disturbance = evaluateTaskQuality(grasp, measure, t, options);
  return r;
}

}  // namespace raygrasp

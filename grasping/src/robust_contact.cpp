#include "raygrasp/grasping/robust_contact.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <sstream>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

void RobustnessOptions::validate() const {
  if (!(radius_m > 0.0) || !std::isfinite(radius_m) || !(height_m > 0.0) || !std::isfinite(height_m) || rays < 3 ||
      rays > 256) {
    std::ostringstream os;
    os << "robust placement: expected radius > 0, height > 0 and 3..256 rays, found r = " << radius_m
       << " m, h = " << height_m << " m, " << rays << " rays";
    throw InputError(os.str());
  }
}

RobustnessProbe probeRobustness(const RayCaster& caster, const Eigen::Vector3d& p, const Eigen::Vector3d& n_in,
                                const RobustnessOptions& o) {
  const Eigen::Vector3d n = n_in.normalized();
  const Eigen::Vector3d helper = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = n.cross(helper).normalized(), e2 = n.cross(e1);
  const double r = o.radius_m, h = o.height_m;
  std::vector<double> dev(o.rays);
  std::vector<Eigen::Vector3d> dirs(o.rays);
  std::vector<double> hit_t(o.rays, 0.0);
  RobustnessProbe probe;
  double max_dev = 0.0;
  for (int k = 0; k < o.rays; ++k) {
    const double a = 2.0 * M_PI * k / o.rays;
    dirs[k] = std::cos(a) * e1 + std::sin(a) * e2;
    RayHit hit;
    ++probe.rays;
    const bool found = caster.firstHit(p + h * n + r * dirs[k], -n, &hit, 0.0, h + r);
    dev[k] = found ? std::min(r, std::abs(hit.t - h)) : r;
    if (found) hit_t[k] = hit.t;
    max_dev = std::max(max_dev, dev[k]);
  }
  // Footprint plane: p and the hits on the same sheet of surface (deviation below r; farther
  // hits belong to another surface, misses to none).
  probe.footprint_normal_W = n;
  if (o.footprint_plane) {  // the mesh planner's default path does not pay for the fit
    std::vector<Eigen::Vector3d> pts{p};
    for (int k = 0; k < o.rays; ++k)
      if (dev[k] < r) pts.push_back(p + h * n + r * dirs[k] - hit_t[k] * n);
    if (pts.size() >= 4) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (const auto& q : pts) mean += q;
      mean /= static_cast<double>(pts.size());
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const auto& q : pts) cov += (q - mean) * (q - mean).transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      // A plane needs two clearly non-zero spreads (not all hits on one line).
      if (eig.info() == Eigen::Success && eig.eigenvalues()[1] > 1e-4 * eig.eigenvalues()[2] &&
          eig.eigenvalues()[2] > 0.0) {
        Eigen::Vector3d m = eig.eigenvectors().col(0).normalized();
        if (m.dot(n) < 0.0) m = -m;
        probe.footprint_normal_W = m;
        probe.footprint_hits = static_cast<int>(pts.size()) - 1;
      }
    }
  }
  if (o.footprint_plane && probe.footprint_hits > 0) {
    // Deviations from the footprint plane (through p, normal m): hits off it by their distance,
    // misses and other sheets by r as before.
    const Eigen::Vector3d& m = probe.footprint_normal_W;
    max_dev = 0.0;
    for (int k = 0; k < o.rays; ++k) {
      if (dev[k] < r) dev[k] = std::min(r, std::abs(m.dot(r * dirs[k] + (h - hit_t[k]) * n)));
      max_dev = std::max(max_dev, dev[k]);
    }
  }
  probe.max_deviation_m = max_dev;
  probe.robustness = 1.0 - std::min(1.0, max_dev / r);
  // Toward the smoother side: tangent directions weighted by how much less they deviate.
  Eigen::Vector3d dir = Eigen::Vector3d::Zero();
  for (int k = 0; k < o.rays; ++k) dir += (max_dev - dev[k]) * dirs[k];
  if (dir.norm() > 1e-9 * r) probe.smoother_dir_W = dir.normalized();
  return probe;
}

PlacedContact placeRobustly(const RayCaster& caster, const Eigen::Vector3d& p, const Eigen::Vector3d& n, int triangle,
                            const RobustnessOptions& o) {
  PlacedContact out;
  out.p_W = p;
  out.n_W = n;
  out.triangle = triangle;
  const RobustnessProbe here = probeRobustness(caster, p, n, o);
  out.robustness = here.robustness;
  out.rays = here.rays;
  out.footprint_n_W = here.footprint_normal_W;
  if (here.robustness >= 1.0 || here.smoother_dir_W.isZero()) return out;
  // Re-project the shifted point onto the surface along -n (the footprint normal when the
  // deviations are measured from the footprint plane), tangentially to that plane.
  const Eigen::Vector3d a = o.footprint_plane ? here.footprint_normal_W : n.normalized();
  Eigen::Vector3d step = here.smoother_dir_W - here.smoother_dir_W.dot(a) * a;
  if (step.norm() < 1e-9) return out;
  step.normalize();
  RayHit hit;
  ++out.rays;
  if (!caster.firstHit(p + o.height_m * a + o.radius_m * step, -a, &hit, 0.0, o.height_m + o.radius_m) || !hit.entering)
    return out;
  const RobustnessProbe there = probeRobustness(caster, hit.point, o.footprint_plane ? a : hit.normal, o);
  out.rays += there.rays;
  if (there.robustness > here.robustness) {
    out.p_W = hit.point;
    out.n_W = hit.normal;
    out.triangle = hit.triangle;
    out.robustness = there.robustness;
    out.footprint_n_W = there.footprint_normal_W;
    out.moved = true;
  }
  return out;
}

}  // namespace raygrasp

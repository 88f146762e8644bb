#include "raygrasp/grasping/linearized_quality.hpp"

#include <cmath>

#include "hull_qhull.hpp"
#include "quality_core.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

namespace {

LinearizedResult linearized(const Grasp& grasp_in, Measure measure, const TaskWrenchSpace* tws,
                            const LinearizedOptions& opt) {
  if (opt.edges < 3) throw InputError("linearised cone needs >= 3 edges, found " + std::to_string(opt.edges));
  if (!std::isfinite(opt.rotation_rad)) throw InputError("linearised cone rotation must be finite");
  const Grasp grasp = validatedGrasp(grasp_in);
  const detail::ConeSet c = detail::makeCones(grasp);
  const int k = opt.edges;
  const double scale = opt.circumscribed ? 1.0 / std::cos(M_PI / k) : 1.0;
  std::vector<std::vector<detail::Vec6>> cone_pts(c.size());
  for (int i = 0; i < c.size(); ++i) {
    // A soft contact's set is the cone's disc times the torsion interval [-gamma, gamma] (per unit
    // normal force): its k-gon (inscribed or circumscribed) times the interval's two ends, the
    // torsion wrench [0 ; lambda gamma n] written out here rather than taken from the evaluator.
    const double gamma = contactTorsionalFriction_m(grasp, i);
    detail::Vec6 tw = detail::Vec6::Zero();
    tw.tail<3>() = grasp.torque_scale * gamma * grasp.contacts[i].normal;
    for (int j = 0; j < k; ++j) {
      const detail::Vec6 ray = detail::coneRay(c, i, opt.rotation_rad + 2.0 * M_PI * j / k, scale);
      if (gamma > 0.0) {
        cone_pts[i].push_back(ray + tw);
        cone_pts[i].push_back(ray - tw);
      } else {
        cone_pts[i].push_back(ray);
      }
    }
  }

  LinearizedResult res;
  std::vector<detail::Vec6> pts;
  if (measure == Measure::Q1) {
    pts.push_back(detail::Vec6::Zero());
    for (const auto& cp : cone_pts) pts.insert(pts.end(), cp.begin(), cp.end());
  } else {
    pts.push_back(detail::Vec6::Zero());
    for (int i = 0; i < c.size(); ++i) {
      std::vector<detail::Vec6> next;
      next.reserve(pts.size() * (k + 1));
      for (const auto& p : pts) {
        next.push_back(p);
        for (const auto& q : cone_pts[i]) next.push_back(p + q);
      }
      if (i + 1 < c.size() && next.size() > 64) {
        // Only hull vertices of a partial sum can contribute vertices to the full sum.
        std::vector<detail::Vec6> verts;
        bool ok = false;
        detail::hullEpsilon(next, &ok, &verts);
        if (ok) {
          verts.push_back(detail::Vec6::Zero());
          next.swap(verts);
        }
      }
      if (static_cast<int>(next.size()) > opt.max_points)
        throw InputError("linearised Q2: Minkowski sum too large (" + std::to_string(next.size()) + " points)");
      pts.swap(next);
    }
  }
  res.num_points = static_cast<int>(pts.size());
  if (!tws) {
    bool ok = false;
    res.value = detail::hullEpsilon(pts, &ok);
    res.hull_ok = ok;
    return res;
  }
  detail::QhullHull6 hull(static_cast<int>(pts.size()));
  res.hull_ok = hull.build(pts);
  if (res.hull_ok) {
    const double s = hull.certifiedMinRatio([tws](const detail::Vec6& u) { return tws->support(u); }, nullptr);
    res.value = s > 0.0 ? s : 0.0;
  }
  return res;
}

}  // namespace

LinearizedResult linearizedQuality(const Grasp& grasp, Measure measure, const LinearizedOptions& options) {
  return linearized(grasp, measure, nullptr, options);
}

LinearizedResult linearizedTaskQuality(const Grasp& grasp, Measure measure, const TaskWrenchSpace& tws,
                                       const LinearizedOptions& options) {
  tws.validate();
  return linearized(grasp, measure, &tws, options);
}

}  // namespace raygrasp

// Certified Ferrari–Canny quality on the exact friction cones (DESIGN.md, paper §4).
//
// Inner polytope P: conv of wrenches that lie on the exact GWS (cone boundary rays, exact support
// points, and 0, which both GWS contain). Each step takes the facet of P that binds (smallest
// offset / h_T(normal)), evaluates the exact support function h in its normal u, tightens
// upper = min h(u) / h_T(u), and adds the support point, which lies beyond that facet unless the
// facet already touches the exact boundary. lower = min over P's facets of offset / h_T(normal),
// with each offset taken as the minimum over the facet's vertices so merged (slightly non-planar)
// Qhull facets can only push the bound down.

#include "raygrasp/grasping/quality.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <sstream>

#include "hull_incremental.hpp"
#include "hull_qhull.hpp"
#include "quality_core.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/random.hpp"

namespace raygrasp {
namespace detail {

ConeSet makeCones(const Grasp& g) {
  ConeSet c;
  c.mu = g.friction;
  for (const Contact& k : g.contacts) {
    Eigen::Matrix<double, 6, 3> G;
    G.topRows<3>().setIdentity();
    const Eigen::Vector3d r = g.torque_scale * (k.position - g.torque_origin);
    // r x f as a matrix.
    G.bottomRows<3>() << 0.0, -r.z(), r.y(), r.z(), 0.0, -r.x(), -r.y(), r.x(), 0.0;
    c.G.push_back(G);
    const Eigen::Vector3d n = k.normal.normalized();
    int axis = 0;
    n.cwiseAbs().minCoeff(&axis);
    const Eigen::Vector3d t1 = n.cross(Eigen::Vector3d::Unit(axis)).normalized();
    c.n.push_back(n);
    c.t1.push_back(t1);
    c.t2.push_back(n.cross(t1));
    c.torsion.push_back(g.torque_scale * contactTorsionalFriction_m(g, static_cast<int>(c.torsion.size())));
    c.soft = c.soft || c.torsion.back() > 0.0;
  }
  return c;
}

double coneSupport(const ConeSet& c, int i, const Wrench& u, Wrench* point) {
  const Eigen::Vector3d v = c.G[i].transpose() * u;
  const Eigen::Vector3d& n = c.n[i];
  const double vn = v.dot(n);
  // Tangential part in the orthonormal tangent basis: exactly orthogonal to n even when it is
  // pure rounding noise (v - (v.n) n is not), so the support force stays on the cone.
  const double a = v.dot(c.t1[i]), b = v.dot(c.t2[i]);
  // hypot only where the squares could overflow (it is several times slower than sqrt).
  const double tn = std::max(std::abs(a), std::abs(b)) < 1e150 ? std::sqrt(a * a + b * b) : std::hypot(a, b);
  if (point) {
    const Eigen::Vector3d f =
        -n + (tn > 0.0 ? Eigen::Vector3d(c.mu / tn * (a * c.t1[i] + b * c.t2[i])) : Eigen::Vector3d(c.mu * c.t1[i]));
    *point = c.G[i] * f;
  }
  if (!c.soft) return -vn + c.mu * tn;
  // Torsion: tau in [-torsion_i, torsion_i] about n_i adds tau u_tau . n_i; the maximiser takes
  // the sign of u_tau . n_i (either end when it is 0).
  const double un = u.tail<3>().dot(n);
  const double t = c.torsion[i];
  if (point && t > 0.0) point->tail<3>() += (un < 0.0 ? -t : t) * n;
  return -vn + c.mu * tn + t * std::abs(un);
}

double gwsSupport(const ConeSet& c, Measure m, const Wrench& u, Wrench* point) {
  if (m == Measure::Q1) {
    double best = 0.0;
    int arg = -1;
    for (int i = 0; i < c.size(); ++i) {
      const double s = coneSupport(c, i, u, nullptr);
      if (s > best) {
        best = s;
        arg = i;
      }
    }
    if (point) {
      if (arg >= 0)
        coneSupport(c, arg, u, point);
      else
        point->setZero();
    }
    return best;
  }
  double sum = 0.0;
  if (point) point->setZero();
  Wrench p;
  for (int i = 0; i < c.size(); ++i) {
    const double s = coneSupport(c, i, u, point ? &p : nullptr);
    if (s > 0.0) {
      sum += s;
      if (point) *point += p;
    }
  }
  return sum;
}

Wrench coneRay(const ConeSet& c, int i, double a, double tangent_scale) {
  const Eigen::Vector3d f = -c.n[i] + tangent_scale * c.mu * (std::cos(a) * c.t1[i] + std::sin(a) * c.t2[i]);
  return c.G[i] * f;
}

namespace {

double unitBall(const Wrench& u) { return u.norm(); }

// Adds the support points of directions orthogonal to the span of `pts` until it is 6-D (or a
// direction proves the GWS flat). Returns false when no more dimensions can be gained.
bool makeFullDimensional(const ConeSet& c, Measure m, std::vector<Vec6>* pts, double scale,
                         const std::function<void(const Wrench&, double)>& visit) {
  for (int round = 0; round < 7; ++round) {
    Eigen::Matrix<double, Eigen::Dynamic, 6> X(pts->size(), 6);
    for (size_t i = 0; i < pts->size(); ++i) X.row(i) = (*pts)[i].transpose();
    Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 6>> svd(X, Eigen::ComputeFullV);
    const auto& sv = svd.singularValues();
    if (sv.size() == 6 && sv[5] > 1e-9 * std::max(sv[0], 1e-300)) return true;
    const Wrench u = svd.matrixV().col(5);
    bool gained = false;
    for (const Wrench& d : {Wrench(u), Wrench(-u)}) {
      Wrench p;
      const double h = gwsSupport(c, m, d, &p);
      visit(d, h);
      if (h > 1e-12 * scale) {
        pts->push_back(p);
        gained = true;
      }
    }
    if (!gained) return false;
  }
  return false;
}

}  // namespace

namespace {

// A bound on the distance between a computed support point (or cone ray) and the exact wrench it
// stands for: G_i f (+ torsion) is a handful of roundings of terms no larger than the point's
// norm, and a Q2 point sums up to one such point per contact. The certificates lower every facet
// offset by it, so the lower bound holds for the exact wrench sets, not only for the rounded points.
double vertexErrorOf(const ConeSet& c, Measure m, double max_point_norm) {
  const double per_point = 64.0 * std::numeric_limits<double>::epsilon() * max_point_norm;
  return m == Measure::Q2 ? per_point * c.size() : per_point;
}

double vertexError(const ConeSet& c, Measure m, const IncrementalHull6& hull) {
  double max_norm = 0.0;
  for (int i = 0; i < hull.numPoints(); ++i) max_norm = std::max(max_norm, hull.point(i).norm());
  return vertexErrorOf(c, m, max_norm);
}

// The custom-hull refinement (hull_incremental.cpp). Returns false when its hull cannot be built
// or certified; the caller then runs the Qhull path from scratch. `visit` tightens the upper
// bound and flags a proof of zero in *proven_zero.
template <class HT, class Visit>
bool refineIncremental(const ConeSet& c, Measure m, const HT& hT, const std::vector<std::vector<Vec6>>& starts,
                       const QualityOptions& opt, const Visit& visit, const bool* proven_zero, const double* upper,
                       QualityResult* res, std::vector<Vec6>* refined, std::size_t* first_start = nullptr) {
  // Reused across calls (capacity kept, no allocation per grasp); one per thread, as the planner
  // evaluates from TBB workers. Nothing in a call depends on the previous call's contents.
  thread_local IncrementalHull6 hull;
  bool built = false;
  std::size_t s0 = first_start != nullptr ? *first_start : 0;
  for (; s0 < starts.size(); ++s0)
    if ((built = hull.build(starts[s0]))) break;
  if (first_start != nullptr) *first_start = s0;
  if (!built) return false;
  // On a later failure the caller hands the points found so far (all on the exact GWS) to Qhull.
  const auto fail = [&]() {
    for (int i = 0; i < hull.numPoints(); ++i) refined->push_back(hull.point(i));
    return false;
  };
  // The working key of every facet slot: offset / h_T(normal), +inf for dead slots and for facets
  // that cannot bind (weight <= 0: see certifiedLower) or sit at or above the upper bound (the
  // top's key is the working lower bound, so such a facet cannot be the top before the loop
  // stops; the certificate reads all facets anyway). The weakest facet is the first slot with the
  // smallest key: a linear scan over a few hundred contiguous doubles, cheaper than keeping a
  // heap (its pushes and the pops of dead entries are branchy).
  thread_local std::vector<double> keys;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  keys.assign(static_cast<size_t>(hull.numFacetSlots()), kInf);
  const auto push_new = [&]() {
    if (keys.size() < static_cast<size_t>(hull.numFacetSlots())) keys.resize(hull.numFacetSlots(), kInf);
    for (const int f : hull.newFacets()) {
      const IncrementalHull6::Facet& F = hull.facet(f);
      const double w = hT(F.normal);
      const double key = F.offset / w;
      keys[f] = (w > 0.0 && key < *upper) ? key : kInf;
    }
  };
  push_new();
  int it = 0;
  for (; it < opt.max_iterations; ++it) {
    const double* kp = keys.data();
    const int n = hull.numFacetSlots();
    double best = kInf;
    int top = -1;
    for (int s = 0; s < n; ++s) {
      const bool lt = kp[s] < best;
      best = lt ? kp[s] : best;
      top = lt ? s : top;
    }
    if (top < 0) break;
    const Wrench u = hull.facet(top).normal;
    Wrench p;
    const double h = gwsSupport(c, m, u, &p);
    visit(u, h);
    if (*proven_zero) break;
    const double lower_fast = std::max(0.0, best);
    if (lower_fast > 0.0 && *upper - lower_fast <= opt.tolerance * *upper) break;
    if (*upper < opt.stop_below) break;
    if (hull.numFacets() >= opt.max_facets) break;
    const IncrementalHull6::AddStatus st = hull.add(p, top);
    if (st == IncrementalHull6::AddStatus::NotBeyond) break;  // tight to working precision
    if (st == IncrementalHull6::AddStatus::Failed) return fail();
    for (const int f : hull.removedFacets()) keys[f] = kInf;
    push_new();
  }
  res->iterations = *proven_zero ? it + 1 : it;
  if (*proven_zero) return true;  // the caller reports the proof of zero
  double lower = 0.0;
  Wrench w = Wrench::Zero();
  if (!hull.certifiedLower(hT, &lower, &w, vertexError(c, m, hull))) return fail();
  lower = std::max(0.0, std::min(lower, *upper));
  res->lower = lower;
  res->value = lower;
  res->upper = std::max(0.0, *upper);
  res->force_closure = lower > 0.0;
  res->weakest_direction = w;
  res->hull_used = QualityHull::Incremental;
  return true;
}

}  // namespace

QualityResult refine(const ConeSet& c, Measure m, const std::function<double(const Wrench&)>& tws_support, bool is_ball,
                     const QualityOptions& opt) {
  QualityResult res;
  res.hull_used = opt.hull;
  const auto hT = [&](const Wrench& u) { return is_ball ? unitBall(u) : tws_support(u); };

  // Initial points: 0, four boundary rays per cone, exact support points in the 12 axis
  // directions. Every one lies in the exact GWS.
  std::vector<Vec6> pts;
  pts.push_back(Vec6::Zero());
  for (int i = 0; i < c.size(); ++i)
    for (int k = 0; k < 4; ++k) pts.push_back(coneRay(c, i, k * M_PI / 2.0));
  const size_t rays_end = pts.size();
  double scale = 0.0;
  for (const Vec6& p : pts) scale = std::max(scale, p.norm());
  const double zero = opt.zero_tolerance * scale;

  double upper = std::numeric_limits<double>::infinity();
  Wrench upper_dir = Wrench::Zero();
  bool proven_zero = false;
  const auto visit = [&](const Wrench& u_in, double h) {
    const double un = u_in.norm();
    if (!(un > 0.0)) return;
    const Wrench u = u_in / un;
    const double t = hT(u);
    if (!(t > 0.0)) return;
    const double r = h / t;
    if (r < upper) {
      upper = r;
      upper_dir = u;
    }
    if (h <= zero) proven_zero = true;
  };
  for (int k = 0; k < 12; ++k) {
    Wrench u = Wrench::Zero();
    u[k / 2] = (k % 2) ? -1.0 : 1.0;
    Wrench p;
    const double h = gwsSupport(c, m, u, &p);
    visit(u, h);
    if (h > zero) pts.push_back(p);
  }

  const auto finish_zero = [&]() {
    res.lower = 0.0;
    res.value = 0.0;
    res.upper = std::max(0.0, upper);
    res.force_closure = false;
    res.weakest_direction = upper_dir;
    return res;
  };
  if (proven_zero) return finish_zero();

  bool full = false, full_checked = false;
  if (opt.hull == QualityHull::Incremental) {
    // A smaller start than Qhull's: every point costs facets (tens per point in 6-D) while the
    // refinement puts its points where they bind. Q1 starts from the exact support points in the
    // directions +-G_i(-n_i) of the contact-normal wrenches, Q2 from two opposite boundary rays
    // per cone. If that start is not full-dimensional (e.g. 2 or 3 contacts) the axis supports
    // are the second start, and if neither is, the extra dimensions the Qhull path looks for
    // (its SVD is only paid then). Every start point lies in the exact GWS, so any hull of them
    // is an inner polytope. For the ball every facet has weight > 0, so 0 need not be a vertex;
    // a task wrench space keeps it so that no facet ever passes beyond 0.
    std::vector<std::vector<Vec6>> starts(2);
    for (auto& st : starts)
      if (!is_ball) st.push_back(pts[0]);
    for (int i = 0; i < c.size(); ++i) {
      if (m == Measure::Q2) {
        starts[0].push_back(coneRay(c, i, 0.0));
        starts[0].push_back(coneRay(c, i, M_PI));
        continue;
      }
      const Wrench wn = (c.G[i] * -c.n[i]).normalized();
      for (const Wrench& d : {Wrench(wn), Wrench(-wn)}) {
        Wrench p;
        const double h = gwsSupport(c, m, d, &p);
        visit(d, h);
        if (h > zero) starts[0].push_back(p);
      }
    }
    if (proven_zero) return finish_zero();
    starts[1].insert(starts[1].end(), pts.begin() + static_cast<std::ptrdiff_t>(rays_end), pts.end());
    QualityResult r;
    std::vector<Vec6> refined;
    std::size_t used = 0;
    bool done = refineIncremental(c, m, hT, starts, opt, visit, &proven_zero, &upper, &r, &refined, &used);
    // A hull that failed on its way (a thin wrench set, e.g. contacts nearly in one plane) is
    // grown once more from the next start before the Qhull path (far costlier in 6-D) takes over:
    // any start's hull is an inner polytope, and the upper bound found so far still holds.
    if (!done && !refined.empty() && ++used < starts.size()) {
      std::vector<Vec6> again;
      done = refineIncremental(c, m, hT, starts, opt, visit, &proven_zero, &upper, &r, &again, &used);
      refined.insert(refined.end(), again.begin(), again.end());
    }
    if (!done && refined.empty()) {  // no start was full-dimensional
      full = makeFullDimensional(c, m, &pts, scale, visit);
      full_checked = true;
      if (proven_zero) return finish_zero();
      if (full) {
        std::vector<std::vector<Vec6>> wide(1);
        if (!is_ball) wide[0].push_back(pts[0]);
        wide[0].insert(wide[0].end(), pts.begin() + static_cast<std::ptrdiff_t>(rays_end), pts.end());
        done = refineIncremental(c, m, hT, wide, opt, visit, &proven_zero, &upper, &r, &refined);
      }
    }
    if (done) {
      if (proven_zero) {
        finish_zero();
        res.iterations = r.iterations;
        res.hull_used = QualityHull::Incremental;
        return res;
      }
      return r;
    }
    proven_zero = false;  // the Qhull path below proves everything again
    // Qhull starts from the points refined so far: the interval is then nearly closed already.
    for (const Vec6& q : refined)
      if (std::none_of(pts.begin(), pts.end(), [&](const Vec6& x) { return x == q; })) pts.push_back(q);
  }
  if (!full_checked) {
    full = makeFullDimensional(c, m, &pts, scale, visit);
    if (proven_zero) return finish_zero();
  }

  detail::QhullHull6 hull(static_cast<int>(pts.size()) + opt.max_iterations + 64);
  bool built = full && hull.build(pts);
  if (!built && full) {
    // A thin but full-dimensional set can still trip Qhull: widen it with seeded extra supports.
    SplitMix64 rng(12345);
    for (int k = 0; k < 24; ++k) {
      Wrench u;
      for (int j = 0; j < 6; ++j) u[j] = rng.normal();
      Wrench p;
      const double h = gwsSupport(c, m, u, &p);
      visit(u, h);
      if (h > zero) pts.push_back(p);
    }
    if (proven_zero) return finish_zero();
    built = hull.build(pts);
  }
  res.hull_used = QualityHull::Qhull;
  if (!built) {
    // No 6-D inner polytope: 0 is always a valid lower bound.
    res.lower = 0.0;
    res.value = 0.0;
    res.upper = std::isfinite(upper) ? std::max(0.0, upper) : 0.0;
    res.force_closure = false;
    res.weakest_direction = upper_dir;
    return res;
  }

  int it = 0;
  Wrench u;
  double ratio = 0.0;
  for (; it < opt.max_iterations; ++it) {
    if (!hull.weakestFacet(hT, &u, &ratio)) break;
    Wrench p;
    const double h = gwsSupport(c, m, u, &p);
    visit(u, h);
    if (proven_zero) break;
    const double lower_fast = std::max(0.0, ratio);
    if (lower_fast > 0.0 && upper - lower_fast <= opt.tolerance * upper) break;
    if (upper < opt.stop_below) break;
    if (hull.numFacets() >= opt.max_facets) break;
    if (!hull.add(p)) {
      // Not outside within Qhull's precision (the facet is as tight as Qhull can resolve), or
      // Qhull refused it (e.g. QH6271 on a near-duplicate): keep / rebuild the last good
      // polytope and stop there; its bound is still certified.
      if (!hull.valid()) hull.build(pts);
      break;
    }
    pts.push_back(p);
  }
  res.iterations = it;
  if (proven_zero) {
    res.iterations = it + 1;
    return finish_zero();
  }
  if (!hull.valid()) {
    res.lower = 0.0;
    res.value = 0.0;
    res.upper = std::max(0.0, upper);
    res.weakest_direction = upper_dir;
    return res;
  }
  Wrench w = Wrench::Zero();
  double max_norm = 0.0;
  for (const Vec6& p : pts) max_norm = std::max(max_norm, p.norm());
  double lower = hull.certifiedMinRatio(hT, &w, vertexErrorOf(c, m, max_norm));
  lower = std::max(0.0, std::min(lower, upper));
  res.lower = lower;
  res.upper = std::max(0.0, upper);
  res.value = lower;
  res.force_closure = lower > 0.0;
  res.weakest_direction = w;
  return res;
}

}  // namespace detail

const char* measureName(Measure m) { return m == Measure::Q1 ? "q1" : "q2"; }

Measure parseMeasure(const std::string& name) {
  std::string s = name;
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (s == "q1") return Measure::Q1;
  if (s == "q2") return Measure::Q2;
  throw InputError("unknown measure '" + name + "' (expected q1 or q2)");
}

void QualityOptions::validate() const {
  if (!(tolerance > 0.0 && tolerance < 1.0)) {
    std::ostringstream os;
    os << "tolerance must be in (0, 1), found " << tolerance;
    throw InputError(os.str());
  }
  if (max_facets < 1) throw InputError("max_facets must be >= 1, found " + std::to_string(max_facets));
  // The cap keeps the Qhull path's point buffer (points + max_iterations) well inside an int.
  if (max_iterations < 0 || max_iterations > 1000000)
    throw InputError("max_iterations must be in 0..1000000, found " + std::to_string(max_iterations));
  if (!(zero_tolerance >= 0.0 && zero_tolerance < 1e-3)) {
    std::ostringstream os;
    os << "zero_tolerance must be in [0, 1e-3), found " << zero_tolerance;
    throw InputError(os.str());
  }
  if (!(stop_below >= 0.0 && std::isfinite(stop_below))) {
    std::ostringstream os;
    os << "stop_below must be finite and >= 0, found " << stop_below;
    throw InputError(os.str());
  }
}

std::string QualityResult::summary() const {
  std::ostringstream os;
  os.precision(6);
  os << (force_closure ? "force-closure" : "not force-closure") << ": value " << value << " in [" << lower << ", "
     << upper << "] after " << iterations << " iterations";
  return os.str();
}

Eigen::Matrix<double, 6, 3> contactWrenchMap(const Grasp& grasp, int i) {
  RAYGRASP_CHECK(i >= 0 && i < static_cast<int>(grasp.contacts.size()), "contact index out of range");
  Grasp one = grasp;
  one.contacts = {grasp.contacts[i]};
  return detail::makeCones(one).G[0];
}

double wrenchSupport(const Grasp& grasp, Measure measure, const Wrench& u, Wrench* point) {
  return detail::gwsSupport(detail::makeCones(grasp), measure, u, point);
}

QualityResult evaluateQuality(const Grasp& grasp_in, Measure measure, const QualityOptions& options) {
  options.validate();
  const Grasp grasp = validatedGrasp(grasp_in);
  const detail::ConeSet cones = detail::makeCones(grasp);
  if (cones.size() == 2 && !cones.soft) {
    // Point contacts cannot resist torque about the line through both: certificate direction
    // u = [-lambda d x (p1 - c) ; d] has v_i = 0 for both contacts, so h(u) = 0.
    QualityResult res;
    res.hull_used = options.hull;
    Eigen::Vector3d d = grasp.contacts[1].position - grasp.contacts[0].position;
    if (d.norm() < 1e-300) d = grasp.contacts[0].normal;
    d.normalize();
    Wrench u;
    u.head<3>() = -grasp.torque_scale * d.cross(grasp.contacts[0].position - grasp.torque_origin);
    u.tail<3>() = d;
    u.normalize();
    res.upper = std::max(0.0, detail::gwsSupport(cones, measure, u, nullptr));
    res.weakest_direction = u;
    return res;
  }
  return detail::refine(cones, measure, nullptr, /*is_ball=*/true, options);
}

}  // namespace raygrasp

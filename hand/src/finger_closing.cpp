// Closing fingers along their joint paths onto an object, and the approach distance of a posed
// hand (see finger_closing.hpp).
#include "raygrasp/hand/finger_closing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "hand_impl.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/kinematics.hpp"

namespace raygrasp {

void FingerClosingOptions::validate() const {
  if (!(contact_tolerance_m > 0.0) || !std::isfinite(contact_tolerance_m))
    throw InputError("FingerClosingOptions: contact_tolerance_m must be > 0");
  if (max_steps < 1) throw InputError("FingerClosingOptions: max_steps must be >= 1");
  if (bisection_steps < 0 || bisection_steps > 60)
    throw InputError("FingerClosingOptions: bisection_steps must be 0..60");
}

Eigen::VectorXd closingPath(const HandModel& hand, int finger, const Eigen::VectorXd& q_preshape, double t) {
  const Eigen::VectorXd close = hand.closingJoints(finger);
  if (q_preshape.size() != close.size())
    throw InputError("closingPath: finger '" + hand.fingerName(finger) + "' has " + std::to_string(close.size()) +
                     " joint coordinates, found " + std::to_string(q_preshape.size()));
  Eigen::VectorXd q = q_preshape;
  for (Eigen::Index d = 0; d < q.size(); ++d)
    if (std::isfinite(close[d])) q[d] = q_preshape[d] + t * (close[d] - q_preshape[d]);
  return q;
}

namespace {

// An upper bound on the pad centre's speed |dc/dt| along the closing path: each joint's rate
// times the largest distance from its axis to the pad (the chain's offsets beyond it, plus the
// prismatic travel beyond it).
double padSpeedBound(const HandModel::Impl& m, int finger, const Eigen::VectorXd& dq) {
  const HandFinger& f = m.fingers[finger];
  double v = 0.0;
  for (std::size_t k = 0; k < f.chain.size(); ++k) {
    const HandJoint& J = m.joints[f.chain[k]];
    if (J.type == HandJoint::Type::Fixed || J.dof < 0) continue;
    const double rate = std::abs(J.ratio * dq[J.dof]);
    if (rate == 0.0) continue;
    if (J.type == HandJoint::Type::Prismatic) {
      v += rate;
      continue;
    }
    double reach = 0.0;
    for (std::size_t l = k + 1; l < f.chain.size(); ++l) {
      const HandJoint& L = m.joints[f.chain[l]];
      reach += L.X_PJ.translation().norm();
      if (L.type == HandJoint::Type::Prismatic)
        reach += std::max(std::abs(L.lower), std::abs(L.upper)) * std::abs(L.ratio);
    }
    v += rate * reach;
  }
  return v;
}

struct Clearance {
  double value = std::numeric_limits<double>::infinity();
  bool support = false;  // the plane is the nearest obstacle
  ClosestPoint closest;
  bool has_closest = false;
};

}  // namespace

namespace {
// Grid points at most `spacing_m` apart on the face of a box (size, centred at its frame's
// origin) whose outward normal is sign * axis `ax`; f(point) in the box frame.
template <class F>
void boxFaceGrid(const Eigen::Vector3d& size, int ax, double sign, double spacing_m, F&& f) {
  const Eigen::Vector3d half = 0.5 * size;
  const int u = (ax + 1) % 3, v = (ax + 2) % 3;
  const int nu = std::max(1, static_cast<int>(std::ceil(size[u] / spacing_m)));
  const int nv = std::max(1, static_cast<int>(std::ceil(size[v] / spacing_m)));
  for (int i = 0; i <= nu; ++i)
    for (int j = 0; j <= nv; ++j) {
      Eigen::Vector3d p;
      p[ax] = sign * half[ax];
      p[u] = -half[u] + size[u] * i / nu;
      p[v] = -half[v] + size[v] * j / nv;
      f(p);
    }
}

// The object point nearest the segment a..b (a capsule's axis): sampled at <= step, then a
// golden-section refinement about the best sample. Returns false if none is within max_d.
bool nearestToSegment(const RayCaster& object, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double step,
                      double max_d, ClosestPoint* best, Eigen::Vector3d* axis_point) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  bool found = false;
  double s_best = 0.0;
  auto at = [&](double s, ClosestPoint* cp) { return object.closestPoint(a + s * (b - a), cp, max_d); };
  for (int i = 0; i <= n; ++i) {
    ClosestPoint cp;
    const double s = static_cast<double>(i) / n;
    if (at(s, &cp) && (!found || cp.distance < best->distance)) {
      *best = cp;
      s_best = s;
      found = true;
    }
  }
  if (!found) return false;
  // The distance along the axis is unimodal near a convex patch; refine within a sample step.
  double lo = std::max(0.0, s_best - 1.0 / n), hi = std::min(1.0, s_best + 1.0 / n);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 16; ++it) {
    const double m1 = hi - g * (hi - lo), m2 = lo + g * (hi - lo);
    ClosestPoint c1, c2;
    const double d1 = at(m1, &c1) ? c1.distance : max_d, d2 = at(m2, &c2) ? c2.distance : max_d;
    if (d1 < best->distance) {
      *best = c1;
      s_best = m1;
    }
    if (d2 < best->distance) {
      *best = c2;
      s_best = m2;
    }
    if (d1 < d2)
      hi = m2;
    else
      lo = m1;
  }
  *axis_point = a + s_best * (b - a);
  return true;
}

Eigen::Vector3d triangleNormal(const TriangleMesh& mesh, int t) {
  const Eigen::Vector3i& tri = mesh.triangles[t];
  const Eigen::Vector3d n =
      (mesh.vertices[tri[1]] - mesh.vertices[tri[0]]).cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]);
  return n.norm() > 0.0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
}

}  // namespace

bool nearestPartContact(const HandModel& hand, const HandPose& pose, int finger, const std::string& link,
                        const RayCaster& object, double max_gap_m, PartContact* out) {
  bool found = false;
  auto offer = [&](const ClosestPoint& cp, double gap, const Eigen::Vector3d& n, const std::string& name) {
    if (gap > max_gap_m || (found && gap >= out->gap_m)) return;
    found = true;
    out->p_W = cp.point;
    out->n_W = n;
    out->triangle = cp.triangle;
    out->gap_m = gap;
    out->link = name;
  };
  for (const HandShape& s : posedHandShapes(hand, pose)) {
    if (s.finger != finger || s.pad || (!link.empty() && s.link != link)) continue;
    const Eigen::Vector3d o = s.X_WS.translation();
    switch (s.type) {
      case HandShape::Type::Sphere: {
        ClosestPoint cp;
        const double rad = s.size.x();
        if (object.closestPoint(o, &cp, rad + max_gap_m) && cp.distance > 1e-12)
          offer(cp, cp.distance - rad, (o - cp.point) / cp.distance, s.link);
        break;
      }
      case HandShape::Type::Cylinder: {
        const double rad = s.size.x();
        const Eigen::Vector3d half = 0.5 * s.size.y() * s.X_WS.linear().col(2);
        ClosestPoint cp;
        Eigen::Vector3d axis;
        if (nearestToSegment(object, o - half, o + half, 0.25 * rad, rad + max_gap_m, &cp, &axis) &&
            cp.distance > 1e-12)
          offer(cp, cp.distance - rad, (axis - cp.point) / cp.distance, s.link);
        break;
      }
      case HandShape::Type::Box:
      case HandShape::Type::Mesh: {
        std::vector<Eigen::Vector3d> pts;
        if (s.type == HandShape::Type::Mesh) {
          for (const auto& v : s.mesh->vertices) pts.push_back(s.X_WS * v);
        } else {
          for (int ax = 0; ax < 3; ++ax)
            for (double sign : {-1.0, 1.0})
              boxFaceGrid(s.size, ax, sign, 2e-3, [&](const Eigen::Vector3d& p) { pts.push_back(s.X_WS * p); });
        }
        for (const Eigen::Vector3d& x : pts) {
          ClosestPoint cp;
          if (object.closestPoint(x, &cp, max_gap_m))
            offer(cp, cp.distance, triangleNormal(object.mesh(), cp.triangle), s.link);
        }
        break;
      }
    }
  }
  return found;
}

FingerClosing closeFinger(const HandModel& hand, int finger, const Eigen::Isometry3d& X_WH,
                          const Eigen::VectorXd& q_preshape, const ClosingScene& scene,
                          const FingerClosingOptions& options) {
  options.validate();
  if (scene.object == nullptr) throw InputError("closeFinger: the scene has no object");
  const HandModel::Impl& m = hand.impl();
  const Eigen::VectorXd close = hand.closingJoints(finger);  // checks the index
  if (q_preshape.size() != close.size() || !q_preshape.allFinite())
    throw InputError("closeFinger: finger '" + hand.fingerName(finger) + "' needs " + std::to_string(close.size()) +
                     " finite joint coordinates, found " + std::to_string(q_preshape.size()));
  const double r = m.pad_radius_m;
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(close.size());
  for (Eigen::Index d = 0; d < dq.size(); ++d)
    if (std::isfinite(close[d])) dq[d] = close[d] - q_preshape[d];
  const double V = padSpeedBound(m, finger, dq);
  // Beyond this, nothing the pad could reach on its path is near.
  const double horizon = V + r + 0.01;

  FingerClosing out;
  auto clearance = [&](double t, double reach) {
    const Eigen::VectorXd q = closingPath(hand, finger, q_preshape, t);
    const Eigen::Vector3d c = X_WH * fingerTipPose_H(m, finger, q).translation();
    Clearance cl;
    ++out.queries;
    if (scene.object->closestPoint(c, &cl.closest, reach)) {
      cl.has_closest = true;
      cl.value = cl.closest.distance - r;
    }
    if (scene.has_support) {
      const double ds = scene.support_W.signedDistance(c) - r;
      if (ds < cl.value) {
        cl.value = ds;
        cl.support = true;
      }
    }
    return cl;
  };
  const double tol = options.contact_tolerance_m;

  double t = 0.0;
  Clearance cl = clearance(0.0, horizon);
  bool stopped = cl.value <= tol;
  if (!stopped && V > 0.0) {
    for (int step = 0; step < options.max_steps && t < 1.0; ++step) {
      const double dt = std::max(cl.value, 0.25 * r) / V;
      const double t_next = std::min(1.0, t + dt);
      // The pad moves at most V dt, so the object is within d(t) + V dt of it at t_next: a query
      // that far (and a pad radius more, for rounding) finds what one to the horizon finds.
      const Clearance next =
          clearance(t_next, cl.has_closest ? std::min(horizon, cl.closest.distance + V * (t_next - t) + r) : horizon);
      if (next.value > tol) {
        t = t_next;
        cl = next;
        continue;
      }
      // The pad touches between t (clear) and t_next: narrow the bracket to the last clear
      // parameter, until the pad's step between lo and hi is below 1 % of the tolerance (it moves
      // at most V (hi - lo)): a finer stop moves the contact by less than a micrometre.
      double lo = t, hi = t_next;
      Clearance at_lo = cl, at_hi = next;
      const double width = 0.01 * tol / V;
      // The probe: where the clearance, interpolated linearly between lo and hi, reaches the
      // tolerance (false position; near a touch the clearance is close to linear in t), moved by
      // 0.4 of the final width towards the end the last probe did not move, so that a good estimate
      // closes the bracket from both sides in two probes (bisection needs about 12 to narrow a
      // pad-radius step). A probe that did not halve the bracket is followed by a
      // bisection, so the bracket at least halves every second probe (a safeguarded false
      // position, as in Brent's method). The stop is the same to the bracket's width.
      bool bisect = false;
      int side = -1;
      for (int b = 0; b < 2 * options.bisection_steps && hi - lo > width; ++b) {
        double mid = 0.5 * (lo + hi);
        const double span = at_lo.value - at_hi.value;
        if (!bisect && std::isfinite(at_lo.value) && span > 0.0) {
          const double guess = lo + (at_lo.value - tol) / span * (hi - lo) + side * 0.4 * width;
          mid = std::clamp(guess, lo + 0.1 * width, hi - 0.1 * width);
        }
        const double before = hi - lo;
        // Likewise from hi: within d(hi) + V (hi - mid), far fewer triangles once the bracket
        // is small.
        const double reach =
            at_hi.has_closest ? std::min(horizon, at_hi.closest.distance + V * (hi - mid) + r) : horizon;
        const Clearance c = clearance(mid, reach);
        if (c.value > tol) {
          lo = mid;
          at_lo = c;
          side = 1;
        } else {
          hi = mid;
          at_hi = c;
          side = -1;
        }
        bisect = !bisect && hi - lo > 0.5 * before;
      }
      // The obstacle touching at hi stopped the pad; the contact is the closest point at lo.
      t = lo;
      cl = at_lo;
      cl.support = at_hi.support;
      if (!cl.has_closest && at_hi.has_closest) {
        cl.closest = at_hi.closest;
        cl.has_closest = true;
      }
      stopped = true;
      break;
    }
  }
  out.t = stopped ? t : 1.0;
  out.q = closingPath(hand, finger, q_preshape, out.t);
  if (stopped && (cl.support || !cl.has_closest)) {
    out.stop = FingerStop::Support;
    return out;
  }
  if (stopped) {
    // The contact: the closest point, normal from it to the pad centre.
    const Eigen::Vector3d c = X_WH * fingertipFK(hand, finger, out.q).p_H;
    out.stop = FingerStop::Contact;
    out.p_W = cl.closest.point;
    out.triangle = cl.closest.triangle;
    const Eigen::Vector3d to_pad = c - cl.closest.point;
    out.n_W = to_pad.norm() > 1e-12 ? Eigen::Vector3d(to_pad.normalized()) : Eigen::Vector3d::UnitZ();
  } else {
    out.stop = FingerStop::Open;
  }
  if (scene.world != nullptr) {
    HandPose pose;
    pose.reachable = true;
    pose.X_WH = X_WH;
    for (int f = 0; f < hand.numFingers(); ++f) pose.joint_angles.push_back(hand.nominalJoints(f));
    pose.joint_angles[finger] = out.q;
    // With link contacts the links are swept: tested at steps that move no point of the finger
    // more than kLinkStep_m (padSpeedBound bounds every point's speed), so a link cannot pass
    // through a body of that size and out again unseen; the first colliding step ends the walk.
    constexpr double kLinkStep_m = 4e-3;
    double lo = 0.0, hi = out.t;
    CollisionResult hit;
    if (options.link_contacts && V > 0.0) {
      const double dt = kLinkStep_m / V;
      for (double s = std::min(dt, out.t);; s = std::min(s + dt, out.t)) {
        pose.joint_angles[finger] = closingPath(hand, finger, q_preshape, s);
        hit = scene.world->checkFinger(hand, pose, finger);
        if (hit.collision) {
          hi = s;
          break;
        }
        lo = s;
        if (s >= out.t) break;
      }
    } else {
      hit = scene.world->checkFinger(hand, pose, finger);
    }
    if (hit.collision) {
      // A link hits first: find where (collision-free at lo, colliding at hi) and stop there.
      // With link contacts the stop is bisected finer (to 1/4096 of the path), as it is then a
      // contact.
      const int halvings =
          options.link_contacts ? std::max(0, static_cast<int>(std::ceil(std::log2((hi - lo) * 4096.0)))) : 8;
      for (int b = 0; b < halvings; ++b) {
        const double mid = 0.5 * (lo + hi);
        pose.joint_angles[finger] = closingPath(hand, finger, q_preshape, mid);
        const CollisionResult at_mid = scene.world->checkFinger(hand, pose, finger);
        if (at_mid.collision) {
          hi = mid;
          hit = at_mid;
        } else {
          lo = mid;
        }
      }
      out.stop = FingerStop::Link;
      out.t = lo;
      out.q = closingPath(hand, finger, q_preshape, lo);
      out.triangle = -1;
      const std::string suffix = " vs object";
      const std::string& pair = hit.first_pair;
      if (options.link_contacts && pair.size() > suffix.size() &&
          pair.compare(pair.size() - suffix.size(), suffix.size(), suffix) == 0) {
        // The link that stopped it touches the object where it is nearest (the gap is the
        // bisection's last step, well under a millimetre).
        pose.joint_angles[finger] = out.q;
        PartContact pc;
        if (nearestPartContact(hand, pose, finger, pair.substr(0, pair.size() - suffix.size()), *scene.object, 2e-3,
                               &pc)) {
          out.link = pc.link;
          out.p_W = pc.p_W;
          out.n_W = pc.n_W;
          out.triangle = pc.triangle;
        }
      }
    }
  }
  return out;
}

namespace {

// Where segments x + t a, t in [0, t_max], enter a box (slab test; the box is grown by a
// micrometre so that a ray grazing a face is still cast, and a hit is never before its segment's
// entry, whatever the rounding of the reciprocals taken once for all the segments along a); +inf
// where one misses it.
struct BoxEntry {
  Eigen::Vector3d b0, b1, inv;
  bool parallel[3];
  BoxEntry(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& a) {
    b0 = box.min().array() - 1e-6;
    b1 = box.max().array() + 1e-6;
    for (int d = 0; d < 3; ++d) {
      parallel[d] = std::abs(a[d]) < 1e-300;
      inv[d] = parallel[d] ? 0.0 : 1.0 / a[d];
    }
  }
  double operator()(const Eigen::Vector3d& x, double t_max) const {
    const double miss = std::numeric_limits<double>::infinity();
    double lo = 0.0, hi = t_max;
    for (int d = 0; d < 3; ++d) {
      if (parallel[d]) {
        if (x[d] < b0[d] || x[d] > b1[d]) return miss;
        continue;
      }
      double t0 = (b0[d] - x[d]) * inv[d], t1 = (b1[d] - x[d]) * inv[d];
      if (t0 > t1) std::swap(t0, t1);
      lo = std::max(lo, t0);
      hi = std::min(hi, t1);
      if (lo > hi) return miss;
    }
    return lo;
  }
};

// The sphere's front points' cos and sin: two polar angles (~52 and ~86 deg off the front), six
// azimuths each (k pi / 3, the outer ring turned by pi / 6), and a cylinder's side, computed once.
struct FrontTrig {
  double cos_polar[2], sin_polar[2], cos_az[2][6], sin_az[2][6];
  double cos_around[8], sin_around[8];  // a cylinder's 8 points around
  FrontTrig() {
    for (int k = 0; k < 8; ++k) {
      cos_around[k] = std::cos(2.0 * M_PI * k / 8);
      sin_around[k] = std::sin(2.0 * M_PI * k / 8);
    }
    const double polar[2] = {0.9, 1.5};
    for (int r = 0; r < 2; ++r) {
      cos_polar[r] = std::cos(polar[r]);
      sin_polar[r] = std::sin(polar[r]);
      for (int k = 0; k < 6; ++k) {
        const double az = k * M_PI / 3.0 + (r == 1 ? M_PI / 6.0 : 0.0);
        cos_az[r][k] = std::cos(az);
        sin_az[r][k] = std::sin(az);
      }
    }
  }
};
const FrontTrig& frontTrig() {
  static const FrontTrig trig;
  return trig;
}

// Points on the front (facing a) of a posed primitive, spaced <= h.
void frontPoints(const HandShape& s, const Eigen::Vector3d& a, double h, std::vector<Eigen::Vector3d>* out) {
  const Eigen::Matrix3d R = s.X_WS.linear();
  const Eigen::Vector3d o = s.X_WS.translation();
  const Eigen::Vector3d a_S = R.transpose() * a;
  auto add = [&](const Eigen::Vector3d& p_S) { out->push_back(o + R * p_S); };
  auto steps = [h](double len) { return std::max(1, static_cast<int>(std::ceil(len / h))); };
  switch (s.type) {
    case HandShape::Type::Sphere: {
      const double rad = s.size.x();
      add(rad * a_S);
      const Eigen::Vector3d e1 = a_S.unitOrthogonal(), e2 = a_S.cross(e1);
      const FrontTrig& trig = frontTrig();
      for (int r = 0; r < 2; ++r)
        for (int k = 0; k < 6; ++k)
          add(rad * (trig.cos_polar[r] * a_S + trig.sin_polar[r] * (trig.cos_az[r][k] * e1 + trig.sin_az[r][k] * e2)));
      break;
    }
    case HandShape::Type::Mesh: {
      // The triangles facing a: their corners and points of a barycentric grid at most h apart
      // (a URDF link given as a mesh sweeps its front like a primitive does).
      for (const auto& t : s.mesh->triangles) {
        const Eigen::Vector3d& p0 = s.mesh->vertices[t[0]];
        const Eigen::Vector3d& p1 = s.mesh->vertices[t[1]];
        const Eigen::Vector3d& p2 = s.mesh->vertices[t[2]];
        if ((p1 - p0).cross(p2 - p0).dot(a_S) <= 0.0) continue;
        const double longest = std::max({(p1 - p0).norm(), (p2 - p1).norm(), (p0 - p2).norm()});
        const int n = steps(longest);
        for (int u = 0; u <= n; ++u)
          for (int v = 0; u + v <= n; ++v) add(p0 + (p1 - p0) * (double(u) / n) + (p2 - p0) * (double(v) / n));
      }
      break;
    }
    case HandShape::Type::Box: {
      for (int ax = 0; ax < 3; ++ax) {
        if (std::abs(a_S[ax]) < 1e-6) continue;
        boxFaceGrid(s.size, ax, a_S[ax] > 0.0 ? 1.0 : -1.0, h, add);
      }
      break;
    }
    case HandShape::Type::Cylinder: {
      const double rad = s.size.x(), len = s.size.y();
      const int ns = steps(len);
      constexpr int kAround = 8;
      const FrontTrig& trig = frontTrig();
      for (int i = 0; i <= ns; ++i) {
        const double z = -0.5 * len + len * i / ns;
        for (int k = 0; k < kAround; ++k) {
          const Eigen::Vector3d radial(trig.cos_around[k], trig.sin_around[k], 0.0);
          if (radial.dot(a_S) < -1e-6 && i != 0 && i != ns) continue;  // the back of the side
          add(Eigen::Vector3d(rad * radial.x(), rad * radial.y(), z));
        }
      }
      if (std::abs(a_S.z()) > 1e-6) {
        // The cap facing a: its centre, and for a fine spacing (h <= 5 mm, the power grasp's
        // palm touch) rings spaced <= h over a wide palm's flat front; coarser, its centre and
        // rim (the exact FCL test of the placed hand follows).
        const double z = a_S.z() > 0.0 ? 0.5 * len : -0.5 * len;
        add(Eigen::Vector3d(0.0, 0.0, z));
        for (int ring = 1; ring * h < rad && h <= 5e-3; ++ring) {
          const double rho = ring * h;
          const int around = std::max(6, static_cast<int>(std::ceil(2.0 * M_PI * rho / h)));
          for (int k = 0; k < around; ++k) {
            const double az = 2.0 * M_PI * k / around;
            add(Eigen::Vector3d(rho * std::cos(az), rho * std::sin(az), z));
          }
        }
      }
      break;
    }
  }
}

}  // namespace

namespace {

void checkApproach(const ClosingScene& scene, const Eigen::Vector3d& a_W) {
  if (scene.object == nullptr) throw InputError("approachDistance: the scene has no object");
  if (!a_W.allFinite() || std::abs(a_W.norm() - 1.0) > 1e-6)
    throw InputError("approachDistance: a_W must be a unit vector");
}

// The nearest hit along a_W of rays from pts (approachDistance); part_of(i) names point i's part.
template <typename PartOf>
double nearestAlong(const std::vector<Eigen::Vector3d>& pts, const PartOf& part_of, const Eigen::Vector3d& a_W,
                    const ClosingScene& scene, double max_m, int* rays, double* object_m, ApproachHit* first) {
  const double inf = std::numeric_limits<double>::infinity();
  double plane_best = inf, object_best = inf;
  const bool plane = scene.has_support && scene.support_W.normal.dot(a_W) < -1e-12;
  // The rays are cast in the order their segments enter the object's box (their index on a
  // tie): a ray entering it beyond the nearest hit so far cannot meet the object nearer, so
  // the rest are not cast. The result is that of casting every ray: the nearest hit, and among
  // equally near ones the lowest point's (each ray reaches to just past the nearest hit so far).
  std::vector<std::pair<double, int>> order;
  order.reserve(pts.size());
  const bool boxed = !scene.object_box.isEmpty();
  const BoxEntry box_entry(
      boxed ? scene.object_box : Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()), a_W);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d& x = pts[i];
    if (plane) {
      const double t = scene.support_W.signedDistance(x) / -scene.support_W.normal.dot(a_W);
      plane_best = std::min(plane_best, std::max(0.0, t));
    }
    const double entry = boxed ? box_entry(x, max_m) : 0.0;
    if (entry < inf) order.emplace_back(entry, static_cast<int>(i));
  }
  std::sort(order.begin(), order.end());
  int best_i = -1;
  for (const auto& [entry, i] : order) {
    const double reach = object_best < max_m ? std::nextafter(object_best, inf) : max_m;
    if (entry > reach) break;
    const Eigen::Vector3d& x = pts[i];
    RayHit h;
    if (rays != nullptr) ++*rays;
    if (scene.object->firstHit(x, a_W, &h, 0.0, reach) && (h.t < object_best || (h.t == object_best && i < best_i))) {
      object_best = h.t;
      best_i = i;
      if (first != nullptr) {
        first->p_W = h.point;
        first->n_W = h.normal;
        first->triangle = h.triangle;
        part_of(i, first);
      }
    }
  }
  if (object_m != nullptr) *object_m = object_best <= max_m ? object_best : inf;
  const double best = std::min(plane_best, object_best);
  return best <= max_m ? best : inf;
}

}  // namespace

double approachDistance(const HandModel& hand, const Eigen::Isometry3d& X_WH,
                        const std::vector<Eigen::VectorXd>& joint_angles, const Eigen::Vector3d& a_W,
                        const ClosingScene& scene, double max_m, double spacing_m, int* rays, double* object_m,
                        ApproachHit* first, bool palm_only) {
  checkApproach(scene, a_W);
  if (!(spacing_m > 0.0)) throw InputError("approachDistance: spacing_m must be > 0");
  HandPose pose;
  pose.reachable = true;
  pose.X_WH = X_WH;
  pose.joint_angles = joint_angles;
  std::vector<Eigen::Vector3d> pts;
  std::vector<const HandShape*> part;  // the shape each point lies on
  const std::vector<HandShape> shapes = posedHandShapes(hand, pose);
  pts.reserve(64 * shapes.size());
  part.reserve(64 * shapes.size());
  for (const HandShape& s : shapes) {
    if (palm_only && s.finger >= 0) continue;
    frontPoints(s, a_W, spacing_m, &pts);
    part.resize(pts.size(), &s);
  }
  return nearestAlong(
      pts,
      [&part](int i, ApproachHit* h) {
        h->finger = part[i]->finger;
        h->pad = part[i]->pad;
        h->link = part[i]->link;
      },
      a_W, scene, max_m, rays, object_m, first);
}

ApproachFront approachFront(const HandModel& hand, const std::vector<Eigen::VectorXd>& joint_angles,
                            const Eigen::Vector3d& a_H, double spacing_m, bool palm_only) {
  if (!a_H.allFinite() || std::abs(a_H.norm() - 1.0) > 1e-6)
    throw InputError("approachFront: a_H must be a unit vector");
  if (!(spacing_m > 0.0)) throw InputError("approachFront: spacing_m must be > 0");
  HandPose pose;
  pose.reachable = true;
  pose.joint_angles = joint_angles;
  ApproachFront front;
  front.a_H = a_H;
  for (const HandShape& s : posedHandShapes(hand, pose)) {
    if (palm_only && s.finger >= 0) continue;
    frontPoints(s, a_H, spacing_m, &front.p_H);
    ApproachHit name;
    name.finger = s.finger;
    name.pad = s.pad;
    name.link = s.link;
    front.parts.push_back(name);
    front.part.resize(front.p_H.size(), static_cast<int>(front.parts.size()) - 1);
  }
  return front;
}

double approachDistance(const ApproachFront& front, const Eigen::Isometry3d& X_WH, const Eigen::Vector3d& a_W,
                        const ClosingScene& scene, double max_m, int* rays, double* object_m, ApproachHit* first) {
  checkApproach(scene, a_W);
  // The front's points face a_H: along any other direction they would miss the parts' leading
  // side (a tilted hand's travel measured from the points of its untilted front).
  if ((X_WH.linear() * front.a_H - a_W).norm() > 1e-6)
    throw InputError("approachDistance: a_W must be X_WH's rotation of the front's approach axis");
  std::vector<Eigen::Vector3d> pts(front.p_H.size());
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i] = X_WH * front.p_H[i];
  return nearestAlong(
      pts,
      [&front](int i, ApproachHit* h) {
        const ApproachHit& name = front.parts[front.part[i]];
        h->finger = name.finger;
        h->pad = name.pad;
        h->link = name.link;
      },
      a_W, scene, max_m, rays, object_m, first);
}

}  // namespace raygrasp

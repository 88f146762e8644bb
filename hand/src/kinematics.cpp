// Forward kinematics, Jacobians, fingertip IK and the posed hand's primitives.
#include "raygrasp/hand/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "hand_impl.hpp"
#include "lsq_solver.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/geometry/random.hpp"

namespace raygrasp {

Eigen::Isometry3d jointMotion(const HandJoint& j, double v) {
  Eigen::Isometry3d M = Eigen::Isometry3d::Identity();
  if (j.type == HandJoint::Type::Revolute) M.linear() = Eigen::AngleAxisd(v, j.axis).toRotationMatrix();
  if (j.type == HandJoint::Type::Prismatic) M.translation() = v * j.axis;
  return M;
}

namespace {
double jointValue(const HandJoint& J, const Eigen::Ref<const Eigen::VectorXd>& q) {
  if (J.type == HandJoint::Type::Fixed) return 0.0;
  if (J.dof < 0) return J.rest;
  return J.ratio * q[J.dof] + J.offset;
}

const HandFinger& checkedFinger(const HandModel::Impl& m, int finger, const Eigen::VectorXd* q) {
  if (finger < 0 || finger >= static_cast<int>(m.fingers.size()))
    throw InputError("hand '" + m.name + "': finger index " + std::to_string(finger) + " out of range [0, " +
                     std::to_string(m.fingers.size()) + ")");
  const HandFinger& f = m.fingers[finger];
  if (q && q->size() != static_cast<Eigen::Index>(f.dof_joints.size()))
    throw InputError("hand '" + m.name + "', finger '" + f.name + "': expected " + std::to_string(f.dof_joints.size()) +
                     " joint coordinates, found " + std::to_string(q->size()));
  return f;
}
}  // namespace

std::vector<double> allJointValues(const HandModel::Impl& m, const std::vector<Eigen::VectorXd>& q) {
  if (!q.empty() && q.size() != m.fingers.size())
    throw InputError("hand '" + m.name + "': expected joint angles for " + std::to_string(m.fingers.size()) +
                     " fingers, found " + std::to_string(q.size()));
  std::vector<double> values(m.joints.size(), 0.0);
  for (std::size_t j = 0; j < m.joints.size(); ++j) {
    const HandJoint& J = m.joints[j];
    if (J.finger < 0 || J.dof < 0) {
      values[j] = J.type == HandJoint::Type::Fixed ? 0.0 : J.rest;
      continue;
    }
    const Eigen::VectorXd& qf = q.empty() ? m.fingers[J.finger].nominal : q[J.finger];
    checkedFinger(m, J.finger, &qf);
    values[j] = jointValue(J, qf);
  }
  for (std::size_t j = 0; j < m.joints.size(); ++j)
    if (m.joints[j].follows >= 0) values[j] = m.joints[j].ratio * values[m.joints[j].follows] + m.joints[j].offset;
  return values;
}

std::vector<Eigen::Isometry3d> allLinkPoses_H(const HandModel::Impl& m, const std::vector<double>& values) {
  // Links are stored parents first: accumulate root-relative poses, then express them in H.
  std::vector<Eigen::Isometry3d> X_R(m.links.size(), Eigen::Isometry3d::Identity());
  for (std::size_t l = 0; l < m.links.size(); ++l) {
    const int j = m.links[l].parent_joint;
    if (j < 0) continue;
    const HandJoint& J = m.joints[j];
    X_R[l] = X_R[J.parent_link] * J.X_PJ * jointMotion(J, values[j]);
  }
  const Eigen::Isometry3d X_HR = X_R[m.palm_link].inverse();
  for (auto& X : X_R) X = X_HR * X;
  return X_R;
}

Eigen::Isometry3d fingerTipPose_H(const HandModel::Impl& m, int finger, const Eigen::Ref<const Eigen::VectorXd>& q,
                                  Eigen::Matrix<double, 3, Eigen::Dynamic>* J_p,
                                  Eigen::Matrix<double, 3, Eigen::Dynamic>* J_n) {
  const HandFinger& f = m.fingers[finger];
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  // Axis and origin (in H) of each movable chain joint, for the Jacobian.
  Eigen::Vector3d axes[32], origins[32];
  int movable[32];
  int n_mov = 0;
  for (int j : f.chain) {
    const HandJoint& J = m.joints[j];
    X = X * J.X_PJ;
    if (J.type != HandJoint::Type::Fixed && J.dof >= 0 && n_mov < 32) {
      axes[n_mov] = X.linear() * J.axis;
      origins[n_mov] = X.translation();
      movable[n_mov++] = j;
    }
    X = X * jointMotion(J, jointValue(J, q));
  }
  if (J_p || J_n) {
    const Eigen::Vector3d p = X.translation();
    const Eigen::Vector3d n = X.linear() * f.pad_normal_T;
    const int dofs = static_cast<int>(f.dof_joints.size());
    if (J_p) J_p->setZero(3, dofs);
    if (J_n) J_n->setZero(3, dofs);
    for (int k = 0; k < n_mov; ++k) {
      const HandJoint& J = m.joints[movable[k]];
      Eigen::Vector3d dp, dn;
      if (J.type == HandJoint::Type::Revolute) {
        dp = axes[k].cross(p - origins[k]);
        dn = axes[k].cross(n);
      } else {
        dp = axes[k];
        dn.setZero();
      }
      if (J_p) J_p->col(J.dof) += J.ratio * dp;
      if (J_n) J_n->col(J.dof) += J.ratio * dn;
    }
  }
  return X;
}

PadFrame fingertipFK(const HandModel& hand, int finger, const Eigen::VectorXd& q) {
  const auto& m = hand.impl();
  const HandFinger& f = checkedFinger(m, finger, &q);
  const Eigen::Isometry3d X = fingerTipPose_H(m, finger, q);
  PadFrame pf;
  pf.p_H = X.translation();
  pf.n_H = (X.linear() * f.pad_normal_T).normalized();
  return pf;
}

void fingertipJacobian(const HandModel& hand, int finger, const Eigen::VectorXd& q,
                       Eigen::Matrix<double, 3, Eigen::Dynamic>* J_p, Eigen::Matrix<double, 3, Eigen::Dynamic>* J_n) {
  checkedFinger(hand.impl(), finger, &q);
  fingerTipPose_H(hand.impl(), finger, q, J_p, J_n);
}

void FingerIKOptions::validate() const {
  if (max_iterations < 1) throw InputError("FingerIKOptions: max_iterations must be >= 1");
  if (num_seeds < 1) throw InputError("FingerIKOptions: num_seeds must be >= 1");
  if (!(tolerance_m > 0.0) || !std::isfinite(tolerance_m)) throw InputError("FingerIKOptions: tolerance_m must be > 0");
}

namespace {
double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}
std::string mm(double m) {
  std::ostringstream os;
  os.precision(3);
  os << m * 1e3 << " mm";
  return os.str();
}
std::string deg(double r) {
  std::ostringstream os;
  os.precision(3);
  os << r * 180.0 / kPi << " deg";
  return os.str();
}
}  // namespace

FingerIKResult fingertipIK(const HandModel& hand, int finger, const FingertipTarget& target_H,
                           const FingerIKOptions& options) {
  options.validate();
  const auto& m = hand.impl();
  const HandFinger& f = checkedFinger(m, finger, nullptr);
  if (!target_H.p_W.allFinite() || !target_H.n_W.allFinite() || target_H.n_W.norm() < 1e-9)
    throw InputError("fingertipIK: target needs a finite point and a non-zero normal");
  const Eigen::Vector3d n = target_H.n_W.normalized();
  const Eigen::Vector3d c_star = target_H.p_W + m.pad_radius_m * n;
  const Eigen::Vector3d n_star = -n;

  detail::LsqProblem prob;
  prob.lower = f.lower;
  prob.upper = f.upper;
  prob.eval = [&](const Eigen::VectorXd& q, detail::LsqEval* e) {
    Eigen::Matrix<double, 3, Eigen::Dynamic> Jp, Jn;
    const Eigen::Isometry3d X = fingerTipPose_H(m, finger, q, &Jp, &Jn);
    e->e1 = c_star - X.translation();
    e->J1 = Jp;
    e->e2 = n_star - X.linear() * f.pad_normal_T;
    e->J2 = Jn;
  };

  SplitMix64 rng(options.seed);
  FingerIKResult best;
  bool have = false;
  for (int s = 0; s < options.num_seeds; ++s) {
    Eigen::VectorXd q0;
    if (s == 0) {
      q0 = options.initial.size() == f.nominal.size() ? options.initial : f.nominal;
      q0 = q0.cwiseMax(f.lower).cwiseMin(f.upper);
    } else {
      q0.resize(f.nominal.size());
      for (Eigen::Index i = 0; i < q0.size(); ++i) q0[i] = rng.uniform(f.lower[i], f.upper[i]);
    }
    const detail::LsqOutcome out = detail::solvePrioritized(prob, q0, options.max_iterations, 1e-14);
    const PadFrame pf = fingertipFK(hand, finger, out.x);
    FingerIKResult r;
    r.q = out.x;
    r.position_error_m = (pf.p_H - c_star).norm();
    r.pad_angle_rad = angleBetween(pf.n_H, n_star);
    r.reachable = r.position_error_m <= options.tolerance_m && r.pad_angle_rad <= m.max_pad_angle_rad;
    const auto score = [&](const FingerIKResult& a) {
      // Reachable first, then position, then the pad angle.
      return std::make_tuple(!a.reachable, a.position_error_m > options.tolerance_m,
                             a.position_error_m > options.tolerance_m ? a.position_error_m : a.pad_angle_rad);
    };
    if (!have || score(r) < score(best)) {
      best = r;
      have = true;
    }
    if (best.reachable) break;
  }
  if (!best.reachable) {
    if (best.position_error_m > options.tolerance_m)
      best.reason = "finger '" + f.name + "': pad cannot reach the contact within the joint limits (closest " +
                    mm(best.position_error_m) + ")";
    else
      best.reason = "finger '" + f.name + "': pad normal " + deg(best.pad_angle_rad) +
                    " from the inward surface normal (max " + deg(m.max_pad_angle_rad) + ")";
  }
  return best;
}

std::vector<std::pair<std::string, Eigen::Isometry3d>> linkPoses_H(const HandModel& hand,
                                                                   const std::vector<Eigen::VectorXd>& joint_angles) {
  const auto& m = hand.impl();
  const auto X = allLinkPoses_H(m, allJointValues(m, joint_angles));
  std::vector<std::pair<std::string, Eigen::Isometry3d>> out;
  for (std::size_t l = 0; l < m.links.size(); ++l) out.emplace_back(m.links[l].name, X[l]);
  return out;
}

std::vector<HandShape> posedHandShapes(const HandModel& hand, const HandPose& pose) {
  const auto& m = hand.impl();
  const auto X = allLinkPoses_H(m, allJointValues(m, pose.joint_angles));
  std::vector<HandShape> shapes;
  for (std::size_t l = 0; l < m.links.size(); ++l) {
    const HandLink& L = m.links[l];
    const Eigen::Isometry3d X_WL = pose.X_WH * X[l];
    for (const LinkShape& s : L.shapes) {
      HandShape h;
      h.type = s.type;
      h.size = s.size;
      h.X_WS = X_WL * s.X_LS;
      h.link = L.name;
      h.finger = L.finger;
      h.pad = L.pad;
      h.mesh = s.mesh;
      h.collision_geometry = s.collision_geometry;
      shapes.push_back(h);
    }
    if (L.pad) {
      HandShape h;
      h.type = HandShape::Type::Sphere;
      h.size = Eigen::Vector3d(m.pad_radius_m, 0.0, 0.0);
      h.X_WS = X_WL;
      h.link = L.name;
      h.finger = L.finger;
      h.pad = true;
      shapes.push_back(h);
    }
  }
  return shapes;
}

}  // namespace raygrasp

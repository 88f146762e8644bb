// Hand pose from contacts (Borst et al. 1999 heuristic + least-squares refinement) and the
// spread filter.
#include <tbb/parallel_for.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "hand_impl.hpp"
#include "lsq_solver.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/hand/kinematics.hpp"

namespace raygrasp {

namespace {
// Approaches tried per candidate beyond the contact-plane ones (see approachCandidates).
constexpr int kApproachRing = 8;

void checkTargets(const HandModel& hand, const std::vector<FingertipTarget>& targets, const char* fn) {
  if (static_cast<int>(targets.size()) != hand.numFingers())
    throw InputError(std::string(fn) + ": hand '" + hand.name() + "' has " + std::to_string(hand.numFingers()) +
                     " fingers, found " + std::to_string(targets.size()) + " contacts");
  for (const auto& t : targets)
    if (!t.p_W.allFinite() || !t.n_W.allFinite() || t.n_W.norm() < 1e-9)
      throw InputError(std::string(fn) + ": contacts need finite points and non-zero normals");
}

// Rotation that takes unit a to unit b (any, when they are opposite).
Eigen::Matrix3d rotationTaking(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  if (a.dot(b) < -1.0 + 1e-12) return Eigen::AngleAxisd(kPi, anyPerpendicular(a)).toRotationMatrix();
  return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Eigen::Matrix3d expSO3(const Eigen::Vector3d& w) {
  const double t = w.norm();
  if (t < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(t, w / t).toRotationMatrix();
}

std::string mm(double m) {
  std::ostringstream os;
  os.precision(3);
  os << m * 1e3 << " mm";
  return os.str();
}
}  // namespace

bool spreadFeasible(const HandModel& hand, const std::vector<FingertipTarget>& targets) {
  checkTargets(hand, targets, "spreadFeasible");
  // Contacts at most maxSpread apart (the hand's reach); pad centres p + r n at least minSpread
  // apart (two pads cannot share space; contacts closer than that are fine when the surface
  // turns between them, e.g. across an edge).
  const double r = hand.padRadius_m();
  for (std::size_t i = 0; i < targets.size(); ++i)
    for (std::size_t j = i + 1; j < targets.size(); ++j) {
      if ((targets[i].p_W - targets[j].p_W).norm() > hand.maxSpread_m()) return false;
      const Eigen::Vector3d ci = targets[i].p_W + r * targets[i].n_W.normalized();
      const Eigen::Vector3d cj = targets[j].p_W + r * targets[j].n_W.normalized();
      if ((ci - cj).norm() < hand.minSpread_m()) return false;
    }
  return true;
}

void HandPoseOptions::validate() const {
  if (max_iterations < 1)
    throw InputError("HandPoseOptions: max_iterations must be >= 1, found " + std::to_string(max_iterations));
  if (!(tolerance_m > 0.0) || !std::isfinite(tolerance_m)) throw InputError("HandPoseOptions: tolerance_m must be > 0");
  if (max_seeds < 1) throw InputError("HandPoseOptions: max_seeds must be >= 1, found " + std::to_string(max_seeds));
  if (!approach_hint_W.allFinite()) throw InputError("HandPoseOptions: approach_hint_W must be finite");
  if (seed_batch < 1) throw InputError("HandPoseOptions: seed_batch must be >= 1, found " + std::to_string(seed_batch));
  if (!(normal_weight_m >= 0.0) || !std::isfinite(normal_weight_m))
    throw InputError("HandPoseOptions: normal_weight_m must be >= 0");
}

namespace {

// Approach directions (palm -> object) to try, best first.
std::vector<Eigen::Vector3d> approachCandidates(const std::vector<Eigen::Vector3d>& t,
                                                const std::vector<Eigen::Vector3d>& n, const Eigen::Vector3d& hint,
                                                int ring) {
  const std::size_t k = t.size();
  Eigen::Vector3d c = Eigen::Vector3d::Zero(), mean_n = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < k; ++i) {
    c += t[i] / double(k);
    mean_n += n[i] / double(k);
  }
  Eigen::MatrixXd P(3, k);
  for (std::size_t i = 0; i < k; ++i) P.col(i) = t[i] - c;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(P, Eigen::ComputeFullU);
  // min(3, k) singular values; the missing ones (fewer than 3 contacts) are zero.
  Eigen::Vector3d sv = Eigen::Vector3d::Zero();
  sv.head(svd.singularValues().size()) = svd.singularValues();
  const bool has_hint = hint.norm() > 1e-9;
  const Eigen::Vector3d h = has_hint ? hint.normalized() : Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> cands;
  const bool planar = k >= 3 && sv[1] > 1e-3 * std::max(sv[0], 1e-12);
  if (planar) {
    Eigen::Vector3d m = svd.matrixU().col(2);
    // The palm sits on the side the surface normals point to: approach against them.
    double side = -m.dot(mean_n);
    if (std::abs(side) < 1e-9 && has_hint) side = m.dot(h);
    if (side < 0.0) m = -m;
    cands.push_back(m);
    cands.push_back(-m);
    if (mean_n.norm() > 0.2) cands.push_back(-mean_n.normalized());
  } else {
    // Contacts on a line (two contacts, parallel jaw): any direction perpendicular to the line.
    const Eigen::Vector3d l = svd.matrixU().col(0);
    Eigen::Vector3d u0;
    auto perp = [&](const Eigen::Vector3d& v) { return (v - v.dot(l) * l).eval(); };
    if (has_hint && perp(h).norm() > 1e-3)
      u0 = perp(h).normalized();
    else if (perp(-mean_n).norm() > 1e-3)
      u0 = perp(-mean_n).normalized();
    else if (perp(-Eigen::Vector3d::UnitZ()).norm() > 1e-3)
      u0 = perp(-Eigen::Vector3d::UnitZ()).normalized();
    else
      u0 = anyPerpendicular(l);
    // Rolls about the line: 0, 180, 90, 270 deg, then the diagonals, then the 30-degree steps.
    static const double order[12] = {0, 6, 3, 9, 1.5, 10.5, 4.5, 7.5, 1, 11, 5, 7};
    for (int r = 0; r < 12; ++r) cands.push_back(Eigen::AngleAxisd(order[r] * kPi / 6.0, l) * u0);
  }
  if (has_hint)
    std::stable_sort(cands.begin(), cands.end(),
                     [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a.dot(h) > b.dot(h) + 1e-9; });
  if (k >= 3 && ring > 0) {
    // Then a ring of approaches perpendicular to the thumb's opposition axis (targets[0], the
    // thumb in the canonical order, against the other contacts' centroid), nearest to the first
    // candidate first: the palm's thumb-finger axis along the opposition, rolled about it.
    Eigen::Vector3d o = Eigen::Vector3d::Zero();
    for (std::size_t i = 1; i < k; ++i) o += t[i] / double(k - 1);
    if ((t[0] - o).norm() > 1e-9) {
      const Eigen::Vector3d l = (t[0] - o).normalized();
      Eigen::Vector3d u0 = cands[0] - cands[0].dot(l) * l;
      u0 = u0.norm() > 1e-6 ? u0.normalized() : anyPerpendicular(l);
      // u0 first unless it repeats the first candidate, then +-1, +-2, ... steps of 360/ring deg.
      if (u0.dot(cands[0]) < std::cos(10.0 * kPi / 180.0)) cands.push_back(u0);
      for (int j = 1; j < ring; ++j) {
        const int step = (j + 1) / 2 * (j % 2 ? 1 : -1);
        if (ring % 2 == 0 && j == ring - 1) break;  // the opposite direction comes once
        cands.push_back(Eigen::AngleAxisd(step * 2.0 * kPi / ring, l) * u0);
      }
      if (ring % 2 == 0) cands.push_back(-u0);
    }
  }
  return cands;
}

// The preshape's fingertip layout in H (what heuristicPalm needs of it; the same for every
// approach and assignment, so a pose search computes it once per preshape).
struct PreshapeLayout {
  std::vector<Eigen::Vector3d> pad_H, npad_H;
  std::vector<double> D;
  Eigen::Vector3d lbar_H = Eigen::Vector3d::Zero();
  double maxD = 0.0;
};

PreshapeLayout preshapeLayout(const HandModel::Impl& m, const std::vector<Eigen::VectorXd>& preshape) {
  const std::size_t k = m.fingers.size();
  PreshapeLayout L;
  L.pad_H.resize(k);
  L.npad_H.resize(k);
  L.D.resize(k);
  for (std::size_t i = 0; i < k; ++i) {
    const Eigen::Isometry3d X_HT = fingerTipPose_H(m, static_cast<int>(i), preshape[i]);
    L.pad_H[i] = X_HT.translation();
    L.npad_H[i] = X_HT.linear() * m.fingers[i].pad_normal_T;
    L.D[i] = (L.pad_H[i] - m.fingers[i].base_H).norm();
    L.lbar_H += L.pad_H[i] / double(k);
    L.maxD = std::max(L.maxD, L.D[i]);
  }
  return L;
}

// The paper's placement for one approach direction a_W: palm normal along a_W, twisted so the
// preshape's pads line up with the pad targets t (2-D Procrustes; the finger bases alone are a
// poor layout for spread joints and coincide on a parallel jaw), at the height where each finger
// base is about D_i from its target (D_i: base-to-pad distance at the preshape). fit_cost scores
// the placement (used to choose the finger-to-contact assignment): base distances vs D, preshape
// pads vs targets, and preshape pad normals vs the wanted ones n_t.
Eigen::Isometry3d heuristicPalm(const HandModel::Impl& m, const std::vector<Eigen::Vector3d>& t,
                                const std::vector<Eigen::Vector3d>& n_t, const Eigen::Vector3d& a_W,
                                const PreshapeLayout& L, double* fit_cost = nullptr) {
  const std::size_t k = t.size();
  const std::vector<Eigen::Vector3d>& pad_H = L.pad_H;  // the layout the targets are matched to
  const std::vector<Eigen::Vector3d>& npad_H = L.npad_H;
  const std::vector<double>& D = L.D;
  const Eigen::Vector3d& lbar_H = L.lbar_H;
  const Eigen::Matrix3d R0 = rotationTaking(m.approach_H, a_W);
  Eigen::Vector3d tbar = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < k; ++i) tbar += t[i] / double(k);
  double s = 0.0, c = 0.0;
  for (std::size_t i = 0; i < k; ++i) {
    Eigen::Vector3d u = R0 * (pad_H[i] - lbar_H);
    Eigen::Vector3d v = t[i] - tbar;
    u -= u.dot(a_W) * a_W;
    v -= v.dot(a_W) * a_W;
    s += a_W.dot(u.cross(v));
    c += u.dot(v);
  }
  const double phi = (std::abs(s) + std::abs(c) > 1e-15) ? std::atan2(s, c) : 0.0;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(phi, a_W).toRotationMatrix() * R0;
  // Pad centroid on the targets' centroid, then shifted along a_W by the D criterion.
  const Eigen::Vector3d o0 = tbar - X.linear() * lbar_H;
  RAYGRASP_CHECK(k <= kMaxFingers, "heuristicPalm: at most kMaxFingers fingers");
  Eigen::Vector3d Rb[kMaxFingers];
  for (std::size_t i = 0; i < k; ++i) Rb[i] = X.linear() * m.fingers[i].base_H;
  double best_h = 0.0, best_cost = 1e300;
  for (int si = -60; si <= 60; ++si) {
    const double h = L.maxD * si / 60.0;
    const Eigen::Vector3d o = o0 - h * a_W;
    double cost = 0.0;
    for (std::size_t i = 0; i < k; ++i) {
      const double d = (Rb[i] + o - t[i]).norm() - D[i];
      cost += d * d;
    }
    if (cost < best_cost - 1e-15 || (std::abs(cost - best_cost) <= 1e-15 && std::abs(h) < std::abs(best_h))) {
      best_cost = cost;
      best_h = h;
    }
  }
  X.translation() = o0 - best_h * a_W;
  if (fit_cost) {
    constexpr double kNormalScale_m = 0.02;
    *fit_cost = best_cost;
    for (std::size_t i = 0; i < k; ++i)
      *fit_cost += 0.5 * (X * pad_H[i] - t[i]).squaredNorm() +
                   kNormalScale_m * kNormalScale_m * (X.linear() * npad_H[i] - n_t[i]).squaredNorm();
  }
  return X;
}

// The palm (every collision shape not on a finger) as a box in an approach-aligned frame of H:
// u = B^T p_H with B = [e1 e2 a]; the palm occupies lo <= u <= hi, its front face is u.z = hi.z.
struct PalmBlock {
  Eigen::Matrix3d B = Eigen::Matrix3d::Identity();
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  bool valid = false;
};

PalmBlock palmBlock(const HandModel::Impl& m) {
  PalmBlock pb;
  const Eigen::Vector3d a = m.approach_H.normalized();
  pb.B.col(2) = a;
  pb.B.col(0) = anyPerpendicular(a);
  pb.B.col(1) = a.cross(pb.B.col(0));
  const auto X = allLinkPoses_H(m, allJointValues(m, {}));
  Eigen::AlignedBox3d box;
  for (std::size_t l = 0; l < m.links.size(); ++l) {
    if (m.links[l].finger >= 0) continue;
    for (const LinkShape& sh : m.links[l].shapes) {
      if (sh.type == HandShape::Type::Mesh) {
        const Eigen::Isometry3d X_HS = X[l] * sh.X_LS;
        for (const Eigen::Vector3d& v : sh.mesh->vertices) box.extend(pb.B.transpose() * (X_HS * v));
        continue;
      }
      Eigen::Vector3d h;
      switch (sh.type) {
        case HandShape::Type::Box:
          h = 0.5 * sh.size;
          break;
        case HandShape::Type::Cylinder:
          h = Eigen::Vector3d(sh.size.x(), sh.size.x(), 0.5 * sh.size.y());
          break;
        default:
          h = Eigen::Vector3d::Constant(sh.size.x());
          break;
      }
      const Eigen::Isometry3d X_HS = X[l] * sh.X_LS;
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1) ? h.x() : -h.x(), (c & 2) ? h.y() : -h.y(), (c & 4) ? h.z() : -h.z());
        box.extend(pb.B.transpose() * (X_HS * corner));
      }
    }
  }
  if (!box.isEmpty()) {
    pb.lo = box.min();
    pb.hi = box.max();
    pb.valid = true;
  }
  return pb;
}

// How far the palm must back off along -approach so that no object sample lies in its column
// (footprint + margin) less than `clearance` in front of its front face: 0 when already clear.
// The object samples in the palm's column (its cross-section widened by `margin`), measured
// along +approach from the palm front plus `clearance`: `need` is how far the palm must back off
// to clear them all (0 when none is behind the front), `gap` how far the front may still advance
// before the nearest one reaches it (+infinity when the column is empty; negative when need > 0).
struct PalmColumn {
  double need = 0.0;
  double gap = std::numeric_limits<double>::infinity();
};
PalmColumn palmColumn(const PalmBlock& pb, const Eigen::Isometry3d& X_WH, const std::vector<Eigen::Vector3d>& pts,
                      double margin, double clearance) {
  PalmColumn col;
  if (!pb.valid) return col;
  const Eigen::Matrix3d Rt = (X_WH.linear() * pb.B).transpose();
  const Eigen::Vector3d o = X_WH.translation();
  const double front = pb.hi.z() + clearance;
  const double x0 = pb.lo.x() - margin, x1 = pb.hi.x() + margin, y0 = pb.lo.y() - margin, y1 = pb.hi.y() + margin;
  for (const Eigen::Vector3d& p : pts) {
    const Eigen::Vector3d u = Rt * (p - o);
    if (u.x() > x0 && u.x() < x1 && u.y() > y0 && u.y() < y1) col.gap = std::min(col.gap, u.z() - front);
  }
  col.need = col.gap < 0.0 ? -col.gap : 0.0;
  return col;
}

}  // namespace

// The state one pose search shares between its seeds (read-only once built).
struct PoseSearch::Impl {
  const HandModel* hand = nullptr;
  const HandModel::Impl* model = nullptr;
  HandPoseOptions options;
  int F = 0, nx = 0, seeds = 0, np = 0;
  std::vector<Eigen::Vector3d> c_in, n_in, normals;
  std::vector<int> offset;
  Eigen::Vector3d c_mid = Eigen::Vector3d::Zero();
  double free_angle = 0.0;
  const std::vector<Eigen::Vector3d>* samples = nullptr;
  PalmBlock palm;
  double margin = 0.0, clearance = 0.0;
  bool standoff = false, approach_major = false;
  std::vector<Eigen::Vector3d> cands;
  std::vector<std::vector<Eigen::VectorXd>> preshapes;
  std::vector<PreshapeLayout> layouts;  ///< per preshape

  double standoffOf(const Eigen::Isometry3d& X) const {
    return (c_mid - X.translation()).dot(X.linear() * model->approach_H);
  }
  PoseSeed trySeed(int s) const;
};

PoseSearch::PoseSearch(const HandModel& hand, const std::vector<FingertipTarget>& targets,
                       const HandPoseOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  checkTargets(hand, targets, "PoseSearch");
  Impl& S = *impl_;
  S.hand = &hand;
  S.model = &hand.impl();
  S.options = options;
  const auto& m = hand.impl();
  const int F = S.F = hand.numFingers();
  S.c_in.resize(F);
  S.n_in.resize(F);
  S.normals.resize(F);
  for (int i = 0; i < F; ++i) {
    S.normals[i] = targets[i].n_W.normalized();
    S.c_in[i] = targets[i].p_W + m.pad_radius_m * S.normals[i];
    S.n_in[i] = -S.normals[i];
  }
  S.offset.assign(F + 1, 6);
  for (int i = 0; i < F; ++i) S.offset[i + 1] = S.offset[i] + static_cast<int>(m.fingers[i].dof_joints.size());
  S.nx = S.offset[F];

  // x = [xi (6: translation, rotation about the contacts' centroid c; a left increment of
  // X_ref) ; q_0 ; ... ; q_{F-1}]. Rotating about c rather than the world origin keeps the
  // rotation and translation columns well conditioned wherever the object is.
  for (int i = 0; i < F; ++i) S.c_mid += S.c_in[i] / F;
  S.free_angle = 0.5 * m.max_pad_angle_rad;
  // Standoff (with an object): the palm origin stays at least h_min behind the contacts'
  // centroid along the approach axis, h = (c - o).a; a one-sided (hinge) row of the primary task.
  // h is invariant under rotations about c, so only the translation columns are non-zero.
  const CollisionWorld* world = options.collision_world;
  S.samples = world != nullptr && !world->objectSamples_W().empty() ? &world->objectSamples_W() : nullptr;
  S.palm = S.samples ? palmBlock(m) : PalmBlock{};
  S.margin = S.samples ? world->objectSampleSpacing_m() : 0.0;
  S.clearance = S.samples ? 0.5 * world->objectSampleSpacing_m() + 1e-3 : 0.0;
  S.standoff = S.samples != nullptr && S.palm.valid;

  S.cands = approachCandidates(S.c_in, S.normals, options.approach_hint_W, kApproachRing);
  // Preshapes: the fingers at 25% of each joint range (typical of precision grasps) and at
  // mid-range; grippers at mid-range only (the jaw opening is solved exactly anyway). Each
  // initial guess is an (approach, preshape) pair. In free space they alternate per approach;
  // against an object every approach is tried with the 25% preshape first, the one that keeps
  // the flexed fingers clear of the object most often.
  const std::vector<double> fractions = F == 2 ? std::vector<double>{0.5} : std::vector<double>{0.25, 0.5};
  S.approach_major = S.standoff;
  S.preshapes.resize(fractions.size());
  for (int i = 0; i < F; ++i) {
    const HandFinger& f = m.fingers[i];
    for (std::size_t k = 0; k < fractions.size(); ++k)
      S.preshapes[k].push_back(f.lower + fractions[k] * (f.upper - f.lower));
  }
  for (auto& pre : S.preshapes)
    for (const CrossFingerCoupling& k : m.finger_couplings)
      pre[k.finger][k.dof] = k.ratio * pre[k.master_finger][k.master_dof] + k.offset;
  S.np = static_cast<int>(S.preshapes.size());
  for (const auto& pre : S.preshapes) S.layouts.push_back(preshapeLayout(m, pre));
  S.seeds = std::min<int>(options.max_seeds, S.np * static_cast<int>(S.cands.size()));
}

PoseSearch::PoseSearch(PoseSearch&&) noexcept = default;
PoseSearch& PoseSearch::operator=(PoseSearch&&) noexcept = default;
PoseSearch::~PoseSearch() = default;

int PoseSearch::numSeeds() const {
  RAYGRASP_CHECK(impl_ != nullptr, "PoseSearch used after a move");
  return impl_->seeds;
}

PoseSeed PoseSearch::solveSeed(int s) const {
  RAYGRASP_CHECK(impl_ != nullptr, "PoseSearch used after a move");
  RAYGRASP_CHECK(s >= 0 && s < impl_->seeds, "PoseSearch::solveSeed: seed in range");
  return impl_->trySeed(s);
}

bool PoseSearch::endsSearch(const PoseSeed& seed) { return seed.pose.reachable && !seed.pose.collision; }

HandPose PoseSearch::choose(const std::vector<PoseSeed>& outcomes) {
  RAYGRASP_CHECK(!outcomes.empty(), "PoseSearch::choose: at least one seed");
  const auto rank = [](const HandPose& p) { return p.reachable ? (p.collision ? 1 : 2) : 0; };
  const PoseSeed* best = nullptr;
  for (const PoseSeed& o : outcomes) {
    if (best == nullptr || rank(o.pose) > rank(best->pose) ||
        (rank(best->pose) == 0 && rank(o.pose) == 0 && o.excess_m < best->excess_m))
      best = &o;
    if (rank(best->pose) == 2) break;
  }
  return best->pose;
}

namespace {

// The mutable state of one seed's solve: the finger-to-contact assignment, the reference pose
// the solver's pose increment is relative to, and the standoff floor. The solver's variables x
// are as in the PoseSearch constructor.
struct SeedProblem {
  const PoseSearch::Impl& S;
  const HandModel::Impl& m;
  std::vector<Eigen::Vector3d> c_star, n_star;  // pad targets and inward normals, in finger order
  std::vector<int> perm;                        // target of each finger
  Eigen::Isometry3d X_ref = Eigen::Isometry3d::Identity();
  double h_min = -std::numeric_limits<double>::infinity();
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jp, Jn;  // reused across fingers and evaluations

  explicit SeedProblem(const PoseSearch::Impl& search)
      : S(search), m(*search.model), c_star(search.c_in), n_star(search.n_in), perm(search.F) {
    for (int i = 0; i < S.F; ++i) perm[i] = i;
  }
  // problem()'s functions point at this object: it must stay where it is.
  SeedProblem(const SeedProblem&) = delete;
  SeedProblem& operator=(const SeedProblem&) = delete;

  Eigen::Isometry3d poseOf(const Eigen::VectorXd& x) const {
    Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
    D.linear() = expSO3(x.segment<3>(3));
    D.translation() = S.c_mid + x.head<3>() - D.linear() * S.c_mid;
    return Eigen::Isometry3d(D * X_ref);
  }

  // The assignment whose heuristic placement (approach ci, preshape pi) fits best (identity
  // unless searching): sets perm, the targets and X_ref.
  void chooseAssignment(int ci, int pi) {
    const int F = S.F;
    std::vector<int> p(F);
    for (int i = 0; i < F; ++i) p[i] = i;
    double best_fit = 1e300;
    do {
      std::vector<Eigen::Vector3d> t(F), nt(F);
      for (int i = 0; i < F; ++i) {
        t[i] = S.c_in[p[i]];
        nt[i] = S.n_in[p[i]];
      }
      double fit = 0.0;
      const Eigen::Isometry3d X = heuristicPalm(m, t, nt, S.cands[ci], S.layouts[pi], &fit);
      if (fit < best_fit - 1e-15) {
        best_fit = fit;
        perm = p;
        X_ref = X;
      }
    } while (S.options.search_assignments && std::next_permutation(p.begin(), p.end()));
    for (int i = 0; i < F; ++i) {
      c_star[i] = S.c_in[perm[i]];
      n_star[i] = S.n_in[perm[i]];
    }
  }

  // Start outside the object: back the heuristic palm off until its column is clear, and keep it
  // at least that far back (the fingers extend instead). The heuristic height is only a guess
  // (for a narrow pinch it is too far back): the palm may come as close as its column stays
  // clear. One pass over the samples: backed off by `need`, the nearest column sample sits at the
  // front (advance 0); otherwise the palm may advance by the gap.
  void placeStandoff() {
    const PalmColumn col = palmColumn(S.palm, X_ref, *S.samples, S.margin, S.clearance);
    X_ref.translation() -= col.need * (X_ref.linear() * m.approach_H);
    h_min = S.standoffOf(X_ref) - (col.need > 0.0 ? 0.0 : col.gap);
  }

  void eval(const Eigen::VectorXd& x, detail::LsqEval* e) {
    const int F = S.F, nx = S.nx;
    const Eigen::Isometry3d X_WH = poseOf(x);
    const int nc = static_cast<int>(m.finger_couplings.size());
    const int rows1 = 3 * F + (S.standoff ? 1 : 0) + nc;
    e->e1.resize(rows1);
    e->e2.resize(3 * F);
    e->J1.setZero(rows1, nx);
    // Coordinates tied across fingers (a <mimic> on a gripper's second finger): linear equality
    // rows of the primary task, met with the contact positions; outcome() then sets each follower
    // from its master exactly.
    for (int c = 0; c < nc; ++c) {
      const CrossFingerCoupling& k = m.finger_couplings[c];
      const int row = rows1 - nc + c, fi = S.offset[k.finger] + k.dof, mi = S.offset[k.master_finger] + k.master_dof;
      e->e1[row] = k.ratio * x[mi] + k.offset - x[fi];
      e->J1(row, fi) = 1.0;
      e->J1(row, mi) = -k.ratio;
    }
    if (S.standoff) {
      const Eigen::Vector3d a = X_WH.linear() * m.approach_H;
      const double h = (S.c_mid - X_WH.translation()).dot(a);
      const bool active = h < h_min;
      e->e1[3 * F] = active ? h_min - h : 0.0;
      if (active) e->J1.block<1, 3>(3 * F, 0) = -a.transpose();
    }
    e->J2.setZero(3 * F, nx);
    for (int i = 0; i < F; ++i) {
      const int d = static_cast<int>(m.fingers[i].dof_joints.size());
      const Eigen::Isometry3d X_HT = fingerTipPose_H(m, i, x.segment(S.offset[i], d), &Jp, &Jn);
      const Eigen::Vector3d p = X_WH * X_HT.translation();
      const Eigen::Vector3d n = X_WH.linear() * (X_HT.linear() * m.fingers[i].pad_normal_T);
      e->e1.segment<3>(3 * i) = c_star[i] - p;
      // Pad normals only need to lie inside the allowed cone: penalise the part of the angle
      // beyond `free_angle` (a hinge), so orientation does not fight the positions needlessly.
      const double ang = std::atan2(n.cross(n_star[i]).norm(), n.dot(n_star[i]));
      const double hinge = ang > S.free_angle ? 1.0 - S.free_angle / ang : 0.0;
      e->e2.segment<3>(3 * i) = hinge * (n_star[i] - n);
      // Left increment about c: dp = v + w x (p - c), dn = w x n.
      e->J1.block<3, 3>(3 * i, 0).setIdentity();
      e->J1.block<3, 3>(3 * i, 3) = -skew(p - S.c_mid);
      e->J2.block<3, 3>(3 * i, 3) = -hinge * skew(n);
      e->J1.block(3 * i, S.offset[i], 3, d) = X_WH.linear() * Jp;
      e->J2.block(3 * i, S.offset[i], 3, d) = hinge * (X_WH.linear() * Jn);
    }
  }

  // The solver's problem: joint limits as bounds, eval and rebase bound to this state.
  detail::LsqProblem problem() & {
    detail::LsqProblem prob;
    prob.lower = Eigen::VectorXd::Constant(S.nx, -std::numeric_limits<double>::infinity());
    prob.upper = Eigen::VectorXd::Constant(S.nx, std::numeric_limits<double>::infinity());
    for (int i = 0; i < S.F; ++i) {
      prob.lower.segment(S.offset[i], m.fingers[i].lower.size()) = m.fingers[i].lower;
      prob.upper.segment(S.offset[i], m.fingers[i].upper.size()) = m.fingers[i].upper;
    }
    prob.eval = [this](const Eigen::VectorXd& x, detail::LsqEval* e) { eval(x, e); };
    prob.rebase = [this](Eigen::VectorXd& x) {
      X_ref = poseOf(x);
      x.head<6>().setZero();
    };
    return prob;
  }

  bool positionsMet(const Eigen::VectorXd& x) const {
    const Eigen::Isometry3d X = poseOf(x);
    for (int i = 0; i < S.F; ++i) {
      const Eigen::Vector3d p =
          X * fingerTipPose_H(m, i, x.segment(S.offset[i], m.fingers[i].dof_joints.size())).translation();
      if ((p - c_star[i]).norm() > S.options.tolerance_m) return false;
    }
    return true;
  }

  // The solved pose, its reach verdict (and reason), and its collision check.
  PoseSeed outcome(const Eigen::VectorXd& x_solved) const {
    const int F = S.F;
    Eigen::VectorXd x = x_solved;
    for (const CrossFingerCoupling& k : m.finger_couplings)
      x[S.offset[k.finger] + k.dof] = k.ratio * x[S.offset[k.master_finger] + k.master_dof] + k.offset;
    const HandPoseOptions& options = S.options;
    HandPose pose;
    pose.X_WH = poseOf(x);
    pose.joint_angles.resize(F);
    pose.pad_angle_rad.resize(F);
    pose.target_of_finger = perm;
    pose.residual_m = 0.0;
    double angle_excess = 0.0;
    int worst_finger = 0, worst_angle_finger = -1;
    for (int i = 0; i < F; ++i) {
      pose.joint_angles[i] = x.segment(S.offset[i], m.fingers[i].dof_joints.size());
      const Eigen::Isometry3d X_HT = fingerTipPose_H(m, i, pose.joint_angles[i]);
      const Eigen::Vector3d p = pose.X_WH * X_HT.translation();
      const Eigen::Vector3d n = pose.X_WH.linear() * (X_HT.linear() * m.fingers[i].pad_normal_T);
      const double r = (p - c_star[i]).norm();
      if (r > pose.residual_m) {
        pose.residual_m = r;
        worst_finger = i;
      }
      pose.pad_angle_rad[i] = std::atan2(n.cross(n_star[i]).norm(), n.dot(n_star[i]));
      const double ex = pose.pad_angle_rad[i] - m.max_pad_angle_rad;
      if (ex > angle_excess) {
        angle_excess = ex;
        worst_angle_finger = i;
      }
    }
    pose.reachable = pose.residual_m <= options.tolerance_m && angle_excess <= 0.0;
    if (!pose.reachable) {
      if (pose.residual_m > options.tolerance_m)
        pose.reason = "finger '" + m.fingers[worst_finger].name + "' cannot reach its contact: residual " +
                      mm(pose.residual_m) + " > tolerance " + mm(options.tolerance_m);
      else
        pose.reason =
            "finger '" + m.fingers[worst_angle_finger].name + "': pad normal " +
            std::to_string(static_cast<int>(std::lround(pose.pad_angle_rad[worst_angle_finger] * 180 / kPi))) +
            " deg from the inward surface normal (max " +
            std::to_string(static_cast<int>(std::lround(m.max_pad_angle_rad * 180 / kPi))) + " deg)";
    }
    if (pose.reachable && options.collision_world) {
      const CollisionResult cr = options.collision_world->check(*S.hand, pose);
      pose.collision = cr.collision;
      pose.collision_pair = cr.first_pair;
    }
    PoseSeed o;
    o.excess_m = std::max(pose.residual_m - options.tolerance_m, 0.0) + 0.01 * angle_excess;
    o.pose = std::move(pose);
    return o;
  }
};

}  // namespace

// One seed's solve. Seeds share nothing mutable, so they may run side by side; choose() walks
// them in seed order, so the pose is the same however they were scheduled.
PoseSeed PoseSearch::Impl::trySeed(int s) const {
  SeedProblem sp(*this);
  const int nc = static_cast<int>(cands.size());
  const int pi = approach_major ? s / nc : s % np, ci = approach_major ? s % nc : s / np;
  sp.chooseAssignment(ci, pi);
  const detail::LsqProblem prob = sp.problem();
  const auto& pre = preshapes[pi];
  Eigen::VectorXd x = Eigen::VectorXd::Zero(nx);
  for (int i = 0; i < F; ++i) x.segment(offset[i], pre[i].size()) = pre[i];
  if (standoff) sp.placeStandoff();
  const double stop_m = 1e-3 * options.tolerance_m;
  detail::LsqOutcome out = detail::solvePrioritized(prob, x, options.max_iterations, stop_m, options.normal_weight_m);
  for (int pass = 0; standoff && pass < 2 && sp.positionsMet(out.x); ++pass) {
    // The palm turned into the object while the fingers converged: raise the standoff, re-solve
    // (pointless when the fingers already miss their contacts: that seed is lost either way).
    const Eigen::Isometry3d X_WH = sp.poseOf(out.x);
    const double back = palmColumn(palm, X_WH, *samples, margin, clearance).need;
    if (back <= 0.0) break;
    sp.h_min = standoffOf(X_WH) + back;
    out = detail::solvePrioritized(prob, out.x, options.max_iterations, stop_m, options.normal_weight_m);
  }
  return sp.outcome(out.x);
}

HandPose poseFromContacts(const HandModel& hand, const std::vector<FingertipTarget>& targets,
                          const HandPoseOptions& options) {
  options.validate();
  checkTargets(hand, targets, "poseFromContacts");  // named for the caller, before PoseSearch's check
  const PoseSearch search(hand, targets, options);
  const int seeds = search.numSeeds();
  const int batch = std::max(1, options.seed_batch);
  std::vector<PoseSeed> outcomes;
  outcomes.reserve(seeds);
  for (int s0 = 0; s0 < seeds; s0 += batch) {
    const int s1 = std::min(seeds, s0 + batch);
    outcomes.resize(s1);
    if (s1 - s0 == 1) {
      outcomes[s0] = search.solveSeed(s0);
    } else {
      tbb::parallel_for(s0, s1, [&](int s) { outcomes[s] = search.solveSeed(s); });
    }
    for (int s = s0; s < s1; ++s)
      if (PoseSearch::endsSearch(outcomes[s])) {
        outcomes.resize(s + 1);
        return PoseSearch::choose(outcomes);
      }
  }
  return PoseSearch::choose(outcomes);
}

}  // namespace raygrasp

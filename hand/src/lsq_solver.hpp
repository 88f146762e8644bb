#pragma once
// A small prioritised, box-constrained damped least-squares solver (private to hand/).
// Primary task e1(x) -> 0 (Levenberg-Marquardt damping that vanishes as it converges, so a
// reachable target is met to machine precision); a secondary task e2(x) -> 0 is traded off in a
// first, stacked phase (see solvePrioritized). Variables are clamped to [lower, upper]; variables
// at a bound that the step would push outside are frozen for that step (a simple active set).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <utility>

namespace raygrasp::detail {

/// Residuals are "target - current"; J = d current / d x.
struct LsqEval {
  Eigen::VectorXd e1;
  Eigen::MatrixXd J1;
  Eigen::VectorXd e2;  ///< may be empty
  Eigen::MatrixXd J2;
};

struct LsqProblem {
  /// Must set every member of *out (the solver reuses LsqEval objects between evaluations).
  std::function<void(const Eigen::VectorXd& x, LsqEval* out)> eval;
  /// Optional: called with an accepted x; may re-linearise (e.g. fold a pose increment into a
  /// reference pose and zero it). Must leave the evaluated point unchanged.
  std::function<void(Eigen::VectorXd& x)> rebase;
  Eigen::VectorXd lower, upper;  ///< +-inf for unbounded
};

struct LsqOutcome {
  Eigen::VectorXd x;
  double err1 = 0.0;  ///< |e1| at x
  double err2 = 0.0;
  int iterations = 0;
};

// x clamped to the bounds, as an expression (assigning it to a sized vector allocates nothing).
template <class Derived>
inline auto clampTo(const Eigen::MatrixBase<Derived>& x, const LsqProblem& p) {
  return x.cwiseMax(p.lower).cwiseMin(p.upper);
}

/// Scratch of one solver run, reused between its steps (sized once, no allocation per step).
struct LsqWork {
  Eigen::VectorXd freev, dx, rhs, y, xt;
  Eigen::MatrixXd J1_masked, G, A;
  Eigen::LDLT<Eigen::MatrixXd> ldlt;
};

// The lower triangle of J^T J from column dot products, mirrored. Each coefficient is the dot
// product Eigen's lazyProduct evaluates for it (contiguous columns, the same reduction), so G is
// bit for bit J.transpose().lazyProduct(J), at half the work.
inline void gramOfColumns(const Eigen::MatrixXd& J, Eigen::MatrixXd* G) {
  const Eigen::Index n = J.cols();
  G->resize(n, n);
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = j; i < n; ++i) (*G)(i, j) = (*G)(j, i) = J.col(i).dot(J.col(j));
}

// One damped Gauss-Newton step of the primary task at x, into w.dx (valid until the next call).
inline void lsqStep(const LsqEval& e, const Eigen::VectorXd& x, const LsqProblem& p, double mu, LsqWork& w) {
  const Eigen::Index n = x.size();
  w.freev.setOnes(n);
  w.dx.setZero(n);
  bool all_free = true;
  for (int pass = 0; pass < 3; ++pass) {
    // Frozen variables' columns zeroed; with none frozen (the usual case) J1 is e.J1 itself.
    if (!all_free) w.J1_masked = e.J1 * w.freev.asDiagonal();
    const Eigen::MatrixXd& J1 = all_free ? e.J1 : w.J1_masked;
    const Eigen::Index m1 = J1.rows();
    const double scale1 = std::max(J1.squaredNorm() / std::max<Eigen::Index>(m1, 1), 1e-12);
    if (n <= m1) {  // the well-conditioned form for tall or square Jacobians
      // Freezing only zeroes columns: J^T J keeps every coefficient between free columns, so
      // later passes recompute just the frozen rows and columns (the same dots, bit for bit).
      if (pass == 0) gramOfColumns(J1, &w.G);
      w.A = w.G;
      if (pass > 0)
        for (Eigen::Index i = 0; i < n; ++i) {
          if (w.freev[i] != 0.0) continue;
          for (Eigen::Index j = 0; j < n; ++j)
            w.A(i, j) = w.A(j, i) = J1.col(std::max(i, j)).dot(J1.col(std::min(i, j)));
        }
      w.A.diagonal().array() += mu * scale1;
      w.ldlt.compute(w.A);
      w.rhs.noalias() = J1.transpose() * e.e1;
      w.dx = w.ldlt.solve(w.rhs);
    } else {
      // lazyProduct: coefficient-wise products beat the blocked GEMM at these sizes (<= ~25 x 18).
      w.A = J1.lazyProduct(J1.transpose());
      w.A.diagonal().array() += mu * scale1;
      w.ldlt.compute(w.A);
      w.y = w.ldlt.solve(e.e1);
      w.dx.noalias() = J1.transpose() * w.y;
    }
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (w.freev[i] == 0.0) continue;
      const double span = 1e-12 * std::max(1.0, std::abs(x[i]));
      if ((x[i] <= p.lower[i] + span && w.dx[i] < 0.0) || (x[i] >= p.upper[i] - span && w.dx[i] > 0.0)) {
        w.freev[i] = 0.0;
        changed = true;
        all_free = false;
      }
    }
    if (!changed) break;
  }
  w.dx = w.dx.cwiseProduct(w.freev);
}

// One Levenberg-Marquardt run on the primary task e1 (e2 is not looked at).
// rel_stop > 0: also stop after two accepted steps in a row that each lower |e1| by less than
// this fraction (converged to a compromise that cannot reach zero, e.g. the stacked phase).
inline LsqOutcome runLm(const LsqProblem& p, Eigen::VectorXd x, int max_iterations, double stop_err1,
                        double rel_stop = 0.0) {
  x = clampTo(x, p);
  LsqEval e, et;
  LsqWork w;
  p.eval(x, &e);
  double err1 = e.e1.norm();
  double mu = 1e-2;
  int it = 0;
  int stalls = 0;
  for (; it < max_iterations; ++it) {
    if (err1 <= stop_err1) break;
    if (rel_stop > 0.0 && stalls >= 2) break;
    lsqStep(e, x, p, mu, w);
    if (w.dx.squaredNorm() < 1e-30) {
      if (++stalls >= 3) break;
      mu = std::min(mu * 10.0, 1e6);
      continue;
    }
    w.xt = clampTo(x + w.dx, p);
    p.eval(w.xt, &et);
    const double t1 = et.e1.norm();
    if (t1 < err1 * (1.0 - 1e-12)) {
      x = w.xt;
      if (p.rebase) {
        p.rebase(x);
        p.eval(x, &e);
      } else {
        std::swap(e, et);  // et is overwritten by the next trial
      }
      const bool tiny = std::abs(err1 - t1) < 1e-16 || (rel_stop > 0.0 && err1 - t1 < rel_stop * err1);
      stalls = tiny ? stalls + 1 : 0;
      err1 = e.e1.norm();
      mu = std::max(mu * 0.1, 1e-12);
    } else {
      mu *= 10.0;
      if (mu > 1e8) break;
    }
  }
  LsqOutcome out;
  out.x = x;
  out.err1 = err1;
  out.iterations = it;
  return out;
}

/// Two phases. (A) the primary and the secondary stacked, the secondary weighted by
/// `secondary_weight` (units of e1 per unit of e2): a compromise that finds the basin where
/// both are good; (B) the primary alone from there (minimal-norm LM steps keep the secondary
/// close to A's), so the primary ends exact whenever it is reachable. Problems without a
/// secondary task run B only.
inline LsqOutcome solvePrioritized(const LsqProblem& p, Eigen::VectorXd x, int max_iterations, double stop_err1,
                                   double secondary_weight = 0.01) {
  LsqEval probe;
  p.eval(clampTo(x, p), &probe);
  int used = 0;
  if (probe.e2.size() > 0 && secondary_weight > 0.0) {
    LsqProblem stacked;
    stacked.lower = p.lower;
    stacked.upper = p.upper;
    stacked.rebase = p.rebase;
    LsqEval inner;  // the unstacked evaluation, kept between calls (no allocation per call)
    stacked.eval = [&](const Eigen::VectorXd& at, LsqEval* out) {
      p.eval(at, &inner);
      const Eigen::Index r1 = inner.e1.size(), r2 = inner.e2.size();
      out->e1.resize(r1 + r2);
      out->e1.head(r1) = inner.e1;
      out->e1.tail(r2) = secondary_weight * inner.e2;
      out->J1.resize(r1 + r2, at.size());
      out->J1.topRows(r1) = inner.J1;
      out->J1.bottomRows(r2) = secondary_weight * inner.J2;
      out->e2.resize(0);
      out->J2.resize(0, at.size());
    };
    // The compromise only has to find the basin: stop once it converges (0.1 % per step).
    LsqOutcome a = runLm(stacked, std::move(x), max_iterations, 0.0, 1e-3);
    x = a.x;
    used = a.iterations;
  }
  LsqOutcome b = runLm(p, std::move(x), std::max(1, max_iterations - used / 2), stop_err1);
  p.eval(b.x, &probe);
  b.err2 = probe.e2.size() ? probe.e2.norm() : 0.0;
  b.iterations += used;
  return b;
}

}  // namespace raygrasp::detail

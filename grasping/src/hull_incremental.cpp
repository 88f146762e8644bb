// A small incremental 6-D convex hull (beneath-beyond) for the certified evaluator.
//
// Why not Qhull here. The refinement adds one point at a time beyond a known facet and needs the
// facet that binds after each step. Profiled with callgrind on the bench_quality grasps, Qhull
// spends ~90 % of the evaluator's instructions inside qh_addpoint, most of it merging facets
// (qh_premerge / qh_mergecycle_all / qh_mergesimplex: ~50 %), plus a full facet-list scan per
// step to find the weakest facet. Here facets stay simplicial (no merging; a numerical doubt is
// reported instead), the visible set is found from the known facet, and the caller keeps a heap
// of facets. Measured in one bench_quality run (1,000 seeded 4-contact grasps, gap <= 1e-3,
// per-grasp thread CPU time, median of 5 repetitions, 2-core machine under load):
//   certified Q1: this hull 294 us (p90 674 us, 11 of 1,000 grasps handed to Qhull),
//                 Qhull only 3,391 us (and Qhull stops early on precision: max gap 0.19);
//   certified Q2: this hull 1,522 us (17 handed to Qhull), Qhull only 6,590 us (3 repetitions);
//   for scale, Qhull on linearised cones (Q1): 4 / 8 / 16 edges 463 / 3,368 / 25,206 us.
// The remaining cost is inherent to 6-D hulls: ~500 facets alive at the end (~900 created) for
// ~25 points; per created facet ~400 instructions, per certified facet ~700 (callgrind).
// Qhull stays the fallback and the tests' cross-check.
//
// The certificate (certifiedLower). Let V be the inserted points (all in the exact GWS), c the
// reference point (centroid of the first simplex, so inside conv V), and the alive facets F with
// their computed unit normals n_F (any vectors will do) and d_F = min over F's vertices of
// n_F . v, rounded down. Suppose
//   (1) the facets form a closed pseudomanifold (each ridge in exactly two facets) with a
//       consistent orientation (the two facets induce opposite orientations on their ridge), and
//   (2) every facet is positively oriented as seen from c (det[v_j - c] > 0, checked with a margin
//       far above the rounding error of the elimination), and c lies strictly beneath n_F . x = d_F.
// By (1) and (2) the radial projection from c of the complex onto the sphere of directions is a
// map of degree >= 1, so every ray from c meets some facet simplex F. Take x in
// Q = { x : n_F . x <= d_F for all F } and the facet F met by the ray from c through x, at
// y = c + (x - c) / t. Then n_F . y >= d_F >= n_F . x and n_F . (y - c) > 0 give t <= 1, i.e.
// x in conv(c, F), inside conv V. So Q is inside the GWS, whatever the normals' rounding, and
// s T lies in Q when s h_T(n_F) <= d_F for every facet. Convexity of the complex is not needed
// (it only makes the bound tight); closure, orientation and the vertex offsets are checked.

#include "hull_incremental.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace raygrasp::detail {

namespace {

// |det| must exceed this fraction of the Hadamard bound (product of row norms) for the sign to be
// trusted. Gaussian elimination with partial pivoting on a 6x6 matrix perturbs the rows by a few
// 1e-15 relative (pivot growth <= 32), which moves det by well under 1e-12 of the Hadamard bound.
constexpr double kOrientationMargin = 1e-11;

// Gaussian elimination with partial pivoting of the 6x6 matrix A (row-major, overwritten: upper
// triangle), applied to the right-hand side b too when given. Returns det(A) (0 when singular).
double eliminate(double A[6][6], double* b) {
  double det = 1.0;
  for (int col = 0; col < 6; ++col) {
    int piv = col;
    double best = std::abs(A[col][col]);
    for (int r = col + 1; r < 6; ++r) {
      const double a = std::abs(A[r][col]);
      if (a > best) { best = a; piv = r; }
    }
    if (!(best > 0.0)) return 0.0;
    if (piv != col) {
      for (int k = col; k < 6; ++k) std::swap(A[piv][k], A[col][k]);
      if (b) std::swap(b[piv], b[col]);
      det = -det;
    }
    const double d = A[col][col];
    det *= d;
    const double inv = 1.0 / d;
    for (int r = col + 1; r < 6; ++r) {
      const double f = A[r][col] * inv;
      if (f == 0.0) continue;
      for (int k = col + 1; k < 6; ++k) A[r][k] -= f * A[col][k];
      if (b) b[r] -= f * b[col];
    }
  }
  return det;
}

// Solves A x = (1,...,1) for the 6x6 matrix A (row-major, overwritten). Returns det(A).
double solveOnes(double A[6][6], double x[6]) {
  double b[6] = {1, 1, 1, 1, 1, 1};
  const double det = eliminate(A, b);
  if (det == 0.0) return 0.0;
  for (int r = 5; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < 6; ++k) s -= A[r][k] * x[k];
    x[r] = s / A[r][r];
  }
  return det;
}

// det(A) by elimination with partial pivoting (A overwritten).
double determinant(double A[6][6]) { return eliminate(A, nullptr); }

// Sign (+1 / -1) of the orientation a facet induces on its ridge opposite `slot`:
// (-1)^slot times the parity of the permutation that sorts the remaining five indices.
int inducedSign(const std::array<int, 6>& v, int slot, std::array<int, 5>* sorted) {
  std::array<int, 5> s;
  int n = 0;
  for (int k = 0; k < 6; ++k)
    if (k != slot) s[n++] = v[k];
  int inversions = 0;
  for (int i = 0; i < 5; ++i)
    for (int j = i + 1; j < 5; ++j) inversions += s[i] > s[j];
  if (sorted) {
    *sorted = s;
    std::sort(sorted->begin(), sorted->end());
  }
  return ((inversions + slot) % 2 == 0) ? 1 : -1;
}

}  // namespace

int IncrementalHull6::allocFacet() {
  int i;
  if (!free_.empty()) {
    i = free_.back();
    free_.pop_back();
  } else {
    i = static_cast<int>(facets_.size());
    facets_.emplace_back();
    stamp_.push_back(0);
    visible_.push_back(0);
    dist_.push_back(0.0);
  }
  facets_[i].serial = next_serial_++;
  facets_[i].alive = true;
  stamp_[i] = 0;
  visible_[i] = 0;
  ++num_alive_;
  return i;
}

void IncrementalHull6::freeFacet(int i) {
  facets_[i].alive = false;
  free_.push_back(i);
  --num_alive_;
}

// Plane through the facet's six points: with rows a_j = v_j - c, solve A m = 1, so the plane is
// m . (x - c) = 1 (c is strictly inside, never on it); det(A) > 0 is the positive orientation.
double IncrementalHull6::exactPlane(const std::array<int, 6>& v, Vec6* normal, double* offset,
                                    double* hadamard) const {
  double A[6][6], m[6];
  double h2 = 1.0;
  const double* cp = c_.data();
  for (int j = 0; j < 6; ++j) {
    const double* pj = points_[v[j]].data();
    double sq = 0.0;
    for (int k = 0; k < 6; ++k) {
      A[j][k] = pj[k] - cp[k];
      sq += A[j][k] * A[j][k];
    }
    h2 *= sq;
  }
  *hadamard = std::sqrt(h2);
  const double det = solveOnes(A, m);
  double len2 = 0.0, mc = 0.0;
  for (int k = 0; k < 6; ++k) {
    len2 += m[k] * m[k];
    mc += m[k] * cp[k];
  }
  const double len = std::sqrt(len2);
  if (det == 0.0 || !std::isfinite(len) || !(len > 0.0)) return 0.0;
  for (int k = 0; k < 6; ++k) (*normal)[k] = m[k] / len;
  *offset = (1.0 + mc) / len;
  return det;
}

bool IncrementalHull6::makeFacet(int slot, const std::array<int, 6>& v) {
  Facet& f = facets_[slot];
  f.v = v;
  double hadamard = 0.0;
  const double det = exactPlane(v, &f.normal, &f.offset, &hadamard);
  if (!(det > 0.0)) {
    f.normal.setZero();
    f.offset = std::numeric_limits<double>::infinity();
    return false;
  }
  return true;
}

bool IncrementalHull6::build(const std::vector<Vec6>& pts) {
  points_.clear();
  facets_.clear();
  free_.clear();
  stamp_.clear();
  visible_.clear();
  dist_.clear();
  new_facets_.clear();
  num_alive_ = 0;
  valid_ = false;
  current_stamp_ = 0;
  if (pts.size() < 7) return false;

  // Greedy simplex: the point farthest from the mean, then repeatedly the point farthest from the
  // affine hull of those chosen (Gram-Schmidt residuals).
  Vec6 mean = Vec6::Zero();
  for (const Vec6& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  double extent = 0.0;
  int first = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const double d = (pts[i] - mean).norm();
    if (!std::isfinite(d)) return false;
    if (d > extent) { extent = d; first = static_cast<int>(i); }
  }
  if (!(extent > 0.0)) return false;
  std::vector<int> chosen = {first};
  std::vector<Vec6> basis;
  for (int dim = 0; dim < 6; ++dim) {
    double best = -1.0;
    int arg = -1;
    Vec6 best_res = Vec6::Zero();
    for (size_t i = 0; i < pts.size(); ++i) {
      Vec6 r = pts[i] - pts[first];
      for (const Vec6& b : basis) r -= b.dot(r) * b;
      for (const Vec6& b : basis) r -= b.dot(r) * b;  // twice is enough (Kahan)
      const double n = r.norm();
      if (n > best) { best = n; arg = static_cast<int>(i); best_res = r; }
    }
    if (!(best > 1e-9 * extent)) return false;  // not full-dimensional at this precision
    chosen.push_back(arg);
    basis.push_back(best_res / best);
  }
  c_.setZero();
  for (int i : chosen) {
    points_.push_back(pts[i]);
    c_ += pts[i];
  }
  c_ /= 7.0;
  scale_ = 0.0;
  for (const Vec6& p : points_) scale_ = std::max(scale_, (p - c_).norm());
  margin_ = 1e-12 * scale_;

  // Seven facets; facet j omits simplex vertex j, its slot k opposite vertex m faces facet m.
  std::array<int, 7> fid;
  for (int j = 0; j < 7; ++j) fid[j] = allocFacet();
  for (int j = 0; j < 7; ++j) {
    std::array<int, 6> v, owner;
    int n = 0;
    for (int m = 0; m < 7; ++m)
      if (m != j) { v[n] = m; owner[n] = m; ++n; }
    if (!makeFacet(fid[j], v)) {
      std::swap(v[0], v[1]);
      std::swap(owner[0], owner[1]);
      if (!makeFacet(fid[j], v)) return false;
    }
    for (int k = 0; k < 6; ++k) facets_[fid[j]].nb[k] = fid[owner[k]];
  }
  valid_ = true;
  if (!checkComplex()) {
    valid_ = false;
    return false;
  }

  std::vector<char> used(pts.size(), 0);
  for (int i : chosen) used[i] = 1;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (used[i]) continue;
    int arg = -1;
    double best = margin_;
    for (int f = 0; f < static_cast<int>(facets_.size()); ++f) {
      if (!facets_[f].alive) continue;
      const double d = distance(f, pts[i]);
      if (d > best) { best = d; arg = f; }
    }
    if (arg < 0) continue;  // inside (or on) the current hull
    if (add(pts[i], arg) == AddStatus::Failed) return false;
  }
  new_facets_.clear();
  for (int f = 0; f < static_cast<int>(facets_.size()); ++f)
    if (facets_[f].alive) new_facets_.push_back(f);
  return true;
}

IncrementalHull6::AddStatus IncrementalHull6::add(const Vec6& p, int f0) {
  if (!valid_) return AddStatus::Failed;
  if (f0 < 0 || f0 >= static_cast<int>(facets_.size()) || !facets_[f0].alive) return AddStatus::NotBeyond;
  if (!p.allFinite()) {
    valid_ = false;
    return AddStatus::Failed;
  }
  if (!(distance(f0, p) > margin_)) return AddStatus::NotBeyond;

  // Visible facets: connected (in exact arithmetic) and containing f0.
  const unsigned cur = ++current_stamp_;
  stack_.assign(1, f0);
  stamp_[f0] = cur;
  visible_[f0] = 1;
  dist_[f0] = distance(f0, p);
  visible_list_.clear();
  while (!stack_.empty()) {
    const int f = stack_.back();
    stack_.pop_back();
    visible_list_.push_back(f);
    for (int k = 0; k < 6; ++k) {
      const int nb = facets_[f].nb[k];
      if (stamp_[nb] == cur) continue;
      stamp_[nb] = cur;
      const double d = distance(nb, p);
      dist_[nb] = d;
      const bool vis = d > margin_;
      visible_[nb] = vis;
      if (vis) stack_.push_back(nb);
    }
  }
  if (static_cast<int>(visible_list_.size()) >= num_alive_) {  // c itself would be visible
    valid_ = false;
    return AddStatus::Failed;
  }

  const int pid = static_cast<int>(points_.size());
  points_.push_back(p);
  new_facets_.clear();
  ridges_.clear();
  bool ok = true;
  for (const int f : visible_list_) {
    for (int k = 0; k < 6; ++k) {
      const int nb = facets_[f].nb[k];
      if (stamp_[nb] == cur && visible_[nb]) continue;
      std::array<int, 6> v = facets_[f].v;
      v[k] = pid;
      const int g = allocFacet();  // may reallocate facets_: no references kept across it
      // G's plane is in the pencil of F's and N's planes (all three contain the ridge) and
      // passes through p: pi_G = pi_F(p) pi_N - pi_N(p) pi_F, a few flops instead of an
      // elimination. Under heavy cancellation (F, N, G nearly coplanar) eliminate instead. The
      // certificate recomputes every surviving plane by elimination, so this only steers.
      {
        const double a = dist_[f], b = dist_[nb];
        const Facet& F = facets_[f];
        const Facet& N = facets_[nb];
        Facet& G = facets_[g];
        G.v = v;
        Vec6 n = a * N.normal - b * F.normal;
        double d = a * N.offset - b * F.offset;
        const double len = n.norm();
        if (len > 1e-6 * (std::abs(a) + std::abs(b)) && std::isfinite(len)) {
          G.normal = n / len;
          G.offset = d / len;
          if (!(G.normal.dot(c_) < G.offset)) ok = false;
        } else if (!makeFacet(g, v)) {
          ok = false;
        }
      }
      facets_[g].nb[k] = nb;
      int replaced = 0;
      for (int m = 0; m < 6; ++m)
        if (facets_[nb].nb[m] == f) {
          facets_[nb].nb[m] = g;
          ++replaced;
        }
      if (replaced != 1) ok = false;
      new_facets_.push_back(g);
      // Ridges of G through p, keyed by their other four vertices. p is the newest, largest index.
      // With r_j the rank of v[j] among the six, the orientation G induces on the ridge opposite
      // slot j is parity(v) * (-1)^r_j (removing v[j] changes the inversion count by j + r_j mod 2,
      // and the boundary sign is (-1)^j).
      int rank[6] = {0, 0, 0, 0, 0, 0}, inversions = 0;
      for (int i = 0; i < 6; ++i)
        for (int j = i + 1; j < 6; ++j) {
          if (v[i] < v[j]) ++rank[j];
          else { ++rank[i]; ++inversions; }
        }
      std::array<int, 6> sorted;
      for (int j = 0; j < 6; ++j) sorted[rank[j]] = v[j];  // sorted[5] == pid
      const int parity = (inversions % 2 == 0) ? 1 : -1;
      for (int j = 0; j < 6; ++j) {
        if (j == k) continue;
        RidgeKey r;
        int n = 0;
        for (int m = 0; m < 5; ++m)
          if (m != rank[j]) r.key[n++] = sorted[m];
        r.facet = g;
        r.slot = j;
        r.sign = (rank[j] % 2 == 0) ? parity : -parity;
        ridges_.push_back(r);
      }
    }
  }
  for (const int f : visible_list_) freeFacet(f);
  if (!ok || new_facets_.empty()) {
    valid_ = false;
    return AddStatus::Failed;
  }
  // Ridges through p pair up the new facets: each must appear exactly twice, with opposite
  // induced orientations (the visible region was a ball). Paired through a small hash table.
  size_t cap = 16;
  while (cap < 2 * ridges_.size()) cap <<= 1;
  table_.assign(cap, -1);
  size_t unmatched = 0;
  for (int i = 0; i < static_cast<int>(ridges_.size()); ++i) {
    const RidgeKey& r = ridges_[i];
    std::uint64_t h = 1469598103934665603ull;
    for (int x : r.key) h = (h ^ static_cast<std::uint64_t>(x)) * 1099511628211ull;
    size_t at = static_cast<size_t>(h ^ (h >> 29)) & (cap - 1);
    bool paired = false;
    while (table_[at] >= 0) {
      const int j = table_[at];
      if (ridges_[j].facet >= 0 && ridges_[j].key == r.key) {
        const RidgeKey& o = ridges_[j];
        if (r.sign == o.sign) {  // the same induced orientation: not a consistently oriented cone
          valid_ = false;
          return AddStatus::Failed;
        }
        facets_[r.facet].nb[r.slot] = o.facet;
        facets_[o.facet].nb[o.slot] = r.facet;
        ridges_[j].facet = -1;  // consumed: a third copy would stay unmatched
        paired = true;
        --unmatched;
        break;
      }
      at = (at + 1) & (cap - 1);
    }
    if (!paired) {
      table_[at] = i;
      ++unmatched;
    }
  }
  if (unmatched != 0) {
    valid_ = false;
    return AddStatus::Failed;
  }
  return AddStatus::Added;
}

bool IncrementalHull6::certifyFacet(const Facet& f, Vec6* normal, double* d_lo) const {
  // Orientation: det[v_j - c] > 0 with a margin far above the elimination's rounding.
  double A[6][6];
  double h2 = 1.0;
  const double* cp = c_.data();
  for (int j = 0; j < 6; ++j) {
    const double* pj = points_[f.v[j]].data();
    double sq = 0.0;
    for (int k = 0; k < 6; ++k) {
      A[j][k] = pj[k] - cp[k];
      sq += A[j][k] * A[j][k];
    }
    h2 *= sq;
  }
  if (!(determinant(A) > kOrientationMargin * std::sqrt(h2))) return false;
  // The working normal (any vector would keep the bound valid; an accurate one keeps it tight).
  *normal = f.normal;
  double d = std::numeric_limits<double>::infinity();
  double vmax = 0.0;
  for (int j = 0; j < 6; ++j) {
    const Vec6& v = points_[f.v[j]];
    d = std::min(d, normal->dot(v));
    vmax = std::max(vmax, v.norm());
  }
  // A 6-term dot product with |n| ~ 1 is off by at most ~7e-16 |v|.
  *d_lo = d - 2e-15 * vmax;
  const double nc = normal->dot(c_) + 2e-15 * c_.norm();
  return std::isfinite(*d_lo) && *d_lo > nc && std::abs(normal->norm() - 1.0) < 1e-9;
}

bool IncrementalHull6::checkComplex() const {
  if (!valid_) return false;
  for (int fi = 0; fi < static_cast<int>(facets_.size()); ++fi) {
    const Facet& f = facets_[fi];
    if (!f.alive) continue;
    for (int k = 0; k < 6; ++k) {
      const int ni = f.nb[k];
      if (ni < 0 || ni >= static_cast<int>(facets_.size()) || !facets_[ni].alive) return false;
      const Facet& n = facets_[ni];
      int back = -1, count = 0;
      for (int m = 0; m < 6; ++m)
        if (n.nb[m] == fi) { back = m; ++count; }
      if (count != 1) return false;
      std::array<int, 5> a, b;
      const int sa = inducedSign(f.v, k, &a);
      const int sb = inducedSign(n.v, back, &b);
      if (a != b || sa == sb) return false;
    }
  }
  return true;
}

double IncrementalHull6::maxOutsideDistance() const {
  double worst = -std::numeric_limits<double>::infinity();
  for (int f = 0; f < static_cast<int>(facets_.size()); ++f) {
    if (!facets_[f].alive) continue;
    for (const Vec6& p : points_) worst = std::max(worst, distance(f, p));
  }
  return worst;
}

}  // namespace raygrasp::detail

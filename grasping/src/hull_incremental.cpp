// A small incremental 6-D convex hull (beneath-beyond) for the certified evaluator.
//
// Why not Qhull here. The refinement adds one point at a time beyond a known facet and needs the
// facet that binds after each step. Qhull's qh_addpoint merges facets (qh_premerge /
// qh_mergecycle_all / qh_mergesimplex) and the caller would scan Qhull's whole facet list per step.
// Here facets stay simplicial (no merging; a numerical doubt is reported instead and the caller
// falls back to Qhull), the visible set is found from the known facet, and the caller keeps one key
// per facet slot. The passes whose outcome is data (which neighbours are fresh or visible, how many
// horizon slots a dying facet has, whether a slot was paired from its other end) are selects and
// fixed-count loops, and the pairing walks skip the test on their first crossing, because
// mispredicted branches are what these loops cost. Speed figures: README (bench_quality).
// Qhull stays the fallback and the tests' cross-check.
//
// The certificate (certifiedLower). Let V be the inserted points (all in the exact GWS), c the
// reference point (centroid of the first simplex, so inside conv V), and the alive facets F with
// their computed unit normals n_F (any vectors will do) and d_F = min over F's vertices of
// n_F . v, rounded down. Suppose
//   (1) the facets, each oriented by its vertex order, form a cycle: every ridge slot of every
//       facet is paired with one slot of another facet on the same five vertices, the two
//       inducing opposite orientations (kept by construction in add: the pairing walk and the
//       direct pairs of new facets on one dying facet; checkComplex tests it, it is not
//       re-checked at certification),
//   (2) c lies strictly beneath every n_F . x = d_F (so c is on no facet), and
//   (3) the radial projection from c of the complex onto the sphere of directions has degree
//       >= 1. The degree is counted along one ray r from c (prepareRay): r goes through the
//       centroid of a fat facet F0 (its det[v_j - c] is far above the elimination's rounding,
//       enough that r provably meets F0 inside), and every other facet is either proven missed
//       by a cheap test (a w with w . r <= 0 < w . (v_j - c) for its six vertices, w = n_F
//       tilted towards -r or towards -n_F0, all with rounding bounds; nearly every facet) or
//       proven positively oriented (det[v_j - c] > 0 with the margin, long double for slivers). A regular direction
//       next to r then meets F0 (+1) and possibly some of the positively oriented facets (+1 each) and nothing else:
//       degree >= 1.
// A map of degree >= 1 is onto, so every ray from c meets some facet simplex F. Take x in
// Q = { x : n_F . x <= d_F for all F } and the facet F met by the ray from c through x, at
// y = c + (x - c) / t. Then n_F . y >= d_F >= n_F . x and n_F . (y - c) > 0 give t <= 1, i.e.
// x in conv(c, F), inside conv V. So Q is inside the GWS, whatever the normals' rounding, and
// s T lies in Q when s h_T(n_F) <= d_F for every facet. Neither convexity nor the orientation of
// every facet is needed (they make the bound tight and the count simple); the one-ray degree
// count and the vertex offsets are checked at certification, closure holds by construction.

#include "hull_incremental.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace raygrasp::detail {

namespace {

// |det| must exceed this fraction of the Hadamard bound (product of row norms) for the sign to be
// trusted. Gaussian elimination with partial pivoting on a 6x6 matrix perturbs the rows by a few
// 1e-15 relative (pivot growth <= 32), which moves det by well under 1e-12 of the Hadamard bound.
// The margin is ~1e5 unit roundoffs; a facet that misses it in double is re-tested in long double
// with the margin scaled by that type's unit roundoff (sound whatever long double is).
constexpr double kOrientationMargin = 1e-11;

// One column of Gaussian elimination with partial pivoting (rows swapped by pointer, `perm`
// tracks them for the right-hand side b). Constant trip counts: the compiler unrolls it fully.
template <class T, int C, bool kRhs>
bool eliminateColumn(T** row, int* perm, T* det, T* b) {
  int piv = C;
  T best = std::abs(row[C][C]);
  for (int r = C + 1; r < 6; ++r) {
    const T a = std::abs(row[r][C]);
    piv = a > best ? r : piv;
    best = a > best ? a : best;
  }
  if (!(best > 0)) return false;
  if (piv != C) {
    std::swap(row[piv], row[C]);
    if (kRhs) std::swap(perm[piv], perm[C]);
    *det = -*det;
  }
  const T* __restrict pr = row[C];
  const T d = pr[C];
  *det *= d;
  const T inv = 1 / d;
  for (int r = C + 1; r < 6; ++r) {
    T* __restrict rr = row[r];
    const T f = rr[C] * inv;
    if constexpr (C < 5) {  // rr[C+1..5] -= f * pr[C+1..5], as one vectorised fixed-size segment
      Eigen::Map<Eigen::Matrix<T, 5 - C, 1>, Eigen::Unaligned> dst(rr + C + 1);
      Eigen::Map<const Eigen::Matrix<T, 5 - C, 1>, Eigen::Unaligned> src(pr + C + 1);
      dst -= f * src;
    }
    if (kRhs) b[perm[r]] -= f * b[perm[C]];
  }
  if constexpr (C < 5) return eliminateColumn<T, C + 1, kRhs>(row, perm, det, b);
  return true;
}

// Gaussian elimination with partial pivoting of the 6x6 matrix A (row-major, overwritten; row[i]
// points at the i-th row of the upper triangle), applied to the right-hand side b too when given
// (b returned in row order). Returns det(A) (0 when singular).
template <class T>
T eliminate(T A[6][6], T* b, T** row) {
  for (int i = 0; i < 6; ++i) row[i] = A[i];
  int perm[6] = {0, 1, 2, 3, 4, 5};
  T det = 1;
  if (!b) return eliminateColumn<T, 0, false>(row, perm, &det, nullptr) ? det : T(0);
  if (!eliminateColumn<T, 0, true>(row, perm, &det, b)) return 0;
  T pb[6];
  for (int i = 0; i < 6; ++i) pb[i] = b[perm[i]];
  for (int i = 0; i < 6; ++i) b[i] = pb[i];
  return det;
}

// Solves A x = (1,...,1) for the 6x6 matrix A (row-major, overwritten). Returns det(A).
double solveOnes(double A[6][6], double x[6]) {
  double b[6] = {1, 1, 1, 1, 1, 1};
  double* row[6];
  const double det = eliminate(A, b, row);
  if (det == 0.0) return 0.0;
  for (int r = 5; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < 6; ++k) s -= row[r][k] * x[k];
    x[r] = s / row[r][r];
  }
  return det;
}

// det(A) by elimination with partial pivoting (A overwritten).
template <class T>
T determinant(T A[6][6]) {
  T* row[6];
  return eliminate<T>(A, nullptr, row);
}

// The slot of vertex `x` in v (-1 if absent): the walk's inner search, two overlapping 4-lane
// compares where SSE2 is there (always on x86-64).
inline int slotOf(const std::array<int, 6>& v, int x) {
#if defined(__SSE2__)
  const __m128i key = _mm_set1_epi32(x);
  const int lo = _mm_movemask_ps(
      _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(v.data())), key)));
  const int hi = _mm_movemask_ps(
      _mm_castsi128_ps(_mm_cmpeq_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(v.data() + 2)), key)));
  const int mask = lo | (hi << 2);
  return mask ? __builtin_ctz(static_cast<unsigned>(mask)) : -1;
#else
  for (int m = 0; m < 6; ++m)
    if (v[m] == x) return m;
  return -1;
#endif
}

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

void IncrementalHull6::growSlots(int fresh) {
  // Slots are kept across builds, so this is rare.
  const size_t need = static_cast<size_t>(num_slots_) + static_cast<size_t>(fresh);
  // Each buffer is checked on its own: a resize that throws must not leave them out of step for
  // the next evaluation on this thread (the hull is thread_local).
  if (need > facets_.size()) facets_.resize(need + need / 2 + 64);
  if (free_.size() < facets_.size() + 1) free_.resize(facets_.size() + 1);
}

inline int IncrementalHull6::takeSlot() {
  // A freed slot if there is one, else the next unused one (growSlots made room); free_[0] is a
  // dummy so that the choice is a select, not a branch (which of the two is data the predictor
  // cannot learn).
  const bool reuse = num_free_ > 0;
  const int i = reuse ? free_[num_free_] : num_slots_;
  num_free_ -= static_cast<int>(reuse);
  num_slots_ += static_cast<int>(!reuse);
  Facet& f = facets_[i];
  f.serial = next_serial_++;
  f.alive = true;
  f.stamp = 0;
  f.visible = false;
  ++num_alive_;
  return i;
}

int IncrementalHull6::allocFacet() {
  growSlots(1);
  return takeSlot();
}

void IncrementalHull6::freeFacet(int i) {
  facets_[i].alive = false;
  free_[++num_free_] = i;  // free_ has a slot per facet slot, plus the dummy
  --num_alive_;
}

// Plane through the facet's six points: with rows a_j = v_j - c, solve A m = 1, so the plane is
// m . (x - c) = 1 (c is strictly inside, never on it); det(A) > 0 is the positive orientation.
double IncrementalHull6::exactPlane(const std::array<int, 6>& v, Vec6* normal, double* offset, double* hadamard) const {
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
  rel_.clear();
  rel2_.clear();
  norm_.clear();
  // Facet slots are kept across builds (no per-grasp construction); only num_slots_ are in use.
  num_slots_ = 0;
  num_free_ = 0;
  if (facets_.size() < 512) facets_.resize(512);
  free_.resize(facets_.size() + 1);
  new_facets_.clear();
  num_removed_ = 0;
  num_alive_ = 0;
  next_serial_ = 1;  // serials only order facets within one build (add's "new in this add")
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
    if (d > extent) {
      extent = d;
      first = static_cast<int>(i);
    }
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
      if (n > best) {
        best = n;
        arg = static_cast<int>(i);
        best_res = r;
      }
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
  c_norm_ = c_.norm();
  for (const Vec6& p : points_) notePoint(p);

  // Seven facets; facet j omits simplex vertex j, its slot k opposite vertex m faces facet m.
  // The boundary of the simplex [0..6] is sum_j (-1)^j [0..^j..6]: the facets form a consistently
  // oriented cycle iff (swapped_j xor j odd) is the same for all j (checked instead of the general
  // checkComplex).
  std::array<int, 7> fid;
  for (int j = 0; j < 7; ++j) fid[j] = allocFacet();
  int parity = -1;
  for (int j = 0; j < 7; ++j) {
    std::array<int, 6> v, owner;
    int n = 0;
    for (int m = 0; m < 7; ++m)
      if (m != j) {
        v[n] = m;
        owner[n] = m;
        ++n;
      }
    bool swapped = false;
    if (!makeFacet(fid[j], v)) {
      std::swap(v[0], v[1]);
      std::swap(owner[0], owner[1]);
      swapped = true;
      if (!makeFacet(fid[j], v)) return false;
    }
    const int pj = static_cast<int>(swapped) ^ (j & 1);
    if (parity >= 0 && pj != parity) return false;
    parity = pj;
    for (int k = 0; k < 6; ++k) facets_[fid[j]].nb[k] = fid[owner[k]];
  }
  for (int j = 0; j < 7; ++j)
    for (int k = 0; k < 6; ++k) {
      const Facet& N = facets_[facets_[fid[j]].nb[k]];
      int back = 0;
      while (back < 5 && N.nb[back] != fid[j]) ++back;
      facets_[fid[j]].nbs[k] = static_cast<signed char>(back);
    }
  valid_ = true;

  std::vector<char> used(pts.size(), 0);
  for (int i : chosen) used[i] = 1;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (used[i]) continue;
    int arg = -1;
    double best = margin_;
    for (int f = 0; f < num_slots_; ++f) {
      if (!facets_[f].alive) continue;
      const double d = distance(f, pts[i]);
      if (d > best) {
        best = d;
        arg = f;
      }
    }
    if (arg < 0) continue;  // inside (or on) the current hull
    if (add(pts[i], arg) == AddStatus::Failed) return false;
  }
  new_facets_.clear();
  num_removed_ = 0;
  for (int f = 0; f < num_slots_; ++f)
    if (facets_[f].alive) new_facets_.push_back(f);
  return true;
}

IncrementalHull6::AddStatus IncrementalHull6::add(const Vec6& p, int f0) {
  if (!valid_) return AddStatus::Failed;
  if (f0 < 0 || f0 >= num_slots_ || !facets_[f0].alive) return AddStatus::NotBeyond;
  if (!p.allFinite()) {
    valid_ = false;
    return AddStatus::Failed;
  }
  if (!(distance(f0, p) > margin_)) return AddStatus::NotBeyond;

  // Visible facets: connected (in exact arithmetic) and containing f0. Branch-free search: every
  // neighbour's distance is evaluated (a facet met again gets the same value, kept unchanged) and
  // pushed only when first met and visible; whether a neighbour is fresh or visible is data that
  // no branch predictor can learn.
  const unsigned cur = ++current_stamp_;
  const size_t slots = facets_.size();
  if (stack_.size() < slots + 1) stack_.resize(slots + 1);
  if (visible_list_.size() < slots + 1) visible_list_.resize(slots + 1);
  int* const stack = stack_.data();
  int* const vlist = visible_list_.data();
  int top = 0, nvis = 0;
  stack[top++] = f0;
  facets_[f0].stamp = cur;
  facets_[f0].visible = true;
  facets_[f0].dist = distance(f0, p);
  const double margin = margin_;
  while (top > 0) {
    const int f = stack[--top];
    vlist[nvis++] = f;
    for (int k = 0; k < 6; ++k) {
      const int nb = facets_[f].nb[k];
      Facet& N = facets_[nb];
      const bool fresh = N.stamp != cur;
      // The same expression as distance(): a facet met again gets the same bits.
      const double d = N.normal.dot(p) - N.offset;
      const bool vis = d > margin;
      // Only the first meeting sets the flags (a later one gives the same bits anyway): the
      // visible list's membership is read off them, so they must never change once pushed.
      N.stamp = cur;
      N.dist = fresh ? d : N.dist;
      N.visible = fresh ? vis : N.visible;
      stack[top] = nb;
      top += static_cast<int>(fresh & vis);
    }
  }
  if (nvis >= num_alive_) {  // c itself would be visible
    valid_ = false;
    return AddStatus::Failed;
  }

  const int pid = static_cast<int>(points_.size());
  points_.push_back(p);
  notePoint(p);
  const unsigned first_new = next_serial_;  // facets with a serial >= this are new in this add
  bool ok = true;
  // Flat passes with fixed inner trip counts (the number of horizon slots per dying facet varies
  // unpredictably, so loops over them mispredict). A: the horizon slots (the neighbour across is
  // not visible), listed per dying facet in slot order.
  if (hz_.size() < 6 * static_cast<size_t>(nvis) + 1) hz_.resize(6 * static_cast<size_t>(nvis) + 1);
  // Each checked on its own, so a resize that throws leaves no buffer shorter than its size test.
  const size_t nv = static_cast<size_t>(nvis);
  if (hmask_.size() < nv) hmask_.resize(nv);
  if (hcount_.size() < nv) hcount_.resize(nv);
  if (hmade_.size() < nv) hmade_.resize(nv);
  int* const hz = hz_.data();
  int nnew = 0;
  for (int vi = 0; vi < nvis; ++vi) {
    const Facet& F = facets_[vlist[vi]];
    unsigned horizon = 0;
    for (int k = 0; k < 6; ++k) {
      const Facet& N = facets_[F.nb[k]];
      horizon |= static_cast<unsigned>(!((N.stamp == cur) & N.visible)) << k;
    }
    hmask_[vi] = static_cast<unsigned char>(horizon);
    hmade_[vi].fill(-1);
    const int first = nnew;
    for (int k = 0; k < 6; ++k) {
      hz[nnew] = vi << 3 | k;
      nnew += static_cast<int>((horizon >> k) & 1u);
    }
    hcount_[vi] = nnew - first;
  }
  if (nnew == 0) {
    valid_ = false;
    return AddStatus::Failed;
  }
  // B: one new facet per horizon slot, G = F with v_k -> p.
  new_facets_.resize(nnew);
  growSlots(nnew);  // room for all of them: no reallocation below
  for (int i = 0; i < nnew; ++i) {
    const int vi = hz[i] >> 3, k = hz[i] & 7;
    const int f = vlist[vi];
    const int nb = facets_[f].nb[k];
    const int g = takeSlot();
    Facet& G = facets_[g];
    const Facet& F = facets_[f];
    Facet& N = facets_[nb];
    G.v = F.v;
    G.v[k] = pid;  // F's vertex order with p in slot k: G induces F's orientation on the ridge
    G.nb[k] = nb;  // the other slots: pass C
    // G's plane is in the pencil of F's and N's planes (all three contain the ridge) and
    // passes through p: pi_G = pi_F(p) pi_N - pi_N(p) pi_F, a few flops instead of an
    // elimination. Under heavy cancellation (F, N, G nearly coplanar) eliminate instead. The
    // certificate does not trust these planes (see certifiedLower); they only steer.
    const double a = F.dist, b = N.dist;
    const Vec6 n = a * N.normal - b * F.normal;
    const double len = n.norm();
    if (len > 1e-6 * (std::abs(a) + std::abs(b)) && std::isfinite(len)) {
      G.normal = n / len;
      G.offset = (a * N.offset - b * F.offset) / len;
      if (!(G.normal.dot(c_) < G.offset)) ok = false;
    } else if (!makeFacet(g, G.v)) {
      ok = false;
    }
    // N's slot back to F (mutual by every update) now leads to G.
    const int m = F.nbs[k];
    if (N.nb[m] != f) ok = false;
    N.nb[m] = g;
    N.nbs[m] = static_cast<signed char>(k);
    G.nbs[k] = static_cast<signed char>(m);
    // F is dying: its slot k now leads to the new facet, which the pairing walk below uses.
    facets_[f].nb[k] = g;
    new_facets_[i] = g;
    hmade_[vi][k] = g;
  }
  if (!ok) {
    for (int vi = 0; vi < nvis; ++vi) freeFacet(vlist[vi]);
    valid_ = false;
    return AddStatus::Failed;
  }
  // C: new facets on two horizon ridges of the same dying facet F (slots k, j) share the ridge
  // F - {v_k, v_j} + p: the pairing walk below would end after one step (F's slot j leads to G_j
  // directly), so pair them here, without a branch: G_k's slot j faces G_j's slot k.
  size_t paired = 0;  // slots through p assigned; all of them when it reaches 5 per new facet
  for (int i = 0; i < nnew; ++i) {
    const int vi = hz[i] >> 3, k = hz[i] & 7;
    Facet& G = facets_[new_facets_[i]];
    const int across = G.nb[k];
    const signed char back = G.nbs[k];
    G.nb = hmade_[vi];  // G_j on F's horizon slots j, -1 on the others (paired by the walks)
    G.nb[k] = across;
    G.nbs.fill(static_cast<signed char>(k));
    G.nbs[k] = back;
    paired += static_cast<size_t>(hcount_[vi] - 1);
  }
  // D: the other ridges through p pair new facets of different dying facets. G = F with v_k -> p;
  // its ridge opposite slot j is S + p with S = F minus {v_j, v_k}. Walk around S through the
  // visible facets, away from F's invisible neighbour: cross F's ridge opposite v_j, then in each
  // next facet the ridge opposite the vertex shared with the previous one, until the crossing
  // leads to a new facet G' (built on the horizon ridge where the walk leaves the visible set);
  // G' pairs with G across S + p.
  // Orientation: every facet containing S is [S x y] up to sign, an edge x -> y of the link of S,
  // and consistent orientation makes these edges a directed cycle. The walk follows it from
  // G = (v_j -> p) to G' = (p -> b), so G and G' induce opposite orientations on S + p, and G and
  // N do on F's old ridge (G keeps F's order). The new complex stays a consistently oriented
  // cycle whatever the visible set looks like; what is checked here is that the walks end and
  // that the pairing is mutual, once per slot.
  const int max_steps = nvis + 2;
  for (int i = 0; i < nnew && ok; ++i) {
    const int g = new_facets_[i];
    const int vi = hz[i] >> 3, k = hz[i] & 7;
    const int f = vlist[vi];
    for (unsigned rest = ~static_cast<unsigned>(hmask_[vi]) & 63u; rest && ok; rest &= rest - 1) {
      const int j = __builtin_ctz(rest);
      if (facets_[g].nb[j] >= 0) continue;  // paired from the other end
      // x: the facet reached; sx / so: the slots in x of `cross` (the vertex whose opposite ridge
      // is crossed next) and `other` (the remaining vertex of x outside S). The first crossing
      // leads to a visible facet (j is not a horizon slot of F) and is taken without a test:
      // ~80 % of the walks end at the next one, a branch then easy to predict.
      int x = f, sx = j, so = k;
      int partner = -1, partner_slot = -1;
      for (int step = 0; step < max_steps; ++step) {
        const int y = facets_[x].nb[sx];
        const Facet& Y = facets_[y];
        if (step > 0) {
          if (Y.alive && Y.serial >= first_new) {  // a new facet: x with `cross` -> p
            partner = y;
            partner_slot = so;
            break;
          }
          if (!(Y.stamp == cur && Y.visible)) break;  // neither visible nor new: no valid walk
        }
        // In y the shared ridge is opposite its vertex outside x (the next `other`); the next
        // ridge to cross is the one opposite x's `other`.
        const int keep = facets_[x].v[so];
        const int t = facets_[x].nbs[sx];  // Y.nb[t] == x (kept mutual by every update)
        const int s_keep = slotOf(Y.v, keep);
        if (s_keep < 0 || t == s_keep) break;
        x = y;
        sx = s_keep;
        so = t;
      }
      if (partner < 0 || partner == g) {
        ok = false;
        break;
      }
      Facet& P = facets_[partner];
      if (P.nb[partner_slot] >= 0) {
        ok = false;
        break;
      }  // assignments are mutual: taken = a clash
      facets_[g].nb[j] = partner;
      facets_[g].nbs[j] = static_cast<signed char>(partner_slot);
      P.nb[partner_slot] = g;
      P.nbs[partner_slot] = static_cast<signed char>(j);
      paired += 2;
    }
  }
  num_removed_ = nvis;
  for (int vi = 0; vi < nvis; ++vi) freeFacet(vlist[vi]);
  if (paired != 5 * new_facets_.size()) ok = false;
  if (!ok) {
    valid_ = false;
    return AddStatus::Failed;
  }
  return AddStatus::Added;
}

void IncrementalHull6::notePoint(const Vec6& p) {
  rel_.push_back(p - c_);
  rel2_.push_back(rel_.back().squaredNorm());
  norm_.push_back(std::sqrt(p.squaredNorm()));  // |p|: max of these = sqrt of the max of |p|^2, bit for bit
}

bool IncrementalHull6::positiveOrientation(const Facet& f, double* ratio) const {
  // det[v_j - c] > 0 with a margin far above the elimination's rounding. The rows v_j - c are the
  // ones stored at insertion (the same rounded differences every time).
  *ratio = 0.0;
  double A[6][6];
  double h2 = 1.0;
  for (int j = 0; j < 6; ++j) {
    const double* r = rel_[f.v[j]].data();
    for (int k = 0; k < 6; ++k) A[j][k] = r[k];
    h2 *= rel2_[f.v[j]];
  }
  // The Hadamard bound of the stored rows, up to a relative 1e-14 (covered by the margin).
  const double hadamard = std::sqrt(h2);
  const double det = determinant(A);
  if (det > kOrientationMargin * hadamard) {
    *ratio = det / hadamard;
    return true;
  }
  if (!(det > 0.0) || std::numeric_limits<long double>::epsilon() >= std::numeric_limits<double>::epsilon())
    return false;
  // A thin but genuine sliver (refinement puts points close together): the same elimination in
  // long double, whose rounding is eps_ld / eps_d times smaller, with the margin scaled alike.
  long double L[6][6];
  const double* cp = c_.data();
  for (int j = 0; j < 6; ++j) {
    const Vec6& p = points_[f.v[j]];
    for (int k = 0; k < 6; ++k) L[j][k] = static_cast<long double>(p[k]) - static_cast<long double>(cp[k]);
  }
  const long double ratio_ld = std::numeric_limits<long double>::epsilon() / std::numeric_limits<double>::epsilon();
  return determinant(L) > static_cast<long double>(kOrientationMargin) * ratio_ld * static_cast<long double>(hadamard);
}

bool IncrementalHull6::prepareRay() const {
  // F0 must be met inside by the ray r = mean of its rows a_j = v_j - c (as rounded). The exact
  // mean differs from r by |e| <= 2e-15 max|a_j|; by Cramer the ray's barycentric coordinates in
  // F0 are (det A / 6 + det(A with row j -> e)) / det A, positive when
  // det A > 6 |e| prod_{i != j} |a_i|, i.e. det / Hadamard > 1.2e-14 max|a| / min|a|. The exact
  // det is within 2e-12 Hadamard of the computed one (see kOrientationMargin).
  ray_facet_ = -1;
  int tried = 0;
  for (int i = 0; i < num_slots_ && tried < 16; ++i) {
    const Facet& F = facets_[i];
    if (!F.alive) continue;
    ++tried;
    double ratio = 0.0;
    if (!positiveOrientation(F, &ratio)) continue;
    Vec6 r = Vec6::Zero();
    double amax = 0.0, amin = std::numeric_limits<double>::infinity();
    for (int j = 0; j < 6; ++j) {
      r += rel_[F.v[j]];
      const double a = std::sqrt(rel2_[F.v[j]]);
      amax = std::max(amax, a);
      amin = std::min(amin, a);
    }
    if (!(amin > 0.0) || !(ratio > 2e-12 + 1.3e-14 * amax / amin)) continue;
    ray_ = r / 6.0;  // the exact ray is this rounded vector; what is bounded is its distance to the mean
    ray_facet_ = i;
    break;
  }
  // The tilt of the second miss test (rayMisses): F0's normal, which r crosses from below.
  return ray_facet_ >= 0 && setRay(ray_, &facets_[ray_facet_].normal);
}

bool IncrementalHull6::setRay(const Vec6& r, const Vec6* tilt) const {
  ray_ = r;
  ray_norm_ = ray_.norm();
  ray_r2_lo_ = ray_.squaredNorm() * (1.0 - 1e-15);
  if (!(ray_r2_lo_ > 0.0) || !std::isfinite(ray_norm_)) return false;
  // r . a_k for the exact a_k = p_k - c: the stored row is within 1.2e-16 |a_k| of it and the
  // 6-term dot product within 7e-16 |r| |row|; 2e-15 covers both.
  ray_dot_hi_.resize(points_.size());
  for (size_t k = 0; k < points_.size(); ++k)
    ray_dot_hi_[k] = std::max(0.0, ray_.dot(rel_[k]) + 2e-15 * ray_norm_ * std::sqrt(rel2_[k]));
  // The same bounds for the tilt q, and q . r rounded down (the test needs q . r > 0).
  has_tilt_ = false;
  if (tilt) {
    const double q_norm = tilt->norm();
    tilt_r_lo_ = tilt->dot(ray_) - 2e-15 * q_norm * ray_norm_;
    if (tilt_r_lo_ > 0.0 && std::isfinite(q_norm)) {
      has_tilt_ = true;
      tilt_dot_hi_.resize(points_.size());
      for (size_t k = 0; k < points_.size(); ++k)
        tilt_dot_hi_[k] = std::max(0.0, tilt->dot(rel_[k]) + 2e-15 * q_norm * std::sqrt(rel2_[k]));
    }
  }
  return true;
}

inline bool IncrementalHull6::vertexOffsets(const Facet& f, double* d_lo, double* nc) const {
  const Vec6& n = f.normal;
  if (!(std::abs(n.squaredNorm() - 1.0) < 1e-9)) return false;
  double d = std::numeric_limits<double>::infinity();
  double vmax = 0.0;
  for (int j = 0; j < 6; ++j) {
    d = std::min(d, n.dot(points_[f.v[j]]));
    vmax = std::max(vmax, norm_[f.v[j]]);
  }
  // A 6-term dot product with |n| ~ 1 is off by at most ~7e-16 |v|.
  *d_lo = d - 2e-15 * vmax;
  *nc = n.dot(c_) + 2e-15 * c_norm_;
  return std::isfinite(*d_lo) && *d_lo > *nc;
}

inline bool IncrementalHull6::rayMisses(const Facet& f, double d_lo, double nc) const {
  // The ray {c + t r, t > 0} misses the facet if some w has w . r <= 0 and w . (v_j - c) > 0 for
  // all six vertices. Try w = n - beta q with q . r > 0, beta >= 0 just large enough for
  // w . r <= 0: w . (v_j - c) >= (d_lo - nc) - beta max(0, q . (v_j - c)). First q = r; then
  // q = the normal of the facet F0 the ray goes through (prepareRay): F0's plane has the
  // vertices of a convex hull beneath it, so max q . (v_j - c) <= q . r and the test holds when
  // F0's centroid c + r lies beneath the facet's plane by the rounding, i.e. for nearly every
  // facet (with q = r it fails for the facets around r, whose vertices reach far along r).
  const double nr_hi = f.normal.dot(ray_) + 2.1e-15 * ray_norm_;  // |n| <= 1 + 1e-9
  if (nr_hi <= 0.0) return true;                                  // beta = 0: the facet faces away from r
  const double alpha = nr_hi / ray_r2_lo_ * (1.0 + 1e-15);
  double m = 0.0;
  for (int j = 0; j < 6; ++j) m = std::max(m, ray_dot_hi_[f.v[j]]);
  const double gap = (d_lo - nc) * (1.0 - 1e-14);
  if (gap > alpha * m * (1.0 + 1e-14)) return true;
  if (!has_tilt_) return false;
  const double beta = nr_hi / tilt_r_lo_ * (1.0 + 1e-15);
  double mq = 0.0;
  for (int j = 0; j < 6; ++j) mq = std::max(mq, tilt_dot_hi_[f.v[j]]);
  return gap > beta * mq * (1.0 + 1e-14);
}

bool IncrementalHull6::certifyFacet(const Facet& f, int index, Vec6* normal, double* d_lo) const {
  // The working normal (any vector would keep the bound valid; an accurate one keeps it tight).
  *normal = f.normal;
  double nc = 0.0;
  if (!vertexOffsets(f, d_lo, &nc)) return false;
  if (index == ray_facet_) return true;  // positively oriented, checked by prepareRay
  if (rayMisses(f, *d_lo, nc)) return true;
  double ratio = 0.0;
  return positiveOrientation(f, &ratio);
}

bool IncrementalHull6::rayClassification(Vec6* ray, std::vector<int>* cls, const Vec6* ray_in,
                                         const Vec6* tilt_in) const {
  cls->assign(num_slots_, -1);
  if (!valid_) return false;
  if (ray_in) {
    ray_facet_ = -1;
    if (!setRay(*ray_in, tilt_in)) return false;
  } else if (!prepareRay()) {
    return false;
  }
  *ray = ray_;
  for (int i = 0; i < num_slots_; ++i) {
    const Facet& f = facets_[i];
    double d_lo = 0.0, nc = 0.0;
    if (!f.alive || !vertexOffsets(f, &d_lo, &nc)) continue;
    (*cls)[i] = i == ray_facet_ ? 2 : rayMisses(f, d_lo, nc) ? 1 : 0;
  }
  return true;
}

bool IncrementalHull6::checkComplex() const {
  if (!valid_) return false;
  for (int fi = 0; fi < num_slots_; ++fi) {
    const Facet& f = facets_[fi];
    if (!f.alive) continue;
    for (int k = 0; k < 6; ++k) {
      const int ni = f.nb[k];
      if (ni < 0 || ni >= num_slots_ || !facets_[ni].alive) return false;
      const Facet& n = facets_[ni];
      // Paired through nbs, mutually. (Near-duplicate points can make two facets share more than
      // one ridge, so "the" slot of n that points back is found through nbs, not by search.)
      const int back = f.nbs[k];
      if (back < 0 || back >= 6 || n.nb[back] != fi || n.nbs[back] != k) return false;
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
  for (int f = 0; f < num_slots_; ++f) {
    if (!facets_[f].alive) continue;
    for (const Vec6& p : points_) worst = std::max(worst, distance(f, p));
  }
  return worst;
}

}  // namespace raygrasp::detail

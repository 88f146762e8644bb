#pragma once
// Internal: a small incremental 6-D convex hull (beneath-beyond) for the certified evaluator.
// Why a custom hull instead of Qhull: hull_incremental.cpp.
//
// Facets are simplices (6 point indices, positively oriented as seen from an interior reference
// point c) with their 6 neighbours; a point is added beyond a known facet, the visible facets are
// found by a search over the adjacency from that facet, and the horizon ridges are coned to the
// new point; the new facets are paired across their ridges through the new point, two built on
// one dying facet directly, the others by walking around the ridge's 4-face (branch-free passes
// where the outcome is data: see add). Nothing is ever merged: a numerical doubt (a sliver whose
// orientation cannot be trusted even in long double, a walk that does not end at a new facet, a
// pairing clash) marks the hull invalid and the caller falls back to Qhull.

#include <Eigen/Core>
#include <array>
#include <utility>
#include <vector>

namespace raygrasp::detail {

using Vec6 = Eigen::Matrix<double, 6, 1>;

class IncrementalHull6 {
 public:
  struct Facet {                     // 128 bytes (a shift to index; the normal 16-byte aligned for Eigen)
    Vec6 normal;                     ///< unit outward normal (working precision, see add)
    double offset = 0.0;             ///< plane normal . x = offset
    double dist = 0.0;               ///< scratch of add: signed distance of the point being added
    std::array<int, 6> v;            ///< point indices, det[v_j - c] > 0 in this order
    std::array<int, 6> nb;           ///< nb[k]: the facet across the ridge opposite v[k]
    unsigned serial = 0;             ///< creation order within one build (restarts at each build)
    unsigned stamp = 0;              ///< scratch of add: visited in the current add
    std::array<signed char, 6> nbs;  ///< nbs[k]: the slot of nb[k] that leads back here
    bool alive = false;
    bool visible = false;  ///< scratch of add: beyond the point being added
  };

  enum class AddStatus { Added, NotBeyond, Failed };

  /// Builds the hull of `points`: a 7-point simplex chosen greedily, then the rest inserted.
  /// False when the points are not (numerically) full-dimensional or the construction failed.
  bool build(const std::vector<Vec6>& points);

  /// Adds `p`, which should lie beyond facet `facet` (e.g. the support point in its normal).
  /// NotBeyond: p is not beyond it by more than the visibility margin (hull unchanged).
  /// Failed: a combinatorial or numerical failure (valid() is false afterwards).
  AddStatus add(const Vec6& p, int facet);

  /// Facets created by the last build / add.
  const std::vector<int>& newFacets() const { return new_facets_; }
  /// Facet slots freed by the last successful add (the facets the point saw), as a range.
  struct SlotRange {
    const int* b;
    const int* e;
    const int* begin() const { return b; }
    const int* end() const { return e; }
  };
  SlotRange removedFacets() const { return {visible_list_.data(), visible_list_.data() + num_removed_}; }
  const Facet& facet(int i) const { return facets_[i]; }
  int numFacetSlots() const { return num_slots_; }
  int numFacets() const { return num_alive_; }
  int numPoints() const { return static_cast<int>(points_.size()); }
  const Vec6& point(int i) const { return points_[i]; }
  const Vec6& reference() const { return c_; }
  bool valid() const { return valid_; }

  /// The certified lower bound: the largest s >= 0 with s * T inside conv(points), T given by its
  /// support function `weight` (e.g. |u| for the ball), from the facet complex (see the .cpp for
  /// the argument). False when the complex cannot be certified (then use another method).
  /// *normal receives the binding facet's normal. `vertex_error`: a bound on how far each
  /// inserted point may lie from the exact set it stands for (rounding of the support points);
  /// every facet offset is lowered by it, so the bound holds for the exact set too.
  template <class Weight>
  bool certifiedLower(const Weight& weight, double* lower, Vec6* normal, double vertex_error = 0.0) const;

  /// For tests: the ray of the certificate (certifiedLower; or `ray_in` when given, with
  /// `tilt_in` as the miss test's second tilt, see rayMisses) and per facet slot 2 = the facet
  /// the ray is shot through, 1 = proven missed without a determinant, 0 = left to the
  /// orientation determinant, -1 = not alive (or c not beneath it). False when no ray could be
  /// chosen.
  bool rayClassification(Vec6* ray, std::vector<int>* cls, const Vec6* ray_in = nullptr,
                         const Vec6* tilt_in = nullptr) const;

  /// Every slot k of every alive facet is paired through nbs[k] with a slot of an alive facet
  /// that points back, on the same 5 vertices, with the opposite induced orientation (a cycle:
  /// closed and consistently oriented; two facets may share more than one ridge).
  bool checkComplex() const;

  /// Largest n . p - offset over all facets and all points (how far the complex is from convex;
  /// <= a rounding-level slack for a correct hull). For tests.
  double maxOutsideDistance() const;

 private:
  /// The plane through the facet's vertices by elimination; returns det[v_j - c] (0: singular).
  double exactPlane(const std::array<int, 6>& v, Vec6* normal, double* offset, double* hadamard) const;
  bool makeFacet(int slot, const std::array<int, 6>& v);
  int allocFacet();           // growSlots(1) + takeSlot()
  void growSlots(int fresh);  // room for `fresh` more never-used slots (may reallocate facets_)
  int takeSlot();             // a free or never-used slot, marked alive (no reallocation)
  void freeFacet(int i);
  double distance(int f, const Vec6& p) const { return facets_[f].normal.dot(p) - facets_[f].offset; }
  /// Per-facet part of the certificate: d_lo = min over the vertices of n . v (rounded down),
  /// c strictly beneath it, and either the ray from c along ray_ provably misses the facet or its
  /// orientation is positive (elimination with a margin). `index`: the facet's slot.
  bool certifyFacet(const Facet& f, int index, Vec6* normal, double* d_lo) const;
  /// det[v_j - c] > 0 with the margin (long double for thin facets); *ratio = det / Hadamard
  /// bound in double (0 when only long double could decide).
  bool positiveOrientation(const Facet& f, double* ratio) const;
  /// Picks the ray of the degree count (certifiedLower): from c through the centroid of a fat,
  /// positively oriented facet F0, which it provably meets inside. False when none is found.
  bool prepareRay() const;
  bool setRay(const Vec6& r, const Vec6* tilt = nullptr) const;  // ray_, tilt and their bounds
  /// The facet's rounded-down vertex offset d_lo and rounded-up n . c (false unless d_lo > nc).
  bool vertexOffsets(const Facet& f, double* d_lo, double* nc) const;
  /// The cheap test: the ray provably misses the facet (needs vertexOffsets' bounds).
  bool rayMisses(const Facet& f, double d_lo, double nc) const;

  void notePoint(const Vec6& p);  // caches p - c, |p - c|^2, |p| (c must be set)

  std::vector<Vec6> points_;
  std::vector<Vec6> rel_;  // points_[i] - c_ as rounded once
  std::vector<double> rel2_, norm_;
  std::vector<Facet> facets_;  // slots [0, num_slots_) in use; kept across builds
  std::vector<int> free_;      // free_[1..num_free_]: freed slots (free_[0] a dummy)
  int num_slots_ = 0, num_free_ = 0;
  int num_removed_ = 0;  // the first num_removed_ entries of visible_list_ were freed by the last add
  std::vector<int> new_facets_;
  unsigned current_stamp_ = 0;
  unsigned next_serial_ = 1;
  Vec6 c_ = Vec6::Zero();
  double c_norm_ = 0.0;
  double scale_ = 1.0;   // max |p - c| over the simplex, for the margins
  double margin_ = 0.0;  // visibility margin
  int num_alive_ = 0;
  bool valid_ = false;
  // Scratch reused between adds.
  std::vector<int> stack_, visible_list_;
  std::vector<int> hz_;                    // per new facet: index in the visible list << 3 | slot
  std::vector<unsigned char> hmask_;       // per visible facet: bit k = slot k is on the horizon
  std::vector<int> hcount_;                // per visible facet: its number of horizon slots
  std::vector<std::array<int, 6>> hmade_;  // per visible facet: the new facet on slot k, or -1
  // Scratch of certifiedLower (a hull is used by one thread at a time): the ray direction r,
  // its facet, rounded-down |r|^2, |r|, and per point an upper bound of max(0, r . (p - c)).
  mutable Vec6 ray_ = Vec6::Zero();
  mutable int ray_facet_ = -1;
  mutable double ray_r2_lo_ = 0.0, ray_norm_ = 0.0;
  mutable std::vector<double> ray_dot_hi_;
  // The miss test's second tilt q (F0's normal): q . r rounded down, and per point an upper
  // bound of max(0, q . (p - c)).
  mutable bool has_tilt_ = false;
  mutable double tilt_r_lo_ = 0.0;
  mutable std::vector<double> tilt_dot_hi_;
};

template <class Weight>
bool IncrementalHull6::certifiedLower(const Weight& weight, double* lower, Vec6* normal, double vertex_error) const {
  if (!valid_ || !prepareRay()) return false;
  double best = 0.0;
  bool found = false;
  // Facets with weight <= 0 do not limit s from above; they only need s * weight <= d_lo.
  std::vector<std::pair<double, double>> nonpositive;  // (weight, d_lo)
  for (int fi = 0; fi < num_slots_; ++fi) {
    const Facet& f = facets_[fi];
    if (!f.alive) continue;
    Vec6 n;
    double d_lo = 0.0;
    if (!certifyFacet(f, fi, &n, &d_lo)) return false;
    const double w = weight(n);
    if (!(w > 0.0)) {
      nonpositive.emplace_back(w, d_lo);
      continue;
    }
    // Unit normals: a vertex off the exact set by <= vertex_error moves n . v by no more.
    const double r = (d_lo - vertex_error) / w;
    if (!found || r < best) {
      best = r;
      if (normal) *normal = n;
      found = true;
    }
  }
  if (!found) return false;
  // Division rounding: step one part in 1e-14 down.
  double s = best > 0.0 ? best * (1.0 - 1e-14) : 0.0;
  for (const auto& [w, d_lo] : nonpositive)
    if (s * w > d_lo) s = 0.0;
  // s = 0 needs 0 in the hull; the GWS always contains 0, so s = 0 is always a valid bound.
  *lower = s;
  return true;
}

}  // namespace raygrasp::detail

#pragma once
// Internal: a 6-D convex hull through Qhull's reentrant libqhull_r, built once and grown point by
// point with qh_addpoint. Qhull errors (QH6154 flat simplex, QH6271 dupridge, ...) never escape:
// they are caught through qh->errexit and reported as `false` plus a message.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace raygrasp::detail {

using Vec6 = Eigen::Matrix<double, 6, 1>;

class QhullHull6 {
 public:
  /// `capacity`: most points ever held (initial + added); the coordinates must not move.
  explicit QhullHull6(int capacity);
  ~QhullHull6();
  QhullHull6(const QhullHull6&) = delete;
  QhullHull6& operator=(const QhullHull6&) = delete;

  /// Hull of `points` (no joggle). False on a Qhull error (e.g. not full-dimensional).
  bool build(const std::vector<Vec6>& points);
  /// Adds one point beyond the hull (preferably beyond the facet of the last weakestFacet call).
  /// False if the point is not outside (hull unchanged, still valid) or on a Qhull error (then
  /// valid() is false).
  bool add(const Vec6& point);

  /// Facet minimising offset / weight(normal) among facets with weight > 0, where a facet is
  /// {x : normal . x <= offset} (unit outward normal; offset = distance of the origin when it is
  /// inside). Qhull's own offsets (fast, for choosing where to refine).
  template <class Weight>
  bool weakestFacet(const Weight& weight, Vec6* normal, double* ratio) const;

  /// Same minimum, but each facet's offset replaced by min over its vertices of normal . v, so a
  /// slightly non-planar merged facet is pushed inward (the certified lower bound).
  /// `vertex_error`: lowers every facet's vertex offset (see IncrementalHull6::certifiedLower).
  template <class Weight>
  double certifiedMinRatio(const Weight& weight, Vec6* normal, double vertex_error = 0.0) const;

  int numFacets() const;
  /// Marks (*is_vertex)[i] = 1 for every input point i that is a hull vertex.
  void vertexIds(std::vector<char>* is_vertex) const;
  int numPoints() const { return num_points_; }
  const std::string& error() const { return error_; }
  bool valid() const { return valid_; }

  /// Calls fn(unit outward normal, offset) for every facet.
  template <class Fn>
  void forEachFacet(Fn&& fn) const {
    const int n = facetCount();
    Vec6 normal;
    for (int i = 0; i < n; ++i) {
      double offset = 0.0;
      facetData(i, normal.data(), &offset);
      fn(normal, offset);
    }
  }

  struct FacetView {
    Vec6 normal;
    double offset;
    double vertex_min;
  };
  /// All facets (normal, Qhull offset, min over vertices of normal . v).
  std::vector<FacetView> facets(bool with_vertex_min) const;

 private:
  void release();
  int facetCount() const;
  void setHint(int snapshot_index) const;  // snapshots the facet list for facetData
  void facetData(int i, double* normal, double* offset) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int capacity_;
  int num_points_ = 0;
  bool valid_ = false;
  std::string error_;
};

template <class Weight>
bool QhullHull6::weakestFacet(const Weight& weight, Vec6* normal, double* ratio) const {
  bool found = false;
  double best = 0.0;
  int index = -1, at = 0;
  forEachFacet([&](const Vec6& n, double offset) {
    const double w = weight(n);
    if (w > 0.0) {
      const double r = offset / w;
      if (!found || r < best) {
        best = r;
        *normal = n;
        found = true;
        index = at;
      }
    }
    ++at;
  });
  setHint(index);
  *ratio = best;
  return found;
}

template <class Weight>
double QhullHull6::certifiedMinRatio(const Weight& weight, Vec6* normal, double vertex_error) const {
  bool found = false;
  double best = 0.0;
  for (const FacetView& f : facets(true)) {
    const double w = weight(f.normal);
    if (!(w > 0.0)) continue;
    const double r = (f.vertex_min - vertex_error) / w;
    if (!found || r < best) {
      best = r;
      if (normal) *normal = f.normal;
      found = true;
    }
  }
  return found ? best : 0.0;
}

/// Hull of `points` from scratch; the largest ball around the origin inside it (0 when the origin
/// is not interior or Qhull fails; *ok tells which). For the linearised baselines.
double hullEpsilon(const std::vector<Vec6>& points, bool* ok = nullptr, std::vector<Vec6>* vertices = nullptr);

}  // namespace raygrasp::detail

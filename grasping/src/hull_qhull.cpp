#include "hull_qhull.hpp"

#include <cstdio>
#include <cstdlib>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace raygrasp::detail {

struct QhullHull6::Impl {
  qhT qh;
  bool initialised = false;
  std::vector<double> coords;  // capacity * 6, never reallocated
  char* err_buf = nullptr;
  size_t err_len = 0;
  FILE* err = nullptr;
  std::vector<facetT*> snapshot;  // reused between scans
  facetT* hint = nullptr;         // the facet chosen by the last weakestFacet scan
};

namespace {

// No C++ objects with destructors live in these frames: longjmp from Qhull lands here.
// *added = 1 when the point went into the hull. `hint`: a facet the point is known to be beyond.
int addPointGuarded(qhT* qh, double* point, facetT* hint, int* added) {
  *added = 0;
  int exitcode = setjmp(qh->errexit);
  if (exitcode == 0) {
    qh->NOerrexit = False;
    realT dist = 0.0;
    facetT* facet = nullptr;
    if (hint && !hint->visible) {
      qh_distplane(qh, point, hint, &dist);
      if (dist > qh->MINoutside) facet = hint;
    }
    if (!facet) {
      boolT isoutside = False;
      facetT* best = qh_findbestfacet(qh, point, qh_ALL, &dist, &isoutside);
      if (isoutside) facet = best;
    }
    if (facet) {
      qh_addpoint(qh, point, facet, False);
      *added = 1;
    }
  }
  qh->NOerrexit = True;
  return exitcode;
}

}  // namespace

QhullHull6::QhullHull6(int capacity) : impl_(new Impl), capacity_(capacity) {
  impl_->coords.resize(static_cast<size_t>(capacity) * 6);
}

QhullHull6::~QhullHull6() { release(); }

void QhullHull6::release() {
  if (impl_->initialised) {
    qh_freeqhull(&impl_->qh, !qh_ALL);
    int curlong = 0, totlong = 0;
    qh_memfreeshort(&impl_->qh, &curlong, &totlong);
    impl_->initialised = false;
  }
  if (impl_->err) {
    std::fclose(impl_->err);
    impl_->err = nullptr;
  }
  std::free(impl_->err_buf);
  impl_->err_buf = nullptr;
  impl_->err_len = 0;
  valid_ = false;
}

static std::string firstLine(const char* buf, size_t len) {
  if (!buf || len == 0) return "Qhull error";
  std::string s(buf, len);
  // Prefer the line carrying the QHnnnn code.
  const size_t at = s.find("QH");
  if (at != std::string::npos) s = s.substr(at);
  const size_t nl = s.find('\n');
  return nl == std::string::npos ? s : s.substr(0, nl);
}

bool QhullHull6::build(const std::vector<Vec6>& points) {
  release();
  error_.clear();
  if (static_cast<int>(points.size()) > capacity_) {
    error_ = "too many points for the hull capacity";
    return false;
  }
  for (size_t i = 0; i < points.size(); ++i)
    for (int k = 0; k < 6; ++k) impl_->coords[i * 6 + k] = points[i][k];
  num_points_ = static_cast<int>(points.size());
  if (num_points_ < 7) {
    error_ = "fewer than 7 points: not full-dimensional in 6-D";
    return false;
  }
  impl_->err = open_memstream(&impl_->err_buf, &impl_->err_len);
  qh_zero(&impl_->qh, impl_->err);
  impl_->initialised = true;
  // No joggle (QJ would move the points off the exact wrench sets). Default merging keeps
  // precision problems from turning into errors where it can.
  char flags[] = "qhull Pp";
  const int exitcode =
      qh_new_qhull(&impl_->qh, 6, num_points_, impl_->coords.data(), False, flags, impl_->err, impl_->err);
  if (exitcode != 0) {
    std::fflush(impl_->err);
    error_ = firstLine(impl_->err_buf, impl_->err_len);
    valid_ = false;
    return false;
  }
  valid_ = true;
  return true;
}

bool QhullHull6::add(const Vec6& point) {
  if (!valid_) return false;
  if (num_points_ >= capacity_) {
    error_ = "hull capacity exhausted";
    return false;
  }
  double* p = impl_->coords.data() + static_cast<size_t>(num_points_) * 6;
  for (int k = 0; k < 6; ++k) p[k] = point[k];
  ++num_points_;
  int added = 0;
  const int exitcode = addPointGuarded(&impl_->qh, p, impl_->hint, &added);
  impl_->hint = nullptr;
  if (exitcode == 0 && !added) {
    --num_points_;
    error_ = "point not outside the hull";
    return false;
  }
  if (exitcode != 0) {
    std::fflush(impl_->err);
    error_ = firstLine(impl_->err_buf, impl_->err_len);
    valid_ = false;
    return false;
  }
  return true;
}

void QhullHull6::setHint(int i) const { impl_->hint = (i >= 0) ? impl_->snapshot[i] : nullptr; }

int QhullHull6::facetCount() const {
  impl_->snapshot.clear();
  if (!valid_) return 0;
  qhT* qh = &impl_->qh;
  facetT* facet;
  FORALLfacets {
    if (facet->visible || !facet->normal) continue;
    impl_->snapshot.push_back(facet);
  }
  return static_cast<int>(impl_->snapshot.size());
}

void QhullHull6::facetData(int i, double* normal, double* offset) const {
  const facetT* f = impl_->snapshot[i];
  for (int k = 0; k < 6; ++k) normal[k] = f->normal[k];
  *offset = -f->offset;
}

int QhullHull6::numFacets() const {
  if (!valid_) return 0;
  return impl_->qh.num_facets;
}

std::vector<QhullHull6::FacetView> QhullHull6::facets(bool with_vertex_min) const {
  std::vector<FacetView> out;
  if (!valid_) return out;
  qhT* qh = const_cast<qhT*>(&impl_->qh);
  out.reserve(qh->num_facets);
  facetT* facet;
  FORALLfacets {
    if (facet->visible || !facet->normal) continue;
    FacetView f;
    for (int k = 0; k < 6; ++k) f.normal[k] = facet->normal[k];
    f.offset = -facet->offset;
    f.vertex_min = f.offset;
    if (with_vertex_min) {
      vertexT *vertex, **vertexp;
      bool first = true;
      FOREACHvertex_(facet->vertices) {
        double d = 0.0;
        for (int k = 0; k < 6; ++k) d += f.normal[k] * vertex->point[k];
        if (first || d < f.vertex_min) f.vertex_min = d;
        first = false;
      }
    }
    out.push_back(f);
  }
  return out;
}

void QhullHull6::vertexIds(std::vector<char>* is_vertex) const {
  if (!valid_) return;
  qhT* qh = const_cast<qhT*>(&impl_->qh);
  vertexT* vertex;
  FORALLvertices {
    const int id = qh_pointid(qh, vertex->point);
    if (id >= 0 && id < static_cast<int>(is_vertex->size())) (*is_vertex)[id] = 1;
  }
}

double hullEpsilon(const std::vector<Vec6>& points, bool* ok, std::vector<Vec6>* vertices) {
  QhullHull6 hull(static_cast<int>(points.size()));
  const bool built = hull.build(points);
  if (ok) *ok = built;
  if (!built) return 0.0;
  Vec6 n;
  const double eps = hull.certifiedMinRatio([](const Vec6&) { return 1.0; }, &n);
  if (vertices) {
    // Points that are vertices of the hull (for pruning Minkowski sums).
    vertices->clear();
    std::vector<char> is_vertex(points.size(), 0);
    hull.vertexIds(&is_vertex);
    for (size_t i = 0; i < points.size(); ++i)
      if (is_vertex[i]) vertices->push_back(points[i]);
  }
  return eps > 0.0 ? eps : 0.0;
}

}  // namespace raygrasp::detail

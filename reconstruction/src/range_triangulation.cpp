// viewpointDelaunay (range_triangulation.hpp): Qhull's 2-D Delaunay triangulation (reentrant
// libqhull_r) of a single view's points in its image plane.
#include "range_triangulation.hpp"

#include <cstdio>
#include <cstdlib>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace raygrasp::detail {

namespace {

// No C++ objects with destructors live in this frame: Qhull longjmps out of errors.
int runDelaunay(qhT* qh, std::vector<double>& coords, int n, FILE* err) {
  // d: Delaunay; Qbb: scale the lifted coordinate; Qc: keep coincident points as coplanar;
  // Qz: a point at infinity against cocircular inputs; Qt: triangulated output.
  char flags[] = "qhull d Qbb Qc Qz Qt";
  return qh_new_qhull(qh, 2, n, coords.data(), False, flags, nullptr, err);
}

}  // namespace

std::vector<std::array<int, 3>> viewpointDelaunay(const std::vector<Eigen::Vector3f>& points,
                                                  const Eigen::Vector3d& origin_W, const Eigen::Quaterniond& R_WS) {
  const Eigen::Matrix3d R_SW = R_WS.normalized().toRotationMatrix().transpose();
  std::vector<double> coords;
  std::vector<int> index;  // input point of each Qhull point
  coords.reserve(2 * points.size());
  index.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    const Eigen::Vector3d s = R_SW * (points[i].cast<double>() - origin_W);
    if (!(s.z() > 1e-9)) continue;
    coords.push_back(s.x() / s.z());
    coords.push_back(s.y() / s.z());
    index.push_back(static_cast<int>(i));
  }
  std::vector<std::array<int, 3>> tris;
  if (index.size() < 3) return tris;
  char* err_buf = nullptr;  // Qhull's messages: not printed by a library, dropped
  size_t err_len = 0;
  FILE* err = open_memstream(&err_buf, &err_len);
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, err);
  const int n = static_cast<int>(index.size());
  if (runDelaunay(qh, coords, n, err) == 0) {
    facetT* facet;
    FORALLfacets {
      if (facet->upperdelaunay || !facet->simplicial) continue;
      std::array<int, 3> t{};
      int k = 0;
      bool finite = true;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) {
        const int id = qh_pointid(qh, vertex->point);
        if (id < 0 || id >= n) finite = false;  // Qz's point at infinity
        if (k < 3 && finite) t[k] = index[id];
        ++k;
      }
      if (finite && k == 3) tris.push_back(t);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  std::fclose(err);
  std::free(err_buf);
  return tris;
}

}  // namespace raygrasp::detail

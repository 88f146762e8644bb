// qhullTriangles and viewpointDelaunay (range_triangulation.hpp).
#include "range_triangulation.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace raygrasp::detail {

namespace {

// No C++ objects with destructors live in this frame: Qhull longjmps out of errors.
int runQhull(qhT* qh, int dim, std::vector<double>& coords, char* flags, FILE* err) {
  return qh_new_qhull(qh, dim, static_cast<int>(coords.size()) / dim, coords.data(), False, flags, nullptr, err);
}

}  // namespace

bool qhullTriangles(int dim, std::vector<double>& coords, const char* flags, std::vector<std::array<int, 3>>* triangles,
                    std::string* message) {
  triangles->clear();
  const int n = static_cast<int>(coords.size()) / dim;
  std::string command = std::string("qhull ") + flags;
  std::vector<char> command_buf(command.begin(), command.end());
  command_buf.push_back('\0');
  char* err_buf = nullptr;
  size_t err_len = 0;
  FILE* err = open_memstream(&err_buf, &err_len);
  qhT qh_storage;
  qhT* qh = &qh_storage;
  qh_zero(qh, err);
  const int exitcode = runQhull(qh, dim, coords, command_buf.data(), err);
  if (exitcode == 0) {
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
        if (k < 3 && finite) t[k] = id;
        ++k;
      }
      if (finite && k == 3) triangles->push_back(t);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong, totlong;
  qh_memfreeshort(qh, &curlong, &totlong);
  std::fflush(err);
  if (message != nullptr) {
    const std::string text = err_buf != nullptr && err_len > 0 ? std::string(err_buf, err_len) : std::string();
    *message = text.substr(0, text.find('\n'));
  }
  std::fclose(err);
  std::free(err_buf);
  return exitcode == 0;
}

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
  // d: Delaunay; Qbb: scale the lifted coordinate; Qc: keep coincident points as coplanar;
  // Qz: a point at infinity against cocircular inputs; Qt: triangulated output. Qhull's messages
  // are not printed by a library: a failure is an empty triangulation.
  qhullTriangles(2, coords, "d Qbb Qc Qz Qt", &tris, nullptr);
  for (std::array<int, 3>& t : tris)
    for (int& v : t) v = index[v];
  return tris;
}

}  // namespace raygrasp::detail

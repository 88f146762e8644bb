// Convex hulls and triangulations by Qhull (convex_hull.hpp).
#include "raygrasp/geometry/convex_hull.hpp"

#include <Eigen/Geometry>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <utility>

#include "raygrasp/geometry/error.hpp"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace raygrasp {
namespace detail {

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

}  // namespace detail

TriangleMesh convexHullMesh(const std::vector<Eigen::Vector3d>& points, std::vector<int>* point_of_vertex) {
  if (points.size() < 4)
    throw InputError("convex hull: need at least 4 points, found " + std::to_string(points.size()));
  std::vector<double> coords;
  coords.reserve(points.size() * 3);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) throw InputError("convex hull: non-finite point");
    coords.insert(coords.end(), {p.x(), p.y(), p.z()});
    centroid += p / static_cast<double>(points.size());
  }
  std::vector<std::array<int, 3>> hull;
  std::string message;
  const bool ok = detail::qhullTriangles(3, coords, "Qt", &hull, &message);  // Qt: triangulated output
  TriangleMesh mesh;
  std::vector<int> vertex_of_point(points.size(), -1);
  if (point_of_vertex) point_of_vertex->clear();
  for (const std::array<int, 3>& ids : hull) {
    Eigen::Vector3i tri;
    for (int j = 0; j < 3; ++j) {
      int& v = vertex_of_point[ids[j]];
      if (v < 0) {
        v = static_cast<int>(mesh.vertices.size());
        mesh.vertices.push_back(points[ids[j]]);
        if (point_of_vertex) point_of_vertex->push_back(ids[j]);
      }
      tri[j] = v;
    }
    // Outward: the hull's interior (the centroid) lies behind the triangle.
    const Eigen::Vector3d a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]], c = mesh.vertices[tri[2]];
    if ((b - a).cross(c - a).dot(a - centroid) < 0) std::swap(tri[1], tri[2]);
    mesh.triangles.push_back(tri);
  }
  if (!ok || mesh.triangles.size() < 4)
    throw InputError("convex hull: the points are not 3-D (" + (message.empty() ? std::string("degenerate") : message) +
                     ")");
  return mesh;
}

}  // namespace raygrasp

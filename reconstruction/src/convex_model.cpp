// Convex planning model of a completed object: the convex hull (Qhull, reentrant libqhull_r) of
// the seen and the hypothesised points.
#include <Eigen/Geometry>

#include "range_triangulation.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/reconstruction/completion.hpp"

namespace raygrasp {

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

CompletionResult convexModel(const CompletionResult& completion, std::size_t num_seen_vertices,
                             double max_seen_edge_m) {
  CompletionResult out = completion;
  std::vector<int> point_of_vertex;
  out.mesh = convexHullMesh(completion.points.empty() ? completion.mesh.vertices : completion.points, &point_of_vertex);
  out.completed_triangles.assign(out.mesh.triangles.size(), 1);
  for (std::size_t t = 0; t < out.mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = out.mesh.triangles[t];
    bool seen = true;
    for (int j = 0; j < 3 && seen; ++j) {
      seen = static_cast<std::size_t>(point_of_vertex[tri[j]]) < num_seen_vertices &&
             (out.mesh.vertices[tri[j]] - out.mesh.vertices[tri[(j + 1) % 3]]).norm() <= max_seen_edge_m;
    }
    out.completed_triangles[t] = seen ? 0 : 1;
  }
  return out;
}

}  // namespace raygrasp

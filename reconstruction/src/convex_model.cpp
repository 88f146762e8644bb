// Convex planning model of a completed object: the convex hull (geometry/convex_hull.hpp) of the
// seen and the hypothesised points.
#include <Eigen/Geometry>

#include "raygrasp/geometry/convex_hull.hpp"
#include "raygrasp/reconstruction/completion.hpp"

namespace raygrasp {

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

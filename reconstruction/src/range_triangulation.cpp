// viewpointDelaunay (range_triangulation.hpp).
#include "range_triangulation.hpp"

#include "raygrasp/geometry/convex_hull.hpp"

namespace raygrasp::detail {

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

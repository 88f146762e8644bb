#pragma once
// The Delaunay triangulation of a single view's scattered points from its viewpoint
// (partial_mesh.cpp), by Qhull through geometry's detail::qhullTriangles.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace raygrasp::detail {

/// The Delaunay triangulation of `points` (scan frame) projected into the image plane z = 1 of the
/// sensor frame (origin `origin_W`, orientation `R_WS`): what a range image's grid gives an
/// organized scan, for points without one. Points at or behind the sensor's plane take no part.
/// Triangles index `points`; their orientation is arbitrary (the caller orients them). Empty for
/// fewer than three usable points or points that span no area in the image.
std::vector<std::array<int, 3>> viewpointDelaunay(const std::vector<Eigen::Vector3f>& points,
                                                  const Eigen::Vector3d& origin_W, const Eigen::Quaterniond& R_WS);

}  // namespace raygrasp::detail

#pragma once
// Triangulations by Qhull (reentrant libqhull_r): the convex hull of 3-D points
// (convex_model.cpp) and the Delaunay triangulation of a single view's scattered points from its
// viewpoint (partial_mesh.cpp).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

namespace raygrasp::detail {

/// The triangles of Qhull's triangulated output for `n` points of dimension `dim` (`coords`: n * dim
/// values; `flags`: Qhull's options after "qhull", "Qt" among them), each as three indices of the
/// input points. Upper-Delaunay facets, non-simplicial facets and a facet on Qz's point at
/// infinity are left out. Returns false when Qhull fails, with the first line of its message in
/// `*message` (may be null).
bool qhullTriangles(int dim, std::vector<double>& coords, const char* flags, std::vector<std::array<int, 3>>* triangles,
                    std::string* message);

/// The Delaunay triangulation of `points` (scan frame) projected into the image plane z = 1 of the
/// sensor frame (origin `origin_W`, orientation `R_WS`): what a range image's grid gives an
/// organized scan, for points without one. Points at or behind the sensor's plane take no part.
/// Triangles index `points`; their orientation is arbitrary (the caller orients them). Empty for
/// fewer than three usable points or points that span no area in the image.
std::vector<std::array<int, 3>> viewpointDelaunay(const std::vector<Eigen::Vector3f>& points,
                                                  const Eigen::Vector3d& origin_W, const Eigen::Quaterniond& R_WS);

}  // namespace raygrasp::detail

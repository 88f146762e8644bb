#pragma once
// Convex hulls by Qhull (reentrant libqhull_r): the convex planning model of a completed object
// (reconstruction), a convex hand link's collision polytope (hand), and Qhull's triangulations
// for the other modules' uses (the Delaunay triangulation of a scattered view).

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"

namespace raygrasp {

/// The convex hull of `points` as a closed, outward-oriented triangle mesh (Qhull). Optionally the
/// index in `points` of each mesh vertex. InputError when there are fewer than 4 points, a
/// non-finite one, or they are flat.
TriangleMesh convexHullMesh(const std::vector<Eigen::Vector3d>& points, std::vector<int>* point_of_vertex = nullptr);

namespace detail {

/// The triangles of Qhull's triangulated output for `n` points of dimension `dim` (`coords`: n * dim
/// values; `flags`: Qhull's options after "qhull", "Qt" among them), each as three indices of the
/// input points. Upper-Delaunay facets, non-simplicial facets and a facet on Qz's point at
/// infinity are left out. Returns false when Qhull fails, with the first line of its message in
/// `*message` (may be null).
bool qhullTriangles(int dim, std::vector<double>& coords, const char* flags, std::vector<std::array<int, 3>>* triangles,
                    std::string* message);

}  // namespace detail
}  // namespace raygrasp

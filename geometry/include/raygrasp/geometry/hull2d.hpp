#pragma once
// Convex hulls in the plane: a table's extent, an object's footprint on it.

#include <Eigen/Core>
#include <vector>

namespace raygrasp {

/// Indices into `pts` of their convex hull, counter-clockwise, without repeated or collinear
/// vertices (Andrew's monotone chain, O(n log n)). Fewer than three indices when the points do not
/// span an area (fewer than three points, all equal or all on one line).
std::vector<int> convexHull2d(const std::vector<Eigen::Vector2d>& pts);

/// True when `p` lies inside the counter-clockwise convex polygon `ccw` grown by `margin` >= 0
/// along every edge (no edge's line has p farther than margin on its outer side; the corners are
/// not rounded); false for a polygon of fewer than three vertices.
bool insideConvexPolygon(const std::vector<Eigen::Vector2d>& ccw, const Eigen::Vector2d& p, double margin);

}  // namespace raygrasp

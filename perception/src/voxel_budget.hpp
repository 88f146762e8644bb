#pragma once
// Internal: the point budget of scan loading (scan_io.hpp ScanLoadOptions, issue 19).

#include <cstddef>

#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/perception/scan_io.hpp"

namespace raygrasp::detail {

/// Replaces the finite points of an unorganized `cloud` by the centroids (and mean colours) of
/// the occupied cells of a cubic voxel grid (PCL's VoxelGrid) whose cell is the smallest found,
/// growing from a first estimate, that leaves at most `max_points` points. Non-finite points are
/// dropped; per-point normals are dropped (segmentation estimates its own). `info` gets the
/// counts and the cell size.
void voxelDownsampleToBudget(PointCloud& cloud, std::size_t max_points, ScanLoadInfo* info);

}  // namespace raygrasp::detail

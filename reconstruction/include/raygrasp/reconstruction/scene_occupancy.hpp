#pragma once
// Scene occupancy from a scan: the scan's points near the objects are inserted into an OctoMap
// (hand/occupancy.hpp) by ray casting from the sensor origin, giving occupied cells at the
// surface, free cells in front of it and unknown cells behind it (the unseen backs).

#include <Eigen/Geometry>

#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/hand/occupancy.hpp"

namespace raygrasp {

struct SceneOccupancyOptions {
  double resolution_m = 0.005;   ///< cell size
  /// Only points inside the region box are inserted (bounded work); one point per cell.
  bool downsample = true;
  void validate() const;         ///< InputError naming the invalid field
};

/// Inserts the finite points of `scan` (scan frame) that lie in `region_W` into a new map, from
/// scan.sensor_origin.
OccupancyMap buildSceneOccupancy(const PointCloud& scan, const Eigen::AlignedBox3d& region_W,
                                 const SceneOccupancyOptions& options = {});

}  // namespace raygrasp

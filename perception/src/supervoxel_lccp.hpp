#pragma once
// Supervoxels + LCCP (Papon et al., CVPR 2013; Stein et al., CVPR 2014) over a point set, in its
// own translation unit: PCL's octree and graph templates are compiled here once.

#include <Eigen/Core>
#include <cstddef>
#include <set>
#include <vector>

#include "raygrasp/perception/segmentation.hpp"

namespace raygrasp {

struct Segments {
  std::vector<std::vector<int>> members;          ///< indices into the input points, each sorted
  std::vector<std::set<std::size_t>> neighbours;  ///< segments sharing adjacent supervoxels
};

/// Segments `points_S` (sensor frame, all finite). `single_camera`: the points are one depth
/// image from the origin (the supervoxel octree then bins by depth, Papon et al.'s transform).
/// Points in no supervoxel belong to no segment. Deterministic.
Segments segmentSupervoxelsLccp(const std::vector<Eigen::Vector3f>& points_S, bool single_camera,
                                const SegmentationOptions& options);

}  // namespace raygrasp

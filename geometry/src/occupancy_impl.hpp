#pragma once
// OccupancyMap::Impl and its octree traversal (private to occupancy.cpp).
#include <octomap/OcTree.h>

#include <Eigen/Geometry>
#include <functional>
#include <memory>

#include "raygrasp/geometry/occupancy.hpp"

namespace raygrasp {

struct OccupancyMap::Impl {
  std::shared_ptr<octomap::OcTree> tree;
};

namespace detail {
/// Visits the octree regions intersecting `region_W` (closed box): known leaves with their
/// occupancy, and unknown regions (missing children, or everything if the tree is empty), as
/// whole, unclipped cubes in W. Stops early (and returns true) when fn returns true.
bool visitOctree(const octomap::OcTree& tree, const Eigen::AlignedBox3d& region_W,
                 const std::function<bool(const Eigen::AlignedBox3d& cube_W, Occupancy state)>& fn);
/// The voxels whose centre lies in box_W, as a voxel-aligned box (empty if none).
Eigen::AlignedBox3d snapToVoxels(const Eigen::AlignedBox3d& box_W, double resolution_m);
}  // namespace detail

}  // namespace raygrasp

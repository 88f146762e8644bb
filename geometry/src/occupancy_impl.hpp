#pragma once
// OccupancyMap::Impl and its octree traversal (private to occupancy.cpp).
#include <octomap/OcTree.h>

#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <optional>

#include "raygrasp/geometry/occupancy.hpp"

namespace raygrasp {

struct OccupancyMap::Impl {
  /// Shared by clones until one of them writes (mutableTree): a clone never writes a tree
  /// another map reads.
  std::shared_ptr<octomap::OcTree> tree;
  /// knownBounds() when known without a traversal (set by fromGrid, dropped by any write).
  std::optional<Eigen::AlignedBox3d> known_bounds;
  /// The tree for writing: a private copy first if a clone shares it.
  octomap::OcTree& mutableTree() {
    if (tree.use_count() > 1) tree = std::make_shared<octomap::OcTree>(*tree);
    known_bounds.reset();
    return *tree;
  }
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

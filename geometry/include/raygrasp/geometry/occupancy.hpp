#pragma once
// Scene occupancy (occupied / free / unknown), an OctoMap OcTree inside (no OctoMap type in
// this header). Built by reconstruction/ from a scan, read by the hand's collision check.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace raygrasp {

enum class Occupancy { Free, Occupied, Unknown };

class OccupancyMap {
 public:
  /// InputError unless resolution_m is finite and > 0.
  explicit OccupancyMap(double resolution_m);
  ~OccupancyMap();
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;

  /// Ray-casts each (finite) point from `sensor_origin_W`: cells on the way become free, end
  /// cells occupied. Points farther than max_range_m (if > 0) only clear space.
  void insertScan(const std::vector<Eigen::Vector3f>& points_W, const Eigen::Vector3d& sensor_origin_W,
                  double max_range_m = -1.0);
  Occupancy query(const Eigen::Vector3d& p_W) const;
  double resolution_m() const;

  // Cells are the voxels of the finest level: voxel i along an axis spans
  // [i * resolution, (i + 1) * resolution). "Cells in a box" are the voxels whose centre lies in
  // the box; the reported boxes are merged runs of equal state (pruned octree nodes) clipped to
  // those voxels.

  /// Marks the voxel containing p_W as Free or Occupied (clamped log-odds, like a sure
  /// measurement). InputError for Occupancy::Unknown.
  void setCell(const Eigen::Vector3d& p_W, Occupancy state);
  /// Marks every voxel with its centre in `box_W` as Free or Occupied.
  void setBox(const Eigen::AlignedBox3d& box_W, Occupancy state);
  /// No voxel known yet.
  bool empty() const;
  /// Bounding box of the known (free or occupied) voxels; an empty box when nothing is known.
  Eigen::AlignedBox3d knownBounds() const;

  struct CellCounts {
    std::size_t free = 0, occupied = 0, unknown = 0;  ///< voxels
  };
  CellCounts countCells(const Eigen::AlignedBox3d& box_W) const;
  /// Calls fn(cell box in W) for every region of the given state inside box_W (voxel-aligned,
  /// possibly several voxels merged). Unknown regions are the voxels nothing is known about.
  void forEachCell(const Eigen::AlignedBox3d& box_W, Occupancy state,
                   const std::function<void(const Eigen::AlignedBox3d& cell_W)>& fn) const;
  /// Writes an OctoMap binary tree (.bt, readable by octovis) atomically. InputError on failure.
  void writeBinary(const std::string& path) const;
  /// Reads a .bt file. InputError naming the file if it is not a binary OctoMap.
  static OccupancyMap readBinary(const std::string& path);
  /// A copy. Cheap: the copies share the octree until one of them is modified (copy on write),
  /// so a read-only copy per planner call costs nothing.
  OccupancyMap clone() const;

  /// Dense voxel grids: voxel i0 + (x, y, z), 0 <= x < n.x() etc., is entry
  /// (z * n.y() + y) * n.x() + x of the grid; 0 unknown, 1 free, 2 occupied.
  ///
  /// The map whose known voxels are the grid's free and occupied ones, everything else unknown:
  /// the same octree as setCell on each of them (clamped log-odds, inner nodes the maximum of
  /// their children, uniform octants pruned), built bottom-up in one pass over the grid instead
  /// of one root-to-leaf update per voxel (issue 16). InputError if the grid leaves the map's
  /// range or `state` has not n.prod() entries.
  static OccupancyMap fromGrid(double resolution_m, const Eigen::Vector3i& i0, const Eigen::Vector3i& n,
                               const std::vector<std::uint8_t>& state);
  /// The state of every voxel of the grid (i0, n) as above, from one traversal of the octree.
  std::vector<std::uint8_t> toGrid(const Eigen::Vector3i& i0, const Eigen::Vector3i& n) const;

  /// Visits the octree regions intersecting `region_W` (closed box): known leaves with their
  /// state, and unknown regions (missing children, or everything if nothing is known), as whole,
  /// unclipped voxel-aligned cubes in W. Stops early, returning true, when fn returns true.
  bool visitRegions(const Eigen::AlignedBox3d& region_W,
                    const std::function<bool(const Eigen::AlignedBox3d& cube_W, Occupancy state)>& fn) const;
  /// The voxels whose centre lies in box_W, as a voxel-aligned box (empty if none).
  Eigen::AlignedBox3d snapToVoxels(const Eigen::AlignedBox3d& box_W) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace raygrasp

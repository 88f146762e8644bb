#pragma once
// Scene occupancy (occupied / free / unknown), an OctoMap OcTree inside. Built by
// reconstruction/ from a scan, used by the collision check here.
// CONTRACT: extend freely, do not rename.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <vector>

namespace raygrasp {

enum class Occupancy { Free, Occupied, Unknown };

class OccupancyMap {
 public:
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

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace raygrasp

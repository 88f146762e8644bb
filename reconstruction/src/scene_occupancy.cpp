// Scene occupancy: the scan's points near the objects, one per cell, ray-cast from the sensor.
#include "raygrasp/reconstruction/scene_occupancy.hpp"

#include <cmath>
#include <unordered_set>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

void SceneOccupancyOptions::validate() const {
  if (!(resolution_m >= 0.001 && resolution_m <= 1.0))
    throw InputError("occupancy options: resolution_m must be in [0.001, 1] m, found " + std::to_string(resolution_m));
}

OccupancyMap buildSceneOccupancy(const PointCloud& scan, const Eigen::AlignedBox3d& region_W,
                                 const SceneOccupancyOptions& opt) {
  opt.validate();
  OccupancyMap map(opt.resolution_m);
  if (region_W.isEmpty()) return map;
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(20000);
  std::unordered_set<std::uint64_t> cells;
  const double inv = 1.0 / opt.resolution_m;
  for (const auto& p : scan.points) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d q = p.cast<double>();
    if (!region_W.contains(q)) continue;
    if (opt.downsample) {
      const auto key = [&](double x) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x * inv)) & 0x1fffff); };
      const std::uint64_t k = key(q.x()) | (key(q.y()) << 21) | (key(q.z()) << 42);
      if (!cells.insert(k).second) continue;
    }
    pts.push_back(p);
  }
  if (!pts.empty()) map.insertScan(pts, scan.sensor_origin);
  return map;
}

}  // namespace raygrasp

// Voxel-grid downsampling of big unorganized scans on load (voxel_budget.hpp). PCL's templates
// are instantiated here from its headers, as in segmentation.cpp.
#define PCL_NO_PRECOMPILE
#include "voxel_budget.hpp"

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp::detail {

void voxelDownsampleToBudget(PointCloud& cloud, std::size_t max_points, ScanLoadInfo* info) {
  RAYGRASP_CHECK(!cloud.organized() && max_points > 0, "voxel budget: unorganized cloud and a budget > 0");
  const bool rgb = cloud.rgb.size() == cloud.points.size();
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr in(new pcl::PointCloud<pcl::PointXYZRGB>);
  in->reserve(cloud.points.size());
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!p.allFinite()) continue;
    pcl::PointXYZRGB q;
    q.getVector3fMap() = p;
    if (rgb) {
      q.r = cloud.rgb[i][0];
      q.g = cloud.rgb[i][1];
      q.b = cloud.rgb[i][2];
    }
    in->push_back(q);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const std::size_t finite = in->size();
  if (info) info->points_in_file = cloud.points.size();
  pcl::PointCloud<pcl::PointXYZRGB> out;
  double leaf = 0.0;
  if (finite > max_points) {
    // A scan samples surfaces: the number of occupied cells falls about with the square of the
    // cell size. First estimate from the box diagonal, then grow until the budget holds.
    const Eigen::Vector3d extent = (hi - lo).cast<double>().cwiseMax(1e-6);
    leaf = extent.norm() / std::sqrt(static_cast<double>(max_points)) * 0.5;
    // VoxelGrid refuses (and returns its input) when the cell count overflows int32.
    auto cells = [&](double l) {
      return (std::floor(extent.x() / l) + 1) * (std::floor(extent.y() / l) + 1) * (std::floor(extent.z() / l) + 1);
    };
    while (cells(leaf) > 2.0e9) leaf *= 1.25;
    pcl::VoxelGrid<pcl::PointXYZRGB> grid;
    grid.setInputCloud(in);
    for (int iter = 0; iter < 40; ++iter) {
      grid.setLeafSize(static_cast<float>(leaf), static_cast<float>(leaf), static_cast<float>(leaf));
      out.clear();
      grid.filter(out);
      if (out.size() <= max_points && !out.empty()) break;
      leaf *= std::max(1.05, std::sqrt(static_cast<double>(out.size()) / static_cast<double>(max_points)) * 1.02);
    }
    if (out.size() > max_points || out.empty())
      throw InternalError("voxel budget: no cell size reduced the cloud to " + std::to_string(max_points) + " points");
  } else {
    out = *in;  // only non-finite points were over the budget
  }
  cloud.points.resize(out.size());
  if (rgb) cloud.rgb.resize(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    cloud.points[i] = out[i].getVector3fMap();
    if (rgb) cloud.rgb[i] << out[i].r, out[i].g, out[i].b;
  }
  if (!rgb) cloud.rgb.clear();
  cloud.normals.clear();
  cloud.width = static_cast<int>(cloud.points.size());
  cloud.height = 1;
  if (info) {
    info->points_kept = cloud.points.size();
    info->voxel_m = leaf;
  }
}

}  // namespace raygrasp::detail

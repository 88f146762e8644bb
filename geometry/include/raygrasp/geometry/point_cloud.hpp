#pragma once
// A scan as plain data: what perception reads and what synth writes. PCL types never leave the
// .cpp files of perception/ and reconstruction/.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace raygrasp {

/// Points in the sensor frame unless stated otherwise, metres. Organized when height > 1: point
/// (u, v) is points[v * width + u], and invalid pixels are NaN (the structure is kept).
struct PointCloud {
  int width = 0;
  int height = 1;
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Matrix<std::uint8_t, 3, 1>> rgb;  ///< empty, or one per point
  std::vector<Eigen::Vector3f> normals;                ///< empty, or one per point (NaN if unknown)
  Eigen::Vector3d sensor_origin = Eigen::Vector3d::Zero();
  Eigen::Quaterniond sensor_orientation = Eigen::Quaterniond::Identity();

  bool organized() const { return height > 1; }
  std::size_t size() const { return points.size(); }
};

/// The vertices of a PLY file (a point cloud as RealSense's viewer, Open3D, CloudCompare or
/// MeshLab write one; faces, if any, are not read) as an unorganized cloud, in the file's frame,
/// with their colours and normals when it has them and the identity sensor pose. Read by Assimp,
/// ASCII or binary. Throws InputError naming the file when it cannot be read or holds no vertex.
PointCloud loadPlyPoints(const std::string& path);

}  // namespace raygrasp

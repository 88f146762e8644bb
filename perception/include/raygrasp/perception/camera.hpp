#pragma once
// Pinhole camera model of a depth sensor: optical axis +z, x right, y down (the PCL/ROS optical
// frame). Used to back-project depth images, to render synthetic scans and to test whether a
// hypothesised surface point would have been visible.

#include <Eigen/Core>

#include "raygrasp/geometry/point_cloud.hpp"

namespace raygrasp {

struct CameraIntrinsics {
  double fx = 525.0, fy = 525.0;  ///< focal lengths, pixels
  double cx = 319.5, cy = 239.5;  ///< principal point, pixels
  int width = 640, height = 480;  ///< image size, pixels

  /// Pixel (u, v) of a point in the sensor frame; false if z <= 0.
  bool project(const Eigen::Vector3d& p_S, double* u, double* v) const;
  /// Unit ray direction in the sensor frame through the centre of pixel (u, v).
  Eigen::Vector3d rayDirection(double u, double v) const;
};

/// Reads fx fy cx cy (and optional width height) from a YAML or JSON file: either the keys
/// fx, fy, cx, cy at the top level or a ROS camera_info `K`/`camera_matrix.data` 3x3 row-major
/// matrix. Throws InputError naming the file and the missing/invalid key.
CameraIntrinsics loadIntrinsics(const std::string& path);

/// Least-squares fit of the pinhole intrinsics of an organized cloud (u = fx x/z + cx,
/// v = fy y/z + cy over its valid points, in the sensor frame given by sensor_origin /
/// sensor_orientation). Returns false when the cloud is not organized or has fewer than 100 valid
/// points, or when the fit residual exceeds max_rms_px (the cloud is not a pinhole image).
bool estimateIntrinsics(const PointCloud& organized, CameraIntrinsics* intrinsics, double max_rms_px = 2.0);

}  // namespace raygrasp

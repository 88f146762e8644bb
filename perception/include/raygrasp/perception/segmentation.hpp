#pragma once
// Table-top scene segmentation: workspace crop, normals oriented toward the sensor, the supporting
// plane, and the objects standing on it. Organized clouds use integral-image normals,
// OrganizedMultiPlaneSegmentation and organized connected components; unorganized clouds use
// k-nearest-neighbour normals, RANSAC and Euclidean clustering. All in the scan frame.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "raygrasp/geometry/plane.hpp"
#include "raygrasp/geometry/point_cloud.hpp"

namespace raygrasp {

struct SegmentationOptions {
  // Workspace crop (points outside become NaN; the organized structure is kept).
  double min_range_m = 0.2;           ///< distance from the sensor origin
  double max_range_m = 2.0;
  // Normals.
  double normal_max_depth_change = 0.02;   ///< integral-image: depth discontinuity factor
  double normal_smoothing_px = 10.0;       ///< integral-image: smoothing window
  int normal_k = 20;                       ///< unorganized: neighbours per normal
  // Supporting plane.
  int plane_min_inliers = 3000;            ///< smallest plane accepted as the support
  double plane_angular_threshold_rad = 0.1;   ///< organized: normal agreement within a plane
  double plane_distance_threshold_m = 0.02;   ///< point-to-plane tolerance
  int ransac_iterations = 500;             ///< unorganized only
  unsigned long seed = 1;                  ///< RANSAC seed
  // Objects above the plane.
  double min_height_m = 0.008;             ///< points closer to the plane belong to the table
  double max_height_m = 0.5;               ///< above this: not on the table
  double cluster_tolerance_m = 0.015;      ///< neighbour distance within one object
  int min_object_points = 300;
  int max_object_points = 200000;
  bool require_above_support = true;       ///< object centroid projects inside the table's hull

  /// Throws InputError naming the first invalid field.
  void validate() const;
};


struct SegmentedObject {
  int id = 0;                      ///< 0, 1, ... by decreasing point count
  std::vector<int> indices;        ///< into SceneSegmentation::cloud
  /// The object's points with normals. For organized scans: the image window holding the object
  /// (pixels of other things NaN), `window_u0/v0` the window's top-left pixel in the scan.
  PointCloud cloud;
  int window_u0 = 0, window_v0 = 0;
  Eigen::AlignedBox3d bbox;        ///< axis-aligned box of the points, scan frame
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

struct SceneSegmentation {
  PointCloud cloud;                ///< the cropped scan with normals (same layout as the input)
  bool plane_found = false;
  Plane plane;                     ///< the table, scan frame, normal toward the sensor (up)
  int plane_inliers = 0;
  std::vector<int> plane_indices;  ///< support inliers, into cloud
  std::vector<SegmentedObject> objects;
  int finite_points = 0;           ///< finite points after the crop
  std::string note;                ///< why no plane / no object (empty otherwise)
};

/// Crops, estimates normals, finds the support plane and the objects on it.
/// Throws InputError if the cloud is empty or has no finite point inside the workspace.
SceneSegmentation segmentScene(const PointCloud& scan, const SegmentationOptions& options = {});

}  // namespace raygrasp

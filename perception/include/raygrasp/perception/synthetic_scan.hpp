#pragma once
// Synthetic depth scans of a mesh by a virtual pinhole depth camera (ray casting through
// geometry/raycast.hpp), for regression tests and `raygrasp synth`.
//
// View: the camera sits at   target + dist * (cos(el) cos(az), cos(el) sin(az), sin(el))
// in the mesh frame O (z up), target = centre of the mesh's bounding box, looking at the target
// with the image "up" along +z of O. Sensor frame S: +z optical axis, +x right, +y down.
// Noise (when sigma > 0): along each pixel's ray, depth z gets N(0, (sigma * (z / 1 m)^2)^2), then
// the depth is quantised as a stereo/structured-light sensor would: disparity
// d = fx * baseline / z rounded to 1/subpixel pixels, z = fx * baseline / d.

#include <Eigen/Geometry>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/plane.hpp"
#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/perception/camera.hpp"

namespace raygrasp {

struct SyntheticView {
  double azimuth_rad = 0.0;
  double elevation_rad = 0.5;
  double distance_m = 0.7;
};

struct SyntheticScanOptions {
  CameraIntrinsics camera;          ///< default 640x480, fx = fy = 525, cx = 319.5, cy = 239.5
  double noise_sigma_m = 0.0;       ///< depth noise at 1 m; 0 = exact depths, no quantisation
  double baseline_m = 0.075;        ///< stereo baseline of the quantisation model
  double disparity_subpixel = 8.0;  ///< disparity steps per pixel
  bool table = false;               ///< a table plane z = min z of the mesh (O frame)
  double table_half_size_m = 0.5;   ///< square table around the target
  double max_range_m = 4.0;         ///< farther hits are no measurement
  unsigned long seed = 1;
  void validate() const;  ///< InputError naming the invalid field
};

struct SyntheticScan {
  PointCloud cloud;                                        ///< organized, sensor frame (identity VIEWPOINT)
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();  ///< mesh frame O in the sensor frame S
  Plane table_S;                                           ///< the table in S, normal up (toward the camera), if table
  int object_pixels = 0;                                   ///< pixels that see the mesh
};

/// Renders `mesh_O`. Throws InputError if the view or options are invalid.
SyntheticScan renderSyntheticScan(const TriangleMesh& mesh_O, const SyntheticView& view,
                                  const SyntheticScanOptions& options = {});

}  // namespace raygrasp

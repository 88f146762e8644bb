#pragma once
// The partial polygonal model of one segmented object: the surface the sensor saw, triangles
// wound counter-clockwise seen from the sensor (outward normals face the sensor).

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/point_cloud.hpp"

namespace raygrasp {

struct PartialMeshOptions {
  // Organized clouds: OrganizedFastMesh on the image grid; unorganized ones: the Delaunay
  // triangulation of the points in the sensor's image plane. Both drop long edges and shadow faces.
  int triangle_pixel_size = 1;  ///< grid step in pixels
  /// Longest edge kept: a + b*r + c*r^2, r the range from the sensor (m); drops the faces that
  /// bridge depth discontinuities.
  double max_edge_a_m = 0.01, max_edge_b = 0.0, max_edge_c_per_m = 0.012;
  /// Shadow faces (nearly parallel to the viewing ray) are dropped when the angle between the
  /// ray and the face is below this.
  double shadow_angle_rad = 0.14;
  /// Taubin lambda|mu smoothing passes over the vertices (sensor noise off the normals the
  /// planner uses; the surface does not shrink). 0: the raw measured points.
  int smoothing_iterations = 5;
  void validate() const;  ///< InputError naming the invalid field
};

/// Meshes `object_cloud` (organized window or unorganized points of one view, scan frame, with
/// the sensor pose; every triangle faces the sensor). Unused and NaN points are
/// dropped from the vertex list. May return an empty mesh (too few points); never throws on
/// valid options.
TriangleMesh buildPartialMesh(const PointCloud& object_cloud, const PartialMeshOptions& options = {});

}  // namespace raygrasp

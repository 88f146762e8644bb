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
#include <vector>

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

/// Renders `mesh_O`. Throws InputError if the view or options are invalid. With
/// `triangle_of_pixel`, also the mesh triangle each pixel sees (-1: table, nothing or dropped).
SyntheticScan renderSyntheticScan(const TriangleMesh& mesh_O, const SyntheticView& view,
                                  const SyntheticScanOptions& options = {},
                                  std::vector<int>* triangle_of_pixel = nullptr);

// ---- Cluttered table-top scenes with ground truth (issue 16: a held-out segmentation benchmark)
//
// Table frame W: the table is z = 0, z up. Each object rests, with its lowest point on the table
// (or on the top face of a box when stacked) and a random yaw, in one of its resting poses drawn
// at random: as the mesh is given (z up), or on a face of its bounding box when that is stable
// (tipping it takes 15 degrees or more: the centre of mass projects inside the convex hull of
// the vertices within 0.5 mm of the table by tan(15 deg) times its height: a box on its faces
// that are not too narrow, a can upright only). The
// first object stands at a random point of the placement region; every further one is pushed
// along a random horizontal direction toward an object already placed until its gap to the
// nearest placed object is the drawn gap (touching, or uniform in [touching_gap_m, max_gap_m]), the gap being
// FCL's mesh-mesh distance. An object must keep its whole footprint inside the region and must
// not collide with any placed object (FCL triangle tests, plus a containment test of one vertex
// of each mesh in the other for a mesh entirely inside another).

/// One placed object: an index into the scene's mesh list and the pose of its frame O in W.
struct SceneObject {
  int mesh = 0;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
};

struct ClutterOptions {
  int count = 3;                  ///< objects to place (the meshes drawn in a seeded shuffled cycle)
  double region_half_x_m = 0.30;  ///< footprints stay inside |x| <= this, |y| <= region_half_y_m
  double region_half_y_m = 0.22;
  double max_gap_m = 0.010;        ///< gaps between neighbours: uniform in [touching_gap_m, this] ...
  double touching_fraction = 0.3;  ///< ... or, with this probability, touching_gap_m
  double touching_gap_m = 0.0005;  ///< "touching": far below the sensor's depth resolution
  bool stack = false;              ///< the last object (the first mesh a placed top carries) rests on a flat top
  int tries_per_object = 200;
  unsigned long seed = 1;
  void validate() const;  ///< InputError naming the invalid field
};

/// Places `options.count` objects drawn from `meshes_O` (each used once before any repeats, in a
/// seeded order). Throws InputError("no room ...") when an object cannot be placed in the region
/// within tries_per_object draws, or when stack finds no box with a flat top to carry it.
std::vector<SceneObject> placeClutter(const std::vector<TriangleMesh>& meshes_O, const ClutterOptions& options);

/// A seeded camera for a table-top scene, Kinect-like: azimuth uniform in [0, 360) degrees,
/// elevation in [40, 60] degrees, 0.7-1.0 m from the scene's centre.
SyntheticView randomTableView(unsigned long seed);

struct SyntheticScene {
  SyntheticScan scan;              ///< X_SO is X_SW here (the table frame in S)
  std::vector<int> labels;         ///< per pixel: 0 table, background or no depth; object k -> k + 1
  std::vector<int> object_pixels;  ///< pixels that see each object
};

/// Renders the posed objects (view about the centre of their bounding box, as renderSyntheticScan)
/// on the table plane z = 0 of W (when options.table).
SyntheticScene renderSyntheticScene(const std::vector<TriangleMesh>& meshes_O, const std::vector<SceneObject>& objects,
                                    const SyntheticView& view, const SyntheticScanOptions& options = {});

}  // namespace raygrasp

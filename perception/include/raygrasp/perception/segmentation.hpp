#pragma once
// Table-top scene segmentation: workspace crop, normals oriented toward the sensor, the supporting
// plane, and the objects standing on it. Organized clouds use integral-image normals and
// OrganizedMultiPlaneSegmentation for the table; unorganized clouds k-nearest-neighbour normals
// and RANSAC. The points above the table are split into objects model-free by supervoxels and
// Locally Convex Connected Patches (Papon et al., CVPR 2013; Stein et al., CVPR 2014): touching
// objects meet at a concave edge, which LCCP does not cross. A segment is an object when most of
// its points lie inside the table's extent (the ExtractPolygonalPrismData idiom: the convex hull
// of the table's inliers); the others are reported as off-table. All in the scan frame.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "raygrasp/geometry/plane.hpp"
#include "raygrasp/geometry/point_cloud.hpp"

namespace raygrasp {

struct SegmentationOptions {
  // Workspace crop (points outside become NaN; the organized structure is kept).
  double min_range_m = 0.2;  ///< distance from the sensor origin
  double max_range_m = 2.0;
  // Normals.
  double normal_max_depth_change = 0.02;  ///< integral-image: depth discontinuity factor
  double normal_smoothing_px = 10.0;      ///< integral-image: smoothing window
  int normal_k = 20;                      ///< unorganized: neighbours per normal
  // Supporting plane.
  int plane_min_inliers = 3000;              ///< smallest plane accepted as the support
  double plane_angular_threshold_rad = 0.1;  ///< organized: normal agreement within a plane
  double plane_distance_threshold_m = 0.02;  ///< point-to-plane tolerance
  int ransac_iterations = 500;               ///< unorganized only
  unsigned long seed = 1;                    ///< RANSAC seed
  // Objects above the plane.
  double min_height_m = 0.008;         ///< points closer to the plane belong to the table
  double max_height_m = 0.5;           ///< above this: not on the table
  double cluster_tolerance_m = 0.015;  ///< unused by the supervoxel segmentation (CLI compatibility)
  /// Smaller segments are not objects. 500 points is the smallest part the reference scorer
  /// counts (osd-score.py: ~3 x 3 cm seen at 0.8 m by a VGA depth camera); a smaller segment is a
  /// fragment (a glimpse of an occluded object, a piece of a concave wall) too sparse to plan on.
  int min_object_points = 500;
  int max_object_points = 200000;
  /// Objects must stand inside the table's extent: most of their points project into the convex
  /// hull of the table's inliers. false: anything above the plane counts.
  bool require_above_support = true;
  // Supervoxels (pcl::SupervoxelClustering) and LCCP (pcl::LCCPSegmentation); the defaults are
  // Stein et al.'s for Kinect table-top scenes.
  double voxel_resolution_m = 0.0075;  ///< supervoxel octree leaf size
  double seed_resolution_m = 0.03;     ///< supervoxel seed spacing
  double color_importance = 0.0;       ///< supervoxel distance weights
  double spatial_importance = 1.0;
  double normal_importance = 4.0;
  double concavity_tolerance_deg = 10.0;  ///< LCCP: concave edges flatter than this still join
  double smoothness_threshold = 0.1;      ///< LCCP: step between patches (in seed resolutions)
  int lccp_k_factor = 0;                  ///< LCCP extended convexity (0 = off, 1 = on)
  bool lccp_sanity_check = true;          ///< LCCP sanity criterion (singular convex edges do not join)
  int min_segment_supervoxels = 3;        ///< smaller LCCP segments merge into their neighbour
  /// Support reasoning over the LCCP segments (segmentation.cpp): a segment that neither stands
  /// on the table (lowest point within support_gap_m of the table band) nor rests on, carries or
  /// rises above an adjacent segment, nor is seen past its edge in the organized image (see
  /// depth_discontinuity_ratio), nor may stand out of sight (its lower edge in the image borders
  /// the table, or other segments across a crease with it), hangs on it and is part of it; a
  /// segment on top of an adjacent one whose junction bends by less than 2 x
  /// concavity_tolerance_deg is part of it.
  bool support_merge = true;
  double support_gap_m = 0.005;
  /// An object resting on another's horizontal top face is a segment of its own (segmentation.cpp,
  /// splitStacked): the segment's points standing over the face's extent, more than min_height_m
  /// above it, in one cluster of at least min_object_points points.
  bool split_stacked = true;
  /// Two neighbouring pixels lie across a depth discontinuity (one occludes the other) when their
  /// depths differ by more than this fraction of the nearer depth: 2 % is 16 mm at 0.8 m, several
  /// times a structured-light sensor's depth step there and less than a mug's diameter. The
  /// support merge does not join a hanging segment to a neighbour it is mostly hidden behind.
  double depth_discontinuity_ratio = 0.02;
  /// Organized images: a region of the table band (below min_height_m) that objects enclose in
  /// the image (no path to the table through table pixels, the border, dropouts reaching out or a
  /// depth discontinuity), of at least min_object_points pixels and whose median height rises at
  /// least floor_min_rise_m above the table pixels around it, is an object's floor seen over its
  /// rim (a bowl's inside bottom, as low as the table within the band): a segment of its own, as
  /// OSD labels it. The table seen through a gap or a handle's loop lies on the table's plane
  /// (within ~0.5 mm at 0.8 m; a floor rises by its bottom's thickness).
  bool enclosed_floors = true;
  double floor_min_rise_m = 0.002;

  /// Throws InputError naming the first invalid field.
  void validate() const;
};

struct SegmentedObject {
  int id = 0;                ///< 0, 1, ... by decreasing point count
  std::vector<int> indices;  ///< into SceneSegmentation::cloud
  /// The object's points with normals. For organized scans: the image window holding the object
  /// (pixels of other things NaN), `window_u0/v0` the window's top-left pixel in the scan.
  PointCloud cloud;
  int window_u0 = 0, window_v0 = 0;
  Eigen::AlignedBox3d bbox;  ///< axis-aligned box of the points, scan frame
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

/// A segment above the plane that is not planned: outside the table's extent.
struct OffTableSegment {
  std::vector<int> indices;  ///< into SceneSegmentation::cloud
  Eigen::AlignedBox3d bbox;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  std::string reason;  ///< "outside the table's extent"
};

struct SceneSegmentation {
  PointCloud cloud;  ///< the cropped scan with normals (same layout as the input)
  bool plane_found = false;
  Plane plane;  ///< the table, scan frame, normal toward the sensor (up)
  int plane_inliers = 0;
  std::vector<int> plane_indices;  ///< support inliers, into cloud
  std::vector<SegmentedObject> objects;
  std::vector<OffTableSegment> off_table;  ///< segments beyond the table's extent
  /// Convex hull of the table's inliers projected into the plane (scan frame, counter-clockwise
  /// seen from above), the table's extent.
  std::vector<Eigen::Vector3d> table_hull;
  int finite_points = 0;  ///< finite points after the crop
  std::string note;       ///< why no plane / no object (empty otherwise)
};

/// Crops, estimates normals, finds the support plane and the objects on it. Deterministic: the
/// same scan and options give the same objects (LCCP and supervoxels have no randomness; the
/// unorganized RANSAC is seeded).
/// Throws InputError if the cloud is empty or has no finite point inside the workspace.
SceneSegmentation segmentScene(const PointCloud& scan, const SegmentationOptions& options = {});

}  // namespace raygrasp

#pragma once
// Pinhole camera model of a depth sensor: optical axis +z, x right, y down (the PCL/ROS optical
// frame). Used to back-project depth images, to render synthetic scans and to test whether a
// hypothesised surface point would have been visible.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "raygrasp/geometry/point_cloud.hpp"

namespace raygrasp {

/// Lens models of an intrinsics file's distortion coefficients (OpenCV's and ROS's names).
enum class DistortionModel {
  kRadialTangential,  ///< OpenCV's default, ROS plumb_bob / rational_polynomial: k1 k2 p1 p2 [k3 [k4 k5 k6 [s1..s4 [tx
                      ///< ty]]]]
  kEquidistant,       ///< cv::fisheye, ROS equidistant: k1 k2 k3 k4
};

struct CameraIntrinsics {
  double fx = 525.0, fy = 525.0;  ///< focal lengths, pixels
  double cx = 319.5, cy = 239.5;  ///< principal point, pixels
  int width = 640, height = 480;  ///< image size, pixels
  /// Lens distortion of the recorded image, OpenCV's coefficient order; empty or all zero for a
  /// pinhole image. project() and rayDirection() are the pinhole model: a distorted depth image is
  /// resampled onto the pinhole grid (undistortDepthImage) before it is back-projected.
  std::vector<double> distortion;
  DistortionModel distortion_model = DistortionModel::kRadialTangential;

  /// Whether any distortion coefficient is non-zero.
  bool distorted() const;

  /// Pixel (u, v) of a point in the sensor frame; false if z <= 0.
  bool project(const Eigen::Vector3d& p_S, double* u, double* v) const;
  /// Unit ray direction in the sensor frame through the centre of pixel (u, v).
  Eigen::Vector3d rayDirection(double u, double v) const;
};

/// Reads fx fy cx cy (and optional width height) from a YAML or JSON file: either the keys
/// fx, fy, cx, cy at the top level or a ROS camera_info `K`/`camera_matrix.data` 3x3 row-major
/// matrix; or from an OpenCV calibration file (%YAML:1.0, camera_matrix). Distortion: ROS `D` or
/// `distortion_coefficients.data`, OpenCV `distortion_coefficients`, with an optional
/// `distortion_model` (plumb_bob, rational_polynomial, equidistant / fisheye). Throws InputError
/// naming the file and the missing/invalid key, a coefficient count the model does not have, or
/// an unknown model.
CameraIntrinsics loadIntrinsics(const std::string& path);

/// The depth image (row-major, width x height, 0 = no depth) as a pinhole camera with the same
/// fx fy cx cy would have recorded it: each output pixel takes the depth of the input pixel
/// nearest to where its ray falls in the distorted image (cv::initUndistortRectifyMap or
/// cv::fisheye::initUndistortRectifyMap, cv::remap with INTER_NEAREST; interpolating would invent
/// depths between surfaces at depth edges). A depth is the z coordinate of the point, which the
/// lens moves across the image but not along the optical axis. Returns the input when
/// !intrinsics.distorted().
std::vector<std::uint16_t> undistortDepthImage(const std::vector<std::uint16_t>& depth, int width, int height,
                                               const CameraIntrinsics& intrinsics);

/// Least-squares fit of the pinhole intrinsics of an organized cloud (u = fx x/z + cx,
/// v = fy y/z + cy over its valid points, in the sensor frame given by sensor_origin /
/// sensor_orientation). Returns false when the cloud is not organized or has fewer than 100 valid
/// points, or when the fit residual exceeds max_rms_px (the cloud is not a pinhole image).
bool estimateIntrinsics(const PointCloud& organized, CameraIntrinsics* intrinsics, double max_rms_px = 2.0);

/// The pinhole camera of an organized cloud, found from its points alone: its pose in the cloud's
/// frame and its intrinsics.
struct ResectedView {
  Eigen::Vector3d origin_W = Eigen::Vector3d::Zero();        ///< optical centre, cloud frame
  Eigen::Quaterniond R_WS = Eigen::Quaterniond::Identity();  ///< sensor frame S in the cloud frame
  CameraIntrinsics camera;                                   ///< zero skew; the cloud's width and height
  double rms_px = 0.0;                                       ///< reprojection residual of the fit
};

/// Camera resection of an organized cloud stored in any frame (a scan transformed into a robot's
/// base frame, its VIEWPOINT left at the identity as pcl::transformPointCloud leaves it): the
/// direct linear transform of pixel (column, row) against point, normalised (Hartley and
/// Zisserman, Multiple View Geometry, 2nd ed., algorithm 7.1), its 3x3 part split by an RQ
/// decomposition into upper-triangular intrinsics and a rotation, the optical centre its null
/// space. The points' depths come out positive (they are in front of the camera). Returns false
/// when the cloud is not organized or has fewer than 100 valid points, or when the camera found
/// is not the optical frame's (+x right, +y down: a mirrored grid), has a skew over 1e-3 of its
/// focal length, or reprojects the points with an RMS over max_rms_px.
bool resectOrganizedView(const PointCloud& organized, ResectedView* view, double max_rms_px = 0.5);

/// Limits of organizeSingleView.
struct OrganizeOptions {
  double max_half_angle_rad = 1.2;    ///< every point within this angle of the optical axis
  double max_hidden_fraction = 0.05;  ///< share of points that may lie behind another's pixel
  double hidden_depth_m = 0.02;       ///< "behind": farther than this past the pixel's nearest point
  long max_pixels = 4000000;          ///< largest image
  void validate() const;
};

/// What organizeSingleView made of a cloud.
struct OrganizeResult {
  bool ok = false;
  std::string reason;          ///< why not, when !ok
  PointCloud organized;        ///< the image (NaN where no point fell), scan frame, same sensor pose
  CameraIntrinsics camera;     ///< the virtual pinhole camera of the image
  bool grid = false;           ///< the points lay on a pinhole pixel grid (an organized scan stored unorganized)
  double hidden_fraction = 0;  ///< points dropped because a nearer point took their pixel
  double merged_fraction = 0;  ///< points dropped because one at the same depth took their pixel
  double hole_fraction = 0;    ///< empty pixels between filled ones along the rows
};

/// The image of an unorganized cloud in the pinhole camera whose pixel grid its points lie on,
/// at its sensor pose: an organized scan stored without its image structure (a crop or NaN filter
/// that dropped it, as PCL's filters do by default) goes the organized way again, with image
/// normals, planar regions and the pixels' evidence of seen free space. The grid's pitch per axis
/// is the points' median spacing to their row and column neighbours in the image plane z = 1 of
/// the sensor frame; its phase the circular mean of their fractional pixel coordinates; the
/// intrinsics the least-squares fit of pixel index against image-plane coordinate, the index
/// origin at the smallest one. Each pixel keeps its nearest point. Refused (ok false, with the
/// reason) when the cloud is organized, has fewer than 100 finite points, has points behind the
/// sensor or more than max_half_angle_rad off its axis, when fewer than 80 % of its points lie
/// within 0.2 px of a grid's pixel centres (scattered points: a voxel-downsampled, laser or
/// merged cloud stays unorganized), when the grid exceeds max_pixels, or when more than
/// max_hidden_fraction of the points lie behind a nearer point of their pixel.
OrganizeResult organizeSingleView(const PointCloud& cloud, const OrganizeOptions& options = {});

}  // namespace raygrasp

#pragma once
// Scan input and output: PCD files (PCL's reader, after our own header validation), 16-bit depth
// PNGs (libpng, geometry/png.hpp; any depth unit), and a binary organized PCD writer for
// synthetic scans.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/perception/camera.hpp"

namespace raygrasp {

/// How many points a scan may bring into the flow (issue 19: a 5-million-point cloud is scanned
/// within 2 GB peak). `scan --max-points`.
struct ScanLoadOptions {
  /// An unorganized cloud with more points is voxel-downsampled on load to at most this many
  /// (PCL's VoxelGrid, the smallest cell that fits; ScanLoadInfo reports it). An organized scan
  /// (an image, whose pixel grid the flow needs) with more points, and any PCD whose header
  /// promises more than kRefuseFactor times this many, are refused before the data is decoded,
  /// with InputError naming --max-points. 0: no limit.
  std::size_t max_points = 2000000;
  static constexpr std::size_t kRefuseFactor = 20;
};

/// What loading did to the cloud.
struct ScanLoadInfo {
  std::size_t points_in_file = 0;  ///< points the file holds
  std::size_t points_kept = 0;     ///< points after downsampling (== points_in_file if none)
  double voxel_m = 0.0;            ///< voxel cell size used; 0: not downsampled
  /// The VIEWPOINT did not project an organized scan's points onto their pixels, and the sensor
  /// pose is the scan's own camera, found by resection (resectOrganizedView), at this RMS.
  bool viewpoint_resected = false;
  double viewpoint_rms_px = 0.0;
  bool downsampled() const { return voxel_m > 0.0; }
  /// points_in_file / points_kept (1 when not downsampled).
  double factor() const { return points_kept ? static_cast<double>(points_in_file) / points_kept : 1.0; }
};

/// Reads a PCD file (ascii, binary or binary_compressed; organized or not; fields x y z required,
/// rgb/rgba and normal_x/y/z used when present). VIEWPOINT sets sensor_origin and
/// sensor_orientation (an orientation that puts every point behind the sensor, as old PCL files
/// write it, is replaced by the identity); points stay in the file's frame. Invalid points become NaN, keeping the
/// organized structure. Throws InputError naming the file for a missing file, a malformed or
/// lying header (e.g. POINTS larger than the data, WIDTH*HEIGHT != POINTS), truncated data, an
/// empty cloud or a cloud without a single finite point.
PointCloud loadPcd(const std::string& path);
/// Same with a point budget (ScanLoadOptions); `info` (optional) says what was kept.
PointCloud loadPcd(const std::string& path, const ScanLoadOptions& options, ScanLoadInfo* info = nullptr);

/// One scalar integer field of a PCD file (e.g. the per-point ground-truth `label` of a labelled
/// data set), one value per point in file order. Throws InputError naming the file if it is not a
/// valid PCD or has no such field (or the field is not a 1-, 2- or 4-byte integer).
std::vector<std::uint32_t> loadPcdLabels(const std::string& path, const std::string& field = "label");

/// Reads a 16-bit single-channel PNG of depths (`depth_scale_m` metres per unit, 0 = no
/// measurement) and back-projects it with `intrinsics` into an organized cloud in the sensor
/// frame. Throws InputError for a missing/unreadable file, a non-16-bit image, an image whose size
/// differs from intrinsics.width/height (when those are set > 0) or an image without any depth.
PointCloud loadDepthPng(const std::string& path, const CameraIntrinsics& intrinsics, double depth_scale_m = 0.001);

/// True for a path ending in .png (any case): a depth image; .pcd (any case) is a point cloud.
bool isDepthImagePath(const std::string& path);

/// loadPcd for *.pcd; loadDepthPng for *.png (intrinsics_path is then required: InputError if
/// empty; depth_units_per_m: 1000 for millimetres, 5000 for TUM RGB-D). Any other extension is
/// refused.
PointCloud loadScan(const std::string& path, const std::string& intrinsics_path = "",
                    double depth_units_per_m = 1000.0);
/// Same with a point budget for PCD files (ScanLoadOptions); `info` (optional) says what was kept.
PointCloud loadScan(const std::string& path, const std::string& intrinsics_path, const ScanLoadOptions& options,
                    ScanLoadInfo* info = nullptr, double depth_units_per_m = 1000.0);

/// Writes a binary PCD (fields x y z, plus rgb when present) with WIDTH/HEIGHT of the cloud and
/// the VIEWPOINT of its sensor pose, atomically. `comment` lines (without the leading '#') go
/// into the header.
void writePcd(const std::string& path, const PointCloud& cloud, const std::string& comment = "");

/// Writes a labelled binary PCD in the layout of the (m)OSD scenes: fields `label x y z rgba`
/// (label and rgba uint32; rgba = 0xffRRGGBB, the cloud's rgb or 0), one label per point
/// (`labels.size()` = number of points), atomically. Same header as writePcd.
void writeLabelledPcd(const std::string& path, const PointCloud& cloud, const std::vector<std::uint32_t>& labels,
                      const std::string& comment = "");

}  // namespace raygrasp

#pragma once
// Scan input and output: PCD files (PCL's reader, after our own header validation), 16-bit depth
// PNGs in millimetres (libpng, geometry/png.hpp), and a binary organized PCD writer for synthetic scans.

#include <string>

#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/perception/camera.hpp"

namespace raygrasp {

/// Reads a PCD file (ascii, binary or binary_compressed; organized or not; fields x y z required,
/// rgb/rgba and normal_x/y/z used when present). VIEWPOINT sets sensor_origin and
/// sensor_orientation (an orientation that puts every point behind the sensor, as old PCL files
/// write it, is replaced by the identity); points stay in the file's frame. Invalid points become NaN, keeping the
/// organized structure. Throws InputError naming the file for a missing file, a malformed or
/// lying header (e.g. POINTS larger than the data, WIDTH*HEIGHT != POINTS), truncated data, an
/// empty cloud or a cloud without a single finite point.
PointCloud loadPcd(const std::string& path);

/// Reads a 16-bit single-channel PNG of depths (`depth_scale_m` metres per unit, 0 = no
/// measurement) and back-projects it with `intrinsics` into an organized cloud in the sensor
/// frame. Throws InputError for a missing/unreadable file, a non-16-bit image, an image whose size
/// differs from intrinsics.width/height (when those are set > 0) or an image without any depth.
PointCloud loadDepthPng(const std::string& path, const CameraIntrinsics& intrinsics,
                        double depth_scale_m = 0.001);

/// loadPcd for *.pcd; loadDepthPng for *.png (intrinsics_path is then required: InputError if
/// empty). Any other extension is refused.
PointCloud loadScan(const std::string& path, const std::string& intrinsics_path = "");

/// Writes a binary PCD (fields x y z, plus rgb when present) with WIDTH/HEIGHT of the cloud and
/// the VIEWPOINT of its sensor pose, atomically. `comment` lines (without the leading '#') go
/// into the header.
void writePcd(const std::string& path, const PointCloud& cloud, const std::string& comment = "");

}  // namespace raygrasp

#pragma once
// A synthetic scan with a known camera for the camera tests (organize_test, camera_test): a
// 60 x 100 x 150 mm box on a table, seen from 0.8 m at azimuth 0.4 rad and elevation 0.6 rad.

#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

namespace raygrasp::test {

inline SyntheticScan boxOnTable(const CameraIntrinsics& camera, double noise) {
  SyntheticScanOptions opt;
  opt.camera = camera;
  opt.table = true;
  opt.noise_sigma_m = noise;
  SyntheticView view;
  view.azimuth_rad = 0.4;
  view.elevation_rad = 0.6;
  view.distance_m = 0.8;
  return renderSyntheticScan(makeBoxMesh(Eigen::Vector3d(0.06, 0.1, 0.15)), view, opt);
}

}  // namespace raygrasp::test

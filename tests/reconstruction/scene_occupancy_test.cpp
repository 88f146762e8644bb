// Scene occupancy from a synthetic scan of a box on a table: free in front of the seen
// surface, occupied on it, unknown behind it and under the table.
#include "raygrasp/reconstruction/scene_occupancy.hpp"

#include <gtest/gtest.h>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

using namespace raygrasp;

TEST(SceneOccupancy, FreeOccupiedUnknownAroundASyntheticBox) {
  SyntheticView view;
  view.azimuth_rad = 0.0;
  view.elevation_rad = 0.5;
  view.distance_m = 0.6;
  SyntheticScanOptions opt;
  opt.table = true;
  const SyntheticScan s = renderSyntheticScan(makeBoxMesh(Eigen::Vector3d(0.05, 0.05, 0.05)), view, opt);
  Eigen::AlignedBox3d region;
  region.setEmpty();
  const Eigen::Isometry3d& X = s.X_SO;
  for (double x : {-0.2, 0.2})
    for (double y : {-0.2, 0.2})
      for (double z : {-0.06, 0.2}) region.extend(X * Eigen::Vector3d(x, y, z));
  SceneOccupancyOptions o;
  o.resolution_m = 0.005;
  const OccupancyMap map = buildSceneOccupancy(s.cloud, region, o);
  EXPECT_DOUBLE_EQ(map.resolution_m(), 0.005);
  const Eigen::Vector3d sensor_O = X.inverse() * Eigen::Vector3d::Zero();
  auto at = [&](const Eigen::Vector3d& p_O) { return map.query(X * p_O); };
  // In front of the +x face, toward the sensor: seen through, free.
  const Eigen::Vector3d face(0.05, 0.0, 0.0);
  EXPECT_EQ(at(face + 0.03 * (sensor_O - face).normalized()), Occupancy::Free);
  // On the top face (seen): occupied. Just inside it: occupied or unknown, never free.
  EXPECT_EQ(at(Eigen::Vector3d(0.0, 0.0, 0.0495)), Occupancy::Occupied);
  EXPECT_NE(at(Eigen::Vector3d(0.0, 0.0, 0.04)), Occupancy::Free);
  // Behind the box (the hidden -x half, and the table's shadow): unknown.
  EXPECT_EQ(at(Eigen::Vector3d(-0.02, 0.0, 0.0)), Occupancy::Unknown);
  EXPECT_EQ(at(Eigen::Vector3d(-0.08, 0.0, -0.04)), Occupancy::Unknown);
  // Under the table: unknown.
  EXPECT_EQ(at(Eigen::Vector3d(0.12, 0.1, -0.1)), Occupancy::Unknown);
  // Above the table beside the box: free.
  EXPECT_EQ(at(Eigen::Vector3d(0.12, 0.1, 0.02)), Occupancy::Free);
}

TEST(SceneOccupancy, BadResolutionIsRefused) {
  SceneOccupancyOptions o;
  o.resolution_m = 0.0;
  EXPECT_THROW(o.validate(), InputError);
}

// OccupancyMap: scans, queries, counts and unknown regions checked against constructions whose
// answer is known by hand, and the .bt round trip.
#include "raygrasp/geometry/occupancy.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "raygrasp/geometry/error.hpp"

using raygrasp::Occupancy;
using raygrasp::OccupancyMap;
namespace fs = std::filesystem;

TEST(Occupancy, ScanClearsTheRaysAndMarksTheEnds) {
  OccupancyMap map(0.01);
  std::vector<Eigen::Vector3f> wall;  // a 20 x 20 cm wall at x = 1 m, seen from the origin
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) wall.emplace_back(1.0f, 0.01f * i + 0.005f, 0.01f * j + 0.005f);
  wall.emplace_back(std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f);  // ignored
  map.insertScan(wall, Eigen::Vector3d::Zero());
  EXPECT_EQ(map.query({1.005, 0.005, 0.005}), Occupancy::Occupied);
  EXPECT_EQ(map.query({0.5, 0.0, 0.0}), Occupancy::Free);
  EXPECT_EQ(map.query({1.5, 0.0, 0.0}), Occupancy::Unknown);  // behind the wall
  EXPECT_EQ(map.query({0.5, 0.5, 0.0}), Occupancy::Unknown);  // outside the view
  EXPECT_FALSE(map.empty());
  const Eigen::AlignedBox3d b = map.knownBounds();
  EXPECT_NEAR(b.max().x(), 1.01, 1e-9);
  EXPECT_NEAR(b.min().x(), 0.0, 1e-9);

  // Max range: the same wall with a 0.5 m range only clears space up to 0.5 m.
  OccupancyMap near(0.01);
  near.insertScan(wall, Eigen::Vector3d::Zero(), 0.5);
  EXPECT_EQ(near.query({1.005, 0.005, 0.005}), Occupancy::Unknown);
  EXPECT_EQ(near.query({0.3, 0.0, 0.0}), Occupancy::Free);
}

TEST(Occupancy, CountsAndUnknownRegions) {
  const double r = 0.01;
  OccupancyMap map(r);
  // Box of 4 x 4 x 4 voxels occupied, a 2 x 4 x 4 slab next to it free.
  map.setBox(Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.04, 0.04, 0.04)), Occupancy::Occupied);
  map.setBox(Eigen::AlignedBox3d(Eigen::Vector3d(0.04, 0, 0), Eigen::Vector3d(0.06, 0.04, 0.04)), Occupancy::Free);
  EXPECT_EQ(map.query({0.035, 0.035, 0.035}), Occupancy::Occupied);
  EXPECT_EQ(map.query({0.045, 0.005, 0.005}), Occupancy::Free);
  EXPECT_EQ(map.query({0.065, 0.005, 0.005}), Occupancy::Unknown);
  EXPECT_EQ(map.query({-0.005, 0.005, 0.005}), Occupancy::Unknown);

  // A 10 x 10 x 10 voxel box from -0.02: 1000 voxels, 64 occupied, 32 free.
  const Eigen::AlignedBox3d box(Eigen::Vector3d::Constant(-0.02), Eigen::Vector3d::Constant(0.08));
  const auto c = map.countCells(box);
  EXPECT_EQ(c.occupied, 64u);
  EXPECT_EQ(c.free, 32u);
  EXPECT_EQ(c.unknown, 1000u - 96u);
  // The same from the region callbacks (volumes), which must tile the box exactly.
  double vol[3] = {0, 0, 0};
  for (Occupancy s : {Occupancy::Free, Occupancy::Occupied, Occupancy::Unknown})
    map.forEachCell(box, s, [&](const Eigen::AlignedBox3d& cell) {
      EXPECT_TRUE(box.contains(cell));
      for (int i = 0; i < 3; ++i) {
        const double k = cell.min()[i] / r;
        EXPECT_NEAR(k, std::round(k), 1e-6);  // voxel-aligned
      }
      vol[int(s)] += cell.volume();
    });
  EXPECT_NEAR(vol[int(Occupancy::Occupied)], 64 * r * r * r, 1e-12);
  EXPECT_NEAR(vol[int(Occupancy::Free)], 32 * r * r * r, 1e-12);
  EXPECT_NEAR(vol[int(Occupancy::Unknown)], 904 * r * r * r, 1e-12);
  // Box edges not on voxel boundaries: voxels whose centre is inside count.
  const auto c2 =
      map.countCells(Eigen::AlignedBox3d(Eigen::Vector3d(0.006, 0.004, 0.004), Eigen::Vector3d(0.016, 0.016, 0.016)));
  EXPECT_EQ(c2.occupied, 4u);  // x: only the centre 0.015 is inside; y, z: 0.005 and 0.015
  EXPECT_EQ(c2.free + c2.unknown, 0u);
  EXPECT_THROW(map.setCell({0, 0, 0}, Occupancy::Unknown), raygrasp::InputError);
}

TEST(Occupancy, EmptyMapIsAllUnknown) {
  OccupancyMap map(0.05);
  EXPECT_TRUE(map.empty());
  EXPECT_TRUE(map.knownBounds().isEmpty());
  const auto c = map.countCells(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.5)));
  EXPECT_EQ(c.unknown, 1000u);
  EXPECT_EQ(c.free + c.occupied, 0u);
  EXPECT_THROW(OccupancyMap(0.0), raygrasp::InputError);
  EXPECT_THROW(OccupancyMap(-1.0), raygrasp::InputError);
}

TEST(Occupancy, BinaryRoundTripAndBadFile) {
  OccupancyMap map(0.02);
  map.setBox(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.1)), Occupancy::Free);
  map.setCell({0.05, 0.05, 0.05}, Occupancy::Occupied);
  const fs::path dir = fs::temp_directory_path() / ("raygrasp_occ_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "scene.bt").string();
  map.writeBinary(path);
  const OccupancyMap back = OccupancyMap::readBinary(path);
  EXPECT_DOUBLE_EQ(back.resolution_m(), 0.02);
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.05, 0.05, 0.05), Eigen::Vector3d(0.01, 0.01, 0.01), Eigen::Vector3d(0.5, 0.5, 0.5)})
    EXPECT_EQ(back.query(p), map.query(p));
  const OccupancyMap copy = map.clone();
  EXPECT_EQ(copy.query({0.05, 0.05, 0.05}), Occupancy::Occupied);

  const std::string bad = (dir / "bad.bt").string();
  std::ofstream(bad) << "not an octree";
  try {
    OccupancyMap::readBinary(bad);
    FAIL();
  } catch (const raygrasp::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos);
  }
  EXPECT_THROW(map.writeBinary((dir / "no_dir" / "x.bt").string()), raygrasp::InputError);
  fs::remove_all(dir);
}

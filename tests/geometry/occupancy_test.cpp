// OccupancyMap: scans, queries, counts and unknown regions checked against constructions whose
// answer is known by hand, and the .bt round trip.
#include "raygrasp/geometry/occupancy.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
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

namespace {

std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A seeded grid of uniform 4^3 blocks (prunable octants, at a random offset to the octree's) with
// single cells of another state scattered over it, around the octree's top-level boundary at 0.
std::vector<std::uint8_t> blockyGrid(const Eigen::Vector3i& n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> state(0, 2), cell(0, 19);
  std::vector<std::uint8_t> g(static_cast<std::size_t>(n.x()) * n.y() * n.z());
  std::vector<std::uint8_t> blocks(1000);
  for (auto& b : blocks) b = static_cast<std::uint8_t>(state(rng));
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const int b = ((x + 1) / 4) + 10 * ((y + 3) / 4) + 100 * ((z + 2) / 4);
        std::uint8_t v = blocks[static_cast<std::size_t>(b % 1000)];
        if (cell(rng) == 0) v = static_cast<std::uint8_t>(state(rng));
        g[(static_cast<std::size_t>(z) * n.y() + y) * n.x() + x] = v;
      }
  return g;
}

}  // namespace

TEST(Occupancy, FromGridIsTheTreeOfSettingEachCell) {
  const double res = 0.01;
  const Eigen::Vector3i i0(-13, 5, -17), n(37, 29, 21);
  const std::vector<std::uint8_t> grid = blockyGrid(n, 7);
  OccupancyMap reference(res);
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const std::uint8_t v = grid[(static_cast<std::size_t>(z) * n.y() + y) * n.x() + x];
        if (v != 0)
          reference.setCell((Eigen::Vector3d(x, y, z) + i0.cast<double>()).array() * res + 0.5 * res,
                            v == 2 ? Occupancy::Occupied : Occupancy::Free);
      }
  const OccupancyMap built = OccupancyMap::fromGrid(res, i0, n, grid);
  // The same octree: the same .bt stream (node for node) and node count.
  const fs::path dir = fs::temp_directory_path() / ("raygrasp_occgrid_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  reference.writeBinary((dir / "a.bt").string());
  built.writeBinary((dir / "b.bt").string());
  EXPECT_EQ(fileBytes((dir / "a.bt").string()), fileBytes((dir / "b.bt").string()));
  fs::remove_all(dir);
  EXPECT_TRUE(reference.knownBounds().isApprox(built.knownBounds()));
  // Every voxel of the grid and of a margin around it answers as set.
  for (int z = -2; z < n.z() + 2; ++z)
    for (int y = -2; y < n.y() + 2; ++y)
      for (int x = -2; x < n.x() + 2; ++x) {
        const Eigen::Vector3d c = (Eigen::Vector3d(x, y, z) + i0.cast<double>()).array() * res + 0.5 * res;
        ASSERT_EQ(built.query(c), reference.query(c)) << x << " " << y << " " << z;
      }
  // The grid read back (toGrid) over a box reaching past it on every side.
  const Eigen::Vector3i r0 = i0 - Eigen::Vector3i(3, 1, 2), rn = n + Eigen::Vector3i(5, 4, 3);
  const std::vector<std::uint8_t> back = built.toGrid(r0, rn);
  for (int z = 0; z < rn.z(); ++z)
    for (int y = 0; y < rn.y(); ++y)
      for (int x = 0; x < rn.x(); ++x) {
        const Eigen::Vector3i g = r0 + Eigen::Vector3i(x, y, z) - i0;
        const bool in = (g.array() >= 0).all() && (g.array() < n.array()).all();
        const std::uint8_t expect = in ? grid[(static_cast<std::size_t>(g.z()) * n.y() + g.y()) * n.x() + g.x()] : 0;
        ASSERT_EQ(back[(static_cast<std::size_t>(z) * rn.y() + y) * rn.x() + x], expect) << x << " " << y << " " << z;
      }
  // Nothing known: an empty map; bad grids are refused.
  EXPECT_TRUE(OccupancyMap::fromGrid(res, i0, n, std::vector<std::uint8_t>(grid.size(), 0)).empty());
  EXPECT_THROW(OccupancyMap::fromGrid(res, i0, n, std::vector<std::uint8_t>(3, 1)), raygrasp::InputError);
  EXPECT_THROW(OccupancyMap::fromGrid(res, i0, n, std::vector<std::uint8_t>(grid.size(), 3)), raygrasp::InputError);
  EXPECT_THROW(OccupancyMap::fromGrid(res, Eigen::Vector3i(32760, 0, 0), n, grid), raygrasp::InputError);
}

TEST(Occupancy, ToGridReadsAScannedMapCellByCell) {
  OccupancyMap map(0.01);
  std::vector<Eigen::Vector3f> wall;  // a tilted wall seen from the origin: free, occupied, unknown
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j) wall.emplace_back(0.3f + 0.004f * i, 0.01f * i + 0.005f, 0.01f * j + 0.005f);
  map.insertScan(wall, Eigen::Vector3d::Zero());
  const Eigen::Vector3i i0(-2, -14, -13), n(40, 28, 26);
  const std::vector<std::uint8_t> g = map.toGrid(i0, n);
  std::size_t known = 0;
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const Occupancy q = map.query((Eigen::Vector3d(x, y, z) + i0.cast<double>()).array() * 0.01 + 0.005);
        const std::uint8_t v = g[(static_cast<std::size_t>(z) * n.y() + y) * n.x() + x];
        ASSERT_EQ(v, q == Occupancy::Unknown ? 0 : q == Occupancy::Free ? 1 : 2);
        known += v != 0;
      }
  EXPECT_GT(known, 1000u);
}

TEST(Occupancy, ClonesAreIndependentOnceWritten) {
  OccupancyMap a(0.01);
  a.setCell({0.005, 0.005, 0.005}, Occupancy::Occupied);
  OccupancyMap b = a.clone();
  b.setCell({0.005, 0.005, 0.005}, Occupancy::Free);
  b.setCell({0.105, 0.005, 0.005}, Occupancy::Occupied);
  EXPECT_EQ(a.query({0.005, 0.005, 0.005}), Occupancy::Occupied);
  EXPECT_EQ(a.query({0.105, 0.005, 0.005}), Occupancy::Unknown);
  EXPECT_EQ(b.query({0.005, 0.005, 0.005}), Occupancy::Free);
  const OccupancyMap c = b.clone();
  b.setBox(Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.2)), Occupancy::Occupied);
  EXPECT_EQ(c.query({0.005, 0.005, 0.005}), Occupancy::Free);
  EXPECT_EQ(c.query({0.055, 0.055, 0.055}), Occupancy::Unknown);
  EXPECT_EQ(b.query({0.055, 0.055, 0.055}), Occupancy::Occupied);
  // A grid-built map's cached bounds follow its writes.
  OccupancyMap g = OccupancyMap::fromGrid(0.01, Eigen::Vector3i::Zero(), Eigen::Vector3i(2, 1, 1), {1, 2});
  EXPECT_NEAR(g.knownBounds().max().x(), 0.02, 1e-12);
  const OccupancyMap g0 = g.clone();
  g.setCell({0.505, 0.005, 0.005}, Occupancy::Free);
  EXPECT_NEAR(g.knownBounds().max().x(), 0.51, 1e-9);
  EXPECT_NEAR(g0.knownBounds().max().x(), 0.02, 1e-12);
}

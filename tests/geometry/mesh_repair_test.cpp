// Mesh repair (CGAL polygon soup): analytic cubes with known defects.
#include "raygrasp/geometry/mesh_repair.hpp"

#include <gtest/gtest.h>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"

using raygrasp::TriangleMesh;

namespace {
// The cube [-1, 1]^3 (volume 8) as a soup: every triangle with its own three vertices.
TriangleMesh soup(const TriangleMesh& m) {
  TriangleMesh s;
  for (const auto& t : m.triangles) {
    const int b = static_cast<int>(s.vertices.size());
    for (int k = 0; k < 3; ++k) s.vertices.push_back(m.vertices[t[k]]);
    s.triangles.emplace_back(b, b + 1, b + 2);
  }
  return s;
}
}  // namespace

TEST(MeshRepair, ClosedMeshIsLeftAlone) {
  TriangleMesh m = raygrasp::makeBoxMesh(Eigen::Vector3d(1, 1, 1));
  const TriangleMesh before = m;
  const raygrasp::MeshRepairReport r = raygrasp::repairMesh(m);
  EXPECT_FALSE(r.needed);
  EXPECT_EQ(m.triangles, before.triangles);
  EXPECT_EQ(m.vertices, before.vertices);
}

TEST(MeshRepair, SoupWithFlippedFacesAndDuplicatesBecomesAClosedOutwardCube) {
  TriangleMesh m = soup(raygrasp::makeBoxMesh(Eigen::Vector3d(1, 1, 1)));
  // Three faces wound the wrong way, one triangle twice, one degenerate triangle.
  for (int i : {0, 5, 9}) std::swap(m.triangles[i][1], m.triangles[i][2]);
  m.triangles.push_back(m.triangles[3]);
  m.triangles.emplace_back(0, 0, 1);
  ASSERT_FALSE(raygrasp::computeMassProperties(m).closed);
  const raygrasp::MeshRepairReport r = raygrasp::repairMesh(m, "cube.obj");
  EXPECT_TRUE(r.needed);
  EXPECT_TRUE(r.closed_after) << r.summary();
  EXPECT_EQ(m.vertices.size(), 8u);
  EXPECT_EQ(m.triangles.size(), 12u);
  EXPECT_EQ(r.faces_removed, 2u);
  EXPECT_EQ(r.points_merged, 36u - 8u);
  const raygrasp::MeshProperties p = raygrasp::computeMassProperties(m);
  EXPECT_TRUE(p.closed);
  EXPECT_NEAR(p.volume_m3, 8.0, 1e-12);  // outward: positive volume
}

TEST(MeshRepair, InsideOutCubeIsTurned) {
  TriangleMesh m = soup(raygrasp::makeBoxMesh(Eigen::Vector3d(1, 1, 1)));
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  const raygrasp::MeshRepairReport r = raygrasp::repairMesh(m);
  EXPECT_TRUE(r.closed_after);
  EXPECT_NEAR(raygrasp::computeMassProperties(m).volume_m3, 8.0, 1e-12);
}

TEST(MeshRepair, AnOpenBoxStaysOpenAndSaysSo) {
  TriangleMesh m = raygrasp::makeBoxMesh(Eigen::Vector3d(1, 1, 1));
  m.triangles.pop_back();
  const raygrasp::MeshRepairReport r = raygrasp::repairMesh(m);
  EXPECT_TRUE(r.needed);
  EXPECT_FALSE(r.closed_after);
  EXPECT_NE(r.summary().find("still open"), std::string::npos);
  EXPECT_EQ(m.triangles.size(), 11u);
}

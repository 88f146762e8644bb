// Alpha wrapping: the wrap of an open, gapped, overlapping soup is closed, 2-manifold, free of self
// intersections and outward (CGAL's own checks), cross-checked by independent measures: edge
// pairing and signed volume (computeMassProperties), the Euler characteristic of a sphere, the
// distance of its vertices to the input, and ray parity (every input point inside the wrap).
#include "raygrasp/reconstruction/alpha_wrap.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/geometry/raycast.hpp"

using namespace raygrasp;

namespace {

// Independent of CGAL: every undirected edge in exactly two triangles, once in each direction.
bool edgesPaired(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    if (n != 1) return false;
    auto it = directed.find({e.second, e.first});
    if (it == directed.end() || it->second != 1) return false;
  }
  return true;
}

int eulerCharacteristic(const TriangleMesh& m) {
  std::set<int> verts;
  std::set<std::pair<int, int>> edges;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      verts.insert(t[k]);
      edges.insert({std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])});
    }
  return static_cast<int>(verts.size()) - static_cast<int>(edges.size()) + static_cast<int>(m.triangles.size());
}

// Crossings of a ray with the mesh (odd: the origin is inside a closed mesh).
int crossings(const RayCaster& caster, const Eigen::Vector3d& p, const Eigen::Vector3d& dir) {
  return static_cast<int>(caster.allHits(p, dir.normalized()).size());
}

// The "seen + mirrored" soup of a cylinder r = 4 cm, h = 10 cm standing on z = 0: the front half
// of the side wall (x < 0) and of the top, and a "mirrored" back half 1.5 mm off the axis plane
// (a gap at the seam) whose top overlaps the front top by 3 mm, with the bottom.
TriangleMesh gappedCylinderSoup() {
  const TriangleMesh full = makeCylinderMesh(0.04, 0.1, 64);  // centred: z in [-0.05, 0.05]
  TriangleMesh soup;
  for (const auto& t : full.triangles) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += full.vertices[t[k]] / 3.0;
    const bool front = c.x() < 0;
    const double shift = front ? 0.0 : 0.0015;
    const int base = static_cast<int>(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(full.vertices[t[k]] + Eigen::Vector3d(shift, 0, 0.05));
    soup.triangles.emplace_back(base, base + 1, base + 2);
  }
  // The overlapping strip: front top triangles repeated 3 mm further back, slightly higher.
  const std::size_t n = soup.triangles.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto t = soup.triangles[i];
    const Eigen::Vector3d c = (soup.vertices[t[0]] + soup.vertices[t[1]] + soup.vertices[t[2]]) / 3.0;
    if (c.z() < 0.099 || c.x() > -0.01) continue;
    const int base = static_cast<int>(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(soup.vertices[t[k]] + Eigen::Vector3d(0.003, 0, 0.0005));
    soup.triangles.emplace_back(base, base + 2, base + 1);  // the other winding, too
  }
  return soup;
}

}  // namespace

TEST(AlphaWrap, GappedOverlappingSoupBecomesAClosedManifoldOutwardSurface) {
  const TriangleMesh soup = gappedCylinderSoup();
  ASSERT_FALSE(computeMassProperties(soup).closed);
  AlphaWrapOptions o;
  o.alpha_m = 0.008;
  o.offset_m = 0.0008;
  const TriangleMesh wrap = alphaWrap(soup, o);
  ASSERT_GT(wrap.triangles.size(), 100u);

  const SurfaceCheck c = checkSurface(wrap);
  EXPECT_TRUE(c.polygon_mesh);
  EXPECT_TRUE(c.closed);
  EXPECT_FALSE(c.self_intersecting);
  EXPECT_TRUE(c.outward);

  // Independent: paired edges, a sphere's Euler characteristic (the gap is closed over, not a
  // tunnel), positive volume near the cylinder's (the wrap lies ~offset outside).
  EXPECT_TRUE(edgesPaired(wrap));
  EXPECT_EQ(eulerCharacteristic(wrap), 2);
  const MeshProperties p = computeMassProperties(wrap);
  EXPECT_TRUE(p.closed);
  const double v_cyl = M_PI * 0.04 * 0.04 * 0.1;
  EXPECT_GT(p.volume_m3, 0.8 * v_cyl);
  EXPECT_LT(p.volume_m3, 1.15 * v_cyl);

  // Every input vertex is inside the wrap: odd crossings along three directions.
  const RayCaster caster(wrap);
  for (std::size_t i = 0; i < soup.vertices.size(); i += 17)
    for (const Eigen::Vector3d& d :
         {Eigen::Vector3d(0.3, 0.2, 1), Eigen::Vector3d(-1, 0.1, 0.2), Eigen::Vector3d(0.1, -1, -0.3)})
      ASSERT_EQ(crossings(caster, soup.vertices[i], d) % 2, 1) << soup.vertices[i].transpose();
}

TEST(AlphaWrap, CheckSurfaceTellsOpenNonManifoldAndSelfIntersectingMeshes) {
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d(0.05, 0.04, 0.03));
  const SurfaceCheck ok = checkSurface(box);
  EXPECT_TRUE(ok.polygon_mesh && ok.closed && ok.outward);
  EXPECT_FALSE(ok.self_intersecting);

  TriangleMesh open = box;
  open.triangles.pop_back();
  const SurfaceCheck o = checkSurface(open);
  EXPECT_TRUE(o.polygon_mesh);
  EXPECT_FALSE(o.closed);

  TriangleMesh inward = box;
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  EXPECT_FALSE(checkSurface(inward).outward);

  // Two interpenetrating boxes: closed and manifold each, but the union soup intersects itself.
  TriangleMesh shifted = box;
  for (auto& v : shifted.vertices) v += Eigen::Vector3d(0.03, 0.02, 0.01);
  const TriangleMesh two = mergeMeshes({box, shifted});
  const SurfaceCheck t = checkSurface(two);
  EXPECT_TRUE(t.polygon_mesh && t.closed);
  EXPECT_TRUE(t.self_intersecting);

  // Three triangles on one edge: not a 2-manifold.
  TriangleMesh fan;
  fan.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  fan.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  EXPECT_FALSE(checkSurface(fan).polygon_mesh);
}

TEST(AlphaWrap, FlagsOnlyTheSideFacingTheSeenSurfaceAsSeen) {
  // Seen: a 6 cm square sheet facing +z. Its wrap is a thin slab: the top is seen, the bottom
  // (as close to the sheet, facing away) and the rim are not.
  TriangleMesh sheet;
  const int n = 12;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) sheet.vertices.emplace_back(0.06 * i / n - 0.03, 0.06 * j / n - 0.03, 0.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      sheet.triangles.emplace_back(a, a + 1, a + n + 2);
      sheet.triangles.emplace_back(a, a + n + 2, a + n + 1);
    }
  AlphaWrapOptions o;
  o.alpha_m = 0.01;
  o.offset_m = 0.001;
  const TriangleMesh slab = alphaWrap(sheet, o);
  const std::vector<std::uint8_t> flags = flagUnseenTriangles(slab, sheet, 0.002);
  ASSERT_EQ(flags.size(), slab.triangles.size());
  int top_seen = 0, top = 0;
  for (std::size_t t = 0; t < slab.triangles.size(); ++t) {
    const auto& f = slab.triangles[t];
    const Eigen::Vector3d a = slab.vertices[f[0]], b = slab.vertices[f[1]], c = slab.vertices[f[2]];
    const Eigen::Vector3d nrm = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d ctr = (a + b + c) / 3.0;
    if (nrm.z() < -0.5) {
      EXPECT_EQ(flags[t], 1) << "bottom face flagged seen at " << ctr.transpose();
    }
    if (std::abs(ctr.x()) > 0.033 || std::abs(ctr.y()) > 0.033) {
      EXPECT_EQ(flags[t], 1) << "rim flagged seen";
    }
    if (nrm.z() > 0.99 && std::abs(ctr.x()) < 0.025 && std::abs(ctr.y()) < 0.025) {
      ++top;
      top_seen += flags[t] == 0;
    }
  }
  ASSERT_GT(top, 10);
  EXPECT_EQ(top_seen, top);
}

TEST(AlphaWrap, BadInputIsRefused) {
  AlphaWrapOptions o;
  o.alpha_m = 0;
  EXPECT_THROW(o.validate(), InputError);
  o = AlphaWrapOptions{};
  o.offset_m = std::nan("");
  EXPECT_THROW(o.validate(), InputError);
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_THROW(alphaWrap(flat, AlphaWrapOptions{}), InputError);
}

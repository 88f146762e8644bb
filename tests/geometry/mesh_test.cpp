#include "raygrasp/geometry/mesh.hpp"

#include <gtest/gtest.h>

#include <iterator>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <unistd.h>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/geometry/primitives.hpp"

namespace fs = std::filesystem;
using namespace raygrasp;

namespace {

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("raygrasp_mesh_test_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name, const std::string& content) const {
    const std::string p = (path_ / name).string();
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  std::string path(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

const char* kTetraObj =
    "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\n"
    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

std::string expectInputError(const std::string& path) {
  try {
    loadMesh(path);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for " << path;
  return "";
}

}  // namespace

TEST(MeshIo, LoadsTetrahedronObjWithExactMassProperties) {
  TempDir dir;
  const TriangleMesh m = loadMesh(dir.file("tetra.obj", kTetraObj));
  ASSERT_EQ(m.vertices.size(), 4u);
  ASSERT_EQ(m.triangles.size(), 4u);
  const MeshProperties p = computeMassProperties(m);
  EXPECT_TRUE(p.closed);
  // Assimp reads coordinates as float: ~1e-7 relative.
  EXPECT_NEAR(p.volume_m3, 0.1 * 0.1 * 0.1 / 6.0, 1e-7 * p.volume_m3);  // a^3 / 6
  // Volume centroid of a tetrahedron: mean of its vertices (0.025 each), not the area centroid.
  EXPECT_NEAR((p.center_of_mass - Eigen::Vector3d::Constant(0.025)).norm(), 0.0, 1e-8);
  EXPECT_NEAR(p.area_m2, 3 * 0.005 + std::sqrt(3.0) / 4 * 0.02, 1e-8);
}

TEST(MeshIo, InsideOutClosedMeshIsFlipped) {
  TempDir dir;
  const TriangleMesh m = loadMesh(dir.file("inv.obj",
                                           "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\n"
                                           "f 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n"));
  EXPECT_GT(computeMassProperties(m).volume_m3, 0.0);
}

TEST(MeshIo, ReadsAllFourFormatsWithTheSameGeometry) {
  TempDir dir;
  const std::string off = "OFF\n4 4 0\n0 0 0\n0.1 0 0\n0 0.1 0\n0 0 0.1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const std::string stl =
      "solid t\n"
      "facet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 0.1 0\nvertex 0.1 0 0\nendloop\nendfacet\n"
      "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0 0.1\nendloop\nendfacet\n"
      "facet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 0.1\nvertex 0 0.1 0\nendloop\nendfacet\n"
      "facet normal 1 1 1\nouter loop\nvertex 0.1 0 0\nvertex 0 0.1 0\nvertex 0 0 0.1\nendloop\nendfacet\n"
      "endsolid t\n";
  const TriangleMesh a = loadMesh(dir.file("t.obj", kTetraObj));
  const TriangleMesh b = loadMesh(dir.file("t.off", off));
  const TriangleMesh c = loadMesh(dir.file("t.stl", stl));
  writePly(dir.path("t.ply"), a);
  const TriangleMesh d = loadMesh(dir.path("t.ply"));
  for (const TriangleMesh* m : {&a, &b, &c, &d}) {
    const MeshProperties p = computeMassProperties(*m);
    EXPECT_EQ(m->triangles.size(), 4u);
    EXPECT_TRUE(p.closed);
    EXPECT_NEAR(p.volume_m3, 1e-3 / 6.0, 1e-9);
  }
}

TEST(MeshIo, PlyRoundTripKeepsVerticesAndColours) {
  TempDir dir;
  const TriangleMesh s = makeIcosphereMesh(0.05, 2);
  std::vector<Eigen::Vector3f> rgb(s.vertices.size(), Eigen::Vector3f(1.0f, 0.5f, 0.0f));
  writePly(dir.path("s.ply"), s, rgb);
  const TriangleMesh r = loadMesh(dir.path("s.ply"));
  EXPECT_EQ(r.triangles.size(), s.triangles.size());
  EXPECT_EQ(r.vertices.size(), s.vertices.size());
  const MeshProperties ps = computeMassProperties(s), pr = computeMassProperties(r);
  EXPECT_TRUE(pr.closed);
  EXPECT_NEAR(ps.volume_m3, pr.volume_m3, 1e-9);
  EXPECT_THROW(writePly(dir.path("bad.ply"), s, {Eigen::Vector3f::Zero()}), InputError);
}

// Binary PLY data that begins with a line-end byte (a first vertex at x = 0.02 m: 0x0A first in
// little-endian order; or at x = 0: 0x00) loads unshifted, from a file and from memory.
TEST(MeshIo, BinaryPlyWhoseDataStartsWithALineEndByteLoads) {
  TempDir dir;
  for (double x0 : {0.02, 0.0}) {
    SCOPED_TRACE(x0);
    TriangleMesh m = makeCylinderMesh(0.02, 0.12, 48);  // first vertex (0.02, 0, -0.06)
    for (auto& v : m.vertices) v.x() += x0 - 0.02;      // the first vertex at x = x0
    const std::string path = dir.path("c.ply");
    writePly(path, m);
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const char first = bytes[bytes.find("end_header\n") + 11];
    EXPECT_TRUE(first == '\n' || first == '\0') << static_cast<int>(first);
    for (const TriangleMesh& r : {loadMesh(path), loadMeshFromMemory(bytes, "c.ply")}) {
      ASSERT_EQ(r.triangles.size(), m.triangles.size());
      ASSERT_EQ(r.vertices.size(), m.vertices.size());
      for (const Eigen::Vector3d& v : m.vertices) {  // loading may reorder the vertices
        double nearest = 1.0;
        for (const Eigen::Vector3d& w : r.vertices) nearest = std::min(nearest, (v - w).norm());
        EXPECT_LT(nearest, 1e-7) << v.transpose();
      }
      EXPECT_NEAR(computeMassProperties(r).volume_m3, computeMassProperties(m).volume_m3, 1e-9);
    }
  }
}

TEST(MeshIo, BundledYcbMeshLoads) {
  const TriangleMesh m = loadMesh(std::string(RAYGRASP_DATA_DIR) + "/objects/banana.obj");
  EXPECT_GT(m.triangles.size(), 15000u);
  const MeshProperties p = computeMassProperties(m);
  EXPECT_GT(p.max_radius_m, 0.05);  // a banana is ~19 cm long
  EXPECT_LT(p.max_radius_m, 0.2);
  EXPECT_GT(p.area_m2, 0.0);
}

TEST(MeshIo, HostileFilesAreRefusedNamingTheFile) {
  TempDir dir;
  const std::string missing = dir.path("nope.obj");
  EXPECT_NE(expectInputError(missing).find("nope.obj"), std::string::npos);
  EXPECT_NE(expectInputError(dir.file("empty.obj", "")).find("empty"), std::string::npos);
  expectInputError(
      dir.file("garbage.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n"));
  expectInputError(dir.file("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n"));
  expectInputError(dir.file("badidx.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"));
  expectInputError(dir.file("flat.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0.1 0.1 0\nf 1 2 3\nf 2 4 3\n"));
  expectInputError(dir.file("degenerate.obj", "v 0 0 0\nv 0.1 0 0\nv 0.2 0 0\nf 1 2 3\n"));
  expectInputError(dir.file("huge.obj", "v 0 0 0\nv 1e9 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n"));
  expectInputError(dir.file("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"));
  // fuzz_mesh: Assimp takes a magic line in any case and then never returned on this header.
  EXPECT_NE(expectInputError(dir.file("case.ply",
                                      "pLy\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                      "end_header\n1\n2\n3\n"))
                .find("begins with the line 'ply'"),
            std::string::npos);
}

// fuzz_mesh found it: malformed ASCII PLY face lines made Assimp's triangulation step abort the
// process (ai_assert is on in Debian's build). Now an error or a mesh, never a signal.
TEST(MeshIo, MalformedPlyFacesNeverAbort) {
  TempDir dir;
  const std::string ply =
      dir.file("faces.ply",
               "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
               "property float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n"
               "-0.03 -0.03 -0.03\n0.03 -0.03 -0.03\n0.03 0.03 -0.03\n-0.03 0.03 -0.03\n"
               "-0.03 -0.03 0.03\n0.03 -0.03 0.03\n0.03 0.03 0.03\n-0.03 0.03 0.03\n"
               "3 0 2 1\n3 0 3 2\n3 , 5 6\n3 4 6 Y\n");
  try {
    const TriangleMesh m = loadMesh(ply);
    EXPECT_FALSE(m.triangles.empty());
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("faces.ply"), std::string::npos) << e.what();
  }
}

TEST(MeshIo, PolygonsAreFannedIntoTriangles) {
  TempDir dir;
  // A unit cube of quads (OBJ, outward winding): 6 quads -> 12 triangles, volume 1e-3.
  const std::string obj =
      dir.file("cube.obj",
               "v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\nv 0 0 0.1\nv 0.1 0 0.1\nv 0.1 0.1 0.1\nv 0 0.1 0.1\n"
               "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n");
  const TriangleMesh m = loadMesh(obj);
  EXPECT_EQ(m.triangles.size(), 12u);
  const MeshProperties p = computeMassProperties(m);
  EXPECT_TRUE(p.closed);
  EXPECT_NEAR(p.volume_m3, 1e-3, 1e-9);  // float coordinates in the loader
}

// PLY point clouds (loadPlyPoints): ASCII with colours and normals, binary little-endian whose
// data starts with a line-end byte (x = 0: assimp issue #5341), and files that hold no cloud.
TEST(PlyPoints, VerticesColoursAndNormalsAsTheFileListsThem) {
  TempDir dir;
  std::ofstream(dir.path("a.ply"))
      << "ply\nformat ascii 1.0\ncomment written by hand\nelement vertex 3\nproperty float x\nproperty float y\n"
         "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"
         "property uchar green\nproperty uchar blue\nend_header\n"
         "0.1 0.2 1.5 0 0 -1 255 0 10\n-0.3 0.25 0.75 0 1 0 0 128 0\n0 0 2 1 0 0 7 8 9\n";
  const PointCloud a = loadPlyPoints(dir.path("a.ply"));
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a.width, 3);
  EXPECT_EQ(a.height, 1);
  EXPECT_FALSE(a.organized());
  EXPECT_TRUE(a.points[1].isApprox(Eigen::Vector3f(-0.3f, 0.25f, 0.75f)));
  ASSERT_EQ(a.rgb.size(), 3u);
  EXPECT_EQ(a.rgb[0], (Eigen::Matrix<std::uint8_t, 3, 1>(255, 0, 10)));
  EXPECT_EQ(a.rgb[2], (Eigen::Matrix<std::uint8_t, 3, 1>(7, 8, 9)));
  ASSERT_EQ(a.normals.size(), 3u);
  EXPECT_TRUE(a.normals[1].isApprox(Eigen::Vector3f(0, 1, 0)));
  EXPECT_TRUE(a.sensor_origin.isZero());

  std::vector<float> xyz = {0.0f, 0.5f, 1.0f, 0.25f, -0.5f, 1.25f};
  std::string bin =
      "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n";
  bin.append(reinterpret_cast<const char*>(xyz.data()), xyz.size() * sizeof(float));
  std::ofstream(dir.path("b.ply"), std::ios::binary) << bin;
  const PointCloud b = loadPlyPoints(dir.path("b.ply"));
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b.points[0], Eigen::Vector3f(0.0f, 0.5f, 1.0f));
  EXPECT_EQ(b.points[1], Eigen::Vector3f(0.25f, -0.5f, 1.25f));
  EXPECT_TRUE(b.rgb.empty());
  EXPECT_TRUE(b.normals.empty());

  std::ofstream(dir.path("none.ply")) << "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                                         "property float z\nend_header\n";
  std::ofstream(dir.path("obj.ply")) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  std::ofstream(dir.path("lying.ply")) << "ply\nformat ascii 1.0\nelement vertex 100000000\nproperty float x\n"
                                          "property float y\nproperty float z\nend_header\n0 0 1\n";
  for (const std::string name : {"none.ply", "obj.ply", "lying.ply", "missing.ply"}) {
    try {
      loadPlyPoints(dir.path(name));
      ADD_FAILURE() << name << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
}

TEST(MeshValidate, RejectsBrokenPlainData) {
  TriangleMesh m = makeBoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  EXPECT_NO_THROW(validateMesh(m));
  TriangleMesh bad = m;
  bad.triangles[3][1] = 99;
  EXPECT_THROW(validateMesh(bad), InputError);
  bad = m;
  bad.vertices[2].x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(validateMesh(bad), InputError);
  EXPECT_THROW(validateMesh(TriangleMesh{}), InputError);
}

TEST(MeshProperties, OpenMeshUsesAreaCentroid) {
  // A box without its top: open; area centroid is below the volume centroid (origin).
  TriangleMesh m = makeBoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  std::vector<Eigen::Vector3i> keep;
  for (const auto& t : m.triangles) {
    const bool top = m.vertices[t[0]].z() > 0 && m.vertices[t[1]].z() > 0 && m.vertices[t[2]].z() > 0;
    if (!top) keep.push_back(t);
  }
  m.triangles = keep;
  const MeshProperties p = computeMassProperties(m);
  EXPECT_FALSE(p.closed);
  // Five faces of area 0.04: bottom at z = -0.1, four sides at z = 0 -> centroid z = -0.02.
  EXPECT_NEAR(p.center_of_mass.z(), -0.02, 1e-12);
  EXPECT_NEAR(p.area_m2, 0.2, 1e-12);
}

TEST(MeshProperties, ClosedNeedsEveryEdgeOnceEachWay) {
  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  ASSERT_TRUE(computeMassProperties(box).closed);
  TriangleMesh flipped = box;  // one face turned over: its edges now run the same way as the neighbours'
  std::swap(flipped.triangles[3][1], flipped.triangles[3][2]);
  EXPECT_FALSE(computeMassProperties(flipped).closed);
  TriangleMesh doubled = box;  // a face twice over a closed box: its edges appear twice
  doubled.triangles.push_back(box.triangles[0]);
  EXPECT_FALSE(computeMassProperties(doubled).closed);
  TriangleMesh two = box;  // two disjoint closed boxes are closed
  const int nv = static_cast<int>(box.vertices.size());
  for (const auto& v : box.vertices) two.vertices.push_back(v + Eigen::Vector3d(1, 0, 0));
  for (const auto& t : box.triangles) two.triangles.push_back(t + Eigen::Vector3i::Constant(nv));
  EXPECT_TRUE(computeMassProperties(two).closed);
  TriangleMesh pinched = two;  // a stray vertex no face uses does not open it
  pinched.vertices.push_back(Eigen::Vector3d(5, 5, 5));
  EXPECT_TRUE(computeMassProperties(pinched).closed);
}

TEST(MeshPrimitives, ClosedWithAnalyticVolumes) {
  const MeshProperties box = computeMassProperties(makeBoxMesh(Eigen::Vector3d(0.1, 0.2, 0.3)));
  EXPECT_TRUE(box.closed);
  EXPECT_NEAR(box.volume_m3, 0.2 * 0.4 * 0.6, 1e-12);
  EXPECT_NEAR(box.max_radius_m, std::sqrt(0.01 + 0.04 + 0.09), 1e-12);
  const TriangleMesh s = makeIcosphereMesh(0.05, 4);
  const MeshProperties sp = computeMassProperties(s);
  EXPECT_TRUE(sp.closed);
  EXPECT_NEAR(sp.volume_m3, 4.0 / 3.0 * M_PI * 0.05 * 0.05 * 0.05, 0.01 * sp.volume_m3);
  EXPECT_LT(sp.center_of_mass.norm(), 1e-12);
  const TriangleMesh sub = subdivideMidpoint(makeBoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1)));
  EXPECT_EQ(sub.triangles.size(), 48u);
  EXPECT_TRUE(computeMassProperties(sub).closed);
  EXPECT_NEAR(computeMassProperties(sub).volume_m3, 0.008, 1e-12);
  const MeshProperties cyl = computeMassProperties(makeCylinderMesh(0.03, 0.1, 64));
  EXPECT_TRUE(cyl.closed);
  EXPECT_NEAR(cyl.volume_m3, 0.5 * 64 * std::sin(2 * M_PI / 64) * 0.03 * 0.03 * 0.1, 1e-12);
}

TEST(MeshMerge, ShiftsIndices) {
  const TriangleMesh a = makeBoxMesh(Eigen::Vector3d(0.1, 0.1, 0.1));
  const TriangleMesh m = mergeMeshes({a, a});
  EXPECT_EQ(m.vertices.size(), 16u);
  EXPECT_EQ(m.triangles.size(), 24u);
  EXPECT_EQ(m.triangles[12], (a.triangles[0] + Eigen::Vector3i::Constant(8)).eval());
  EXPECT_NO_THROW(validateMesh(m));
}

// A lying header (more elements than the file can hold) is refused before Assimp would try to
// allocate or parse them: found by the hostile-input catalogue as a multi-minute hang.
TEST(MeshHeaderCheck, LyingPlyAndOffCountsRefusedQuickly) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("rg_lying_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string ply = (dir / "lying.ply").string();
  std::ofstream(ply) << "ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\n"
                        "property float y\nproperty float z\nend_header\n0123456789";
  const std::string off = (dir / "lying.off").string();
  std::ofstream(off) << "OFF\n99999999 99999999 0\n0 0 0\n";
  for (const auto& p : {ply, off}) {
    try {
      (void)raygrasp::loadMesh(p);
      ADD_FAILURE() << p << " accepted";
    } catch (const raygrasp::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("header declares"), std::string::npos) << e.what();
    }
  }
  fs::remove_all(dir);
}

// Pictures and PLY scenes: checked by decoding the pixels (the object, the contacts and the scan
// land where the camera geometry says), the cone mesh against the analytic pyramid volume, and
// the PLY header against the part counts.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/pipelines/image.hpp"
#include "raygrasp/pipelines/render.hpp"

namespace fs = std::filesystem;
using namespace raygrasp;

namespace {

struct TempDir {
  fs::path path;
  TempDir() : path(fs::temp_directory_path() / ("rg_render_" + std::to_string(::getpid()))) {
    fs::create_directories(path);
  }
  ~TempDir() {
    if (!std::getenv("RAYGRASP_KEEP_TEST_OUTPUT")) fs::remove_all(path);
  }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

/// Axis-aligned box [lo, hi], outward CCW triangles.
TriangleMesh box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  const int f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : f) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

bool near(const std::uint8_t* p, int r, int g, int b, int tol) {
  return std::abs(p[0] - r) + std::abs(p[1] - g) + std::abs(p[2] - b) <= tol;
}

struct Blob {
  int count = 0;
  double x = 0, y = 0;
};

/// Pixels matching `pred` below row y0 (the legend lives at the top-left).
template <class Pred>
Blob blob(const RgbImage& img, Pred pred, int y0 = 0) {
  Blob b;
  for (int y = y0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (pred(img.at(x, y))) b.count++, b.x += x, b.y += y;
  if (b.count) b.x /= b.count, b.y /= b.count;
  return b;
}

/// The first grasp colour (red, RGB 214 39 40) and object grey are far apart.
bool isRed(const std::uint8_t* p) { return p[0] > 150 && p[1] < 90 && p[2] < 90; }
/// Background is a light vertical gradient, the object a shaded grey darker than it at the
/// edges; "saturated" tells coloured overlays apart from both.
bool isGreyish(const std::uint8_t* p) { return std::max({p[0], p[1], p[2]}) - std::min({p[0], p[1], p[2]}) < 40; }

}  // namespace

TEST(Render, FrictionConeMeshIsAClosedOutwardPyramidOfTheRightSize) {
  const Eigen::Vector3d p(0.1, -0.2, 0.3), n = Eigen::Vector3d(1, 2, 2) / 3.0;
  const double mu = 0.5, L = 0.04;
  const int S = 24;
  const TriangleMesh cone = frictionConeMesh(p, n * 7.0, mu, L, S);  // n need not be unit
  ASSERT_EQ(cone.vertices.size(), size_t(S + 2));
  ASSERT_EQ(cone.triangles.size(), size_t(2 * S));
  const MeshProperties props = computeMassProperties(cone);
  EXPECT_TRUE(props.closed);
  const double R = L * mu;
  const double pyramid = S / 2.0 * R * R * std::sin(2 * M_PI / S) * L / 3.0;  // regular S-gon base
  EXPECT_NEAR(props.volume_m3, pyramid, 1e-9 * pyramid + 1e-15) << "positive volume = outward winding";
  EXPECT_TRUE(cone.vertices[0].isApprox(p));
  for (int i = 1; i <= S; ++i) {
    const Eigen::Vector3d d = cone.vertices[i] - p;
    EXPECT_NEAR(d.dot(n), L, 1e-12);                   // rim in the plane at distance L
    EXPECT_NEAR((d - d.dot(n) * n).norm(), R, 1e-12);  // at radius L * mu: half-angle atan(mu)
  }
  EXPECT_THROW(frictionConeMesh(p, Eigen::Vector3d::Zero(), mu, L), InputError);
  EXPECT_THROW(frictionConeMesh(p, n, 0.0, L), InputError);
  EXPECT_THROW(frictionConeMesh(p, n, mu, -1.0), InputError);
}

TEST(Render, GraspPictureShowsObjectAndContactsWhereTheyProject) {
  TempDir dir;
  const TriangleMesh cube = box({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
  RenderGrasp g;
  g.label = "best";
  g.quality = 0.123;
  g.friction = 0.4;
  g.contacts = {{{0, 0, 0.05}, {0, 0, 1}}, {{0, 0, -0.05}, {0, 0, -1}}};  // top (seen), bottom (hidden)
  RenderOptions o;
  o.width_px = 400;
  o.height_px = 300;
  o.view_dir_W = {0, 0, -1};  // looking straight down
  o.up_W = {0, 1, 0};
  const std::string path = dir.file("cube.png");
  renderGraspPng(path, cube, {g}, o);
  const RgbImage img = readPngImage(path);
  ASSERT_EQ(img.width, 400);
  ASSERT_EQ(img.height, 300);
  // The top face is a square facing the camera: uniformly shaded grey. Its pixels form the
  // largest grey region whose colour is that of the pixel under the projected contact.
  const Blob red = blob(img, isRed, img.height / 6);
  ASSERT_GT(red.count, 20) << "the contact marker (and its cone) must be drawn in the first grasp colour";
  // The contact lies at the centre of the top face, the cone around it is symmetric: the red
  // blob's centroid is the centre of the cube's picture. Find the cube's extent from the face
  // colour along the row and column through the red centroid.
  const int cx = int(std::lround(red.x)), cy = int(std::lround(red.y));
  const std::uint8_t* face = img.at(cx, std::min(img.height - 1, cy + int(0.18 * img.height)));
  auto is_face = [&](const std::uint8_t* p) { return near(p, face[0], face[1], face[2], 12); };
  int left = cx, right = cx, up = cy, down = cy;
  ASSERT_TRUE(isGreyish(face)) << "the pixel below the contact should be the grey object";
  // Scan the row 40 px below the contact: the face spans symmetric around the contact column.
  const int row = std::min(img.height - 1, cy + 40);
  while (left > 0 && is_face(img.at(left - 1, row))) --left;
  while (right < img.width - 1 && is_face(img.at(right + 1, row))) ++right;
  EXPECT_GT(right - left, 80) << "the cube should fill a good part of the picture";
  EXPECT_NEAR((left + right) / 2.0, red.x, 3.0);
  while (up > 0 && is_face(img.at(cx + 40, up - 1))) --up;
  while (down < img.height - 1 && is_face(img.at(cx + 40, down + 1))) ++down;
  EXPECT_NEAR((up + down) / 2.0, red.y, 6.0);
  // The corners of the picture are background, not object.
  EXPECT_FALSE(is_face(img.at(img.width - 2, img.height - 2)));
}

TEST(Render, HandOverlayTintsThePicture) {
  TempDir dir;
  const TriangleMesh cube = box({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
  RenderGrasp g;
  g.contacts = {{{0.05, 0, 0}, {1, 0, 0}}, {{-0.05, 0, 0}, {-1, 0, 0}}};
  RenderOptions o;
  o.width_px = 320;
  o.height_px = 240;
  const std::string without = dir.file("a.png"), with = dir.file("b.png");
  renderGraspPng(without, cube, {g}, o);
  g.hand_W = box({-0.08, -0.02, 0.06}, {0.08, 0.02, 0.09});  // a "palm" above the cube
  renderGraspPng(with, cube, {g}, o);
  auto blue = [](const std::uint8_t* p) { return p[2] > p[0] + 30 && p[2] > 90; };
  EXPECT_GT(blob(readPngImage(with), blue).count, blob(readPngImage(without), blue).count + 200);
}

TEST(Render, ScenePictureIsSeenFromTheSensor) {
  TempDir dir;
  // An organized 80x60 wall 1 m in front of the sensor: left half red, right half blue, as a
  // pinhole camera at the origin looking along +z (x right, y down) would see it.
  PointCloud scan;
  scan.width = 80;
  scan.height = 60;
  for (int v = 0; v < 60; ++v)
    for (int u = 0; u < 80; ++u) {
      const float x = (u - 40 + 0.5f) / 100.0f, y = (v - 30 + 0.5f) / 100.0f;
      const bool valid = !(u == 3 && v == 3);
      scan.points.emplace_back(valid ? x : NAN, y, 1.0f);
      scan.rgb.push_back(u < 40 ? Eigen::Matrix<std::uint8_t, 3, 1>(230, 20, 20)
                                : Eigen::Matrix<std::uint8_t, 3, 1>(20, 20, 230));
    }
  // An object in the top rows, centred, in front of the wall, with a grasp.
  const TriangleMesh obj = box({-0.05, -0.25, 0.9}, {0.05, -0.15, 0.98});
  RenderGrasp g;
  g.contacts = {{{-0.05, -0.2, 0.94}, {-1, 0, 0}}, {{0.05, -0.2, 0.94}, {1, 0, 0}}};
  g.quality = 0.05;
  RenderOptions o;
  o.width_px = 400;
  o.height_px = 300;
  const std::string path = dir.file("scene.png");
  renderScenePng(path, scan, {obj}, {g}, o);
  const RgbImage img = readPngImage(path);
  auto red = [](const std::uint8_t* p) { return p[0] > 180 && p[1] < 60 && p[2] < 60; };
  auto blue = [](const std::uint8_t* p) { return p[2] > 180 && p[0] < 60 && p[1] < 60; };
  const Blob r = blob(img, red), b = blob(img, blue);
  ASSERT_GT(r.count, 1000);
  ASSERT_GT(b.count, 1000);
  EXPECT_LT(r.x + 60, b.x) << "the wall's left (x < 0) half must appear on the left";
  EXPECT_NEAR(r.y, b.y, 5.0);
  // Rotate the sensor 180 degrees about its z axis: left and right swap.
  scan.sensor_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  renderScenePng(path, scan, {obj}, {g}, o);
  const RgbImage img2 = readPngImage(path);
  EXPECT_GT(blob(img2, red).x, blob(img2, blue).x + 60);
  // Without colours the picture still renders (grey by depth).
  scan.rgb.clear();
  EXPECT_NO_THROW(renderScenePng(path, scan, {}, {}, o));
}

TEST(Render, ScenePlyHoldsObjectHandContactsAndCones) {
  TempDir dir;
  const TriangleMesh cube = box({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
  RenderGrasp g;
  g.contacts = {{{0.05, 0, 0}, {1, 0, 0}}, {{-0.05, 0, 0}, {-1, 0, 0}, true}, {{0, 0.05, 0}, {0, 1, 0}}};
  g.hand_W = box({-0.08, -0.02, 0.06}, {0.08, 0.02, 0.09});
  const std::string path = dir.file("scene.ply");
  writeScenePly(path, cube, {g});
  const std::string ply = readFile(path);
  const std::string header = ply.substr(0, ply.find("end_header"));
  // object 8 + hand 8 + 3 x (sphere 66 + cone 26) vertices; 12 + 12 + 3 x (128 + 48) faces.
  EXPECT_NE(header.find("element vertex " + std::to_string(8 + 8 + 3 * (66 + 26))), std::string::npos) << header;
  EXPECT_NE(header.find("element face " + std::to_string(12 + 12 + 3 * (128 + 48))), std::string::npos) << header;
  EXPECT_NE(header.find("property uchar red"), std::string::npos);
}

TEST(Render, BadInputIsRefusedAndLeavesNoFile) {
  TempDir dir;
  const TriangleMesh cube = box({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
  const std::string path = dir.file("bad.png");
  RenderGrasp bad_mu;
  bad_mu.friction = 0;
  bad_mu.contacts = {{{0, 0, 0.05}, {0, 0, 1}}};
  EXPECT_THROW(renderGraspPng(path, cube, {bad_mu}), InputError);
  RenderGrasp bad_p;
  bad_p.contacts = {{{NAN, 0, 0.05}, {0, 0, 1}}};
  EXPECT_THROW(renderGraspPng(path, cube, {bad_p}), InputError);
  RenderGrasp bad_n;
  bad_n.contacts = {{{0, 0, 0.05}, {0, 0, 0}}};
  EXPECT_THROW(writeScenePly(dir.file("bad.ply"), cube, {bad_n}), InputError);
  EXPECT_THROW(renderGraspPng(path, TriangleMesh{}, {}), InputError);
  RenderOptions o;
  o.width_px = 10;
  EXPECT_THROW(renderGraspPng(path, cube, {}, o), InputError);
  o = RenderOptions{};
  o.view_dir_W = o.up_W;
  EXPECT_THROW(renderGraspPng(path, cube, {}, o), InputError);
  PointCloud empty;
  EXPECT_THROW(renderScenePng(path, empty, {}, {}), InputError);
  PointCloud behind;
  behind.points = {{0, 0, -1}};
  behind.width = 1;
  EXPECT_THROW(renderScenePng(path, behind, {}, {}), InputError);
  EXPECT_TRUE(fs::is_empty(dir.path)) << "nothing may be written on refused input";
  try {
    renderGraspPng("/nonexistent_rg_dir/x.png", cube, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_rg_dir/x.png"), std::string::npos);
  }
}

// Scan input: the bundled binary_compressed PCD, ascii/binary round trips, hostile headers,
// 16-bit depth PNGs (written here by a minimal independent PNG encoder) and intrinsics files.
#include "raygrasp/perception/scan_io.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

using namespace raygrasp;
namespace fs = std::filesystem;

namespace {

const std::string kMug = std::string(RAYGRASP_DATA_DIR) + "/scans/table_scene_mug_stereo_textured.pcd";

class ScanIo : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rg_scanio_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name, const std::string& content) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  fs::path dir_;
};

// Expects InputError whose message names the file.
void expectRefused(const std::string& path) {
  try {
    loadScan(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fs::path(path).filename().string()), std::string::npos) << e.what();
  }
}

// --- a minimal PNG writer: 16-bit greyscale, stored (uncompressed) deflate blocks ---
std::uint32_t crc32(const std::string& s) {
  std::uint32_t c = 0xffffffffu;
  for (unsigned char ch : s) {
    c ^= ch;
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
  }
  return ~c;
}
void be32(std::string& s, std::uint32_t v) {
  for (int k = 3; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}
void chunk(std::string& png, const std::string& type, const std::string& data) {
  be32(png, static_cast<std::uint32_t>(data.size()));
  const std::string td = type + data;
  png += td;
  be32(png, crc32(td));
}
std::string png16(int w, int h, const std::vector<std::uint16_t>& depth) {
  std::string raw;
  for (int v = 0; v < h; ++v) {
    raw.push_back('\0');  // filter: none
    for (int u = 0; u < w; ++u) {
      raw.push_back(static_cast<char>(depth[v * w + u] >> 8));
      raw.push_back(static_cast<char>(depth[v * w + u] & 0xff));
    }
  }
  std::string z = "\x78\x01";
  for (std::size_t off = 0; off < raw.size(); off += 65535) {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - off);
    z.push_back(off + n == raw.size() ? 1 : 0);
    z.push_back(static_cast<char>(n & 0xff));
    z.push_back(static_cast<char>(n >> 8));
    z.push_back(static_cast<char>(~n & 0xff));
    z.push_back(static_cast<char>((~n >> 8) & 0xff));
    z += raw.substr(off, n);
  }
  std::uint32_t a = 1, b = 0;
  for (unsigned char ch : raw) {
    a = (a + ch) % 65521;
    b = (b + a) % 65521;
  }
  be32(z, (b << 16) | a);
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  be32(ihdr, w);
  be32(ihdr, h);
  ihdr += std::string("\x10\x00\x00\x00\x00", 5);  // 16-bit, greyscale, deflate, no filter, no interlace
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", z);
  chunk(png, "IEND", "");
  return png;
}

}  // namespace

TEST_F(ScanIo, BundledMugScanIsOrganizedWithColourAndNaNs) {
  const PointCloud c = loadPcd(kMug);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  ASSERT_EQ(c.points.size(), 640u * 480u);
  ASSERT_EQ(c.rgb.size(), c.points.size());
  int finite = 0;
  for (const auto& p : c.points) finite += p.allFinite();
  EXPECT_GT(finite, 150000);
  EXPECT_LT(finite, 307200);  // stereo holes stay NaN in place
  EXPECT_TRUE(c.sensor_origin.isZero());
  // A mug/table scene a metre or so in front of the camera.
  double zsum = 0;
  for (const auto& p : c.points)
    if (p.allFinite()) zsum += p.z();
  EXPECT_GT(zsum / finite, 0.5);
  EXPECT_LT(zsum / finite, 2.0);
}

// An organized scan written in another frame (a robot's base B) keeps its VIEWPOINT when the
// writer moved it (the stated pose is used), and gets its own camera's pose back when the writer
// left the VIEWPOINT at the identity (pcl::transformPointCloud does).
TEST_F(ScanIo, MovedOrganizedScanWithoutItsViewpointGetsItsSensorPoseBack) {
  SyntheticScanOptions opt;
  opt.table = true;
  SyntheticView view;
  view.elevation_rad = 0.7;
  const PointCloud scan_S = renderSyntheticScan(makeBoxMesh(Eigen::Vector3d(0.08, 0.05, 0.12)), view, opt).cloud;
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
  X_BS.linear() = Eigen::AngleAxisd(2.5, Eigen::Vector3d(0.3, -1.0, 0.2).normalized()).toRotationMatrix();
  X_BS.translation() = Eigen::Vector3d(-0.2, 0.5, 0.9);
  PointCloud moved = scan_S;
  for (Eigen::Vector3f& p : moved.points)
    if (p.allFinite()) p = (X_BS * p.cast<double>()).cast<float>();
  const std::string bare = (dir_ / "bare.pcd").string(), posed = (dir_ / "posed.pcd").string();
  writePcd(bare, moved);  // VIEWPOINT 0 0 0 1 0 0 0
  moved.sensor_origin = X_BS.translation();
  moved.sensor_orientation = Eigen::Quaterniond(X_BS.linear());
  writePcd(posed, moved);
  for (const std::string& path : {bare, posed}) {
    ScanLoadInfo info;
    const PointCloud c = loadPcd(path, ScanLoadOptions{}, &info);
    EXPECT_EQ(info.viewpoint_resected, path == bare) << path;
    EXPECT_LT((c.sensor_origin - X_BS.translation()).norm(), 1e-4) << path;
    EXPECT_LT(c.sensor_orientation.angularDistance(Eigen::Quaterniond(X_BS.linear())), 1e-4) << path;
    CameraIntrinsics k;
    ASSERT_TRUE(estimateIntrinsics(c, &k)) << path;
    EXPECT_NEAR(k.fx, opt.camera.fx, 0.05);
    EXPECT_NEAR(k.cy, opt.camera.cy, 0.05);
  }
  // A scan in its sensor frame, and the bundled mug (VIEWPOINT a half turn: the identity), keep theirs.
  for (const std::string& path : {kMug, (dir_ / "sensor.pcd").string()}) {
    if (path != kMug) writePcd(path, scan_S);
    ScanLoadInfo info;
    const PointCloud c = loadPcd(path, ScanLoadOptions{}, &info);
    EXPECT_FALSE(info.viewpoint_resected) << path;
    EXPECT_TRUE(c.sensor_origin.isZero()) << path;
    EXPECT_LT(c.sensor_orientation.angularDistance(Eigen::Quaterniond::Identity()), 1e-9) << path;
  }
}

TEST_F(ScanIo, BinaryRoundTripKeepsLayoutNaNsColourAndViewpoint) {
  PointCloud c;
  c.width = 4;
  c.height = 3;
  for (int i = 0; i < 12; ++i) {
    c.points.emplace_back(0.01f * i, -0.02f * i, 1.0f + 0.1f * i);
    c.rgb.emplace_back(static_cast<std::uint8_t>(i), static_cast<std::uint8_t>(2 * i),
                       static_cast<std::uint8_t>(200 - i));
  }
  c.points[5].setConstant(std::numeric_limits<float>::quiet_NaN());
  c.sensor_origin = Eigen::Vector3d(0.5, -1.0, 2.0);
  c.sensor_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const std::string p = (dir_ / "rt.pcd").string();
  writePcd(p, c, "round trip\nsecond line");
  const PointCloud r = loadPcd(p);
  ASSERT_EQ(r.width, 4);
  ASSERT_EQ(r.height, 3);
  ASSERT_EQ(r.rgb.size(), 12u);
  for (int i = 0; i < 12; ++i) {
    if (i == 5) {
      EXPECT_FALSE(r.points[i].allFinite());
      continue;
    }
    EXPECT_EQ(r.points[i], c.points[i]);
    EXPECT_EQ(r.rgb[i], c.rgb[i]);
  }
  EXPECT_NEAR((r.sensor_origin - c.sensor_origin).norm(), 0.0, 1e-6);
  EXPECT_NEAR(r.sensor_orientation.angularDistance(c.sensor_orientation), 0.0, 1e-6);
}

TEST_F(ScanIo, AsciiUnorganizedWithViewpoint) {
  const std::string p =
      file("a.pcd",
           "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\n"
           "HEIGHT 1\nVIEWPOINT 1 2 3 1 0 0 0\nPOINTS 3\nDATA ascii\n0 0 1\n0.5 0.25 2\nnan nan nan\n");
  const PointCloud c = loadPcd(p);
  EXPECT_FALSE(c.organized());
  ASSERT_EQ(c.size(), 3u);
  EXPECT_FLOAT_EQ(c.points[1].y(), 0.25f);
  EXPECT_FALSE(c.points[2].allFinite());
  EXPECT_EQ(c.sensor_origin, Eigen::Vector3d(1, 2, 3));
}

TEST_F(ScanIo, HostileFilesAreRefusedNamingTheFile) {
  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 100\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 100\nDATA ";
  std::string all_nan = header + "ascii\n";
  for (int i = 0; i < 100; ++i) all_nan += "nan nan nan\n";
  std::string compressed_lie = header + "binary_compressed\n";
  const std::uint32_t sizes[2] = {1000000u, 1200u};  // claims more compressed bytes than the file holds
  compressed_lie.append(reinterpret_cast<const char*>(sizes), 8);
  compressed_lie += std::string(40, 'x');
  std::string compressed_garbage = header + "binary_compressed\n";
  const std::uint32_t sizes2[2] = {40u, 1200u};
  compressed_garbage.append(reinterpret_cast<const char*>(sizes2), 8);
  compressed_garbage += std::string(40, '\xff');
  expectRefused(file("empty.pcd", ""));
  expectRefused(file("text.pcd", "hello world\n"));
  expectRefused(file("lying_binary.pcd", header + "binary\n" + std::string(12 * 10, '\0')));
  expectRefused(file("lying_ascii.pcd", header + "ascii\n0 0 1\n0.1 0 1\n"));
  expectRefused(file("short_line.pcd", header + "ascii\n" + std::string("0 0\n")));
  expectRefused(file("lying_compressed.pcd", compressed_lie));
  expectRefused(file("garbage_compressed.pcd", compressed_garbage));
  expectRefused(file("all_nan.pcd", all_nan));
  expectRefused(file("wh_mismatch.pcd",
                     "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n0 0 "
                     "1\n0 0 1\n0 0 1\n"));
  expectRefused(
      file("bad_fields.pcd",
           "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0 1\n"));
  expectRefused(
      file("no_z.pcd", "VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0\n"));
  expectRefused(file("huge.pcd",
                     "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 4000000000\nHEIGHT 4000000000\nPOINTS "
                     "1\nDATA binary\n"));
  expectRefused(file("scan.xyz", "0 0 1\n"));
  expectRefused((dir_ / "missing.pcd").string());
  expectRefused(file("depth.png", png16(2, 2, {0, 0, 0, 0})));  // no intrinsics
}

TEST_F(ScanIo, DepthPngBackProjectsWithIntrinsics) {
  const int w = 8, h = 6;
  std::vector<std::uint16_t> depth(w * h, 0);
  depth[2 * w + 5] = 1234;  // (u=5, v=2): 1.234 m
  depth[0] = 800;
  const std::string png = file("d.png", png16(w, h, depth));
  const std::string yaml = file("k.yaml", "fx: 100\nfy: 120\ncx: 3.5\ncy: 2.5\n");
  const std::string json = file("k.json", "{\"K\": [100, 0, 3.5, 0, 120, 2.5, 0, 0, 1], \"width\": 8, \"height\": 6}");
  for (const std::string& k : {yaml, json}) {
    const PointCloud c = loadScan(png, k);
    ASSERT_EQ(c.width, w);
    ASSERT_EQ(c.height, h);
    const Eigen::Vector3f p = c.points[2 * w + 5];
    EXPECT_NEAR(p.z(), 1.234f, 1e-6);
    EXPECT_NEAR(p.x(), (5 - 3.5) * 1.234 / 100.0, 1e-6);
    EXPECT_NEAR(p.y(), (2 - 2.5) * 1.234 / 120.0, 1e-6);
    EXPECT_NEAR(c.points[0].z(), 0.8f, 1e-6);
    EXPECT_FALSE(c.points[1].allFinite());  // 0 = no measurement, kept as NaN in place
  }
  // Wrong size for the intrinsics, missing keys, all-zero depth.
  const std::string small =
      file("k_small.json", "{\"fx\": 1, \"fy\": 1, \"cx\": 0, \"cy\": 0, \"width\": 4, \"height\": 4}");
  EXPECT_THROW(loadScan(png, small), InputError);
  EXPECT_THROW(loadScan(png, file("k_bad.yaml", "fx: 100\nfy: 100\ncx: 3\n")), InputError);
  EXPECT_THROW(loadScan(file("zero.png", png16(w, h, std::vector<std::uint16_t>(w * h, 0))), yaml), InputError);
  EXPECT_THROW(loadScan(file("broken.png", "\x89PNG\r\n\x1a\nnot really"), yaml), InputError);
}

// Depth units per metre (TUM RGB-D: 5000) and OpenCV calibration files (cv::FileStorage's
// %YAML:1.0 with !!opencv-matrix), written here by hand as OpenCV writes them.
TEST_F(ScanIo, DepthScaleAndOpenCvCalibration) {
  const int w = 8, h = 6;
  std::vector<std::uint16_t> depth(w * h, 0);
  depth[2 * w + 5] = 6170;  // 1.234 m at 5000 units per metre
  const std::string png = file("tum.png", png16(w, h, depth));
  const std::string opencv_text =
      "%YAML:1.0\n---\nimage_width: 8\nimage_height: 6\ncamera_matrix: !!opencv-matrix\n"
      "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 100., 0., 3.5, 0., 120., 2.5, 0., 0., 1. ]\n"
      "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
      "   data: [ 0., 0., 0., 0., 0. ]\n";
  const std::string opencv = file("calib.yml", opencv_text);
  const CameraIntrinsics k = loadIntrinsics(opencv);
  EXPECT_EQ(k.fx, 100.0);
  EXPECT_EQ(k.fy, 120.0);
  EXPECT_EQ(k.cx, 3.5);
  EXPECT_EQ(k.cy, 2.5);
  EXPECT_EQ(k.width, 8);
  EXPECT_EQ(k.height, 6);
  const PointCloud c = loadScan(png, opencv, 5000.0);
  const Eigen::Vector3f p = c.points[2 * w + 5];
  EXPECT_NEAR(p.z(), 1.234f, 1e-6);
  EXPECT_NEAR(p.x(), (5 - 3.5) * 1.234 / 100.0, 1e-6);
  EXPECT_NEAR(p.y(), (2 - 2.5) * 1.234 / 120.0, 1e-6);
  // Millimetres by default: the same pixel is 6.17 m away.
  EXPECT_NEAR(loadScan(png, opencv).points[2 * w + 5].z(), 6.17f, 1e-5);
  EXPECT_THROW(loadScan(png, opencv, -5000.0), InputError);
  EXPECT_THROW(loadScan(png, opencv, 0.0), InputError);
  // Distortion is read in every intrinsics dialect, with its model; a count the model does not
  // have, an unknown model or a non-finite coefficient is refused, naming the file.
  std::string distorted = opencv_text;
  distorted.replace(distorted.rfind("0., 0., 0., 0., 0."), 18, "0.1, -0.2, 0., 0., 0.");
  const CameraIntrinsics kd = loadIntrinsics(file("d_opencv.yml", distorted));
  EXPECT_TRUE(kd.distorted());
  EXPECT_EQ(kd.distortion, (std::vector<double>{0.1, -0.2, 0, 0, 0}));
  EXPECT_EQ(kd.distortion_model, DistortionModel::kRadialTangential);
  const CameraIntrinsics kr =
      loadIntrinsics(file("d_ros.yaml", "K: [100, 0, 3.5, 0, 120, 2.5, 0, 0, 1]\nD: [0.05, 0, 0, 0, 0]\n"));
  EXPECT_EQ(kr.distortion, (std::vector<double>{0.05, 0, 0, 0, 0}));
  const CameraIntrinsics kf = loadIntrinsics(
      file("d_fisheye.yaml",
           "K: [100, 0, 3.5, 0, 120, 2.5, 0, 0, 1]\ndistortion_model: equidistant\nD: [0.01, -0.002, 0, 0.0003]\n"));
  EXPECT_EQ(kf.distortion_model, DistortionModel::kEquidistant);
  EXPECT_EQ(kf.distortion.size(), 4u);
  const CameraIntrinsics kc =
      loadIntrinsics(file("d_ros_calib.yaml",
                          "camera_matrix:\n  data: [100, 0, 3.5, 0, 120, 2.5, 0, 0, 1]\ndistortion_model: plumb_bob\n"
                          "distortion_coefficients:\n  data: [0, 0, 0.001, 0, 0]\n"));
  EXPECT_EQ(kc.distortion, (std::vector<double>{0, 0, 0.001, 0, 0}));
  // A pixel next to the principal point stays where it is (the lens moves it by 1e-4 px).
  std::vector<std::uint16_t> centre(w * h, 0);
  centre[2 * w + 3] = 5000;
  const PointCloud cd = loadScan(file("centre.png", png16(w, h, centre)), file("d_opencv2.yml", distorted), 5000.0);
  EXPECT_NEAR(cd.points[2 * w + 3].z(), 1.0f, 1e-6);
  for (const auto& [name, text] : std::vector<std::pair<std::string, std::string>>{
           {"d_count.yaml", "K: [100, 0, 3.5, 0, 120, 2.5, 0, 0, 1]\nD: [0.05, 0, 0]\n"},
           {"d_fisheye5.yaml",
            "K: [100, 0, 3.5, 0, 120, 2.5, 0, 0, 1]\ndistortion_model: fisheye\nD: [0.05, 0, 0, 0, 0]\n"},
           {"d_model.yaml",
            "K: [100, 0, 3.5, 0, 120, 2.5, 0, 0, 1]\ndistortion_model: division\nD: [0.05, 0, 0, 0, 0]\n"},
           {"d_nan.yaml", "K: [100, 0, 3.5, 0, 120, 2.5, 0, 0, 1]\nD: [.nan, 0, 0, 0, 0]\n"}}) {
    const std::string path = file(name, text);
    try {
      (void)loadIntrinsics(path);
      ADD_FAILURE() << name << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("distortion"), std::string::npos) << e.what();
    }
  }
  // Zero distortion in the ROS dialect is accepted.
  EXPECT_EQ(loadIntrinsics(file("z_ros.yaml", "K: [100, 0, 3.5, 0, 120, 2.5, 0, 0, 1]\nD: [0, 0, 0, 0, 0]\n")).fx,
            100.0);
  // An OpenCV file without a camera matrix, or with a broken one.
  EXPECT_THROW(loadIntrinsics(file("no_k.yml", "%YAML:1.0\n---\nimage_width: 8\n")), InputError);
  EXPECT_THROW(loadIntrinsics(file("bad_k.yml",
                                   "%YAML:1.0\n---\ncamera_matrix: !!opencv-matrix\n   rows: 2\n   cols: 2\n"
                                   "   dt: d\n   data: [ 1., 0., 0., 1. ]\n")),
               InputError);
}

// A fuzz_pcd regression file from tests/fuzz_corpus/pcd/ must be refused with an InputError
// naming the file; the message is returned for further checks.
namespace {
std::string refusalOfPcdRegression(const std::string& name) {
  const std::string path = std::string(RAYGRASP_SOURCE_DIR) + "/tests/fuzz_corpus/pcd/" + name;
  try {
    (void)raygrasp::loadPcd(path);
  } catch (const raygrasp::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(name), std::string::npos) << msg;
    return msg;
  }
  ADD_FAILURE() << name << " accepted";
  return {};
}
}  // namespace

// Regression (fuzz_pcd): vector-valued coordinates made PCL's reader request a ~100 TB buffer.
TEST(ScanIoRegression, VectorValuedCoordinatesRefused) { refusalOfPcdRegression("regression_vector_xyz_count.pcd"); }

// fuzz_pcd: 'VERSiON' passed a case-blind header check, and pcl::PCDReader (case-sensitive, no
// VERSION = an older layout) dereferenced null on the binary data. Keywords are held to PCL's.
TEST(ScanIoRegression, MisspeltKeywordRefusedBeforePcl) {
  const std::string msg = refusalOfPcdRegression("regression_misspelt_version.pcd");
  EXPECT_NE(msg.find("VERSiON"), std::string::npos) << msg;
}

// binary_compressed by hand: LZF literal runs and overlapping back references (liblzf's format),
// field-major data (every x, then every y, then every z), and a label field of another width.
TEST_F(ScanIo, CompressedDataIsUnpackedFromLzfFieldByField) {
  const std::string header =
      "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 2\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 4\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA binary_compressed\n";
  // Unpacked (56 bytes): x = y = 1.0f (32 bytes of 00 00 80 3f), z = 2.0f (00 00 00 40 x 4),
  // labels 7, 7, 7, 9.
  const std::string lzf = std::string("\x03\x00\x00\x80\x3f", 5) +  // literal: one 1.0f
                          std::string("\xe0\x13\x03", 3) +          // 28 bytes from 4 back
                          std::string("\x03\x00\x00\x00\x40", 5) +  // literal: one 2.0f
                          std::string("\xe0\x03\x03", 3) +          // 12 bytes from 4 back
                          std::string("\x01\x07\x00", 3) +          // literal: label 7
                          std::string("\x40\x01", 2) +              // 4 bytes from 2 back: 7, 7
                          std::string("\x01\x09\x00", 3);           // literal: label 9
  auto sizes = [](std::uint32_t packed, std::uint32_t unpacked) {
    std::string s(8, '\0');
    std::memcpy(&s[0], &packed, 4);
    std::memcpy(&s[4], &unpacked, 4);
    return s;
  };
  const std::string good = file("lzf.pcd", header + sizes(static_cast<std::uint32_t>(lzf.size()), 56) + lzf);
  const PointCloud c = loadPcd(good);
  ASSERT_EQ(c.points.size(), 4u);
  for (const auto& p : c.points) EXPECT_EQ(p, Eigen::Vector3f(1, 1, 2));
  EXPECT_EQ(loadPcdLabels(good, "label"), (std::vector<std::uint32_t>{7, 7, 7, 9}));
  // A reference before the start of the output, and a stream one byte short, are refused.
  std::string before = lzf;
  before[7] = '\x04';  // 28 bytes from 5 back, with 4 bytes out
  expectRefused(file("lzf_before.pcd", header + sizes(static_cast<std::uint32_t>(lzf.size()), 56) + before));
  const std::string shorter = lzf.substr(0, lzf.size() - 1);
  expectRefused(file("lzf_short.pcd", header + sizes(static_cast<std::uint32_t>(shorter.size()), 56) + shorter));
}

// Resource limits (issue 7): memory does not grow with the length of a JSON Lines quality run,
// and the bundled real scan is processed within 500 MB peak RSS.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "pipelines/cli_runner.hpp"
#include "sanitizer_build.hpp"

namespace fs = std::filesystem;
using raygrasp::test::runCli;

namespace {
// Random 4-contact grasps on a unit sphere (outward normals), one JSON object per line.
std::string writeGraspLines(const fs::path& path, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::ofstream out(path);
  for (int i = 0; i < n; ++i) {
    out << "{\"friction\":0.5,\"contacts\":[";
    for (int k = 0; k < 4; ++k) {
      double x = g(rng), y = g(rng), z = g(rng);
      const double r = std::sqrt(x * x + y * y + z * z);
      x /= r, y /= r, z /= r;
      out << (k ? "," : "") << "{\"position\":[" << x << "," << y << "," << z << "],\"normal\":[" << x << "," << y
          << "," << z << "]}";
    }
    out << "]}\n";
  }
  return path.string();
}
}  // namespace

TEST(Resources, JsonLinesQualityRunHasFlatMemory) {
  const fs::path dir = fs::temp_directory_path() / ("rg_res_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // Under AddressSanitizer freed blocks wait in a quarantine (256 MB) before reuse, which reads
  // as growth; without it the child's RSS follows its live heap. No effect in other builds.
  const char* asan = std::getenv("ASAN_OPTIONS");
  ::setenv("ASAN_OPTIONS",
           (asan && *asan ? std::string(asan) + ":" : std::string()).append("quarantine_size_mb=0").c_str(), 1);
  // The 1,000-grasp run against 100 grasps; a tenth of both under ASan (~10x slower).
  const int n_large = raygrasp::test::kSanitizedBuild ? 400 : 1000, n_small = n_large / 10;
  const auto small = runCli({"quality", writeGraspLines(dir / "small.jsonl", n_small, 1), "--measure", "q1"}, 300);
  const auto large = runCli({"quality", writeGraspLines(dir / "large.jsonl", n_large, 2), "--measure", "q1"}, 600);
  fs::remove_all(dir);
  ASSERT_EQ(small.exit_code, 0) << small.err;
  ASSERT_EQ(large.exit_code, 0) << large.err;
  // One result line per grasp line.
  EXPECT_EQ(std::count(large.out.begin(), large.out.end(), '\n'), n_large);
  // Ten times the input must not cost ten times the memory: allow a few MB of slack.
  EXPECT_LT(large.max_rss_kb, small.max_rss_kb + 8 * 1024) << "peak RSS " << small.max_rss_kb << " kB for " << n_small
                                                           << " grasps, " << large.max_rss_kb << " kB for " << n_large;
}

TEST(Resources, BundledScanPeakMemoryUnder500MB) {
  const fs::path out = fs::temp_directory_path() / ("rg_res_scan_" + std::to_string(::getpid()));
  const auto r = runCli(
      {"scan", std::string(RAYGRASP_DATA_DIR) + "/scans/table_scene_mug_stereo_textured.pcd", "--out", out.string()},
      600);
  fs::remove_all(out);
  // The whole flow runs either way; exit 1 ("no grasp found") still measures the full workload.
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
#if defined(__SANITIZE_ADDRESS__)
#define RAYGRASP_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RAYGRASP_UNDER_ASAN 1
#endif
#endif
#ifdef RAYGRASP_UNDER_ASAN
  // ASan's shadow memory and quarantine add hundreds of MB: the 500 MB goal is for real builds.
  EXPECT_LT(r.max_rss_kb, 2000 * 1024) << "peak RSS " << r.max_rss_kb << " kB (ASan build)";
#else
  EXPECT_LT(r.max_rss_kb, 500 * 1024) << "peak RSS " << r.max_rss_kb << " kB";
#endif
}

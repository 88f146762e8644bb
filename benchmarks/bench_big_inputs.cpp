// Big inputs (issue 19): peak RSS and wall time of the `raygrasp` binary, run as a child process,
// on a 5-million-point unorganized scan (voxel-downsampled on load), a 1280 x 1024 organized scan
// and manifests of many small items (flat memory, per-item overhead). Goals: the 5M scan within
// 2 GB peak, the 1280 x 1024 scan works, the 10,000-item run flat in memory with <= 20 ms
// per-item overhead. Inputs are generated once into $TMPDIR/raygrasp_big_inputs/ (seeded).
//
//   build/bin/bench_big_inputs                                     everything (several minutes)
//   build/bin/bench_big_inputs --benchmark_filter=ManySmallItems   one group
//
// Counters: peak_rss_MB and wall_s of the child; for the scans the downsampling factor and the
// objects found; for runs the per-item overhead: (wall - sum of the items' own wall_s) / items.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;
using namespace raygrasp;

namespace {

const std::string kData = RAYGRASP_DATA_DIR;

fs::path inputDir() {
  static const fs::path d = fs::temp_directory_path() / "raygrasp_big_inputs";
  fs::create_directories(d);
  return d;
}

struct ChildRun {
  int exit_code = -1;
  double wall_s = 0.0;
  double peak_rss_mb = 0.0;
};

/// Runs the raygrasp binary with `args` (stdout/stderr to files in the input folder).
ChildRun runRaygrasp(const std::vector<std::string>& args) {
  std::vector<std::string> argv_s{RAYGRASP_BIN};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out = (inputDir() / "child.out").string(), err = (inputDir() / "child.err").string();
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ChildRun r;
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  if (posix_spawn(&pid, RAYGRASP_BIN, &fa, nullptr, argv.data(), environ) != 0) return r;
  posix_spawn_file_actions_destroy(&fa);
  // Peak RSS from /proc/<pid>/status VmHWM, sampled until the child exits: the child's
  // ru_maxrss would include this process's own memory, which posix_spawn's child shares until
  // its exec.
  int status = 0;
  long hwm_kb = 0;
  for (;;) {
    std::ifstream st("/proc/" + std::to_string(pid) + "/status");
    for (std::string line; std::getline(st, line);)
      if (line.rfind("VmHWM:", 0) == 0) hwm_kb = std::max(hwm_kb, std::atol(line.c_str() + 6));
    if (::waitpid(pid, &status, WNOHANG) == pid) break;
    ::usleep(5000);
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.peak_rss_mb = hwm_kb / 1024.0;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// A synthetic organized scan of the YCB mustard bottle on a table (camera width x height, the
/// focal length scaled with the width so the field of view stays that of the 640 x 480 default).
PointCloud syntheticScan(int width, int height) {
  const TriangleMesh mesh = loadMesh(kData + "/objects/mustard_bottle.obj");
  SyntheticScanOptions o;
  o.camera.width = width;
  o.camera.height = height;
  o.camera.fx = o.camera.fy = 525.0 * width / 640.0;
  o.camera.cx = (width - 1) / 2.0;
  o.camera.cy = (height - 1) / 2.0;
  o.table = true;
  o.noise_sigma_m = 0.0015;
  o.seed = 7;
  SyntheticView view;
  view.azimuth_rad = 0.4;
  view.elevation_rad = 0.6;
  view.distance_m = 0.7;
  return renderSyntheticScan(mesh, view, o).cloud;
}

std::string organizedScan1280() {
  const fs::path p = inputDir() / "organized_1280x1024.pcd";
  if (!fs::exists(p)) writePcd(p.string(), syntheticScan(1280, 1024), "bench_big_inputs: mustard bottle, 1280x1024");
  return p.string();
}

/// 5,000,000 points, unorganized: every finite point of the 640 x 480 scan repeated with a seeded
/// 1 mm Gaussian jitter (the density of a fused multi-view or a dense laser scan).
std::string unorganizedScan5M() {
  const fs::path p = inputDir() / "unorganized_5M.pcd";
  if (fs::exists(p)) return p.string();
  const PointCloud base = syntheticScan(640, 480);
  std::vector<Eigen::Vector3f> finite;
  for (const auto& q : base.points)
    if (q.allFinite()) finite.push_back(q);
  PointCloud big;
  const std::size_t n = 5000000;
  big.points.reserve(n);
  big.rgb.reserve(n);
  std::mt19937 rng(19);
  std::normal_distribution<float> jitter(0.0f, 0.001f);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& q = finite[i % finite.size()];
    big.points.emplace_back(q.x() + jitter(rng), q.y() + jitter(rng), q.z() + jitter(rng));
    big.rgb.emplace_back(static_cast<std::uint8_t>(120 + i % 7), 100, 80);
  }
  big.width = static_cast<int>(n);
  big.height = 1;
  writePcd(p.string(), big, "bench_big_inputs: 5M unorganized points");
  return p.string();
}

void reportScan(benchmark::State& state, const ChildRun& r, const fs::path& out) {
  state.counters["peak_rss_MB"] = r.peak_rss_mb;
  state.counters["wall_s"] = r.wall_s;
  state.counters["exit"] = r.exit_code;
  try {
    const json s = json::parse(readFile((out / "summary.json").string()));
    state.counters["objects"] = static_cast<double>(s.value("objects", json::array()).size());
    if (s.contains("downsampled")) {
      state.counters["downsample_factor"] = s["downsampled"]["factor"].get<double>();
      state.counters["points_kept"] = s["downsampled"]["points_kept"].get<double>();
      state.counters["voxel_mm"] = s["downsampled"]["voxel_m"].get<double>() * 1000.0;
    }
  } catch (const std::exception&) {
    state.SkipWithError("no summary.json");
  }
}

void BM_ScanUnorganized5M(benchmark::State& state) {
  const std::string pcd = unorganizedScan5M();
  const fs::path out = inputDir() / "out_5M";
  ChildRun r;
  for (auto _ : state) {
    fs::remove_all(out);
    r = runRaygrasp({"scan", pcd, "--out", out.string(), "--max-points", std::to_string(state.range(0))});
    state.SetIterationTime(r.wall_s);
  }
  reportScan(state, r, out);
}
BENCHMARK(BM_ScanUnorganized5M)->Arg(2000000)->Arg(500000)->UseManualTime()->Iterations(1)->Unit(benchmark::kSecond);

void BM_ScanOrganized1280x1024(benchmark::State& state) {
  const std::string pcd = organizedScan1280();
  const fs::path out = inputDir() / "out_1280";
  ChildRun r;
  for (auto _ : state) {
    fs::remove_all(out);
    r = runRaygrasp({"scan", pcd, "--out", out.string()});
    state.SetIterationTime(r.wall_s);
  }
  reportScan(state, r, out);
}
BENCHMARK(BM_ScanOrganized1280x1024)->UseManualTime()->Iterations(1)->Unit(benchmark::kSecond);

/// A manifest of `n` small items: a 12-triangle cube, 2 candidates, the parallel jaw.
std::string manyItemsManifest(int n) {
  const fs::path dir = inputDir() / ("many_" + std::to_string(n));
  fs::create_directories(dir);
  const fs::path cube = dir / "cube.obj";
  writeFileAtomic(
      cube.string(),
      "v -0.03 -0.03 0\nv 0.03 -0.03 0\nv 0.03 0.03 0\nv -0.03 0.03 0\nv -0.03 -0.03 0.06\nv 0.03 -0.03 0.06\n"
      "v 0.03 0.03 0.06\nv -0.03 0.03 0.06\nf 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\n"
      "f 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  std::ostringstream m;
  m << "hand: parallel_jaw\ncandidates: 2\nitems:\n";
  for (int i = 0; i < n; ++i) m << "  - {id: cube" << i << ", mesh: cube.obj, seed: " << i << "}\n";
  const fs::path path = dir / "manifest.yaml";
  writeFileAtomic(path.string(), m.str());
  return path.string();
}

void BM_RunManySmallItems(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool worker = state.range(1) != 0;
  const std::string manifest = manyItemsManifest(n);
  const fs::path out = inputDir() / ("out_many_" + std::to_string(n));
  ChildRun r;
  for (auto _ : state) {
    fs::remove_all(out);
    std::vector<std::string> args = {"run", manifest, "--out", out.string(), "--threads", "1"};
    if (worker) args.insert(args.end(), {"--item-timeout", "60"});
    r = runRaygrasp(args);
    state.SetIterationTime(r.wall_s);
  }
  double items_s = 0.0;
  int files = 0;
  for (const auto& e : fs::directory_iterator(out / "items")) {
    if (e.path().extension() != ".json") continue;
    items_s += json::parse(readFile(e.path().string()))["timing"]["wall_s"].get<double>();
    ++files;
  }
  state.counters["items"] = files;
  state.counters["peak_rss_MB"] = r.peak_rss_mb;
  state.counters["wall_s"] = r.wall_s;
  state.counters["item_ms"] = items_s / files * 1000.0;
  state.counters["overhead_ms_per_item"] = (r.wall_s - items_s) / files * 1000.0;
  if (files != n) state.SkipWithError("not every item has a result file");
  fs::remove_all(out);
}
BENCHMARK(BM_RunManySmallItems)
    ->Args({100, 0})
    ->Args({1000, 0})
    ->Args({10000, 0})
    ->Args({1000, 1})
    ->Args({10000, 1})
    ->ArgNames({"items", "worker"})
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();

// Table-top segmentation alone (segmentScene: crop, normals, table, supervoxels + LCCP, support
// merge) on labelled mOSD scenes, scored like ../shared/tools/osd-score.py (tests/osd_score.hpp).
//
// Counters per scene: parts (labelled parts of >= 500 points), segmented (one segment with
// IoU >= 0.5), segments, false_segments (IoU < 0.2 with every part), off_table.
// Scenes: every .pcd in $RAYGRASP_OSD_DIR, default ../shared/datasets/scans/osd beside the
// repository, else the bundled datasets/scans/osd.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "osd_score.hpp"
#include "raygrasp/perception/segmentation.hpp"

namespace fs = std::filesystem;
using namespace raygrasp;

namespace {

fs::path scenesDir() {
  if (const char* d = std::getenv("RAYGRASP_OSD_DIR")) return d;
  const fs::path shared = fs::path(RAYGRASP_DATA_DIR).parent_path().parent_path() / "shared/datasets/scans/osd";
  if (fs::is_directory(shared)) return shared;
  return fs::path(RAYGRASP_DATA_DIR) / "scans/osd";
}

void BM_Segmentation(benchmark::State& state, const fs::path& scene) {
  const osd::Labelled s = osd::load(scene.string());
  SceneSegmentation seg;
  for (auto _ : state) seg = segmentScene(s.scan);
  const osd::Score sc = osd::score(s, seg);
  state.counters["parts"] = sc.parts;
  state.counters["segmented"] = sc.segmented;
  state.counters["segments"] = sc.segments;
  state.counters["false_segments"] = sc.false_segments;
  state.counters["off_table"] = static_cast<double>(seg.off_table.size());
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<fs::path> scenes;
  for (const auto& e : fs::directory_iterator(scenesDir()))
    if (e.path().extension() == ".pcd") scenes.push_back(e.path());
  std::sort(scenes.begin(), scenes.end());
  for (const fs::path& p : scenes)
    benchmark::RegisterBenchmark(("BM_Segmentation/" + p.stem().string()).c_str(), BM_Segmentation, p)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->Iterations(1);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

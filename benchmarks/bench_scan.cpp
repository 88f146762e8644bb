// The scan -> grasps flow on the bundled real mug scan and the two bundled OSD scenes, whole and
// per stage (load, segment,
// occupancy, partial mesh, completion, planning occupancy, plan with 100 candidates), 5
// repetitions each, medians reported. Comparison point: GPD takes 5.5 s on this scan on this kind
// of machine (30 samples). Goal: whole flow <= 1 s wall on 2 cores (plus process start-up, see
// `raygrasp --help`), peak RSS <= 500 MB.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <sys/resource.h>
#include <unistd.h>

#include "raygrasp/grasping/planner.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/perception/segmentation.hpp"
#include "raygrasp/pipelines/scan_flow.hpp"
#include "raygrasp/reconstruction/completion.hpp"
#include "raygrasp/reconstruction/partial_mesh.hpp"
#include "raygrasp/reconstruction/scene_occupancy.hpp"

using namespace raygrasp;

namespace {
const std::string kMug = std::string(RAYGRASP_DATA_DIR) + "/scans/table_scene_mug_stereo_textured.pcd";

struct Prepared {
  PointCloud scan;
  SceneSegmentation seg;
  CameraIntrinsics camera;
  bool has_camera = false;
  TriangleMesh partial;
  std::vector<Eigen::Vector3f> points;
  Eigen::AlignedBox3d region;
  OccupancyMap map{0.005};
  CompletionResult completion;
  PlanningOccupancy planning;
};

const Prepared& prepared() {
  static const Prepared* p = [] {
    auto* q = new Prepared;
    q->scan = loadPcd(kMug);
    q->seg = segmentScene(q->scan);
    q->has_camera = estimateIntrinsics(q->scan, &q->camera);
    const auto& o = q->seg.objects.at(0);
    q->partial = buildPartialMesh(o.cloud);
    for (int i : o.indices) q->points.push_back(q->seg.cloud.points[i]);
    q->region = o.bbox;
    const double margin = ScanFlowOptions{}.occupancy_margin_m;
    q->region.min().array() -= margin;
    q->region.max().array() += margin;
    q->map = buildSceneOccupancy(q->scan, q->region);  // every measured ray, as the flow
    CompletionEvidence ev;
    ev.scan = &q->seg.cloud;
    ev.camera = q->camera;
    ev.has_camera = q->has_camera;
    ev.occupancy = &q->map;
    q->completion = completeBySymmetry(q->partial, q->points, q->seg.plane, q->scan.sensor_origin, ev);
    PlanningOccupancyOptions po;
    po.shell_m = HandModel::load(ScanFlowOptions{}.hand).padRadius_m() + 0.005;
    q->planning = planningOccupancy(q->map, q->completion.mesh, po);
    return q;
  }();
  return *p;
}
}  // namespace

static void BM_ScanFlowWhole(benchmark::State& state) {
  const std::string out = "/tmp/rg_bench_scan_" + std::to_string(::getpid());
  ScanFlowOptions opt;
  opt.candidates = 100;
  opt.max_candidates = 100;  // no escalation: a fixed amount of work
  opt.threads = 2;
  opt.write_picture = state.range(0) != 0;
  for (auto _ : state) {
    const ScanFlowResult r = runScanFlow(kMug, opt, out);
    benchmark::DoNotOptimize(r.exit_status);
    const auto& t = r.summary["timing"];
    for (const char* k : {"load_s", "segment_s", "occupancy_s", "objects_s", "mesh_s", "completion_s",
                          "planning_occupancy_s", "plan_s", "write_s"})
      state.counters[k] = t.value(k, 0.0);
  }
  // The process's peak resident memory so far (issue goal: < 500 MB on the bundled scan). This
  // benchmark is registered first, so the peak is the whole flow's, not the later stage caches'.
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  state.counters["peak_rss_mb"] = static_cast<double>(ru.ru_maxrss) / 1024.0;
  std::filesystem::remove_all(out);
}
BENCHMARK(BM_ScanFlowWhole)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

// The bundled labelled Kinect scenes (datasets/scans/osd): a box standing on a box (learn20) and a pile of
// cylinders (learn33, 8 labelled parts), default options (objects planned in parallel on 2
// threads). Goal: <= 1 s wall per scene.
static void BM_ScanFlowOsd(benchmark::State& state) {
  const std::string scene =
      std::string(RAYGRASP_DATA_DIR) + (state.range(0) == 0 ? "/scans/osd/learn20.pcd" : "/scans/osd/learn33.pcd");
  const std::string out = "/tmp/rg_bench_scan_osd_" + std::to_string(::getpid());
  ScanFlowOptions opt;
  opt.threads = 2;
  opt.write_picture = false;
  for (auto _ : state) {
    const ScanFlowResult r = runScanFlow(scene, opt, out);
    const auto& t = r.summary["timing"];
    for (const char* k : {"segment_s", "occupancy_s", "objects_s", "plan_s"}) state.counters[k] = t.value(k, 0.0);
    state.counters["objects"] = static_cast<double>(r.summary["objects"].size());
  }
  std::filesystem::remove_all(out);
}
BENCHMARK(BM_ScanFlowOsd)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

static void BM_LoadPcd(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(loadPcd(kMug).points.data());
}
BENCHMARK(BM_LoadPcd)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(5)->ReportAggregatesOnly(true);

static void BM_Segment(benchmark::State& state) {
  const Prepared& p = prepared();
  for (auto _ : state) benchmark::DoNotOptimize(segmentScene(p.scan).objects.size());
}
BENCHMARK(BM_Segment)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(5)->ReportAggregatesOnly(true);

static void BM_Occupancy(benchmark::State& state) {
  const Prepared& p = prepared();
  for (auto _ : state) {
    OccupancyMap m = buildSceneOccupancy(p.scan, p.region);
    benchmark::DoNotOptimize(m.resolution_m());
  }
}
BENCHMARK(BM_Occupancy)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(5)->ReportAggregatesOnly(true);

static void BM_PartialMesh(benchmark::State& state) {
  const Prepared& p = prepared();
  for (auto _ : state) benchmark::DoNotOptimize(buildPartialMesh(p.seg.objects[0].cloud).triangles.size());
}
BENCHMARK(BM_PartialMesh)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(5)->ReportAggregatesOnly(true);

static void BM_Completion(benchmark::State& state) {
  const Prepared& p = prepared();
  CompletionEvidence ev;
  ev.scan = &p.seg.cloud;
  ev.camera = p.camera;
  ev.has_camera = p.has_camera;
  for (auto _ : state)
    benchmark::DoNotOptimize(completeBySymmetry(p.partial, p.points, p.seg.plane, p.scan.sensor_origin, ev).hypotheses);
}
BENCHMARK(BM_Completion)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(5)->ReportAggregatesOnly(true);

static void BM_PlanningOccupancy(benchmark::State& state) {
  const Prepared& p = prepared();
  PlanningOccupancyOptions po;
  po.shell_m = 0.015;
  for (auto _ : state) benchmark::DoNotOptimize(planningOccupancy(p.map, p.completion.mesh, po).released_unknown);
}
BENCHMARK(BM_PlanningOccupancy)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

static void BM_Plan100(benchmark::State& state) {
  const Prepared& p = prepared();
  const HandModel hand = HandModel::load(ScanFlowOptions{}.hand);
  PlannerOptions po;
  po.num_candidates = 100;
  po.threads = 2;
  po.support.mode = SupportMode::Plane;
  po.support.plane_W = p.seg.plane;
  po.occupancy = &p.planning.map;
  po.unknown_as_occupied = p.region;
  po.completed_triangles = p.completion.completed_triangles;
  for (auto _ : state) benchmark::DoNotOptimize(planGrasps(p.completion.mesh, hand, po).stats.candidates);
}
BENCHMARK(BM_Plan100)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(5)->ReportAggregatesOnly(true);

BENCHMARK_MAIN();

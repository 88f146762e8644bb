// raygrasp synth: a synthetic organized depth scan of a mesh (perception/synthetic_scan.hpp).
// Output: SCAN.pcd (binary, points in the sensor frame, identity VIEWPOINT) and the sidecar
// SCAN.pose.json: {"X_SO": 4x4 row-major pose of the mesh frame O in the sensor frame S,
// "camera": {fx, fy, cx, cy, width, height}, "view", "noise_sigma_m", "table_S": the table plane in S (planeToJson) or
// null, "mesh", "object_pixels"}.
// Scene mode (several meshes or --clutter N; issue 16): seeded placement on a table
// (placeClutter), SCAN.pcd in the OSD layout (label x y z rgba; label 0 table and background,
// object k -> 20 + k as the mOSD object labels), and SCAN.pose.json {"X_SW": the table frame W in
// S, "objects": [{"label", "mesh", "X_WO", "X_SO", "pixels"}], "camera", "view", "noise_sigma_m",
// "seed", "table_S"}.
#include <cmath>
#include <filesystem>
#include <tuple>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/pipelines/json_io.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

namespace raygrasp::cli {
namespace {

struct SynthArgs {
  std::vector<std::string> meshes;
  std::string view, out;
  double noise = 0.0;
  bool table = false;
  unsigned long seed = 1;
  int clutter = 0;
  bool stack = false;
  double max_gap = 0.010;
  std::string region = "0.6,0.44";
};

// The first label of an object in the OSD layout (mOSD objects are labelled from 20 up).
constexpr std::uint32_t kFirstObjectLabel = 20;

nlohmann::json matrixJson(const Eigen::Isometry3d& X) {
  nlohmann::json out = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out.push_back(X.matrix()(r, c));
  return out;
}

std::pair<double, double> parseRegion(const std::string& text) {
  const auto comma = text.find(',');
  char* end = nullptr;
  const std::string a = text.substr(0, comma), b = comma == std::string::npos ? "" : text.substr(comma + 1);
  const double x = std::strtod(a.c_str(), &end);
  const bool ok_x = !a.empty() && *end == '\0';
  const double y = std::strtod(b.c_str(), &end);
  const bool ok_y = !b.empty() && *end == '\0';
  if (!ok_x || !ok_y || !(x > 0) || !(y > 0) || !(x <= 10) || !(y <= 10))
    throw InputError("--region expects X,Y (metres, each in (0, 10]), found '" + text + "'");
  return {x, y};
}

SyntheticView parseView(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(x))
      throw InputError("--view expects AZ,EL,DIST (degrees, degrees, metres), found '" + text + "'");
    v.push_back(x);
  }
  if (v.size() != 3) throw InputError("--view expects AZ,EL,DIST (three numbers), found '" + text + "'");
  if (!(v[2] > 0)) throw InputError("--view distance must be > 0 m, found " + std::to_string(v[2]));
  if (std::abs(v[1]) >= 89.9) throw InputError("--view elevation must be within (-89.9, 89.9) degrees");
  SyntheticView view;
  view.azimuth_rad = v[0] * M_PI / 180.0;
  view.elevation_rad = v[1] * M_PI / 180.0;
  view.distance_m = v[2];
  return view;
}

std::string poseSidecarPath(const std::string& pcd_path) {
  const auto dot = pcd_path.find_last_of('.');
  const auto slash = pcd_path.find_last_of('/');
  if (dot != std::string::npos && (slash == std::string::npos || dot > slash))
    return pcd_path.substr(0, dot) + ".pose.json";
  return pcd_path + ".pose.json";
}

// The sidecar's camera, view, noise and seed (both modes).
void addViewJson(const CameraIntrinsics& camera, const SyntheticView& view, const SynthArgs& a, nlohmann::json* pose) {
  (*pose)["camera"] = {{"fx", camera.fx}, {"fy", camera.fy},       {"cx", camera.cx},
                       {"cy", camera.cy}, {"width", camera.width}, {"height", camera.height}};
  (*pose)["view"] = {{"azimuth_deg", view.azimuth_rad * 180.0 / M_PI},
                     {"elevation_deg", view.elevation_rad * 180.0 / M_PI},
                     {"distance_m", view.distance_m}};
  (*pose)["noise_sigma_m"] = a.noise;
  (*pose)["seed"] = a.seed;
}

// The pose sidecar beside a written PCD; the PCD is removed when the sidecar cannot be written,
// so that no scan is left without its poses.
void writeSidecarOrRemove(const std::string& pcd_path, const nlohmann::json& pose) {
  try {
    writeFileAtomic(poseSidecarPath(pcd_path), pose.dump(2) + "\n");
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(pcd_path, ec);
    throw;
  }
}

int runScene(const SynthArgs& a) {
  ClutterOptions co;
  co.count = a.clutter > 0 ? a.clutter : static_cast<int>(a.meshes.size());
  std::tie(co.region_half_x_m, co.region_half_y_m) = parseRegion(a.region);
  co.region_half_x_m *= 0.5;
  co.region_half_y_m *= 0.5;
  if (!(a.max_gap >= co.touching_gap_m) || !(a.max_gap <= 1))
    throw InputError("--max-gap must be in [0.0005, 1] m, found " + std::to_string(a.max_gap));
  co.max_gap_m = a.max_gap;
  co.stack = a.stack;
  co.seed = a.seed;
  if (co.stack && co.count < 2) throw InputError("--stack needs at least 2 objects");
  const SyntheticView view = a.view.empty() ? randomTableView(a.seed) : parseView(a.view);
  std::vector<TriangleMesh> meshes;
  for (const auto& m : a.meshes) meshes.push_back(loadMesh(m));
  const std::vector<SceneObject> objects = placeClutter(meshes, co);
  SyntheticScanOptions opt;
  opt.noise_sigma_m = a.noise;
  opt.table = true;
  opt.table_half_size_m = std::max(0.5, std::max(co.region_half_x_m, co.region_half_y_m) + 0.2);
  opt.seed = a.seed;
  SyntheticScene scene = renderSyntheticScene(meshes, objects, view, opt);
  // Colours: a grey table, one fixed colour per mesh of the list.
  static const std::uint8_t kPalette[][3] = {{200, 40, 40},  {40, 160, 60},  {50, 80, 200},  {220, 180, 30},
                                             {160, 60, 180}, {30, 170, 170}, {230, 120, 40}, {120, 120, 60}};
  PointCloud& cloud = scene.scan.cloud;
  cloud.rgb.assign(cloud.points.size(), Eigen::Matrix<std::uint8_t, 3, 1>(128, 128, 128));
  std::vector<std::uint32_t> labels(cloud.points.size(), 0);
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (scene.labels[i] == 0) continue;
    const int k = scene.labels[i] - 1;
    labels[i] = kFirstObjectLabel + static_cast<std::uint32_t>(k);
    const auto* c = kPalette[objects[k].mesh % 8];
    cloud.rgb[i] = Eigen::Matrix<std::uint8_t, 3, 1>(c[0], c[1], c[2]);
  }
  nlohmann::json pose;
  const Eigen::Isometry3d& X_SW = scene.scan.X_SO;
  pose["X_SW"] = matrixJson(X_SW);
  pose["objects"] = nlohmann::json::array();
  int visible = 0;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    pose["objects"].push_back({{"label", kFirstObjectLabel + k},
                               {"mesh", a.meshes[objects[k].mesh]},
                               {"X_WO", matrixJson(objects[k].X_WO)},
                               {"X_SO", matrixJson(X_SW * objects[k].X_WO)},
                               {"pixels", scene.object_pixels[k]}});
    visible += scene.object_pixels[k] > 0;
  }
  addViewJson(opt.camera, view, a, &pose);
  pose["table_S"] = planeToJson(scene.scan.table_S);
  const std::string comment =
      "raygrasp synth scene of " + std::to_string(objects.size()) + " objects; poses in " + poseSidecarPath(a.out);
  writeLabelledPcd(a.out, cloud, labels, comment);
  writeSidecarOrRemove(a.out, pose);
  return visible > 0 ? 0 : 1;
}

int runSynth(const SynthArgs& a) {
  if (!(a.noise >= 0) || !std::isfinite(a.noise))
    throw InputError("--noise must be >= 0 m, found " + std::to_string(a.noise));
  if (a.meshes.empty()) throw InputError("synth needs a MESH");
  if (a.meshes.size() > 1 || a.clutter > 0 || a.stack) return runScene(a);
  if (a.view.empty()) throw InputError("--view is required for a single mesh (without --clutter)");
  const SyntheticView view = parseView(a.view);
  const TriangleMesh mesh = loadMesh(a.meshes[0]);
  SyntheticScanOptions opt;
  opt.noise_sigma_m = a.noise;
  opt.table = a.table;
  opt.seed = a.seed;
  const SyntheticScan scan = renderSyntheticScan(mesh, view, opt);
  nlohmann::json pose;
  pose["mesh"] = a.meshes[0];
  pose["X_SO"] = matrixJson(scan.X_SO);
  addViewJson(opt.camera, view, a, &pose);
  pose["table_S"] = a.table ? planeToJson(scan.table_S) : nlohmann::json(nullptr);
  pose["object_pixels"] = scan.object_pixels;
  const std::string comment = "raygrasp synth of " + a.meshes[0] + "; object pose in " + poseSidecarPath(a.out);
  writePcd(a.out, scan.cloud, comment);
  writeSidecarOrRemove(a.out, pose);
  return scan.object_pixels > 0 ? 0 : 1;
}

}  // namespace

void addSynthCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<SynthArgs>();
  auto* sub = app.add_subcommand(
      "synth",
      "Render a synthetic organized depth scan (640x480, fx=fy=525, cx=319.5, cy=239.5) of a mesh. Writes a binary PCD "
      "(points in the sensor frame: +z optical axis, +x right, +y down) and SCAN.pose.json with X_SO, the mesh pose "
      "in the sensor frame. Exit 1 if the mesh is not in view. With several meshes or --clutter N: a table-top scene "
      "of seeded placements (resting z up, random yaw, touching or up to --max-gap apart, no interpenetration), "
      "written in the OSD layout (fields label x y z rgba; 0 table/background, objects 20, 21, ...) with every "
      "object's pose in SCAN.pose.json. Exit 2 when the objects do not fit (--region).");
  sub->add_option("mesh", args->meshes, "Object mesh(es) (OBJ/PLY/STL/OFF, metres, z up)")->required();
  sub->add_option("--view", args->view,
                  "AZ,EL,DIST: camera azimuth and elevation (degrees) and distance (m) from the mesh's (scene's) "
                  "bounding-box centre, e.g. 30,35,0.6. Required for one mesh; a scene's default is seeded "
                  "(azimuth 0-360, elevation 40-60 degrees, 0.7-1.0 m)");
  sub->add_option("--clutter", args->clutter,
                  "Scene of N objects drawn from the meshes (each once before any repeats, seeded order)")
      ->check(CLI::Range(1, 64));
  sub->add_flag("--stack", args->stack, "Scene: the last object rests on the flat top of a placed object (a box)");
  sub->add_option("--max-gap", args->max_gap,
                  "Scene: gaps between neighbours (m): touching (0.5 mm) for 30 %, else uniform up to this")
      ->capture_default_str();
  sub->add_option("--region", args->region, "Scene: X,Y size (m) of the table region the footprints stay in")
      ->capture_default_str();
  sub->add_option("--noise", args->noise,
                  "Depth noise sigma at 1 m (m); sigma(z) = SIGMA*(z/1m)^2, then disparity quantisation (baseline "
                  "7.5 cm, 1/8 px). 0 = exact")
      ->capture_default_str();
  sub->add_flag("--table", args->table, "Add a table plane under the mesh's lowest point (1 m x 1 m)");
  sub->add_option("--seed", args->seed, "Noise seed (and a scene's placement and view)")
      ->capture_default_str()
      ->check(seedValue());
  sub->add_option("--out", args->out, "Output SCAN.pcd (the pose goes to SCAN.pose.json)")->required();
  sub->callback([&action, args] { action = [args]() { return runSynth(*args); }; });
}

}  // namespace raygrasp::cli

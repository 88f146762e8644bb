// raygrasp synth: a synthetic organized depth scan of a mesh (perception/synthetic_scan.hpp).
// Output: SCAN.pcd (binary, points in the sensor frame, identity VIEWPOINT) and the sidecar
// SCAN.pose.json: {"X_SO": 4x4 row-major pose of the mesh frame O in the sensor frame S,
// "camera": {fx, fy, cx, cy, width, height}, "view", "noise_sigma_m", "table_S": the table plane in S (planeToJson) or
// null, "mesh", "object_pixels"}.
#include <cmath>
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
  std::string mesh, view, out;
  double noise = 0.0;
  bool table = false;
  unsigned long seed = 1;
};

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

int runSynth(const SynthArgs& a) {
  if (!(a.noise >= 0) || !std::isfinite(a.noise))
    throw InputError("--noise must be >= 0 m, found " + std::to_string(a.noise));
  const SyntheticView view = parseView(a.view);
  const TriangleMesh mesh = loadMesh(a.mesh);
  SyntheticScanOptions opt;
  opt.noise_sigma_m = a.noise;
  opt.table = a.table;
  opt.seed = a.seed;
  const SyntheticScan scan = renderSyntheticScan(mesh, view, opt);
  nlohmann::json pose;
  nlohmann::json X = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) X.push_back(scan.X_SO.matrix()(r, c));
  pose["mesh"] = a.mesh;
  pose["X_SO"] = X;
  pose["camera"] = {{"fx", opt.camera.fx}, {"fy", opt.camera.fy},       {"cx", opt.camera.cx},
                    {"cy", opt.camera.cy}, {"width", opt.camera.width}, {"height", opt.camera.height}};
  pose["view"] = {{"azimuth_deg", view.azimuth_rad * 180.0 / M_PI},
                  {"elevation_deg", view.elevation_rad * 180.0 / M_PI},
                  {"distance_m", view.distance_m}};
  pose["noise_sigma_m"] = a.noise;
  pose["seed"] = a.seed;
  pose["table_S"] = a.table ? planeToJson(scan.table_S) : nlohmann::json(nullptr);
  pose["object_pixels"] = scan.object_pixels;
  const std::string comment = "raygrasp synth of " + a.mesh + "; object pose in " + poseSidecarPath(a.out);
  writePcd(a.out, scan.cloud, comment);
  writeFileAtomic(poseSidecarPath(a.out), pose.dump(2) + "\n");
  return scan.object_pixels > 0 ? 0 : 1;
}

}  // namespace

void addSynthCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<SynthArgs>();
  auto* sub = app.add_subcommand(
      "synth",
      "Render a synthetic organized depth scan (640x480, fx=fy=525, cx=319.5, cy=239.5) of a mesh. Writes a binary PCD "
      "(points in the sensor frame: +z optical axis, +x right, +y down) and SCAN.pose.json with X_SO, the mesh pose "
      "in the sensor frame. Exit 1 if the mesh is not in view.");
  sub->add_option("mesh", args->mesh, "Object mesh (OBJ/PLY/STL/OFF, metres, z up)")->required();
  sub->add_option("--view", args->view,
                  "AZ,EL,DIST: camera azimuth and elevation (degrees) and distance (m) from the mesh's bounding-box "
                  "centre, e.g. 30,35,0.6")
      ->required();
  sub->add_option("--noise", args->noise,
                  "Depth noise sigma at 1 m (m); sigma(z) = SIGMA*(z/1m)^2, then disparity quantisation (baseline "
                  "7.5 cm, 1/8 px). 0 = exact")
      ->capture_default_str();
  sub->add_flag("--table", args->table, "Add a table plane under the mesh's lowest point (1 m x 1 m)");
  sub->add_option("--seed", args->seed, "Noise seed")->capture_default_str()->check(seedValue());
  sub->add_option("--out", args->out, "Output SCAN.pcd (the pose goes to SCAN.pose.json)")->required();
  sub->callback([&action, args] { action = [args]() { return runSynth(*args); }; });
}

}  // namespace raygrasp::cli

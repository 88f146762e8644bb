// `raygrasp scan` and `raygrasp synth` through the real binary: the bundled real mug scan gives
// the mug with a grasp; synthetic scans round-trip through the PCD writer; bad input exits 2.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <tuple>

#include "pipelines/cli_runner.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/pipelines/scan_flow.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/hand/kinematics.hpp"
#include "raygrasp/geometry/occupancy.hpp"
#include "raygrasp/perception/scan_io.hpp"

using namespace raygrasp::test;
namespace fs = std::filesystem;

namespace {
fs::path tempDir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("rg_scancli_" + std::to_string(::getpid()) + "_" + tag);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
// The synthetic soup can on a table the scan tests share (20 deg azimuth, 35 deg elevation,
// 0.6 m; 2 mm depth noise, seed 4), written to `pcd`.
bool synthCan(const std::string& pcd) {
  return runCli({"synth", std::string(RAYGRASP_DATA_DIR) + "/objects/tomato_soup_can.obj", "--view", "20,35,0.6",
                 "--noise", "0.002", "--table", "--seed", "4", "--out", pcd})
             .exit_code == 0;
}
}  // namespace

// The bundled real stereo scan: the mug is segmented, completed and grasped by the default hand
// (the parallel jaw) within 100 candidates, with the scene's unknown space as an obstacle.
TEST(ScanCli, RealMugScanGivesTheMugWithAGrasp) {
  const fs::path out = tempDir("mug");
  const std::string pcd = std::string(RAYGRASP_DATA_DIR) + "/scans/table_scene_mug_stereo_textured.pcd";
  const auto r = runCli({"scan", pcd, "--candidates", "100", "--threads", "2", "--out", out.string()}, 300);
  ASSERT_TRUE(fs::exists(out / "summary.json")) << r.err;
  const auto s = nlohmann::json::parse(slurp((out / "summary.json").string()));
  ASSERT_FALSE(s["support_plane"].is_null());
  ASSERT_EQ(s["objects"].size(), 1u) << s.dump(1);
  const auto& mug = s["objects"][0];
  EXPECT_GT(mug["points"].get<int>(), 5000);
  EXPECT_GE(mug["candidates_used"].get<int>(), 100);
  for (const char* stage : {"load_s", "segment_s", "occupancy_s", "mesh_s", "completion_s", "plan_s", "total_s"})
    EXPECT_TRUE(s["timing"].contains(stage)) << stage;
  EXPECT_TRUE(fs::exists(out / "objects" / "0" / "partial.ply"));
  EXPECT_TRUE(fs::exists(out / "objects" / "0" / "completed.ply"));
  EXPECT_TRUE(fs::exists(out / "objects" / "0" / "grasps.json"));
  // One plane form in every output (issue 17): the scan's table and the object's support plane
  // are the same plane, written the same way, with the equation stated. The table lies under the
  // mug: every mug point has a positive height n.x - d.
  {
    const auto plan = nlohmann::json::parse(slurp((out / "objects" / "0" / "grasps.json").string()));
    const auto& table = s["support_plane"];
    const auto& support = plan["support"];
    EXPECT_EQ(table["equation"], "normal . x = d");
    EXPECT_EQ(support["equation"], "normal . x = d");
    EXPECT_EQ(support["mode"], "plane");
    EXPECT_EQ(plan["generator"], "antipodal");  // the scan default for a two-finger hand
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(table["normal"][i].get<double>(), support["normal"][i].get<double>(), 1e-12);
    EXPECT_NEAR(table["d"].get<double>(), support["d"].get<double>(), 1e-12);
    const Eigen::Vector3d n(table["normal"][0].get<double>(), table["normal"][1].get<double>(),
                            table["normal"][2].get<double>());
    const Eigen::Vector3d c(mug["centroid"][0].get<double>(), mug["centroid"][1].get<double>(),
                            mug["centroid"][2].get<double>());
    EXPECT_GT(n.dot(c) - table["d"].get<double>(), 0.01);
  }
  EXPECT_EQ(r.exit_code, 0) << r.err << "\n" << mug.dump(1);
  ASSERT_GE(mug["grasps"].size(), 1u);
  const auto& g = mug["grasps"][0];
  ASSERT_GE(g["contacts"].size(), 2u);
  if (g["contacts"].size() == 2) {
    EXPECT_TRUE(g.contains("antipodal_margin_rad"));
    // The jaw's pads are soft contacts: a real, certified quality (issue 15).
    EXPECT_EQ(g["contact_model"], "soft");
    EXPECT_GT(g["torsional_friction"].get<double>(), 0.0);
    // Grasps whose measured normals contradict the closing line come after every other (issue 16).
    bool contradicted_seen = false;
    for (const auto& gi : mug["grasps"]) {
      ASSERT_TRUE(gi.contains("contradicted_normals") && gi.contains("unsupported_contacts"));
      // The mug stands alone: no contact lies behind another object.
      ASSERT_TRUE(gi.contains("occluded_contacts"));
      EXPECT_EQ(gi["occluded_contacts"].get<int>(), 0);
      const bool contradicted = gi["contradicted_normals"].get<int>() > 0;
      EXPECT_FALSE(contradicted_seen && !contradicted);
      contradicted_seen = contradicted_seen || contradicted;
    }
  }
  EXPECT_GT(g["quality"]["lower"].get<double>(), 0.0);
  EXPECT_GE(g["quality"]["upper"].get<double>(), g["quality"]["lower"].get<double>());
  auto vec3 = [](const nlohmann::json& a) {
    return Eigen::Vector3d(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
  };
  // Contacts lie on the object's model (the partial mesh or its completion): on one of its
  // triangles' planes, inside the triangle.
  const raygrasp::TriangleMesh model = raygrasp::loadMesh((out / "objects" / "0" / "completed.ply").string());
  for (std::size_t k = 0; k < g["contacts"].size(); ++k) {
    const int t = g["triangles"][k].get<int>();
    ASSERT_GE(t, 0);
    ASSERT_LT(t, static_cast<int>(model.triangles.size()));
    const Eigen::Vector3d p = vec3(g["contacts"][k]["position"]);
    const Eigen::Vector3d a = model.vertices[model.triangles[t][0]], b = model.vertices[model.triangles[t][1]],
                          c = model.vertices[model.triangles[t][2]];
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    EXPECT_LT(std::abs(n.dot(p - a)), 1e-4) << "contact " << k << " off its triangle's plane";
    const double area = (b - a).cross(c - a).norm();
    const double sum = (b - p).cross(c - p).norm() + (c - p).cross(a - p).norm() + (a - p).cross(b - p).norm();
    // Inside, up to completed.ply's float vertices: a contact on an edge (an antipodal ray's
    // exit) may sit a float's rounding (~0.1 um at 1 m) outside it, 1 um is allowed.
    const double perimeter = (b - a).norm() + (c - b).norm() + (a - c).norm();
    EXPECT_LT(sum, area * (1 + 1e-6) + 1e-6 * perimeter) << "contact " << k << " outside its triangle";
  }
  // The support gap (issue 16) is at least the distance to the nearest vertex of the model (the
  // seen and mirrored points are among them, the seam and fill triangles join them), and within
  // each class of the earlier keys it does not fall in whole pad contact radii (the jaw's 5 mm).
  const auto key = [](const nlohmann::json& gi) {
    return std::make_tuple(gi["contradicted_normals"].get<int>() > 0, gi["occluded_contacts"].get<int>(),
                           gi["unsupported_contacts"].get<int>());
  };
  for (std::size_t i = 0; i < mug["grasps"].size(); ++i) {
    const auto& gi = mug["grasps"][i];
    ASSERT_TRUE(gi.contains("support_gap_m"));
    double nearest = 0;
    for (const auto& ct : gi["contacts"]) {
      double d = std::numeric_limits<double>::infinity();
      for (const auto& v : model.vertices) d = std::min(d, (v - vec3(ct["position"])).norm());
      nearest = std::max(nearest, d);
    }
    EXPECT_GE(gi["support_gap_m"].get<double>(), nearest - 1e-6) << i;  // completed.ply's float vertices
    if (i > 0 && key(mug["grasps"][i - 1]) == key(gi) && g["contacts"].size() == 2) {
      EXPECT_LE(std::floor(mug["grasps"][i - 1]["support_gap_m"].get<double>() / 0.005),
                std::floor(gi["support_gap_m"].get<double>() / 0.005))
          << i;
    }
  }
  // The posed hand penetrates neither the seen points nor the table: no scan point inside a hand
  // primitive other than the pads (which touch the surface at the contacts) shrunk by 1 mm, and
  // every primitive above the support plane.
  const raygrasp::HandModel hand = raygrasp::HandModel::load(s["hand"].get<std::string>());
  raygrasp::HandPose pose;
  pose.reachable = true;
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) pose.X_WH.matrix()(row, col) = g["X_WH"][row][col].get<double>();
  for (const auto& f : g["joint_angles"]) {
    Eigen::VectorXd q(f.size());
    for (std::size_t j = 0; j < f.size(); ++j) q[j] = f[j].get<double>();
    pose.joint_angles.push_back(q);
  }
  const auto shapes = raygrasp::posedHandShapes(hand, pose);
  const Eigen::Vector3d up = vec3(s["support_plane"]["normal"]);
  const double d = s["support_plane"]["d"].get<double>();
  using Shape = raygrasp::HandShape;
  for (const Shape& sh : shapes) {
    double lowest = 0.0;  // lowest point of the primitive along `up`, relative to its centre
    const Eigen::Vector3d u = sh.X_WS.linear().transpose() * up;
    if (sh.type == Shape::Type::Box) lowest = -0.5 * (sh.size.cwiseProduct(u.cwiseAbs())).sum();
    if (sh.type == Shape::Type::Sphere) lowest = -sh.size.x();
    if (sh.type == Shape::Type::Cylinder)
      lowest = -0.5 * sh.size.y() * std::abs(u.z()) - sh.size.x() * std::sqrt(std::max(0.0, 1 - u.z() * u.z()));
    EXPECT_GT(up.dot(sh.X_WS.translation()) - d + lowest, -1e-3) << sh.link << " below the table";
  }
  const raygrasp::PointCloud scan = raygrasp::loadPcd(pcd);
  int inside = 0;
  for (const auto& p32 : scan.points) {
    if (!p32.allFinite()) continue;
    const Eigen::Vector3d p = p32.cast<double>();
    for (const Shape& sh : shapes) {
      if (sh.pad) continue;
      const Eigen::Vector3d q = sh.X_WS.inverse() * p;
      bool in = false;
      if (sh.type == Shape::Type::Box) in = ((q.cwiseAbs() - 0.5 * sh.size).array() < -1e-3).all();
      if (sh.type == Shape::Type::Sphere) in = q.norm() < sh.size.x() - 1e-3;
      if (sh.type == Shape::Type::Cylinder)
        in = std::hypot(q.x(), q.y()) < sh.size.x() - 1e-3 && std::abs(q.z()) < 0.5 * sh.size.y() - 1e-3;
      if (in) {
        ++inside;
        break;
      }
    }
  }
  EXPECT_EQ(inside, 0) << "scan points inside the posed hand";

  // The robot-stack fields, in the scan frame.
  EXPECT_EQ(g["id"], "object_0_grasp_0");
  EXPECT_EQ(g["grasp_pose"]["frame_id"], "scan");
  EXPECT_EQ(g["grasp_posture"]["joint_names"].size(), 2u);

  // scene.bt: an OctoMap binary tree (the header octovis reads), whose cells agree with the
  // scan: the seen points in the mapped region (the objects' boxes grown by 8 cm) end in occupied
  // cells, and the points 3 cm in front of them, on their rays, are free.
  ASSERT_TRUE(fs::exists(out / "scene.bt"));
  EXPECT_EQ(slurp((out / "scene.bt").string()).rfind("# Octomap OcTree binary file", 0), 0u);
  const raygrasp::OccupancyMap map = raygrasp::OccupancyMap::readBinary((out / "scene.bt").string());
  EXPECT_NEAR(map.resolution_m(), 0.005, 1e-12);
  Eigen::AlignedBox3d region(vec3(mug["bbox"]["min"]), vec3(mug["bbox"]["max"]));
  region.min().array() -= 0.08;
  region.max().array() += 0.08;
  const Eigen::Vector3d origin = vec3(s["sensor_origin"]);
  int ends = 0, ends_occupied = 0, mids = 0, mids_free = 0;
  for (std::size_t i = 0; i < scan.points.size(); i += 7) {
    const Eigen::Vector3d p = scan.points[i].cast<double>();
    if (!p.allFinite()) continue;
    if (region.contains(p)) {
      ++ends;
      ends_occupied += map.query(p) == raygrasp::Occupancy::Occupied;
    }
    const Eigen::Vector3d m = p - 0.03 * (p - origin).normalized();
    if (region.contains(m)) {
      ++mids;
      mids_free += map.query(m) == raygrasp::Occupancy::Free;
    }
  }
  ASSERT_GT(ends, 1000);
  EXPECT_GT(ends_occupied, 0.9 * ends) << ends_occupied << " of " << ends;
  ASSERT_GT(mids, 1000);
  EXPECT_GT(mids_free, 0.8 * mids) << mids_free << " of " << mids;
  fs::remove_all(out);
}

TEST(ScanCli, SynthThenScan) {
  const fs::path d = tempDir("synth");
  const std::string pcd = (d / "can.pcd").string();
  const auto s = runCli({"synth", std::string(RAYGRASP_DATA_DIR) + "/objects/tomato_soup_can.obj", "--view",
                         "20,35,0.6", "--noise", "0.002", "--table", "--seed", "4", "--out", pcd});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  ASSERT_TRUE(fs::exists(pcd));
  const auto pose = nlohmann::json::parse(slurp((d / "can.pose.json").string()));
  EXPECT_EQ(pose["X_SO"].size(), 16u);
  EXPECT_GT(pose["object_pixels"].get<int>(), 2000);
  EXPECT_DOUBLE_EQ(pose["camera"]["fx"].get<double>(), 525.0);
  const auto r = runCli({"scan", pcd, "--candidates", "50", "--no-picture", "--out", (d / "out").string()}, 300);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  const auto sum = nlohmann::json::parse(slurp((d / "out" / "summary.json").string()));
  ASSERT_EQ(sum["objects"].size(), 1u);
  EXPECT_TRUE(sum["objects"][0]["completion"]["completed"].get<bool>());
  fs::remove_all(d);
}

// A cluttered scene of the shipped meshes: the OSD layout (label x y z rgba, 640 x 480) that
// osd-score.py reads, labels 0 and 20.. only, each object's labelled pixels as the sidecar lists
// them; the same seed writes the same bytes; the labelled scene scans into segments.
TEST(ScanCli, SynthSceneWritesTheOsdLayoutDeterministically) {
  const fs::path d = tempDir("scene");
  const std::string obj = std::string(RAYGRASP_DATA_DIR) + "/objects/";
  const std::vector<std::string> meshes = {obj + "cracker_box.obj", obj + "tomato_soup_can.obj",
                                           obj + "mustard_bottle.obj"};
  auto synth = [&](const std::string& out, const std::string& seed) {
    std::vector<std::string> args = {"synth"};
    args.insert(args.end(), meshes.begin(), meshes.end());
    for (const char* a : {"--clutter", "4", "--noise", "0.0015", "--seed"}) args.push_back(a);
    args.push_back(seed);
    args.push_back("--out");
    args.push_back(out);
    return runCli(args, 300);
  };
  const std::string a = (d / "a.pcd").string(), b = (d / "b.pcd").string(), c = (d / "c.pcd").string();
  ASSERT_EQ(synth(a, "3").exit_code, 0);
  ASSERT_EQ(synth(b, "3").exit_code, 0);
  ASSERT_EQ(synth(c, "4").exit_code, 0);
  // The header names the sidecar's path; the points and labels follow "DATA binary".
  auto body = [](const std::string& f) {
    const std::string all = slurp(f);
    return all.substr(std::min(all.size(), all.find("DATA binary\n") + 12));
  };
  const std::string bytes = slurp(a);
  EXPECT_TRUE(body(a) == body(b)) << "same seed, other points";
  EXPECT_FALSE(body(a) == body(c)) << "other seed, same points";
  EXPECT_NE(bytes.find("\nFIELDS label x y z rgba\nSIZE 4 4 4 4 4\nTYPE U F F F U\n"), std::string::npos);
  EXPECT_NE(bytes.find("\nWIDTH 640\nHEIGHT 480\n"), std::string::npos);
  const std::size_t data = bytes.find("DATA binary\n") + 12;
  ASSERT_EQ(bytes.size() - data, 640u * 480u * 20u);
  std::map<std::uint32_t, int> count;
  for (std::size_t i = 0; i < 640u * 480u; ++i) {
    std::uint32_t label;
    std::memcpy(&label, bytes.data() + data + 20 * i, 4);
    ++count[label];
  }
  const auto pose = nlohmann::json::parse(slurp((d / "a.pose.json").string()));
  ASSERT_EQ(pose["objects"].size(), 4u);
  for (const auto& o : pose["objects"]) {
    EXPECT_EQ(count[o["label"].get<std::uint32_t>()], o["pixels"].get<int>());
    EXPECT_EQ(o["X_SO"].size(), 16u);
  }
  for (const auto& [label, n] : count) EXPECT_TRUE(label == 0 || (label >= 20 && label < 24)) << label;
  const auto r = runCli({"scan", a, "--candidates", "30", "--no-picture", "--out", (d / "out").string()}, 300);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  const auto sum = nlohmann::json::parse(slurp((d / "out" / "summary.json").string()));
  EXPECT_GE(sum["objects"].size(), 2u);
  fs::remove_all(d);
}

// Bad scene input exits 2, names the problem and writes neither the PCD nor its sidecar.
TEST(ScanCli, SynthSceneBadInputWritesNothing) {
  const fs::path d = tempDir("scenebad");
  const std::string obj = std::string(RAYGRASP_DATA_DIR) + "/objects/";
  const std::string out = (d / "s.pcd").string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"synth", obj + "cracker_box.obj", (d / "nope.obj").string(), "--clutter", "3", "--out", out}, "nope.obj"},
      {{"synth", obj + "cracker_box.obj", "--clutter", "20", "--region", "0.3,0.3", "--out", out}, "no room"},
      {{"synth", obj + "cracker_box.obj", "--clutter", "3", "--region", "0,1", "--out", out}, "--region"},
      {{"synth", obj + "tomato_soup_can.obj", "--out", out}, "--view"}};
  for (const auto& [args, what] : cases) {
    const auto r = runCli(args, 300);
    EXPECT_EQ(r.exit_code, 2) << what << ": " << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << what;
    EXPECT_FALSE(fs::exists(d / "s.pose.json")) << what;
  }
  fs::remove_all(d);
}

TEST(ScanCli, ConvexModelIsClosedAndGraspsTheSyntheticCan) {
  const fs::path d = tempDir("convex");
  const std::string pcd = (d / "can.pcd").string();
  ASSERT_EQ(runCli({"synth", std::string(RAYGRASP_DATA_DIR) + "/objects/tomato_soup_can.obj", "--view", "30,35,0.6",
                    "--table", "--out", pcd})
                .exit_code,
            0);
  const auto r = runCli({"scan", pcd, "--convex", "--no-picture", "--out", (d / "out").string()}, 300);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const raygrasp::TriangleMesh model = raygrasp::loadMesh((d / "out" / "objects" / "0" / "completed.ply").string());
  EXPECT_TRUE(raygrasp::computeMassProperties(model).closed);
  const auto sum = nlohmann::json::parse(slurp((d / "out" / "summary.json").string()));
  ASSERT_EQ(sum["objects"].size(), 1u);
  ASSERT_FALSE(sum["objects"][0]["grasps"].empty());
  for (const auto& g : sum["objects"][0]["grasps"]) EXPECT_EQ(g["completed"].size(), g["contacts"].size());
  fs::remove_all(d);
}

TEST(ScanCli, BadInputExitsTwoWithoutOutput) {
  const fs::path d = tempDir("bad");
  const auto missing = runCli({"scan", (d / "missing.pcd").string(), "--out", (d / "o").string()});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("missing.pcd"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(d / "o" / "summary.json"));
  const auto png = runCli({"scan", (d / "depth.png").string(), "--out", (d / "o").string()});
  EXPECT_EQ(png.exit_code, 2);
  const auto cand = runCli({"scan", std::string(RAYGRASP_DATA_DIR) + "/scans/table_scene_mug_stereo_textured.pcd",
                            "--candidates", "0", "--out", (d / "o").string()});
  EXPECT_EQ(cand.exit_code, 2);
  EXPECT_NE(cand.err.find("candidates"), std::string::npos) << cand.err;
  for (const std::vector<std::string>& bad : {std::vector<std::string>{"--silhouette-tolerance", "0.2"},
                                              {"--silhouette-tolerance", "nan"},
                                              {"--max-fallback-candidates", "0"}}) {
    std::vector<std::string> args = {"scan",
                                     std::string(RAYGRASP_DATA_DIR) + "/scans/table_scene_mug_stereo_textured.pcd",
                                     "--out", (d / "o").string()};
    args.insert(args.end(), bad.begin(), bad.end());
    const auto r = runCli(args);
    EXPECT_EQ(r.exit_code, 2) << bad[0] << " " << bad[1];
    EXPECT_NE(r.err.find(bad[0]), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d / "o"));
  }
  const auto view = runCli({"synth", std::string(RAYGRASP_DATA_DIR) + "/objects/banana.obj", "--view", "10,95,0.5",
                            "--out", (d / "x.pcd").string()});
  EXPECT_EQ(view.exit_code, 2);
  EXPECT_FALSE(fs::exists(d / "x.pcd"));
  fs::remove_all(d);
}

// Point budget on load (issue 19): an unorganized cloud above --max-points is voxel-downsampled
// (summary.json says by how much), an organized one, or a file of more than 20x the budget, is
// refused before anything is written, naming --max-points.
// An organized scan stored unorganized (finite points only, shuffled) is put back on its pixel
// grid: it has a camera again (the completion's free-space evidence) and completes as the
// organized scan does; --keep-unorganized plans the cloud as it is.
TEST(ScanCli, OrganizedScanStoredUnorganizedGetsItsCameraBack) {
  const fs::path d = tempDir("flat");
  const std::string organized = (d / "can.pcd").string();
  ASSERT_TRUE(synthCan(organized));
  const raygrasp::PointCloud scan = raygrasp::loadPcd(organized);
  raygrasp::PointCloud flat;
  for (const auto& p : scan.points)
    if (p.allFinite()) flat.points.push_back(p);
  std::mt19937 rng(5);
  std::shuffle(flat.points.begin(), flat.points.end(), rng);
  flat.width = static_cast<int>(flat.points.size());
  flat.height = 1;
  const std::string unorganized = (d / "flat.pcd").string();
  raygrasp::writePcd(unorganized, flat);
  for (const bool keep : {false, true}) {
    SCOPED_TRACE(keep ? "--keep-unorganized" : "default");
    const fs::path out = d / (keep ? "kept" : "organized");
    std::vector<std::string> args = {"scan", unorganized, "--candidates", "50", "--no-picture", "--out", out.string()};
    if (keep) args.push_back("--keep-unorganized");
    const auto r = runCli(args, 300);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
    const auto sum = nlohmann::json::parse(slurp((out / "summary.json").string()));
    ASSERT_EQ(sum["objects"].size(), 1u);
    if (keep) {
      EXPECT_FALSE(sum.contains("organized_view"));
      EXPECT_FALSE(sum.contains("camera"));
    } else {
      ASSERT_TRUE(sum.contains("organized_view")) << sum.dump();
      EXPECT_TRUE(sum["organized_view"]["organized"].get<bool>());
      EXPECT_EQ(sum["organized_view"]["hidden_fraction"].get<double>(), 0.0);
      EXPECT_NEAR(sum["camera"]["fx"].get<double>(), 525.0, 0.5);
      EXPECT_NEAR(sum["camera"]["fy"].get<double>(), 525.0, 0.5);
      EXPECT_TRUE(sum["objects"][0]["completion"]["completed"].get<bool>());
    }
  }
  fs::remove_all(d);
}

// A scan moved into a robot's base frame, its VIEWPOINT left at the identity: organized, its camera
// comes back from its pixel grid; unorganized (a crop after the move), the scan says the sensor
// pose is wrong, and --sensor-pose gives it.
TEST(ScanCli, ScanMovedToABaseFrameWithoutItsViewpoint) {
  const fs::path d = tempDir("moved");
  const std::string organized = (d / "can.pcd").string();
  ASSERT_TRUE(synthCan(organized));
  Eigen::Isometry3d X_BS = Eigen::Isometry3d::Identity();
  X_BS.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-2.2, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  X_BS.translation() = Eigen::Vector3d(0.4, -0.1, 1.1);
  raygrasp::PointCloud moved = raygrasp::loadPcd(organized), flat;
  for (auto& p : moved.points)
    if (p.allFinite()) {
      p = (X_BS * p.cast<double>()).cast<float>();
      flat.points.push_back(p);
    }
  std::mt19937 rng(5);
  std::shuffle(flat.points.begin(), flat.points.end(), rng);
  flat.width = static_cast<int>(flat.points.size());
  flat.height = 1;
  const std::string moved_pcd = (d / "moved.pcd").string(), flat_pcd = (d / "flat.pcd").string();
  raygrasp::writePcd(moved_pcd, moved);
  raygrasp::writePcd(flat_pcd, flat);
  const Eigen::Quaterniond q(X_BS.linear());
  const std::string pose = (d / "pose.txt").string();
  {
    std::ofstream f(pose);
    f.precision(17);
    f << X_BS.translation().transpose() << " " << q.x() << " " << q.y() << " " << q.z() << " " << q.w() << "\n";
  }
  auto scan = [&](const std::string& pcd, const std::string& tag, std::vector<std::string> more) {
    std::vector<std::string> args = {"scan", pcd, "--candidates", "50", "--no-picture", "--out", (d / tag).string()};
    args.insert(args.end(), more.begin(), more.end());
    return runCli(args, 300);
  };
  // Organized: resected.
  auto r = scan(moved_pcd, "organized", {});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  auto sum = nlohmann::json::parse(slurp((d / "organized" / "summary.json").string()));
  EXPECT_EQ(sum["sensor_pose"]["source"], "resected");
  const auto& o = sum["sensor_pose"]["origin"];
  EXPECT_LT((Eigen::Vector3d(o[0].get<double>(), o[1].get<double>(), o[2].get<double>()) - X_BS.translation()).norm(),
            1e-3);
  EXPECT_EQ(sum["objects"].size(), 1u);
  // Unorganized: nothing stands on the table seen from the base frame's origin, and the reason
  // says why.
  r = scan(flat_pcd, "flat", {});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("--sensor-pose"), std::string::npos) << r.err;
  // With the sensor pose: the pixel grid, the camera and the can come back.
  r = scan(flat_pcd, "posed", {"--sensor-pose", pose});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  sum = nlohmann::json::parse(slurp((d / "posed" / "summary.json").string()));
  EXPECT_EQ(sum["sensor_pose"]["source"], "option");
  EXPECT_TRUE(sum["organized_view"]["organized"].get<bool>());
  EXPECT_NEAR(sum["camera"]["fx"].get<double>(), 525.0, 0.5);
  ASSERT_EQ(sum["objects"].size(), 1u);
  EXPECT_TRUE(sum["objects"][0]["completion"]["completed"].get<bool>());
  // A pose file that is no rigid transform: exit 2 naming it and the option, nothing written.
  const std::string bad = (d / "bad.txt").string();
  std::ofstream(bad) << "1 2 3 4 5\n";
  r = scan(flat_pcd, "bad", {"--sensor-pose", bad});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--sensor-pose"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "bad"));
  fs::remove_all(d);
}

// A scan in millimetres: refused with the hint, planned with --scan-scale 0.001 as the scan in
// metres is.
TEST(ScanCli, ScanInMillimetres) {
  const fs::path d = tempDir("mm");
  const std::string metres = (d / "can.pcd").string(), mm = (d / "can_mm.pcd").string();
  ASSERT_TRUE(synthCan(metres));
  raygrasp::PointCloud scan = raygrasp::loadPcd(metres);
  for (auto& p : scan.points) p *= 1000.0f;
  raygrasp::writePcd(mm, scan);
  auto r = runCli({"scan", mm, "--no-picture", "--out", (d / "refused").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(mm), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--scan-scale 0.001"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "refused"));
  std::vector<nlohmann::json> objects;
  for (const bool in_mm : {false, true}) {
    const fs::path out = d / (in_mm ? "mm" : "m");
    std::vector<std::string> args = {"scan",  in_mm ? mm : metres, "--candidates", "30", "--no-picture",
                                     "--out", out.string()};
    if (in_mm) args.insert(args.end(), {"--scan-scale", "0.001"});
    r = runCli(args, 300);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
    objects.push_back(nlohmann::json::parse(slurp((out / "summary.json").string()))["objects"]);
  }
  ASSERT_EQ(objects[0].size(), 1u);
  ASSERT_EQ(objects[1].size(), 1u);
  EXPECT_EQ(objects[1][0]["points"], objects[0][0]["points"]);
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(objects[1][0]["centroid"][k].get<double>(), objects[0][0]["centroid"][k].get<double>(), 1e-4);
  r = runCli({"scan", metres, "--scan-scale", "-1", "--out", (d / "neg").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--scan-scale"), std::string::npos) << r.err;
  fs::remove_all(d);
}

// A PLY point cloud of a scan (its finite points, as RealSense's viewer or Open3D save one) is
// scanned as the PCD is, also with Open3D's axes (+y up, looking along -z).
TEST(ScanCli, PlyPointCloudScansAsThePcd) {
  const fs::path d = tempDir("ply");
  const std::string pcd = (d / "can.pcd").string();
  ASSERT_TRUE(synthCan(pcd));
  const raygrasp::PointCloud scan = raygrasp::loadPcd(pcd);
  for (const bool flipped : {false, true}) {
    std::ostringstream ply;
    std::size_t n = 0;
    for (const auto& p : scan.points)
      if (p.allFinite()) {
        ply << p.x() << " " << (flipped ? -p.y() : p.y()) << " " << (flipped ? -p.z() : p.z()) << "\n";
        ++n;
      }
    const std::string file = (d / (flipped ? "flipped.ply" : "can.ply")).string();
    std::ofstream(file) << "ply\nformat ascii 1.0\nelement vertex " << n
                        << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
                        << ply.str();
    std::vector<nlohmann::json> objects;
    for (const std::string& input : {pcd, file}) {
      const fs::path out = d / ("out_" + fs::path(input).stem().string());
      const auto r = runCli({"scan", input, "--candidates", "30", "--no-picture", "--out", out.string()}, 300);
      ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << input << r.err;
      const auto sum = nlohmann::json::parse(slurp((out / "summary.json").string()));
      if (input == file) {
        EXPECT_TRUE(sum["organized_view"]["organized"].get<bool>()) << input;
      }
      objects.push_back(sum["objects"]);
    }
    ASSERT_EQ(objects[0].size(), 1u);
    ASSERT_EQ(objects[1].size(), 1u) << (flipped ? "flipped" : "as seen");
    EXPECT_EQ(objects[1][0]["points"], objects[0][0]["points"]);
    EXPECT_FALSE(objects[1][0]["grasps"].empty());
  }
  fs::remove_all(d);
}

TEST(ScanCli, PointBudgetDownsamplesUnorganizedCloudsAndRefusesTheRest) {
  const fs::path dir = tempDir("budget");
  const std::string organized = (dir / "can.pcd").string();
  const auto s = runCli({"synth", std::string(RAYGRASP_DATA_DIR) + "/objects/tomato_soup_can.obj", "--view",
                         "20,35,0.6", "--table", "--out", organized});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  // The scan's finite points, each three times with a seeded 1 mm jitter, as one unorganized cloud.
  const raygrasp::PointCloud scan = raygrasp::loadPcd(organized);
  raygrasp::PointCloud cloud;
  std::mt19937 rng(3);
  std::normal_distribution<float> jitter(0.0f, 0.001f);
  for (int copy = 0; copy < 3; ++copy)
    for (const auto& p : scan.points)
      if (p.allFinite()) cloud.points.emplace_back(p.x() + jitter(rng), p.y() + jitter(rng), p.z() + jitter(rng));
  cloud.width = static_cast<int>(cloud.points.size());
  cloud.height = 1;
  const std::string unorganized = (dir / "dense.pcd").string();
  raygrasp::writePcd(unorganized, cloud);
  const std::size_t budget = cloud.points.size() / 4;

  const fs::path out = dir / "out";
  auto r = runCli({"scan", unorganized, "--max-points", std::to_string(budget), "--candidates", "10", "--threads", "1",
                   "--out", out.string()},
                  600);
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  const nlohmann::json summary = nlohmann::json::parse(slurp((out / "summary.json").string()));
  ASSERT_TRUE(summary.contains("downsampled")) << summary.dump();
  const nlohmann::json& d = summary["downsampled"];
  EXPECT_EQ(d["points_in_file"], cloud.points.size());
  EXPECT_LE(d["points_kept"].get<std::size_t>(), budget);
  EXPECT_GT(d["points_kept"].get<std::size_t>(), budget / 4) << "the smallest cell that fits, not a far coarser one";
  EXPECT_NEAR(d["factor"].get<double>(), double(cloud.points.size()) / d["points_kept"].get<double>(), 1e-9);
  EXPECT_GT(d["voxel_m"].get<double>(), 0.0);
  EXPECT_GE(summary["objects"].size(), 1u) << "the can is still found on the downsampled cloud";

  for (const auto& [file, max_points] :
       {std::pair<std::string, std::size_t>{organized, 1000}, {unorganized, budget / 25}}) {
    SCOPED_TRACE(file);
    const fs::path refused = dir / "refused";
    r = runCli({"scan", file, "--max-points", std::to_string(max_points), "--out", refused.string()});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--max-points"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(refused));
  }
  fs::remove_all(dir);
}

// The scan default generator: hand first (approach) for 3+ fingers, the paper's contacts for two;
// an explicit choice is kept.
TEST(ScanFlow, DefaultGeneratorDependsOnTheFingers) {
  using raygrasp::Generator;
  EXPECT_EQ(raygrasp::scanGenerator(Generator::Default, 2), Generator::Antipodal);
  EXPECT_EQ(raygrasp::scanGenerator(Generator::Default, 3), Generator::Approach);
  EXPECT_EQ(raygrasp::scanGenerator(Generator::Default, 4), Generator::Approach);
  for (Generator g : {Generator::Contacts, Generator::Approach, Generator::Antipodal})
    for (int fingers : {2, 3, 4}) EXPECT_EQ(raygrasp::scanGenerator(g, fingers), g);
}

// The mug with the hands that grasp it on the real scan (issue 14's mug goal): distinct grasps
// with the scan's default generators once the planning shell lets the open hand reach around the
// completed back. Floors, not the goal of 5 each (three_finger gets none yet). The default flow
// adds rounds only while an object has no grasp, so dlr4, which gets grasps in its first 100
// candidates, is also held to the goal with 400 candidates in one round.
TEST(ScanCli, RealMugScanGivesGraspsWithTheJawDlr4AndFranka) {
  const std::string pcd = std::string(RAYGRASP_DATA_DIR) + "/scans/table_scene_mug_stereo_textured.pcd";
  for (const auto& [hand, floor, candidates] : std::vector<std::tuple<std::string, int, std::string>>{
           {"parallel_jaw", 3, "100"}, {"dlr4", 2, "100"}, {"dlr4", 5, "400"}, {"franka_hand", 1, "100"}}) {
    SCOPED_TRACE(candidates);
    const fs::path out = tempDir("mug_" + hand);
    const auto r = runCli({"scan", pcd, "--hand", hand, "--candidates", candidates, "--threads", "2", "--no-picture",
                           "--out", out.string()},
                          300);
    ASSERT_EQ(r.exit_code, 0) << hand << ": " << r.err;
    const auto s = nlohmann::json::parse(slurp((out / "summary.json").string()));
    ASSERT_EQ(s["objects"].size(), 1u) << hand;
    const auto& grasps = s["objects"][0]["grasps"];
    EXPECT_GE(static_cast<int>(grasps.size()), floor) << hand;
    // Distinct: no two grasps share both contact positions.
    for (std::size_t a = 0; a < grasps.size(); ++a)
      for (std::size_t b = a + 1; b < grasps.size(); ++b)
        EXPECT_NE(grasps[a]["contacts"].dump(), grasps[b]["contacts"].dump()) << hand << " grasps " << a << ", " << b;
    fs::remove_all(out);
  }
}

// `raygrasp plan` and `raygrasp experiment candidates` through the real binary.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hand/leaning_three_finger.hpp"
#include "pipelines/cli_runner.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/primitives.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using raygrasp::test::runCli;
using raygrasp::test::slurp;

namespace {

class PlanCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rg_plan_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string sphere() const {
    const std::string p = path("sphere.ply");
    if (!fs::exists(p)) raygrasp::writePly(p, raygrasp::makeIcosphereMesh(0.04, 3));
    return p;
  }
  fs::path dir_;
};

const std::string kMustard = std::string(RAYGRASP_DATA_DIR) + "/objects/mustard_bottle.obj";

json withoutTiming(json j) {
  j.erase("timing");
  return j;
}

}  // namespace

TEST_F(PlanCli, GraspsReEvaluateToTheSameQualityThroughRaygraspQuality) {
  const std::string out = path("grasps.json");
  const auto r = runCli({"plan", kMustard, "--no-collision", "--candidates", "30", "--threads", "2", "--out", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());  // JSON went to the file
  const json j = json::parse(slurp(out));
  ASSERT_TRUE(j["grasps"].is_array());
  ASSERT_FALSE(j["grasps"].empty());
  EXPECT_EQ(j["measure"], "q1");
  const json& st = j["stats"];
  int rejected = 0;
  for (const auto& [k, v] : st["rejected"].items()) rejected += v.get<int>();
  EXPECT_EQ(rejected + st["accepted"].get<int>(), 30);
  double prev = 1e300;
  int checked = 0;
  for (const json& g : j["grasps"]) {
    const double q = g["quality"]["value"].get<double>();
    EXPECT_LE(q, prev);
    prev = q;
    EXPECT_EQ(g["robustness"].size(), g["contacts"].size());
    EXPECT_EQ(g["X_WH"].size(), 4u);
    if (checked++ >= 3) continue;
    const std::string gf = path("g" + std::to_string(checked) + ".json");
    std::ofstream(gf) << g.dump();
    const auto qr = runCli({"quality", gf});
    ASSERT_EQ(qr.exit_code, 0) << qr.err;
    const json qj = json::parse(qr.out);
    EXPECT_NEAR(qj["q1"]["value"].get<double>(), q, 1e-9 * q) << gf;
  }
}

TEST_F(PlanCli, OutputIsIdenticalForAnyThreadCountApartFromTiming) {
  const std::string m = sphere();
  const auto a = runCli({"plan", m, "--no-collision", "--support", "none", "--candidates", "20", "--threads", "1"});
  const auto b = runCli({"plan", m, "--no-collision", "--support", "none", "--candidates", "20", "--threads", "2"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(withoutTiming(json::parse(a.out)), withoutTiming(json::parse(b.out)));
  const auto c = runCli({"plan", m, "--no-collision", "--support", "none", "--candidates", "20", "--seed", "7"});
  EXPECT_NE(withoutTiming(json::parse(a.out)), withoutTiming(json::parse(c.out)));
}

TEST_F(PlanCli, FullFilterChainOnABundledMeshReportsEveryCandidate) {
  const std::string out = path("b.json");
  const auto r =
      runCli({"plan", std::string(RAYGRASP_DATA_DIR) + "/objects/banana.obj", "--candidates", "20", "--out", out});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  const json j = json::parse(slurp(out));
  int total = j["stats"]["accepted"].get<int>();
  for (const auto& [k, v] : j["stats"]["rejected"].items()) total += v.get<int>();
  EXPECT_EQ(total, 20);
  if (r.exit_code == 1) {
    EXPECT_TRUE(j["grasps"].empty());
    EXPECT_NE(r.err.find("no grasp found"), std::string::npos);
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1);
  }
  EXPECT_EQ(j["support"]["mode"], "auto");
}

TEST_F(PlanCli, GeneratorIsReportedAndEveryStageCounted) {
  for (const auto& [hand, generator] : std::vector<std::pair<std::string, std::string>>{
           {"dlr4", "approach"}, {"parallel_jaw", "antipodal"}, {"three_finger", "contacts"}}) {
    SCOPED_TRACE(hand);
    const std::string out = path(hand + ".json");
    std::vector<std::string> args{"plan", kMustard, "--hand", hand, "--candidates", "30", "--out", out};
    if (generator == "contacts") {
      args.push_back("--generator");
      args.push_back("contacts");
    }
    const auto r = runCli(args);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
    const json j = json::parse(slurp(out));
    EXPECT_EQ(j["generator"], generator);
    int total = j["stats"]["accepted"].get<int>();
    for (const auto& [k, v] : j["stats"]["rejected"].items()) total += v.get<int>();
    EXPECT_EQ(total, 30);
    for (const char* k : {"approach", "friction_cone", "palm_collision", "few_contacts", "reach", "spread"})
      EXPECT_TRUE(j["stats"]["rejected"].contains(k)) << k;
    for (const auto& g : j["grasps"]) {
      EXPECT_EQ(g["fingers"].size(), g["contacts"].size());
      EXPECT_EQ(g.contains("preshape"), generator != "contacts");
    }
  }
}

// A power grasp's contacts on finger links and the palm are named in the grasp JSON: `fingers`
// holds -1 for the palm and each such contact its `link` (a 40 mm upright cylinder, wider than
// the pads of a three-finger hand with inward-leaning open fingertips close round:
// leaning_three_finger.hpp).
TEST_F(PlanCli, PowerGraspContactsNameTheirLinks) {
  const std::string can = path("can.ply");
  raygrasp::writePly(can, raygrasp::makeCylinderMesh(0.02, 0.12, 48));
  const std::string out = path("can.json");
  const auto r = runCli({"plan", can, "--hand", raygrasp::test::writeLeaningThreeFinger(path("hand")), "--candidates",
                         "100", "--max-grasps", "0", "--out", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(slurp(out));
  int linked = 0;
  for (const auto& g : j["grasps"])
    for (std::size_t i = 0; i < g["contacts"].size(); ++i) {
      const int finger = g["fingers"][i].get<int>();
      EXPECT_GE(finger, -1);
      if (finger == -1) {
        EXPECT_TRUE(g["contacts"][i].contains("link"));
      }
      if (g["contacts"][i].contains("link")) {
        EXPECT_FALSE(g["contacts"][i]["link"].get<std::string>().empty());
        ++linked;
      }
    }
  EXPECT_GT(linked, 0);
}

TEST_F(PlanCli, BadInputExitsTwoWithOneLine) {
  const std::string m = sphere();
  for (const std::vector<std::string>& args : {std::vector<std::string>{"plan", path("missing.obj")},
                                               {"plan", m, "--measure", "q9"},
                                               {"plan", m, "--support", "1 2"},
                                               {"plan", m, "--candidates", "0"},
                                               {"plan", m, "--hand", "octopus"},
                                               {"plan", m, "--generator", "grid"},
                                               {"plan", m, "--preshape", "fist"},
                                               {"experiment", "candidates", m, "--trials", "0", "--out", path("e")}}) {
    const auto r = runCli(args);
    EXPECT_EQ(r.exit_code, 2) << args[1] << " " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  std::ofstream(path("empty.obj")).close();
  const auto r = runCli({"plan", path("empty.obj"), "--out", path("o.json")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("empty.obj"), std::string::npos);
  EXPECT_FALSE(fs::exists(path("o.json")));
}

// A mesh in millimetres (a CAD export): refused with one line naming the file and the hint,
// nothing written; with --mesh-scale 0.001 planned in metres.
TEST_F(PlanCli, MeshInMillimetresIsRefusedWithTheHintAndPlannedWithMeshScale) {
  raygrasp::TriangleMesh mm = raygrasp::makeIcosphereMesh(0.04, 3);
  for (Eigen::Vector3d& v : mm.vertices) v *= 1000.0;
  const std::string mm_path = path("sphere_mm.ply");
  raygrasp::writePly(mm_path, mm);
  auto r = runCli({"plan", mm_path, "--out", path("refused.json")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(mm_path), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--mesh-scale 0.001"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("refused.json")));

  // The file's float coordinates times 0.001 are not bit for bit the sphere's in metres, so the
  // candidates differ: the grasps must lie on the 40 mm sphere, in metres.
  r = runCli({"plan", mm_path, "--mesh-scale", "0.001", "--no-collision", "--support", "none", "--candidates", "20"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json j = json::parse(r.out);
  ASSERT_FALSE(j["grasps"].empty());
  for (const json& g : j["grasps"]) {
    EXPECT_GT(g["quality"]["value"].get<double>(), 0.0);
    for (const json& c : g["contacts"]) {
      const Eigen::Vector3d p(c["position"][0].get<double>(), c["position"][1].get<double>(),
                              c["position"][2].get<double>());
      EXPECT_NEAR(p.norm(), 0.04, 0.001) << p.transpose();
    }
  }

  for (const char* bad : {"0", "-1", "nan"}) {
    r = runCli({"plan", sphere(), "--mesh-scale", bad});
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_NE(r.err.find("--mesh-scale"), std::string::npos) << r.err;
  }
}

TEST_F(PlanCli, HelpDescribesTheOptions) {
  const auto r = runCli({"plan", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* opt : {"--candidates", "--seed", "--threads", "--measure", "--support", "--friction", "--render",
                          "--generator", "--preshape", "--mesh-scale"})
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
}

TEST_F(PlanCli, RenderWritesAPng) {
  // The contacts generator: the 80 mm ball is wider than any opening of the three-finger hand's
  // preshapes, so the hand-first generator finds no grasp on it.
  const auto r = runCli({"plan", sphere(), "--hand", "three_finger", "--generator", "contacts", "--no-collision",
                         "--candidates", "10", "--out", path("g.json"), "--render", path("g.png")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string png = slurp(path("g.png"));
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST_F(PlanCli, ScenePlyHoldsTheObjectHandsContactsAndConesAndReloads) {
  const std::string mesh = sphere();
  const auto r = runCli({"plan", mesh, "--hand", "parallel_jaw", "--candidates", "30", "--out", path("g.json"),
                         "--scene-ply", path("scene.ply")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const raygrasp::TriangleMesh object = raygrasp::loadMesh(mesh);
  const raygrasp::TriangleMesh scene = raygrasp::loadMesh(path("scene.ply"));  // a real PLY reader (Assimp)
  // Object plus, per drawn grasp, a hand, 2 contact spheres and 2 cones: strictly more than the object.
  EXPECT_GT(scene.triangles.size(), object.triangles.size() + 2 * 24u);
  // The object is in the scene unchanged: every object vertex is a scene vertex.
  std::size_t found = 0;
  for (const auto& v : object.vertices)
    for (const auto& w : scene.vertices)
      if ((v - w).norm() < 1e-6) {
        ++found;
        break;
      }
  EXPECT_EQ(found, object.vertices.size());
}

TEST_F(PlanCli, UnwritableScenePlyFailsBeforeTheGraspFileIsWritten) {
  const auto r = runCli({"plan", sphere(), "--hand", "parallel_jaw", "--candidates", "10", "--out", path("g.json"),
                         "--scene-ply", path("no/such/dir/scene.ply")});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("scene.ply"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("g.json")));
}

TEST_F(PlanCli, CandidatesExperimentWritesCsvAndPlot) {
  const std::string dir = path("exp");
  const auto r = runCli({"experiment", "candidates", sphere(), "--hand", "three_finger", "--no-collision", "--support",
                         "none", "--trials", "3", "--max-candidates", "20", "--step", "10", "--out", dir});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream csv(slurp(dir + "/candidates.csv"));
  std::string line;
  std::getline(csv, line);
  // The generator asked for (approach, the default for three fingers) and the paper's contacts
  // generator side by side.
  EXPECT_EQ(line,
            "n,best,worst,mean,worst_over_best,contacts_best,contacts_worst,contacts_mean,contacts_worst_over_best");
  int rows = 0;
  double prev_best = 0.0;
  while (std::getline(csv, line)) {
    double n, best, worst, mean, ratio;
    char c;
    std::istringstream ls(line);
    ls >> n >> c >> best >> c >> worst >> c >> mean >> c >> ratio;
    EXPECT_EQ(n, 10.0 * (rows + 1));
    EXPECT_GE(best, worst);
    EXPECT_GE(mean, worst);
    EXPECT_LE(mean, best);
    EXPECT_GE(best, prev_best);  // more candidates never make the best of a trial worse
    prev_best = best;
    ++rows;
  }
  EXPECT_EQ(rows, 2);
  EXPECT_TRUE(fs::exists(dir + "/candidates.png"));
}

// `raygrasp quality` end to end: exit codes, stderr lines, JSON and JSON Lines output.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace {

struct CliRun {
  int code = -1;
  std::string out, err;
};

// This process's scratch folder, removed when its tests end.
const std::string& scratchDir() {
  static const std::string dir = [] {
    const std::string d = ::testing::TempDir() + "/rg_quality_" + std::to_string(getpid());
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

class RemoveScratch : public ::testing::Environment {
 public:
  void TearDown() override { std::filesystem::remove_all(scratchDir()); }
};
::testing::Environment* const kRemoveScratch = ::testing::AddGlobalTestEnvironment(new RemoveScratch);

std::string tmpPath(const std::string& name) { return scratchDir() + "/" + name; }

CliRun run(const std::string& args) {
  const std::string err_path = tmpPath("stderr.txt");
  const std::string cmd = std::string(RAYGRASP_BIN) + " " + args + " 2>" + err_path;
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream e(err_path);
  r.err.assign(std::istreambuf_iterator<char>(e), {});
  return r;
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = tmpPath(name);
  std::ofstream(path) << text;
  return path;
}

const char* kCube =
    R"({"friction": 0.5, "torque_scale": 25.0, "contacts": [
  {"position": [0.04, 0, 0], "normal": [1, 0, 0]}, {"position": [-0.04, 0, 0], "normal": [-1, 0, 0]},
  {"position": [0, 0.04, 0], "normal": [0, 1, 0]}, {"position": [0, -0.04, 0], "normal": [0, -1, 0]},
  {"position": [0, 0, 0.04], "normal": [0, 0, 1]}, {"position": [0, 0, -0.04], "normal": [0, 0, -1]}]})";

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST(QualityCli, CubeGraspQ1IsHandDerivedValue) {
  const CliRun r = run("quality " + write("cube.json", kCube) + " --measure q1 --mass 0.3");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["q1"]["value"].get<double>(), 0.5 * std::sqrt(2.0 / 3.0), 1e-4);
  EXPECT_LE(j["q1"]["lower"].get<double>(), j["q1"]["upper"].get<double>());
  EXPECT_TRUE(j["q1"]["force_closure"].get<bool>());
  EXPECT_FALSE(j.contains("q2"));
  EXPECT_NEAR(j["gravity"]["q1"]["required_normal_force_N"].get<double>(), 0.3 * 9.81, 1e-3);
}

TEST(QualityCli, JsonLinesGiveOneResultPerLineAndExit1WhenNoneIsForceClosure) {
  const std::string two =
      R"({"friction": 0.5, "contacts": [{"position": [1,0,0], "normal": [1,0,0]}, {"position": [-1,0,0], "normal": [-1,0,0]}]})";
  const CliRun r = run("quality " + write("two.jsonl", two + "\n\n" + two + "\n"));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(lines(r.out), 2);
  std::string cube_line = nlohmann::json::parse(kCube).dump();
  const CliRun r2 = run("quality " + write("mix.jsonl", two + "\n" + cube_line + "\n") + " --measure q2");
  EXPECT_EQ(r2.code, 0) << r2.err;
  EXPECT_EQ(lines(r2.out), 2);
}

TEST(QualityCli, BothHullsGiveOverlappingIntervalsContainingTheHandDerivedValue) {
  // Pure torque along a cube diagonal binds: Q1 = mu sqrt(2/3) (see quality_test).
  const double exact = 0.5 * std::sqrt(2.0 / 3.0);
  const std::string f = write("cube_hull.json", kCube);
  for (const char* hull : {"incremental", "qhull", "QHULL"}) {
    const CliRun r = run("quality " + f + " --measure q1 --hull " + hull);
    ASSERT_EQ(r.code, 0) << hull << ": " << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_LE(j["q1"]["lower"].get<double>(), exact * (1 + 1e-12)) << hull;
    EXPECT_GE(j["q1"]["upper"].get<double>(), exact * (1 - 1e-12)) << hull;
  }
  const CliRun bad = run("quality " + f + " --hull cgal");
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(lines(bad.err), 1) << bad.err;
}

void expectBadInput(const std::string& args, const std::string& needle) {
  const CliRun r = run(args);
  EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
}

TEST(QualityCli, BadInputExits2WithOneLine) {
  expectBadInput("quality " + tmpPath("missing.json"), "missing.json");
  expectBadInput("quality " + write("malformed.json", "{\"friction\": 0.5, \"contacts\": ["), "malformed JSON");
  expectBadInput(
      "quality " +
          write(
              "nan.json",
              R"({"friction": 0.5, "contacts": [{"position": [NaN,0,0], "normal": [1,0,0]}, {"position": [0,0,0], "normal": [1,0,0]}]})"),
      "nan.json");
  expectBadInput(
      "quality " +
          write(
              "zero.json",
              R"({"friction": 0.5, "contacts": [{"position": [1,0,0], "normal": [0,0,0]}, {"position": [0,0,0], "normal": [1,0,0]}]})"),
      "normal");
  expectBadInput(
      "quality " +
          write(
              "mu.json",
              R"({"friction": 0, "contacts": [{"position": [1,0,0], "normal": [1,0,0]}, {"position": [0,0,0], "normal": [1,0,0]}]})"),
      "friction");
  expectBadInput(
      "quality " + write("one.json", R"({"friction": 0.5, "contacts": [{"position": [1,0,0], "normal": [1,0,0]}]})"),
      "contacts");
  expectBadInput("quality " + write("type.json", R"({"friction": "high", "contacts": []})"), "friction");
  const std::string good = nlohmann::json::parse(kCube).dump();
  expectBadInput("quality " + write("line3.jsonl", good + "\n" + good + "\n{\"friction\": -1}\n"), "line3.jsonl:3");
  expectBadInput("quality " + write("cube2.json", kCube) + " --tolerance 0", "tolerance");
  expectBadInput("quality " + write("cube3.json", kCube) + " --measure q7", "measure");
  expectBadInput("quality " + write("cube4.json", kCube) + " --mass 1 --gravity 1,2", "gravity");
}

TEST(QualityCli, JsonLinesInFlightKeepInputOrderAndStopAtTheBadLine) {
  // 150 grasps (more than one batch): the same bytes with 1 and 3 threads; a bad line 140 ends
  // the output after the 139 lines before it, with the same one-line error.
  std::mt19937 rng(151);
  std::normal_distribution<double> gauss;
  std::string text;
  for (int s = 0; s < 150; ++s) {
    nlohmann::json g = {{"friction", 0.5}, {"torque_scale", 20.0}, {"contacts", nlohmann::json::array()}};
    for (int i = 0; i < 3 + s % 2; ++i) {
      double d[3] = {gauss(rng), gauss(rng), gauss(rng)};
      const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      g["contacts"].push_back({{"position", {0.05 * d[0] / n, 0.05 * d[1] / n, 0.05 * d[2] / n}},
                               {"normal", {d[0] / n, d[1] / n, d[2] / n}}});
    }
    text += g.dump() + "\n";
  }
  const std::string f = write("many.jsonl", text);
  const CliRun one = run("quality " + f + " --measure q1 --tolerance 1e-3 --threads 1");
  const CliRun three = run("quality " + f + " --measure q1 --tolerance 1e-3 --threads 3");
  EXPECT_EQ(one.code, 0) << one.err;
  EXPECT_EQ(lines(one.out), 150);
  EXPECT_EQ(one.out, three.out);
  std::string bad = text;
  size_t at = 0;
  for (int k = 0; k < 139; ++k) at = bad.find('\n', at) + 1;
  bad.insert(at, "{\"friction\": -1}\n");
  const std::string fb = write("bad_at_140.jsonl", bad);
  const CliRun b1 = run("quality " + fb + " --measure q1 --tolerance 1e-3 --threads 1");
  const CliRun b3 = run("quality " + fb + " --measure q1 --tolerance 1e-3 --threads 3");
  EXPECT_EQ(b1.code, 2);
  EXPECT_EQ(lines(b1.out), 139);
  EXPECT_EQ(b1.out, one.out.substr(0, b1.out.size()));
  EXPECT_EQ(b1.out, b3.out);
  EXPECT_EQ(b1.err, b3.err);
  EXPECT_NE(b1.err.find("bad_at_140.jsonl:140"), std::string::npos) << b1.err;
}

TEST(QualityCli, SoftContactsFromTheFileOrTheCommandLine) {
  // Two opposed soft contacts on a sphere of radius 5 cm (quality_test's hand-derived case):
  // torsion-limited, Q1 = lambda gamma = 20 * 0.002.
  const std::string pair =
      R"({"friction": 0.5, "torque_scale": 20, "contacts": [{"position": [0.05,0,0], "normal": [1,0,0]}, {"position": [-0.05,0,0], "normal": [-1,0,0]}]})";
  const std::string f = write("pair.json", pair);
  const CliRun point = run("quality " + f + " --measure q1");
  EXPECT_EQ(point.code, 1);  // two point contacts: never force-closure
  const CliRun soft = run("quality " + f + " --measure q1 --contact-model soft --torsional-friction 0.002");
  ASSERT_EQ(soft.code, 0) << soft.err;
  const auto j = nlohmann::json::parse(soft.out);
  EXPECT_EQ(j["contact_model"], "soft");
  EXPECT_LE(j["q1"]["lower"].get<double>(), 0.04);
  EXPECT_GE(j["q1"]["upper"].get<double>(), 0.04 * (1 - 1e-12));
  nlohmann::json in_file = nlohmann::json::parse(pair);
  in_file["contact_model"] = "soft";
  in_file["torsional_friction"] = 0.002;
  const CliRun from_file = run("quality " + write("pair_soft.json", in_file.dump()) + " --measure q1");
  EXPECT_EQ(from_file.out, soft.out);
  const CliRun back =
      run("quality " + write("pair_soft2.json", in_file.dump()) + " --measure q1 --contact-model point");
  EXPECT_EQ(back.code, 1);
  EXPECT_EQ(back.out, point.out);
}

}  // namespace

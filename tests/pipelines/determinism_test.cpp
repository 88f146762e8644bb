// Determinism (issue 7): the same inputs and seed give the same bytes for any --threads, timing
// fields aside. plan_cli_test covers `plan` without collision on a sphere and run_cli_test covers
// shards and resumes; here: `plan` with the full filter chain (reach, collision, support) on a
// bundled mesh, the whole `scan` flow (every file it writes), and `run` item files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "pipelines/cli_runner.hpp"

using namespace raygrasp::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path tempDir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("rg_determinism_" + std::to_string(::getpid()) + "_" + tag);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Wall-clock fields: "timing" objects (with the thread count recorded beside them) and
// "*wall_s" values (the scan flow's per-object planner_wall_s).
json withoutTiming(json j) {
  if (j.is_object()) {
    j.erase("timing");
    for (auto it = j.begin(); it != j.end();) {
      const std::string& k = it.key();
      if (k.size() >= 6 && k.compare(k.size() - 6, 6, "wall_s") == 0)
        it = j.erase(it);
      else
        ++it;
    }
    for (auto& [k, v] : j.items()) v = withoutTiming(v);
  } else if (j.is_array()) {
    for (auto& v : j) v = withoutTiming(v);
  }
  return j;
}

// Every file of a folder, by relative path: JSON files serialised without timing, CSV files
// without their time_s column, everything else (PLY, PNG, PCD) as raw bytes.
std::map<std::string, std::string> folderContents(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).string();
    std::string bytes = slurp(e.path().string());
    if (e.path().extension() == ".json") {
      bytes = withoutTiming(json::parse(bytes)).dump(1);
    } else if (e.path().extension() == ".csv") {
      std::string kept, line;
      std::istringstream in(bytes);
      int time_col = -1;
      while (std::getline(in, line)) {
        std::vector<std::string> cells;
        std::string cell;
        std::istringstream ls(line);
        while (std::getline(ls, cell, ',')) cells.push_back(cell);
        if (time_col < 0)
          for (size_t i = 0; i < cells.size(); ++i)
            if (cells[i] == "time_s") time_col = static_cast<int>(i);
        for (size_t i = 0; i < cells.size(); ++i)
          if (static_cast<int>(i) != time_col) kept += cells[i] + ",";
        kept += "\n";
      }
      bytes = kept;
    }
    files[rel] = bytes;
  }
  return files;
}

void expectSameFolders(const fs::path& a, const fs::path& b) {
  const auto fa = folderContents(a), fb = folderContents(b);
  ASSERT_FALSE(fa.empty());
  std::vector<std::string> na, nb;
  for (const auto& [k, v] : fa) na.push_back(k);
  for (const auto& [k, v] : fb) nb.push_back(k);
  ASSERT_EQ(na, nb) << "both runs write the same files";
  for (const auto& [name, bytes] : fa)
    EXPECT_TRUE(bytes == fb.at(name)) << name << " differs between " << a << " and " << b;
}

// The one-line stderr summary ends with the wall time: "(123.4 ms)".
std::string withoutMs(const std::string& err) {
  return std::regex_replace(err, std::regex(R"(\([0-9.]+ ms\))"), "(ms)");
}

const std::string kData = RAYGRASP_DATA_DIR;

}  // namespace

TEST(Determinism, PlanWithTheFullFilterChainIsIdenticalForAnyThreadCount) {
  const fs::path d = tempDir("plan");
  std::map<std::string, CliRun> runs;
  for (const char* t : {"1", "2", "3"}) {
    const std::string out = (d / (std::string("t") + t + ".json")).string();
    runs[t] = runCli({"plan", kData + "/objects/banana.obj", "--hand", "parallel_jaw", "--candidates", "12", "--seed",
                      "5", "--threads", t, "--out", out});
    ASSERT_TRUE(runs[t].exit_code == 0 || runs[t].exit_code == 1) << runs[t].err;
  }
  const json ref = json::parse(slurp((d / "t1.json").string()));
  // The full chain ran on every candidate (otherwise the comparison proves little).
  int total = ref["stats"]["accepted"].get<int>();
  for (const auto& [k, v] : ref["stats"]["rejected"].items()) total += v.get<int>();
  EXPECT_EQ(total, 12);
  EXPECT_EQ(ref["support"]["mode"], "auto");
  EXPECT_NE(ref.dump().find("timing"), std::string::npos) << "the timing field this test strips exists";
  for (const char* t : {"2", "3"}) {
    EXPECT_EQ(runs[t].exit_code, runs["1"].exit_code) << "--threads " << t;
    EXPECT_EQ(withoutMs(runs[t].err), withoutMs(runs["1"].err)) << "--threads " << t;
    EXPECT_EQ(withoutTiming(json::parse(slurp((d / (std::string("t") + t + ".json")).string()))).dump(1),
              withoutTiming(ref).dump(1))
        << "--threads " << t;
  }
  fs::remove_all(d);
}

TEST(Determinism, ScanFlowWritesTheSameFilesForAnyThreadCount) {
  const fs::path d = tempDir("scan");
  const std::string pcd = (d / "can.pcd").string();
  const auto s = runCli({"synth", kData + "/objects/tomato_soup_can.obj", "--view", "20,35,0.6", "--noise", "0.002",
                         "--table", "--seed", "4", "--out", pcd});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  CliRun r[2];
  for (int i = 0; i < 2; ++i) {
    r[i] = runCli({"scan", pcd, "--hand", "parallel_jaw", "--candidates", "10", "--threads", i ? "2" : "1", "--out",
                   (d / ("t" + std::to_string(i + 1))).string()},
                  600);
    ASSERT_TRUE(r[i].exit_code == 0 || r[i].exit_code == 1) << r[i].err;
  }
  EXPECT_EQ(r[0].exit_code, r[1].exit_code);
  ASSERT_TRUE(fs::exists(d / "t1" / "summary.json"));
  EXPECT_FALSE(json::parse(slurp((d / "t1" / "summary.json").string()))["objects"].empty()) << "the can was found";
  expectSameFolders(d / "t1", d / "t2");
  fs::remove_all(d);
}

TEST(Determinism, RunItemFilesDoNotDependOnThreads) {
  const fs::path d = tempDir("run");
  const std::string manifest = (d / "m.yaml").string();
  std::ofstream(manifest) << "hand: parallel_jaw\ncandidates: 8\nseed: 3\nitems:\n"
                          << "  - {id: banana, mesh: " << kData << "/objects/banana.obj}\n"
                          << "  - {id: can, mesh: " << kData << "/objects/tomato_soup_can.obj, measure: q2}\n";
  for (const char* t : {"1", "2"}) {
    const auto r = runCli({"run", manifest, "--out", (d / (std::string("o") + t)).string(), "--threads", t}, 600);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  }
  expectSameFolders(d / "o1", d / "o2");
  fs::remove_all(d);
}

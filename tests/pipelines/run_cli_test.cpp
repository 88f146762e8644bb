// `raygrasp run` end to end on the real binary: item files and summary, failed items, resume
// after deleting a result and after kill -9, shards sharing one folder, strict manifests, and
// the GNU parallel example script of the README.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "pipelines/cli_runner.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "sanitizer_build.hpp"
#include "raygrasp/pipelines/dataset_run.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using raygrasp::test::CliRun;
using raygrasp::test::runCli;

namespace {

const std::string kData = RAYGRASP_DATA_DIR;

fs::path scratch() {
  static const fs::path p = fs::temp_directory_path() / ("rg_run_cli_" + std::to_string(::getpid()));
  return p;
}

/// A manifest of 8 items: 6 small mesh plans (different seeds and overrides), a missing file
/// and a broken mesh. Written next to a broken.obj in `dir`; paths relative to the manifest.
std::string writeManifest(const fs::path& dir) {
  fs::create_directories(dir);
  raygrasp::writeFileAtomic((dir / "broken.obj").string(), "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
  const std::string rel = fs::relative(kData, dir).string();
  std::ostringstream m;
  m << "hand: dlr4\ncandidates: 6\nseed: 3\nitems:\n"
    << "  - {id: banana, mesh: " << rel << "/objects/banana.obj}\n"
    << "  - {id: can, mesh: " << rel << "/objects/tomato_soup_can.obj, friction: 0.8}\n"
    << "  - {id: missing, mesh: no_such_mesh.obj}\n"
    << "  - {id: box, mesh: " << rel << "/objects/cracker_box.obj, measure: q2}\n"
    << "  - {id: bottle, mesh: " << rel << "/objects/mustard_bottle.obj}\n"
    << "  - {id: broken, mesh: broken.obj}\n"
    << "  - {id: banana.s2, mesh: " << rel << "/objects/banana.obj, seed: 2}\n"
    << "  - {id: can.s2, mesh: " << rel << "/objects/tomato_soup_can.obj, seed: 2, candidates: 4}\n";
  const std::string path = (dir / "manifest.yaml").string();
  raygrasp::writeFileAtomic(path, m.str());
  return path;
}

const std::vector<std::string> kIds = {"banana", "can", "missing", "box", "bottle", "broken", "banana.s2", "can.s2"};

json readJson(const fs::path& p) { return json::parse(raygrasp::readFile(p.string())); }

/// id -> item JSON without timing, for every item file in DIR/items.
std::map<std::string, json> strippedItems(const fs::path& out) {
  std::map<std::string, json> m;
  for (const auto& e : fs::directory_iterator(out / "items"))
    if (e.path().extension() == ".json") m[e.path().stem().string()] = raygrasp::withoutTiming(readJson(e.path()));
  return m;
}

/// summary.csv rows without the time_s column (column 14 of 15, 0-based 13).
std::vector<std::string> summaryWithoutTime(const fs::path& out) {
  std::istringstream in(raygrasp::readFile((out / "summary.csv").string()));
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);) {
    // The reason (last column) may be quoted and contain commas: cut the first 13 fields only.
    std::string head, rest = line;
    for (int i = 0; i < 13; ++i) {
      const auto c = rest.find(',');
      head += rest.substr(0, c + 1);
      rest = rest.substr(c + 1);
    }
    rows.push_back(head + rest.substr(rest.find(',') + 1));
  }
  return rows;
}

bool hasTempLeftovers(const fs::path& out) {
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    const std::string n = e.path().filename().string();
    if (n.find(".tmp") != std::string::npos) return true;
  }
  return false;
}

// ctest runs every test in its own process: the uninterrupted reference run is made lazily, only
// by the tests that compare against it.
class RunCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(scratch());
    manifest_ = writeManifest(scratch() / "data");
    ref_ = scratch() / "ref";
  }
  static void TearDownTestSuite() { fs::remove_all(scratch()); }
  static const CliRun& reference() {
    static const CliRun run = runCli({"run", manifest_, "--out", ref_.string(), "--threads", "1"});
    return run;
  }

  static std::string manifest_;
  static fs::path ref_;
};
std::string RunCli::manifest_;
fs::path RunCli::ref_;

}  // namespace

TEST_F(RunCli, WritesOneFileperItemAndASummaryAndReportsFailures) {
  const CliRun& ref_run_ = reference();
  ASSERT_FALSE(ref_run_.timed_out);
  EXPECT_EQ(ref_run_.exit_code, 4) << "two items fail: exit 4\n" << ref_run_.err;
  const json out = json::parse(ref_run_.out);
  EXPECT_EQ(out["items"], 8);
  EXPECT_EQ(out["run"], 8);
  EXPECT_EQ(out["failed"], 2);
  EXPECT_EQ(out["failed_ids"], json({"missing", "broken"}));
  EXPECT_NE(ref_run_.err.find("'missing' failed"), std::string::npos) << ref_run_.err;
  for (const auto& id : kIds) {
    const json j = readJson(ref_ / "items" / (id + ".json"));
    EXPECT_EQ(j["id"], id);
    EXPECT_EQ(j["kind"], "mesh");
    if (id == "missing" || id == "broken") {
      EXPECT_EQ(j["status"], "failed");
      EXPECT_NE(j["reason"].get<std::string>().find(id == "missing" ? "no_such_mesh.obj" : "broken.obj"),
                std::string::npos)
          << j["reason"];
    } else {
      EXPECT_TRUE(j["status"] == "ok" || j["status"] == "no_grasp") << j["status"];
      // The figures come from the planner's own stats, and every candidate ends in one bucket.
      long long sum = j["accepted"].get<long long>();
      for (const auto& [k, v] : j["rejections"].items()) sum += v.get<long long>();
      EXPECT_EQ(sum, j["candidates"].get<long long>()) << id;
      EXPECT_EQ(j["result"]["stats"]["candidates"], j["candidates"]);
      EXPECT_EQ(j["settings"]["candidates"], id == "can.s2" ? 4 : 6);
      EXPECT_EQ(j["status"] == "ok", !j["best_quality"].is_null());
    }
  }
  EXPECT_EQ(readJson(ref_ / "items" / "box.json")["settings"]["measure"], "q2");
  EXPECT_EQ(readJson(ref_ / "items" / "can.json")["result"]["friction"], 0.8);
  EXPECT_EQ(readJson(ref_ / "items" / "banana.s2.json")["result"]["seed"], 2);
  const auto rows = summaryWithoutTime(ref_);
  ASSERT_EQ(rows.size(), 9u) << "header + one row per item";
  EXPECT_EQ(rows[0].rfind("id,kind,status,best_quality,candidates,accepted,generation_failed", 0), 0u) << rows[0];
  for (size_t i = 0; i < kIds.size(); ++i) EXPECT_EQ(rows[i + 1].rfind(kIds[i] + ",mesh,", 0), 0u) << rows[i + 1];
  EXPECT_FALSE(hasTempLeftovers(ref_));
}

TEST_F(RunCli, ResumeRerunsOnlyMissingItemsAndGivesTheSameResults) {
  ASSERT_EQ(reference().exit_code, 4);
  const fs::path out = scratch() / "resume";
  fs::copy(ref_, out, fs::copy_options::recursive);
  fs::remove(out / "items" / "box.json");
  fs::remove(out / "summary.csv");
  const std::string banana_before = raygrasp::readFile((out / "items" / "banana.json").string());
  const CliRun r = runCli({"run", manifest_, "--out", out.string(), "--resume", "--threads", "1"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const json o = json::parse(r.out);
  EXPECT_EQ(o["skipped"], 5) << "ok/no_grasp items are skipped";
  EXPECT_EQ(o["run"], 3) << "box (deleted) and the two failed items run again";
  EXPECT_EQ(raygrasp::readFile((out / "items" / "banana.json").string()), banana_before) << "skipped = untouched";
  EXPECT_EQ(strippedItems(out), strippedItems(ref_));
  EXPECT_EQ(summaryWithoutTime(out), summaryWithoutTime(ref_));
}

TEST_F(RunCli, KilledRunLeavesNoCorruptFileAndResumeMatchesAnUninterruptedRun) {
  const CliRun& ref_run_ = reference();
  const fs::path out = scratch() / "killed";
  std::string bin = RAYGRASP_BIN, m = manifest_, flag_out = "--out", dir = out.string(), run = "run", t = "--threads",
              one = "1";
  char* argv[] = {bin.data(), run.data(), m.data(), flag_out.data(), dir.data(), t.data(), one.data(), nullptr};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, bin.c_str(), &fa, nullptr, argv, environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  // Kill it as soon as the second item file appears (mid-run: eight items).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  int status = 0;
  bool exited = false;
  for (;;) {
    int done = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(out / "items", ec)) done += e.path().extension() == ".json";
    if (done >= 2) break;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    ASSERT_LT(std::chrono::steady_clock::now(), deadline);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (!exited) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  ASSERT_FALSE(exited) << "the run finished before it could be killed; the test proves nothing";
  // Every file that exists is complete: item files parse, nothing is half written.
  int complete = 0;
  for (const auto& e : fs::directory_iterator(out / "items")) {
    if (e.path().extension() != ".json") continue;
    EXPECT_NO_THROW(readJson(e.path())) << e.path();
    ++complete;
  }
  EXPECT_GE(complete, 2);
  EXPECT_LT(complete, 8);
  const CliRun r = runCli({"run", manifest_, "--out", out.string(), "--resume", "--threads", "1"});
  EXPECT_EQ(r.exit_code, ref_run_.exit_code) << r.err;
  EXPECT_EQ(strippedItems(out), strippedItems(ref_));
  EXPECT_EQ(summaryWithoutTime(out), summaryWithoutTime(ref_));
  EXPECT_FALSE(hasTempLeftovers(out / "items")) << "leftovers of the killed item are cleaned when it reruns";
}

TEST_F(RunCli, ShardsSharingAFolderMergeIntoTheFullResult) {
  ASSERT_EQ(reference().exit_code, 4);
  const fs::path out = scratch() / "shards";
  for (int k = 0; k < 3; ++k) {
    const CliRun r =
        runCli({"run", manifest_, "--out", out.string(), "--shard", std::to_string(k) + "/3", "--threads", "1"});
    const json o = json::parse(r.out);
    EXPECT_EQ(o["items"], k == 2 ? 2 : 3) << "8 items: shard 0 takes items 0, 3, 6";
    // Only shard 2 (items 2, 5) holds the failing items 'missing' and 'broken'.
    EXPECT_EQ(r.exit_code, k == 2 ? 4 : (o["ok"] > 0 ? 0 : 1)) << r.out;
  }
  EXPECT_EQ(strippedItems(out), strippedItems(ref_));
  EXPECT_EQ(summaryWithoutTime(out), summaryWithoutTime(ref_)) << "the last shard's summary holds every item";
}

TEST_F(RunCli, RefusesBadManifestsAndOptionsWithExit2) {
  const fs::path dir = scratch() / "bad";
  fs::create_directories(dir);
  const std::string bad = (dir / "bad.yaml").string();
  raygrasp::writeFileAtomic(bad, "items:\n  - {id: a, mesh: a.obj}\n  - {id: a, mesh: b.obj}\n");
  CliRun r = runCli({"run", bad, "--out", (dir / "o").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(bad), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("duplicate id 'a'"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o")) << "nothing is written for a bad manifest";
  r = runCli({"run", manifest_, "--out", (dir / "o").string(), "--shard", "3/3"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("0 <= K < N"), std::string::npos) << r.err;
  r = runCli({"run", manifest_});
  EXPECT_EQ(r.exit_code, 2) << "--out is required";
  r = runCli({"run", (dir / "none.yaml").string(), "--out", (dir / "o").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("none.yaml"), std::string::npos);
  r = runCli({"run", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* opt : {"--out", "--shard", "--resume", "--threads", "0-based"})
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
}

TEST_F(RunCli, ScanItemWritesItsFolderAtomicallyWithTheManifestSettings) {
  const fs::path dir = scratch() / "scan";
  fs::create_directories(dir);
  const std::string m = (dir / "m.yaml").string();
  // The real mug scan with the default hand (dlr4). In the sanitized tree, where dlr4's pose
  // solver runs ~50x slower (Eigen at -O1 under UBSan: 573 s for this item) and
  // Resources.BundledScan already runs the real scan, a synthetic can with the parallel jaw.
  std::string scan = kData + "/scans/table_scene_mug_stereo_textured.pcd", hand;
  if (raygrasp::test::kSanitizedBuild) {
    scan = (dir / "can.pcd").string();
    hand = "hand: parallel_jaw\n";
    const CliRun s =
        runCli({"synth", kData + "/objects/tomato_soup_can.obj", "--view", "20,35,0.6", "--table", "--out", scan});
    ASSERT_EQ(s.exit_code, 0) << s.err;
  }
  raygrasp::writeFileAtomic(
      m, hand + "candidates: 6\nmeasure: q2\nfriction: 0.3\nitems:\n  - {id: mug, scan: " + scan + "}\n");
  const fs::path out = dir / "out";
  CliRun r = runCli({"run", m, "--out", out.string(), "--threads", "1"}, 900);
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.err;
  const json j = readJson(out / "items" / "mug.json");
  EXPECT_EQ(j["kind"], "scan");
  EXPECT_EQ(j["folder"], "mug");
  EXPECT_TRUE(fs::is_regular_file(out / "items" / "mug" / "summary.json"));
  EXPECT_EQ(raygrasp::withoutTiming(readJson(out / "items" / "mug" / "summary.json")),
            raygrasp::withoutTiming(j["result"]));
  EXPECT_GE(j["objects"].get<int>(), 1);
  EXPECT_EQ(j["result"]["measure"], "q2");
  EXPECT_DOUBLE_EQ(j["result"]["friction"].get<double>(), 0.3);
  for (const json& o : j["result"]["objects"])
    for (const json& g : o["grasps"]) {
      EXPECT_DOUBLE_EQ(g["friction"].get<double>(), 0.3);
      EXPECT_EQ(g["quality"]["measure"], "q2");
    }
  EXPECT_FALSE(hasTempLeftovers(out));
  r = runCli({"run", m, "--out", out.string(), "--resume"});
  EXPECT_EQ(json::parse(r.out)["skipped"], 1);
}

// Key sensor_pose reaches the scan: a pose file that is missing fails the item, naming the file.
TEST_F(RunCli, ScanItemSensorPoseFileIsRead) {
  const fs::path dir = scratch() / "pose";
  fs::create_directories(dir);
  const std::string m = (dir / "m.yaml").string();
  raygrasp::writeFileAtomic(m, "items:\n  - {id: mug, scan: " + kData +
                                   "/scans/table_scene_mug_stereo_textured.pcd, sensor_pose: no_such_pose.txt}\n");
  const fs::path out = dir / "out";
  const CliRun r = runCli({"run", m, "--out", out.string(), "--threads", "1"}, 300);
  EXPECT_EQ(r.exit_code, 4) << r.err;
  const json j = readJson(out / "items" / "mug.json");
  EXPECT_EQ(j["status"], "failed");
  EXPECT_NE(j["reason"].get<std::string>().find("no_such_pose.txt"), std::string::npos) << j["reason"];
  EXPECT_EQ(j["settings"]["sensor_pose"], (dir / "no_such_pose.txt").string());
}

TEST_F(RunCli, GnuParallelExampleScriptRuns) {
  if (::system("command -v parallel > /dev/null 2>&1") != 0) GTEST_SKIP() << "GNU parallel not installed";
  ASSERT_EQ(reference().exit_code, 4);
  const fs::path out = scratch() / "parallel";
  const std::string cmd = std::string(RAYGRASP_SOURCE_DIR) + "/scripts/run_shards_parallel.sh " + manifest_ + " " +
                          out.string() + " 3 " + RAYGRASP_BIN + " > " + (scratch() / "par.log").string() + " 2>&1";
  const int rc = ::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 4) << "the script combines the shard statuses like one run\n"
                                << raygrasp::readFile((scratch() / "par.log").string());
  EXPECT_EQ(strippedItems(out), strippedItems(ref_));
  EXPECT_EQ(summaryWithoutTime(out), summaryWithoutTime(ref_));
}

TEST_F(RunCli, ProgressBarWithEtaOnlyWhenStderrIsATerminal) {
  const fs::path dir = scratch() / "progress";
  fs::create_directories(dir);
  const std::string m = (dir / "m.yaml").string();
  raygrasp::writeFileAtomic(m, "candidates: 4\nitems:\n  - {id: a, mesh: " + kData + "/objects/banana.obj}\n" +
                                   "  - {id: b, mesh: " + kData + "/objects/tomato_soup_can.obj}\n");
  const CliRun plain = runCli({"run", m, "--out", (dir / "o1").string(), "--threads", "1"});
  EXPECT_EQ(plain.err.find("ETA"), std::string::npos) << "no progress bar into a file:\n" << plain.err;
  if (::system("command -v script > /dev/null 2>&1") != 0) GTEST_SKIP() << "script(1) (bsdutils) not installed";
  // script(1) runs the command on a pseudo-terminal and copies what it shows into a file.
  const std::string log = (dir / "tty.log").string();
  const std::string cmd = "script -qec '" + std::string(RAYGRASP_BIN) + " run " + m + " --out " +
                          (dir / "o2").string() + " --threads 1' /dev/null > " + log + " 2>&1";
  ASSERT_EQ(::system(cmd.c_str()) == -1, false);
  const std::string shown = raygrasp::readFile(log);
  EXPECT_NE(shown.find("] 0/2  a"), std::string::npos) << shown;
  EXPECT_NE(shown.find("] 1/2  b"), std::string::npos) << shown;
  EXPECT_NE(shown.find("ETA"), std::string::npos) << shown;
  EXPECT_NE(shown.find("[##############################] 2/2"), std::string::npos) << shown;
}

// Item time limits (issue 19) on real flows: a runaway mesh item (far more candidates than its
// time allows) and a scan item are stopped, recorded as failed, and the run goes on; --resume
// leaves them alone, --retry-failed runs them again.
TEST_F(RunCli, ItemTimeoutStopsRunawayMeshAndScanItems) {
  const fs::path dir = scratch() / "timeout";
  fs::create_directories(dir);
  const std::string m = (dir / "m.yaml").string();
  raygrasp::writeFileAtomic(m,
                            "candidates: 6\nitems:\n"
                            "  - {id: banana, mesh: " +
                                kData +
                                "/objects/banana.obj}\n"
                                "  - {id: runaway, mesh: " +
                                kData +
                                "/objects/mustard_bottle.obj, candidates: 200000}\n"
                                "  - {id: scene, scan: " +
                                kData +
                                "/scans/table_scene_mug_stereo_textured.pcd, item_timeout: 0.05}\n"
                                "  - {id: can, mesh: " +
                                kData + "/objects/tomato_soup_can.obj}\n");
  const fs::path out = dir / "out";
  // The ordinary items need well under 1.5 s; the sanitized tree runs ~10x slower (sanitizer_build.hpp).
  const std::string limit = raygrasp::test::kSanitizedBuild ? "30" : "1.5";
  CliRun r = runCli({"run", m, "--out", out.string(), "--threads", "1", "--item-timeout", limit}, 600);
  EXPECT_EQ(r.exit_code, 4) << r.err;
  json o = json::parse(r.out);
  EXPECT_EQ(o["failed_ids"], json({"runaway", "scene"}));
  EXPECT_EQ(o["timed_out"], 2);
  const json runaway = readJson(out / "items" / "runaway.json");
  EXPECT_EQ(runaway["status"], "failed");
  EXPECT_EQ(runaway["reason"], "timed out after " + limit + " s");
  EXPECT_EQ(runaway["timed_out"], true);
  EXPECT_LT(runaway["timing"]["wall_s"].get<double>(), 60.0) << "stopped near its limit, not run to the end";
  const json scene = readJson(out / "items" / "scene.json");
  EXPECT_EQ(scene["reason"], "timed out after 0.05 s") << "the manifest's own limit wins over --item-timeout";
  EXPECT_FALSE(fs::exists(out / "items" / "scene")) << "a stopped scan item leaves no folder";
  for (const char* id : {"banana", "can"})
    EXPECT_NE(readJson(out / "items" / (std::string(id) + ".json"))["status"], "failed") << id;
  EXPECT_FALSE(hasTempLeftovers(out));

  r = runCli({"run", m, "--out", out.string(), "--resume", "--item-timeout", limit}, 600);
  o = json::parse(r.out);
  EXPECT_EQ(o["skipped"], 4) << "timed-out items are not retried by --resume alone";
  EXPECT_EQ(r.exit_code, 4);
  r = runCli({"run", m, "--out", out.string(), "--resume", "--retry-failed", "--item-timeout", limit}, 600);
  o = json::parse(r.out);
  EXPECT_EQ(o["run"], 2) << r.out;
  EXPECT_EQ(o["timed_out"], 2);
  EXPECT_FALSE(hasTempLeftovers(out));
  r = runCli({"run", "--help"});
  for (const char* opt : {"--item-timeout", "--retry-failed"}) EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
  r = runCli({"run", m, "--out", out.string(), "--item-timeout", "-1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--item-timeout"), std::string::npos) << r.err;
}

// runDataset with a scripted item runner (no planner): statuses and exit codes, the summary table,
// scan folders, resume, leftovers of killed runs, progress reports.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <stdexcept>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/pipelines/dataset_run.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace raygrasp;

namespace {

struct TempDir {
  fs::path path;
  TempDir() : path(fs::temp_directory_path() / ("rg_dsrun_" + std::to_string(::getpid()))) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

Manifest manifestOf(const std::string& yaml) { return parseManifest(yaml, "t.yaml", "/data"); }

/// Items named "fail*" throw InputError, "crash*" a std::runtime_error, "none*" find nothing;
/// the others succeed with best quality = candidates / 1000. Scan items write a file into their
/// work folder. Every call is counted.
struct ScriptedRunner {
  std::map<std::string, int> calls;
  ItemRunner runner() {
    return [this](const ManifestItem& item, const std::string& work_dir, const std::string&, int) {
      ++calls[item.id];
      if (item.id.rfind("fail", 0) == 0) throw InputError(item.path + ": cannot open mesh file");
      if (item.id.rfind("crash", 0) == 0) throw std::runtime_error("boom");
      ItemOutcome o;
      const int n = item.settings.candidates;
      const json stats = {{"candidates", n},
                          {"accepted", n / 2},
                          {"rejected",
                           {{"generation_failed", 0},
                            {"spread", n - n / 2},
                            {"support", 0},
                            {"reach", 0},
                            {"collision", 0},
                            {"not_force_closure", 0}}}};
      const bool none = item.id.rfind("none", 0) == 0;
      o.status = none ? ItemStatus::NoGrasp : ItemStatus::Ok;
      o.reason = none ? "no grasp found: 3 candidates (12.5 ms)" : "";
      const json grasps = none ? json::array() : json::array({{{"quality", {{"value", n / 1000.0}}}}});
      if (item.kind == ItemKind::Mesh) {
        o.result = {{"grasps", grasps}, {"stats", stats}, {"timing", {{"total_wall_s", 0.1}}}};
      } else {
        o.result = {{"objects", json::array({{{"grasps", grasps}, {"stats", stats}},
                                             {{"grasps", json::array()}, {"stats", stats}}})}};
        writeFileAtomic(work_dir + "/summary.json", o.result.dump());
      }
      return o;
    };
  }
};

std::vector<std::string> csvLines(const fs::path& out) {
  std::istringstream in(readFile((out / "summary.csv").string()));
  std::vector<std::string> rows;
  for (std::string l; std::getline(in, l);) rows.push_back(l);
  return rows;
}

std::string withoutTimeColumn(const std::string& row) {
  // time_s is the 14th field; the fields before it never contain commas in these tests.
  size_t p = 0;
  for (int i = 0; i < 13; ++i) p = row.find(',', p) + 1;
  const size_t q = row.find(',', p);
  return row.substr(0, p) + row.substr(q + 1);
}

}  // namespace

TEST(DatasetRun, StatusesExitCodesAndSummary) {
  TempDir dir;
  const Manifest m = manifestOf(R"(
candidates: 10
items:
  - {id: a, mesh: a.obj}
  - {id: none1, mesh: b.obj, candidates: 4}
  - {id: fail1, mesh: missing.obj}
  - {id: s, scan: s.pcd, candidates: 20}
  - {id: crash1, mesh: c.obj}
)");
  ScriptedRunner sr;
  DatasetRunOptions o;
  o.out_dir = dir.path.string();
  const DatasetRunResult r = runDataset(m, o, sr.runner());
  EXPECT_EQ(r.exit_status, 4);
  EXPECT_EQ(r.ok, 2u);
  EXPECT_EQ(r.no_grasp, 1u);
  EXPECT_EQ(r.failed, 2u);
  EXPECT_EQ(r.failed_ids, (std::vector<std::string>{"fail1", "crash1"}));
  EXPECT_EQ(r.summary_rows, 5u);

  const json fail = json::parse(readFile((dir.path / "items/fail1.json").string()));
  EXPECT_EQ(fail["status"], "failed");
  EXPECT_EQ(fail["reason"], "/data/missing.obj: cannot open mesh file");
  EXPECT_EQ(json::parse(readFile((dir.path / "items/crash1.json").string()))["reason"], "internal error: boom");
  const json none = json::parse(readFile((dir.path / "items/none1.json").string()));
  EXPECT_EQ(none["reason"], "no grasp found: 3 candidates") << "run time is kept out of the reason";
  const json scan = json::parse(readFile((dir.path / "items/s.json").string()));
  EXPECT_EQ(scan["objects"], 2);
  EXPECT_EQ(scan["candidates"], 40) << "stats summed over the scan's objects";
  EXPECT_DOUBLE_EQ(scan["best_quality"].get<double>(), 0.02);
  EXPECT_TRUE(fs::is_regular_file(dir.path / "items/s/summary.json")) << "the scan folder is moved in place";

  const auto rows = csvLines(dir.path);
  ASSERT_EQ(rows.size(), 6u);
  EXPECT_EQ(rows[0],
            "id,kind,status,best_quality,candidates,accepted,generation_failed,spread,support,reach,collision,"
            "not_force_closure,objects,time_s,reason");
  EXPECT_EQ(withoutTimeColumn(rows[1]), "a,mesh,ok,0.01,10,5,0,5,0,0,0,0,,");
  EXPECT_EQ(withoutTimeColumn(rows[2]), "none1,mesh,no_grasp,,4,2,0,2,0,0,0,0,,no grasp found: 3 candidates");
  EXPECT_EQ(withoutTimeColumn(rows[3]), "fail1,mesh,failed,,,,,,,,,,,/data/missing.obj: cannot open mesh file");
  EXPECT_EQ(withoutTimeColumn(rows[4]), "s,scan,ok,0.02,40,20,0,20,0,0,0,0,2,");
  for (const auto& e : fs::directory_iterator(dir.path / "items"))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(DatasetRun, ExitCodeOneWhenNothingFoundAndZeroOtherwise) {
  TempDir dir;
  ScriptedRunner sr;
  DatasetRunOptions o;
  o.out_dir = (dir.path / "x").string();
  EXPECT_EQ(
      runDataset(manifestOf("items:\n  - {id: none1, mesh: a.obj}\n  - {id: none2, mesh: b.obj}\n"), o, sr.runner())
          .exit_status,
      1);
  o.out_dir = (dir.path / "y").string();
  EXPECT_EQ(runDataset(manifestOf("items:\n  - {id: none1, mesh: a.obj}\n  - {id: ok, mesh: b.obj}\n"), o, sr.runner())
                .exit_status,
            0);
}

TEST(DatasetRun, ResumeSkipsResultsAndRetriesFailures) {
  TempDir dir;
  const Manifest m = manifestOf(
      "items:\n  - {id: a, mesh: a.obj}\n  - {id: none1, mesh: b.obj}\n"
      "  - {id: fail1, mesh: c.obj}\n  - {id: d, mesh: d.obj}\n");
  ScriptedRunner sr;
  DatasetRunOptions o;
  o.out_dir = dir.path.string();
  runDataset(m, o, sr.runner());
  fs::remove(dir.path / "items/d.json");
  o.resume = true;
  std::vector<DatasetProgress> progress;
  o.on_progress = [&](const DatasetProgress& p) { progress.push_back(p); };
  const DatasetRunResult r = runDataset(m, o, sr.runner());
  EXPECT_EQ(r.skipped, 2u);
  EXPECT_EQ(r.run, 2u);
  EXPECT_EQ(sr.calls["a"], 1);
  EXPECT_EQ(sr.calls["none1"], 1);
  EXPECT_EQ(sr.calls["fail1"], 2) << "failed items run again on resume";
  EXPECT_EQ(sr.calls["d"], 2);
  EXPECT_EQ(r.exit_status, 4) << "the skipped items count in the final status";
  EXPECT_EQ(r.ok, 2u);
  ASSERT_EQ(progress.size(), 3u) << "one report per item run, one at the end";
  EXPECT_EQ(progress[0].current_id, "fail1");
  EXPECT_LT(progress[0].eta_s, 0) << "no estimate before an item ran";
  EXPECT_EQ(progress[1].current_id, "d");
  EXPECT_GE(progress[1].eta_s, 0);
  EXPECT_EQ(progress.back().done, 4u);
  EXPECT_EQ(progress.back().total, 4u);
  o.resume = false;  // without --resume everything runs again
  runDataset(m, o, sr.runner());
  EXPECT_EQ(sr.calls["a"], 2);
}

TEST(DatasetRun, CleansLeftoversOfItsOwnItemsOnly) {
  TempDir dir;
  const fs::path items = dir.path / "items";
  fs::create_directories(items / ".tmp#a#otherhost-123");
  writeFileAtomic((items / ".tmp#a#otherhost-123/half.ply").string(), "x");
  writeFileAtomic((items / "a.json.tmp.Ab12Cd").string(), "{\"trunc");
  fs::create_directories(items / ".tmp#b#otherhost-123");  // item b is in the other shard
  const Manifest m = manifestOf("items:\n  - {id: a, scan: a.pcd}\n  - {id: b, mesh: b.obj}\n");
  ScriptedRunner sr;
  DatasetRunOptions o;
  o.out_dir = dir.path.string();
  o.shard = Shard{0, 2};
  runDataset(m, o, sr.runner());
  EXPECT_FALSE(fs::exists(items / ".tmp#a#otherhost-123"));
  EXPECT_FALSE(fs::exists(items / "a.json.tmp.Ab12Cd"));
  EXPECT_TRUE(fs::exists(items / ".tmp#b#otherhost-123")) << "another shard's item is not ours to touch";
  EXPECT_EQ(sr.calls.count("b"), 0u);
  EXPECT_EQ(csvLines(dir.path).size(), 2u) << "header + a (b has no result yet)";
}

TEST(DatasetRun, FailedScanRemovesAStaleFolder) {
  TempDir dir;
  ScriptedRunner sr;
  DatasetRunOptions o;
  o.out_dir = dir.path.string();
  // A folder from an earlier successful run of the same id (say the scan file has since broken).
  fs::create_directories(dir.path / "items/fail1");
  writeFileAtomic((dir.path / "items/fail1/summary.json").string(), "{}");
  runDataset(manifestOf("items:\n  - {id: fail1, scan: a.pcd}\n"), o, sr.runner());
  EXPECT_FALSE(fs::exists(dir.path / "items/fail1")) << "the item file and its folder must agree";
  EXPECT_EQ(json::parse(readFile((dir.path / "items/fail1.json").string()))["status"], "failed");
}

TEST(DatasetRun, RefusesAnUnwritableOutputFolder) {
  EXPECT_THROW(runDataset(manifestOf("items:\n  - {id: a, mesh: a.obj}\n"), DatasetRunOptions{}), InputError);
  DatasetRunOptions o;
  o.out_dir = "/proc/raygrasp_cannot_write_here";
  EXPECT_THROW(runDataset(manifestOf("items:\n  - {id: a, mesh: a.obj}\n"), o), InputError);
}

TEST(DatasetRun, WithoutTimingStripsTimingAtAnyDepth) {
  const json j = {{"a", 1}, {"timing", {{"x", 2}}}, {"r", {{"objects", {{{"planner_wall_s", 3}, {"b", 4}}}}}}};
  EXPECT_EQ(withoutTiming(j), json({{"a", 1}, {"r", {{"objects", {{{"b", 4}}}}}}}));
}

// ---- Item time limits (issue 19): every item runs in a worker process that is killed at its
// deadline. The scripted runner below runs inside the worker, so it reports through files.

namespace {

/// "slow*" items sleep far past any limit used here, "segv*" crash, the others succeed at once;
/// each call leaves a marker file "<id>.<n>" in `calls_dir` (the runner runs in a worker process).
ItemRunner markingRunner(const fs::path& calls_dir, bool slow_items_sleep = true) {
  return [calls_dir, slow_items_sleep](const ManifestItem& item, const std::string&, const std::string&, int) {
    int n = 0;
    while (fs::exists(calls_dir / (item.id + "." + std::to_string(n)))) ++n;
    writeFileAtomic((calls_dir / (item.id + "." + std::to_string(n))).string(), "");
    if (item.id.rfind("slow", 0) == 0 && slow_items_sleep) ::sleep(60);
    if (item.id.rfind("segv", 0) == 0) ::raise(SIGSEGV);
    ItemOutcome o;
    o.result = {{"grasps", json::array({{{"quality", {{"value", 0.25}}}}})},
                {"stats", {{"candidates", 4}, {"accepted", 1}}}};
    return o;
  };
}

int callsOf(const fs::path& calls_dir, const std::string& id) {
  int n = 0;
  while (fs::exists(calls_dir / (id + "." + std::to_string(n)))) ++n;
  return n;
}

}  // namespace

TEST(DatasetRun, ItemOverItsTimeIsRecordedAsFailedAndTheRunGoesOn) {
  TempDir dir;
  const fs::path calls = dir.path / "calls";
  fs::create_directories(calls);
  const Manifest m = manifestOf(
      "items:\n  - {id: a, mesh: a.obj}\n  - {id: slow1, mesh: b.obj, item_timeout: 0.3}\n"
      "  - {id: c, mesh: c.obj}\n");
  DatasetRunOptions o;
  o.out_dir = (dir.path / "out").string();
  o.item_timeout_s = 600;  // the manifest's own limit wins for slow1
  const DatasetRunResult r = runDataset(m, o, markingRunner(calls));
  EXPECT_EQ(r.exit_status, 4);
  EXPECT_EQ(r.ok, 2u);
  EXPECT_EQ(r.failed, 1u);
  EXPECT_EQ(r.timed_out, 1u);
  EXPECT_EQ(r.failed_ids, std::vector<std::string>{"slow1"});
  const json j = json::parse(readFile((dir.path / "out/items/slow1.json").string()));
  EXPECT_EQ(j["status"], "failed");
  EXPECT_EQ(j["reason"], "timed out after 0.3 s");
  EXPECT_EQ(j["timed_out"], true);
  EXPECT_EQ(j["settings"]["item_timeout_s"], 0.3);
  EXPECT_GE(j["timing"]["wall_s"].get<double>(), 0.3);
  const json a = json::parse(readFile((dir.path / "out/items/a.json").string()));
  EXPECT_EQ(a["status"], "ok");
  EXPECT_EQ(a["best_quality"], 0.25) << "the worker's outcome arrives whole";
  EXPECT_EQ(a["settings"]["item_timeout_s"], 600);
  EXPECT_EQ(callsOf(calls, "c"), 1) << "the run goes on after the timed-out item";

  // --resume leaves a timed-out item alone; --retry-failed runs it again.
  o.resume = true;
  DatasetRunResult r2 = runDataset(m, o, markingRunner(calls));
  EXPECT_EQ(r2.skipped, 3u);
  EXPECT_EQ(r2.timed_out, 1u);
  EXPECT_EQ(r2.exit_status, 4) << "the skipped timed-out item still counts as failed";
  EXPECT_EQ(callsOf(calls, "slow1"), 1);
  o.retry_failed = true;
  r2 = runDataset(m, o, markingRunner(calls, /*slow_items_sleep=*/false));
  EXPECT_EQ(r2.run, 1u);
  EXPECT_EQ(r2.exit_status, 0);
  EXPECT_EQ(callsOf(calls, "slow1"), 2);
  EXPECT_FALSE(json::parse(readFile((dir.path / "out/items/slow1.json").string())).contains("timed_out"));
}

TEST(DatasetRun, WorkerGivesTheSameItemFilesAsAnInProcessRun) {
  TempDir dir;
  const std::string yaml =
      "items:\n  - {id: a, mesh: a.obj}\n  - {id: none1, mesh: b.obj}\n  - {id: fail1, mesh: c.obj}\n"
      "  - {id: s, scan: s.pcd}\n  - {id: crash1, mesh: d.obj}\n";
  ScriptedRunner sr;
  DatasetRunOptions o;
  o.out_dir = (dir.path / "inproc").string();
  runDataset(manifestOf(yaml), o, sr.runner());
  o.out_dir = (dir.path / "worker").string();
  o.item_timeout_s = 300;
  runDataset(manifestOf(yaml), o, sr.runner());
  for (const char* id : {"a", "none1", "fail1", "s", "crash1"}) {
    json x = withoutTiming(json::parse(readFile((dir.path / "inproc/items" / (std::string(id) + ".json")).string())));
    json y = withoutTiming(json::parse(readFile((dir.path / "worker/items" / (std::string(id) + ".json")).string())));
    y["settings"].erase("item_timeout_s");
    EXPECT_EQ(x, y) << id;
  }
  EXPECT_TRUE(fs::is_regular_file(dir.path / "worker/items/s/summary.json"))
      << "the worker's scan folder is moved in place";
}

TEST(DatasetRun, CrashingWorkerIsAFailedItem) {
  TempDir dir;
  const fs::path calls = dir.path / "calls";
  fs::create_directories(calls);
  DatasetRunOptions o;
  o.out_dir = (dir.path / "out").string();
  o.item_timeout_s = 60;
  const DatasetRunResult r = runDataset(manifestOf("items:\n  - {id: segv1, mesh: a.obj}\n  - {id: b, mesh: b.obj}\n"),
                                        o, markingRunner(calls));
  EXPECT_EQ(r.exit_status, 4);
  EXPECT_EQ(r.ok, 1u);
  const json j = json::parse(readFile((dir.path / "out/items/segv1.json").string()));
  EXPECT_EQ(j["status"], "failed");
  // SIGSEGV (11) in a plain build; under AddressSanitizer with abort_on_error the sanitizer turns
  // the fault into SIGABRT (6). Either way the worker died by a signal and the item failed.
  const std::string reason = j["reason"];
  EXPECT_TRUE(reason.find("signal 11") != std::string::npos || reason.find("signal 6") != std::string::npos) << reason;
  EXPECT_FALSE(j.contains("timed_out"));
}

TEST(DatasetRun, WriteFaultStopsTheRunAndRestoresThePreviousResult) {
  TempDir dir;
  const Manifest m =
      manifestOf("items:\n  - {id: a, mesh: a.obj}\n  - {id: b, scan: b.pcd}\n  - {id: c, mesh: c.obj}\n");
  ScriptedRunner sr;
  DatasetRunOptions o;
  o.out_dir = dir.path.string();
  runDataset(m, o, sr.runner());
  // Every file as it is; item a runs again before the fault, so its file compares without timing
  // (and without the limit of the worker pass).
  auto snapshot = [&] {
    std::map<std::string, std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(dir.path)) {
      if (!e.is_regular_file()) continue;
      const std::string text = readFile(e.path().string());
      if (e.path().filename() != "a.json") {
        files[e.path().string()] = text;
        continue;
      }
      json a = withoutTiming(json::parse(text));
      a["settings"].erase("item_timeout_s");  // the worker pass runs it with a limit
      files[e.path().string()] = a.dump();
    }
    return files;
  };
  const auto before = snapshot();
  for (const bool worker : {false, true}) {
    SCOPED_TRACE(worker ? "worker process" : "in process");
    o.item_timeout_s = worker ? 60 : 0;
    // Item b's flow hits a full disk half way through its folder.
    const ItemRunner full_disk = [&](const ManifestItem& item, const std::string& work, const std::string& pic, int t) {
      if (item.id == "b") {
        writeFileAtomic(work + "/partial.ply", "ply");
        throw OutputError(work + "/completed.ply: write failed (ENOSPC: No space left on device)");
      }
      return sr.runner()(item, work, pic, t);
    };
    try {
      runDataset(m, o, full_disk);
      ADD_FAILURE() << "a write fault must stop the run";
    } catch (const OutputError& e) {
      EXPECT_NE(std::string(e.what()).find("ENOSPC"), std::string::npos) << e.what();
    }
    EXPECT_EQ(snapshot(), before)
        << "item b's previous result and folder, item a's new (equal) file, c and summary.csv intact";
  }
}

// Item files and summary.csv write the status by name; a name read back from a file gives the
// same status, and any other text (a damaged or foreign file) is no status at all.
TEST(DatasetRun, ItemStatusNamesRoundTrip) {
  EXPECT_STREQ(itemStatusName(ItemStatus::Ok), "ok");
  EXPECT_STREQ(itemStatusName(ItemStatus::NoGrasp), "no_grasp");
  EXPECT_STREQ(itemStatusName(ItemStatus::Failed), "failed");
  for (ItemStatus s : {ItemStatus::Ok, ItemStatus::NoGrasp, ItemStatus::Failed})
    EXPECT_EQ(parseItemStatus(itemStatusName(s)), s);
  for (const char* bad : {"", "OK", "nothing found", "failed "}) EXPECT_FALSE(parseItemStatus(bad).has_value()) << bad;
}

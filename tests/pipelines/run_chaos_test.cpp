// Chaos test for dataset shards (issue 19): 4 shards of one manifest under GNU parallel share one
// output folder; for a few seconds a seeded loop kills random shards with SIGKILL at random
// moments; GNU parallel is then started again with --resume until one pass ends without a kill.
// The item files and summary.csv must equal a clean single-process run's (timing aside) and no
// temp file may be left. Odd repetitions run every item in a worker process (item_timeout), so a
// shard dies with a worker inside an item.
//
// RAYGRASP_CHAOS_REPS (default 2) and RAYGRASP_CHAOS_SECONDS (seconds of kills per repetition,
// default 3) scale it; the README's 20-of-20 figure is RAYGRASP_CHAOS_REPS=20.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

#include "pipelines/cli_runner.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/pipelines/dataset_run.hpp"
#include "sanitizer_build.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using raygrasp::test::runCli;

namespace {

const std::string kData = RAYGRASP_DATA_DIR;
using Clock = std::chrono::steady_clock;

fs::path scratch() {
  static const fs::path p = fs::temp_directory_path() / ("rg_chaos_" + std::to_string(::getpid()));
  return p;
}

int envInt(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

/// 14 small items over 4 meshes (~0.1-0.3 s each), one missing file (a failed item) and one
/// picture; `worker`: every item runs in a worker process (a generous item_timeout).
std::string writeManifest(const fs::path& dir, bool worker) {
  fs::create_directories(dir);
  std::ostringstream m;
  m << "hand: dlr4\ncandidates: 6\nseed: 5\n" << (worker ? "item_timeout: 300\n" : "") << "items:\n";
  const char* meshes[] = {"banana", "tomato_soup_can", "cracker_box", "mustard_bottle"};
  int k = 0;
  for (int seed = 1; seed <= 3; ++seed)
    for (const char* mesh : meshes) {
      if (k == 11) break;
      m << "  - {id: " << mesh << ".s" << seed << ", mesh: " << kData << "/objects/" << mesh << ".obj, seed: " << seed
        << (k == 2 ? ", render: true" : "") << "}\n";
      ++k;
    }
  m << "  - {id: missing, mesh: no_such_mesh.obj}\n";
  m << "  - {id: banana.q2, mesh: " << kData << "/objects/banana.obj, measure: q2}\n";
  m << "  - {id: can.mu, mesh: " << kData << "/objects/tomato_soup_can.obj, friction: 0.9, candidates: 4}\n";
  const std::string path = (dir / "manifest.yaml").string();
  raygrasp::writeFileAtomic(path, m.str());
  return path;
}

std::map<std::string, json> strippedItems(const fs::path& out) {
  std::map<std::string, json> m;
  for (const auto& e : fs::directory_iterator(out / "items"))
    if (e.path().extension() == ".json")
      m[e.path().stem().string()] = raygrasp::withoutTiming(json::parse(raygrasp::readFile(e.path().string())));
  return m;
}

/// summary.csv without its time_s column (field 14 of 15; no field before it holds a comma).
std::vector<std::string> summaryWithoutTime(const fs::path& out) {
  std::istringstream in(raygrasp::readFile((out / "summary.csv").string()));
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);) {
    std::size_t p = 0;
    for (int i = 0; i < 13; ++i) p = line.find(',', p) + 1;
    rows.push_back(line.substr(0, p) + line.substr(line.find(',', p) + 1));
  }
  return rows;
}

/// Files the interrupted runs must not leave: writeFileAtomic temp files, temp folders, kept
/// previous results.
std::vector<std::string> leftovers(const fs::path& out) {
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    const std::string n = e.path().filename().string();
    if (n.find(".tmp") != std::string::npos || n.find(".prev") != std::string::npos) found.push_back(e.path().string());
  }
  return found;
}

/// The shard processes below `root`: raygrasp processes whose parent is not raygrasp (a shard's
/// own worker processes are not shards). Read from /proc.
std::vector<pid_t> shardProcesses(pid_t root) {
  std::map<pid_t, pid_t> parent;
  std::map<pid_t, std::string> comm;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    std::ifstream st(e.path() / "stat");
    std::string line;
    if (!std::getline(st, line)) continue;
    const auto open = line.find('('), close = line.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    char state;
    pid_t ppid = 0;
    rest >> state >> ppid;
    const pid_t pid = std::stoi(name);
    parent[pid] = ppid;
    comm[pid] = line.substr(open + 1, close - open - 1);
  }
  auto below = [&](pid_t p) {
    for (int depth = 0; depth < 16 && p > 1; ++depth) {
      p = parent.count(p) ? parent[p] : 0;
      if (p == root) return true;
    }
    return false;
  };
  std::vector<pid_t> shards;
  for (const auto& [pid, c] : comm)
    if (c == "raygrasp" && below(pid) && comm[parent[pid]] != "raygrasp") shards.push_back(pid);
  return shards;
}

/// One pass of GNU parallel over the 4 shards (--resume), killing random shards with SIGKILL
/// until `kill_until`, which the first pass sets to `kill_s` after it first sees a shard running
/// (GNU parallel itself takes a while to start on a loaded machine). Returns the number of kills.
int parallelPass(const std::string& manifest, const fs::path& out, std::mt19937& rng, double kill_s,
                 std::optional<Clock::time_point>& kill_until) {
  std::vector<std::string> args = {"parallel", "--will-cite", "--halt", "never",      "--jobs",  "4",    RAYGRASP_BIN,
                                   "run",      manifest,      "--out",  out.string(), "--shard", "{}/4", "--threads",
                                   "1",        "--resume",    ":::",    "0",          "1",       "2",    "3"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "parallel", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int kills = 0, status = 0;
  std::uniform_int_distribution<int> pause_ms(20, 400);
  for (;;) {
    if (::waitpid(pid, &status, WNOHANG) == pid) break;
    if (!kill_until || Clock::now() < *kill_until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms(rng)));
      const std::vector<pid_t> shards = shardProcesses(pid);
      if (shards.empty()) continue;
      if (!kill_until)
        kill_until = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(kill_s));
      const pid_t victim = shards[std::uniform_int_distribution<std::size_t>(0, shards.size() - 1)(rng)];
      if (::kill(victim, SIGKILL) == 0) ++kills;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  return kills;
}

}  // namespace

TEST(RunChaos, KilledShardsResumedUntilDoneEqualACleanRun) {
  if (::system("command -v parallel > /dev/null 2>&1") != 0) GTEST_SKIP() << "GNU parallel not installed";
  const int reps = envInt("RAYGRASP_CHAOS_REPS", 2);
  const double kill_s = envInt("RAYGRASP_CHAOS_SECONDS", 3);
  fs::remove_all(scratch());
  const std::string manifests[2] = {writeManifest(scratch() / "inproc", false),
                                    writeManifest(scratch() / "worker", true)};
  const fs::path refs[2] = {scratch() / "ref_inproc", scratch() / "ref_worker"};
  for (int w = 0; w < 2 && w < reps; ++w) {
    const auto r = runCli({"run", manifests[w], "--out", refs[w].string(), "--threads", "1"}, 900);
    ASSERT_EQ(r.exit_code, 4) << "one item fails (missing file)\n" << r.err;
  }
  int equal = 0, total_kills = 0;
  for (int rep = 0; rep < reps; ++rep) {
    SCOPED_TRACE("repetition " + std::to_string(rep) + " (seed " + std::to_string(rep + 1) + ")");
    const int w = rep % 2;
    std::mt19937 rng(static_cast<unsigned>(rep + 1));
    const fs::path out = scratch() / ("chaos_" + std::to_string(rep));
    std::optional<Clock::time_point> kill_until;
    int passes = 0, kills = 0;
    for (;;) {
      const int k = parallelPass(manifests[w], out, rng, kill_s, kill_until);
      ASSERT_GE(k, 0) << "cannot start GNU parallel";
      kills += k;
      ++passes;
      // A pass without kills after the kill window: every shard ended by itself.
      if (k == 0 && kill_until && Clock::now() >= *kill_until) break;
      ASSERT_LT(passes, 100);
    }
    total_kills += kills;
    const bool same_items = strippedItems(out) == strippedItems(refs[w]);
    const bool same_summary = summaryWithoutTime(out) == summaryWithoutTime(refs[w]);
    const auto left = leftovers(out);
    EXPECT_TRUE(same_items) << kills << " kills in " << passes << " passes";
    EXPECT_TRUE(same_summary) << kills << " kills in " << passes << " passes";
    EXPECT_TRUE(left.empty()) << left.front();
    equal += same_items && same_summary && left.empty();
    std::printf("chaos repetition %d (%s): %d kills, %d passes, %s\n", rep, w ? "worker processes" : "in process",
                kills, passes, same_items && same_summary && left.empty() ? "equal to the clean run" : "DIFFERENT");
    fs::remove_all(out);
  }
  std::printf("chaos: %d of %d repetitions equal the clean run (%d kills)\n", equal, reps, total_kills);
  EXPECT_GT(total_kills, 0) << "no shard was killed: the test proved nothing";
  fs::remove_all(scratch());
}

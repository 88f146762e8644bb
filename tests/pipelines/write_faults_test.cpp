// Outputs under write faults (issue 19), on the real binary: a file-size limit (RLIMIT_FSIZE set in
// the child, as `ulimit -f` or a quota does) and a full file system (a small tmpfs in a private
// mount namespace, where the machine allows one). Every output kind: plan's JSON, picture and PLY
// scene, scan's folder, run's item files, pictures and summary.csv. Each fault must end with
// exit 2, one stderr line naming the file and the errno, no signal (SIGXFSZ would kill with 153),
// no temp file, and the old outputs exactly as they were.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "pipelines/cli_runner.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/pipelines/dataset_run.hpp"
#include "sanitizer_build.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using raygrasp::test::CliRun;
using raygrasp::test::runCli;
using raygrasp::test::runCliWithFileSizeLimit;

namespace {

const std::string kData = RAYGRASP_DATA_DIR;
const std::string kBanana = kData + "/objects/banana.obj";

fs::path scratch() {
  static const fs::path p = fs::temp_directory_path() / ("rg_write_faults_" + std::to_string(::getpid()));
  return p;
}

/// Every regular file below `dir` and its bytes.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = raygrasp::readFile(e.path().string());
  return files;
}

std::vector<std::string> tempLeftovers(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos ||
        e.path().filename().string().find(".prev") != std::string::npos)
      found.push_back(e.path().string());
  return found;
}

/// The fault's contract: exit 2 (not a signal), one stderr line naming `file` and `errno_name`.
void expectFault(const CliRun& r, const std::string& file, const std::string& errno_name) {
  EXPECT_FALSE(r.timed_out);
  EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << " (SIGXFSZ is " << SIGXFSZ << ")";
  EXPECT_EQ(r.exit_code, 2) << r.err;
  std::string err = r.err;
  while (!err.empty() && err.back() == '\n') err.pop_back();
  EXPECT_EQ(err.find('\n'), std::string::npos) << "more than one stderr line:\n" << r.err;
  EXPECT_NE(err.find(file), std::string::npos) << "stderr does not name " << file << ": " << err;
  EXPECT_NE(err.find(errno_name), std::string::npos) << "stderr does not name " << errno_name << ": " << err;
}

std::string writeManifest(const fs::path& dir, bool render) {
  fs::create_directories(dir);
  const std::string m = (dir / "m.yaml").string();
  raygrasp::writeFileAtomic(m, std::string("candidates: 6\nseed: 3\nitems:\n") + "  - {id: banana, mesh: " + kBanana +
                                   (render ? ", render: true" : "") + "}\n  - {id: can, mesh: " + kData +
                                   "/objects/tomato_soup_can.obj}\n");
  return m;
}

class WriteFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::remove_all(scratch());
    fs::create_directories(scratch());
  }
  static void TearDownTestSuite() { fs::remove_all(scratch()); }
};

}  // namespace

TEST_F(WriteFaults, PlanOutputsUnderAFileSizeLimit) {
  const fs::path dir = scratch() / "plan";
  fs::create_directories(dir);
  const std::string g = (dir / "g.json").string(), png = (dir / "p.png").string(), ply = (dir / "s.ply").string();
  for (const auto& p : {g, png, ply}) raygrasp::writeFileAtomic(p, "old output\n");
  const auto before = snapshot(dir);
  // The parallel jaw finds grasps on the banana here, so the picture and scene have content.
  const std::vector<std::string> plan = {"plan",         kBanana, "--hand",    "parallel_jaw",
                                         "--candidates", "20",    "--threads", "1"};
  struct Case {
    std::string option, path;
    long limit;
  };
  // The JSON of 10 candidates is several kB, the picture and the PLY scene far more.
  for (const Case& c : {Case{"--out", g, 256}, Case{"--render", png, 4096}, Case{"--scene-ply", ply, 4096}}) {
    SCOPED_TRACE(c.option);
    std::vector<std::string> args = plan;
    args.insert(args.end(), {c.option, c.path});
    const CliRun r = runCliWithFileSizeLimit(args, c.limit);
    expectFault(r, c.path, "EFBIG");
    EXPECT_EQ(snapshot(dir), before) << "the old outputs are untouched";
    EXPECT_TRUE(tempLeftovers(dir).empty());
  }
  // The same command without the limit writes (the fault was the limit, not the command).
  const CliRun ok = runCli({"plan", kBanana, "--candidates", "10", "--threads", "1", "--out", g});
  EXPECT_TRUE(ok.exit_code == 0 || ok.exit_code == 1) << ok.err;
  EXPECT_NO_THROW(json::parse(raygrasp::readFile(g)));
}

TEST_F(WriteFaults, ScanFolderUnderAFileSizeLimit) {
  const fs::path dir = scratch() / "scan";
  fs::create_directories(dir);
  const std::string pcd = (dir / "can.pcd").string();
  const CliRun s =
      runCli({"synth", kData + "/objects/tomato_soup_can.obj", "--view", "20,35,0.6", "--table", "--out", pcd});
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const std::vector<std::string> scan = {
      "scan", pcd, "--hand", "parallel_jaw", "--candidates", "10", "--max-candidates", "10", "--threads", "1", "--out"};
  // A folder with an earlier complete result: it must come out of the fault as it was.
  const fs::path out = dir / "out";
  std::vector<std::string> args = scan;
  args.push_back(out.string());
  const CliRun first = runCli(args, 600);
  ASSERT_TRUE(first.exit_code == 0 || first.exit_code == 1) << first.err;
  const auto before = snapshot(out);
  ASSERT_GE(before.size(), 2u);
  CliRun r = runCliWithFileSizeLimit(args, 2048, 600);
  expectFault(r, out.string(), "EFBIG");
  EXPECT_EQ(snapshot(out), before);
  EXPECT_TRUE(tempLeftovers(out).empty());
  // A new folder: nothing is left at all.
  args.back() = (dir / "fresh").string();
  r = runCliWithFileSizeLimit(args, 2048, 600);
  expectFault(r, (dir / "fresh").string(), "EFBIG");
  EXPECT_FALSE(fs::exists(dir / "fresh"));
}

TEST_F(WriteFaults, RunItemsPicturesAndSummaryUnderAFileSizeLimit) {
  const fs::path dir = scratch() / "run";
  const std::string m = writeManifest(dir, /*render=*/true);
  // The same items without the picture: the item file is then the first file an item writes.
  const std::string m_no_picture = writeManifest(dir / "no_picture", /*render=*/false);
  const fs::path out = dir / "out";
  const CliRun clean = runCli({"run", m, "--out", out.string(), "--threads", "1"});
  ASSERT_TRUE(clean.exit_code == 0 || clean.exit_code == 1) << clean.err;
  const auto before = snapshot(out);
  const long json_bytes = static_cast<long>(fs::file_size(out / "items/banana.json"));
  const long png_bytes = static_cast<long>(fs::file_size(out / "items/banana.png"));
  const long csv_bytes = static_cast<long>(fs::file_size(out / "summary.csv"));
  ASSERT_GT(png_bytes, json_bytes + 1024) << "the picture must be the larger file for the picture case";
  struct Case {
    std::string what, manifest;
    std::vector<std::string> extra;
    long limit;
    std::string file;
  };
  const std::vector<Case> cases = {
      // The picture is written during the item, the item file last.
      {"picture", m, {}, (json_bytes + png_bytes) / 2, (out / "items/banana.png").string()},
      {"item file", m_no_picture, {}, 512, (out / "items/banana.json").string()},
      // Every item done: only summary.csv is written.
      {"summary.csv", m, {"--resume"}, csv_bytes / 2, (out / "summary.csv").string()},
  };
  for (const bool worker : {false, true}) {
    for (const Case& c : cases) {
      SCOPED_TRACE(c.what + (worker ? " (worker processes)" : ""));
      std::vector<std::string> args = {"run", c.manifest, "--out", out.string(), "--threads", "1"};
      args.insert(args.end(), c.extra.begin(), c.extra.end());
      if (worker) args.insert(args.end(), {"--item-timeout", "300"});
      const CliRun r = runCliWithFileSizeLimit(args, c.limit);
      expectFault(r, c.file, "EFBIG");
      EXPECT_EQ(snapshot(out), before) << "item files, pictures and summary.csv are as the clean run left them";
      EXPECT_TRUE(tempLeftovers(out).empty());
    }
  }
  // Nothing was lost: a resume has nothing to do.
  const CliRun r = runCli({"run", m, "--out", out.string(), "--resume"});
  EXPECT_EQ(json::parse(r.out)["skipped"], 2) << r.out << r.err;
}

// ENOSPC: a small tmpfs in a private mount namespace (needs root or unprivileged user namespaces).
// One shell script inside the namespace prepares old outputs, fills the file system and runs the
// commands; what it saw is written outside the tmpfs, which vanishes with the namespace.
TEST_F(WriteFaults, FullFileSystem) {
  const fs::path dir = scratch() / "enospc";
  const fs::path mnt = dir / "mnt", report = dir / "report";
  fs::create_directories(mnt);
  fs::create_directories(report);
  const std::string m = writeManifest(dir, /*render=*/false);
  const std::string probe = "unshare -m sh -c 'mount -t tmpfs -o size=4m tmpfs " + mnt.string() + "' > /dev/null 2>&1";
  const std::string probe_user =
      "unshare -rm sh -c 'mount -t tmpfs -o size=4m tmpfs " + mnt.string() + "' > /dev/null 2>&1";
  std::string unshare;
  if (::system(probe.c_str()) == 0)
    unshare = "unshare -m";
  else if (::system(probe_user.c_str()) == 0)
    unshare = "unshare -rm";
  else
    GTEST_SKIP() << "no private mount namespace with a tmpfs on this machine (needs root or user namespaces)";

  const std::string bin = RAYGRASP_BIN, M = mnt.string(), R = report.string();
  // Old outputs first (a plan's JSON and a complete run), their checksums, then the disk is filled
  // (dd stops at ENOSPC) and the same commands run again.
  const std::string script =
      "set -u; mount -t tmpfs -o size=4m tmpfs " + M + " || exit 90\n" + bin + " plan " + kBanana +
      " --candidates 10 --threads 1 --out " + M + "/g.json > /dev/null 2>&1\n" + bin + " run " + m + " --out " + M +
      "/run --threads 1 > /dev/null 2>&1\n" + "(cd " + M + " && find . -type f | sort | xargs sha1sum) > " + R +
      "/before\n" + "dd if=/dev/zero of=" + M + "/fill bs=4k > /dev/null 2>&1\n" + bin + " plan " + kBanana +
      " --candidates 10 --threads 1 --out " + M + "/g.json > " + R + "/plan.out 2> " + R + "/plan.err; echo $? > " + R +
      "/plan.rc\n" + bin + " run " + m + " --out " + M + "/run --threads 1 > " + R + "/run.out 2> " + R +
      "/run.err; echo $? > " + R + "/run.rc\n" + bin + " run " + m + " --out " + M +
      "/run --threads 1 --item-timeout 300 > " + R + "/runw.out 2> " + R + "/runw.err; echo $? > " + R + "/runw.rc\n" +
      "rm -f " + M + "/fill\n" + "(cd " + M + " && find . -type f | sort | xargs sha1sum) > " + R + "/after\n" +
      "(cd " + M + " && find . -name '*.tmp*' -o -name '*.prev') > " + R + "/leftovers\n";
  raygrasp::writeFileAtomic((dir / "script.sh").string(), script);
  const int rc = ::system((unshare + " sh " + (dir / "script.sh").string()).c_str());
  ASSERT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) != 90) << "mount failed inside the namespace";
  auto read = [&](const std::string& name) { return raygrasp::readFile((report / name).string()); };
  auto expectEnospc = [&](const std::string& name, const std::string& file) {
    SCOPED_TRACE(name);
    CliRun r;
    r.exit_code = std::stoi(read(name + ".rc"));
    r.signal = 0;
    r.err = read(name + ".err");
    expectFault(r, file, "ENOSPC");
  };
  expectEnospc("plan", M + "/g.json");
  expectEnospc("run", M + "/run");
  expectEnospc("runw", M + "/run");
  EXPECT_FALSE(read("before").empty());
  EXPECT_EQ(read("after"), read("before")) << "every old output is as it was";
  EXPECT_EQ(read("leftovers"), "") << "no temp file is left";
}

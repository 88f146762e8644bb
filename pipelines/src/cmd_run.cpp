// raygrasp run MANIFEST.yaml --out DIR [--shard K/N] [--resume [--retry-failed]] [--threads T]
//              [--item-timeout S]
// Dataset runs over a YAML manifest (README "Dataset runs"; dataset_run.hpp).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli_checks.hpp"
#include "commands.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/pipelines/dataset_run.hpp"
#include "raygrasp/pipelines/manifest.hpp"

namespace raygrasp::cli {
namespace {

struct RunArgs {
  std::string manifest, out_dir, shard = "0/1";
  bool resume = false, retry_failed = false;
  int threads = 0;
  double item_timeout_s = 0.0;
};

std::string clock(double s) {
  if (!(s >= 0) || !std::isfinite(s)) return "--:--";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

/// One self-overwriting line on a terminal: [#####.....] 3/10  banana  elapsed 0:12  ETA 0:31
void drawProgress(const DatasetProgress& p) {
  const int width = 30;
  const double frac = p.total ? double(p.done) / double(p.total) : 1.0;
  const int filled = static_cast<int>(std::lround(frac * width));
  std::string bar(filled, '#');
  bar += std::string(width - filled, '.');
  std::string id = p.current_id.size() > 24 ? p.current_id.substr(0, 21) + "..." : p.current_id;
  std::fprintf(stderr, "\r\033[K[%s] %zu/%zu  %-24s elapsed %s  ETA %s", bar.c_str(), p.done, p.total, id.c_str(),
               clock(p.elapsed_s).c_str(), p.done == p.total ? "0:00" : clock(p.eta_s).c_str());
  if (p.done == p.total) std::fputc('\n', stderr);
  std::fflush(stderr);
}

int runCommand(const RunArgs& a) {
  const Manifest manifest = loadManifest(a.manifest);
  DatasetRunOptions o;
  o.out_dir = a.out_dir;
  o.shard = parseShard(a.shard);
  o.resume = a.resume;
  o.retry_failed = a.retry_failed;
  o.item_timeout_s = a.item_timeout_s;
  o.threads = a.threads;
  if (::isatty(STDERR_FILENO)) o.on_progress = drawProgress;
  const DatasetRunResult r = runDataset(manifest, o);

  nlohmann::json j = {{"manifest", a.manifest},
                      {"out", a.out_dir},
                      {"shard", std::to_string(o.shard.index) + "/" + std::to_string(o.shard.count)},
                      {"items", r.shard_items},
                      {"run", r.run},
                      {"skipped", r.skipped},
                      {"ok", r.ok},
                      {"no_grasp", r.no_grasp},
                      {"failed", r.failed},
                      {"failed_ids", r.failed_ids},
                      {"timed_out", r.timed_out},
                      {"summary_csv", a.out_dir + "/summary.csv"},
                      {"summary_rows", r.summary_rows},
                      {"exit_status", r.exit_status}};
  std::cout << j.dump() << std::endl;
  for (const std::string& id : r.failed_ids)
    std::cerr << "raygrasp run: item '" << id << "' failed (see " << a.out_dir << "/items/" << id << ".json)\n";
  return r.exit_status;
}

}  // namespace

void addRunCommand(CLI::App& app, Action& action) {
  auto args = std::make_shared<RunArgs>();
  auto* sub = app.add_subcommand(
      "run",
      "Plan grasps for every item of a YAML dataset manifest (meshes and scans). Each item writes "
      "DIR/items/<id>.json atomically; DIR/summary.csv is rebuilt from all item files at the end, so "
      "shards sharing DIR merge. Exit 0: all items ran (some found grasps); 1: nothing failed but no "
      "item found a grasp; 2: bad manifest or options; 4: some items failed (recorded with their reason).");
  sub->add_option("manifest", args->manifest,
                  "YAML manifest: defaults (hand, candidates, seed, measure, friction, render, intrinsics) and "
                  "items [{id, mesh: PATH | scan: PATH, overrides...}]; paths relative to the manifest")
      ->required();
  sub->add_option("--out", args->out_dir, "output folder (created if missing; shards may share it)")->required();
  sub->add_option("--shard", args->shard,
                  "K/N: run every N-th item starting at item K (K is 0-based: 0 <= K < N), e.g. "
                  "--shard $SLURM_ARRAY_TASK_ID/4")
      ->capture_default_str();
  sub->add_flag("--resume", args->resume,
                "skip items whose DIR/items/<id>.json already records a result (ok or no_grasp); failed "
                "items are run again (items that timed out only with --retry-failed)");
  sub->add_flag("--retry-failed", args->retry_failed,
                "with --resume: also run again the items that failed by timing out");
  sub->add_option("--item-timeout", args->item_timeout_s,
                  "wall-time limit per item in seconds (items whose manifest sets no item_timeout); an item over it "
                  "is stopped and recorded as failed (\"timed out after S s\"), the run goes on. With a limit every "
                  "item runs in its own worker process. 0 = none")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  sub->add_option("--threads", args->threads, "planner threads per item; 0 = all cores (results do not depend on it)")
      ->capture_default_str()
      ->check(countIn(0, 1024));
  sub->callback([&action, args] { action = [args]() -> int { return runCommand(*args); }; });
}

}  // namespace raygrasp::cli

#pragma once
// Dataset runs (`raygrasp run`): the items of a manifest shard, one result file per item written
// atomically, resume, and a summary table rebuilt from the item files (so shards that share an
// output folder merge by themselves). See README "Dataset runs".
//
// Output folder DIR:
//   DIR/items/<id>.json   one per finished item (written last, atomically: temp file + rename)
//   DIR/items/<id>/       scan items: the scan flow's folder (built as a temp folder, renamed)
//   DIR/items/<id>.png    mesh items with `render: true`
//   DIR/summary.csv       one row per item file, in manifest order (atomic, under a file lock)

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <optional>
#include <vector>

#include "raygrasp/pipelines/manifest.hpp"

namespace raygrasp {

/// How an item ended: Ok (grasps found), NoGrasp (ran, nothing force-closure / no object) or
/// Failed (bad input: missing file, broken mesh, ...; a crash or a timeout).
enum class ItemStatus { Ok, NoGrasp, Failed };
const char* itemStatusName(ItemStatus s);  ///< "ok" | "no_grasp" | "failed" (item files, summary.csv)
/// The status a name stands for; nullopt for anything else.
std::optional<ItemStatus> parseItemStatus(const std::string& name);

/// What one item's flow produced.
struct ItemOutcome {
  ItemStatus status = ItemStatus::Ok;
  std::string reason;     ///< one line; why no_grasp / failed
  nlohmann::json result;  ///< the flow's output JSON (plan output, or the scan summary.json)
};

/// Runs one item. `work_dir` is an empty temp folder for the item's extra files (scan items
/// write their folder there; it becomes DIR/items/<id>/ when the item succeeds or finds
/// nothing); `picture_path` is where a mesh item's picture goes if settings.render (else empty).
/// May throw: InputError becomes a failed item with its message as the reason, so does any
/// other std::exception (reason prefixed "internal error: "); OutputError (an output could not
/// be written: full disk, file-size limit) stops the whole run instead (see runDataset).
using ItemRunner = std::function<ItemOutcome(const ManifestItem& item, const std::string& work_dir,
                                             const std::string& picture_path, int threads)>;

/// The real runners: mesh items through runPlanFlow (plan_flow.hpp), scan items through
/// runScanFlow (scan_flow.hpp).
ItemRunner defaultItemRunner();

struct DatasetProgress {
  std::size_t done = 0, total = 0;  ///< items of this shard finished (run or skipped) / all
  std::string current_id;           ///< the item about to run ("" when finished)
  double elapsed_s = 0.0;
  double eta_s = -1.0;  ///< < 0: unknown (nothing run yet)
};

struct DatasetRunOptions {
  std::string out_dir;
  Shard shard;
  bool resume = false;  ///< skip items whose DIR/items/<id>.json says ok or no_grasp
  /// With resume: also run items again that failed by timing out (other failed items always
  /// run again on resume; a timed-out item would most likely time out again).
  bool retry_failed = false;
  /// Wall-time limit per item in seconds for items whose manifest sets no `item_timeout`;
  /// 0: none. With a limit (here or in the manifest) the items of the shard run in a forked
  /// worker process, killed (SIGKILL) when an item's time is up: the item is recorded as
  /// failed, reason "timed out after S s", "timed_out": true, and the run goes on with a new
  /// worker. Whatever the flow was doing (mesh loading, segmentation, planning) stops, and
  /// nothing it left behind survives. A worker that crashes is a failed item too.
  double item_timeout_s = 0.0;
  int threads = 0;  ///< planner threads per item; 0 = all cores (never changes results)
  /// Called before each item and once at the end (the command line draws its progress bar).
  std::function<void(const DatasetProgress&)> on_progress;
};

struct DatasetRunResult {
  std::size_t shard_items = 0;                   ///< items of this shard
  std::size_t run = 0, skipped = 0;              ///< run now / skipped by --resume
  std::size_t ok = 0, no_grasp = 0, failed = 0;  ///< final status of the shard's items
  std::vector<std::string> failed_ids;
  std::size_t timed_out = 0;     ///< of `failed`: stopped by the time limit (run now or skipped)
  std::size_t summary_rows = 0;  ///< rows of DIR/summary.csv after the rebuild
  /// 0: no item of the shard failed and at least one found a grasp (or the shard is empty);
  /// 1: nothing failed but no item found a grasp; 4: some items failed (see failed_ids).
  int exit_status = 0;
};

/// Runs the shard's items in manifest order. InputError if DIR cannot be created. OutputError
/// when an output cannot be written (full disk, file-size limit): the run stops at once, the
/// item being run keeps its previous result file (or none, like an item never run), its temp
/// files and folders are removed, every other file of DIR is untouched; --resume continues.
DatasetRunResult runDataset(const Manifest& manifest, const DatasetRunOptions& options,
                            const ItemRunner& runner = defaultItemRunner());

/// Rebuilds DIR/summary.csv from the item files of `manifest`'s items that exist (all shards),
/// atomically, under an exclusive lock on DIR/.summary.lock. Returns the number of rows.
/// Columns: id, kind, status, best_quality, candidates, accepted, generation_failed, spread,
/// support, reach, collision, not_force_closure, objects, time_s, reason.
std::size_t rebuildSummaryCsv(const Manifest& manifest, const std::string& out_dir);

/// The item-file JSON without timing: every "timing" member removed at any depth, and "time_s".
/// Two runs of the same item (any shard, resumed or not) give equal stripped JSON.
nlohmann::json withoutTiming(nlohmann::json j);

}  // namespace raygrasp

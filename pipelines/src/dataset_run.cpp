// Dataset runs: shard selection, per-item atomic results, resume, summary rebuild (dataset_run.hpp).
#include "raygrasp/pipelines/dataset_run.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <optional>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <set>
#include <sstream>
#include <system_error>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/pipelines/plan_flow.hpp"
#include "raygrasp/pipelines/scan_flow.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace raygrasp {
namespace {

using Clock = std::chrono::steady_clock;

const char* const kRejections[] = {"generation_failed", "spread", "support", "reach", "collision", "not_force_closure"};
// The hand-first generators' stages (issue 14): summed and reported in the figures' JSON.
const char* const kHandFirstRejections[] = {"approach", "friction_cone", "palm_collision", "few_contacts"};

// '#' never occurs in an item id, so a temp folder ".tmp#<id>#..." belongs to exactly one item.
std::string tempDirPrefix(const std::string& id) { return ".tmp#" + id + "#"; }

fs::path itemsDir(const std::string& out_dir) { return fs::path(out_dir) / "items"; }
fs::path itemFile(const std::string& out_dir, const std::string& id) { return itemsDir(out_dir) / (id + ".json"); }

/// Best quality of a grasp list (best first): grasps[0].quality (number or {"value": ...}).
std::optional<double> firstQuality(const json& grasps) {
  if (!grasps.is_array() || grasps.empty() || !grasps[0].is_object() || !grasps[0].contains("quality")) return {};
  const json& q = grasps[0]["quality"];
  if (q.is_number()) return q.get<double>();
  if (q.is_object() && q.contains("value") && q["value"].is_number()) return q["value"].get<double>();
  return {};
}

/// Adds a planner "stats" object ({candidates, accepted, rejected{...}}) into `acc`.
void addStats(json& acc, const json& stats) {
  if (!stats.is_object()) return;
  auto add = [&](const std::string& key, const json& v) {
    if (v.is_number_integer()) acc[key] = acc.value(key, 0LL) + v.get<long long>();
  };
  add("candidates", stats.value("candidates", json()));
  add("accepted", stats.value("accepted", json()));
  const json rej = stats.value("rejected", json::object());
  for (const char* k : kRejections) add(k, rej.is_object() ? rej.value(k, json()) : stats.value(k, json()));
  for (const char* k : kHandFirstRejections)
    if (rej.is_object() && rej.contains(k)) add(k, rej[k]);
}

/// The table figures of an item from its flow output: best quality, summed planner stats and,
/// for scans, the number of objects.
json itemFigures(ItemKind kind, const json& result_in) {
  const json result = result_in.is_object() ? result_in : json::object();
  json fig = json::object();
  json stats = json::object();
  std::optional<double> best;
  if (kind == ItemKind::Mesh) {
    best = firstQuality(result.value("grasps", json()));
    addStats(stats, result.value("stats", json()));
  } else if (result.contains("objects") && result["objects"].is_array()) {
    fig["objects"] = result["objects"].size();
    for (const json& o : result["objects"]) {
      if (!o.is_object()) continue;
      const auto q = firstQuality(o.value("grasps", json()));
      if (q && (!best || *q > *best)) best = q;
      addStats(stats, o.value("stats", json()));
    }
  }
  fig["best_quality"] = best ? json(*best) : json(nullptr);
  fig["candidates"] = stats.value("candidates", json(nullptr));
  fig["accepted"] = stats.value("accepted", json(nullptr));
  json rej = json::object();
  for (const char* k : kRejections) rej[k] = stats.value(k, json(nullptr));
  for (const char* k : kHandFirstRejections)
    if (stats.contains(k)) rej[k] = stats[k];
  fig["rejections"] = rej;
  return fig;
}

/// The flows end some reasons with their run time, e.g. "... (231.7 ms)"; the item file keeps
/// timing in "timing" only, so that results of two runs compare equal.
std::string withoutTrailingTime(std::string reason) {
  static const std::regex time_suffix(R"(\s*\(\s*[0-9]+(\.[0-9]+)?\s*(ms|s)\s*\)\s*$)");
  return std::regex_replace(reason, time_suffix, "");
}

json settingsJson(const ManifestItem& item) {
  const ItemSettings& s = item.settings;
  json j = {{"hand", s.hand}, {"candidates", s.candidates}, {"seed", s.seed}};
  if (item.kind == ItemKind::Mesh) {
    j["measure"] = s.measure;
    j["friction"] = s.friction;
    j["render"] = s.render;
  }
  if (!s.intrinsics.empty()) j["intrinsics"] = s.intrinsics;
  if (s.generator != "default") j["generator"] = s.generator;
  return j;
}

/// The item file's status if it exists and parses ("" otherwise).
std::string existingStatus(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return "";
  try {
    const json j = json::parse(readFile(file.string()));
    return j.is_object() && j.contains("status") && j["status"].is_string() ? j["status"].get<std::string>() : "";
  } catch (const std::exception&) {
    return "";  // unreadable: treat as not done (cannot happen with atomic writes)
  }
}

/// Removes what a killed earlier attempt at `id` may have left: its temp folders and the temp
/// files of writeFileAtomic ("<name>.tmp.XXXXXX") next to its outputs.
void removeLeftovers(const fs::path& dir, const std::string& id, const std::set<std::string>& item_files) {
  std::error_code ec;
  const std::string prefix = tempDirPrefix(id);
  std::vector<fs::path> doomed;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) == 0) {
      doomed.push_back(e.path());
      continue;
    }
    for (const char* ext : {".json.tmp.", ".png.tmp."}) {
      const std::string p = id + ext;
      if (name.size() == p.size() + 6 && name.rfind(p, 0) == 0 && !item_files.count(name)) doomed.push_back(e.path());
    }
  }
  for (const auto& p : doomed) fs::remove_all(p, ec);
}

std::string hostTag() {
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0) host[0] = 0;
  std::string h(host);
  for (char& c : h)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.')) c = '_';
  return h + "-" + std::to_string(::getpid());
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

std::string csvNumber(const json& v) {
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.9g", v.get<double>());
    return buf;
  }
  return "";
}

/// Exclusive advisory lock on a file, released on destruction.
class FileLock {
 public:
  explicit FileLock(const std::string& path) : fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
    if (fd_ < 0) throw InputError(path + ": cannot create the lock file");
    while (::flock(fd_, LOCK_EX) != 0) {
      if (errno != EINTR) break;
    }
  }
  ~FileLock() {
    if (fd_ >= 0) ::close(fd_);  // closing releases the lock
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

}  // namespace

json withoutTiming(json j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      const std::string& k = it.key();
      const bool timing = k == "timing" || k == "time_s" ||
                          (k.size() >= 6 && k.compare(k.size() - 6, 6, "wall_s") == 0);
      if (timing) {
        it = j.erase(it);
      } else {
        *it = withoutTiming(*it);
        ++it;
      }
    }
  } else if (j.is_array()) {
    for (auto& v : j) v = withoutTiming(v);
  }
  return j;
}

ItemRunner defaultItemRunner() {
  return [](const ManifestItem& item, const std::string& work_dir, const std::string& picture_path,
            int threads) -> ItemOutcome {
    ItemOutcome out;
    const ItemSettings& s = item.settings;
    if (item.kind == ItemKind::Mesh) {
      PlanFlowOptions o;
      o.hand = s.hand;
      o.planner.num_candidates = s.candidates;
      o.planner.seed = s.seed;
      o.planner.threads = threads;
      o.planner.friction = s.friction;
      o.setMeasure(s.measure);
      o.setGenerator(s.generator);
      o.render_path = picture_path;
      const PlanFlowResult r = runPlanFlow(item.path, o);
      out.status = r.exit_status == 0 ? "ok" : "no_grasp";
      out.reason = r.reason;
      out.result = r.output;
    } else {
      ScanFlowOptions o;
      o.hand = s.hand;
      o.candidates = s.candidates;
      o.seed = s.seed;
      o.threads = threads;
      o.friction = s.friction;
      o.measure = parseMeasure(s.measure);
      o.intrinsics_path = s.intrinsics;
      o.generator = parseGenerator(s.generator);
      o.progress = false;
      const ScanFlowResult r = runScanFlow(item.path, o, work_dir);
      out.status = r.exit_status == 0 ? "ok" : "no_grasp";
      out.reason = r.reason;
      out.result = r.summary;
    }
    return out;
  };
}

std::size_t rebuildSummaryCsv(const Manifest& manifest, const std::string& out_dir) {
  FileLock lock((fs::path(out_dir) / ".summary.lock").string());
  std::ostringstream csv;
  csv << "id,kind,status,best_quality,candidates,accepted";
  for (const char* k : kRejections) csv << ',' << k;
  csv << ",objects,time_s,reason\n";
  std::size_t rows = 0;
  for (const ManifestItem& item : manifest.items) {
    const fs::path file = itemFile(out_dir, item.id);
    std::error_code ec;
    if (!fs::is_regular_file(file, ec)) continue;
    json j;
    try {
      j = json::parse(readFile(file.string()));
    } catch (const std::exception&) {
      continue;  // not one of ours
    }
    if (!j.is_object()) continue;
    auto get = [](const json& o, const char* key) { return o.is_object() && o.contains(key) ? o[key] : json(); };
    auto str = [&](const json& o, const char* key) {
      const json v = get(o, key);
      return v.is_string() ? v.get<std::string>() : std::string();
    };
    const json rej = get(j, "rejections");
    csv << csvField(item.id) << ',' << csvField(str(j, "kind")) << ',' << csvField(str(j, "status")) << ','
        << csvNumber(get(j, "best_quality")) << ',' << csvNumber(get(j, "candidates")) << ','
        << csvNumber(get(j, "accepted"));
    for (const char* k : kRejections) csv << ',' << csvNumber(get(rej, k));
    csv << ',' << csvNumber(get(j, "objects")) << ',' << csvNumber(get(get(j, "timing"), "wall_s")) << ','
        << csvField(str(j, "reason")) << '\n';
    ++rows;
  }
  writeFileAtomic((fs::path(out_dir) / "summary.csv").string(), csv.str());
  return rows;
}

DatasetRunResult runDataset(const Manifest& manifest, const DatasetRunOptions& options, const ItemRunner& runner) {
  if (options.out_dir.empty()) throw InputError("run: --out DIR is required");
  if (options.threads < 0) throw InputError("run: --threads must be >= 0, found " + std::to_string(options.threads));
  const fs::path items_dir = itemsDir(options.out_dir);
  std::error_code ec;
  fs::create_directories(items_dir, ec);
  if (ec || !fs::is_directory(items_dir))
    throw InputError(options.out_dir + ": cannot create the output folder (" + ec.message() + ")");
  if (::access(items_dir.c_str(), W_OK) != 0) throw InputError(items_dir.string() + ": folder is not writable");

  std::set<std::string> item_files;
  for (const auto& it : manifest.items) item_files.insert(it.id + ".json");

  DatasetRunResult res;
  const std::vector<std::size_t> mine = shardIndices(manifest.items.size(), options.shard);
  res.shard_items = mine.size();
  const auto t_start = Clock::now();
  double run_s = 0.0;
  const std::string tag = hostTag();

  auto report = [&](std::size_t done, const std::string& current) {
    if (!options.on_progress) return;
    DatasetProgress p;
    p.done = done;
    p.total = mine.size();
    p.current_id = current;
    p.elapsed_s = std::chrono::duration<double>(Clock::now() - t_start).count();
    if (res.run > 0) p.eta_s = run_s / res.run * double(mine.size() - done);
    options.on_progress(p);
  };

  std::vector<std::string> final_status;
  for (std::size_t n = 0; n < mine.size(); ++n) {
    const ManifestItem& item = manifest.items[mine[n]];
    const fs::path file = itemFile(options.out_dir, item.id);
    if (options.resume) {
      const std::string st = existingStatus(file);
      if (st == "ok" || st == "no_grasp") {
        ++res.skipped;
        final_status.push_back(st);
        continue;
      }
    }
    report(n, item.id);
    // The item is "not done" from here until its file is written last: a kill at any point
    // leaves no result for it, and --resume runs it again.
    fs::remove(file, ec);
    removeLeftovers(items_dir, item.id, item_files);
    const fs::path work = items_dir / (tempDirPrefix(item.id) + tag);
    const fs::path final_dir = items_dir / item.id;
    const fs::path picture = items_dir / (item.id + ".png");
    fs::create_directories(work, ec);
    if (ec) throw InputError(work.string() + ": cannot create a temporary folder (" + ec.message() + ")");

    const auto t0 = Clock::now();
    ItemOutcome out;
    try {
      const bool picture_wanted = item.kind == ItemKind::Mesh && item.settings.render;
      out = runner(item, work.string(), picture_wanted ? picture.string() : std::string(), options.threads);
      if (out.status != "ok" && out.status != "no_grasp") {
        if (out.reason.empty()) out.reason = "runner returned status '" + out.status + "'";
        out.status = "failed";
      }
    } catch (const InputError& e) {
      out = ItemOutcome{"failed", e.what(), json()};
    } catch (const std::exception& e) {
      out = ItemOutcome{"failed", std::string("internal error: ") + e.what(), json()};
    }
    const double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();

    // Scan outputs: replace the item's folder by the finished temp folder.
    fs::remove_all(final_dir, ec);
    if (out.status != "failed" && item.kind == ItemKind::Scan) {
      fs::rename(work, final_dir, ec);
      if (ec) {
        out = ItemOutcome{"failed", final_dir.string() + ": cannot move the item folder in place (" + ec.message() + ")", json()};
      }
    }
    fs::remove_all(work, ec);
    if (out.status == "failed") fs::remove(picture, ec);

    json j = {{"id", item.id},
              {"kind", itemKindName(item.kind)},
              {"source", item.source},
              {"settings", settingsJson(item)},
              {"status", out.status},
              {"reason", withoutTrailingTime(out.reason)}};
    j.update(itemFigures(item.kind, out.result));
    if (item.kind == ItemKind::Scan && out.status != "failed") j["folder"] = item.id;
    if (item.kind == ItemKind::Mesh && item.settings.render && out.status != "failed") j["picture"] = item.id + ".png";
    j["result"] = out.result;
    j["timing"] = {{"wall_s", wall_s}, {"threads", options.threads}};
    writeFileAtomic(file.string(), j.dump(2) + "\n");

    ++res.run;
    run_s += wall_s;
    final_status.push_back(out.status);
    if (out.status == "failed") res.failed_ids.push_back(item.id);
  }
  for (const auto& st : final_status) {
    if (st == "ok") ++res.ok;
    else if (st == "no_grasp") ++res.no_grasp;
    else ++res.failed;
  }
  report(mine.size(), "");
  res.summary_rows = rebuildSummaryCsv(manifest, options.out_dir);
  if (res.failed > 0) res.exit_status = 4;
  else if (res.ok == 0 && res.no_grasp > 0) res.exit_status = 1;
  else res.exit_status = 0;
  return res;
}

}  // namespace raygrasp

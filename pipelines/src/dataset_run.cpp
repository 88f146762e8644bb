// Dataset runs: shard selection, per-item atomic results, resume, summary rebuild (dataset_run.hpp).
#include "raygrasp/pipelines/dataset_run.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <optional>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <regex>
#include <set>
#include <sstream>
#include <system_error>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/pipelines/plan_flow.hpp"
#include "raygrasp/pipelines/grasp_output.hpp"
#include "raygrasp/pipelines/scan_flow.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace raygrasp {
namespace {

using Clock = std::chrono::steady_clock;

const char* const kRejections[] = {"generation_failed", "spread", "support", "reach", "collision", "not_force_closure"};
// The hand-first generators' stages (issue 14): summed and reported in the figures' JSON.
const char* const kHandFirstRejections[] = {"approach", "friction_cone", "palm_collision", "few_contacts",
                                            "off_object"};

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

json settingsJson(const ManifestItem& item, double timeout_s) {
  const ItemSettings& s = item.settings;
  json j = {{"hand", s.hand}, {"candidates", s.candidates}, {"seed", s.seed}};
  if (item.kind == ItemKind::Mesh) {
    j["measure"] = measureName(s.measure);
    j["friction"] = s.friction;
    j["render"] = s.render;
  }
  if (!s.intrinsics.empty()) j["intrinsics"] = s.intrinsics;
  if (!s.sensor_pose.empty()) j["sensor_pose"] = s.sensor_pose;
  if (s.generator != Generator::Default) j["generator"] = generatorName(s.generator);
  if (s.contact_model) j["contact_model"] = contactModelName(*s.contact_model);
  if (s.scale != 1.0) j["scale"] = s.scale;
  if (timeout_s > 0) j["item_timeout_s"] = timeout_s;
  return j;
}

/// What an item file says about resuming: its status, and whether it failed by timing out.
struct ExistingResult {
  std::optional<ItemStatus> status;  ///< unset when there is no readable item file
  bool timed_out = false;
};

/// The item file's status if it exists and parses ("" otherwise).
ExistingResult existingResult(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return {};
  try {
    const json j = json::parse(readFile(file.string()));
    if (!j.is_object() || !j.contains("status") || !j["status"].is_string()) return {};
    ExistingResult r;
    r.status = parseItemStatus(j["status"].get<std::string>());
    r.timed_out = j.value("timed_out", false) == true;
    return r;
  } catch (const std::exception&) {
    return {};  // unreadable: treat as not done (cannot happen with atomic writes)
  }
}

// The previous result file of an item while the item runs again: restored if the run stops on a
// write fault, removed when the new result is in place (a kill in between leaves it: it is a
// leftover then, removed by the next run of the shard).
const char* const kPrevSuffix = ".json.prev";

/// The item id a leftover name in DIR/items belongs to, or "" if `name` is no leftover: a temp
/// folder ".tmp#<id>#<host-pid>", a writeFileAtomic temp file "<id>.json.tmp.XXXXXX" or
/// "<id>.png.tmp.XXXXXX", or a previous result "<id>.json.prev". A name that is some item's own
/// result file ("<id>.json" for an id ending in ".json.tmp.XXXXXX") is never a leftover.
std::string leftoverOwner(const std::string& name, const std::set<std::string>& item_files) {
  if (name.rfind(".tmp#", 0) == 0) {
    const auto end = name.find('#', 5);
    return end == std::string::npos ? std::string() : name.substr(5, end - 5);
  }
  if (item_files.count(name)) return "";
  for (const char* ext : {".json.tmp.", ".png.tmp."}) {
    const std::size_t len = std::strlen(ext) + 6;
    if (name.size() > len && name.compare(name.size() - len, std::strlen(ext), ext) == 0)
      return name.substr(0, name.size() - len);
  }
  const std::size_t len = std::strlen(kPrevSuffix);
  if (name.size() > len && name.compare(name.size() - len, len, kPrevSuffix) == 0)
    return name.substr(0, name.size() - len);
  return "";
}

/// Removes everything a killed earlier attempt at the items `ids` may have left in `dir` (one
/// pass over the folder). Only the process running an item creates its temp files, so the
/// leftovers of this shard's items are never in use by another shard.
void removeLeftovers(const fs::path& dir, const std::set<std::string>& ids, const std::set<std::string>& item_files) {
  std::error_code ec;
  std::vector<fs::path> doomed;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string owner = leftoverOwner(e.path().filename().string(), item_files);
    if (!owner.empty() && ids.count(owner)) doomed.push_back(e.path());
  }
  for (const auto& p : doomed) fs::remove_all(p, ec);
}

// ---- Worker processes (item time limits) ----------------------------------------------------

/// What a worker sends back through its pipe: the outcome, or the error that ended the item.
json outcomeToJson(const ItemOutcome& o) {
  return {{"status", itemStatusName(o.status)}, {"reason", o.reason}, {"result", o.result}};
}

struct WorkerReport {
  ItemOutcome outcome;
  bool timed_out = false;
  std::string output_error;  ///< non-empty: the worker hit a write fault (rethrown as OutputError)
};

bool writeAll(int fd, const std::string& bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return true;
}

std::string formatSeconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

/// Reads exactly `n` bytes by `deadline` (none when `timed`is false). 1: done, 0: end of pipe or
/// error (the worker died), -1: the deadline passed.
int readExactly(int fd, char* dst, std::size_t n, bool timed, Clock::time_point deadline) {
  while (n > 0) {
    int wait_ms = -1;
    if (timed) {
      const double left_s = std::chrono::duration<double>(deadline - Clock::now()).count();
      if (left_s <= 0) return -1;
      wait_ms = static_cast<int>(std::min(left_s * 1000.0 + 1.0, 3600.0 * 1000.0));
    }
    pollfd pfd{fd, POLLIN, 0};
    const int pr = ::poll(&pfd, 1, wait_ms);
    if (pr < 0 && errno == EINTR) continue;
    if (pr == 0) continue;  // the deadline is checked above
    const ssize_t got = ::read(fd, dst, n);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return 0;
    dst += got;
    n -= static_cast<std::size_t>(got);
  }
  return 1;
}

/// A forked worker process that runs items one after another (the library start-up, ~0.4 s of
/// TBB/Embree initialisation, is paid once per worker, not per item) and answers each request
/// with the item's outcome as JSON through a pipe. The parent waits for an answer until the
/// item's deadline and kills the worker there (a new worker serves the next item). The worker
/// runs the flow exactly as the run would in-process (same code, same seed: same result) and dies
/// with its parent (PR_SET_PDEATHSIG), so a killed shard leaves no orphan writing into DIR.
/// Messages are a 4-byte length and JSON: request {item, work, picture, threads}, answer
/// {status, reason, result} or {output_error}.
class WorkerProcess {
 public:
  WorkerProcess(const Manifest& manifest, const ItemRunner& runner) : manifest_(manifest), runner_(runner) {}
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;
  ~WorkerProcess() { stop(false); }

  WorkerReport run(std::size_t item_index, const std::string& work_dir, const std::string& picture_path, int threads,
                   double timeout_s) {
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(timeout_s > 0 ? timeout_s : 0.0));
    if (pid_ < 0) start();
    WorkerReport rep;
    const json request = {{"item", item_index}, {"work", work_dir}, {"picture", picture_path}, {"threads", threads}};
    const std::string req = request.dump();
    const std::uint32_t len = static_cast<std::uint32_t>(req.size());
    int got = writeAll(to_fd_, std::string(reinterpret_cast<const char*>(&len), 4) + req) ? 1 : 0;
    std::uint32_t answer_len = 0;
    std::string answer;
    if (got == 1) got = readExactly(from_fd_, reinterpret_cast<char*>(&answer_len), 4, timeout_s > 0, deadline);
    if (got == 1) {
      answer.resize(answer_len);
      got = readExactly(from_fd_, answer.data(), answer_len, timeout_s > 0, deadline);
    }
    if (got == -1) {
      stop(true);
      rep.timed_out = true;
      rep.outcome = ItemOutcome{ItemStatus::Failed, "timed out after " + formatSeconds(timeout_s) + " s", json()};
      return rep;
    }
    if (got == 0) {
      const int status = stop(false);
      const std::string how = WIFSIGNALED(status) ? "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" +
                                                        strsignal(WTERMSIG(status)) + ")"
                                                  : "exited with status " + std::to_string(WEXITSTATUS(status));
      rep.outcome = ItemOutcome{ItemStatus::Failed, "internal error: the item's worker process " + how, json()};
      return rep;
    }
    json msg;
    try {
      msg = json::parse(answer);
    } catch (const std::exception&) {
      msg = json();
    }
    if (msg.is_object() && msg.contains("output_error")) {
      rep.output_error = msg["output_error"].get<std::string>();
      return rep;
    }
    const std::optional<ItemStatus> status = parseItemStatus(msg.value("status", std::string()));
    rep.outcome.status = status.value_or(ItemStatus::Failed);
    rep.outcome.reason = msg.value("reason", std::string("internal error: unreadable answer from the worker process"));
    rep.outcome.result = msg.value("result", json());
    return rep;
  }

 private:
  void start() {
    int down[2], up[2];
    if (::pipe2(down, O_CLOEXEC) != 0)
      throw InputError(std::string("run: cannot create a pipe (") + std::strerror(errno) + ")");
    if (::pipe2(up, O_CLOEXEC) != 0) {
      ::close(down[0]);
      ::close(down[1]);
      throw InputError(std::string("run: cannot create a pipe (") + std::strerror(errno) + ")");
    }
    const pid_t parent = ::getpid();
    std::fflush(nullptr);  // nothing buffered is written twice
    const pid_t pid = ::fork();
    if (pid < 0) {
      const int err = errno;
      for (int fd : {down[0], down[1], up[0], up[1]}) ::close(fd);
      throw InputError(std::string("run: cannot start a worker process (") + std::strerror(err) + ")");
    }
    if (pid == 0) {
      ::close(down[1]);
      ::close(up[0]);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(3);  // the parent died before the line above
      ::signal(SIGPIPE, SIG_DFL);
      serve(down[0], up[1]);
      ::_exit(0);  // no atexit handlers, no stdio flush: the parent owns those
    }
    ::close(down[0]);
    ::close(up[1]);
    // A worker that died between two items must not kill the run through its closed pipe: the
    // write fails with EPIPE instead and the item is recorded as failed.
    ::signal(SIGPIPE, SIG_IGN);
    pid_ = pid;
    to_fd_ = down[1];
    from_fd_ = up[0];
  }

  [[noreturn]] void serve(int in, int out) {
    for (;;) {
      std::uint32_t len = 0;
      if (readExactly(in, reinterpret_cast<char*>(&len), 4, false, Clock::now()) != 1) ::_exit(0);
      std::string req(len, '\0');
      if (readExactly(in, req.data(), len, false, Clock::now()) != 1) ::_exit(0);
      json msg;
      try {
        const json r = json::parse(req);
        const ManifestItem& item = manifest_.items.at(r["item"].get<std::size_t>());
        msg = outcomeToJson(
            runner_(item, r["work"].get<std::string>(), r["picture"].get<std::string>(), r["threads"].get<int>()));
      } catch (const OutputError& e) {
        msg = {{"output_error", e.what()}};
      } catch (const InputError& e) {
        msg = outcomeToJson(ItemOutcome{ItemStatus::Failed, e.what(), json()});
      } catch (const std::bad_alloc&) {
        msg = outcomeToJson(ItemOutcome{ItemStatus::Failed, "internal error: out of memory", json()});
      } catch (const std::exception& e) {
        msg = outcomeToJson(ItemOutcome{ItemStatus::Failed, std::string("internal error: ") + e.what(), json()});
      }
      const std::string body = msg.dump();
      const std::uint32_t n = static_cast<std::uint32_t>(body.size());
      if (!writeAll(out, std::string(reinterpret_cast<const char*>(&n), 4) + body)) ::_exit(3);
    }
  }

  /// Ends the worker (SIGKILL if `kill`, else closing its request pipe); its wait status.
  int stop(bool kill) {
    if (pid_ < 0) return 0;
    if (kill) ::kill(pid_, SIGKILL);
    ::close(to_fd_);
    ::close(from_fd_);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {}
    pid_ = -1;
    to_fd_ = from_fd_ = -1;
    return status;
  }

  const Manifest& manifest_;
  const ItemRunner& runner_;
  pid_t pid_ = -1;
  int to_fd_ = -1, from_fd_ = -1;
};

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
    if (fd_ < 0) throw OutputError(path + ": cannot create the lock file (" + describeErrno(errno) + ")");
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
      const bool timing =
          k == "timing" || k == "time_s" || (k.size() >= 6 && k.compare(k.size() - 6, 6, "wall_s") == 0);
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

const char* itemStatusName(ItemStatus s) {
  switch (s) {
    case ItemStatus::Ok:
      return "ok";
    case ItemStatus::NoGrasp:
      return "no_grasp";
    case ItemStatus::Failed:
      return "failed";
  }
  return "failed";
}

std::optional<ItemStatus> parseItemStatus(const std::string& name) {
  for (ItemStatus s : {ItemStatus::Ok, ItemStatus::NoGrasp, ItemStatus::Failed})
    if (name == itemStatusName(s)) return s;
  return std::nullopt;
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
      o.planner.measure = s.measure;
      o.planner.generator = s.generator;
      o.planner.contact_model = s.contact_model;
      o.mesh_scale = s.scale;
      o.render_path = picture_path;
      const PlanFlowResult r = runPlanFlow(item.path, o);
      out.status = r.exit_status == 0 ? ItemStatus::Ok : ItemStatus::NoGrasp;
      out.reason = r.reason;
      out.result = r.output;
    } else {
      ScanFlowOptions o;
      o.hand = s.hand;
      o.candidates = s.candidates;
      o.seed = s.seed;
      o.threads = threads;
      o.friction = s.friction;
      o.measure = s.measure;
      o.contact_model = s.contact_model;
      o.intrinsics_path = s.intrinsics;
      o.pcd_scale = s.scale;
      if (!s.sensor_pose.empty()) o.X_WS = loadRigidTransform(s.sensor_pose, "sensor_pose");
      o.generator = s.generator;
      const ScanFlowResult r = runScanFlow(item.path, o, work_dir);
      out.status = r.exit_status == 0 ? ItemStatus::Ok : ItemStatus::NoGrasp;
      out.reason = r.reason;
      out.result = r.summary;
    }
    return out;
  };
}

std::size_t rebuildSummaryCsv(const Manifest& manifest, const std::string& out_dir) {
  ignoreFileSizeSignal();
  FileLock lock((fs::path(out_dir) / ".summary.lock").string());
  // Only the holder of the lock writes summary.csv: any temp file of it now is a killed
  // writer's leftover.
  {
    std::error_code ec;
    std::vector<fs::path> stale;
    for (const auto& e : fs::directory_iterator(out_dir, ec))
      if (e.path().filename().string().rfind("summary.csv.tmp.", 0) == 0) stale.push_back(e.path());
    for (const auto& p : stale) fs::remove(p, ec);
  }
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
  if (!(options.item_timeout_s >= 0) || !std::isfinite(options.item_timeout_s))
    throw InputError("run: --item-timeout must be a finite number of seconds >= 0");
  ignoreFileSizeSignal();
  const fs::path items_dir = itemsDir(options.out_dir);
  std::error_code ec;
  fs::create_directories(items_dir, ec);
  if (ec || !fs::is_directory(items_dir))
    throw OutputError(options.out_dir + ": cannot create the output folder (" +
                      (ec ? describeErrno(ec.value()) : std::string("not a folder")) + ")");
  if (::access(items_dir.c_str(), W_OK) != 0) throw OutputError(items_dir.string() + ": folder is not writable");

  std::set<std::string> item_files;
  for (const auto& it : manifest.items) item_files.insert(it.id + ".json");

  DatasetRunResult res;
  const std::vector<std::size_t> mine = shardIndices(manifest.items.size(), options.shard);
  res.shard_items = mine.size();
  const auto t_start = Clock::now();
  double run_s = 0.0;
  const std::string tag = hostTag();

  // The shard's items are run by this process only: whatever a killed earlier run of the shard
  // left behind for them goes now, in one pass over the folder (a pass per item would cost
  // O(items) each: a 10,000-item run would spend seconds per item listing the folder).
  std::set<std::string> my_ids;
  for (std::size_t k : mine) my_ids.insert(manifest.items[k].id);
  removeLeftovers(items_dir, my_ids, item_files);

  auto timeoutOf = [&](const ManifestItem& item) {
    return item.settings.item_timeout_s > 0 ? item.settings.item_timeout_s : options.item_timeout_s;
  };
  // With a time limit anywhere in the shard every item runs in a worker process: the planner's
  // thread pool (TBB) must never have been started in a process that forks.
  bool use_workers = false;
  for (std::size_t k : mine) use_workers = use_workers || timeoutOf(manifest.items[k]) > 0;
  std::optional<WorkerProcess> worker;
  if (use_workers) worker.emplace(manifest, runner);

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

  std::vector<ExistingResult> final_status;
  for (std::size_t n = 0; n < mine.size(); ++n) {
    const ManifestItem& item = manifest.items[mine[n]];
    const fs::path file = itemFile(options.out_dir, item.id);
    if (options.resume) {
      const ExistingResult prev = existingResult(file);
      if (prev.status == ItemStatus::Ok || prev.status == ItemStatus::NoGrasp ||
          (prev.status == ItemStatus::Failed && prev.timed_out && !options.retry_failed)) {
        ++res.skipped;
        final_status.push_back(prev);
        if (prev.status == ItemStatus::Failed) res.failed_ids.push_back(item.id);
        continue;
      }
    }
    report(n, item.id);
    // The item is "not done" from here until its file is written last: a kill at any point
    // leaves no result for it, and --resume runs it again. The previous result is kept aside
    // (not deleted) so that a write fault can put it back.
    const fs::path prev_file = items_dir / (item.id + kPrevSuffix);
    fs::rename(file, prev_file, ec);
    const bool has_prev = !ec;
    const fs::path work = items_dir / (tempDirPrefix(item.id) + tag);
    const fs::path final_dir = items_dir / item.id;
    const fs::path picture = items_dir / (item.id + ".png");
    // A write fault stops the run: this item's temp outputs go, its previous result comes back.
    auto abandonItem = [&] {
      std::error_code e2;
      fs::remove_all(work, e2);
      if (has_prev) fs::rename(prev_file, file, e2);
    };
    fs::create_directories(work, ec);
    if (ec) {
      abandonItem();
      throw OutputError(work.string() + ": cannot create a temporary folder (" + describeErrno(ec.value()) + ")");
    }

    const double timeout_s = timeoutOf(item);
    const bool picture_wanted = item.kind == ItemKind::Mesh && item.settings.render;
    const std::string picture_arg = picture_wanted ? picture.string() : std::string();
    const auto t0 = Clock::now();
    ItemOutcome out;
    bool timed_out = false;
    try {
      if (use_workers) {
        WorkerReport w = worker->run(mine[n], work.string(), picture_arg, options.threads, timeout_s);
        if (!w.output_error.empty()) throw OutputError(w.output_error);
        out = std::move(w.outcome);
        timed_out = w.timed_out;
        // A killed or crashed worker may have been inside writeFileAtomic next to its outputs.
        if (out.status == ItemStatus::Failed) removeLeftovers(items_dir, {item.id}, item_files);
      } else {
        out = runner(item, work.string(), picture_arg, options.threads);
      }
    } catch (const OutputError&) {
      abandonItem();
      throw;
    } catch (const InputError& e) {
      out = ItemOutcome{ItemStatus::Failed, e.what(), json()};
    } catch (const std::exception& e) {
      out = ItemOutcome{ItemStatus::Failed, std::string("internal error: ") + e.what(), json()};
    }
    const double wall_s = std::chrono::duration<double>(Clock::now() - t0).count();

    // Scan outputs: replace the item's folder by the finished temp folder.
    fs::remove_all(final_dir, ec);
    if (out.status != ItemStatus::Failed && item.kind == ItemKind::Scan) {
      fs::rename(work, final_dir, ec);
      if (ec) {
        out = ItemOutcome{ItemStatus::Failed,
                          final_dir.string() + ": cannot move the item folder in place (" + ec.message() + ")", json()};
      }
    }
    fs::remove_all(work, ec);
    if (out.status == ItemStatus::Failed) fs::remove(picture, ec);

    json j = {{"id", item.id},
              {"kind", itemKindName(item.kind)},
              {"source", item.source},
              {"settings", settingsJson(item, timeout_s)},
              {"status", itemStatusName(out.status)},
              {"reason", withoutTrailingTime(out.reason)}};
    if (timed_out) j["timed_out"] = true;
    j.update(itemFigures(item.kind, out.result));
    if (item.kind == ItemKind::Scan && out.status != ItemStatus::Failed) j["folder"] = item.id;
    if (item.kind == ItemKind::Mesh && item.settings.render && out.status != ItemStatus::Failed)
      j["picture"] = item.id + ".png";
    j["result"] = out.result;
    j["timing"] = {{"wall_s", wall_s}, {"threads", options.threads}};
    try {
      writeFileAtomic(file.string(), j.dump(2) + "\n");
    } catch (const OutputError&) {
      abandonItem();
      throw;
    }
    if (has_prev) fs::remove(prev_file, ec);

    ++res.run;
    run_s += wall_s;
    ExistingResult done;
    done.status = out.status;
    done.timed_out = timed_out;
    final_status.push_back(done);
    if (out.status == ItemStatus::Failed) res.failed_ids.push_back(item.id);
  }
  for (const auto& st : final_status) {
    if (st.status == ItemStatus::Ok)
      ++res.ok;
    else if (st.status == ItemStatus::NoGrasp)
      ++res.no_grasp;
    else
      ++res.failed;
    if (st.status == ItemStatus::Failed && st.timed_out) ++res.timed_out;
  }
  report(mine.size(), "");
  res.summary_rows = rebuildSummaryCsv(manifest, options.out_dir);
  if (res.failed > 0)
    res.exit_status = 4;
  else if (res.ok == 0 && res.no_grasp > 0)
    res.exit_status = 1;
  else
    res.exit_status = 0;
  return res;
}

}  // namespace raygrasp

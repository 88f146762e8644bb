#pragma once
// Dataset manifests for `raygrasp run` (YAML; yaml-cpp inside). See README "Dataset runs".
//
//   hand: dlr4            # defaults for every item (all optional)
//   candidates: 100
//   seed: 7
//   measure: q1           # q1 | q2
//   friction: 0.5
//   contact_model: auto   # auto (soft for hands with pads) | point (the paper) | soft
//   render: false         # mesh items: also write items/<id>.png
//   items:
//     - {id: banana, mesh: objects/banana.obj}
//     - {id: mug_scene, scan: scans/table_scene_mug_stereo_textured.pcd, candidates: 50}
//
// Item keys: id, exactly one of mesh / scan, and overrides of any default; `intrinsics` (depth
// PNG scans), `sensor_pose` (PCD scans: a pose file, as `scan --sensor-pose`) and `item_timeout`
// (seconds) may be set per item or as a default. Paths are relative to the manifest's
// folder.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "raygrasp/grasping/grasp.hpp"
#include "raygrasp/grasping/planner.hpp"
#include "raygrasp/grasping/quality.hpp"

namespace raygrasp {

/// The settings an item runs with: the manifest's defaults with the item's overrides applied.
struct ItemSettings {
  std::string hand = "dlr4";  ///< built-in name, or a hand YAML path (resolved like item paths)
  int candidates = 100;       ///< 1 .. 1,000,000
  std::uint64_t seed = 1;
  Measure measure = Measure::Q1;
  double friction = 0.5;                      ///< finite, > 0
  std::optional<ContactModel> contact_model;  ///< unset ("auto"): soft for hands with pads
  bool render = false;                        ///< mesh items: write items/<id>.png
  std::string intrinsics;                     ///< depth-PNG scans: intrinsics file (resolved), else empty
  /// PCD scans: a file with the sensor's pose in the scan's frame (resolved; `scan --sensor-pose`),
  /// else empty: the PCD's VIEWPOINT.
  std::string sensor_pose;
  Generator generator = Generator::Default;  ///< PlannerOptions::generator (key `generator`)
  /// Metres per unit of the item file's coordinates (key `scale`): a mesh's (`plan --mesh-scale`)
  /// or a PCD/PLY scan's (`scan --scan-scale`); finite, > 0.
  double scale = 1.0;
  /// Wall-time limit of the item in seconds (key `item_timeout`); 0: none here, the run's
  /// `--item-timeout` applies. An item over it is stopped and recorded as failed.
  double item_timeout_s = 0.0;
};

enum class ItemKind { Mesh, Scan };
const char* itemKindName(ItemKind k);  ///< "mesh" | "scan"

struct ManifestItem {
  std::string id;  ///< a safe file name: [A-Za-z0-9_.-], 1..100 chars, not starting with '.'
  ItemKind kind = ItemKind::Mesh;
  std::string source;  ///< the mesh/scan path as written in the manifest
  std::string path;    ///< the same, resolved against the manifest's folder
  ItemSettings settings;
  std::size_t index = 0;  ///< position in the manifest (0-based)
};

struct Manifest {
  std::string path;  ///< the manifest file ("<string>" when parsed from text)
  ItemSettings defaults;
  std::vector<ManifestItem> items;
};

/// Reads and validates a manifest strictly. InputError "MANIFEST: ..." naming the line, the item
/// (index and id) and what is wrong for: YAML syntax errors, unknown keys, wrong types, values
/// out of range, a missing or duplicate id, an id that is not a safe file name, an item with no
/// or both of mesh/scan, an empty item list. Item files are NOT checked here (a missing mesh
/// is a failed item at run time, not a bad manifest).
Manifest loadManifest(const std::string& path);

/// Same on YAML text; relative paths resolve against `base_dir`, messages name `source_name`.
Manifest parseManifest(const std::string& yaml_text, const std::string& source_name, const std::string& base_dir);

/// True if `id` is usable as a file name on every common file system: 1..100 characters from
/// [A-Za-z0-9_.-], not starting with '.', not "." or "..".
bool isSafeItemId(const std::string& id);

/// `--shard K/N`: K is 0-based (0 <= K < N), so Slurm's $SLURM_ARRAY_TASK_ID with
/// --array=0-(N-1) can be passed straight through.
struct Shard {
  int index = 0;
  int count = 1;
};

/// Parses "K/N"; InputError (naming the text, expected "K/N with 0 <= K < N") otherwise.
Shard parseShard(const std::string& text);

/// Positions of the items of `shard` among `n` items: K, K + N, K + 2N, ...
std::vector<std::size_t> shardIndices(std::size_t n, const Shard& shard);

}  // namespace raygrasp

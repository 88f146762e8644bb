// Manifest parsing: defaults and overrides, path resolution, strict refusal of everything else
// with a message naming the manifest, the line and the item; shards.
#include <gtest/gtest.h>

#include <set>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/pipelines/manifest.hpp"

using namespace raygrasp;

namespace {

Manifest parse(const std::string& text) { return parseManifest(text, "m.yaml", "/data/sets"); }

/// The InputError message of parsing `text` ("" if it parsed).
std::string errorOf(const std::string& text) {
  try {
    parse(text);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void expectError(const std::string& text, const std::vector<std::string>& fragments) {
  const std::string msg = errorOf(text);
  ASSERT_FALSE(msg.empty()) << "accepted:\n" << text;
  EXPECT_EQ(msg.rfind("m.yaml", 0), 0u) << msg;
  for (const auto& f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "'" << f << "' not in: " << msg;
}

}  // namespace

TEST(Manifest, DefaultsOverridesAndPaths) {
  const Manifest m = parse(R"(
hand: three_finger
candidates: 40
seed: 7
measure: Q2
friction: 0.3
items:
  - {id: banana, mesh: objects/banana.obj}
  - id: mug_scene
    scan: ../scans/mug.pcd
    candidates: 12
    seed: 99
    friction: 0.8
    hand: hands/my_hand.yaml
  - {id: abs, mesh: /tmp/x.obj, measure: q1, render: true}
)");
  ASSERT_EQ(m.items.size(), 3u);
  EXPECT_EQ(m.defaults.hand, "three_finger");
  EXPECT_EQ(m.defaults.measure, raygrasp::Measure::Q2);
  const ManifestItem& a = m.items[0];
  EXPECT_EQ(a.id, "banana");
  EXPECT_EQ(a.kind, ItemKind::Mesh);
  EXPECT_EQ(a.source, "objects/banana.obj");
  EXPECT_EQ(a.path, "/data/sets/objects/banana.obj");
  EXPECT_EQ(a.settings.hand, "three_finger");
  EXPECT_EQ(a.settings.candidates, 40);
  EXPECT_EQ(a.settings.seed, 7u);
  EXPECT_EQ(a.settings.measure, raygrasp::Measure::Q2);
  EXPECT_DOUBLE_EQ(a.settings.friction, 0.3);
  EXPECT_FALSE(a.settings.render);
  const ManifestItem& b = m.items[1];
  EXPECT_EQ(b.kind, ItemKind::Scan);
  EXPECT_EQ(b.path, "/data/scans/mug.pcd");
  EXPECT_EQ(b.settings.candidates, 12);
  EXPECT_EQ(b.settings.seed, 99u);
  EXPECT_DOUBLE_EQ(b.settings.friction, 0.8);
  EXPECT_EQ(b.settings.hand, "/data/sets/hands/my_hand.yaml");  // a hand file resolves like item paths
  EXPECT_EQ(b.settings.measure, raygrasp::Measure::Q2);
  EXPECT_EQ(b.index, 1u);
  EXPECT_EQ(m.items[2].path, "/tmp/x.obj");
  EXPECT_EQ(m.items[2].settings.measure, raygrasp::Measure::Q1);
  EXPECT_TRUE(m.items[2].settings.render);
  EXPECT_EQ(m.items[2].settings.candidates, 40);  // overrides touch only their own keys
}

TEST(Manifest, BuiltInDefaultsWhenManifestSetsNone) {
  const Manifest m = parse("items:\n  - {id: a, mesh: a.obj}\n");
  const ItemSettings def;
  EXPECT_EQ(m.items[0].settings.hand, def.hand);
  EXPECT_EQ(m.items[0].settings.candidates, def.candidates);
  EXPECT_EQ(m.items[0].settings.seed, def.seed);
}

TEST(Manifest, RefusesBadManifestsNamingLineItemAndProblem) {
  expectError("items: [\n", {"not valid YAML"});
  expectError("- a\n- b\n", {"expected a YAML mapping"});
  expectError("hand: dlr4\n", {"missing 'items'"});
  expectError("items: []\n", {"non-empty list"});
  expectError("colour: red\nitems:\n  - {id: a, mesh: a.obj}\n", {"unknown key 'colour'", ":1:"});
  expectError("items:\n  - {id: a, mesh: a.obj}\n  - {id: b, mesh: b.obj, candidtes: 3}\n",
              {"item 1 (id 'b')", "unknown key 'candidtes'", ":3:"});
  expectError("items:\n  - {id: a, mesh: a.obj}\n  - {id: a, mesh: b.obj}\n", {"item 1", "duplicate id 'a'"});
  expectError("items:\n  - {id: ../evil, mesh: a.obj}\n", {"item 0", "not a safe file name"});
  expectError("items:\n  - {id: 'a b', mesh: a.obj}\n", {"not a safe file name"});
  expectError("items:\n  - {id: .hidden, mesh: a.obj}\n", {"not a safe file name"});
  expectError("items:\n  - {mesh: a.obj}\n", {"item 0", "missing 'id'"});
  expectError("items:\n  - {id: a}\n", {"item 0 (id 'a')", "needs 'mesh' or 'scan'"});
  expectError("items:\n  - {id: a, mesh: a.obj, scan: b.pcd}\n", {"both 'mesh' and 'scan'"});
  expectError("items:\n  - {id: a, mesh: [a.obj]}\n", {"'mesh' must be a non-empty string", "a list"});
  expectError("items:\n  - {id: a, mesh: a.obj, candidates: many}\n", {"'candidates' must be an integer", "'many'"});
  expectError("items:\n  - {id: a, mesh: a.obj, candidates: 2.5}\n", {"'candidates' must be an integer"});
  expectError("items:\n  - {id: a, mesh: a.obj, candidates: 0}\n", {"'candidates' must be an integer in 1..1000000"});
  expectError("seed: -1\nitems:\n  - {id: a, mesh: a.obj}\n", {"'seed' must be an integer"});
  expectError("items:\n  - {id: a, mesh: a.obj, friction: -0.5}\n", {"'friction' must be a finite number > 0"});
  expectError("items:\n  - {id: a, mesh: a.obj, friction: .nan}\n", {"'friction'"});
  expectError("items:\n  - {id: a, mesh: a.obj, measure: q3}\n", {"'measure' must be q1 or q2", "'q3'"});
  expectError("items:\n  - {id: a, mesh: a.obj, render: maybe}\n", {"'render' must be true or false"});
  expectError("items:\n  - 42\n", {"item 0", "expected a mapping"});
  expectError("hand: dlr4\nhand: three_finger\nitems:\n  - {id: a, mesh: a.obj}\n", {"duplicate key 'hand'"});
  expectError("items:\n  - {id: a, mesh: a.obj, mesh: b.obj}\n", {"duplicate key 'mesh'"});
  // Unknown hand names are a bad manifest (exit 2), not a failed item at run time.
  expectError("items:\n  - {id: a, mesh: a.obj}\n  - {id: b, mesh: b.obj, hand: octopus}\n",
              {":3:", "item 1 (id 'b')", "unknown hand 'octopus'", "dlr4", "parallel_jaw", "three_finger"});
  expectError("hand: Dlr4\nitems:\n  - {id: a, mesh: a.obj}\n", {":1:", "unknown hand 'Dlr4'"});
}

TEST(Manifest, HandNamesAndHandFiles) {
  // Built-in names pass; a path (a '/' or a .yaml/.yml ending) is a hand file, resolved like item
  // paths and checked when the item runs, like its mesh.
  const Manifest m = parse(
      "hand: parallel_jaw\nitems:\n  - {id: a, mesh: a.obj}\n  - {id: b, mesh: b.obj, hand: my_hand.yaml}\n"
      "  - {id: c, mesh: c.obj, hand: hands/h}\n");
  EXPECT_EQ(m.items[0].settings.hand, "parallel_jaw");
  EXPECT_EQ(m.items[1].settings.hand, "/data/sets/my_hand.yaml");
  EXPECT_EQ(m.items[2].settings.hand, "/data/sets/hands/h");
}

TEST(Manifest, SafeIds) {
  for (const char* ok : {"banana", "ycb-003_cracker.box", "A1", "x"}) EXPECT_TRUE(isSafeItemId(ok)) << ok;
  for (const char* bad : {"", ".", "..", ".x", "a/b", "a\\b", "a b", "a:b", "é"})
    EXPECT_FALSE(isSafeItemId(bad)) << bad;
  EXPECT_FALSE(isSafeItemId(std::string(101, 'a')));
}

TEST(Manifest, MissingManifestFileIsNamed) {
  try {
    loadManifest("/no/such/manifest.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/manifest.yaml"), std::string::npos);
  }
}

TEST(Shard, ParsesZeroBasedAndRefusesNonsense) {
  const Shard s = parseShard("2/4");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 4);
  EXPECT_EQ(parseShard("0/1").count, 1);
  for (const char* bad : {"4/4", "1/0", "-1/4", "a/4", "2", "/4", "2/", "2/4/1", " 1/4", "1/4x", "99999999999/3"})
    EXPECT_THROW(parseShard(bad), InputError) << bad;
}

TEST(Shard, ShardsPartitionTheItems) {
  const std::size_t n = 11;
  for (int count = 1; count <= 5; ++count) {
    std::set<std::size_t> seen;
    std::size_t total = 0;
    for (int k = 0; k < count; ++k) {
      const auto idx = shardIndices(n, Shard{k, count});
      for (std::size_t i = 0; i < idx.size(); ++i) {
        EXPECT_EQ(idx[i] % count, std::size_t(k));  // every N-th item starting at K
        if (i) {
          EXPECT_EQ(idx[i] - idx[i - 1], std::size_t(count));
        }
        seen.insert(idx[i]);
      }
      total += idx.size();
    }
    EXPECT_EQ(total, n);
    EXPECT_EQ(seen.size(), n);
  }
  EXPECT_TRUE(shardIndices(2, Shard{3, 4}).empty());
}

TEST(Manifest, ItemTimeoutAsDefaultAndPerItem) {
  const Manifest m = parseManifest(
      "item_timeout: 30\nitems:\n  - {id: a, mesh: a.obj}\n"
      "  - {id: b, scan: b.pcd, item_timeout: 0.5}\n",
      "t.yaml", "/d");
  EXPECT_DOUBLE_EQ(m.items[0].settings.item_timeout_s, 30.0);
  EXPECT_DOUBLE_EQ(m.items[1].settings.item_timeout_s, 0.5);
  EXPECT_DOUBLE_EQ(parseManifest("items:\n  - {id: a, mesh: a.obj}\n", "t.yaml", "/d").items[0].settings.item_timeout_s,
                   0.0)
      << "none unless set";
  expectError("items:\n  - {id: a, mesh: a.obj, item_timeout: 0}\n", {"item 0 (id 'a')", "'item_timeout'"});
  expectError("items:\n  - {id: a, mesh: a.obj, item_timeout: -3}\n", {"'item_timeout'"});
  expectError("items:\n  - {id: a, mesh: a.obj, item_timeout: soon}\n", {"'item_timeout'", "'soon'"});
  expectError("item_timeout: 1e9\nitems:\n  - {id: a, mesh: a.obj}\n", {":1:", "'item_timeout' must be in (0, 1e6]"});
}

TEST(Manifest, GeneratorAsDefaultAndPerItem) {
  // Key `generator` (issue 14): run-wide and per item, case-insensitive;
  // anything else is a bad manifest naming the line, the item and the choices.
  const Manifest m = parseManifest(
      "generator: Contacts\nitems:\n  - {id: a, mesh: a.obj}\n"
      "  - {id: b, mesh: b.obj, generator: approach}\n",
      "g.yaml", "/d");
  EXPECT_EQ(m.items[0].settings.generator, Generator::Contacts);
  EXPECT_EQ(m.items[1].settings.generator, Generator::Approach);
  EXPECT_EQ(parseManifest("items:\n  - {id: a, mesh: a.obj}\n", "g.yaml", "/d").items[0].settings.generator,
            Generator::Default);
  expectError("items:\n  - {id: a, mesh: a.obj}\n  - {id: b, mesh: b.obj, generator: grid}\n",
              {":3:", "item 1 (id 'b')", "'generator' must be approach, antipodal, contacts or default", "'grid'"});
}

TEST(Manifest, SensorPoseAsDefaultAndPerItem) {
  // Key `sensor_pose` (scan --sensor-pose): a file, resolved against the manifest's folder.
  const Manifest m = parseManifest(
      "sensor_pose: poses/cam.txt\nitems:\n  - {id: a, scan: a.pcd}\n"
      "  - {id: b, scan: b.pcd, sensor_pose: /abs/b.txt}\n",
      "p.yaml", "/d");
  EXPECT_EQ(m.items[0].settings.sensor_pose, "/d/poses/cam.txt");
  EXPECT_EQ(m.items[1].settings.sensor_pose, "/abs/b.txt");
  EXPECT_EQ(parseManifest("items:\n  - {id: a, scan: a.pcd}\n", "p.yaml", "/d").items[0].settings.sensor_pose, "");
  expectError("items:\n  - {id: a, scan: a.pcd, sensor_pose: [1, 2]}\n", {"item 0 (id 'a')", "'sensor_pose'"});
}

TEST(Manifest, ScaleAsDefaultAndPerItem) {
  const Manifest m = parseManifest(
      "scale: 0.001\nitems:\n  - {id: a, mesh: a_mm.obj}\n"
      "  - {id: b, scan: b.pcd, scale: 1}\n",
      "t.yaml", "/d");
  EXPECT_DOUBLE_EQ(m.items[0].settings.scale, 0.001);
  EXPECT_DOUBLE_EQ(m.items[1].settings.scale, 1.0);
  EXPECT_DOUBLE_EQ(parseManifest("items:\n  - {id: a, mesh: a.obj}\n", "t.yaml", "/d").items[0].settings.scale, 1.0);
  expectError("items:\n  - {id: a, mesh: a.obj, scale: 0}\n", {"item 0 (id 'a')", "'scale'"});
  expectError("items:\n  - {id: a, mesh: a.obj, scale: -0.001}\n", {"'scale'"});
  expectError("scale: mm\nitems:\n  - {id: a, mesh: a.obj}\n", {":1:", "'scale'", "'mm'"});
}

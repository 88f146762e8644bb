// The hostile-input catalogue (issue 7): every case must end with exit 2 (or 1 for "nothing
// found") and exactly one line on stderr naming the offending file or option, never a signal, a
// hang, exit 0 or a partly written output file.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "pipelines/cli_runner.hpp"

namespace fs = std::filesystem;
using raygrasp::test::runCli;

namespace {

struct Case {
  std::string name;
  std::vector<std::string> args;
  std::set<int> allowed_exit;        ///< {2} or {1, 2}
  std::string must_mention;          ///< substring of stderr (file or option name), may be empty
  std::string must_not_exist;        ///< output path that must not be created, may be empty
  std::string absent_on_error = {};  ///< output path that must not exist after an exit 2, may be empty
};

class HostileInputs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("rg_hostile_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static std::string file(const std::string& name, const std::string& content) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << content;
    return p.string();
  }
  static std::string randomBytes(std::size_t n, unsigned seed) {
    std::mt19937 rng(seed);
    std::string s(n, '\0');
    for (auto& c : s) c = static_cast<char>(rng() & 0xff);
    return s;
  }
  static std::string out(const std::string& name) { return (dir_ / "out" / name).string(); }

  static void expectClean(const Case& c) {
    SCOPED_TRACE(c.name);
    const auto r = runCli(c.args, 120.0);
    EXPECT_FALSE(r.timed_out) << "hang";
    EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << "\nstderr: " << r.err;
    EXPECT_TRUE(c.allowed_exit.count(r.exit_code)) << "exit " << r.exit_code << "\nstderr: " << r.err;
    std::string err = r.err;
    while (!err.empty() && err.back() == '\n') err.pop_back();
    EXPECT_FALSE(err.empty()) << "no message on stderr";
    EXPECT_EQ(err.find('\n'), std::string::npos) << "more than one stderr line:\n" << r.err;
    if (!c.must_mention.empty()) {
      EXPECT_NE(r.err.find(c.must_mention), std::string::npos)
          << "stderr does not name '" << c.must_mention << "': " << r.err;
    }
    if (!c.must_not_exist.empty()) {
      EXPECT_FALSE(fs::exists(c.must_not_exist)) << c.must_not_exist << " was written";
    }
    if (!c.absent_on_error.empty() && r.exit_code == 2) {
      EXPECT_FALSE(fs::exists(c.absent_on_error)) << c.absent_on_error << " left behind by a failed run";
    }
    // No temporary leftovers next to outputs.
    if (fs::exists(dir_ / "out")) {
      for (const auto& e : fs::directory_iterator(dir_ / "out")) {
        EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << "leftover " << e.path();
      }
    }
  }
  static fs::path dir_;
};
fs::path HostileInputs::dir_;

const char* kGoodGrasp =
    R"({"friction":0.5,"contacts":[{"position":[1,0,0],"normal":[1,0,0]},{"position":[-1,0,0],"normal":[-1,0,0]},)"
    R"({"position":[0,1,0],"normal":[0,1,0]},{"position":[0,-1,0],"normal":[0,-1,0]}]})";

std::string cubeObj(const std::string& extra_face = "") {
  std::string s =
      "v -0.03 -0.03 -0.03\nv 0.03 -0.03 -0.03\nv 0.03 0.03 -0.03\nv -0.03 0.03 -0.03\n"
      "v -0.03 -0.03 0.03\nv 0.03 -0.03 0.03\nv 0.03 0.03 0.03\nv -0.03 0.03 0.03\n"
      "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
  return s + extra_face;
}

// A tetrahedron whose last face is `last_face` (empty: the header's fourth face is missing).
std::string tetraOff(const std::string& last_face) {
  return "OFF\n4 4 0\n0 0 0\n0.1 0 0\n0 0.1 0\n0 0 0.1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n" + last_face;
}
std::string tetraPly(const std::string& last_face, const std::string& first_vertex = "0 0 0") {
  return "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 4\nproperty list uchar int vertex_indices\nend_header\n" +
         first_vertex + "\n0.1 0 0\n0 0.1 0\n0 0 0.1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n" + last_face;
}

}  // namespace

TEST_F(HostileInputs, GraspFiles) {
  fs::create_directories(dir_ / "out");
  std::string g = kGoodGrasp;
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = g;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const std::vector<std::pair<std::string, std::string>> files = {
      {"empty.json", ""},
      {"random.json", randomBytes(4096, 1)},
      {"truncated.json", g.substr(0, g.size() / 2)},
      {"nan.json", replaced("[1,0,0],\"normal\"", "[NaN,0,0],\"normal\"")},
      {"inf.json", replaced("[1,0,0],\"normal\"", "[1e999,0,0],\"normal\"")},
      {"huge.json", replaced("[1,0,0],\"normal\"", "[1e308,1e308,0],\"normal\"")},
      {"zero_normal.json", replaced("\"normal\":[1,0,0]", "\"normal\":[0,0,0]")},
      {"neg_friction.json", replaced("\"friction\":0.5", "\"friction\":-0.5")},
      {"zero_friction.json", replaced("\"friction\":0.5", "\"friction\":0")},
      {"one_contact.json", R"({"friction":0.5,"contacts":[{"position":[1,0,0],"normal":[1,0,0]}]})"},
      {"wrong_type.json", replaced("\"friction\":0.5", "\"friction\":\"high\"")},
      {"bad_line.jsonl", g + "\n" + g.substr(0, 20) + "\n"},
      // Beyond ~1e15 the cone edges lose the normal and Q1 would call this grasp not force-closure.
      {"huge_friction.json", replaced("\"friction\":0.5", "\"friction\":1e100")},
      {"huge_torque_scale.json", replaced("\"friction\":0.5", "\"friction\":0.5,\"torque_scale\":1e308")},
      {"huge_torque_origin.json", replaced("\"friction\":0.5", "\"friction\":0.5,\"torque_origin\":[1e308,0,0]")},
      {"denormal_normal.json", replaced("\"normal\":[1,0,0]", "\"normal\":[1e-320,0,0]")},
      {"no_contacts.json", R"({"friction":0.5,"contacts":[]})"},
      {"not_an_object.json", "[1, 2, 3]"},
  };
  for (const auto& [name, content] : files) expectClean({name, {"quality", file(name, content)}, {2}, name, ""});
  expectClean({"missing", {"quality", (dir_ / "no_such.json").string()}, {2}, "no_such.json", ""});
  expectClean({"directory", {"quality", dir_.string()}, {2}, dir_.filename().string(), ""});
  expectClean({"bad measure", {"quality", file("good.json", g), "--measure", "q7"}, {2}, "measure", ""});
  expectClean({"bad tolerance", {"quality", file("good.json", g), "--tolerance", "-1"}, {2}, "tolerance", ""});
  expectClean({"missing tws",
               {"quality", file("good.json", g), "--tws", (dir_ / "no_tws.json").string()},
               {2},
               "no_tws.json",
               ""});
  expectClean({"huge mass", {"quality", file("good.json", g), "--mass", "1e308"}, {2}, "", ""});
  expectClean(
      {"huge gravity", {"quality", file("good.json", g), "--mass", "1", "--gravity", "1e308,0,0"}, {2}, "", ""});
  expectClean({"negative mass", {"quality", file("good.json", g), "--mass", "-1"}, {2}, "mass", ""});
  // Contact models (issue 15): each names the field.
  const std::string soft = "\"friction\":0.5,\"contact_model\":\"soft\"";
  const std::vector<std::tuple<std::string, std::string, std::string>> contact_files = {
      {"neg_torsion.json", replaced("\"friction\":0.5", soft + ",\"torsional_friction\":-0.001"), "torsional_friction"},
      {"huge_torsion.json", replaced("\"friction\":0.5", soft + ",\"torsional_friction\":1e300"), "torsional_friction"},
      {"inf_torsion.json", replaced("\"friction\":0.5", soft + ",\"torsional_friction\":1e999"), "inf_torsion.json"},
      {"text_torsion.json", replaced("\"friction\":0.5", soft + ",\"torsional_friction\":\"high\""),
       "torsional_friction"},
      {"neg_contact_torsion.json", replaced("\"normal\":[1,0,0]}", "\"normal\":[1,0,0],\"torsional_friction\":-1}"),
       "contact 0 torsional_friction"},
      {"unknown_model.json", replaced("\"friction\":0.5", "\"friction\":0.5,\"contact_model\":\"rigid\""),
       "contact_model"},
      {"unknown_contact_model.json", replaced("\"normal\":[1,0,0]}", "\"normal\":[1,0,0],\"contact_model\":7}"),
       "contacts[0].contact_model"},
      {"soft_without_gamma.json", replaced("\"friction\":0.5", soft), "torsional_friction"},
  };
  for (const auto& [name, content, field] : contact_files)
    expectClean({name, {"quality", file(name, content)}, {2}, field, ""});
  expectClean({"soft asked, no gamma",
               {"quality", file("good.json", g), "--contact-model", "soft"},
               {2},
               "torsional_friction",
               ""});
  expectClean({"unknown --contact-model",
               {"quality", file("good.json", g), "--contact-model", "rigid"},
               {2},
               "--contact-model",
               ""});
  for (const char* bad : {"-1", "nan", "inf", "1e999"})
    expectClean({std::string("bad --torsional-friction ") + bad,
                 {"quality", file("good.json", g), "--contact-model", "soft", "--torsional-friction", bad},
                 {2},
                 "--torsional-friction",
                 ""});
  expectClean({"bad --linearized", {"quality", file("good.json", g), "--linearized", "2"}, {2}, "--linearized", ""});
}

TEST_F(HostileInputs, MeshFiles) {
  fs::create_directories(dir_ / "out");
  const std::vector<std::pair<std::string, std::string>> files = {
      {"empty.obj", ""},
      {"random.obj", randomBytes(8192, 2)},
      {"random.ply",
       "ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\n" + randomBytes(512, 3)},
      {"random.stl", randomBytes(8192, 4)},
      {"random.off", "OFF\n99999999 99999999 0\n" + randomBytes(256, 5)},
      {"nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"},
      {"inf.obj", "v inf 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"},
      {"huge.obj", "v 1e308 0 0\nv -1e308 0 0\nv 0 1e308 0\nv 0 0 1e308\nf 1 2 3\nf 1 3 4\nf 1 4 2\nf 2 4 3\n"},
      {"bad_index.obj", cubeObj("f 1 2 99\n")},
      {"zero_area.obj", "v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n"},
      {"no_faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"},
      {"neg_index.obj", cubeObj("f 1 2 -99\n")},
      {"bad_index.ply", tetraPly("3 1 2 7\n")},
      {"neg_index.ply", tetraPly("3 1 2 -1\n")},
      // Assimp's OFF reader clamps a bad index to the last vertex and accepts missing faces.
      {"bad_index.off", tetraOff("3 1 2 9\n")},
      {"neg_index.off", tetraOff("3 1 2 -3\n")},
      {"lying_faces.off", tetraOff("")},
      {"lying_vertices.ply",
       "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
       "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
      {"lying_binary.stl", std::string(80, '\0') + std::string("\xe8\x03\0\0", 4) + std::string(500, '\1')},
      {"truncated.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"},
      {"huge.off", "OFF\n4 4 0\n1e308 0 0\n0 1e308 0\n0 0 1e308\n-1e308 0 0\n3 0 1 2\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"},
      {"nan.ply", tetraPly("3 1 2 3\n", "nan 0 0")},
      {"empty.ply", ""},
      {"empty.stl", ""},
      {"empty.off", ""},
      {"nan.off", "OFF\n4 4 0\n0 0 0\nnan 0 0\n0 0.1 0\n0 0 0.1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"},
      {"inf.stl",
       "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex inf 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
       "endsolid x\n"},
  };
  for (const auto& [name, content] : files) {
    const std::string o = out(name + ".grasps.json");
    expectClean({name, {"plan", file(name, content), "--candidates", "10", "--out", o}, {2}, name, o});
  }
  // A lying vertex count says so (not missing vertices read as zeros, which would report "mesh is flat").
  expectClean({"lying vertex count says truncated",
               {"plan", (dir_ / "lying_vertices.ply").string(), "--out", out("lv.json")},
               {2},
               "lying_vertices.ply: truncated or lying PLY header: expected 8 vertices, found 3",
               out("lv.json")});
  expectClean({"lying face count says truncated",
               {"plan", file("lying_faces.ply", tetraPly("")), "--out", out("lf.json")},
               {2},
               "lying_faces.ply: truncated or lying PLY header: expected 4 faces, found 3",
               out("lf.json")});
  // fuzz_mesh: an OFF file without the OFF keyword whose faces Assimp dropped crashed it (SEGV).
  expectClean(
      {"headerless off",
       {"plan", file("headerless.off", "3 4 0\n0 0 0\n0.1 0 0\n0 0.1 0\n0 3 2\n3 0 1 2\n"), "--out", out("ho.json")},
       {2},
       "headerless.off",
       out("ho.json")});
  // A flat (zero-volume) mesh has area but nothing to grasp: refused or nothing found.
  const std::string flat = file("flat.obj", "v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 4\n");
  expectClean({"flat", {"plan", flat, "--candidates", "10", "--out", out("flat.json")}, {1, 2}, "", out("flat.json")});
  expectClean({"missing mesh", {"plan", (dir_ / "missing.obj").string()}, {2}, "missing.obj", ""});
}

TEST_F(HostileInputs, PlanOptions) {
  fs::create_directories(dir_ / "out");
  const std::string cube = file("cube.obj", cubeObj());
  const std::string o = out("opt.json");
  expectClean({"unknown hand", {"plan", cube, "--hand", "octopus", "--out", o}, {2}, "octopus", o});
  expectClean({"negative candidates", {"plan", cube, "--candidates", "-5", "--out", o}, {2}, "candidates", o});
  expectClean({"unknown generator", {"plan", cube, "--generator", "grid", "--out", o}, {2}, "--generator", o});
  expectClean({"antipodal on dlr4", {"plan", cube, "--generator", "antipodal", "--out", o}, {2}, "--generator", o});
  expectClean({"unknown preshape", {"plan", cube, "--preshape", "fist", "--out", o}, {2}, "--preshape", o});
  expectClean({"experiment unknown generator",
               {"experiment", "candidates", cube, "--generator", "grid", "--trials", "2", "--out", out("ex_gen")},
               {2},
               "--generator",
               out("ex_gen") + "/candidates.csv"});
  expectClean({"zero candidates", {"plan", cube, "--candidates", "0", "--out", o}, {2}, "candidates", o});
  expectClean({"negative friction", {"plan", cube, "--friction", "-1", "--out", o}, {2}, "friction", o});
  expectClean({"bad support", {"plan", cube, "--support", "1 2", "--out", o}, {2}, "support", o});
  expectClean({"bad threads", {"plan", cube, "--threads", "-2", "--out", o}, {2}, "threads", o});
  expectClean({"unwritable out",
               {"plan", cube, "--candidates", "10", "--out", "/nonexistent_rg_dir/g.json"},
               {2},
               "/nonexistent_rg_dir/g.json",
               "/nonexistent_rg_dir/g.json"});
  const std::string bad_hand = file("bad_hand.yaml", "fingertips: [\n");
  expectClean({"broken hand yaml", {"plan", cube, "--hand", bad_hand, "--out", o}, {2}, "bad_hand.yaml", o});
  const std::string empty_hand = file("empty_hand.yaml", "");
  expectClean({"empty hand yaml", {"plan", cube, "--hand", empty_hand, "--out", o}, {2}, "empty_hand.yaml", o});
  expectClean({"huge friction", {"plan", cube, "--friction", "1e308", "--out", o}, {2}, "friction", o});
  expectClean({"huge candidates", {"plan", cube, "--candidates", "1e308", "--out", o}, {2}, "candidates", o});
  expectClean({"huge support", {"plan", cube, "--support", "0 0 1e308 0", "--out", o}, {2}, "support", o});
  // Unwritable even for root: a path below a regular file (ENOTDIR). Checked before planning, so
  // no other output appears either. This plan finds grasps, so exit 1 would be wrong here.
  const std::string not_dir = file("a_file", "x") + "/sub";
  expectClean({"out below a file",
               {"plan", cube, "--hand", "parallel_jaw", "--candidates", "20", "--out", not_dir + "/g.json"},
               {2},
               not_dir + "/g.json",
               ""});
  expectClean(
      {"render below a file",
       {"plan", cube, "--hand", "parallel_jaw", "--candidates", "20", "--render", not_dir + "/p.png", "--out", o},
       {2},
       not_dir + "/p.png",
       o});
  expectClean(
      {"scene ply below a file",
       {"plan", cube, "--hand", "parallel_jaw", "--candidates", "20", "--scene-ply", not_dir + "/s.ply", "--out", o},
       {2},
       not_dir + "/s.ply",
       o});
  expectClean({"experiment below a file",
               {"experiment", "candidates", cube, "--trials", "2", "--max-candidates", "20", "--out", not_dir + "/ex"},
               {2},
               not_dir + "/ex",
               ""});
  expectClean({"experiment unknown hand",
               {"experiment", "candidates", cube, "--hand", "octopus", "--trials", "2", "--out", out("ex_hand")},
               {2},
               "octopus",
               out("ex_hand") + "/candidates.csv"});
  expectClean({"rotation below a file",
               {"experiment", "rotation", "--grasps", "1", "--out", not_dir + "/rot"},
               {2},
               not_dir + "/rot",
               ""});
  expectClean({"rotation negative friction",
               {"experiment", "rotation", "--friction", "-1", "--out", out("rot")},
               {2},
               "friction",
               out("rot") + "/rotation.json"});
  const std::string nan_hand = file("nan_hand.yaml", "urdf: hand.urdf\npad_radius_m: .nan\n");
  expectClean({"nan hand yaml", {"plan", cube, "--hand", nan_hand, "--out", o}, {2}, "nan_hand.yaml", o});
  // Soft contacts asked of a hand without pads; an unknown model; a bad pad patch in a hand YAML.
  expectClean({"soft on a hand without pads",
               {"plan", cube, "--hand", "dlr4", "--contact-model", "soft", "--out", o},
               {2},
               "pad_contact_radius_m",
               o});
  expectClean({"unknown plan --contact-model",
               {"plan", cube, "--contact-model", "rigid", "--out", o},
               {2},
               "--contact-model",
               o});
  {
    std::ifstream jaw(std::string(RAYGRASP_SOURCE_DIR) + "/hand/data/parallel_jaw.yaml");
    std::string yaml((std::istreambuf_iterator<char>(jaw)), std::istreambuf_iterator<char>());
    yaml.replace(yaml.find("urdf: parallel_jaw.urdf"), 23,
                 "urdf: " + std::string(RAYGRASP_SOURCE_DIR) + "/hand/data/parallel_jaw.urdf");
    yaml.replace(yaml.find("pad_contact_radius_m: 0.005"), 27, "pad_contact_radius_m: -0.005");
    expectClean({"negative pad patch",
                 {"plan", cube, "--hand", file("neg_patch.yaml", yaml), "--out", o},
                 {2},
                 "pad_contact_radius_m",
                 o});
  }
  expectClean({"experiment negative trials",
               {"experiment", "candidates", cube, "--trials", "-1", "--out", out("ex")},
               {2},
               "trials",
               out("ex")});
}

TEST_F(HostileInputs, ScanFiles) {
  const std::string header =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1000\nDATA ";
  std::string nan_ascii = header + "ascii\n";
  for (int i = 0; i < 1000; ++i) nan_ascii += "nan nan nan\n";
  std::vector<std::pair<std::string, std::string>> files = {
      {"empty.pcd", ""},
      {"random.pcd", randomBytes(16384, 6)},
      {"lying_binary.pcd", header + "binary\n" + std::string(12 * 10, '\0')},
      {"lying_ascii.pcd", header + "ascii\n0 0 1\n0.1 0 1\n"},
      {"lying_compressed.pcd", header + "binary_compressed\n" + randomBytes(64, 7)},
      {"all_nan.pcd", nan_ascii},
      {"inf.pcd", header.substr(0, header.find("WIDTH")) +
                      "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\ninf 0 1\n0 inf 1\n1 1 inf\n"},
      {"bad_fields.pcd",
       "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA "
       "ascii\n0 0 1\n"},
      {"random.png", "\x89PNG\r\n\x1a\n" + randomBytes(512, 8)},
  };
  files.push_back(
      {"huge.pcd",
       header.substr(0, header.find("WIDTH")) +
           "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1e308 0 1\n0 -3e38 1\n1 1 1e308\n"});
  for (const auto& [name, content] : files) {
    const std::string o = out(name + "_dir");
    expectClean({name, {"scan", file(name, content), "--out", o}, {1, 2}, name, o + "/summary.json", o});
  }
  // Finite points, none in the workspace: refused after the output folder was made; it must go again.
  std::string far = header + "ascii\n";
  for (int i = 0; i < 1000; ++i) far += std::to_string(0.01 * i) + " 0 50\n";
  const std::string far_out = out("far_dir/sub");
  expectClean({"far.pcd", {"scan", file("far.pcd", far), "--out", far_out}, {2}, "far.pcd", "", out("far_dir")});
  // A folder that existed before is kept, with what was in it, and nothing is added.
  const fs::path pre = dir_ / "out" / "pre_dir";
  fs::create_directories(pre);
  std::ofstream(pre / "keep.txt") << "x";
  expectClean({"far.pcd into an existing folder",
               {"scan", (dir_ / "far.pcd").string(), "--out", pre.string()},
               {2},
               "far.pcd",
               ""});
  EXPECT_TRUE(fs::exists(pre / "keep.txt"));
  EXPECT_EQ(std::distance(fs::directory_iterator(pre), fs::directory_iterator()), 1);
  // Options on a valid scan (a synthetic box on a table).
  const std::string pcd = (dir_ / "box.pcd").string();
  const auto s = runCli({"synth", file("box.obj", cubeObj()), "--view", "0,40,0.5", "--table", "--out", pcd}, 300);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const std::string o = out("scan_opt");
  expectClean(
      {"scan unknown hand", {"scan", pcd, "--hand", "octopus", "--out", o}, {2}, "octopus", o + "/summary.json", o});
  expectClean({"scan unknown generator",
               {"scan", pcd, "--generator", "grid", "--out", o},
               {2},
               "--generator",
               o + "/summary.json",
               o});
  expectClean({"scan negative candidates",
               {"scan", pcd, "--candidates", "-1", "--out", o},
               {2},
               "candidates",
               o + "/summary.json"});
  expectClean(
      {"scan negative friction", {"scan", pcd, "--friction", "-1", "--out", o}, {2}, "friction", o + "/summary.json"});
  expectClean({"scan soft on a hand without pads",
               {"scan", pcd, "--hand", "dlr4", "--contact-model", "soft", "--out", o},
               {2},
               "pad_contact_radius_m",
               o + "/summary.json",
               o});
  expectClean({"scan huge resolution",
               {"scan", pcd, "--resolution", "1e308", "--out", o},
               {2},
               "resolution",
               o + "/summary.json"});
  const std::string not_dir = file("a_file", "x") + "/sub";
  expectClean({"scan out below a file", {"scan", pcd, "--candidates", "5", "--out", not_dir}, {2}, not_dir, ""});
  // A late failure (the object folder cannot be made: 'objects' is a file) after planning: the
  // folder we created goes again, partial files and all.
  {
    const fs::path late = dir_ / "out" / "late_dir";
    fs::create_directories(late);
    std::ofstream(late / "objects") << "x";
    expectClean({"scan late failure",
                 {"scan", pcd, "--candidates", "5", "--max-candidates", "5", "--out", late.string()},
                 {2},
                 "objects",
                 ""});
    EXPECT_EQ(std::distance(fs::directory_iterator(late), fs::directory_iterator()), 1) << "files added to " << late;
  }
  expectClean({"empty depth png",
               {"scan", file("empty.png", ""), "--intrinsics",
                file("k.yaml", "fx: 525\nfy: 525\ncx: 319.5\ncy: 239.5\n"), "--out", o},
               {2},
               "empty.png",
               o + "/summary.json",
               o});
  expectClean({"empty intrinsics",
               {"scan", file("d.png", "\x89PNG\r\n\x1a\n" + randomBytes(64, 11)), "--intrinsics", file("k0.yaml", ""),
                "--out", o},
               {2},
               "k0.yaml",
               o + "/summary.json",
               o});
  expectClean({"nan intrinsics",
               {"scan", (dir_ / "d.png").string(), "--intrinsics",
                file("knan.yaml", "fx: .nan\nfy: 525\ncx: 1\ncy: 1\n"), "--out", o},
               {2},
               "knan.yaml",
               o + "/summary.json",
               o});
  expectClean({"negative depth scale",
               {"scan", (dir_ / "d.png").string(), "--intrinsics", (dir_ / "k.yaml").string(), "--depth-scale", "-5000",
                "--out", o},
               {2},
               "--depth-scale",
               o + "/summary.json",
               o});
  expectClean({"distortion coefficients no lens model has",
               {"scan", (dir_ / "d.png").string(), "--intrinsics",
                file("kd.yaml", "K: [525, 0, 319.5, 0, 525, 239.5, 0, 0, 1]\nD: [0.1, 0, 0]\n"), "--out", o},
               {2},
               "kd.yaml",
               o + "/summary.json",
               o});
  expectClean({"depth png without intrinsics",
               {"scan", file("depth.png", "\x89PNG\r\n\x1a\n" + randomBytes(64, 10)), "--out", o},
               {2},
               "",
               o + "/summary.json"});
}

TEST_F(HostileInputs, ManifestFiles) {
  const std::vector<std::pair<std::string, std::string>> files = {
      {"empty.yaml", ""},
      {"random.yaml", randomBytes(2048, 9)},
      {"not_a_map.yaml", "- a\n- b\n"},
      {"bad_candidates.yaml", "candidates: -3\nitems:\n  - {id: a, mesh: cube.obj}\n"},
      {"dup_ids.yaml", "items:\n  - {id: a, mesh: cube.obj}\n  - {id: a, mesh: cube.obj}\n"},
      {"unsafe_id.yaml", "items:\n  - {id: ../../etc, mesh: cube.obj}\n"},
      {"neg_friction.yaml", "friction: -1\nitems:\n  - {id: a, mesh: cube.obj}\n"},
      {"huge_friction.yaml", "friction: 1e308\nitems:\n  - {id: a, mesh: cube.obj}\n"},
      {"huge_candidates.yaml", "candidates: 1e308\nitems:\n  - {id: a, mesh: cube.obj}\n"},
      {"no_items.yaml", "candidates: 5\nitems: []\n"},
      {"both_sources.yaml", "items:\n  - {id: a, mesh: cube.obj, scan: s.pcd}\n"},
      {"unknown_default_hand.yaml", "hand: octopus\nitems:\n  - {id: a, mesh: cube.obj}\n"},
  };
  for (const auto& [name, content] : files)
    expectClean({name,
                 {"run", file(name, content), "--out", out(name + "_run")},
                 {2},
                 name,
                 out(name + "_run") + "/summary.csv"});
  // An unknown hand on an item is refused when the manifest is read (exit 2, not a failed item
  // with exit 4 at run time): one line naming the manifest, the item and the known hands.
  const std::string octopus =
      file("item_hand.yaml", "items:\n  - {id: a, mesh: cube.obj}\n  - {id: b, mesh: cube.obj, hand: octopus}\n");
  for (const std::string mention : {"item_hand.yaml:3", "item 1 (id 'b')", "unknown hand 'octopus'",
                                    "dlr4, franka_hand, parallel_jaw, three_finger"})
    expectClean({"unknown item hand", {"run", octopus, "--out", out("hand_run")}, {2}, mention, out("hand_run")});
  file("cube.obj", cubeObj());
  const std::string ok = file("ok.yaml", "candidates: 5\nitems:\n  - {id: a, mesh: cube.obj}\n");
  expectClean({"bad shard", {"run", ok, "--out", out("shard_run"), "--shard", "5/2"}, {2}, "shard", ""});
  expectClean({"negative shard", {"run", ok, "--out", out("shard_run"), "--shard", "-1/2"}, {2}, "shard", ""});
  const std::string not_dir = file("a_file", "x") + "/sub";
  expectClean({"run out below a file", {"run", ok, "--out", not_dir}, {2}, not_dir, ""});
}

TEST_F(HostileInputs, SynthOptions) {
  const std::string cube = file("cube.obj", cubeObj());
  expectClean({"bad view", {"synth", cube, "--view", "1,2", "--out", out("s.pcd")}, {2}, "view", out("s.pcd")});
  expectClean({"negative noise",
               {"synth", cube, "--view", "0,30,0.5", "--noise", "-1", "--out", out("s.pcd")},
               {2},
               "noise",
               out("s.pcd")});
  expectClean({"unwritable",
               {"synth", cube, "--view", "0,30,0.5", "--out", "/nonexistent_rg_dir/s.pcd"},
               {2},
               "/nonexistent_rg_dir/s.pcd",
               ""});
  // A camera 1e308 m away overflowed Embree's float rays (assertion, SIGABRT) before the bound.
  expectClean(
      {"huge distance", {"synth", cube, "--view", "0,30,1e308", "--out", out("s.pcd")}, {2}, "distance", out("s.pcd")});
  expectClean({"nan view", {"synth", cube, "--view", "nan,30,0.5", "--out", out("s.pcd")}, {2}, "view", out("s.pcd")});
  expectClean({"huge noise",
               {"synth", cube, "--view", "0,30,0.5", "--noise", "1e308", "--out", out("s.pcd")},
               {2},
               "noise",
               out("s.pcd")});
}

// Every count and size option of every command goes through one validator (pipelines/src/
// cli_checks.hpp): negative, fractional, hex and overflowing values are usage errors naming it.
TEST_F(HostileInputs, CountOptionsOfEveryCommand) {
  const std::string mesh = file("cube.obj", cubeObj()), pcd = (dir_ / "none.pcd").string();
  const std::string yaml = (dir_ / "none.yaml").string(), grasp = file("good.json", kGoodGrasp);
  const std::vector<std::pair<std::vector<std::string>, std::vector<std::string>>> commands = {
      {{"plan", mesh}, {"--candidates", "--seed", "--threads", "--max-grasps"}},
      {{"scan", pcd, "--out", out("c_scan")},
       {"--candidates", "--max-candidates", "--min-grasps", "--seed", "--threads", "--max-grasps",
        "--min-object-points", "--max-object-points"}},
      {{"run", yaml, "--out", out("c_run")}, {"--threads"}},
      {{"experiment", "candidates", mesh, "--out", out("c_ex")},
       {"--trials", "--max-candidates", "--step", "--candidates", "--seed", "--threads"}},
      {{"experiment", "rotation", "--out", out("c_rot")}, {"--grasps", "--steps", "--contacts", "--seed"}},
      {{"synth", mesh, "--view", "0,30,0.5", "--out", out("c.pcd")}, {"--seed"}},
      {{"quality", grasp}, {"--max-iterations"}},
  };
  for (const auto& [prefix, options] : commands)
    for (const auto& opt : options)
      for (const std::string bad : {"-1", "2.5"}) {
        if (bad == "2.5" && opt != options.front()) continue;  // one fraction per command is enough
        auto args = prefix;
        args.push_back(opt);
        args.push_back(bad);
        expectClean({prefix[0] + " " + opt + " " + bad, args, {2}, opt, "", ""});
      }
  // Above the range: refused; its ends: accepted (the grasp file is force-closure: exit 0 or 1).
  expectClean({"quality --max-iterations 100001",
               {"quality", grasp, "--max-iterations", "100001"},
               {2},
               "--max-iterations",
               ""});
  for (const std::string ok : {"0", "100000"}) {
    const auto r = runCli({"quality", grasp, "--max-iterations", ok}, 60.0);
    EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << ok << ": exit " << r.exit_code << " " << r.err;
  }
  expectClean({"scan --min-grasps 0",
               {"scan", pcd, "--out", out("c_scan"), "--min-grasps", "0"},
               {2},
               "--min-grasps",
               out("c_scan")});
  for (const std::string bad : {"0x10", "1e308", "99999999999999999999999", "", "+-3", "010a"})
    expectClean({"scan --max-candidates '" + bad + "'",
                 {"scan", pcd, "--out", out("c_scan"), "--max-candidates", bad},
                 {2},
                 "max-candidates",
                 out("c_scan")});
  EXPECT_FALSE(fs::exists(out("c_scan")));
}

TEST(CliBasics, HelpEverywhere) {
  for (const std::string sub : {"", "quality", "plan", "scan", "synth", "run", "experiment"}) {
    std::vector<std::string> args;
    if (!sub.empty()) args.push_back(sub);
    args.push_back("--help");
    const auto r = runCli(args, 30.0);
    EXPECT_EQ(r.exit_code, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub;
  }
  const auto r = runCli({"frobnicate"}, 30.0);
  EXPECT_EQ(r.exit_code, 2);
}

// Hands from robot descriptions (issue 18): a mesh the URDF names missing or unreadable, a mimic
// cycle, a package:// URI nothing resolves, and a --base-from-camera that is not rigid.
TEST_F(HostileInputs, RobotDescriptions) {
  fs::create_directories(dir_ / "out");
  const std::string cube = file("cube.obj", cubeObj());
  const std::string o = out("robot.json");
  // A two-finger jaw whose palm is `palm` (a <geometry> body) and whose second joint has `mimic`.
  auto hand = [&](const std::string& name, const std::string& palm, const std::string& mimic1,
                  const std::string& mimic2) {
    const std::string finger = R"(<axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/>)";
    file(name + ".urdf", "<robot name=\"j\"><link name=\"palm\"><collision><geometry>" + palm +
                             "</geometry></collision></link>"
                             "<joint name=\"j1\" type=\"prismatic\"><parent link=\"palm\"/><child link=\"f1\"/><origin "
                             "xyz=\"0 0 0.06\"/>" +
                             finger + mimic1 +
                             "</joint><link name=\"f1\"/>"
                             "<joint name=\"j2\" type=\"prismatic\"><parent link=\"palm\"/><child link=\"f2\"/><origin "
                             "xyz=\"0 0 0.06\" rpy=\"0 0 3.14159265\"/>" +
                             finger + mimic2 + "</joint><link name=\"f2\"/></robot>");
    return file(name + ".yaml", "urdf: " + name +
                                    ".urdf\npalm_link: palm\npad_radius_m: 0.008\npad_normal_axis: [0, -1, 0]\n"
                                    "fingers:\n  - {tip_link: f1}\n  - {tip_link: f2}\n");
  };
  const std::string box = "<box size=\"0.06 0.2 0.06\"/>";
  expectClean({"urdf mesh missing",
               {"plan", cube, "--hand", hand("h_missing", "<mesh filename=\"gone.stl\"/>", "", ""), "--out", o},
               {2},
               "gone.stl",
               o});
  file("broken.stl", "solid x\n facet normal 0 0 1\n  outer loop\n");
  expectClean({"urdf mesh unreadable",
               {"plan", cube, "--hand", hand("h_broken", "<mesh filename=\"broken.stl\"/>", "", ""), "--out", o},
               {2},
               "broken.stl",
               o});
  expectClean(
      {"mimic cycle",
       {"plan", cube, "--hand", hand("h_cycle", box, "<mimic joint=\"j2\"/>", "<mimic joint=\"j1\"/>"), "--out", o},
       {2},
       "h_cycle.urdf",
       o});
  expectClean({"unresolvable package uri",
               {"plan", cube, "--hand", hand("h_pkg", "<mesh filename=\"package://nowhere_pkg/m.stl\"/>", "", ""),
                "--package-path", (dir_ / "out").string(), "--out", o},
               {2},
               "package://nowhere_pkg/m.stl",
               o});
  // The command line names its option for the library's field (InputError::field).
  expectClean({"unresolvable package uri names the option",
               {"plan", cube, "--hand", (dir_ / "h_pkg.yaml").string(), "--out", o},
               {2},
               "(option --package-path)",
               o});
  const std::string scaled = file("scaled_base.txt", "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n");
  expectClean({"non-rigid base",
               {"scan", (dir_ / "none.pcd").string(), "--base-from-camera", scaled, "--out", out("rb")},
               {2},
               "scaled_base.txt",
               out("rb")});
  const std::string short_base = file("short_base.txt", "1 2 3\n");
  expectClean({"short base",
               {"scan", (dir_ / "none.pcd").string(), "--base-from-camera", short_base, "--out", out("rb")},
               {2},
               "short_base.txt",
               out("rb")});
  // The same hand with a resolvable mesh and the mimic plans (exit 0 or 1, never 2).
  fs::create_directories(dir_ / "pkgs" / "jaw_description" / "meshes");
  file("pkgs/jaw_description/meshes/palm.obj",
       "v -0.03 -0.1 0\nv 0.03 -0.1 0\nv 0.03 0.1 0\nv -0.03 0.1 0\nv -0.03 -0.1 0.05\nv 0.03 -0.1 0.05\nv 0.03 0.1 "
       "0.05\nv -0.03 0.1 0.05\n"
       "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  const auto ok = runCli(
      {"plan", cube, "--hand",
       hand("h_ok", "<mesh filename=\"package://jaw_description/meshes/palm.obj\"/>", "", "<mimic joint=\"j1\"/>"),
       "--package-path", (dir_ / "pkgs").string(), "--candidates", "30", "--out", o},
      120.0);
  EXPECT_TRUE(ok.exit_code == 0 || ok.exit_code == 1) << ok.err;
}

#pragma once
// The body of every fuzz target, one function per reader, shared by the libFuzzer entry points
// (fuzz_<reader>.cpp) and by the corpus replay test (tests/pipelines/fuzz_corpus_test.cpp), which
// runs every file of tests/fuzz_corpus/<reader>/ through the same function in every build.
// Each returns normally when the reader accepted the input or refused it with InputError; any
// other exception escapes, and a crash, a sanitizer report or a hang is a finding.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/pipelines/json_io.hpp"
#include "raygrasp/pipelines/manifest.hpp"

namespace raygrasp::fuzz {

/// Where inputs are written (readers take paths). The fuzz targets set a relative folder of the
/// same name in every checkout (results/fuzz/scratch-<reader>): no process id or random name in
/// the paths, whose bytes the comparison tracing would feed into the mutations (scripts/fuzz.sh
/// on determinism), and no clash between checkouts fuzzing side by side.
inline std::filesystem::path& scratchDir() {
  static std::filesystem::path dir = "results/fuzz/scratch";
  return dir;
}
inline void setScratchDir(const std::filesystem::path& dir) {
  scratchDir() = dir;
  std::filesystem::create_directories(dir);
}

/// Writes an input file; throws (a finding, never a silently untested input) if it cannot.
inline std::string writeFile(const std::string& path, const uint8_t* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) throw std::runtime_error("fuzz harness: cannot write " + path);
  return path;
}
inline std::string writeInput(const uint8_t* data, size_t size, const std::string& suffix) {
  return writeFile((scratchDir() / ("input" + suffix)).string(), data, size);
}

template <class F>
void expectOnlyInputErrors(F&& f) {
  try {
    f();
  } catch (const raygrasp::InputError&) {}
}

/// Grasp JSON / JSON Lines reader and the evaluator behind it (its interval must stay ordered).
inline void graspJson(const uint8_t* data, size_t size) {
  const std::string path = writeInput(data, size, ".jsonl");
  expectOnlyInputErrors([&] {
    for (const auto& g : readGraspFile(path)) {
      QualityOptions opt;
      opt.max_iterations = 50;
      const auto q = evaluateQuality(g, Measure::Q1, opt);
      if (!(q.lower <= q.upper + 1e-12)) __builtin_trap();  // certified interval must be ordered
    }
  });
}

/// Hand reader: the input is split at the first NUL byte into a YAML sidecar and the URDF it
/// names ("hand.urdf", relative to the YAML, both in one folder).
inline void hand(const uint8_t* data, size_t size) {
  const uint8_t* nul = std::find(data, data + size, uint8_t{0});
  const size_t yaml_size = static_cast<size_t>(nul - data);
  const bool has_urdf = nul != data + size;
  writeFile((scratchDir() / "hand.urdf").string(), has_urdf ? nul + 1 : nul, has_urdf ? size - yaml_size - 1 : 0);
  const std::string yaml = writeFile((scratchDir() / "hand.yaml").string(), data, yaml_size);
  expectOnlyInputErrors([&] { (void)HandModel::fromFile(yaml); });
}

/// Dataset-run manifest reader (YAML) and the shard parser.
inline void manifest(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  expectOnlyInputErrors([&] { (void)parseManifest(text, "fuzz.yaml", "/tmp"); });
  expectOnlyInputErrors([&] {
    const auto shard = parseShard(text.substr(0, 32));
    (void)shardIndices(100, shard);
  });
}

/// Mesh loader (OBJ, PLY, STL, OFF: the first byte picks the file suffix, so each format's parser
/// is reached) and the mass properties behind it.
inline void mesh(const uint8_t* data, size_t size) {
  if (size < 1) return;
  static const char* kSuffix[] = {".obj", ".ply", ".stl", ".off"};
  const std::string path = writeInput(data + 1, size - 1, kSuffix[data[0] % 4]);
  expectOnlyInputErrors([&] {
    const auto m = loadMesh(path);
    (void)computeMassProperties(m);
  });
}

/// Scan readers: PCD (ascii / binary / binary_compressed) and, when the input holds the PNG
/// signature, the 16-bit depth PNG reader: an input starting with it gets fixed intrinsics; bytes
/// before it are an intrinsics file (YAML or JSON) read by loadIntrinsics and used for the PNG.
inline void pcd(const uint8_t* data, size_t size) {
  static const uint8_t kPng[4] = {0x89, 'P', 'N', 'G'};
  const uint8_t* sig = std::search(data, data + size, kPng, kPng + 4);
  const bool png = sig != data + size && size - static_cast<size_t>(sig - data) >= 8;
  const size_t prefix = png ? static_cast<size_t>(sig - data) : 0;
  const std::string path = png ? writeInput(sig, size - prefix, ".png") : writeInput(data, size, ".pcd");
  const std::string intrinsics = prefix > 0 ? writeInput(data, prefix, "_intrinsics.yaml") : std::string();
  expectOnlyInputErrors([&] {
    if (png) {
      CameraIntrinsics k;
      k.fx = k.fy = 525.0;
      k.cx = 319.5;
      k.cy = 239.5;
      if (!intrinsics.empty()) k = loadIntrinsics(intrinsics);
      (void)loadDepthPng(path, k);
    } else {
      (void)loadPcd(path);
    }
  });
}

}  // namespace raygrasp::fuzz

#pragma once
// The body of every fuzz target, one function per reader, shared by the libFuzzer entry points
// (fuzz_<reader>.cpp) and by the corpus replay test (tests/pipelines/fuzz_corpus_test.cpp), which
// runs every file of tests/fuzz_corpus/<reader>/ through the same function in every build.
// Each returns normally when the reader accepted the input or refused it with InputError; any
// other exception escapes, and a crash, a sanitizer report or a hang is a finding.

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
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

/// Readers take paths: each input is written to a per-process temporary file first.
inline std::string writeInput(const uint8_t* data, size_t size, const std::string& suffix) {
  const std::string path = "/tmp/rg_fuzz_" + std::to_string(::getpid()) + suffix;
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

/// Removes this process's temporary inputs (libFuzzer never returns; the replay test does).
inline void removeInputs() {
  for (const char* suffix : {".jsonl", ".urdf", ".obj", ".ply", ".stl", ".off", ".png", ".pcd"})
    std::remove(("/tmp/rg_fuzz_" + std::to_string(::getpid()) + suffix).c_str());
  const std::string dir = "/tmp/rg_fuzz_hand_" + std::to_string(::getpid());
  std::remove((dir + "/hand.urdf").c_str());
  std::remove((dir + "/hand.yaml").c_str());
  ::rmdir(dir.c_str());
}

template <class F>
void expectOnlyInputErrors(F&& f) {
  try {
    f();
  } catch (const raygrasp::InputError&) {
  }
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
  const std::string urdf = writeInput(nul == data + size ? nul : nul + 1, nul == data + size ? 0 : size - yaml_size - 1, ".urdf");
  const std::string dir = "/tmp/rg_fuzz_hand_" + std::to_string(::getpid());
  ::mkdir(dir.c_str(), 0755);
  std::rename(urdf.c_str(), (dir + "/hand.urdf").c_str());
  const std::string yaml = dir + "/hand.yaml";
  std::ofstream(yaml, std::ios::binary).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(yaml_size));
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

/// Scan readers: PCD (ascii / binary / binary_compressed) and, when the input starts with the PNG
/// signature, the 16-bit depth PNG reader.
inline void pcd(const uint8_t* data, size_t size) {
  const bool png = size >= 8 && std::memcmp(data, "\x89PNG", 4) == 0;
  const std::string path = writeInput(data, size, png ? ".png" : ".pcd");
  expectOnlyInputErrors([&] {
    if (png) {
      CameraIntrinsics k;
      k.fx = k.fy = 525.0;
      k.cx = 319.5;
      k.cy = 239.5;
      (void)loadDepthPng(path, k);
    } else {
      (void)loadPcd(path);
    }
  });
}

}  // namespace raygrasp::fuzz

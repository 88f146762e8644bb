#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"

namespace fs = std::filesystem;
using raygrasp::InputError;

TEST(AtomicFile, WritesAndReadsBack) {
  const fs::path dir = fs::temp_directory_path() / ("rg_atomic_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "out.json").string();
  raygrasp::writeFileAtomic(path, "{\"a\": 1}\n");
  EXPECT_EQ(raygrasp::readFile(path), "{\"a\": 1}\n");
  raygrasp::writeFileAtomic(path, "second");  // replaces, never appends
  EXPECT_EQ(raygrasp::readFile(path), "second");
  int leftovers = 0;
  for (const auto& e : fs::directory_iterator(dir)) leftovers += e.path().filename() != "out.json";
  EXPECT_EQ(leftovers, 0) << "temporary files left behind";
  fs::remove_all(dir);
}

TEST(AtomicFile, UnwritableFolderThrowsAndLeavesNothing) {
  EXPECT_THROW(raygrasp::writeFileAtomic("/nonexistent_dir_rg/x.json", "x"), InputError);
  EXPECT_THROW(raygrasp::writeFileAtomic("", "x"), InputError);
  try {
    raygrasp::writeFileAtomic("/nonexistent_dir_rg/x.json", "x");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_rg/x.json"), std::string::npos);
  }
}

TEST(AtomicFile, MissingFileNamedInError) {
  try {
    raygrasp::readFile("/no/such/file.pcd");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/no/such/file.pcd"), std::string::npos);
  }
}

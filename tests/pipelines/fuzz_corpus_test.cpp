// Every file of the fuzz seed corpora (tests/fuzz_corpus/<reader>/), including each input a fuzzer
// ever crashed on (regression_*), runs through the same function as its libFuzzer target
// (fuzz/fuzz_targets.hpp), in the Release tree and under ASan/UBSan: only a result or an
// InputError may come out; a crash, a sanitizer report or another exception fails the test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <vector>

#include "fuzz_targets.hpp"

namespace fs = std::filesystem;

namespace {

const std::map<std::string, std::function<void(const uint8_t*, size_t)>>& targets() {
  static const std::map<std::string, std::function<void(const uint8_t*, size_t)>> t = {
      {"grasp_json", raygrasp::fuzz::graspJson},
      {"hand", raygrasp::fuzz::hand},
      {"manifest", raygrasp::fuzz::manifest},
      {"mesh", raygrasp::fuzz::mesh},
      {"pcd", raygrasp::fuzz::pcd},
  };
  return t;
}

std::vector<fs::path> corpus(const std::string& reader) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(RAYGRASP_SOURCE_DIR) / "tests" / "fuzz_corpus" / reader))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

class FuzzCorpus : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("rg_fuzz_replay_" + std::to_string(::getpid()));
    raygrasp::fuzz::setScratchDir(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(FuzzCorpus, EveryReaderHasACorpusAndEveryFileReplaysCleanly) {
  std::size_t regressions = 0;
  for (const auto& [reader, run] : targets()) {
    const auto files = corpus(reader);
    EXPECT_FALSE(files.empty()) << reader;
    for (const auto& f : files) {
      SCOPED_TRACE(f.string());
      std::ifstream in(f, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      EXPECT_NO_THROW(run(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
      regressions += f.filename().string().rfind("regression_", 0) == 0;
    }
  }
  EXPECT_GE(regressions, 7u);  // the findings so far (README "Reliability")
}

// A fuzz_mesh finding, beyond "no crash": the headerless OFF whose faces
// Assimp silently dropped is refused, naming the file and the face.
TEST_F(FuzzCorpus, HeaderlessOffWithDroppedFacesIsRefused) {
  const auto path = fs::path(RAYGRASP_SOURCE_DIR) / "tests/fuzz_corpus/mesh/regression_off_headerless_dropped_faces";
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes[0] % 4, 3);  // the target's suffix selector: .off
  const std::string off =
      raygrasp::fuzz::writeInput(reinterpret_cast<const uint8_t*>(bytes.data()) + 1, bytes.size() - 1, ".off");
  try {
    (void)raygrasp::loadMesh(off);
    ADD_FAILURE() << "accepted";
  } catch (const raygrasp::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(off + ": OFF face 0"), std::string::npos) << e.what();
  }
}

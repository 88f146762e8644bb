// Fuzzes the dataset-run manifest reader (YAML) and the shard parser.
#include "fuzz_common.hpp"
#include "raygrasp/pipelines/manifest.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  raygrasp::fuzz::expectOnlyInputErrors([&] { (void)raygrasp::parseManifest(text, "fuzz.yaml", "/tmp"); });
  raygrasp::fuzz::expectOnlyInputErrors([&] {
    const auto shard = raygrasp::parseShard(text.substr(0, 32));
    (void)raygrasp::shardIndices(100, shard);
  });
  return 0;
}

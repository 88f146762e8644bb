// libFuzzer entry point for raygrasp::fuzz::manifest (fuzz_targets.hpp); seeds in tests/fuzz_corpus/manifest/.
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  raygrasp::fuzz::setScratchDir("results/fuzz/scratch-manifest");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  raygrasp::fuzz::manifest(data, size);
  return 0;
}

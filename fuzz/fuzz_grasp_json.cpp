// libFuzzer entry point for raygrasp::fuzz::graspJson (fuzz_targets.hpp); seeds in tests/fuzz_corpus/grasp_json/.
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  raygrasp::fuzz::setScratchDir("results/fuzz/scratch-grasp_json");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  raygrasp::fuzz::graspJson(data, size);
  return 0;
}

// libFuzzer entry point for raygrasp::fuzz::pcd (fuzz_targets.hpp); seeds in tests/fuzz_corpus/pcd/.
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  raygrasp::fuzz::setScratchDir("results/fuzz/scratch-pcd");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  raygrasp::fuzz::pcd(data, size);
  return 0;
}

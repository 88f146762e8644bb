// libFuzzer entry point for raygrasp::fuzz::mesh (fuzz_targets.hpp); seeds in tests/fuzz_corpus/mesh/.
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  raygrasp::fuzz::setScratchDir("results/fuzz/scratch-mesh");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  raygrasp::fuzz::mesh(data, size);
  return 0;
}

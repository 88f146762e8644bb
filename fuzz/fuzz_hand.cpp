// libFuzzer entry point for raygrasp::fuzz::hand (fuzz_targets.hpp); seeds in tests/fuzz_corpus/hand/.
#include "fuzz_targets.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  raygrasp::fuzz::setScratchDir("results/fuzz/scratch-hand");
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  raygrasp::fuzz::hand(data, size);
  return 0;
}

// Fuzzes the grasp JSON / JSON Lines reader and the evaluator behind it.
#include "fuzz_common.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/pipelines/json_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = raygrasp::fuzz::writeInput(data, size, ".jsonl");
  raygrasp::fuzz::expectOnlyInputErrors([&] {
    for (const auto& g : raygrasp::readGraspFile(path)) {
      raygrasp::QualityOptions opt;
      opt.max_iterations = 50;
      const auto q = raygrasp::evaluateQuality(g, raygrasp::Measure::Q1, opt);
      if (!(q.lower <= q.upper + 1e-12)) __builtin_trap();  // certified interval must be ordered
    }
  });
  return 0;
}

// Fuzzes the mesh loader (OBJ, PLY, STL, OFF: the first byte picks the file suffix, so each
// format's parser is reached) and the mass properties behind it.
#include "fuzz_common.hpp"
#include "raygrasp/geometry/mesh.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  static const char* kSuffix[] = {".obj", ".ply", ".stl", ".off"};
  const std::string path = raygrasp::fuzz::writeInput(data + 1, size - 1, kSuffix[data[0] % 4]);
  raygrasp::fuzz::expectOnlyInputErrors([&] {
    const auto mesh = raygrasp::loadMesh(path);
    (void)raygrasp::computeMassProperties(mesh);
  });
  return 0;
}

// Fuzzes the scan readers: PCD (ascii / binary / binary_compressed headers and bodies) and, when
// the input starts with the PNG signature, the 16-bit depth PNG reader.
#include <cstring>

#include "fuzz_common.hpp"
#include "raygrasp/perception/camera.hpp"
#include "raygrasp/perception/scan_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool png = size >= 8 && std::memcmp(data, "\x89PNG", 4) == 0;
  const std::string path = raygrasp::fuzz::writeInput(data, size, png ? ".png" : ".pcd");
  raygrasp::fuzz::expectOnlyInputErrors([&] {
    if (png) {
      raygrasp::CameraIntrinsics k;
      k.fx = k.fy = 525.0;
      k.cx = 319.5;
      k.cy = 239.5;
      (void)raygrasp::loadDepthPng(path, k);
    } else {
      (void)raygrasp::loadPcd(path);
    }
  });
  return 0;
}

#include "raygrasp/pipelines/image.hpp"

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/png.hpp"

namespace raygrasp {

RgbImage readPngImage(const std::string& path) {
  const PngImage png = decodePng(readFile(path), path);
  RgbImage out;
  out.width = png.width;
  out.height = png.height;
  out.rgb.resize(static_cast<std::size_t>(png.width) * png.height * 3);
  const int shift = png.bit_depth == 16 ? 8 : 0;
  for (std::size_t p = 0; p < static_cast<std::size_t>(png.width) * png.height; ++p) {
    const std::uint16_t* s = &png.samples[p * png.channels];
    const bool grey = png.channels <= 2;  // grey or grey + alpha; alpha dropped
    for (int c = 0; c < 3; ++c) out.rgb[3 * p + c] = static_cast<std::uint8_t>((grey ? s[0] : s[c]) >> shift);
  }
  return out;
}

}  // namespace raygrasp

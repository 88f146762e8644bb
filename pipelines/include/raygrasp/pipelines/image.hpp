#pragma once
// An 8-bit RGB image as plain data, and PNG reading (libpng inside), so tests and tools can look
// at the pictures raygrasp writes without including OpenCV.

#include <cstdint>
#include <string>
#include <vector>

namespace raygrasp {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< row-major, 3 bytes per pixel (R, G, B)

  const std::uint8_t* at(int x, int y) const { return &rgb[3 * (static_cast<std::size_t>(y) * width + x)]; }
};

/// Reads a PNG (grey, RGB or RGBA; alpha dropped). InputError naming the file if it is missing or
/// not a decodable image.
RgbImage readPngImage(const std::string& path);

}  // namespace raygrasp

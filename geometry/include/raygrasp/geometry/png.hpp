#pragma once
// PNG encoding and decoding in memory (libpng). Pictures, depth images and their tests use it.
//
// Why libpng and not OpenCV's imgcodecs: Debian's libopencv-imgcodecs links GDAL and with it
// about 120 shared libraries, which cost ~0.25 s of dynamic-linker time at EVERY process start
// (measured: an empty program linked with imgcodecs starts in 0.25 s, with core+imgproc+libpng
// in 0.05 s). `raygrasp scan` must finish a whole scene in 1 s, so the codec is libpng itself.

#include <cstdint>
#include <string>
#include <vector>

namespace raygrasp {

struct PngImage {
  int width = 0, height = 0;
  int channels = 0;   ///< 1 grey, 2 grey + alpha, 3 RGB, 4 RGBA
  int bit_depth = 8;  ///< 8 or 16 (samples are 0..255 or 0..65535)
  /// Row-major, channels interleaved: width * height * channels samples.
  std::vector<std::uint16_t> samples;
};

/// Decodes a PNG held in `bytes`. Palette and sub-byte grey images are expanded to 8-bit RGB / grey,
/// transparency chunks to an alpha channel; 16-bit samples are kept as they are (no gamma or
/// colour conversion: a 16-bit depth PNG comes back in its raw units). InputError starting with
/// `what` ("file.png: ...") on anything that is not a complete, valid PNG.
PngImage decodePng(const std::string& bytes, const std::string& what);

/// Encodes `image` (channels 1..4, bit depth 8 or 16, samples sized to match, within range) as a
/// PNG. InputError on an inconsistent image.
std::string encodePng(const PngImage& image);

}  // namespace raygrasp

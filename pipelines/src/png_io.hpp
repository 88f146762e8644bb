#pragma once
// Internal: PNG encoding of an OpenCV BGR image (libpng through geometry/png.hpp, not imgcodecs:
// see png.hpp for the start-up cost), written atomically (DESIGN.md: never a partly written file).

#include <opencv2/core.hpp>
#include <string>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/png.hpp"

namespace raygrasp::detail {

inline void writePngAtomic(const std::string& path, const cv::Mat& bgr) {
  if (path.empty()) throw InputError("PNG output path is empty");
  if (bgr.type() != CV_8UC3) throw InputError(path + ": internal picture is not 8-bit BGR");
  PngImage img;
  img.width = bgr.cols;
  img.height = bgr.rows;
  img.channels = 3;
  img.bit_depth = 8;
  img.samples.resize(static_cast<std::size_t>(bgr.cols) * bgr.rows * 3);
  std::size_t k = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      img.samples[k++] = row[x][2];
      img.samples[k++] = row[x][1];
      img.samples[k++] = row[x][0];
    }
  }
  writeFileAtomic(path, encodePng(img));
}

}  // namespace raygrasp::detail

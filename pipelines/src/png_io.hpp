#pragma once
// Internal: PNG encoding of an OpenCV image, written atomically (DESIGN.md: never a partly
// written output file).

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp::detail {

inline void writePngAtomic(const std::string& path, const cv::Mat& bgr) {
  if (path.empty()) throw InputError("PNG output path is empty");
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", bgr, buf))
    throw InputError(path + ": PNG encoding failed (image " + std::to_string(bgr.cols) + "x" +
                     std::to_string(bgr.rows) + ")");
  writeFileAtomic(path, std::string(buf.begin(), buf.end()));
}

}  // namespace raygrasp::detail

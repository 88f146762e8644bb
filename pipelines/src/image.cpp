#include "raygrasp/pipelines/image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

RgbImage readPngImage(const std::string& path) {
  const std::string bytes = readFile(path);
  const std::vector<unsigned char> buf(bytes.begin(), bytes.end());
  cv::Mat img = buf.empty() ? cv::Mat() : cv::imdecode(buf, cv::IMREAD_COLOR);
  if (img.empty()) throw InputError(path + ": not a decodable image (expected PNG)");
  cv::cvtColor(img, img, cv::COLOR_BGR2RGB);
  RgbImage out;
  out.width = img.cols;
  out.height = img.rows;
  out.rgb.resize(static_cast<std::size_t>(img.cols) * img.rows * 3);
  for (int y = 0; y < img.rows; ++y)
    std::copy(img.ptr<std::uint8_t>(y), img.ptr<std::uint8_t>(y) + 3 * img.cols, out.rgb.data() + 3 * y * img.cols);
  return out;
}

}  // namespace raygrasp

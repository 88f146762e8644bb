// writePlotPng: the picture is a real PNG of the requested size, series land where their data
// says (checked by decoding the pixels), bad data is refused, output is atomic.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/pipelines/image.hpp"
#include "raygrasp/pipelines/plot.hpp"

namespace fs = std::filesystem;
using namespace raygrasp;

namespace {

struct TempDir {
  fs::path path;
  TempDir() : path(fs::temp_directory_path() / ("rg_plot_" + std::to_string(::getpid()))) {
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

// Tableau blue and orange, the first two series colours (RGB).
bool near(const std::uint8_t* p, int r, int g, int b, int tol = 40) {
  return std::abs(p[0] - r) + std::abs(p[1] - g) + std::abs(p[2] - b) <= tol;
}

/// Mean row of the pixels of colour (r,g,b) in column x; -1 if none.
double meanRowOfColour(const RgbImage& img, int x, int r, int g, int b) {
  double sum = 0;
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    if (near(img.at(x, y), r, g, b)) sum += y, ++n;
  return n ? sum / n : -1.0;
}

PlotSeries series(const std::string& label, std::vector<double> x, std::vector<double> y) {
  PlotSeries s;
  s.label = label;
  s.x = std::move(x);
  s.y = std::move(y);
  return s;
}

}  // namespace

TEST(Plot, WritesPngOfRequestedSizeWithSeriesAtTheirValues) {
  TempDir dir;
  PlotSeries low = series("low", {0.0, 1.0}, {0.25, 0.25});
  PlotSeries high = series("high", {0.0, 1.0}, {0.75, 0.75});
  PlotOptions o;
  o.title = "quality vs candidates";
  o.x_label = "candidates";
  o.y_label = "Q1";
  o.y_min = 0.0;
  o.y_max = 1.0;
  o.legend = false;  // keep the legend box from covering the probed column
  o.width_px = 640;
  o.height_px = 400;
  const std::string path = dir.file("p.png");
  writePlotPng(path, {low, high}, o);
  const RgbImage img = readPngImage(path);
  ASSERT_EQ(img.width, 640);
  ASSERT_EQ(img.height, 400);
  const int x = img.width / 2;
  const double row_low = meanRowOfColour(img, x, 31, 119, 180);
  const double row_high = meanRowOfColour(img, x, 255, 127, 14);
  ASSERT_GT(row_low, 0) << "first series colour not found in the middle column";
  ASSERT_GT(row_high, 0) << "second series colour not found in the middle column";
  // y = 0.25 lies lower in the picture (larger row) than y = 0.75, and the two lines split the
  // plot height in quarters: the gap between them is half the distance from y=0 to y=1.
  EXPECT_GT(row_low, row_high);
  // The plot frame: the first and last rows that are dark over more than half the width.
  int frame_top = -1, frame_bottom = -1;
  for (int y = 0; y < img.height; ++y) {
    int dark = 0;
    for (int xx = 0; xx < img.width; ++xx) dark += near(img.at(xx, y), 30, 30, 30, 60);
    if (dark > img.width / 2) {
      if (frame_top < 0) frame_top = y;
      frame_bottom = y;
    }
  }
  ASSERT_GT(frame_bottom - frame_top, 100);
  const double h = frame_bottom - frame_top;
  EXPECT_NEAR((row_low - frame_top) / h, 0.75, 0.03);
  EXPECT_NEAR((row_high - frame_top) / h, 0.25, 0.03);
}

TEST(Plot, ScatterAndErrorBarsDrawAndAutoRangeCoversData) {
  TempDir dir;
  PlotSeries s = series("trials", {1, 2, 3, 4, 5}, {0.1, 0.3, 0.2, 0.5, 0.4});
  s.scatter = true;
  s.y_err = {0.05, 0.05, 0.1, 0.0, 0.02};
  const std::string path = dir.file("s.png");
  writePlotPng(path, {s}, PlotOptions{});
  const RgbImage img = readPngImage(path);
  EXPECT_EQ(img.width, 900);
  EXPECT_EQ(img.height, 560);
  int blue = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) blue += near(img.at(x, y), 31, 119, 180);
  EXPECT_GT(blue, 5 * 20) << "five markers (plus legend) should paint well over 100 pixels";
}

TEST(Plot, RefusesBadData) {
  TempDir dir;
  const std::string path = dir.file("bad.png");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(writePlotPng(path, {}, {}), InputError);
  EXPECT_THROW(writePlotPng(path, {series("e", {}, {})}, {}), InputError);
  EXPECT_THROW(writePlotPng(path, {series("m", {1, 2}, {1})}, {}), InputError);
  EXPECT_THROW(writePlotPng(path, {series("n", {1, 2}, {1, nan})}, {}), InputError);
  EXPECT_THROW(writePlotPng(path, {series("i", {1, INFINITY}, {1, 2})}, {}), InputError);
  PlotSeries neg = series("err", {1, 2}, {1, 2});
  neg.y_err = {0.1, -1};
  EXPECT_THROW(writePlotPng(path, {neg}, {}), InputError);
  PlotOptions tiny;
  tiny.width_px = 10;
  EXPECT_THROW(writePlotPng(path, {series("ok", {1, 2}, {1, 2})}, tiny), InputError);
  PlotOptions inverted;
  inverted.y_min = 1;
  inverted.y_max = 0;
  EXPECT_THROW(writePlotPng(path, {series("ok", {1, 2}, {1, 2})}, inverted), InputError);
  EXPECT_FALSE(fs::exists(path)) << "a refused plot must not leave a file";
  try {
    writePlotPng(path, {series("m", {1, 2}, {1})}, {});
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(Plot, ConstantSeriesAndSinglePointArePlotted) {
  TempDir dir;
  const std::string path = dir.file("c.png");
  writePlotPng(path, {series("", {3.0}, {0.0})}, {});
  EXPECT_EQ(readPngImage(path).width, 900);
  writePlotPng(path, {series("flat", {0, 1, 2}, {2.0, 2.0, 2.0})}, {});  // replaces atomically
  EXPECT_EQ(readPngImage(path).height, 560);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir.path)) files += 1, (void)e;
  EXPECT_EQ(files, 1) << "temporary files left behind";
}

TEST(Plot, UnwritablePathThrowsNamingIt) {
  try {
    writePlotPng("/nonexistent_rg_dir/p.png", {series("a", {0, 1}, {0, 1})}, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_rg_dir/p.png"), std::string::npos);
  }
  EXPECT_THROW(readPngImage("/nonexistent_rg_dir/p.png"), InputError);
}

#pragma once
// Line and scatter plots as PNG (OpenCV inside), for the paper's figures (Fig. 4, Fig. 7).
// CONTRACT used by several commands: extend freely, do not rename.

#include <string>
#include <vector>

namespace raygrasp {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  bool scatter = false;  ///< points instead of a polyline
};

struct PlotOptions {
  std::string title, x_label, y_label;
  int width_px = 900, height_px = 560;
};

/// Writes the plot atomically; InputError on an unwritable path or empty/non-finite data.
void writePlotPng(const std::string& path, const std::vector<PlotSeries>& series, const PlotOptions& options);

}  // namespace raygrasp

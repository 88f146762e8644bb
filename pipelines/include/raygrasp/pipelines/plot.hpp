#pragma once
// Line and scatter plots as PNG (OpenCV inside), for the paper's figures (Fig. 4, Fig. 7).

#include <limits>
#include <string>
#include <vector>

namespace raygrasp {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  bool scatter = false;  ///< points instead of a polyline
  /// Optional symmetric error bars (e.g. one standard deviation): empty, or one per point, >= 0.
  std::vector<double> y_err = {};
};

struct PlotOptions {
  std::string title, x_label, y_label;
  int width_px = 900, height_px = 560;
  /// Axis ranges; NaN (the default) means "fit the data" with a small margin and nice ticks.
  double x_min = std::numeric_limits<double>::quiet_NaN();
  double x_max = std::numeric_limits<double>::quiet_NaN();
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  bool legend = true;  ///< a legend box in the top-right corner when some series has a label
};

/// Writes the plot atomically; InputError on an unwritable path or empty/non-finite data.
/// Throws InputError, too, for series whose x, y (and y_err) sizes differ, negative error bars,
/// an image smaller than 200x150 px or larger than 8000x8000 px, or a fixed range with max <= min.
void writePlotPng(const std::string& path, const std::vector<PlotSeries>& series, const PlotOptions& options);

}  // namespace raygrasp

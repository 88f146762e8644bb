// Line / scatter plots rendered with OpenCV (see plot.hpp).
#include "raygrasp/pipelines/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "png_io.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp {
namespace {

// Tableau-10 in BGR: distinguishable, colour-blind friendly enough for a handful of series.
const cv::Scalar kPalette[] = {{180, 119, 31}, {14, 127, 255},  {44, 160, 44},   {40, 39, 214},  {189, 103, 148},
                               {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr int kShift = 4;  // sub-pixel drawing: coordinates in 1/16 px
constexpr double kSub = 1 << kShift;

/// 1, 2 or 5 times a power of ten, closest above `raw`.
double niceStep(double raw) {
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / p;
  return (f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0) * p;
}

struct Axis {
  double lo = 0, hi = 1, step = 0.2;
};

/// Range [lo, hi] from data (with nice rounding) unless fixed by the options.
Axis makeAxis(double data_lo, double data_hi, double fixed_lo, double fixed_hi) {
  Axis a;
  double lo = std::isnan(fixed_lo) ? data_lo : fixed_lo;
  double hi = std::isnan(fixed_hi) ? data_hi : fixed_hi;
  if (!(hi > lo)) {  // a single value: widen symmetrically
    const double pad = lo == 0.0 ? 0.5 : 0.1 * std::abs(lo);
    if (std::isnan(fixed_lo)) lo -= pad;
    if (std::isnan(fixed_hi)) hi += pad;
    if (!(hi > lo)) hi = lo + 2 * pad;
  }
  a.step = niceStep((hi - lo) / 5.0);
  if (std::isnan(fixed_lo)) lo = std::floor(lo / a.step + 1e-9) * a.step;
  if (std::isnan(fixed_hi)) hi = std::ceil(hi / a.step - 1e-9) * a.step;
  a.lo = lo;
  a.hi = hi;
  return a;
}

std::string tickLabel(double v, double step) {
  if (std::abs(v) < step * 1e-9) v = 0.0;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

cv::Size textSize(const std::string& s, double scale, int thick, int* baseline = nullptr) {
  int b = 0;
  cv::Size sz = cv::getTextSize(s, kFont, scale, thick, &b);
  if (baseline) *baseline = b;
  return sz;
}

void putText(cv::Mat& img, const std::string& s, cv::Point org, double scale, int thick = 1,
             cv::Scalar colour = {30, 30, 30}) {
  cv::putText(img, s, org, kFont, scale, colour, thick, cv::LINE_AA);
}

void drawMarker(cv::Mat& img, cv::Point2d p, cv::Scalar colour, int r) {
  cv::circle(img, cv::Point(int(std::lround(p.x * kSub)), int(std::lround(p.y * kSub))), r << kShift, colour,
             cv::FILLED, cv::LINE_AA, kShift);
}

void drawLine(cv::Mat& img, cv::Point2d a, cv::Point2d b, cv::Scalar colour, int thick) {
  cv::line(img, cv::Point(int(std::lround(a.x * kSub)), int(std::lround(a.y * kSub))),
           cv::Point(int(std::lround(b.x * kSub)), int(std::lround(b.y * kSub))), colour, thick, cv::LINE_AA, kShift);
}

void validate(const std::string& path, const std::vector<PlotSeries>& series, const PlotOptions& o) {
  const std::string where = "plot " + path + ": ";
  if (o.width_px < 200 || o.height_px < 150 || o.width_px > 8000 || o.height_px > 8000)
    throw InputError(where + "image size must be within 200x150..8000x8000 px, found " + std::to_string(o.width_px) +
                     "x" + std::to_string(o.height_px));
  if (series.empty()) throw InputError(where + "no data series");
  for (size_t i = 0; i < series.size(); ++i) {
    const PlotSeries& s = series[i];
    const std::string name = "series " + std::to_string(i) + (s.label.empty() ? "" : " '" + s.label + "'");
    if (s.x.empty()) throw InputError(where + name + " has no points");
    if (s.x.size() != s.y.size())
      throw InputError(where + name + ": x has " + std::to_string(s.x.size()) + " values, y has " +
                       std::to_string(s.y.size()));
    if (!s.y_err.empty() && s.y_err.size() != s.y.size())
      throw InputError(where + name + ": y_err has " + std::to_string(s.y_err.size()) + " values, expected 0 or " +
                       std::to_string(s.y.size()));
    for (size_t k = 0; k < s.x.size(); ++k) {
      if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k]))
        throw InputError(where + name + ": point " + std::to_string(k) + " is not finite");
      if (!s.y_err.empty() && !(std::isfinite(s.y_err[k]) && s.y_err[k] >= 0))
        throw InputError(where + name + ": y_err[" + std::to_string(k) + "] must be finite and >= 0");
    }
  }
  auto bad_range = [](double lo, double hi) { return !std::isnan(lo) && !std::isnan(hi) && !(hi > lo); };
  auto non_finite = [](double v) { return !std::isnan(v) && !std::isfinite(v); };
  if (bad_range(o.x_min, o.x_max) || bad_range(o.y_min, o.y_max) || non_finite(o.x_min) || non_finite(o.x_max) ||
      non_finite(o.y_min) || non_finite(o.y_max))
    throw InputError(where + "fixed axis range must be finite with max > min");
}

}  // namespace

void writePlotPng(const std::string& path, const std::vector<PlotSeries>& series, const PlotOptions& options) {
  validate(path, series, options);
  const int W = options.width_px, H = options.height_px;
  const double fs = std::clamp(std::min(W / 900.0, H / 560.0), 0.6, 3.0);  // font scale factor

  double xlo = INFINITY, xhi = -INFINITY, ylo = INFINITY, yhi = -INFINITY;
  for (const auto& s : series)
    for (size_t k = 0; k < s.x.size(); ++k) {
      const double e = s.y_err.empty() ? 0.0 : s.y_err[k];
      xlo = std::min(xlo, s.x[k]);
      xhi = std::max(xhi, s.x[k]);
      ylo = std::min(ylo, s.y[k] - e);
      yhi = std::max(yhi, s.y[k] + e);
    }
  const Axis ax = makeAxis(xlo, xhi, options.x_min, options.x_max);
  const Axis ay = makeAxis(ylo, yhi, options.y_min, options.y_max);

  // Margins sized from the widest tick label so nothing is cut off.
  const double tick_scale = 0.45 * fs;
  int widest = 0;
  for (double v = ay.lo; v <= ay.hi + ay.step * 1e-6; v += ay.step)
    widest = std::max(widest, textSize(tickLabel(v, ay.step), tick_scale, 1).width);
  const int text_h = textSize("0", tick_scale, 1).height;
  const int left = widest + int(14 * fs) + (options.y_label.empty() ? 0 : int(28 * fs));
  const int bottom = text_h + int(16 * fs) + (options.x_label.empty() ? 0 : int(26 * fs));
  const int top = options.title.empty() ? int(16 * fs) : int(40 * fs);
  const int right = int(24 * fs);
  const cv::Rect area(left, top, std::max(10, W - left - right), std::max(10, H - top - bottom));

  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x, double y) {
    return cv::Point2d((x - ax.lo) / (ax.hi - ax.lo) * area.width,
                       area.height - (y - ay.lo) / (ay.hi - ay.lo) * area.height);
  };

  // Grid and ticks.
  const cv::Scalar grid(225, 225, 225), ink(30, 30, 30);
  auto first_tick = [](const Axis& a) { return std::ceil(a.lo / a.step - 1e-9) * a.step; };
  for (double v = first_tick(ax); v <= ax.hi + ax.step * 1e-6; v += ax.step) {
    const int x = left + int(std::lround(px(v, ay.lo).x));
    cv::line(img, {x, top}, {x, top + area.height}, grid, 1);
    cv::line(img, {x, top + area.height}, {x, top + area.height + 5}, ink, 1);
    const std::string s = tickLabel(v, ax.step);
    const cv::Size sz = textSize(s, tick_scale, 1);
    putText(img, s, {x - sz.width / 2, top + area.height + 8 + sz.height}, tick_scale);
  }
  for (double v = first_tick(ay); v <= ay.hi + ay.step * 1e-6; v += ay.step) {
    const int y = top + int(std::lround(px(ax.lo, v).y));
    cv::line(img, {left, y}, {left + area.width, y}, grid, 1);
    cv::line(img, {left - 5, y}, {left, y}, ink, 1);
    const std::string s = tickLabel(v, ay.step);
    const cv::Size sz = textSize(s, tick_scale, 1);
    putText(img, s, {left - 8 - sz.width, y + sz.height / 2}, tick_scale);
  }

  // Data, drawn in the plot area's ROI so OpenCV clips at its border.
  cv::Mat roi = img(area);
  const int thick = std::max(2, int(std::lround(2 * fs)));
  const int marker = std::max(2, int(std::lround(3.5 * fs)));
  for (size_t i = 0; i < series.size(); ++i) {
    const PlotSeries& s = series[i];
    const cv::Scalar c = kPalette[i % (sizeof kPalette / sizeof kPalette[0])];
    for (size_t k = 0; k < s.y_err.size(); ++k) {
      if (s.y_err[k] == 0.0) continue;
      const cv::Point2d a = px(s.x[k], s.y[k] - s.y_err[k]), b = px(s.x[k], s.y[k] + s.y_err[k]);
      drawLine(roi, a, b, c, 1);
      drawLine(roi, a - cv::Point2d(marker, 0), a + cv::Point2d(marker, 0), c, 1);
      drawLine(roi, b - cv::Point2d(marker, 0), b + cv::Point2d(marker, 0), c, 1);
    }
    if (s.scatter || s.x.size() == 1) {
      for (size_t k = 0; k < s.x.size(); ++k) drawMarker(roi, px(s.x[k], s.y[k]), c, marker);
    } else {
      for (size_t k = 1; k < s.x.size(); ++k) drawLine(roi, px(s.x[k - 1], s.y[k - 1]), px(s.x[k], s.y[k]), c, thick);
    }
  }
  cv::rectangle(img, area, ink, 1);

  // Labels and title.
  const double label_scale = 0.55 * fs;
  if (!options.x_label.empty()) {
    const cv::Size sz = textSize(options.x_label, label_scale, 1);
    putText(img, options.x_label, {left + area.width / 2 - sz.width / 2, H - int(8 * fs)}, label_scale);
  }
  if (!options.y_label.empty()) {
    int base = 0;
    const cv::Size sz = textSize(options.y_label, label_scale, 1, &base);
    cv::Mat strip(sz.height + base + 4, sz.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
    putText(strip, options.y_label, {2, sz.height + 2}, label_scale);
    cv::rotate(strip, strip, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int x0 = int(6 * fs);
    int y0 = top + area.height / 2 - strip.rows / 2;
    cv::Rect dst(x0, y0, strip.cols, strip.rows);
    dst &= cv::Rect(0, 0, W, H);
    strip(cv::Rect(0, dst.y - y0, dst.width, dst.height)).copyTo(img(dst));
  }
  if (!options.title.empty()) {
    const double ts = 0.7 * fs;
    const cv::Size sz = textSize(options.title, ts, thick);
    putText(img, options.title, {W / 2 - sz.width / 2, int(10 * fs) + sz.height}, ts, thick);
  }

  // Legend (top-right of the plot area).
  bool any_label = false;
  int legend_w = 0;
  for (const auto& s : series)
    if (!s.label.empty()) {
      any_label = true;
      legend_w = std::max(legend_w, textSize(s.label, tick_scale, 1).width);
    }
  if (options.legend && any_label) {
    const int row = text_h + int(10 * fs), sample = int(28 * fs), pad = int(8 * fs);
    int n = 0;
    for (const auto& s : series) n += !s.label.empty();
    const cv::Rect box(left + area.width - legend_w - sample - 3 * pad, top + pad,
                       legend_w + sample + 2 * pad + pad / 2, n * row + pad);
    cv::Mat sub = img(box & cv::Rect(0, 0, W, H));
    cv::Mat white(sub.size(), sub.type(), cv::Scalar(255, 255, 255));
    cv::addWeighted(sub, 0.15, white, 0.85, 0.0, sub);
    cv::rectangle(img, box, {160, 160, 160}, 1);
    int r = 0;
    for (size_t i = 0; i < series.size(); ++i) {
      if (series[i].label.empty()) continue;
      const cv::Scalar c = kPalette[i % (sizeof kPalette / sizeof kPalette[0])];
      const int y = box.y + pad / 2 + r * row + row / 2;
      const cv::Point2d a(box.x + pad, y), b(box.x + pad + sample, y);
      if (series[i].scatter)
        drawMarker(img, (a + b) * 0.5, c, marker);
      else
        drawLine(img, a, b, c, thick);
      putText(img, series[i].label, {box.x + 2 * pad + sample, y + text_h / 2}, tick_scale);
      ++r;
    }
  }

  detail::writePngAtomic(path, img);
}

}  // namespace raygrasp

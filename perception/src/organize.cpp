// organizeSingleView (camera.hpp): an organized scan stored unorganized, back on its pixel grid.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/perception/camera.hpp"

namespace raygrasp {

void OrganizeOptions::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw InputError(std::string("organize options: ") + what);
  };
  need(max_half_angle_rad > 0 && max_half_angle_rad < 1.5, "max_half_angle_rad must be in (0, 1.5)");
  need(max_hidden_fraction >= 0 && max_hidden_fraction <= 1, "max_hidden_fraction must be in [0, 1]");
  need(hidden_depth_m >= 0 && std::isfinite(hidden_depth_m), "hidden_depth_m must be >= 0");
  need(max_pixels >= 1000, "max_pixels must be >= 1000");
}

namespace {

// The finite points in the image plane z = 1 of the sensor frame: (x/z, y/z), their depth z and
// their index in the cloud.
struct Projected {
  std::vector<Eigen::Vector2d> q;
  std::vector<double> z;
  std::vector<int> src;
  Eigen::AlignedBox2d box;
};

// Buckets of a uniform grid of cell `h` over the image plane, kept only for the 3 x 3 cells
// around the query points: one pass over the points, no bucket for the rest.
class CellHash {
 public:
  CellHash(const Projected& p, double h, const std::vector<int>& queries) : p_(p), h_(h) {
    for (int i : queries) {
      const Eigen::Vector2i c = cell(p.q[i]);
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy) cells_[key(c + Eigen::Vector2i(dx, dy))];
    }
    for (std::size_t i = 0; i < p.q.size(); ++i) {
      auto it = cells_.find(key(cell(p.q[i])));
      if (it != cells_.end()) it->second.push_back(static_cast<int>(i));
    }
  }
  // Calls f(j) for every point j in the 3 x 3 cells around query point q.
  template <class F>
  void around(const Eigen::Vector2d& q, F&& f) const {
    const Eigen::Vector2i c = cell(q);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy) {
        auto it = cells_.find(key(c + Eigen::Vector2i(dx, dy)));
        if (it == cells_.end()) continue;
        for (int j : it->second) f(j);
      }
  }

 private:
  Eigen::Vector2i cell(const Eigen::Vector2d& q) const {
    return Eigen::Vector2i(static_cast<int>(std::floor((q.x() - p_.box.min().x()) / h_)),
                           static_cast<int>(std::floor((q.y() - p_.box.min().y()) / h_)));
  }
  static std::uint64_t key(const Eigen::Vector2i& c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.x())) << 32) | static_cast<std::uint32_t>(c.y());
  }
  const Projected& p_;
  double h_;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Spacing of the points in the image plane from up to ~4000 of them: the median distance to the
// nearest other point, and the median distance to the nearest one along each axis (a neighbour
// within 0.3 spacing of the same row, or of the same column). Coincident points are skipped.
struct Spacing {
  double nearest = 0, along_x = 0, along_y = 0;
};

Spacing measureSpacing(const Projected& p) {
  Spacing s;
  const double n = static_cast<double>(p.q.size());
  // >= the spacing (points cover less than their box), and at least a millionth of the box's
  // length (cell indices stay small on a degenerate, line-like box).
  const double h = std::max(std::sqrt(p.box.sizes().prod() / n), 1e-6 * p.box.sizes().maxCoeff());
  if (!(h > 0) || !std::isfinite(h)) return s;
  std::vector<int> queries;
  for (std::size_t i = 0; i < p.q.size(); i += std::max<std::size_t>(1, p.q.size() / 4000))
    queries.push_back(static_cast<int>(i));
  const CellHash hash(p, h, queries);
  const double eps2 = 1e-12 * h * h;
  std::vector<double> nn;
  for (int i : queries) {
    double best = std::numeric_limits<double>::infinity();
    hash.around(p.q[i], [&](int j) {
      const double d2 = (p.q[j] - p.q[i]).squaredNorm();
      if (d2 > eps2) best = std::min(best, d2);
    });
    if (std::isfinite(best)) nn.push_back(std::sqrt(best));
  }
  s.nearest = median(nn);
  if (!(s.nearest > 0)) return s;
  std::vector<double> ax, ay;
  const double tol = 0.3 * s.nearest;
  for (int i : queries) {
    double bx = std::numeric_limits<double>::infinity(), by = bx;
    hash.around(p.q[i], [&](int j) {
      const Eigen::Vector2d d = (p.q[j] - p.q[i]).cwiseAbs();
      if (d.y() < tol && d.x() > tol) bx = std::min(bx, d.x());
      if (d.x() < tol && d.y() > tol) by = std::min(by, d.y());
    });
    if (std::isfinite(bx)) ax.push_back(bx);
    if (std::isfinite(by)) ay.push_back(by);
  }
  s.along_x = median(ax);
  s.along_y = median(ay);
  return s;
}

// Pixel coordinate of image-plane coordinate a under focal f and principal point c.
inline long pixelOf(double a, double f, double c) { return std::lround(a * f + c); }

// When the points lie on a pixel grid of pitch (px, py) (at least 80 % within 0.2 px of its
// centres in both axes), the grid's intrinsics: the least-squares line through (a, pixel index)
// per axis, the index origin at the smallest one. `too_large` when that grid would have more
// than max_pixels pixels.
bool fitGrid(const Projected& p, double px, double py, long max_pixels, CameraIntrinsics* k, bool* too_large) {
  *too_large = false;
  if (!(px > 0 && py > 0)) return false;
  const double fx0 = 1.0 / px, fy0 = 1.0 / py;
  // The grid's phase per axis: the circular mean of the fractional pixel coordinates.
  // Phase, grid test and fit from up to ~20000 of the points (plenty for the statistics); the
  // image's extent from all of them.
  std::vector<Eigen::Vector2d> sample;
  for (std::size_t i = 0; i < p.q.size(); i += std::max<std::size_t>(1, p.q.size() / 20000)) sample.push_back(p.q[i]);
  std::complex<double> sx(0, 0), sy(0, 0);
  for (const auto& q : sample) {
    sx += std::polar(1.0, 2 * kPi * q.x() * fx0);
    sy += std::polar(1.0, 2 * kPi * q.y() * fy0);
  }
  const double phx = std::arg(sx) / (2 * kPi), phy = std::arg(sy) / (2 * kPi);
  std::size_t on = 0;
  for (const auto& q : sample) {
    const double ux = q.x() * fx0 - phx, uy = q.y() * fy0 - phy;
    on += std::abs(ux - std::round(ux)) < 0.2 && std::abs(uy - std::round(uy)) < 0.2;
  }
  if (on < 0.8 * static_cast<double>(sample.size())) return false;
  // Least squares u = f a + c over the points on the grid, u their rounded grid index.
  auto fit = [&](bool y, double f0, double ph, double* f, double* c) {
    double sa = 0, su = 0, saa = 0, sau = 0, m = 0;
    for (const auto& q : sample) {
      const double a = y ? q.y() : q.x();
      const double u = a * f0 - ph;
      if (std::abs(u - std::round(u)) >= 0.2) continue;
      const double iu = std::round(u);
      sa += a, su += iu, saa += a * a, sau += a * iu, m += 1;
    }
    const double det = m * saa - sa * sa;
    if (!(m >= 100 && det > 0)) return false;
    *f = (m * sau - sa * su) / det;
    *c = (su - *f * sa) / m;
    return *f > 0 && std::isfinite(*f + *c);
  };
  CameraIntrinsics g;
  if (!fit(false, fx0, phx, &g.fx, &g.cx) || !fit(true, fy0, phy, &g.fy, &g.cy)) return false;
  const double w = p.box.sizes().x() * g.fx + 2, h = p.box.sizes().y() * g.fy + 2;  // pixels, with rounding
  if (!(w * h <= static_cast<double>(max_pixels))) {
    *too_large = true;
    return false;
  }
  // Shift the index origin to the smallest pixel.
  long umin = std::numeric_limits<long>::max(), vmin = umin, umax = std::numeric_limits<long>::min(), vmax = umax;
  for (const auto& q : p.q) {
    const long u = pixelOf(q.x(), g.fx, g.cx), v = pixelOf(q.y(), g.fy, g.cy);
    umin = std::min(umin, u), umax = std::max(umax, u), vmin = std::min(vmin, v), vmax = std::max(vmax, v);
  }
  g.cx -= static_cast<double>(umin);
  g.cy -= static_cast<double>(vmin);
  g.width = static_cast<int>(umax - umin + 1);
  g.height = static_cast<int>(vmax - vmin + 1);
  *k = g;
  return true;
}

// The image of the points under camera k: each pixel keeps its nearest point.
struct Raster {
  std::vector<int> kept;  // per pixel: index into Projected, or -1
  std::size_t hidden = 0, merged = 0;
};

Raster rasterize(const Projected& p, const CameraIntrinsics& k, double hidden_depth_m) {
  Raster r;
  const std::size_t W = static_cast<std::size_t>(k.width), H = static_cast<std::size_t>(k.height);
  r.kept.assign(W * H, -1);
  std::vector<std::size_t> pix(p.q.size());
  for (std::size_t i = 0; i < p.q.size(); ++i) {
    const long u = std::clamp<long>(pixelOf(p.q[i].x(), k.fx, k.cx), 0, static_cast<long>(W) - 1);
    const long v = std::clamp<long>(pixelOf(p.q[i].y(), k.fy, k.cy), 0, static_cast<long>(H) - 1);
    pix[i] = static_cast<std::size_t>(v) * W + static_cast<std::size_t>(u);
    int& slot = r.kept[pix[i]];
    if (slot < 0 || p.z[i] < p.z[slot] || (p.z[i] == p.z[slot] && static_cast<int>(i) < slot))
      slot = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < p.q.size(); ++i) {
    const int s = r.kept[pix[i]];
    if (s == static_cast<int>(i)) continue;
    if (p.z[i] > p.z[s] + hidden_depth_m)
      ++r.hidden;
    else
      ++r.merged;
  }
  return r;
}

}  // namespace

OrganizeResult organizeSingleView(const PointCloud& cloud, const OrganizeOptions& opt) {
  opt.validate();
  OrganizeResult res;
  if (cloud.organized()) {
    res.reason = "the cloud is organized already";
    return res;
  }
  const Eigen::Matrix3d R_T = cloud.sensor_orientation.normalized().toRotationMatrix().transpose();
  const double max_tan = std::tan(opt.max_half_angle_rad);
  Projected p;
  p.box.setEmpty();
  p.q.reserve(cloud.size());
  p.z.reserve(cloud.size());
  p.src.reserve(cloud.size());
  std::size_t finite = 0, outside = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& pt = cloud.points[i];
    if (!pt.allFinite()) continue;
    ++finite;
    const Eigen::Vector3d s = R_T * (pt.cast<double>() - cloud.sensor_origin);
    if (!(s.z() > 1e-6) || std::abs(s.x()) > max_tan * s.z() || std::abs(s.y()) > max_tan * s.z()) {
      ++outside;
      continue;
    }
    p.q.emplace_back(s.x() / s.z(), s.y() / s.z());
    p.z.push_back(s.z());
    p.src.push_back(static_cast<int>(i));
    p.box.extend(p.q.back());
  }
  if (finite < 100) {
    res.reason = "fewer than 100 finite points";
    return res;
  }
  if (outside > 0) {
    res.reason = std::to_string(outside) + " points behind the sensor or outside its field of view";
    return res;
  }
  const Spacing sp = measureSpacing(p);
  if (!(sp.nearest > 0)) {
    res.reason = "the points have no measurable spacing";
    return res;
  }
  CameraIntrinsics k;
  bool too_large = false;
  if (!fitGrid(p, sp.along_x, sp.along_y, opt.max_pixels, &k, &too_large)) {
    res.reason = too_large ? "the pixel grid is larger than " + std::to_string(opt.max_pixels) + " pixels"
                           : "the points do not lie on a pixel grid";
    return res;
  }
  const Raster r = rasterize(p, k, opt.hidden_depth_m);
  const double n = static_cast<double>(p.q.size());
  res.hidden_fraction = static_cast<double>(r.hidden) / n;
  res.merged_fraction = static_cast<double>(r.merged) / n;
  if (res.hidden_fraction > opt.max_hidden_fraction) {
    res.reason = "points lie behind others along the sensor's rays (a cloud from several viewpoints?)";
    return res;
  }
  PointCloud& o = res.organized;
  o.width = k.width;
  o.height = k.height;
  o.sensor_origin = cloud.sensor_origin;
  o.sensor_orientation = cloud.sensor_orientation;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  o.points.assign(r.kept.size(), Eigen::Vector3f::Constant(nan));
  if (!cloud.rgb.empty()) o.rgb.assign(r.kept.size(), Eigen::Matrix<std::uint8_t, 3, 1>::Zero());
  if (!cloud.normals.empty()) o.normals.assign(r.kept.size(), Eigen::Vector3f::Constant(nan));
  for (std::size_t i = 0; i < r.kept.size(); ++i) {
    if (r.kept[i] < 0) continue;
    const int s = p.src[r.kept[i]];
    o.points[i] = cloud.points[s];
    if (!cloud.rgb.empty()) o.rgb[i] = cloud.rgb[s];
    if (!cloud.normals.empty()) o.normals[i] = cloud.normals[s];
  }
  res.camera = k;
  res.ok = true;
  return res;
}

}  // namespace raygrasp

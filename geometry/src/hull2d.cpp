#include "raygrasp/geometry/hull2d.hpp"

#include <algorithm>
#include <cstddef>

namespace raygrasp {

std::vector<int> convexHull2d(const std::vector<Eigen::Vector2d>& pts) {
  std::vector<int> idx(pts.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    return pts[a].x() < pts[b].x() || (pts[a].x() == pts[b].x() && pts[a].y() < pts[b].y());
  });
  // Equal points collapse to one: a repeated point makes a zero cross product, which the chain
  // treats as collinear and drops, except as the first of a chain.
  idx.erase(std::unique(idx.begin(), idx.end(), [&](int a, int b) { return pts[a] == pts[b]; }), idx.end());
  if (idx.size() < 3) return {};
  auto cross = [&](int o, int a, int b) {
    return (pts[a] - pts[o]).x() * (pts[b] - pts[o]).y() - (pts[a] - pts[o]).y() * (pts[b] - pts[o]).x();
  };
  std::vector<int> h(2 * idx.size());
  std::size_t k = 0;
  for (int i : idx) {  // lower chain, left to right
    while (k >= 2 && cross(h[k - 2], h[k - 1], i) <= 0) --k;
    h[k++] = i;
  }
  for (std::size_t j = idx.size() - 1, t = k + 1; j-- > 0;) {  // upper chain, right to left
    const int i = idx[j];
    while (k >= t && cross(h[k - 2], h[k - 1], i) <= 0) --k;
    h[k++] = i;
  }
  h.resize(k - 1);              // the last point is the first
  if (h.size() < 3) h.clear();  // all on one line
  return h;
}

bool insideConvexPolygon(const std::vector<Eigen::Vector2d>& ccw, const Eigen::Vector2d& p, double margin) {
  if (ccw.size() < 3) return false;
  for (std::size_t i = 0; i < ccw.size(); ++i) {
    const Eigen::Vector2d& a = ccw[i];
    const Eigen::Vector2d e = ccw[(i + 1) % ccw.size()] - a;
    const double cross = e.x() * (p - a).y() - e.y() * (p - a).x();  // |e| times p's distance left of e
    if (cross < -margin * e.norm()) return false;
  }
  return true;
}

}  // namespace raygrasp

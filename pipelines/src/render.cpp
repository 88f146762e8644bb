// Grasp pictures: a small perspective z-buffer rasteriser (Lambert, two-sided) into OpenCV images,
// with translucent layers for the hand and the friction cones (see render.hpp).
#include "raygrasp/pipelines/render.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>

#include "png_io.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"

namespace raygrasp {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// Grasp colours (BGR): red, blue, green, purple, orange, teal, ...
const cv::Vec3f kGraspPalette[] = {{40, 39, 214},  {180, 119, 31}, {44, 160, 44},   {189, 103, 148},
                                   {14, 127, 255}, {207, 190, 23}, {194, 119, 227}, {34, 189, 188}};
const cv::Vec3f kObjectColour(200, 212, 222);  // warm light grey
const cv::Vec3f kHandColour(190, 140, 70);     // steel blue

cv::Vec3f graspColour(size_t i) { return kGraspPalette[i % (sizeof kGraspPalette / sizeof kGraspPalette[0])]; }
cv::Scalar toScalar(const cv::Vec3f& c) { return cv::Scalar(c[0], c[1], c[2]); }

/// Pinhole camera: p_C = R_CW p_W + t_CW, z forward, y down; pixel = f (x/z, y/z) + (cx, cy).
struct Camera {
  Eigen::Matrix3d R_CW = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_CW = Eigen::Vector3d::Zero();
  double f = 500, cx = 0, cy = 0;
  double near_m = 1e-6;

  Eigen::Vector3d toCamera(const Eigen::Vector3d& p_W) const { return R_CW * p_W + t_CW; }
  /// (u, v, z); z <= near_m means behind the camera.
  Eigen::Vector3d project(const Eigen::Vector3d& p_W) const {
    const Eigen::Vector3d p = toCamera(p_W);
    if (p.z() <= near_m) return {0, 0, p.z()};
    return {f * p.x() / p.z() + cx, f * p.y() / p.z() + cy, p.z()};
  }
  Eigen::Vector3d viewDir_W() const { return R_CW.row(2).transpose(); }
};

/// Chooses f, cx, cy so that `points_W` (in front of the camera) fill the picture with a margin;
/// `top_px` rows are kept for text.
void fitIntrinsics(Camera& cam, const std::vector<Eigen::Vector3d>& points_W, int W, int H, int top_px) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const auto& p_W : points_W) {
    const Eigen::Vector3d p = cam.toCamera(p_W);
    if (p.z() <= cam.near_m) continue;
    x0 = std::min(x0, p.x() / p.z());
    x1 = std::max(x1, p.x() / p.z());
    y0 = std::min(y0, p.y() / p.z());
    y1 = std::max(y1, p.y() / p.z());
  }
  if (!(x1 >= x0)) throw InputError("render: nothing to draw in front of the camera");
  const double margin = 0.07;
  const double avail_w = W * (1 - 2 * margin), avail_h = (H - top_px) * (1 - 2 * margin);
  const double span_x = std::max(x1 - x0, 1e-9), span_y = std::max(y1 - y0, 1e-9);
  cam.f = std::min(avail_w / span_x, avail_h / span_y);
  cam.cx = W / 2.0 - cam.f * (x0 + x1) / 2;
  cam.cy = top_px + (H - top_px) / 2.0 - cam.f * (y0 + y1) / 2;
}

/// A colour image plus a depth buffer (camera z, +inf where empty).
struct Layer {
  cv::Mat3f colour;
  cv::Mat1f depth;
  /// Holds every pixel rasterTriangle wrote (outside it the layer is empty: depth kInf).
  cv::Rect drawn;
  Layer(int W, int H) : colour(H, W, cv::Vec3f(0, 0, 0)), depth(H, W, kInf) {}
  void mark(int x0, int y0, int x1, int y1) {
    const cv::Rect r(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
    drawn = drawn.empty() ? r : (drawn | r);
  }
  /// Empty again (only the drawn pixels are reset: a layer is reused per object).
  void clear() {
    if (!drawn.empty()) {
      colour(drawn).setTo(cv::Vec3f(0, 0, 0));
      depth(drawn).setTo(kInf);
    }
    drawn = cv::Rect();
  }
};

/// Lambert, two-sided, with a head light slightly from above-left so faces facing the camera
/// are not all equally bright.
float shade(const Eigen::Vector3d& n_W, const Eigen::Vector3d& light_W) {
  const double nn = n_W.norm();
  if (nn <= 0) return 0.6f;
  return static_cast<float>(0.28 + 0.72 * std::abs(n_W.dot(light_W)) / nn);
}

/// Z-buffered triangle into `layer` (perspective-correct depth from interpolated 1/z).
void rasterTriangle(Layer& layer, const Camera& cam, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    const Eigen::Vector3d& c, const cv::Vec3f& colour) {
  const Eigen::Vector3d pa = cam.project(a), pb = cam.project(b), pc = cam.project(c);
  if (pa.z() <= cam.near_m || pb.z() <= cam.near_m || pc.z() <= cam.near_m) return;
  const int W = layer.depth.cols, H = layer.depth.rows;
  const double area = (pb.x() - pa.x()) * (pc.y() - pa.y()) - (pb.y() - pa.y()) * (pc.x() - pa.x());
  if (std::abs(area) < 1e-12) return;
  const int x0 = std::max(0, int(std::floor(std::min({pa.x(), pb.x(), pc.x()}))));
  const int x1 = std::min(W - 1, int(std::ceil(std::max({pa.x(), pb.x(), pc.x()}))));
  const int y0 = std::max(0, int(std::floor(std::min({pa.y(), pb.y(), pc.y()}))));
  const int y1 = std::min(H - 1, int(std::ceil(std::max({pa.y(), pb.y(), pc.y()}))));
  if (x0 > x1 || y0 > y1) return;
  layer.mark(x0, y0, x1, y1);
  const double iza = 1 / pa.z(), izb = 1 / pb.z(), izc = 1 / pc.z();
  for (int y = y0; y <= y1; ++y) {
    float* drow = layer.depth.ptr<float>(y);
    cv::Vec3f* crow = layer.colour.ptr<cv::Vec3f>(y);
    const double py = y + 0.5;
    for (int x = x0; x <= x1; ++x) {
      const double px = x + 0.5;
      // Barycentric weights from edge functions (sign-independent of the winding).
      const double w0 = ((pb.x() - px) * (pc.y() - py) - (pb.y() - py) * (pc.x() - px)) / area;
      const double w1 = ((pc.x() - px) * (pa.y() - py) - (pc.y() - py) * (pa.x() - px)) / area;
      const double w2 = 1.0 - w0 - w1;
      if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
      const float z = static_cast<float>(1.0 / (w0 * iza + w1 * izb + w2 * izc));
      if (z < drow[x]) {
        drow[x] = z;
        crow[x] = colour;
      }
    }
  }
}

void rasterMesh(Layer& layer, const Camera& cam, const TriangleMesh& mesh, const cv::Vec3f& base,
                const Eigen::Vector3d& light_W) {
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    rasterTriangle(layer, cam, a, b, c, base * shade((b - a).cross(c - a), light_W));
  }
}

/// Blends `over` onto `base` where it has pixels: alpha_front where it is in front of the base
/// layer's depth (+ tolerance), alpha_behind where it is hidden by it.
void composite(Layer& base, const Layer& over, float alpha_front, float alpha_behind, float tol_m) {
  const cv::Rect& r = over.drawn;
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x) {
      const float zo = over.depth(y, x);
      if (zo == kInf) continue;
      const float a = zo <= base.depth(y, x) + tol_m ? alpha_front : alpha_behind;
      base.colour(y, x) = base.colour(y, x) * (1 - a) + over.colour(y, x) * a;
    }
}

/// A 3-D segment drawn pixel by pixel, dimmed where the depth buffer says it is hidden.
void drawSegment3d(cv::Mat3f& img, const cv::Mat1f& depth, const Camera& cam, const Eigen::Vector3d& a,
                   const Eigen::Vector3d& b, const cv::Vec3f& colour, float tol_m, float hidden_alpha) {
  const Eigen::Vector3d pa = cam.project(a), pb = cam.project(b);
  if (pa.z() <= cam.near_m || pb.z() <= cam.near_m) return;
  const int steps = std::max(1, int(std::ceil((pb.head<2>() - pa.head<2>()).norm())));
  for (int s = 0; s <= steps; ++s) {
    const double t = double(s) / steps;
    const Eigen::Vector3d p = cam.project(a + t * (b - a));
    const int x = int(std::floor(p.x())), y = int(std::floor(p.y()));
    for (int dy = 0; dy <= 1; ++dy)
      for (int dx = 0; dx <= 1; ++dx) {
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= img.cols || yy >= img.rows) continue;
        const float alpha = p.z() <= depth(yy, xx) + tol_m ? 1.0f : hidden_alpha;
        img(yy, xx) = img(yy, xx) * (1 - alpha) + colour * alpha;
      }
  }
}

/// Circle of the cone's base: `segments` points.
std::vector<Eigen::Vector3d> coneRim(const Eigen::Vector3d& p, const Eigen::Vector3d& n, double mu, double L,
                                     int segments) {
  const Eigen::Vector3d u = anyPerpendicular(n), v = n.cross(u);
  std::vector<Eigen::Vector3d> rim;
  for (int i = 0; i < segments; ++i) {
    const double phi = 2 * kPi * i / segments;
    rim.push_back(p + L * n + L * mu * (std::cos(phi) * u + std::sin(phi) * v));
  }
  return rim;
}

/// What drawing needs: triangles whose indices are valid and vertices finite. (validateMesh
/// would also refuse flat meshes, which are fine to draw: a partial scan of a box face.)
void checkDrawable(const TriangleMesh& m, const std::string& what) {
  if (m.vertices.empty() || m.triangles.empty()) throw InputError(what + " is empty (expected triangles)");
  for (const auto& v : m.vertices)
    if (!v.allFinite()) throw InputError(what + " has a non-finite vertex");
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= int(m.vertices.size()))
        throw InputError(what + " has vertex index " + std::to_string(t[k]) + " out of range (" +
                         std::to_string(m.vertices.size()) + " vertices)");
}

void validateGrasps(const std::vector<RenderGrasp>& grasps, const std::string& where) {
  for (size_t i = 0; i < grasps.size(); ++i) {
    const RenderGrasp& g = grasps[i];
    const std::string name = where + ": grasp " + std::to_string(i);
    if (!(std::isfinite(g.friction) && g.friction > 0))
      throw InputError(name + ": friction must be finite and > 0, found " + std::to_string(g.friction));
    if (!std::isfinite(g.quality)) throw InputError(name + ": quality is not finite");
    for (size_t k = 0; k < g.contacts.size(); ++k) {
      const RenderContact& c = g.contacts[k];
      if (!c.p_W.allFinite() || !c.n_W.allFinite() || c.n_W.norm() < 1e-12)
        throw InputError(name + ": contact " + std::to_string(k) +
                         " needs a finite position and a finite non-zero normal");
    }
    if (!g.hand_W.vertices.empty() || !g.hand_W.triangles.empty()) checkDrawable(g.hand_W, name + ": hand mesh");
  }
}

std::vector<RenderGrasp> selected(const std::vector<RenderGrasp>& grasps, int max_grasps) {
  if (max_grasps <= 0 || int(grasps.size()) <= max_grasps) return grasps;
  return {grasps.begin(), grasps.begin() + max_grasps};
}

std::string qualityText(const RenderGrasp& g) {
  char buf[128];
  if (std::isfinite(g.quality_lower) && std::isfinite(g.quality_upper))
    std::snprintf(buf, sizeof buf, "Q=%.4g in [%.4g, %.4g]  mu=%.3g%s", g.quality, g.quality_lower, g.quality_upper,
                  g.friction, g.soft ? " soft" : "");
  else
    std::snprintf(buf, sizeof buf, "Q=%.4g  mu=%.3g%s", g.quality, g.friction, g.soft ? " soft" : "");
  return (g.label.empty() ? std::string() : g.label + "  ") + buf;
}

/// Text lines with a colour swatch each, on a translucent white box at the top-left.
void drawLegend(cv::Mat3b& img, const std::vector<std::pair<std::string, cv::Vec3f>>& lines, double scale) {
  if (lines.empty()) return;
  const int thick = scale > 0.8 ? 2 : 1;
  int w = 0, h = 0;
  for (const auto& [s, c] : lines) {
    int base = 0;
    const cv::Size sz = cv::getTextSize(s, kFont, scale, thick, &base);
    w = std::max(w, sz.width);
    h = std::max(h, sz.height + base);
  }
  const int row = h + 8, swatch = h, pad = 8;
  cv::Rect box(pad, pad, w + swatch + 3 * pad, int(lines.size()) * row + pad);
  box &= cv::Rect(0, 0, img.cols, img.rows);
  cv::Mat sub = img(box);
  cv::Mat white(sub.size(), sub.type(), cv::Scalar(255, 255, 255));
  cv::addWeighted(sub, 0.25, white, 0.75, 0, sub);
  for (size_t i = 0; i < lines.size(); ++i) {
    const int y = box.y + pad / 2 + int(i) * row;
    const auto& [s, c] = lines[i];
    if (c[0] >= 0) cv::rectangle(img, cv::Rect(box.x + pad, y + 3, swatch, swatch), toScalar(c), cv::FILLED);
    cv::putText(img, s, {box.x + 2 * pad + swatch, y + h}, kFont, scale, cv::Scalar(25, 25, 25), thick, cv::LINE_AA);
  }
}

/// Everything that is drawn on top of the object layer: hand, cones, contacts, legend.
struct Overlay {
  const Camera& cam;
  double cone_length_m;
  double hand_alpha;
  float tol_m;  // depth tolerance for "on the surface"
};

/// `scratch`: an empty layer of the picture's size, for the hands and the cones in turn (left
/// empty again).
void drawGrasps(Layer& base, Layer& scratch, const Overlay& o, const std::vector<RenderGrasp>& grasps,
                const Eigen::Vector3d& light_W) {
  // Hands: one layer for all, opaque among themselves, translucent over the object.
  bool any_hand = false;
  for (const auto& g : grasps)
    if (!g.hand_W.triangles.empty()) {
      rasterMesh(scratch, o.cam, g.hand_W, kHandColour, light_W);
      any_hand = true;
    }
  if (any_hand) composite(base, scratch, float(o.hand_alpha), float(o.hand_alpha) * 0.25f, o.tol_m);
  scratch.clear();

  // Friction cones: a translucent fill per grasp colour plus a wireframe (rim and generators).
  for (size_t i = 0; i < grasps.size(); ++i)
    for (const auto& c : grasps[i].contacts) {
      const TriangleMesh cone = frictionConeMesh(c.p_W, c.n_W.normalized(), grasps[i].friction, o.cone_length_m);
      rasterMesh(scratch, o.cam, cone, graspColour(i), light_W);
    }
  composite(base, scratch, 0.45f, 0.12f, o.tol_m);
  scratch.clear();
  const cv::Mat1f depth = base.depth.clone();  // object (+ scan) depth for visibility
  for (size_t i = 0; i < grasps.size(); ++i)
    for (const auto& c : grasps[i].contacts) {
      const Eigen::Vector3d n = c.n_W.normalized();
      const auto rim = coneRim(c.p_W, n, grasps[i].friction, o.cone_length_m, 24);
      const cv::Vec3f dark = graspColour(i) * 0.6f;
      for (size_t k = 0; k < rim.size(); ++k) {
        drawSegment3d(base.colour, depth, o.cam, rim[k], rim[(k + 1) % rim.size()], dark, o.tol_m, 0.2f);
        if (k % 6 == 0) drawSegment3d(base.colour, depth, o.cam, c.p_W, rim[k], dark, o.tol_m, 0.2f);
      }
    }
}

void drawContacts(cv::Mat3b& img, const cv::Mat1f& depth, const Overlay& o, const std::vector<RenderGrasp>& grasps) {
  const int r = std::max(4, img.cols / 160);
  for (size_t i = 0; i < grasps.size(); ++i)
    for (const auto& c : grasps[i].contacts) {
      const Eigen::Vector3d p = o.cam.project(c.p_W);
      if (p.z() <= o.cam.near_m) continue;
      const cv::Point q(int(std::lround(p.x())), int(std::lround(p.y())));
      if (q.x < -r || q.y < -r || q.x >= img.cols + r || q.y >= img.rows + r) continue;
      // Visible if no surface lies clearly in front of it at its pixel.
      bool visible = true;
      if (q.x >= 0 && q.y >= 0 && q.x < img.cols && q.y < img.rows) visible = p.z() <= depth(q.y, q.x) + o.tol_m;
      const cv::Scalar col = toScalar(graspColour(i));
      const int rr = visible ? r : r * 2 / 3;
      if (c.completed) {
        cv::circle(img, q, rr, col, 2, cv::LINE_AA);
      } else {
        cv::circle(img, q, rr, col, cv::FILLED, cv::LINE_AA);
        cv::circle(img, q, rr, cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
      }
    }
}

cv::Mat3b toBgr8(const Layer& layer, const cv::Vec3f& background) {
  cv::Mat3b out(layer.colour.rows, layer.colour.cols);
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x) {
      const cv::Vec3f c = layer.colour(y, x);
      out(y, x) =
          cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]), cv::saturate_cast<uchar>(c[2]));
    }
  (void)background;
  return out;
}

void fillBackground(Layer& layer, const cv::Vec3f& top, const cv::Vec3f& bottom) {
  for (int y = 0; y < layer.colour.rows; ++y) {
    const float t = float(y) / std::max(1, layer.colour.rows - 1);
    const cv::Vec3f c = top * (1 - t) + bottom * t;
    for (int x = 0; x < layer.colour.cols; ++x)
      if (layer.depth(y, x) == kInf) layer.colour(y, x) = c;
  }
}

double textScale(int W) { return std::clamp(W / 1700.0, 0.4, 1.6); }

void addFitPoints(std::vector<Eigen::Vector3d>& pts, const std::vector<RenderGrasp>& grasps, double L) {
  for (const auto& g : grasps) {
    for (const auto& c : g.contacts) {
      pts.push_back(c.p_W);
      for (const auto& q : coneRim(c.p_W, c.n_W.normalized(), g.friction, L, 8)) pts.push_back(q);
    }
    for (const auto& v : g.hand_W.vertices) pts.push_back(v);
  }
}

}  // namespace

void RenderOptions::validate() const {
  if (width_px < 64 || height_px < 64 || width_px > 8000 || height_px > 8000)
    throw InputError("render: picture size must be within 64x64..8000x8000 px, found " + std::to_string(width_px) +
                     "x" + std::to_string(height_px));
  if (!view_dir_W.allFinite() || view_dir_W.norm() < 1e-12)
    throw InputError("render: view_dir_W must be a finite non-zero vector");
  if (!up_W.allFinite() || up_W.norm() < 1e-12) throw InputError("render: up_W must be a finite non-zero vector");
  if (view_dir_W.normalized().cross(up_W.normalized()).norm() < 1e-6)
    throw InputError("render: view_dir_W must not be parallel to up_W");
  if (!(hand_alpha >= 0 && hand_alpha <= 1))
    throw InputError("render: hand_alpha must be within [0, 1], found " + std::to_string(hand_alpha));
  if (!std::isfinite(cone_length_m)) throw InputError("render: cone_length_m must be finite");
}

TriangleMesh frictionConeMesh(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, double friction, double length_m,
                              int segments) {
  if (!p_W.allFinite() || !n_W.allFinite() || n_W.norm() < 1e-12 || !(friction > 0) || !std::isfinite(friction) ||
      !(length_m > 0) || !std::isfinite(length_m) || segments < 3)
    throw InputError("frictionConeMesh: needs finite p, non-zero n, friction > 0, length > 0, segments >= 3");
  const Eigen::Vector3d n = n_W.normalized();
  TriangleMesh m;
  m.vertices.push_back(p_W);
  for (const auto& q : coneRim(p_W, n, friction, length_m, segments)) m.vertices.push_back(q);
  m.vertices.push_back(p_W + length_m * n);  // cap centre
  const int S = segments, cap = S + 1;
  // The rim runs counter-clockwise around +n: side faces (apex, r_{i+1}, r_i) and cap faces
  // (cap, r_i, r_{i+1}) then face outward.
  for (int i = 0; i < S; ++i) {
    const int a = 1 + i, b = 1 + (i + 1) % S;
    m.triangles.emplace_back(0, b, a);
    m.triangles.emplace_back(cap, a, b);
  }
  return m;
}

void renderGraspPng(const std::string& path, const TriangleMesh& object_W, const std::vector<RenderGrasp>& all_grasps,
                    const RenderOptions& options) {
  options.validate();
  checkDrawable(object_W, "render " + path + ": object mesh");
  validateGrasps(all_grasps, "render " + path);
  const std::vector<RenderGrasp> grasps = selected(all_grasps, options.max_grasps);
  const int W = options.width_px, H = options.height_px;

  Eigen::AlignedBox3d box;
  for (const auto& v : object_W.vertices) box.extend(v);
  const double diag = std::max(box.diagonal().norm(), 1e-6);
  const double L = options.cone_length_m > 0 ? options.cone_length_m : 0.12 * diag;

  // Camera looking along view_dir at the scene's centre, far enough for a ~35 degree view.
  Camera cam;
  const Eigen::Vector3d z = options.view_dir_W.normalized();
  const Eigen::Vector3d y = -(options.up_W - options.up_W.dot(z) * z).normalized();
  const Eigen::Vector3d x = y.cross(z);
  cam.R_CW.row(0) = x.transpose();
  cam.R_CW.row(1) = y.transpose();
  cam.R_CW.row(2) = z.transpose();
  std::vector<Eigen::Vector3d> fit(object_W.vertices.begin(), object_W.vertices.end());
  addFitPoints(fit, grasps, L);
  Eigen::AlignedBox3d all;
  for (const auto& p : fit) all.extend(p);
  const double radius = std::max(0.5 * all.diagonal().norm(), 1e-6);
  const Eigen::Vector3d eye = all.center() - z * (radius / std::sin(17.5 * kPi / 180));
  cam.t_CW = -cam.R_CW * eye;
  cam.near_m = 1e-3 * radius;
  const double ts = textScale(W);
  const int lines = int(grasps.size()) + (options.title.empty() ? 0 : 1);
  fitIntrinsics(cam, fit, W, H, int(lines * 34 * ts / 0.6) + 10);

  // Light from the camera, tilted towards up and to the left.
  const Eigen::Vector3d light = (-z + 0.45 * options.up_W.normalized() - 0.3 * x).normalized();
  Layer base(W, H);
  rasterMesh(base, cam, object_W, kObjectColour, light);
  fillBackground(base, {250, 246, 242}, {225, 215, 205});
  const Overlay o{cam, L, options.hand_alpha, float(0.02 * diag)};
  Layer scratch(W, H);
  drawGrasps(base, scratch, o, grasps, light);
  cv::Mat3b img = toBgr8(base, {});
  drawContacts(img, base.depth, o, grasps);

  std::vector<std::pair<std::string, cv::Vec3f>> text;
  if (!options.title.empty()) text.push_back({options.title, cv::Vec3f(-1, -1, -1)});
  for (size_t i = 0; i < grasps.size(); ++i) text.push_back({qualityText(grasps[i]), graspColour(i)});
  if (grasps.empty()) text.push_back({"no grasp", cv::Vec3f(-1, -1, -1)});
  drawLegend(img, text, ts);
  detail::writePngAtomic(path, img);
}

void renderScenePng(const std::string& path, const PointCloud& scan, const std::vector<TriangleMesh>& objects,
                    const std::vector<RenderGrasp>& best_per_object, const RenderOptions& options) {
  options.validate();
  for (size_t i = 0; i < objects.size(); ++i)
    checkDrawable(objects[i], "render " + path + ": object " + std::to_string(i));
  validateGrasps(best_per_object, "render " + path);
  if (!scan.rgb.empty() && scan.rgb.size() != scan.points.size())
    throw InputError("render " + path + ": scan has " + std::to_string(scan.rgb.size()) + " colours for " +
                     std::to_string(scan.points.size()) + " points");
  const int W = options.width_px, H = options.height_px;

  Camera cam;
  const Eigen::Matrix3d R_WC = scan.sensor_orientation.normalized().toRotationMatrix();
  cam.R_CW = R_WC.transpose();
  cam.t_CW = -cam.R_CW * scan.sensor_origin;
  cam.near_m = 1e-4;

  std::vector<Eigen::Vector3d> fit;
  std::vector<int> valid;
  Eigen::AlignedBox3d box;
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const Eigen::Vector3d p = scan.points[i].cast<double>();
    if (!p.allFinite() || cam.toCamera(p).z() <= cam.near_m) continue;
    valid.push_back(int(i));
    box.extend(p);
  }
  if (valid.empty()) throw InputError("render " + path + ": the scan has no finite point in front of the sensor");
  // Fit on a subsample of the points (the full cloud gives the same box up to a pixel).
  const size_t stride = std::max<size_t>(1, valid.size() / 20000);
  for (size_t k = 0; k < valid.size(); k += stride) fit.push_back(scan.points[valid[k]].cast<double>());
  const double diag = std::max(box.diagonal().norm(), 1e-6);
  double obj_diag = 0;
  for (const auto& m : objects) {
    Eigen::AlignedBox3d b;
    for (const auto& v : m.vertices) b.extend(v);
    obj_diag = std::max(obj_diag, b.diagonal().norm());
  }
  const double L = options.cone_length_m > 0 ? options.cone_length_m : 0.12 * (obj_diag > 0 ? obj_diag : diag);
  addFitPoints(fit, best_per_object, L);
  const double ts = textScale(W);
  const int lines = int(best_per_object.size()) + (options.title.empty() ? 0 : 1);
  fitIntrinsics(cam, fit, W, H, int(lines * 34 * ts / 0.6) + 10);

  // Points as small depth-tested squares; size from the organized grid if there is one.
  Layer base(W, H);
  int splat = 2;
  if (scan.organized()) {
    // The sensor's angular pixel pitch (median over horizontal neighbours) times our focal
    // length: the size of one scan pixel in the picture, so the surface shows without holes.
    std::vector<double> pitch;
    for (int v = 0; v < scan.height; v += std::max(1, scan.height / 60))
      for (int u = 0; u + 1 < scan.width; ++u) {
        const Eigen::Vector3d a = cam.toCamera(scan.points[std::size_t(v) * scan.width + u].cast<double>());
        const Eigen::Vector3d b = cam.toCamera(scan.points[std::size_t(v) * scan.width + u + 1].cast<double>());
        if (a.allFinite() && b.allFinite() && a.z() > cam.near_m && b.z() > cam.near_m)
          pitch.push_back(std::abs(a.x() / a.z() - b.x() / b.z()));
      }
    if (!pitch.empty()) {
      std::nth_element(pitch.begin(), pitch.begin() + pitch.size() / 2, pitch.end());
      splat = std::clamp(int(std::ceil(1.15 * cam.f * pitch[pitch.size() / 2])), 1, 12);
    }
  }
  float zmin = kInf, zmax = 0;
  for (int i : valid) {
    const float z = float(cam.toCamera(scan.points[i].cast<double>()).z());
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
  }
  for (int i : valid) {
    const Eigen::Vector3d p = cam.project(scan.points[i].cast<double>());
    cv::Vec3f c;
    if (!scan.rgb.empty()) {
      c = cv::Vec3f(scan.rgb[i][2], scan.rgb[i][1], scan.rgb[i][0]);
    } else {
      const float t = zmax > zmin ? (float(p.z()) - zmin) / (zmax - zmin) : 0.0f;
      c = cv::Vec3f(1, 1, 1) * (220 - 140 * t);
    }
    const int x0 = int(std::floor(p.x() - splat / 2.0)), y0 = int(std::floor(p.y() - splat / 2.0));
    for (int yy = std::max(0, y0); yy < std::min(H, y0 + splat); ++yy)
      for (int xx = std::max(0, x0); xx < std::min(W, x0 + splat); ++xx)
        if (float(p.z()) < base.depth(yy, xx)) {
          base.depth(yy, xx) = float(p.z());
          base.colour(yy, xx) = c;
        }
  }
  fillBackground(base, {60, 50, 45}, {30, 25, 20});

  const Eigen::Vector3d light = (-cam.viewDir_W() - 0.4 * Eigen::Vector3d(cam.R_CW.row(1).transpose())).normalized();
  // Objects: tinted translucent overlays, so the segmentation is visible over the points.
  const float tol = float(0.01 * diag);
  Layer obj(W, H);
  for (size_t i = 0; i < objects.size(); ++i) {
    obj.clear();
    rasterMesh(obj, cam, objects[i], graspColour(i) * 0.5f + kObjectColour * 0.5f, light);
    composite(base, obj, 0.45f, 0.15f, std::max(tol, 0.02f));
  }
  obj.clear();
  const Overlay o{cam, L, options.hand_alpha, tol};
  drawGrasps(base, obj, o, best_per_object, light);
  cv::Mat3b img = toBgr8(base, {});
  drawContacts(img, base.depth, o, best_per_object);

  // Object numbers at the top of each object's projected box.
  for (size_t i = 0; i < objects.size(); ++i) {
    double u = 0, vmin = INFINITY;
    int n = 0;
    for (const auto& v : objects[i].vertices) {
      const Eigen::Vector3d p = cam.project(v);
      if (p.z() <= cam.near_m) continue;
      u += p.x();
      vmin = std::min(vmin, p.y());
      ++n;
    }
    if (!n) continue;
    const cv::Point org(int(u / n), int(vmin) - 8);
    cv::putText(img, std::to_string(i), org, kFont, ts * 1.2, cv::Scalar(255, 255, 255), 3, cv::LINE_AA);
    cv::putText(img, std::to_string(i), org, kFont, ts * 1.2, toScalar(graspColour(i)), 2, cv::LINE_AA);
  }
  std::vector<std::pair<std::string, cv::Vec3f>> text;
  if (!options.title.empty()) text.push_back({options.title, cv::Vec3f(-1, -1, -1)});
  for (size_t i = 0; i < best_per_object.size(); ++i) text.push_back({qualityText(best_per_object[i]), graspColour(i)});
  drawLegend(img, text, ts);
  detail::writePngAtomic(path, img);
}

void writeScenePly(const std::string& path, const TriangleMesh& object, const std::vector<RenderGrasp>& grasps,
                   double cone_length_m) {
  checkDrawable(object, "scene PLY " + path + ": object mesh");
  validateGrasps(grasps, "scene PLY " + path);
  Eigen::AlignedBox3d box;
  for (const auto& v : object.vertices) box.extend(v);
  const double diag = std::max(box.diagonal().norm(), 1e-6);
  const double L = cone_length_m > 0 ? cone_length_m : 0.12 * diag;
  const double sphere_r = 0.015 * diag;

  // An octahedron subdivided twice and pushed onto the sphere: 128 triangles per contact.
  TriangleMesh unit;
  unit.vertices = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  unit.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int level = 0; level < 2; ++level) {
    TriangleMesh next;
    next.vertices = unit.vertices;
    std::map<std::pair<int, int>, int> midpoint;  // shared edges get one vertex: a closed mesh
    for (const auto& t : unit.triangles) {
      int mid[3];
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        const auto key = std::minmax(a, b);
        auto it = midpoint.find(key);
        if (it == midpoint.end()) {
          it = midpoint.emplace(key, int(next.vertices.size())).first;
          next.vertices.push_back((unit.vertices[a] + unit.vertices[b]).normalized());
        }
        mid[k] = it->second;
      }
      next.triangles.emplace_back(t[0], mid[0], mid[2]);
      next.triangles.emplace_back(mid[0], t[1], mid[1]);
      next.triangles.emplace_back(mid[2], mid[1], t[2]);
      next.triangles.emplace_back(mid[0], mid[1], mid[2]);
    }
    for (auto& v : next.vertices) v.normalize();
    unit = std::move(next);
  }

  std::vector<TriangleMesh> parts{object};
  std::vector<Eigen::Vector3f> rgb(object.vertices.size(), Eigen::Vector3f(0.75f, 0.75f, 0.72f));
  auto add = [&](TriangleMesh m, const Eigen::Vector3f& colour) {
    rgb.insert(rgb.end(), m.vertices.size(), colour);
    parts.push_back(std::move(m));
  };
  for (const auto& g : grasps) {
    if (!g.hand_W.triangles.empty()) add(g.hand_W, {0.27f, 0.51f, 0.75f});
    for (const auto& c : g.contacts) {
      TriangleMesh s = unit;
      for (auto& v : s.vertices) v = c.p_W + sphere_r * v;
      add(std::move(s), c.completed ? Eigen::Vector3f(1.0f, 0.55f, 0.05f) : Eigen::Vector3f(0.85f, 0.1f, 0.1f));
      add(frictionConeMesh(c.p_W, c.n_W, g.friction, L), {0.2f, 0.7f, 0.25f});
    }
  }
  writePly(path, mergeMeshes(parts), rgb);
}

}  // namespace raygrasp

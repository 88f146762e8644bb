// Mirror-symmetry completion (Bohg et al. 2011), checked against the depth image, the occupancy
// map and the table, and closed by alpha wrapping.
#include "raygrasp/reconstruction/completion.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <map>
#include <unordered_map>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/hull2d.hpp"
#include "raygrasp/geometry/occupancy.hpp"
#include "raygrasp/reconstruction/alpha_wrap.hpp"

// PCL's k-d tree compiled from its headers (as surface_fit.cpp: no precompiled instantiations).
#define PCL_NO_PRECOMPILE
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace raygrasp {

void CompletionOptions::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw InputError(std::string("completion options: ") + what);
  };
  need(max_angle_rad >= 0 && max_angle_rad < 1.6, "max_angle_rad in [0, pi/2)");
  need(angle_steps >= 1 && angle_steps <= 101, "angle_steps in [1, 101]");
  need(offset_step_m > 0 && max_offset_m >= 0 && max_offset_m / offset_step_m < 10000,
       "offset_step_m > 0, max_offset_m >= 0");
  need(visibility_tolerance_m >= 0, "visibility_tolerance_m must be >= 0");
  need(max_score_points >= 10, "max_score_points must be >= 10");
  need(compactness_weight >= 0, "compactness_weight must be >= 0");
  need(facing_weight >= 0 && std::isfinite(facing_weight), "facing_weight must be >= 0");
  need(max_violation >= 0 && max_violation <= 1, "max_violation in [0, 1]");
  need(revolution_max_rms >= 0 && revolution_max_rms <= 1, "revolution_max_rms in [0, 1]");
  need(turn_refinement_steps >= 0 && turn_refinement_steps <= 8, "turn_refinement_steps in [0, 8]");
  need(max_hole_edges >= 0, "max_hole_edges must be >= 0");
  need(table_tolerance_m >= 0 && std::isfinite(table_tolerance_m), "table_tolerance_m must be >= 0");
  need(max_below_table_fraction >= 0 && max_below_table_fraction <= 1, "max_below_table_fraction in [0, 1]");
  need(max_off_table_fraction >= 0 && max_off_table_fraction <= 1, "max_off_table_fraction in [0, 1]");
  need(max_behind_ratio >= 0 && std::isfinite(max_behind_ratio), "max_behind_ratio must be >= 0");
  need(alpha_resolutions > 0 && alpha_resolutions <= 1000, "alpha_resolutions in (0, 1000]");
  need(offset_resolutions > 0 && offset_resolutions <= 100, "offset_resolutions in (0, 100]");
  need(seen_resolutions >= 0 && seen_resolutions <= 100, "seen_resolutions in [0, 100]");
  need(base_band_resolutions >= 0 && base_band_resolutions <= 1000, "base_band_resolutions in [0, 1000]");
  need(input_cell_alphas >= 0 && input_cell_alphas <= 1, "input_cell_alphas in [0, 1]");
}

namespace {

struct Scorer {
  const CompletionEvidence& ev;
  const Plane& table;
  Eigen::Vector3d sensor;
  double tol;
  Eigen::Matrix3d R_SW;  // scan frame -> sensor frame rotation

  // 1 if a mirrored point contradicts what was observed: below the table, or in seen free space.
  int violates(const Eigen::Vector3d& q) const {
    if (table.signedDistance(q) < -tol) return 1;
    return inFreeSpace(q);
  }
  // 1 if the point lies in space the sensor saw through.
  int inFreeSpace(const Eigen::Vector3d& q) const { return inFreeSpace(q, tol); }
  // With window_px > 0 the point is in free space only when every pixel within window_px of its
  // projection saw a surface more than tol_m behind it. Accepting or rejecting a hypothesis uses
  // a 3 x 3 window: single pixels that see past the object (dropouts to the background, mixed
  // pixels at edges, a mesh with missing faces) would reject its true mirror image, and rounding
  // the projection of a point seen at a grazing angle lands on the background beside it.
  // Comparing planes a fraction of a step apart (the refinement) needs the single pixel.
  int inFreeSpace(const Eigen::Vector3d& q, double tol_m, int window_px = 0) const {
    // With the depth image at hand it decides (it is the exact free space of this view); the
    // occupancy map's cells are coarser and mark the surface's own neighbourhood free.
    if (ev.has_camera && ev.scan) {
      const Eigen::Vector3d q_S = R_SW * (q - sensor);
      double u, v;
      if (!ev.camera.project(q_S, &u, &v)) return 0;
      const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
      const int w = ev.scan->width, h = ev.scan->height;
      const double range = q_S.norm();
      const int k = window_px;
      if (iu - k < 0 || iv - k < 0 || iu + k >= w || iv + k >= h) return 0;
      for (int dv = -k; dv <= k; ++dv)
        for (int du = -k; du <= k; ++du) {
          const Eigen::Vector3f& seen = ev.scan->points[static_cast<std::size_t>(iv + dv) * w + iu + du];
          if (!seen.allFinite() || range >= (seen.cast<double>() - sensor).norm() - tol_m) return 0;
        }
      return 1;
    }
    if (ev.occupancy && ev.occupancy->query(q) == Occupancy::Free) return 1;
    return 0;
  }
  // 1 if the point lies in space the sensor saw through, judged by the rays around it: the sensor
  // samples the rays through its pixels' centres and sees nothing between them, so a point whose
  // projection falls between rays is in seen free space only when each of the four rays around it
  // saw a surface more than tol_m behind it. Rounding to the nearest pixel instead reads the
  // background for a point a fraction of a pixel outside a silhouette, and on a surface seen at a
  // grazing angle the depth of a ray up to half a pixel away, whose difference from the point's
  // own is that offset's footprint times the surface's slope to the ray.
  int inFreeSpaceBetweenRays(const Eigen::Vector3d& q, double tol_m) const {
    if (!(ev.has_camera && ev.scan)) return inFreeSpace(q, tol_m);
    const Eigen::Vector3d q_S = R_SW * (q - sensor);
    double u, v;
    if (!ev.camera.project(q_S, &u, &v)) return 0;
    const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
    const int w = ev.scan->width, h = ev.scan->height;
    if (u0 < 0 || v0 < 0 || u0 + 1 >= w || v0 + 1 >= h) return 0;
    const double range = q_S.norm();
    for (int dv = 0; dv <= 1; ++dv)
      for (int du = 0; du <= 1; ++du) {
        const Eigen::Vector3f& seen = ev.scan->points[static_cast<std::size_t>(v0 + dv) * w + u0 + du];
        if (!seen.allFinite() || range >= (seen.cast<double>() - sensor).norm() - tol_m) return 0;
      }
    return 1;
  }
};

// Scan frame -> sensor frame rotation of the evidence's scan (identity without one).
Eigen::Matrix3d rotation_SW(const CompletionEvidence& ev) {
  return ev.scan ? Eigen::Matrix3d(ev.scan->sensor_orientation.normalized().toRotationMatrix().transpose())
                 : Eigen::Matrix3d(Eigen::Matrix3d::Identity());
}

Eigen::Vector3d mirror(const Eigen::Vector3d& p, const Eigen::Vector3d& x0, const Eigen::Vector3d& m) {
  return p - 2.0 * (p - x0).dot(m) * m;
}

// How many of `sample`'s mirror images in the plane (x0, m) lie in seen free space
// (Scorer::inFreeSpace at tol_m and window_px).
int mirroredInFreeSpace(const Scorer& scorer, const std::vector<Eigen::Vector3d>& sample, const Eigen::Vector3d& x0,
                        const Eigen::Vector3d& m, double tol_m, int window_px = 0) {
  int n = 0;
  for (const auto& p : sample) n += scorer.inFreeSpace(mirror(p, x0, m), tol_m, window_px);
  return n;
}

// Boundary loops of a mesh: directed edges (a -> b, as wound in their triangle) whose reverse
// is not in the mesh and that are used once, chained head to tail.
std::vector<std::vector<int>> boundaryLoops(const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> count;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      ++count[{std::min(a, b), std::max(a, b)}];
    }
  std::unordered_map<int, std::vector<int>> next;  // a -> b for boundary edges a -> b
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (count[{std::min(a, b), std::max(a, b)}] == 1) next[a].push_back(b);
    }
  std::vector<std::vector<int>> loops;
  std::unordered_map<int, std::size_t> used;  // edges consumed per start vertex
  for (auto& [start, outs] : next) {
    while (used[start] < outs.size()) {
      std::vector<int> loop{start};
      int cur = start;
      bool closed = false;
      for (std::size_t guard = 0; guard < m.triangles.size() * 3 + 3; ++guard) {
        auto it = next.find(cur);
        if (it == next.end() || used[cur] >= it->second.size()) break;
        const int nxt = it->second[used[cur]++];
        if (nxt == start) {
          closed = true;
          break;
        }
        loop.push_back(nxt);
        cur = nxt;
      }
      if (closed && loop.size() >= 3) loops.push_back(std::move(loop));
    }
  }
  return loops;
}

// Joins the partial surface to its mirror image along the outer boundary (the silhouette) with a
// strip of triangles and fills the small holes of both copies, so that rays entering the model
// leave it again. The partial mesh is vertices [0, nv), its mirror [nv, 2 nv) in `mesh`.
// A seam quad or hole fill is a guess about unseen surface: it is dropped when a point inside it
// contradicts the observation (it would have been seen in front of the observed surface, e.g. a
// "lid" strip across a cup's opening through which the sensor saw the inner wall, or a fill across
// a handle's see-through gap).
template <typename Contradicts>
void closeSeams(const TriangleMesh& partial, int nv, int max_hole_edges, const Contradicts& contradicts,
                TriangleMesh* mesh) {
  // Interior sample points of a triangle (barycentric), none on its edges: the edges of a seam
  // quad are the seen boundary itself.
  static const double kBary[4][3] = {{1 / 3.0, 1 / 3.0, 1 / 3.0}, {0.6, 0.2, 0.2}, {0.2, 0.6, 0.2}, {0.2, 0.2, 0.6}};
  auto triangleContradicts = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
    for (const auto& w : kBary)
      if (contradicts(w[0] * a + w[1] * b + w[2] * c)) return true;
    return false;
  };
  std::vector<std::vector<int>> loops = boundaryLoops(partial);
  if (loops.empty()) return;
  auto length = [&](const std::vector<int>& l) {
    double len = 0;
    for (std::size_t i = 0; i < l.size(); ++i)
      len += (partial.vertices[l[i]] - partial.vertices[l[(i + 1) % l.size()]]).norm();
    return len;
  };
  std::size_t outer = 0;
  double best = -1;
  for (std::size_t i = 0; i < loops.size(); ++i) {
    const double len = length(loops[i]);
    if (len > best) {
      best = len;
      outer = i;
    }
  }
  for (std::size_t li = 0; li < loops.size(); ++li) {
    const std::vector<int>& l = loops[li];
    if (li == outer) {
      // Boundary edge a -> b of the partial surface; in the mirror it runs b' -> a'.
      for (std::size_t i = 0; i < l.size(); ++i) {
        const int a = l[i], b = l[(i + 1) % l.size()];
        const auto& V = mesh->vertices;
        if (triangleContradicts(V[b], V[a], V[a + nv]) || triangleContradicts(V[b], V[a + nv], V[b + nv])) continue;
        mesh->triangles.emplace_back(b, a, a + nv);
        mesh->triangles.emplace_back(b, a + nv, b + nv);
      }
    } else if (static_cast<int>(l.size()) <= max_hole_edges) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int v : l) c += partial.vertices[v];
      c /= static_cast<double>(l.size());
      const int ci = static_cast<int>(mesh->vertices.size());
      mesh->vertices.push_back(c);
      mesh->vertices.push_back(mesh->vertices[0] * 0.0);  // placeholder, set below
      // Mirror of the centre: the mirror copy's vertices are an isometric image, so take the
      // centroid of the mirrored loop.
      Eigen::Vector3d cm = Eigen::Vector3d::Zero();
      for (int v : l) cm += mesh->vertices[v + nv];
      mesh->vertices[ci + 1] = cm / static_cast<double>(l.size());
      // The fill is kept whole or not at all: part of a fan would leave a ragged hole.
      bool seen_through = false;
      for (std::size_t i = 0; i < l.size() && !seen_through; ++i)
        seen_through = triangleContradicts(partial.vertices[l[(i + 1) % l.size()]], partial.vertices[l[i]], c);
      if (seen_through) {
        mesh->vertices.resize(ci);
        continue;
      }
      for (std::size_t i = 0; i < l.size(); ++i) {
        const int a = l[i], b = l[(i + 1) % l.size()];
        mesh->triangles.emplace_back(b, a, ci);                // fills the partial copy's hole
        mesh->triangles.emplace_back(a + nv, b + nv, ci + 1);  // and the mirror's (reversed)
      }
    }
  }
}

}  // namespace

namespace {

// What every hypothesis of one object is checked against.
struct HypothesisContext {
  const std::vector<Eigen::Vector3d>& seen;
  const Plane& table;
  const CompletionOptions& opt;
  Scorer scorer;
  Eigen::Vector3d centroid, up, view;  // view: horizontal, away from the sensor
  double seen_lo = 0, seen_hi = 0;     // seen extent along view, relative to the centroid
  // The table polygon in plane coordinates (e1, e2), counter-clockwise.
  Eigen::Vector3d e1, e2;
  std::vector<Eigen::Vector2d> polygon;
  bool valid = false;  // a horizontal viewing direction exists

  HypothesisContext(const std::vector<Eigen::Vector3d>& seen_points, const Plane& t, const Eigen::Vector3d& sensor,
                    const CompletionEvidence& ev, const CompletionOptions& o)
      : seen(seen_points), table(t), opt(o), scorer{ev, t, sensor, o.visibility_tolerance_m, rotation_SW(ev)} {
    centroid.setZero();
    for (const auto& p : seen) centroid += p;
    if (!seen.empty()) centroid /= static_cast<double>(seen.size());
    up = t.normal.normalized();
    view = centroid - sensor;
    view -= view.dot(up) * up;
    valid = view.norm() > 1e-6 && !seen.empty();
    if (!valid) return;
    view.normalize();
    seen_lo = std::numeric_limits<double>::infinity();
    seen_hi = -seen_lo;
    for (const auto& p : seen) {
      const double s = (p - centroid).dot(view);
      seen_lo = std::min(seen_lo, s);
      seen_hi = std::max(seen_hi, s);
    }
    e1 = view;
    e2 = up.cross(e1);
    for (const auto& q : ev.table_polygon) polygon.emplace_back((q - centroid).dot(e1), (q - centroid).dot(e2));
  }

  // Outside the convex polygon by more than the tolerance (an empty polygon bounds nothing).
  bool offTable(const Eigen::Vector3d& q) const {
    if (polygon.size() < 3) return false;
    const Eigen::Vector2d p((q - centroid).dot(e1), (q - centroid).dot(e2));
    // Orientation-independent: signed area sign of the polygon.
    double area = 0;
    for (std::size_t i = 0; i < polygon.size(); ++i) {
      const Eigen::Vector2d &a = polygon[i], &b = polygon[(i + 1) % polygon.size()];
      area += a.x() * b.y() - a.y() * b.x();
    }
    const double sign = area >= 0 ? 1.0 : -1.0;
    for (std::size_t i = 0; i < polygon.size(); ++i) {
      const Eigen::Vector2d &a = polygon[i], &b = polygon[(i + 1) % polygon.size()];
      const Eigen::Vector2d edge = b - a;
      const double len = edge.norm();
      if (!(len > 0)) continue;
      // Distance of p to the left of a -> b (inside for a counter-clockwise polygon).
      const double left = sign * (edge.x() * (p.y() - a.y()) - edge.y() * (p.x() - a.x())) / len;
      if (left < -opt.table_tolerance_m) return true;
    }
    return false;
  }

  HypothesisCheck check(const std::vector<Eigen::Vector3d>& sample, const Eigen::Vector3d& x0,
                        const Eigen::Vector3d& m) const {
    HypothesisCheck c;
    int below = 0, off = 0, free_space = 0;
    double far = -std::numeric_limits<double>::infinity();
    for (const auto& p : sample) {
      const Eigen::Vector3d q = mirror(p, x0, m);
      below += table.signedDistance(q) < -opt.table_tolerance_m;
      off += offTable(q);
      free_space += scorer.inFreeSpace(q, opt.visibility_tolerance_m, 1);
      far = std::max(far, (q - centroid).dot(view));
    }
    const double n = std::max<double>(1.0, static_cast<double>(sample.size()));
    c.below_table_fraction = below / n;
    c.off_table_fraction = off / n;
    c.free_space_fraction = free_space / n;
    c.behind_m = std::max(0.0, far - seen_hi);
    c.max_behind_m = opt.max_behind_ratio * (seen_hi - seen_lo) + opt.table_tolerance_m;
    auto pct = [](double f) { return std::to_string(static_cast<int>(std::lround(100 * f))) + "%"; };
    auto mm = [](double m_) { return std::to_string(static_cast<int>(std::lround(1000 * m_))) + " mm"; };
    if (c.below_table_fraction > opt.max_below_table_fraction)
      c.reason = pct(c.below_table_fraction) + " of the mirrored points lie below the table";
    else if (c.off_table_fraction > opt.max_off_table_fraction)
      c.reason = pct(c.off_table_fraction) + " of the mirrored points lie outside the table's extent";
    else if (c.behind_m > c.max_behind_m)
      c.reason = "the mirrored surface reaches " + mm(c.behind_m) +
                 " behind the seen surface (plausible: " + mm(c.max_behind_m) + ", the seen depth)";
    else if (c.free_space_fraction > opt.max_violation)
      c.reason = pct(c.free_space_fraction) + " of the mirrored points would have been seen";
    c.accepted = c.reason.empty();
    return c;
  }
};

double medianEdge(const TriangleMesh& m) {
  std::vector<double> e;
  e.reserve(m.triangles.size() * 3);
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) e.push_back((m.vertices[t[k]] - m.vertices[t[(k + 1) % 3]]).norm());
  if (e.empty()) return 0.0;
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2];
}

// The wrap's input: seen triangles, their mirror images, and the object's base: the triangles of
// its lowest band repeated down to the table (the foot the segmentation cut off) and a fan over
// the convex footprint at table height.
TriangleMesh wrapInput(const TriangleMesh& stitched_pair, const Plane& table, double band_m) {
  TriangleMesh in = stitched_pair;
  const Eigen::Vector3d up = table.normal.normalized();
  double h_min = std::numeric_limits<double>::infinity();
  for (const auto& v : in.vertices) h_min = std::min(h_min, table.signedDistance(v));
  if (!std::isfinite(h_min) || band_m <= 0) return in;
  const double top = h_min + band_m;
  std::vector<Eigen::Vector3i> band;
  for (const auto& t : stitched_pair.triangles)
    if (table.signedDistance(in.vertices[t[0]]) <= top && table.signedDistance(in.vertices[t[1]]) <= top &&
        table.signedDistance(in.vertices[t[2]]) <= top)
      band.push_back(t);
  const double drop = std::max(0.0, h_min);
  const double step = 0.5 * band_m;
  for (int k = 1; drop > 0; ++k) {
    const double shift = std::min(k * step, drop);
    std::vector<int> copy(stitched_pair.vertices.size(), -1);
    for (const auto& t : band) {
      Eigen::Vector3i nt;
      for (int j = 0; j < 3; ++j) {
        int& c = copy[t[j]];
        if (c < 0) {
          c = static_cast<int>(in.vertices.size());
          in.vertices.push_back(stitched_pair.vertices[t[j]] - shift * up);
        }
        nt[j] = c;
      }
      in.triangles.push_back(nt);
    }
    if (shift >= drop) break;
  }
  // Footprint: the band's vertices projected onto the table, their convex hull as a fan.
  Eigen::Vector3d e1 = up.unitOrthogonal(), e2 = up.cross(e1);
  std::vector<Eigen::Vector3d> foot3;
  std::vector<Eigen::Vector2d> foot;
  for (const auto& v : stitched_pair.vertices) {
    const double h = table.signedDistance(v);
    if (h > top) continue;
    const Eigen::Vector3d p = v - h * up;
    foot3.push_back(p);
    foot.emplace_back(p.dot(e1), p.dot(e2));
  }
  const std::vector<int> hull = convexHull2d(foot);
  if (hull.size() >= 3) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int i : hull) c += foot3[i];
    c /= static_cast<double>(hull.size());
    const int ci = static_cast<int>(in.vertices.size());
    in.vertices.push_back(c);
    for (int i : hull) in.vertices.push_back(foot3[i]);
    const int n = static_cast<int>(hull.size());
    for (int i = 0; i < n; ++i) in.triangles.emplace_back(ci, ci + 1 + (i + 1) % n, ci + 1 + i);  // facing down
  }
  return in;
}

// Vertex clustering (Rossignac and Borrel 1993) on a grid of `cell_m`: the vertices of a cell
// merge into their mean, triangles that lose a corner or repeat one go. The alpha wrap samples
// its input at about alpha; a denser input only slows its oracle's queries down.
TriangleMesh clusterVertices(const TriangleMesh& in, double cell_m) {
  TriangleMesh out;
  if (!(cell_m > 0)) return in;
  std::unordered_map<std::uint64_t, int> cell_index;
  std::vector<int> vertex_cell(in.vertices.size());
  std::vector<int> count;
  for (std::size_t i = 0; i < in.vertices.size(); ++i) {
    const Eigen::Vector3d& v = in.vertices[i];
    const auto key = [&](double x) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(x / cell_m)) & 0x1FFFFF);
    };
    const std::uint64_t k = key(v.x()) | (key(v.y()) << 21) | (key(v.z()) << 42);
    auto [it, fresh] = cell_index.emplace(k, static_cast<int>(out.vertices.size()));
    if (fresh) {
      out.vertices.push_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    vertex_cell[i] = it->second;
    out.vertices[it->second] += v;
    ++count[it->second];
  }
  for (std::size_t c = 0; c < out.vertices.size(); ++c) out.vertices[c] /= static_cast<double>(count[c]);
  std::unordered_map<std::uint64_t, char> seen_tri;
  for (const auto& t : in.triangles) {
    Eigen::Vector3i n(vertex_cell[t[0]], vertex_cell[t[1]], vertex_cell[t[2]]);
    if (n[0] == n[1] || n[1] == n[2] || n[0] == n[2]) continue;
    Eigen::Vector3i s = n;
    std::sort(s.data(), s.data() + 3);
    const std::uint64_t k = (static_cast<std::uint64_t>(s[0]) << 42) ^ (static_cast<std::uint64_t>(s[1]) << 21) ^
                            static_cast<std::uint64_t>(s[2]);
    if (!seen_tri.emplace(k, 1).second) continue;
    out.triangles.push_back(n);
  }
  return out;
}

}  // namespace

HypothesisCheck checkSymmetryHypothesis(const std::vector<Eigen::Vector3d>& seen, const Eigen::Vector3d& plane_point,
                                        const Eigen::Vector3d& plane_normal, const Plane& table,
                                        const Eigen::Vector3d& sensor_origin, const CompletionEvidence& evidence,
                                        const CompletionOptions& options) {
  options.validate();
  if (!(plane_normal.norm() > 1e-12)) throw InputError("symmetry hypothesis: zero plane normal");
  const HypothesisContext ctx(seen, table, sensor_origin, evidence, options);
  if (!ctx.valid) {
    HypothesisCheck c;
    c.reason = "no seen points, or a view from straight above";
    return c;
  }
  return ctx.check(seen, plane_point, plane_normal.normalized());
}

std::vector<Eigen::Vector3d> supportPolygon(const PointCloud& cloud, const std::vector<int>& indices,
                                            const Plane& table, int stride) {
  const Eigen::Vector3d up = table.normal.normalized();
  const Eigen::Vector3d e1 = up.unitOrthogonal(), e2 = up.cross(e1);
  std::vector<Eigen::Vector3d> p3;
  std::vector<Eigen::Vector2d> p2;
  const std::size_t step = static_cast<std::size_t>(std::max(1, stride));
  for (std::size_t i = 0; i < indices.size(); i += step) {
    const int k = indices[i];
    if (k < 0 || static_cast<std::size_t>(k) >= cloud.points.size() || !cloud.points[k].allFinite()) continue;
    const Eigen::Vector3d v = cloud.points[k].cast<double>();
    const Eigen::Vector3d q = v - table.signedDistance(v) * up;
    p3.push_back(q);
    p2.emplace_back(q.dot(e1), q.dot(e2));
  }
  std::vector<Eigen::Vector3d> out;
  for (int i : convexHull2d(p2)) out.push_back(p3[i]);
  if (out.size() < 3) out.clear();
  return out;
}

namespace {
// The angle about the table's normal, from the horizontal viewing direction, of the normal of a
// vertical plane across an axis of the seen points' footprint on the table (turned to face away
// from the sensor). The axes are the sides of the footprint's minimum-area bounding rectangle
// (Freeman and Shapira 1975: one side lies along an edge of the convex hull), which a box's seen
// top and sides share whatever else is seen of it; none when that rectangle is not at least 1.5
// times longer than wide (a round footprint's axes are noise).
std::optional<double> footprintAxisAngle(const std::vector<Eigen::Vector3d>& pts, const HypothesisContext& ctx) {
  std::vector<Eigen::Vector2d> q;
  q.reserve(pts.size());
  for (const auto& p : pts) q.emplace_back((p - ctx.centroid).dot(ctx.e1), (p - ctx.centroid).dot(ctx.e2));
  const std::vector<int> hull = convexHull2d(q);
  if (hull.size() < 3) return std::nullopt;
  double best_area = std::numeric_limits<double>::infinity(), best_ratio = 1.0;
  Eigen::Vector2d best_dir = Eigen::Vector2d::UnitX();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d edge = q[hull[(i + 1) % hull.size()]] - q[hull[i]];
    if (!(edge.norm() > 1e-9)) continue;
    const Eigen::Vector2d u = edge.normalized(), v(-u.y(), u.x());
    double u0 = std::numeric_limits<double>::infinity(), u1 = -u0, v0 = u0, v1 = -u0;
    for (int j : hull) {
      u0 = std::min(u0, q[j].dot(u));
      u1 = std::max(u1, q[j].dot(u));
      v0 = std::min(v0, q[j].dot(v));
      v1 = std::max(v1, q[j].dot(v));
    }
    const double area = (u1 - u0) * (v1 - v0);
    if (area < best_area) {
      best_area = area;
      best_dir = u;
      best_ratio = std::max(u1 - u0, v1 - v0) / std::max(1e-12, std::min(u1 - u0, v1 - v0));
    }
  }
  if (!(best_ratio >= 1.5)) return std::nullopt;
  // Of the two sides, the plane across the one facing the sensor more (at most 45 deg off the
  // viewing direction): it mirrors the seen front onto the unseen back; the other one mirrors the
  // seen surface sideways onto itself and closes nothing behind it.
  double out = 0.0;
  for (Eigen::Vector2d n : {best_dir, Eigen::Vector2d(-best_dir.y(), best_dir.x())}) {
    if (n.x() < 0) n = -n;
    if (n.x() >= std::abs(n.y())) out = std::atan2(n.y(), n.x());
  }
  return out;
}
}  // namespace

namespace {
std::vector<Eigen::Vector3d> areaWeightedNormals(const TriangleMesh& mesh);

// Samples of the hidden continuation past each border vertex of the seen surface,
// kContourSamples of them after the vertex (the last repeated where the continuation stops
// early); empty for a vertex without one (inside the seen surface, or where it meets the
// silhouette at a crease). `edge_uses`: how many of `partial`'s triangles use each edge.
//
// At a smooth occluding contour the surface normal is perpendicular to the viewing ray and the
// hidden surface continues past the contour, turning away from the sensor with the curvature the
// seen surface has there (Koenderink 1984, "What does the occluding contour tell us about solid
// shape?"); a wall straight down from the contour lies inside it wherever the contour's normal
// points upward (a lying cylinder of radius r seen at elevation e: r (1 - sin e) inside at
// mid-height). A border vertex is such a contour when the seen cross-section through it (the
// seen vertices within kContourSpan_res resolutions of it, in the slab one resolution thick
// across the border's direction) is a circle that
//  - turns measurably: the fitted arc spans at least kMinTurn_rad (a flat face meeting the
//    silhouette, a box's top edge, has no curvature to continue with);
//  - fits: RMS residual at most half a resolution;
//  - is convex towards the sensor;
//  - is tangent to the ray through the vertex within the footprint of a pixel's diagonal at the
//    vertex's range (range / fx * sqrt 2; one resolution without a camera): the last seen
//    sample lies within a pixel of the contour. At a crease where the ray meets the surface at
//    an angle a, it passes the circle's far side by rho (1 - cos a): more than a pixel unless
//    the circle is small (a rounded edge of a few millimetres is not told from a crease), and
//  - the rays two pixels past the vertex saw farther (the surface's own contour: an
//    occluding nearer surface ends the seen surface as well, and this one goes on under it).
// The continuation follows that circle from the vertex until its normal is horizontal (where a
// vertical wall would touch it: the wall then goes down from there), only where the contour's
// normal points upward and the continuation descends (under a contour facing down the wall is
// outside the true surface already). It stops before a sample in seen free space (the rays that
// passed the silhouette bound the hidden surface: Scorer::inFreeSpaceBetweenRays at two
// resolutions) or below `lowest`.
constexpr int kContourSamples = 8;
constexpr double kContourSpan_res = 12.0;
constexpr double kMinTurn_rad = 0.3;
std::vector<std::vector<Eigen::Vector3d>> contourContinuations(const TriangleMesh& partial,
                                                               const std::map<std::pair<int, int>, int>& edge_uses,
                                                               const HypothesisContext& ctx, double lowest, double r) {
  const int nv = static_cast<int>(partial.vertices.size());
  const auto& V = partial.vertices;
  std::vector<std::vector<Eigen::Vector3d>> arcs(nv);
  if (!(r > 0)) return arcs;
  std::vector<Eigen::Vector3d> tangent(nv, Eigen::Vector3d::Zero());
  std::vector<char> border(nv, 0);
  for (const auto& t : partial.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (edge_uses.at(std::minmax(a, b)) != 1) continue;
      tangent[a] += V[b] - V[a];
      tangent[b] += V[b] - V[a];
      border[a] = border[b] = 1;
    }
  // The seen vertices, for the cross-sections' neighbourhoods.
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  std::vector<int> index;  // cloud point -> partial vertex
  for (int j = 0; j < nv; ++j) {
    if (!V[j].allFinite()) continue;
    const Eigen::Vector3f p = V[j].cast<float>();
    cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    index.push_back(j);
  }
  if (cloud->empty()) return arcs;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  const std::vector<Eigen::Vector3d> normals = areaWeightedNormals(partial);
  const Eigen::Vector3d& sensor = ctx.scorer.sensor;
  const Eigen::Vector3d& up = ctx.up;
  const double span = kContourSpan_res * r;
  std::vector<int> near;
  std::vector<float> near_d2;
  for (int i = 0; i < nv; ++i) {
    const Eigen::Vector3d& v = V[i];
    if (!border[i] || !(tangent[i].norm() > 1e-12) || !v.allFinite()) continue;
    const Eigen::Vector3d t = tangent[i].normalized();
    Eigen::Vector3d u1 = up - up.dot(t) * t;
    if (!(u1.norm() > 1e-6)) continue;  // a vertical border: its wall is its own line
    u1.normalize();
    const Eigen::Vector3d u2 = t.cross(u1);
    // The cross-section: Kasa's algebraic circle fit, x^2 + y^2 + D x + E y + F = 0.
    // Candidates from the tree (its float radius widened by a rounding margin), taken in vertex
    // order and judged in double precision.
    const Eigen::Vector3f vf = v.cast<float>();
    tree.radiusSearch(pcl::PointXYZ(vf.x(), vf.y(), vf.z()), static_cast<float>(span * (1.0 + 1e-5) + 1e-6), near,
                      near_d2);
    for (int& k : near) k = index[static_cast<std::size_t>(k)];
    std::sort(near.begin(), near.end());
    std::vector<Eigen::Vector2d> q;
    Eigen::Vector3d n_mesh = Eigen::Vector3d::Zero();
    for (const int j : near) {
      const Eigen::Vector3d w = V[j] - v;
      if (std::abs(w.dot(t)) > r || w.squaredNorm() > span * span) continue;
      q.emplace_back(w.dot(u1), w.dot(u2));
      n_mesh += normals[j];
    }
    if (q.size() < 6) continue;
    if (n_mesh.dot(sensor - v) < 0) n_mesh = -n_mesh;
    Eigen::MatrixXd A(q.size(), 3);
    Eigen::VectorXd rhs(q.size());
    for (std::size_t k = 0; k < q.size(); ++k) {
      A.row(k) << q[k].x(), q[k].y(), 1.0;
      rhs(k) = -q[k].squaredNorm();
    }
    const Eigen::Vector3d f = A.colPivHouseholderQr().solve(rhs);
    if (!f.allFinite()) continue;
    const Eigen::Vector2d c(-0.5 * f(0), -0.5 * f(1));
    const double rho2 = c.squaredNorm() - f(2);
    if (!(rho2 > 0) || !(c.norm() > 1e-9)) continue;
    const double rho = std::sqrt(rho2);
    double sq = 0, turn = 0;
    for (const auto& p : q) {
      const double e = (p - c).norm() - rho;
      sq += e * e;
      turn = std::max(turn, std::acos(std::clamp((p - c).normalized().dot(-c.normalized()), -1.0, 1.0)));
    }
    if (!(std::sqrt(sq / static_cast<double>(q.size())) <= 0.5 * r) || turn < kMinTurn_rad) continue;
    // The circle's outward normal at the vertex, convex towards the sensor.
    const Eigen::Vector2d n2 = -c.normalized();
    const Eigen::Vector3d n = n2.x() * u1 + n2.y() * u2;
    if (n.dot(n_mesh) <= 0) continue;
    // Tangency of the ray through the vertex, within the cross-section's plane.
    Eigen::Vector3d d = v - sensor;
    const double range = d.norm();
    d -= d.dot(t) * t;
    if (!(d.norm() > 1e-9)) continue;
    const Eigen::Vector2d d2 = Eigen::Vector2d(d.dot(u1), d.dot(u2)).normalized();
    const double h = std::abs(c.x() * d2.y() - c.y() * d2.x());  // circle centre to the ray
    const double footprint =
        ctx.scorer.ev.has_camera && ctx.scorer.ev.camera.fx > 0 ? std::sqrt(2.0) * range / ctx.scorer.ev.camera.fx : r;
    if (rho - h > footprint) continue;
    // Across the border away from the seen surface: the circle's tangent at the vertex.
    Eigen::Vector2d b2(-n2.y(), n2.x());
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& p : q) mean += p;
    if (b2.dot(mean) > 0) b2 = -b2;
    const Eigen::Vector3d b = b2.x() * u1 + b2.y() * u2;
    if (!(n.dot(up) > 0) || !(b.dot(up) < 0)) continue;
    // The surface's own contour: the rays two pixels past it, beside the vertex, saw farther
    // (an occluding nearer surface ends the seen surface as well, and this one goes on under it).
    const Eigen::Vector3d ray = (v - sensor).normalized();
    Eigen::Vector3d into = mean.x() * u1 + mean.y() * u2;
    into -= into.dot(ray) * ray;
    if (!(into.norm() > 1e-9) || !ctx.scorer.inFreeSpace(v - 2.0 * footprint * into.normalized(), r)) continue;
    const double end = std::atan2(n.dot(up), -b.dot(up));  // the normal horizontal
    for (int k = 1; k <= kContourSamples; ++k) {
      const double phi = end * k / kContourSamples;
      const Eigen::Vector3d p = v + rho * std::sin(phi) * b - rho * (1.0 - std::cos(phi)) * n;
      if (ctx.table.signedDistance(p) < lowest || ctx.scorer.inFreeSpaceBetweenRays(p, 2.0 * r)) break;
      arcs[i].push_back(p);
    }
    if (!arcs[i].empty()) arcs[i].resize(kContourSamples, arcs[i].back());
  }
  return arcs;
}

// The triangle soup of the space under a seen surface down to the height `lowest` above the
// table: the seen triangles, their projections onto that parallel and, along the seen surface's
// border edges (edges of one triangle: its silhouette and holes), the vertical walls between an
// edge and its projection. Where the border is a smooth occluding contour the soup also holds
// the hidden continuation past it (contourContinuations), the wall under the continuation's end
// and the floor between the two walls. A triangle whose projection the sensor saw through (an
// overhang's foot: a handle over the table) keeps no projection, nor do its border edges walls.
TriangleMesh columnSoup(const TriangleMesh& partial, const HypothesisContext& ctx, double lowest, double r) {
  const int nv = static_cast<int>(partial.vertices.size());
  TriangleMesh soup = partial;
  std::vector<char> free_below(nv, 0);
  auto below = [&](const Eigen::Vector3d& v) {
    return Eigen::Vector3d(v - (ctx.table.signedDistance(v) - lowest) * ctx.up);
  };
  for (int i = 0; i < nv; ++i) {
    soup.vertices.push_back(below(partial.vertices[i]));
    free_below[i] = ctx.scorer.inFreeSpace(soup.vertices.back()) ? 1 : 0;
  }
  std::map<std::pair<int, int>, int> edge_uses;
  for (const auto& t : partial.triangles) {
    const bool grounded = !free_below[t[0]] && !free_below[t[1]] && !free_below[t[2]];
    if (grounded) soup.triangles.emplace_back(t[0] + nv, t[2] + nv, t[1] + nv);
    for (int k = 0; k < 3; ++k) ++edge_uses[std::minmax(t[k], t[(k + 1) % 3])];
  }
  const std::vector<std::vector<Eigen::Vector3d>> arcs = contourContinuations(partial, edge_uses, ctx, lowest, r);
  // Each continued vertex's samples and the foot of its last: indices into soup.vertices.
  std::vector<int> arc_first(nv, -1);
  for (int i = 0; i < nv; ++i) {
    if (arcs[i].empty()) continue;
    arc_first[i] = static_cast<int>(soup.vertices.size());
    soup.vertices.insert(soup.vertices.end(), arcs[i].begin(), arcs[i].end());
    soup.vertices.push_back(below(arcs[i].back()));
  }
  // Sample k of vertex i's continuation (k = 0: the vertex), and its foot (k = kContourSamples + 1).
  auto sample = [&](int i, int k) {
    if (k == 0) return i;
    if (arc_first[i] < 0) return k > kContourSamples ? i + nv : i;
    return arc_first[i] + k - 1;
  };
  auto add = [&](int a, int b, int c) {
    if (a != b && b != c && a != c) soup.triangles.emplace_back(a, b, c);
  };
  for (const auto& [e, uses] : edge_uses) {
    if (uses != 1 || free_below[e.first] || free_below[e.second]) continue;
    soup.triangles.emplace_back(e.first, e.second, e.second + nv);
    soup.triangles.emplace_back(e.first, e.second + nv, e.first + nv);
    if (arc_first[e.first] < 0 && arc_first[e.second] < 0) continue;
    const int a_foot = sample(e.first, kContourSamples + 1), b_foot = sample(e.second, kContourSamples + 1);
    if (ctx.scorer.inFreeSpace(soup.vertices[a_foot]) || ctx.scorer.inFreeSpace(soup.vertices[b_foot])) continue;
    for (int k = 0; k <= kContourSamples; ++k) {
      const int a0 = sample(e.first, k), b0 = sample(e.second, k);
      const int a1 = sample(e.first, k + 1), b1 = sample(e.second, k + 1);
      add(a0, b0, b1);
      add(a0, b1, a1);
    }
    add(e.first + nv, e.second + nv, b_foot);
    add(e.first + nv, b_foot, a_foot);
  }
  return soup;
}

// The fallback model when no mirror survives (issue 16): an object stands on the table (or on
// another object), so the space under its seen surface down to its foot is its body or hidden by
// it. The model is the alpha wrap (alpha_resolutions, offset_resolutions, as the wrapped model) of
// that space (columnSoup, down to the table's parallel through the lowest seen vertex): the union
// of the columns under the seen surface, not their convex hull, which would also claim the space
// between an object's parts (between a clamp's handles, inside a banana's curve) and put the
// pads on hull faces spanning it, at the parts' tips. Its triangles near the seen surface and
// facing the same way are seen (flagUnseenTriangles, seen_resolutions); the rest is completed.
// Without a scan resolution, or when the wrap fails, the convex hull of the seen vertices and
// their projections (a hull triangle seen when its three vertices are seen and its edges are at
// most 1.5 cm, convexModel). `points` are the seen vertices and the projections the sensor did
// not see through either way.
void supportPrism(const TriangleMesh& partial, const HypothesisContext& ctx, CompletionResult* res) {
  constexpr double kMaxSeenHullEdge_m = 0.015;
  CompletionResult prism = *res;
  prism.points = partial.vertices;
  // Down to the object's own lowest seen height, not the table itself: an object resting on
  // another ends on the other's top (the segmentation cuts a standing object's foot off at the
  // table band, so its lowest seen point is just above the table).
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& v : partial.vertices) lowest = std::min(lowest, ctx.table.signedDistance(v));
  for (const Eigen::Vector3d& v : partial.vertices) {
    const Eigen::Vector3d q = v - (ctx.table.signedDistance(v) - lowest) * ctx.up;
    if (!ctx.scorer.inFreeSpace(q)) prism.points.push_back(q);
  }
  const double r = medianEdge(partial);
  if (r > 0) {
    AlphaWrapOptions wo;
    wo.alpha_m = ctx.opt.alpha_resolutions * r;
    wo.offset_m = ctx.opt.offset_resolutions * r;
    try {
      TriangleMesh wrap =
          alphaWrap(clusterVertices(columnSoup(partial, ctx, lowest, r), ctx.opt.input_cell_alphas * wo.alpha_m), wo);
      if (wrap.triangles.size() >= 4) {
        res->completed_triangles = flagUnseenTriangles(wrap, partial, wo.offset_m + ctx.opt.seen_resolutions * r);
        res->mesh = std::move(wrap);
        res->points = std::move(prism.points);
        res->resolution_m = r;
        res->alpha_m = wo.alpha_m;
        res->offset_m = wo.offset_m;
        res->model = CompletionModel::SupportPrism;
        return;
      }
    } catch (const InputError&) {
      // a degenerate soup (a flat seen patch): the hull below
    }
  }
  try {
    *res = convexModel(prism, partial.vertices.size(), kMaxSeenHullEdge_m);
  } catch (const InputError&) {
    return;  // flat or too few points: the seen surface stays alone
  }
  res->model = CompletionModel::SupportPrism;
}
}  // namespace

namespace {
// Each vertex's normal as the sum of its triangles' (v1 - v0) x (v2 - v0): weighted by their
// areas, not normalised (zero at a vertex no triangle uses).
std::vector<Eigen::Vector3d> areaWeightedNormals(const TriangleMesh& mesh) {
  std::vector<Eigen::Vector3d> normals(mesh.vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d n =
        (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (int k = 0; k < 3; ++k) normals[t[k]] += n;
  }
  return normals;
}

// The axis of a surface of revolution about the table's normal, from the seen surface: every
// normal line of such a surface meets its axis, so the axis' foot on the table is the
// least-squares intersection of the seen normals' horizontal lines (the sides; the top's normals
// carry no horizontal direction). The object is taken to be round only when those lines pass
// within max_rms_ratio of the median radius of the point (RMS), and the normals span directions
// (the smaller eigenvalue of the normal-equation matrix at least a fifth of the count: a box's
// faces give parallel lines that meet nowhere). Such an object is symmetric about every vertical
// plane through its axis; the one facing the sensor mirrors the seen half onto the unseen back.
// `normals`: areaWeightedNormals(partial). Returns the plane (point on the axis, unit normal along
// the horizontal view of the axis).
std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> revolutionPlane(const TriangleMesh& partial,
                                                                           const std::vector<Eigen::Vector3d>& normals,
                                                                           const HypothesisContext& ctx,
                                                                           const Eigen::Vector3d& sensor,
                                                                           double max_rms_ratio) {
  std::vector<Eigen::Vector2d> P, N;
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < partial.vertices.size(); ++i) {
    const double len = normals[i].norm();
    if (!(len > 0)) continue;
    const Eigen::Vector3d n = normals[i] / len;
    const Eigen::Vector2d nh(n.dot(ctx.e1), n.dot(ctx.e2));
    if (nh.norm() < 0.7) continue;  // the top, or a slope: little horizontal direction
    const Eigen::Vector3d& v = partial.vertices[i];
    const Eigen::Vector2d p((v - ctx.centroid).dot(ctx.e1), (v - ctx.centroid).dot(ctx.e2));
    const Eigen::Vector2d u = nh.normalized();
    const Eigen::Matrix2d Q = Eigen::Matrix2d::Identity() - u * u.transpose();
    A += Q;
    b += Q * p;
    P.push_back(p);
    N.push_back(u);
  }
  if (P.size() < 30) return std::nullopt;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(A);
  if (!(es.eigenvalues()(0) >= 0.2 * static_cast<double>(P.size()))) return std::nullopt;
  const Eigen::Vector2d axis = A.ldlt().solve(b);
  double sq = 0;
  std::vector<double> radius;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Eigen::Vector2d d = axis - P[i];
    const double off = d.x() * N[i].y() - d.y() * N[i].x();
    sq += off * off;
    radius.push_back(d.norm());
  }
  std::nth_element(radius.begin(), radius.begin() + radius.size() / 2, radius.end());
  const double r = radius[radius.size() / 2];
  const double rms = std::sqrt(sq / static_cast<double>(P.size()));
  if (!(rms <= max_rms_ratio * r)) return std::nullopt;
  const Eigen::Vector3d x0 = ctx.centroid + axis.x() * ctx.e1 + axis.y() * ctx.e2;
  Eigen::Vector3d m = x0 - sensor;
  m -= m.dot(ctx.up) * ctx.up;
  if (!(m.norm() > 1e-9)) return std::nullopt;
  return std::make_pair(x0, Eigen::Vector3d(m.normalized()));
}
}  // namespace

bool inSeenFreeSpace(const Eigen::Vector3d& q, const CompletionEvidence& evidence, const Eigen::Vector3d& sensor_origin,
                     double tolerance_m) {
  const Plane unused;
  const Scorer scorer{evidence, unused, sensor_origin, tolerance_m, rotation_SW(evidence)};
  return scorer.inFreeSpace(q, tolerance_m, 1) != 0;
}

bool inSeenFreeSpaceBetweenRays(const Eigen::Vector3d& q, const CompletionEvidence& evidence,
                                const Eigen::Vector3d& sensor_origin, double tolerance_m) {
  const Plane unused;
  const Scorer scorer{evidence, unused, sensor_origin, tolerance_m, rotation_SW(evidence)};
  return scorer.inFreeSpaceBetweenRays(q, tolerance_m) != 0;
}

namespace {
// Refines the accepted plane's position (in place of completeBySymmetry's own search) and turns
// it about the table's normal by up to turn_refinement_steps eighths of the fan's angular step
// either way (the position searched at a quarter of the offset step for each turn): a plane a half step (7 deg) off its
// object's symmetry puts a point 2 cm beside its foot 5 mm off. Scored by the mirrored points in seen free space at the
// scan's resolution, single pixels and 3 x 3 windows counted together; a turn is taken only when it has fewer of them
// than the unturned plane by more than twice that count's Poisson deviation plus one (nearby planes of a noisy scan
// differ by noise), and every move passes the hypothesis checks.
void refineTurn(const HypothesisContext& ctx, const std::vector<Eigen::Vector3d>& sample, const CompletionOptions& opt,
                double fine_tol, Eigen::Vector3d* x0_best, Eigen::Vector3d* m_best, HypothesisCheck* check_best) {
  auto count = [&](const Eigen::Vector3d& x0, const Eigen::Vector3d& m) {
    int bad = 0;
    for (const auto& p : sample) {
      const Eigen::Vector3d q = mirror(p, x0, m);
      bad += ctx.scorer.inFreeSpace(q, fine_tol) + ctx.scorer.inFreeSpace(q, fine_tol, 1);
    }
    return bad;
  };
  const Eigen::Vector3d m0 = *m_best;
  const double s0 = (*x0_best - ctx.centroid).dot(m0);
  const double step = 2.0 * opt.max_angle_rad / (opt.angle_steps - 1) / 8.0;
  const int unturned = count(*x0_best, m0);
  const double needed = unturned - 2.0 * std::sqrt(static_cast<double>(unturned)) - 1.0;
  int best = unturned;
  for (int j = -opt.turn_refinement_steps; j <= opt.turn_refinement_steps; ++j) {
    const Eigen::Vector3d m = Eigen::AngleAxisd(j * step, ctx.up) * m0;
    for (int k = -4; k <= 4; ++k) {
      const double s = s0 + k * 0.25 * opt.offset_step_m;
      if (s < 0 || (j == 0 && k == 0)) continue;
      const Eigen::Vector3d x0 = ctx.centroid + s * m;
      const int bad = count(x0, m);
      if (!(bad < best && (j == 0 || bad < needed))) continue;
      const HypothesisCheck c = ctx.check(sample, x0, m);
      if (!c.accepted) continue;
      best = bad;
      *x0_best = x0;
      *m_best = m;
      *check_best = c;
    }
  }
}
}  // namespace

namespace {
// Refines the accepted plane (its offset and its turn about the table's normal, within one step
// of the search's grid either way of the fan's plane: `s_grid` is that plane's offset, before the
// position search, which scores silhouettes and may have moved the plane away from the symmetry
// the overlap finds) on the seen surface's overlap with its own mirror image: a
// seen point whose image lands on the seen surface (within three mesh edges of a seen vertex whose
// normal agrees with the image's within 30 deg: a box's side face, a bottle's shoulder, a handle's
// seen side; at an edge the nearest vertex can lie on the other face) lands on it exactly under the
// object's symmetry plane, so the plane minimises the images' point-to-plane distances to the
// seen surface there (Gauss-Newton on ICP's correspondences, Chen and Medioni 1992). A direction
// the overlap leaves undetermined (a side face constrains the turn, not the offset) keeps its
// value (pseudo-inverse). Taken only when the hypothesis still passes its checks, the overlap's
// RMS distance drops and no more mirrored points fall in seen free space (at two mesh edges, the
// position refinement's tolerance, judged by the rays around each point: a plane that moved a
// fraction of a pixel puts images of silhouette points between a ray that saw the object and one
// that saw past it). `normals`: areaWeightedNormals(partial), normalised here.
// Returns whether the plane moved.
bool refineOnOverlap(const HypothesisContext& ctx, const TriangleMesh& partial, std::vector<Eigen::Vector3d> normals,
                     const std::vector<Eigen::Vector3d>& sample, const CompletionOptions& opt, double resolution_m,
                     double s_grid, Eigen::Vector3d* x0_best, Eigen::Vector3d* m_best, HypothesisCheck* check_best) {
  const int nv = static_cast<int>(partial.vertices.size());
  if (nv < 10 || !(resolution_m > 0)) return false;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  std::vector<int> index;  // cloud point -> partial vertex
  for (int i = 0; i < nv; ++i) {
    const double len = normals[i].norm();
    if (!(len > 0) || !partial.vertices[i].allFinite()) continue;
    normals[i] /= len;
    const Eigen::Vector3f v = partial.vertices[i].cast<float>();
    cloud->push_back(pcl::PointXYZ(v.x(), v.y(), v.z()));
    index.push_back(i);
  }
  if (cloud->size() < 10) return false;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(cloud);
  const Eigen::Vector3d c = ctx.centroid, up = ctx.up, m0 = *m_best;
  double size2 = 0;
  for (const auto& p : sample) size2 += (p - c).squaredNorm();
  const double length = std::sqrt(size2 / static_cast<double>(sample.size()));  // turn's lever
  if (!(length > 0)) return false;
  const double s0 = (*x0_best - c).dot(m0);
  const double max_ds = opt.offset_step_m;
  const double max_turn = opt.angle_steps > 1 ? 2.0 * opt.max_angle_rad / (opt.angle_steps - 1) : 0.0;
  const double tol = 3.0 * resolution_m;
  const std::size_t min_pairs = std::max<std::size_t>(30, sample.size() / 10);
  // Sources: seen vertices with their normals, about as many as the hypothesis score's sample.
  std::vector<int> sources;
  const std::size_t stride = std::max<std::size_t>(1, index.size() / sample.size());
  for (std::size_t k = 0; k < index.size(); k += stride) sources.push_back(index[k]);
  const double min_cos = std::cos(30.0 * M_PI / 180.0);
  struct Pair {
    int p, v;  // the source vertex and the seen vertex its image lands on
  };
  // An image pairs with the nearest seen vertex within tol whose normal agrees with the image's
  // (within 30 deg): at an edge the nearest vertex can lie on the other face.
  auto pairsAt = [&](double s, double turn) {
    const Eigen::Vector3d m = Eigen::AngleAxisd(turn, up) * m0;
    const Eigen::Vector3d x0 = c + s * m;
    std::vector<Pair> out;
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    for (int i : sources) {
      const Eigen::Vector3f q = mirror(partial.vertices[i], x0, m).cast<float>();
      if (tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, idx, d2) < 1 || d2[0] > tol * tol) continue;
      const int v = index[idx[0]];
      const Eigen::Vector3d n_image = normals[i] - 2.0 * normals[i].dot(m) * m;
      if (n_image.dot(normals[v]) >= min_cos) out.push_back({i, v});
    }
    return out;
  };
  auto rms = [&](const std::vector<Pair>& pairs, double s, double turn) {
    const Eigen::Vector3d m = Eigen::AngleAxisd(turn, up) * m0;
    const Eigen::Vector3d x0 = c + s * m;
    double sq = 0;
    for (const Pair& q : pairs) {
      const double r = normals[q.v].dot(mirror(partial.vertices[q.p], x0, m) - partial.vertices[q.v]);
      sq += r * r;
    }
    return std::sqrt(sq / static_cast<double>(pairs.size()));
  };
  const std::vector<Pair> initial = pairsAt(s0, 0.0);
  if (initial.size() < min_pairs) return false;
  double s = s0, turn = 0.0;
  std::vector<Pair> pairs = initial;
  for (int iter = 0; iter < 10; ++iter) {
    const Eigen::Vector3d m = Eigen::AngleAxisd(turn, up) * m0;
    const Eigen::Vector3d t = up.cross(m);  // d m / d turn
    Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    for (const Pair& q : pairs) {
      const Eigen::Vector3d& n = normals[q.v];
      const Eigen::Vector3d& p = partial.vertices[q.p];
      const double d = (p - c).dot(m) - s;  // the point's signed distance from the plane
      const Eigen::Vector3d image = p - 2.0 * d * m;
      const double r = n.dot(image - partial.vertices[q.v]);
      // Columns: d/ds and d/d(turn * length), both in metres.
      const Eigen::Vector2d j(2.0 * n.dot(m), -2.0 * ((p - c).dot(t) * n.dot(m) + d * n.dot(t)) / length);
      A += j * j.transpose();
      g += j * r;
    }
    Eigen::CompleteOrthogonalDecomposition<Eigen::Matrix2d> cod(A);
    cod.setThreshold(1e-3);
    const Eigen::Vector2d step = -cod.solve(g);
    if (!step.allFinite()) return false;
    const double s_new = std::clamp(s + step(0), s_grid - max_ds, s_grid + max_ds);
    const double turn_new = std::clamp(turn + step(1) / length, -max_turn, max_turn);
    const bool converged = std::abs(s_new - s) < 1e-5 && std::abs(turn_new - turn) * length < 1e-5;
    s = std::max(0.0, s_new);
    turn = turn_new;
    if (converged) break;
    pairs = pairsAt(s, turn);
    if (pairs.size() < min_pairs) return false;
  }
  if (!(rms(pairs, s, turn) < rms(initial, s0, 0.0))) return false;
  const Eigen::Vector3d m = Eigen::AngleAxisd(turn, up) * m0;
  const Eigen::Vector3d x0 = c + s * m;
  // The observation outranks the overlap: no more mirrored points in seen free space than before.
  const double free_tol = 2.0 * resolution_m;
  int seen_through = 0, seen_through_before = 0;
  for (const auto& p : sample) {
    seen_through += ctx.scorer.inFreeSpaceBetweenRays(mirror(p, x0, m), free_tol);
    seen_through_before += ctx.scorer.inFreeSpaceBetweenRays(mirror(p, *x0_best, m0), free_tol);
  }
  if (seen_through > seen_through_before) return false;
  const HypothesisCheck check = ctx.check(sample, x0, m);
  if (!check.accepted) return false;
  *x0_best = x0;
  *m_best = m;
  *check_best = check;
  return true;
}
}  // namespace

CompletionResult completeBySymmetry(const TriangleMesh& partial, const std::vector<Eigen::Vector3f>& object_points,
                                    const Plane& table, const Eigen::Vector3d& sensor_origin,
                                    const CompletionEvidence& ev, const CompletionOptions& opt) {
  opt.validate();
  CompletionResult res;
  res.mesh = partial;
  res.points = partial.vertices;
  res.completed_triangles.assign(partial.triangles.size(), 0);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(object_points.size());
  for (const auto& p : object_points)
    if (p.allFinite()) pts.push_back(p.cast<double>());
  if (pts.size() < 10 || partial.triangles.empty()) {
    res.reason = "too few points or no partial mesh to complete";
    return res;
  }
  const HypothesisContext ctx(pts, table, sensor_origin, ev, opt);
  if (!ctx.valid) {
    res.reason = "view from straight above: no horizontal viewing direction for the symmetry planes";
    return res;
  }
  const Eigen::Vector3d& centroid = ctx.centroid;
  const Eigen::Vector3d& up = ctx.up;
  const Eigen::Vector3d& view = ctx.view;
  // Object extent along the view direction bounds the plane positions.
  const double max_offset = std::min(opt.max_offset_m, std::max(ctx.seen_hi - ctx.seen_lo, opt.offset_step_m));

  std::vector<Eigen::Vector3d> sample;
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / static_cast<std::size_t>(opt.max_score_points));
  for (std::size_t i = 0; i < pts.size(); i += stride) sample.push_back(pts[i]);

  bool found = false, from_axis = false;
  HypothesisCheck best_check, closest_rejected;
  double closest_rejected_score = std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_x0 = centroid, best_m = view;
  const int steps = opt.angle_steps;
  std::vector<double> angles;
  for (int a = 0; a < steps; ++a)
    angles.push_back(steps == 1 ? 0.0 : -opt.max_angle_rad + 2.0 * opt.max_angle_rad * a / (steps - 1));
  // An elongated footprint (a box, a bottle lying down) is symmetric about the planes across its
  // axes on the table, whatever its yaw to the sensor (issue 16: a box turned 45 deg is mirrored
  // into a rhombus by every plane of the fan around the viewing direction). The one of them that
  // faces the sensor more joins the fan.
  if (const std::optional<double> ang = footprintAxisAngle(pts, ctx)) {
    bool near = false;
    for (double b : angles) near = near || std::abs(*ang - b) < 0.05;
    if (!near) angles.push_back(*ang);
  }
  auto countRejection = [&](const HypothesisCheck& c) {
    if (c.below_table_fraction > opt.max_below_table_fraction)
      ++res.rejected_below_table;
    else if (c.off_table_fraction > opt.max_off_table_fraction)
      ++res.rejected_off_table;
    else if (c.behind_m > c.max_behind_m)
      ++res.rejected_behind;
    else
      ++res.rejected_free_space;
  };
  // The surviving hypotheses, each with its count of mirrored points in seen free space and its
  // prior (compactness and facing terms) and score (the free-space fraction plus the prior).
  struct Survivor {
    HypothesisCheck check;
    Eigen::Vector3d x0, m;
    int seen_through;
    double prior, score;
  };
  std::vector<Survivor> survivors;
  for (double ang : angles) {
    const Eigen::Vector3d m = Eigen::AngleAxisd(ang, up) * view;
    for (double s = 0.0; s <= max_offset + 1e-12; s += opt.offset_step_m) {
      const Eigen::Vector3d x0 = centroid + s * m;
      ++res.hypotheses;
      const HypothesisCheck c = ctx.check(sample, x0, m);
      const double prior =
          opt.compactness_weight * (max_offset > 0 ? s / max_offset : 0.0) +
          opt.facing_weight * (opt.max_angle_rad > 0 ? std::min(1.0, std::abs(ang) / opt.max_angle_rad) : 0.0);
      const double score = c.free_space_fraction + prior;
      if (!c.accepted) {
        countRejection(c);
        if (score < closest_rejected_score) {
          closest_rejected_score = score;
          closest_rejected = c;
        }
        continue;
      }
      survivors.push_back({c, x0, m,
                           static_cast<int>(std::lround(c.free_space_fraction * static_cast<double>(sample.size()))),
                           prior, score});
    }
  }
  // Two candidates from the fan: the smallest sum of evidence (the fraction of mirrored points in
  // seen free space) and prior, and the evidence's own winner: of the survivors whose count lies
  // within the fewest count's Poisson deviation plus one (planes the observation cannot tell
  // apart, as every plane through a cylinder's axis), the one with the smallest prior. In the
  // sum the prior can outweigh the evidence (its 0.05 is 30 of 600 points: a plane turned 25 deg
  // off a bottle's symmetry to face the sensor beat the footprint's plane with none, issue 16);
  // but the fan's planes are 0.25 rad apart, so a raw count does not tell which candidate lies
  // nearer a symmetry that the refinements below reach either. Both are refined; the evidence's
  // winner is kept when the sum's then has more mirrored points in seen free space at 2 r than
  // its tie band.
  int fewest = std::numeric_limits<int>::max();
  for (const Survivor& h : survivors) fewest = std::min(fewest, h.seen_through);
  auto tiedWith = [](int count) { return count + std::sqrt(static_cast<double>(std::max(0, count))) + 1.0; };
  const Survivor* by_sum = nullptr;
  const Survivor* by_evidence = nullptr;
  for (const Survivor& h : survivors) {
    if (!by_sum || h.score < by_sum->score) by_sum = &h;
    if (h.seen_through <= tiedWith(fewest) && (!by_evidence || h.prior < by_evidence->prior)) by_evidence = &h;
  }
  if (by_sum) {
    found = true;
    best_check = by_sum->check;
    best_x0 = by_sum->x0;
    best_m = by_sum->m;
  }
  // A round object's axis, found from its seen normals, places the plane directly, and wins when
  // it survives the checks; its position is not refined by free space, whose score at the scan's
  // resolution moves it about 1 mm off an exact cylinder's axis (completion_test).
  // The seen surface's area-weighted vertex normals (not normalised), for the axis search and
  // the overlap refinement.
  const std::vector<Eigen::Vector3d> normals = areaWeightedNormals(partial);
  if (opt.revolution_max_rms > 0)
    if (const auto axis = revolutionPlane(partial, normals, ctx, sensor_origin, opt.revolution_max_rms)) {
      ++res.hypotheses;
      const HypothesisCheck c = ctx.check(sample, axis->first, axis->second);
      if (!c.accepted) countRejection(c);
      if (c.accepted) {
        found = true;
        best_check = c;
        best_x0 = axis->first;
        best_m = axis->second;
        from_axis = true;
      }
    }
  if (!found) {
    res.violation = closest_rejected.free_space_fraction;
    res.reason = "no symmetry hypothesis survives its checks (" + std::to_string(res.hypotheses) +
                 " tried; the most plausible: " + closest_rejected.reason + ")";
    if (opt.support_prism) supportPrism(partial, ctx, &res);
    return res;
  }
  // Local refinement of the plane's position at a quarter of the step, scored with the free-space
  // test at two resolutions: the coarse score's tolerance cannot tell planes a step apart, and a
  // plane off by d puts the mirrored surface 2 d off (inside a cup's opening, say).
  res.resolution_m = medianEdge(partial);
  auto refine = [&](Eigen::Vector3d* x0_best, Eigen::Vector3d* m_best, HypothesisCheck* check_best) {
    const double s_grid = (*x0_best - centroid).dot(*m_best);  // the fan's plane, before the position search
    if (res.resolution_m > 0) {
      const double fine_tol = 2.0 * res.resolution_m;
      if (opt.turn_refinement_steps > 0 && steps > 1) {
        refineTurn(ctx, sample, opt, fine_tol, x0_best, m_best, check_best);
      } else {
        auto fineScore = [&](const Eigen::Vector3d& x0) {
          return static_cast<double>(mirroredInFreeSpace(ctx.scorer, sample, x0, *m_best, fine_tol)) /
                 static_cast<double>(sample.size());
        };
        double best_fine = fineScore(*x0_best);
        for (int k = -4; k <= 4; ++k) {
          const double s = s_grid + k * 0.25 * opt.offset_step_m;
          if (k == 0 || s < 0) continue;
          const Eigen::Vector3d x0 = centroid + s * *m_best;
          const double f = fineScore(x0);
          if (f + 1e-12 < best_fine) {
            const HypothesisCheck c = ctx.check(sample, x0, *m_best);
            if (!c.accepted) continue;
            best_fine = f;
            *x0_best = x0;
            *check_best = c;
          }
        }
      }
    }
    if (opt.overlap_refinement)
      refineOnOverlap(ctx, partial, normals, sample, opt, res.resolution_m, s_grid, x0_best, m_best, check_best);
  };
  if (!from_axis) {
    refine(&best_x0, &best_m, &best_check);
    if (by_evidence && by_evidence != by_sum) {
      Eigen::Vector3d x0 = by_evidence->x0, m = by_evidence->m;
      HypothesisCheck c = by_evidence->check;
      refine(&x0, &m, &c);
      const double tol = 2.0 * res.resolution_m;
      const int n_sum = mirroredInFreeSpace(ctx.scorer, sample, best_x0, best_m, tol, 1);
      const int n_evidence = mirroredInFreeSpace(ctx.scorer, sample, x0, m, tol, 1);
      if (n_sum > tiedWith(n_evidence)) {
        best_x0 = x0;
        best_m = m;
        best_check = c;
      }
    }
  }
  res.violation = best_check.free_space_fraction;
  res.plane_point = best_x0;
  res.plane_normal = best_m;
  // Partial + mirrored copy (mirroring flips orientation: reverse the winding).
  const int nv = static_cast<int>(partial.vertices.size());
  TriangleMesh pair = partial;
  pair.vertices.reserve(2 * nv);
  for (int i = 0; i < nv; ++i) pair.vertices.push_back(mirror(partial.vertices[i], best_x0, best_m));
  pair.triangles.reserve(2 * partial.triangles.size());
  for (const auto& t : partial.triangles) pair.triangles.emplace_back(t[0] + nv, t[2] + nv, t[1] + nv);
  res.points = pair.vertices;
  res.completed = true;

  if (opt.model == CompletionModel::AlphaWrap && res.resolution_m > 0) {
    AlphaWrapOptions wo;
    wo.alpha_m = opt.alpha_resolutions * res.resolution_m;
    wo.offset_m = opt.offset_resolutions * res.resolution_m;
    // Mirrored triangles in space the sensor saw through stay out of the wrap (a mirrored rim
    // across a cup's opening, where the plane is off by a fraction of its step): the seen free
    // space overrides the symmetry. Tested at two resolutions, finer than the hypothesis score's
    // tolerance (which must absorb a whole hypothesis's misfit).
    TriangleMesh kept = pair;
    kept.triangles.resize(partial.triangles.size());
    for (std::size_t t = partial.triangles.size(); t < pair.triangles.size(); ++t) {
      const Eigen::Vector3i& f = pair.triangles[t];
      const Eigen::Vector3d c = (pair.vertices[f[0]] + pair.vertices[f[1]] + pair.vertices[f[2]]) / 3.0;
      if (!ctx.scorer.inFreeSpace(c, 2.0 * res.resolution_m)) kept.triangles.push_back(f);
    }
    const TriangleMesh input = clusterVertices(wrapInput(kept, table, opt.base_band_resolutions * res.resolution_m),
                                               opt.input_cell_alphas * wo.alpha_m);
    TriangleMesh wrap = alphaWrap(input, wo);
    if (wrap.triangles.size() >= 4) {
      res.model = CompletionModel::AlphaWrap;
      res.alpha_m = wo.alpha_m;
      res.offset_m = wo.offset_m;
      res.completed_triangles =
          flagUnseenTriangles(wrap, partial, wo.offset_m + opt.seen_resolutions * res.resolution_m);
      res.mesh = std::move(wrap);
      return res;
    }
  }
  res.model = CompletionModel::Stitched;
  res.mesh = std::move(pair);
  if (opt.close_seams)
    closeSeams(
        partial, nv, opt.max_hole_edges, [&](const Eigen::Vector3d& q) { return ctx.scorer.violates(q) != 0; },
        &res.mesh);
  res.completed_triangles.assign(partial.triangles.size(), 0);
  res.completed_triangles.resize(res.mesh.triangles.size(), 1);
  return res;
}

double longestEdge(const TriangleMesh& m) {
  double out = 0.0;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) out = std::max(out, (m.vertices[t[k]] - m.vertices[t[(k + 1) % 3]]).norm());
  return out;
}

std::vector<std::uint8_t> bridgingTriangles(const CompletionResult& model, double seen_edge_m) {
  std::vector<std::uint8_t> out(model.mesh.triangles.size(), 0);
  for (std::size_t t = 0; t < out.size() && t < model.completed_triangles.size(); ++t) {
    if (!model.completed_triangles[t]) continue;
    const auto& f = model.mesh.triangles[t];
    for (int k = 0; k < 3; ++k)
      if ((model.mesh.vertices[f[k]] - model.mesh.vertices[f[(k + 1) % 3]]).norm() > seen_edge_m) out[t] = 1;
  }
  return out;
}

std::vector<Eigen::Vector3f> completionColours(const CompletionResult& completion) {
  std::vector<Eigen::Vector3f> colours(completion.mesh.vertices.size(), Eigen::Vector3f(0.75f, 0.75f, 0.75f));
  for (std::size_t t = 0; t < completion.mesh.triangles.size() && t < completion.completed_triangles.size(); ++t)
    if (completion.completed_triangles[t])
      for (int k = 0; k < 3; ++k) colours[completion.mesh.triangles[t][k]] = Eigen::Vector3f(0.95f, 0.6f, 0.2f);
  return colours;
}

}  // namespace raygrasp

// Mirror-symmetry completion (Bohg et al. 2011), scored against the depth image, the occupancy
// map and the table.
#include "raygrasp/reconstruction/completion.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_map>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/occupancy.hpp"

namespace raygrasp {

void CompletionOptions::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw InputError(std::string("completion options: ") + what);
  };
  need(max_angle_rad >= 0 && max_angle_rad < 1.6, "max_angle_rad in [0, pi/2)");
  need(angle_steps >= 1 && angle_steps <= 101, "angle_steps in [1, 101]");
  need(offset_step_m > 0 && max_offset_m >= 0 && max_offset_m / offset_step_m < 10000, "offset_step_m > 0, max_offset_m >= 0");
  need(visibility_tolerance_m >= 0, "visibility_tolerance_m must be >= 0");
  need(max_score_points >= 10, "max_score_points must be >= 10");
  need(compactness_weight >= 0, "compactness_weight must be >= 0");
  need(max_violation >= 0 && max_violation <= 1, "max_violation in [0, 1]");
  need(max_hole_edges >= 0, "max_hole_edges must be >= 0");
}

namespace {

struct Scorer {
  const CompletionEvidence& ev;
  const SupportPlane& table;
  Eigen::Vector3d sensor;
  double tol;
  Eigen::Matrix3d R_SW;  // scan frame -> sensor frame rotation

  // 1 if a mirrored point contradicts what was observed.
  int violates(const Eigen::Vector3d& q) const {
    if (table.signedDistance(q) < -tol) return 1;
    // With the depth image at hand it decides (it is the exact free space of this view); the
    // occupancy map's cells are coarser and mark the surface's own neighbourhood free.
    if (ev.has_camera && ev.scan) {
      const Eigen::Vector3d q_S = R_SW * (q - sensor);
      double u, v;
      if (ev.camera.project(q_S, &u, &v)) {
        const int iu = static_cast<int>(std::lround(u)), iv = static_cast<int>(std::lround(v));
        if (iu >= 0 && iv >= 0 && iu < ev.scan->width && iv < ev.scan->height) {
          const Eigen::Vector3f& seen = ev.scan->points[static_cast<std::size_t>(iv) * ev.scan->width + iu];
          if (seen.allFinite() && q_S.norm() < (seen.cast<double>() - sensor).norm() - tol) return 1;
        }
      }
      return 0;
    }
    if (ev.occupancy && ev.occupancy->query(q) == Occupancy::Free) return 1;
    return 0;
  }
};

Eigen::Vector3d mirror(const Eigen::Vector3d& p, const Eigen::Vector3d& x0, const Eigen::Vector3d& m) {
  return p - 2.0 * (p - x0).dot(m) * m;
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
        mesh->triangles.emplace_back(b, a, ci);                 // fills the partial copy's hole
        mesh->triangles.emplace_back(a + nv, b + nv, ci + 1);   // and the mirror's (reversed)
      }
    }
  }
}

}  // namespace

CompletionResult completeBySymmetry(const TriangleMesh& partial, const std::vector<Eigen::Vector3f>& object_points,
                                    const SupportPlane& table, const Eigen::Vector3d& sensor_origin,
                                    const CompletionEvidence& ev, const CompletionOptions& opt) {
  opt.validate();
  CompletionResult res;
  res.mesh = partial;
  res.completed_triangles.assign(partial.triangles.size(), 0);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(object_points.size());
  for (const auto& p : object_points)
    if (p.allFinite()) pts.push_back(p.cast<double>());
  if (pts.size() < 10 || partial.triangles.empty()) {
    res.reason = "too few points or no partial mesh to complete";
    return res;
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : pts) centroid += p;
  centroid /= static_cast<double>(pts.size());

  // Horizontal viewing direction (on the table plane, away from the sensor).
  const Eigen::Vector3d up = table.normal.normalized();
  Eigen::Vector3d view = centroid - sensor_origin;
  view -= view.dot(up) * up;
  if (view.norm() < 1e-6) {
    res.reason = "view from straight above: no horizontal viewing direction for the symmetry planes";
    return res;
  }
  view.normalize();

  // Object extent along the view direction bounds the plane positions.
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : pts) {
    const double s = (p - centroid).dot(view);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  const double max_offset = std::min(opt.max_offset_m, std::max(hi - lo, opt.offset_step_m));

  std::vector<Eigen::Vector3d> sample;
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / static_cast<std::size_t>(opt.max_score_points));
  for (std::size_t i = 0; i < pts.size(); i += stride) sample.push_back(pts[i]);

  Scorer scorer{ev, table, sensor_origin, opt.visibility_tolerance_m,
                ev.scan ? Eigen::Matrix3d(ev.scan->sensor_orientation.normalized().toRotationMatrix().transpose())
                        : Eigen::Matrix3d(Eigen::Matrix3d::Identity())};
  double best = std::numeric_limits<double>::infinity();
  double best_violation = 1.0;
  Eigen::Vector3d best_x0 = centroid, best_m = view;
  const int steps = opt.angle_steps;
  for (int a = 0; a < steps; ++a) {
    const double ang = steps == 1 ? 0.0 : -opt.max_angle_rad + 2.0 * opt.max_angle_rad * a / (steps - 1);
    const Eigen::Vector3d m = Eigen::AngleAxisd(ang, up) * view;
    for (double s = 0.0; s <= max_offset + 1e-12; s += opt.offset_step_m) {
      const Eigen::Vector3d x0 = centroid + s * m;
      int bad = 0;
      for (const auto& p : sample) bad += scorer.violates(mirror(p, x0, m));
      ++res.hypotheses;
      const double violation = static_cast<double>(bad) / static_cast<double>(sample.size());
      const double score = violation + opt.compactness_weight * (max_offset > 0 ? s / max_offset : 0.0);
      if (score < best) {
        best = score;
        best_violation = violation;
        best_x0 = x0;
        best_m = m;
      }
    }
  }
  res.violation = best_violation;
  res.plane_point = best_x0;
  res.plane_normal = best_m;
  if (best_violation > opt.max_violation) {
    res.reason = "every symmetry hypothesis contradicts the observation (best: " +
                 std::to_string(static_cast<int>(std::lround(100 * best_violation))) + "% of mirrored points would have been seen)";
    return res;
  }
  // Completed mesh: partial + mirrored copy (mirroring flips orientation: reverse the winding).
  const int nv = static_cast<int>(partial.vertices.size());
  res.mesh.vertices.reserve(2 * nv);
  for (int i = 0; i < nv; ++i) res.mesh.vertices.push_back(mirror(partial.vertices[i], best_x0, best_m));
  res.mesh.triangles.reserve(2 * partial.triangles.size());
  for (const auto& t : partial.triangles) res.mesh.triangles.emplace_back(t[0] + nv, t[2] + nv, t[1] + nv);
  if (opt.close_seams)
    closeSeams(partial, nv, opt.max_hole_edges, [&](const Eigen::Vector3d& q) { return scorer.violates(q) != 0; },
               &res.mesh);
  res.completed_triangles.resize(res.mesh.triangles.size(), 1);
  res.completed = true;
  return res;
}

}  // namespace raygrasp

// Alpha wrapping (CGAL Alpha_wrap_3), surface checks (CGAL Polygon Mesh Processing) and the
// seen/completed flags of a wrapped model (CGAL AABB tree). The only unit that includes CGAL.
#include "raygrasp/reconstruction/alpha_wrap.hpp"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/alpha_wrap_3.h>
#include <CGAL/boost/graph/helpers.h>

#include <array>
#include <cmath>
#include <string>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

TriangleMesh fromSurfaceMesh(const Mesh& sm) {
  TriangleMesh out;
  std::vector<int> index(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  for (Mesh::Vertex_index v : sm.vertices()) {
    index[v.idx()] = static_cast<int>(out.vertices.size());
    const Point& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (Mesh::Face_index f : sm.faces()) {
    std::array<int, 3> ids{};
    int k = 0;
    for (Mesh::Vertex_index v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k < 3) ids[k] = index[v.idx()];
      ++k;
    }
    if (k == 3) out.triangles.emplace_back(ids[0], ids[1], ids[2]);
  }
  return out;
}

std::vector<std::array<std::size_t, 3>> faceList(const TriangleMesh& m) {
  std::vector<std::array<std::size_t, 3>> faces;
  faces.reserve(m.triangles.size());
  const int nv = static_cast<int>(m.vertices.size());
  for (const Eigen::Vector3i& t : m.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= nv) throw InputError("alpha wrap: triangle index out of range");
    faces.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2])});
  }
  return faces;
}

std::vector<Point> pointList(const TriangleMesh& m) {
  std::vector<Point> pts;
  pts.reserve(m.vertices.size());
  for (const Eigen::Vector3d& v : m.vertices) {
    if (!v.allFinite()) throw InputError("alpha wrap: non-finite vertex");
    pts.emplace_back(v.x(), v.y(), v.z());
  }
  return pts;
}

}  // namespace

void AlphaWrapOptions::validate() const {
  if (!(alpha_m > 0) || !std::isfinite(alpha_m))
    throw InputError("alpha wrap options: alpha_m must be a finite number > 0");
  if (!(offset_m > 0) || !std::isfinite(offset_m))
    throw InputError("alpha wrap options: offset_m must be a finite number > 0");
}

TriangleMesh alphaWrap(const TriangleMesh& input, const AlphaWrapOptions& options) {
  options.validate();
  std::vector<Point> pts = pointList(input);
  std::vector<std::array<std::size_t, 3>> faces;
  faces.reserve(input.triangles.size());
  for (const auto& f : faceList(input)) {
    // Zero-area triangles carry no surface (and CGAL's oracle asserts on them).
    if (!CGAL::collinear(pts[f[0]], pts[f[1]], pts[f[2]])) faces.push_back(f);
  }
  if (faces.empty()) throw InputError("alpha wrap: no triangle of positive area");
  Mesh wrap;
  CGAL::alpha_wrap_3(pts, faces, options.alpha_m, options.offset_m, wrap);
  // The wrap is built from the outside in; orient outward explicitly all the same (the planner's
  // ray casting reads entering/leaving from the winding).
  if (!wrap.is_empty() && CGAL::is_closed(wrap) && !PMP::is_outward_oriented(wrap))
    PMP::reverse_face_orientations(wrap);
  return fromSurfaceMesh(wrap);
}

SurfaceCheck checkSurface(const TriangleMesh& mesh) {
  SurfaceCheck c;
  const std::vector<Point> pts = pointList(mesh);
  const std::vector<std::array<std::size_t, 3>> faces = faceList(mesh);
  if (faces.empty() || !PMP::is_polygon_soup_a_polygon_mesh(faces)) return c;
  c.polygon_mesh = true;
  Mesh sm;
  PMP::polygon_soup_to_polygon_mesh(pts, faces, sm);
  c.closed = CGAL::is_closed(sm);
  c.self_intersecting = PMP::does_self_intersect(sm);
  c.outward = c.closed && PMP::is_outward_oriented(sm);
  return c;
}

std::vector<std::uint8_t> flagUnseenTriangles(const TriangleMesh& model, const TriangleMesh& seen,
                                              double max_distance_m) {
  std::vector<std::uint8_t> flags(model.triangles.size(), 1);
  using Triangle = K::Triangle_3;
  using Iterator = std::vector<Triangle>::const_iterator;
  using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;
  std::vector<Triangle> tris;
  std::vector<Eigen::Vector3d> normals;
  tris.reserve(seen.triangles.size());
  for (const Eigen::Vector3i& t : seen.triangles) {
    const Eigen::Vector3d &a = seen.vertices[t[0]], &b = seen.vertices[t[1]], &c = seen.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (!(n.norm() > 1e-18)) continue;
    tris.emplace_back(Point(a.x(), a.y(), a.z()), Point(b.x(), b.y(), b.z()), Point(c.x(), c.y(), c.z()));
    normals.push_back(n.normalized());
  }
  if (tris.empty()) return flags;
  Tree tree(tris.begin(), tris.end());
  tree.accelerate_distance_queries();
  const double max_d2 = max_distance_m * max_distance_m;
  const double min_cos = 0.5;  // 60 degrees
  for (std::size_t i = 0; i < model.triangles.size(); ++i) {
    const Eigen::Vector3i& t = model.triangles[i];
    const Eigen::Vector3d &a = model.vertices[t[0]], &b = model.vertices[t[1]], &c = model.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (!(n.norm() > 1e-18)) continue;
    const Eigen::Vector3d n_model = n.normalized();
    const Eigen::Vector3d q = (a + b + c) / 3.0;
    const Point p(q.x(), q.y(), q.z());
    const auto hit = tree.closest_point_and_primitive(p);
    const bool seen_here = CGAL::squared_distance(p, hit.first) <= max_d2 &&
                           n_model.dot(normals[static_cast<std::size_t>(hit.second - tris.begin())]) >= min_cos;
    flags[i] = seen_here ? 0 : 1;
  }
  return flags;
}

}  // namespace raygrasp

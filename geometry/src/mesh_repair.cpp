// Mesh repair through CGAL's polygon-soup functions (the only CGAL in geometry/).
#include "raygrasp/geometry/mesh_repair.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>

#include <array>
#include <sstream>
#include <vector>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;

std::string MeshRepairReport::summary() const {
  if (!needed) return "closed and consistently wound: unchanged";
  std::ostringstream os;
  os << "merged " << points_merged << " points, removed " << faces_removed << " faces";
  if (points_duplicated > 0) os << ", split " << points_duplicated << " non-manifold points";
  if (flipped) os << ", turned outward";
  os << (closed_after ? "; closed" : "; still open");
  return os.str();
}

MeshRepairReport repairMesh(TriangleMesh& mesh, const std::string& what) {
  MeshRepairReport report;
  if (computeMassProperties(mesh).closed) return report;
  report.needed = true;
  std::vector<Kernel::Point_3> points;
  points.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::vector<std::size_t>> faces;
  faces.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    faces.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2])});
  const std::size_t points_before = points.size(), faces_before = faces.size();
  PMP::repair_polygon_soup(points, faces);
  report.faces_removed = faces_before - faces.size();
  // Points welded into others, and points no face uses any more.
  report.points_merged = points_before > points.size() ? points_before - points.size() : 0;
  const std::size_t points_repaired = points.size();
  report.oriented = PMP::orient_polygon_soup(points, faces);
  report.points_duplicated = points.size() - points_repaired;

  TriangleMesh out;
  out.vertices.reserve(points.size());
  for (const auto& p : points) out.vertices.emplace_back(p.x(), p.y(), p.z());
  for (const auto& f : faces) {
    // The soup came in as triangles; repair never splits them, so every face has 3 corners.
    if (f.size() != 3) continue;
    out.triangles.emplace_back(static_cast<int>(f[0]), static_cast<int>(f[1]), static_cast<int>(f[2]));
  }
  if (out.triangles.empty()) throw InputError(what + ": no face left after the repair (expected a surface mesh)");
  const MeshProperties props = computeMassProperties(out);
  if (props.closed && props.volume_m3 < 0.0) {
    for (auto& t : out.triangles) std::swap(t[1], t[2]);
    report.flipped = true;
  }
  report.closed_after = props.closed;
  mesh = std::move(out);
  return report;
}

}  // namespace raygrasp

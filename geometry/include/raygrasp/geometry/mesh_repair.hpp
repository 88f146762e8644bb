#pragma once
// Repair of meshes that are not closed or not consistently oriented (the textured scans and CAD
// exports users bring): CGAL's polygon-soup repair and orientation. No CGAL in this header.

#include <cstddef>
#include <string>

#include "raygrasp/geometry/mesh.hpp"

namespace raygrasp {

struct MeshRepairReport {
  bool needed = false;                ///< the mesh was not closed and consistently wound
  std::size_t points_merged = 0;      ///< duplicate points welded, or left unused (repair_polygon_soup)
  std::size_t faces_removed = 0;      ///< degenerate, duplicate or invalid faces dropped
  std::size_t points_duplicated = 0;  ///< vertices split at non-manifold places to orient (orient_polygon_soup)
  bool oriented = true;               ///< a consistent winding was found without splitting vertices
  bool flipped = false;               ///< the closed result was inside out and was turned
  bool closed_after = false;          ///< closed and consistently wound after the repair
  /// One line for people, e.g. "merged 12 points, removed 3 faces; closed".
  std::string summary() const;
};

/// When `mesh` is not closed and consistently wound: CGAL::Polygon_mesh_processing::
/// repair_polygon_soup, then orient_polygon_soup (each connected part wound one way), then the
/// whole turned outward if the result is closed with negative volume. A closed, consistently
/// wound mesh is left untouched (report.needed false). Throws InputError (naming `what`) if
/// nothing with area is left.
MeshRepairReport repairMesh(TriangleMesh& mesh, const std::string& what = "mesh");

}  // namespace raygrasp

#pragma once
// Watertight models from triangle soups: CGAL's 3D Alpha Wrapping (Portaneri, Rouxel-Labbe,
// Hemmer, Cohen-Steiner, Alliez, "Alpha Wrapping with an Offset", SIGGRAPH 2022). The wrap is a
// closed, 2-manifold, self-intersection-free surface that strictly encloses its input (a seen
// surface plus its mirrored hypothesis, with gaps, overlaps and open borders) at about `offset`
// outside it; cavities narrower than about `alpha` are not entered.
//
// Licence: CGAL's Alpha_wrap_3 package is GPL-3.0-or-later; a program linking this unit is
// distributed under GPL-3.0-or-later (README). CGAL is included only in alpha_wrap.cpp.

#include <cstdint>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"

namespace raygrasp {

struct AlphaWrapOptions {
  double alpha_m = 0.01;    ///< radius of the carving ball: gaps narrower than this are closed
  double offset_m = 0.001;  ///< distance of the wrap outside the input surface
  void validate() const;    ///< InputError naming the invalid field
};

/// The alpha wrap of the triangle soup `input` (any orientation, open, overlapping), outward
/// oriented (counter-clockwise seen from outside). InputError on bad options or an input without
/// a triangle of positive area; empty only if CGAL returns nothing.
TriangleMesh alphaWrap(const TriangleMesh& input, const AlphaWrapOptions& options);

/// What CGAL's Polygon Mesh Processing says about a triangle mesh.
struct SurfaceCheck {
  bool polygon_mesh = false;      ///< the soup is a combinatorial 2-manifold (edges, vertex links)
  bool closed = false;            ///< CGAL::is_closed: no border edge
  bool self_intersecting = true;  ///< PMP::does_self_intersect
  bool outward = false;           ///< PMP::is_outward_oriented (closed meshes only)
};
SurfaceCheck checkSurface(const TriangleMesh& mesh);

/// Per-triangle flags of `model` (1 = completed, not measured): a triangle counts as seen (0) when
/// its centroid lies within `max_distance_m` of the `seen` surface and its normal is within 60
/// degrees of the nearest seen triangle's (outward, toward the sensor) normal.
/// The normal test keeps the far side of a thin wrapped sheet, which is as close to the seen
/// surface as the near side, flagged completed.
std::vector<std::uint8_t> flagUnseenTriangles(const TriangleMesh& model, const TriangleMesh& seen,
                                              double max_distance_m);

}  // namespace raygrasp

#pragma once
// Closed primitive meshes (outward CCW winding) for tests, benchmarks and synthetic scenes, and
// midpoint subdivision to scale a mesh's triangle count.

#include "raygrasp/geometry/mesh.hpp"

namespace raygrasp {

/// Axis-aligned box centred at the origin, 12 triangles.
TriangleMesh makeBoxMesh(const Eigen::Vector3d& half_extents_m);

/// Icosphere of `radius_m` centred at the origin: 20 * 4^subdivisions triangles, vertices on
/// the sphere.
TriangleMesh makeIcosphereMesh(double radius_m, int subdivisions);

/// Closed cylinder along z centred at the origin with `segments` sides.
TriangleMesh makeCylinderMesh(double radius_m, double height_m, int segments);

/// Splits each triangle into four at the edge midpoints (shared midpoints, so a closed mesh
/// stays closed). The surface is unchanged.
TriangleMesh subdivideMidpoint(const TriangleMesh& mesh);

}  // namespace raygrasp

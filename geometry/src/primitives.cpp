#include "raygrasp/geometry/primitives.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

namespace {
std::uint64_t edgeKey(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

// Shared midpoint subdivision; `project` maps each new midpoint (e.g. onto a sphere).
template <class Project>
TriangleMesh subdivide(const TriangleMesh& in, Project project) {
  TriangleMesh out;
  out.vertices = in.vertices;
  out.triangles.reserve(in.triangles.size() * 4);
  std::unordered_map<std::uint64_t, int> mid;
  mid.reserve(in.triangles.size() * 2);
  auto midpoint = [&](int a, int b) {
    auto [it, inserted] = mid.emplace(edgeKey(a, b), static_cast<int>(out.vertices.size()));
    if (inserted) out.vertices.push_back(project(0.5 * (out.vertices[a] + out.vertices[b])));
    return it->second;
  };
  for (const auto& t : in.triangles) {
    const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
    out.triangles.emplace_back(t[0], ab, ca);
    out.triangles.emplace_back(t[1], bc, ab);
    out.triangles.emplace_back(t[2], ca, bc);
    out.triangles.emplace_back(ab, bc, ca);
  }
  return out;
}
}  // namespace

TriangleMesh makeBoxMesh(const Eigen::Vector3d& h) {
  if (!(h.minCoeff() > 0.0) || !h.allFinite())
    throw InputError("makeBoxMesh: half extents must be positive and finite");
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
  // Quads (outward CCW), split into two triangles each.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

TriangleMesh makeIcosphereMesh(double radius_m, int subdivisions) {
  if (!(radius_m > 0.0) || !std::isfinite(radius_m) || subdivisions < 0 || subdivisions > 9)
    throw InputError("makeIcosphereMesh: expected radius > 0 and 0 <= subdivisions <= 9");
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  TriangleMesh m;
  const double raw[12][3] = {{-1, p, 0},  {1, p, 0},  {-1, -p, 0}, {1, -p, 0}, {0, -1, p},  {0, 1, p},
                             {0, -1, -p}, {0, 1, -p}, {p, 0, -1},  {p, 0, 1},  {-p, 0, -1}, {-p, 0, 1}};
  for (const auto& v : raw) m.vertices.push_back(Eigen::Vector3d(v[0], v[1], v[2]).normalized() * radius_m);
  const int faces[20][3] = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                            {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                            {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (const auto& f : faces) m.triangles.emplace_back(f[0], f[1], f[2]);
  auto onSphere = [radius_m](const Eigen::Vector3d& v) -> Eigen::Vector3d { return v.normalized() * radius_m; };
  for (int s = 0; s < subdivisions; ++s) m = subdivide(m, onSphere);
  return m;
}

TriangleMesh makeCylinderMesh(double radius_m, double height_m, int segments) {
  if (!(radius_m > 0.0) || !(height_m > 0.0) || segments < 3)
    throw InputError("makeCylinderMesh: expected radius > 0, height > 0, segments >= 3");
  TriangleMesh m;
  const double hz = 0.5 * height_m;
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * M_PI * i / segments;
    m.vertices.emplace_back(radius_m * std::cos(a), radius_m * std::sin(a), -hz);
    m.vertices.emplace_back(radius_m * std::cos(a), radius_m * std::sin(a), hz);
  }
  const int bottom = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0, 0, -hz);
  const int top = bottom + 1;
  m.vertices.emplace_back(0, 0, hz);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    const int b0 = 2 * i, t0 = 2 * i + 1, b1 = 2 * j, t1 = 2 * j + 1;
    m.triangles.emplace_back(b0, b1, t1);
    m.triangles.emplace_back(b0, t1, t0);
    m.triangles.emplace_back(bottom, b1, b0);
    m.triangles.emplace_back(top, t0, t1);
  }
  return m;
}

TriangleMesh subdivideMidpoint(const TriangleMesh& mesh) {
  return subdivide(mesh, [](const Eigen::Vector3d& v) { return v; });
}

}  // namespace raygrasp

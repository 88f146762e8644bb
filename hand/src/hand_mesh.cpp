// The posed hand as a triangle mesh (tessellated collision primitives, mesh shapes as they are).
#include <cmath>

#include "raygrasp/geometry/math.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/kinematics.hpp"

namespace raygrasp {

namespace {

void addTri(TriangleMesh& m, int a, int b, int c) { m.triangles.emplace_back(a, b, c); }

void addBox(TriangleMesh& m, const Eigen::Isometry3d& X, const Eigen::Vector3d& size) {
  const int b = static_cast<int>(m.vertices.size());
  const Eigen::Vector3d h = 0.5 * size;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back(X *
                         Eigen::Vector3d((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z()));
  // Faces counter-clockwise seen from outside.
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) addTri(m, b + t[0], b + t[1], b + t[2]);
}

void addCylinder(TriangleMesh& m, const Eigen::Isometry3d& X, double r, double len, int seg = 20) {
  const int b = static_cast<int>(m.vertices.size());
  for (int i = 0; i < seg; ++i) {
    const double a = 2.0 * kPi * i / seg;
    m.vertices.push_back(X * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), -0.5 * len));
    m.vertices.push_back(X * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.5 * len));
  }
  const int bot = static_cast<int>(m.vertices.size());
  m.vertices.push_back(X * Eigen::Vector3d(0, 0, -0.5 * len));
  m.vertices.push_back(X * Eigen::Vector3d(0, 0, 0.5 * len));
  for (int i = 0; i < seg; ++i) {
    const int j = (i + 1) % seg;
    const int l0 = b + 2 * i, u0 = l0 + 1, l1 = b + 2 * j, u1 = l1 + 1;
    addTri(m, l0, l1, u1);
    addTri(m, l0, u1, u0);
    addTri(m, bot, l1, l0);
    addTri(m, bot + 1, u0, u1);
  }
}

void addSphere(TriangleMesh& m, const Eigen::Isometry3d& X, double r, int slices = 16, int stacks = 10) {
  const int b = static_cast<int>(m.vertices.size());
  m.vertices.push_back(X * Eigen::Vector3d(0, 0, r));
  for (int s = 1; s < stacks; ++s) {
    const double th = kPi * s / stacks;
    for (int i = 0; i < slices; ++i) {
      const double ph = 2.0 * kPi * i / slices;
      m.vertices.push_back(
          X * Eigen::Vector3d(r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th)));
    }
  }
  const int south = static_cast<int>(m.vertices.size());
  m.vertices.push_back(X * Eigen::Vector3d(0, 0, -r));
  auto ring = [&](int s, int i) { return b + 1 + (s - 1) * slices + (i % slices); };
  for (int i = 0; i < slices; ++i) addTri(m, b, ring(1, i), ring(1, i + 1));
  for (int s = 1; s < stacks - 1; ++s)
    for (int i = 0; i < slices; ++i) {
      addTri(m, ring(s, i), ring(s + 1, i), ring(s + 1, i + 1));
      addTri(m, ring(s, i), ring(s + 1, i + 1), ring(s, i + 1));
    }
  for (int i = 0; i < slices; ++i) addTri(m, south, ring(stacks - 1, i + 1), ring(stacks - 1, i));
}
}  // namespace

TriangleMesh posedHandMesh(const HandModel& hand, const HandPose& pose) {
  TriangleMesh mesh;
  for (const HandShape& s : posedHandShapes(hand, pose)) {
    switch (s.type) {
      case HandShape::Type::Box:
        addBox(mesh, s.X_WS, s.size);
        break;
      case HandShape::Type::Cylinder:
        addCylinder(mesh, s.X_WS, s.size.x(), s.size.y());
        break;
      case HandShape::Type::Sphere:
        addSphere(mesh, s.X_WS, s.size.x());
        break;
      case HandShape::Type::Mesh: {
        if (!s.mesh) break;
        const int b = static_cast<int>(mesh.vertices.size());
        for (const auto& v : s.mesh->vertices) mesh.vertices.push_back(s.X_WS * v);
        for (const auto& t : s.mesh->triangles) addTri(mesh, b + t[0], b + t[1], b + t[2]);
        break;
      }
    }
  }
  return mesh;
}

}  // namespace raygrasp

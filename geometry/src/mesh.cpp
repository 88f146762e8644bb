// Mesh validation, mass properties, PLY output and merging (no third-party library needed).
#include "raygrasp/geometry/mesh.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <unordered_map>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

namespace {
constexpr double kMaxCoordinate_m = 1e6;  // anything larger is a unit mistake or garbage

double meshScale(const TriangleMesh& mesh) {
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh.vertices) box.extend(v);
  return box.isEmpty() ? 0.0 : (box.max() - box.min()).norm();
}
}  // namespace

void validateMesh(const TriangleMesh& mesh, const std::string& what) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) {
    std::ostringstream os;
    os << what << ": empty mesh (expected vertices and triangles, found " << mesh.vertices.size() << " vertices and "
       << mesh.triangles.size() << " triangles)";
    throw InputError(os.str());
  }
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    if (!v.allFinite()) {
      std::ostringstream os;
      os << what << ": vertex " << i << " has a non-finite coordinate (expected finite metres)";
      throw InputError(os.str());
    }
    if (v.cwiseAbs().maxCoeff() > kMaxCoordinate_m) {
      std::ostringstream os;
      os << what << ": vertex " << i << " has |coordinate| " << v.cwiseAbs().maxCoeff()
         << " m (expected <= " << kMaxCoordinate_m << " m; wrong units?)";
      throw InputError(os.str());
    }
  }
  const int nv = static_cast<int>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= nv) {
        std::ostringstream os;
        os << what << ": triangle " << i << " has vertex index " << t[k] << " (expected 0.." << nv - 1 << ")";
        throw InputError(os.str());
      }
    }
  }
  double area = 0.0;
  for (const auto& t : mesh.triangles)
    area += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
  const double scale = meshScale(mesh);
  if (!(area > 1e-12 * scale * scale) || !(scale > 0.0)) {
    std::ostringstream os;
    os << what << ": mesh has no area (expected positive area, found " << area << " m^2)";
    throw InputError(os.str());
  }
  // Flat-only: every vertex on one plane (a single sheet cannot be grasped from two sides).
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& v : mesh.vertices) mean += v;
  mean /= static_cast<double>(mesh.vertices.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& v : mesh.vertices) cov += (v - mean) * (v - mean).transpose();
  cov /= static_cast<double>(mesh.vertices.size());
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  {
    // The normal of the least-squares plane is the eigenvector of the smallest eigenvalue.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    n = es.eigenvectors().col(0);
  }
  double max_off = 0.0;
  for (const auto& v : mesh.vertices) max_off = std::max(max_off, std::abs(n.dot(v - mean)));
  if (max_off <= 1e-9 * scale) {
    std::ostringstream os;
    os << what << ": mesh is flat (all vertices within " << max_off
       << " m of one plane; expected a solid or a curved surface)";
    throw InputError(os.str());
  }
}

MeshProperties computeMassProperties(const TriangleMesh& mesh) {
  MeshProperties p;
  if (mesh.vertices.empty()) return p;
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh.vertices) box.extend(v);
  p.bbox_min = box.min();
  p.bbox_max = box.max();

  // Closed: every directed edge (a,b) appears once and its reverse (b,a) once. Outgoing edges
  // are bucketed per vertex (counting sort), so the check is linear; a hash map of edges made
  // this the planner's slowest set-up step (bench_planner BM_SetupMassProperties).
  const std::size_t nv = mesh.vertices.size();
  std::vector<int> start(nv + 1, 0);
  bool closed = !mesh.triangles.empty();
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || static_cast<std::size_t>(t[k]) >= nv)
        closed = false;
      else
        ++start[t[k] + 1];
    }
  if (closed) {
    for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    std::vector<int> head(start.begin(), start.end() - 1), to(start[nv]);
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) to[head[t[k]]++] = t[(k + 1) % 3];
    auto count = [&](int a, int b) {
      return static_cast<int>(std::count(to.begin() + start[a], to.begin() + start[a + 1], b));
    };
    for (std::size_t a = 0; a < nv && closed; ++a)
      for (int e = start[a]; e < start[a + 1]; ++e)
        if (count(static_cast<int>(a), to[e]) != 1 || count(to[e], static_cast<int>(a)) != 1) {
          closed = false;
          break;
        }
  }
  p.closed = closed;

  Eigen::Vector3d area_moment = Eigen::Vector3d::Zero(), vol_moment = Eigen::Vector3d::Zero();
  double area = 0.0, volume = 0.0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d& a = mesh.vertices[t[0]];
    const Eigen::Vector3d& b = mesh.vertices[t[1]];
    const Eigen::Vector3d& c = mesh.vertices[t[2]];
    const double ai = 0.5 * (b - a).cross(c - a).norm();
    area += ai;
    area_moment += ai * (a + b + c) / 3.0;
    const double vi = a.dot(b.cross(c)) / 6.0;  // signed tetrahedron with the origin
    volume += vi;
    vol_moment += vi * (a + b + c) / 4.0;
  }
  p.area_m2 = area;
  p.volume_m3 = volume;
  const double scale = (box.max() - box.min()).norm();
  if (closed && std::abs(volume) > 1e-12 * scale * scale * scale) {
    p.center_of_mass = vol_moment / volume;
  } else if (area > 0.0) {
    p.center_of_mass = area_moment / area;
  } else {
    p.center_of_mass = box.center();
  }
  double r = 0.0;
  for (const auto& v : mesh.vertices) r = std::max(r, (v - p.center_of_mass).norm());
  p.max_radius_m = r;
  return p;
}

void writePly(const std::string& path, const TriangleMesh& mesh, const std::vector<Eigen::Vector3f>& rgb) {
  if (!rgb.empty() && rgb.size() != mesh.vertices.size()) {
    std::ostringstream os;
    os << path << ": " << rgb.size() << " colours for " << mesh.vertices.size()
       << " vertices (expected one per vertex or none)";
    throw InputError(os.str());
  }
  std::ostringstream head;
  head << "ply\nformat binary_little_endian 1.0\ncomment raygrasp\n"
       << "element vertex " << mesh.vertices.size() << "\n"
       << "property float x\nproperty float y\nproperty float z\n";
  if (!rgb.empty()) head << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  head << "element face " << mesh.triangles.size() << "\n"
       << "property list uchar int vertex_indices\nend_header\n";
  std::string out = head.str();
  const std::size_t vsize = 12 + (rgb.empty() ? 0 : 3);
  out.reserve(out.size() + mesh.vertices.size() * vsize + mesh.triangles.size() * 13);
  auto put = [&out](const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); };
  static_assert(sizeof(float) == 4 && sizeof(std::int32_t) == 4, "PLY needs 32-bit float/int");
  // x86/ARM little-endian hosts: the in-memory bytes are the file bytes.
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const float xyz[3] = {static_cast<float>(mesh.vertices[i].x()), static_cast<float>(mesh.vertices[i].y()),
                          static_cast<float>(mesh.vertices[i].z())};
    put(xyz, 12);
    if (!rgb.empty()) {
      unsigned char c[3];
      for (int k = 0; k < 3; ++k)
        c[k] = static_cast<unsigned char>(std::lround(std::clamp(rgb[i][k], 0.0f, 1.0f) * 255.0f));
      put(c, 3);
    }
  }
  for (const auto& t : mesh.triangles) {
    const unsigned char three = 3;
    put(&three, 1);
    const std::int32_t idx[3] = {t[0], t[1], t[2]};
    put(idx, 12);
  }
  writeFileAtomic(path, out);
}

TriangleMesh mergeMeshes(const std::vector<TriangleMesh>& parts) {
  TriangleMesh out;
  std::size_t nv = 0, nt = 0;
  for (const auto& p : parts) {
    nv += p.vertices.size();
    nt += p.triangles.size();
  }
  out.vertices.reserve(nv);
  out.triangles.reserve(nt);
  for (const auto& p : parts) {
    const int offset = static_cast<int>(out.vertices.size());
    out.vertices.insert(out.vertices.end(), p.vertices.begin(), p.vertices.end());
    for (const auto& t : p.triangles) out.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  }
  return out;
}

}  // namespace raygrasp

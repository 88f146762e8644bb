// loadMesh through Assimp: OBJ, PLY, STL, OFF (and whatever else Assimp reads), then welding,
// degenerate-triangle removal, validation and outward orientation of closed meshes; loadPlyPoints
// through the same reader.
#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <unordered_map>

#include "mesh_header_check.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/point_cloud.hpp"

namespace raygrasp {

namespace {

struct Vec3Hash {
  std::size_t operator()(const Eigen::Vector3d& v) const {
    std::size_t h = 1469598103934665603ull;
    for (int k = 0; k < 3; ++k) {
      const double x = v[k] == 0.0 ? 0.0 : v[k];  // +0 and -0 weld together
      std::size_t bits;
      static_assert(sizeof(bits) == sizeof(x), "64-bit size_t");
      std::memcpy(&bits, &x, sizeof(bits));
      h = (h ^ bits) * 1099511628211ull;
    }
    return h;
  }
};

void collect(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent, const std::string& path,
             std::vector<Eigen::Vector3d>* corners, std::vector<Eigen::Vector3i>* tris) {
  const aiMatrix4x4 X = parent * node->mTransformation;
  for (unsigned m = 0; m < node->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
    const int base = static_cast<int>(corners->size());
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D v = X * mesh->mVertices[i];
      corners->emplace_back(v.x, v.y, v.z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices < 3) continue;  // points and lines carry no surface
      for (unsigned k = 0; k < face.mNumIndices; ++k)
        if (face.mIndices[k] >= mesh->mNumVertices) {
          std::ostringstream os;
          os << path << ": face " << f << " has vertex index " << face.mIndices[k] << " (expected < "
             << mesh->mNumVertices << ")";
          throw InputError(os.str());
        }
      // Polygons as fans (0, k, k + 1): our own triangulation, see loadMesh.
      for (unsigned k = 1; k + 1 < face.mNumIndices; ++k)
        tris->push_back(Eigen::Vector3i(base + static_cast<int>(face.mIndices[0]),
                                        base + static_cast<int>(face.mIndices[k]),
                                        base + static_cast<int>(face.mIndices[k + 1])));
    }
  }
  for (unsigned c = 0; c < node->mNumChildren; ++c) collect(scene, node->mChildren[c], X, path, corners, tris);
}

}  // namespace

namespace {
TriangleMesh meshFromScene(Assimp::Importer& importer, const aiScene* scene, const std::string& path);

// COLLADA files keep their own axes: Assimp would rotate a Z_UP file into Y-up, which is not the
// convention of URDF meshes (ROS: z up; MoveIt's geometric_shapes and RViz keep the file's axes).
// The file's <unit> scale still applies (metres out).
void configureImporter(Assimp::Importer& importer) {
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
}

// Assimp's PLY reader skips line-end bytes ('\r', '\n', '\0', '\f') where the binary data
// begins, up to the next '\n' (assimp issue #5341): a binary PLY whose first vertex coordinate
// starts with such a byte (x = 0, or x = 0.02f: 0x0A first in little-endian order) loads
// shifted or fails. Such a file gets a one-byte property (a letter) in front of every instance
// of its first element, which the reader reads and ignores. Empty: no change needed (or the
// first element holds a list, which this does not rewrite: the file goes to Assimp as it is).
std::string plyWithSafeDataStart(const std::string& bytes) {
  if (bytes.compare(0, 3, "ply") != 0) return {};
  const std::string::size_type fmt = bytes.find("format binary");
  std::string::size_type end = bytes.find("end_header");
  if (fmt == std::string::npos || end == std::string::npos || fmt > end) return {};
  const std::string::size_type header_end = end;
  end += 10;
  if (end < bytes.size() && bytes[end] == '\r') ++end;
  if (end < bytes.size() && bytes[end] == '\n') ++end;
  if (end >= bytes.size()) return {};
  const char first = bytes[end];
  if (first != '\r' && first != '\n' && first != '\0' && first != '\f') return {};
  // The first element: its count and the bytes of one instance (scalar properties only).
  std::istringstream header(bytes.substr(0, header_end));
  std::string line, element_line;
  std::size_t count = 0, stride = 0;
  bool in_first = false;
  std::string::size_type first_property = std::string::npos, pos = 0;
  while (std::getline(header, line)) {
    const std::string::size_type line_start = pos;
    pos += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream t(line);
    std::string key;
    t >> key;
    if (key == "element") {
      if (in_first) break;
      std::string name;
      if (!(t >> name >> count)) return {};
      in_first = true;
    } else if (key == "property" && in_first) {
      std::string type;
      t >> type;
      const int bytes_of = detail::plyScalarBytes(type);
      if (bytes_of == 0) return {};  // a list (or an unknown type)
      if (first_property == std::string::npos) first_property = line_start;
      stride += static_cast<std::size_t>(bytes_of);
    }
  }
  if (first_property == std::string::npos || stride == 0 || end + count * stride > bytes.size()) return {};
  std::string out = bytes.substr(0, first_property);
  out += "property uchar raygrasp_pad\n";
  out.append(bytes, first_property, end - first_property);
  out.reserve(bytes.size() + count);
  for (std::size_t k = 0; k < count; ++k) {
    out += 'P';
    out.append(bytes, end + k * stride, stride);
  }
  out.append(bytes, end + count * stride, std::string::npos);
  return out;
}

std::string slurpFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}
}  // namespace

TriangleMesh loadMesh(const std::string& path) {
  {
    std::ifstream probe(path, std::ios::binary | std::ios::ate);
    if (!probe) throw InputError(path + ": cannot open mesh file (missing or unreadable)");
    if (probe.tellg() <= 0) throw InputError(path + ": empty file (expected an OBJ, PLY, STL or OFF mesh)");
  }
  detail::checkMeshHeaderSizes(path);
  {
    char head[3] = {0, 0, 0};
    std::ifstream probe(path, std::ios::binary);
    probe.read(head, 3);
    if (std::string(head, 3) == "ply") {
      const std::string fixed = plyWithSafeDataStart(slurpFile(path));
      if (!fixed.empty()) return loadMeshFromMemory(fixed, path);
    }
  }
  Assimp::Importer importer;
  configureImporter(importer);
  // No post-processing steps: Debian's Assimp is built with assertions on, and on malformed ASCII
  // PLY faces its triangulation step aborts the process (ai_assert, TriangulateProcess.cpp) and
  // its vertex joining dies with SIGBUS (both found by fuzz_mesh). collect() checks every index,
  // fans polygons into triangles, and loadMesh welds equal positions itself.
  return meshFromScene(importer, importer.ReadFile(path, 0), path);
}

PointCloud loadPlyPoints(const std::string& path) {
  {
    std::ifstream probe(path, std::ios::binary | std::ios::ate);
    if (!probe) throw InputError(path + ": cannot open PLY file (missing or unreadable)");
    if (probe.tellg() <= 0) throw InputError(path + ": empty file (expected a PLY point cloud)");
  }
  detail::checkMeshHeaderSizes(path);
  const std::string bytes = slurpFile(path);
  if (bytes.compare(0, 3, "ply") != 0) throw InputError(path + ": not a PLY file (no 'ply' magic)");
  const std::string fixed = plyWithSafeDataStart(bytes);
  const std::string& data = fixed.empty() ? bytes : fixed;
  Assimp::Importer importer;
  configureImporter(importer);
  // No post-processing (see loadMesh): the vertices as the file lists them.
  const aiScene* scene = importer.ReadFileFromMemory(data.data(), data.size(), 0, "ply");
  if (scene == nullptr) {
    std::string why = importer.GetErrorString();
    for (char& c : why)
      if (c == '\n' || c == '\r') c = ' ';
    throw InputError(path + ": not a readable PLY file (" + (why.empty() ? std::string("unknown error") : why) + ")");
  }
  PointCloud cloud;
  bool all_colour = true, all_normals = true;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    all_colour = all_colour && scene->mMeshes[m]->HasVertexColors(0);
    all_normals = all_normals && scene->mMeshes[m]->HasNormals();
  }
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D& v = mesh->mVertices[i];
      cloud.points.emplace_back(v.x, v.y, v.z);
      if (all_colour) {
        const aiColor4D& c = mesh->mColors[0][i];
        auto byte = [](float x) {
          return static_cast<std::uint8_t>(std::lround(std::min(1.0f, std::max(0.0f, x)) * 255.0f));
        };
        cloud.rgb.emplace_back(byte(c.r), byte(c.g), byte(c.b));
      }
      if (all_normals) cloud.normals.emplace_back(mesh->mNormals[i].x, mesh->mNormals[i].y, mesh->mNormals[i].z);
    }
  }
  if (cloud.points.empty()) throw InputError(path + ": PLY file has no vertex");
  cloud.width = static_cast<int>(cloud.points.size());
  cloud.height = 1;
  return cloud;
}

TriangleMesh loadMeshFromMemory(const std::string& bytes, const std::string& name) {
  if (bytes.empty()) throw InputError(name + ": empty mesh data");
  const std::string::size_type dot = name.rfind('.');
  const std::string hint = dot == std::string::npos ? std::string() : name.substr(dot + 1);
  const std::string fixed = plyWithSafeDataStart(bytes);
  const std::string& data = fixed.empty() ? bytes : fixed;
  Assimp::Importer importer;
  configureImporter(importer);
  return meshFromScene(importer, importer.ReadFileFromMemory(data.data(), data.size(), 0, hint.c_str()), name);
}

namespace {
TriangleMesh meshFromScene(Assimp::Importer& importer, const aiScene* scene, const std::string& path) {
  if (scene == nullptr) {
    std::string why = importer.GetErrorString();
    for (char& c : why)
      if (c == '\n' || c == '\r') c = ' ';
    throw InputError(path + ": not a readable mesh (" + (why.empty() ? std::string("unknown format") : why) + ")");
  }
  std::vector<Eigen::Vector3d> corners;
  std::vector<Eigen::Vector3i> raw;
  if (scene->mRootNode != nullptr) collect(scene, scene->mRootNode, aiMatrix4x4(), path, &corners, &raw);
  for (std::size_t i = 0; i < corners.size(); ++i) {
    if (!corners[i].allFinite()) {
      std::ostringstream os;
      os << path << ": vertex " << i << " has a non-finite coordinate (expected finite metres)";
      throw InputError(os.str());
    }
  }
  if (raw.empty()) throw InputError(path + ": no triangles (expected a surface mesh, found none)");

  // Weld exactly equal positions (UV seams and per-face STL vertices split the surface) and keep
  // only referenced vertices, so closedness and the max radius see the real surface.
  TriangleMesh mesh;
  std::unordered_map<Eigen::Vector3d, int, Vec3Hash> index_of;
  index_of.reserve(corners.size());
  std::vector<int> remap(corners.size(), -1);
  auto weld = [&](int i) {
    if (remap[i] >= 0) return remap[i];
    auto [it, inserted] = index_of.emplace(corners[i], static_cast<int>(mesh.vertices.size()));
    if (inserted) mesh.vertices.push_back(corners[i]);
    return remap[i] = it->second;
  };
  mesh.triangles.reserve(raw.size());
  for (const auto& t : raw) {
    const Eigen::Vector3d& a = corners[t[0]];
    const Eigen::Vector3d& b = corners[t[1]];
    const Eigen::Vector3d& c = corners[t[2]];
    if (!((b - a).cross(c - a).squaredNorm() > 0.0)) continue;  // degenerate: no area, no normal
    Eigen::Vector3i w(weld(t[0]), weld(t[1]), weld(t[2]));
    if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;
    mesh.triangles.push_back(w);
  }
  if (mesh.triangles.empty()) throw InputError(path + ": every triangle is degenerate (expected positive area)");
  validateMesh(mesh, path);

  // A closed mesh with negative volume is inside out: flip it so normals point outward.
  const MeshProperties props = computeMassProperties(mesh);
  if (props.closed && props.volume_m3 < 0.0)
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  return mesh;
}

}  // namespace

}  // namespace raygrasp

#pragma once
// Triangle meshes: the plain data type every module exchanges, plus loading, validation and
// mass properties. Units: metres.

#include <Eigen/Core>
#include <string>
#include <vector>

namespace raygrasp {

/// An indexed triangle mesh in metres. Triangles are counter-clockwise seen from outside, so the
/// face normal (v1-v0)x(v2-v0) points outward on a well-formed closed mesh.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

/// Mass properties of a mesh (see computeMassProperties).
struct MeshProperties {
  bool closed = false;  ///< every edge shared by exactly two triangles with opposite winding
  double area_m2 = 0.0;
  double volume_m3 = 0.0;                                    ///< signed volume (only meaningful when closed)
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();  ///< volume centroid if closed, else area centroid
  Eigen::Vector3d bbox_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d bbox_max = Eigen::Vector3d::Zero();
  double max_radius_m = 0.0;  ///< max distance from center_of_mass to a vertex (torque scale = 1/this)
};

/// Loads OBJ, PLY, STL or OFF (by content, through Assimp). Throws InputError naming the file and
/// the problem for missing/unreadable files, empty meshes, non-finite coordinates or broken
/// indices. Degenerate (zero-area) triangles are dropped; a mesh with no area left is refused.
TriangleMesh loadMesh(const std::string& path);

/// loadMesh on a file's bytes held in memory (the format from `name`'s extension, else by
/// content); `name` names the data in messages. For data the program ships (built-in hands).
TriangleMesh loadMeshFromMemory(const std::string& bytes, const std::string& name);

/// Throws InputError (prefixed with `what`) unless the mesh is non-empty, finite, index-valid and
/// has positive area.
void validateMesh(const TriangleMesh& mesh, const std::string& what = "mesh");

MeshProperties computeMassProperties(const TriangleMesh& mesh);

/// Writes a binary little-endian PLY atomically; optional per-vertex RGB colours (same size as
/// vertices, or empty).
void writePly(const std::string& path, const TriangleMesh& mesh, const std::vector<Eigen::Vector3f>& rgb = {});

/// Concatenates meshes (indices shifted).
TriangleMesh mergeMeshes(const std::vector<TriangleMesh>& parts);

}  // namespace raygrasp

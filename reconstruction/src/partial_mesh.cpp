// Partial meshes: OrganizedFastMesh on image windows, the viewpoint Delaunay triangulation of
// unorganized points.
#include "raygrasp/reconstruction/partial_mesh.hpp"

// PCL's templates are instantiated here from its headers (PCL_NO_PRECOMPILE) rather than taken
// from libpcl_segmentation / libpcl_features / libpcl_surface: those libraries hold thousands of
// precompiled instantiations whose relocations cost ~0.2 s at every start of the binary.
#define PCL_NO_PRECOMPILE
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/surface/organized_fast_mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_map>

#include "range_triangulation.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

void PartialMeshOptions::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw InputError(std::string("partial mesh options: ") + what);
  };
  need(triangle_pixel_size >= 1, "triangle_pixel_size must be >= 1");
  need(max_edge_a_m > 0 && max_edge_b >= 0 && max_edge_c_per_m >= 0, "max edge length terms must be >= 0 (a > 0)");
  need(shadow_angle_rad >= 0 && shadow_angle_rad < 1.5, "shadow_angle_rad in [0, 1.5)");
  need(smoothing_iterations >= 0 && smoothing_iterations <= 100, "smoothing_iterations in [0, 100]");
}

namespace {

// Keeps used vertices, orients every triangle toward the sensor and drops grazing (shadow) faces.
TriangleMesh compactAndOrient(const std::vector<Eigen::Vector3f>& points, const std::vector<pcl::Vertices>& polys,
                              const Eigen::Vector3d& sensor, double shadow_angle_rad) {
  TriangleMesh mesh;
  std::unordered_map<std::uint32_t, int> remap;
  const double min_sin = std::sin(shadow_angle_rad);
  auto vertex = [&](std::uint32_t i) {
    auto it = remap.find(i);
    if (it != remap.end()) return it->second;
    const int k = static_cast<int>(mesh.vertices.size());
    mesh.vertices.push_back(points[i].cast<double>());
    remap.emplace(i, k);
    return k;
  };
  for (const auto& poly : polys) {
    if (poly.vertices.size() != 3) continue;
    const std::uint32_t a = poly.vertices[0], b = poly.vertices[1], c = poly.vertices[2];
    if (a >= points.size() || b >= points.size() || c >= points.size()) continue;
    const Eigen::Vector3d pa = points[a].cast<double>(), pb = points[b].cast<double>(), pc = points[c].cast<double>();
    if (!(pa.allFinite() && pb.allFinite() && pc.allFinite())) continue;
    const Eigen::Vector3d nrm = (pb - pa).cross(pc - pa);
    const double len = nrm.norm();
    if (!(len > 1e-14)) continue;
    const Eigen::Vector3d to_sensor = (sensor - (pa + pb + pc) / 3.0).normalized();
    const double cosang = nrm.dot(to_sensor) / len;
    if (std::abs(cosang) < min_sin) continue;  // face seen edge-on: a depth-discontinuity shadow
    const int ia = vertex(a), ib = vertex(b), ic = vertex(c);
    if (cosang > 0)
      mesh.triangles.emplace_back(ia, ib, ic);
    else
      mesh.triangles.emplace_back(ia, ic, ib);
  }
  return mesh;
}

}  // namespace

namespace {
TriangleMesh buildRawPartialMesh(const PointCloud& cloud, const PartialMeshOptions& opt);

// Taubin's lambda|mu smoothing (SIGGRAPH 1995): a shrinking umbrella step then an inflating one,
// a low-pass filter on the vertex positions that removes sensor noise without shrinking the
// surface. Boundary vertices move along their boundary neighbours only, so the silhouette stays.
void taubinSmooth(TriangleMesh* mesh, int iterations) {
  if (iterations <= 0 || mesh->triangles.empty()) return;
  const std::size_t n = mesh->vertices.size();
  std::map<std::pair<int, int>, int> edge_use;
  for (const auto& t : mesh->triangles)
    for (int k = 0; k < 3; ++k) ++edge_use[{std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])}];
  std::vector<std::vector<int>> all(n), boundary(n);
  for (const auto& [e, uses] : edge_use) {
    all[e.first].push_back(e.second);
    all[e.second].push_back(e.first);
    if (uses == 1) {
      boundary[e.first].push_back(e.second);
      boundary[e.second].push_back(e.first);
    }
  }
  std::vector<Eigen::Vector3d> next(n);
  for (int it = 0; it < iterations; ++it)
    for (const double f : {0.5, -0.53}) {
      for (std::size_t i = 0; i < n; ++i) {
        const std::vector<int>& nb = boundary[i].empty() ? all[i] : boundary[i];
        next[i] = mesh->vertices[i];
        if (nb.empty()) continue;
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (int j : nb) c += mesh->vertices[j];
        next[i] += f * (c / static_cast<double>(nb.size()) - mesh->vertices[i]);
      }
      mesh->vertices.swap(next);
    }
}

}  // namespace

TriangleMesh buildPartialMesh(const PointCloud& cloud, const PartialMeshOptions& opt) {
  TriangleMesh mesh = buildRawPartialMesh(cloud, opt);
  taubinSmooth(&mesh, opt.smoothing_iterations);
  return mesh;
}

namespace {
TriangleMesh buildRawPartialMesh(const PointCloud& cloud, const PartialMeshOptions& opt) {
  opt.validate();
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  const Eigen::Vector3d sensor = cloud.sensor_origin;
  int finite = 0;
  for (const auto& p : cloud.points) finite += p.allFinite() ? 1 : 0;
  if (finite < 3) return {};

  std::vector<pcl::Vertices> polys;
  if (cloud.organized() && cloud.width >= 2) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
    pc->width = static_cast<std::uint32_t>(cloud.width);
    pc->height = static_cast<std::uint32_t>(cloud.height);
    pc->is_dense = false;
    pc->points.resize(cloud.points.size());
    for (std::size_t i = 0; i < cloud.points.size(); ++i) (*pc)[i].getVector3fMap() = cloud.points[i];
    pcl::OrganizedFastMesh<pcl::PointXYZ> ofm;
    ofm.setTrianglePixelSize(opt.triangle_pixel_size);
    ofm.setTriangulationType(pcl::OrganizedFastMesh<pcl::PointXYZ>::TRIANGLE_ADAPTIVE_CUT);
    // Note: in PCL 1.13 a set max edge length overrides the edge-angle shadow test inside
    // OrganizedFastMesh, so the shadow test is done on the faces in compactAndOrient instead.
    ofm.setMaxEdgeLength(static_cast<float>(opt.max_edge_a_m), static_cast<float>(opt.max_edge_b),
                         static_cast<float>(opt.max_edge_c_per_m));
    ofm.storeShadowedFaces(false);
    ofm.setViewpoint(sensor.cast<float>());
    ofm.setInputCloud(pc);
    ofm.reconstruct(polys);
    return compactAndOrient(cloud.points, polys, sensor, opt.shadow_angle_rad);
  }

  // Unorganized: one view sees a 2.5-D surface, so the Delaunay triangulation of the points in the
  // sensor's image plane is what the organized grid gives OrganizedFastMesh. Its triangles that
  // bridge a depth discontinuity go: an edge longer than the organized rule allows at the
  // nearest vertex's range, and than 3 times the median edge (scattered points can be sparser
  // than a pixel grid), or a face grazing the viewing ray (compactAndOrient).
  const std::vector<std::array<int, 3>> tris =
      detail::viewpointDelaunay(cloud.points, sensor, cloud.sensor_orientation);
  std::vector<double> edges;
  edges.reserve(3 * tris.size());
  for (const auto& t : tris)
    for (int j = 0; j < 3; ++j) edges.push_back((cloud.points[t[j]] - cloud.points[t[(j + 1) % 3]]).norm());
  if (edges.empty()) return {};
  std::nth_element(edges.begin(), edges.begin() + edges.size() / 2, edges.end());
  const double spacing_limit = 3.0 * edges[edges.size() / 2];
  for (const auto& t : tris) {
    double r = std::numeric_limits<double>::infinity(), longest = 0.0;
    for (int j = 0; j < 3; ++j) {
      r = std::min(r, (cloud.points[t[j]].cast<double>() - sensor).norm());
      longest = std::max(longest, static_cast<double>((cloud.points[t[j]] - cloud.points[t[(j + 1) % 3]]).norm()));
    }
    const double organized_limit = opt.max_edge_a_m + opt.max_edge_b * r + opt.max_edge_c_per_m * r * r;
    if (longest > std::max(organized_limit, spacing_limit)) continue;
    pcl::Vertices v;
    v.vertices = {t[0], t[1], t[2]};
    polys.push_back(std::move(v));
  }
  return compactAndOrient(cloud.points, polys, sensor, opt.shadow_angle_rad);
}

}  // namespace

}  // namespace raygrasp

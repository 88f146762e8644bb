// Virtual depth camera: one Embree ray per pixel against the mesh, an optional table plane,
// depth-dependent Gaussian noise and disparity quantisation.
#include "raygrasp/perception/synthetic_scan.hpp"

#include <cmath>
#include <limits>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/random.hpp"
#include "raygrasp/geometry/raycast.hpp"

namespace raygrasp {

void SyntheticScanOptions::validate() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("synthetic scan: " + what);
  };
  need(camera.width >= 2 && camera.height >= 2 && camera.width <= 8192 && camera.height <= 8192,
       "camera size must be 2..8192 pixels");
  need(camera.fx > 0 && camera.fy > 0 && std::isfinite(camera.cx) && std::isfinite(camera.cy),
       "camera fx, fy must be > 0");
  need(noise_sigma_m >= 0 && noise_sigma_m <= 1 && std::isfinite(noise_sigma_m),
       "noise sigma must be in [0, 1] m, found " + std::to_string(noise_sigma_m));
  need(baseline_m > 0 && disparity_subpixel > 0, "baseline and disparity subpixel must be > 0");
  need(table_half_size_m > 0 && max_range_m > 0, "table size and max range must be > 0");
}

SyntheticScan renderSyntheticScan(const TriangleMesh& mesh_O, const SyntheticView& view,
                                  const SyntheticScanOptions& opt, std::vector<int>* triangle_of_pixel) {
  opt.validate();
  validateMesh(mesh_O, "synthetic scan mesh");
  // The distance bound is the mesh-coordinate bound: a farther camera overflows Embree's float
  // rays (its ray.valid() assertion aborts the process).
  if (!(view.distance_m > 0) || !(view.distance_m <= 1e6) || !std::isfinite(view.azimuth_rad) ||
      !std::isfinite(view.elevation_rad) || std::abs(view.elevation_rad) >= M_PI / 2 - 1e-3)
    throw InputError("synthetic scan view: need 0 < distance <= 1e6 m and |elevation| < 90 degrees");
  const MeshProperties props = computeMassProperties(mesh_O);
  const Eigen::Vector3d target = 0.5 * (props.bbox_min + props.bbox_max);
  const double ce = std::cos(view.elevation_rad);
  const Eigen::Vector3d eye =
      target + view.distance_m * Eigen::Vector3d(ce * std::cos(view.azimuth_rad), ce * std::sin(view.azimuth_rad),
                                                 std::sin(view.elevation_rad));
  // Sensor frame in O: z toward the target, x right, y down (image up = +z of O).
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R_OS;
  R_OS << x, y, z;
  Eigen::Isometry3d X_OS = Eigen::Isometry3d::Identity();
  X_OS.linear() = R_OS;
  X_OS.translation() = eye;

  SyntheticScan out;
  out.X_SO = X_OS.inverse();
  const double table_z = props.bbox_min.z();
  if (opt.table) {
    // Plane z = table_z in O, normal +z, expressed in S.
    const Eigen::Vector3d n_S = R_OS.transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d p_S = out.X_SO * Eigen::Vector3d(target.x(), target.y(), table_z);
    out.table_S = Plane{n_S, n_S.dot(p_S)};
  }

  const CameraIntrinsics& k = opt.camera;
  PointCloud& cloud = out.cloud;
  cloud.width = k.width;
  cloud.height = k.height;
  cloud.points.assign(static_cast<std::size_t>(k.width) * k.height,
                      Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  if (triangle_of_pixel) triangle_of_pixel->assign(cloud.points.size(), -1);
  RayCaster caster(mesh_O);
  SplitMix64 rng(opt.seed);  // the same noise with every standard library (geometry/random.hpp)
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d d_S((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);  // z = 1: t is depth per unit
      const Eigen::Vector3d dir_O = (R_OS * d_S).normalized();
      double t = std::numeric_limits<double>::infinity();
      bool object = false;
      RayHit hit;
      if (caster.firstHit(eye, dir_O, &hit, 0.0, opt.max_range_m)) {
        t = hit.t;
        object = true;
      }
      if (opt.table && dir_O.z() < -1e-9) {
        const double tt = (table_z - eye.z()) / dir_O.z();
        const Eigen::Vector3d q = eye + tt * dir_O;
        if (tt > 0 && tt < t && std::abs(q.x() - target.x()) <= opt.table_half_size_m &&
            std::abs(q.y() - target.y()) <= opt.table_half_size_m) {
          t = tt;
          object = false;
        }
      }
      if (!std::isfinite(t) || t > opt.max_range_m) continue;
      const double norm_d = d_S.norm();
      double depth = t / norm_d;  // z in S
      if (opt.noise_sigma_m > 0) {
        depth += opt.noise_sigma_m * depth * depth * rng.normal();
        const double disparity = k.fx * opt.baseline_m / depth;
        const double dq = std::round(disparity * opt.disparity_subpixel) / opt.disparity_subpixel;
        if (!(dq > 0)) continue;
        depth = k.fx * opt.baseline_m / dq;
      }
      if (!(depth > 0)) continue;
      cloud.points[static_cast<std::size_t>(v) * k.width + u] = (d_S * depth).cast<float>();
      if (object) {
        ++out.object_pixels;
        if (triangle_of_pixel) (*triangle_of_pixel)[static_cast<std::size_t>(v) * k.width + u] = hit.triangle;
      }
    }
  }
  return out;
}

}  // namespace raygrasp

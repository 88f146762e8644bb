// Local quadric fits over a point set (surface_fit.hpp).
#include "raygrasp/reconstruction/surface_fit.hpp"

// PCL's k-d tree compiled from its headers (as partial_mesh.cpp: no precompiled instantiations).
#define PCL_NO_PRECOMPILE
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace raygrasp {

struct PointSurface::Impl {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  std::vector<Eigen::Vector3d> points;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
};

PointSurface::PointSurface(const std::vector<Eigen::Vector3d>& points) : impl_(std::make_unique<Impl>()) {
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) continue;
    impl_->points.push_back(p);
    impl_->cloud->push_back(
        pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
  }
  if (!impl_->cloud->empty()) impl_->tree.setInputCloud(impl_->cloud);
}

PointSurface::~PointSurface() = default;

std::size_t PointSurface::size() const { return impl_->points.size(); }

double PointSurface::nearestDistance(const Eigen::Vector3d& p) const {
  if (impl_->points.empty() || !p.allFinite()) return std::numeric_limits<double>::infinity();
  std::vector<int> idx(1);
  std::vector<float> d2(1);
  const pcl::PointXYZ q(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  if (impl_->tree.nearestKSearch(q, 1, idx, d2) < 1) return std::numeric_limits<double>::infinity();
  // The distance in double from the stored point (the tree's is in float).
  return (impl_->points[idx[0]] - p).norm();
}

LocalSurfaceFit PointSurface::fit(const Eigen::Vector3d& p, const Eigen::Vector3d& hint, double radius_m) const {
  LocalSurfaceFit out;
  if (impl_->points.empty() || !(radius_m > 0) || !p.allFinite()) return out;
  std::vector<int> idx;
  std::vector<float> d2;
  const pcl::PointXYZ q(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  impl_->tree.radiusSearch(q, radius_m, idx, d2);
  out.points = static_cast<int>(idx.size());
  if (out.points < kMinFitPoints) return out;
  // The points in index order: the sums do not depend on the tree's order of its answers.
  std::sort(idx.begin(), idx.end());
  const int n = static_cast<int>(idx.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i : idx) mean += impl_->points[i];
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i : idx) {
    const Eigen::Vector3d d = impl_->points[i] - mean;
    cov += d * d.transpose();
  }
  cov /= n;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);  // eigenvalues ascending
  // Points along a line (one scan row at a silhouette) or a single cluster define no surface.
  if (std::sqrt(std::max(0.0, es.eigenvalues()(1))) < radius_m / 5) return out;
  const Eigen::Vector3d w = es.eigenvectors().col(0).normalized();
  const Eigen::Vector3d u = es.eigenvectors().col(2).normalized();
  const Eigen::Vector3d v = w.cross(u);
  // z = a + b x + c y + d x^2 + e x y + f y^2 about p, coordinates scaled by the radius (a
  // well-conditioned system whatever the units).
  Eigen::MatrixXd A(n, 6);
  Eigen::VectorXd z(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d d = (impl_->points[idx[k]] - p) / radius_m;
    const double x = d.dot(u), y = d.dot(v);
    A.row(k) << 1.0, x, y, x * x, x * y, y * y;
    z(k) = d.dot(w);
  }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(z);
  if (!c.allFinite()) return out;
  Eigen::Vector3d nrm = (w - c(1) * u - c(2) * v).normalized();
  if (nrm.dot(hint) < 0) nrm = -nrm;
  out.valid = true;
  out.normal = nrm;
  out.rms_m = radius_m * std::sqrt((A * c - z).squaredNorm() / n);
  out.offset_m = radius_m * std::abs(c(0)) / std::sqrt(1.0 + c(1) * c(1) + c(2) * c(2));
  out.tilt_rad = std::atan((2.0 * out.rms_m + out.offset_m) / radius_m);
  return out;
}

}  // namespace raygrasp

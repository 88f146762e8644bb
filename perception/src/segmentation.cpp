// Table-top segmentation with PCL. Organized clouds are processed in the sensor frame (where the
// integral-image normals and the depth-dependent comparators expect z to be depth); results are
// returned in the scan frame.
#include "raygrasp/perception/segmentation.hpp"

// PCL's templates are instantiated here from its headers (PCL_NO_PRECOMPILE) rather than taken
// from libpcl_segmentation / libpcl_features / libpcl_surface: those libraries hold thousands of
// precompiled instantiations whose relocations cost ~0.2 s at every start of the binary.
#define PCL_NO_PRECOMPILE
#include <pcl/console/print.h>
#include <pcl/features/integral_image_normal.h>
#include <pcl/features/normal_3d.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/euclidean_cluster_comparator.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/organized_connected_component_segmentation.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

void SegmentationOptions::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw InputError(std::string("segmentation options: ") + what);
  };
  need(min_range_m >= 0 && max_range_m > min_range_m && std::isfinite(max_range_m), "need 0 <= min_range_m < max_range_m");
  need(normal_max_depth_change > 0, "normal_max_depth_change must be > 0");
  need(normal_smoothing_px >= 1, "normal_smoothing_px must be >= 1");
  need(normal_k >= 3, "normal_k must be >= 3");
  need(plane_min_inliers >= 3, "plane_min_inliers must be >= 3");
  need(plane_angular_threshold_rad > 0 && plane_angular_threshold_rad < 1.6, "plane_angular_threshold_rad in (0, pi/2)");
  need(plane_distance_threshold_m > 0, "plane_distance_threshold_m must be > 0");
  need(ransac_iterations >= 1, "ransac_iterations must be >= 1");
  need(min_height_m >= 0 && max_height_m > min_height_m, "need 0 <= min_height_m < max_height_m");
  need(cluster_tolerance_m > 0, "cluster_tolerance_m must be > 0");
  need(min_object_points >= 1 && max_object_points >= min_object_points, "need 1 <= min_object_points <= max_object_points");
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Normals = pcl::PointCloud<pcl::Normal>;

struct Hull2 {
  std::vector<Eigen::Vector2d> ccw;  // counter-clockwise hull vertices
  bool contains(const Eigen::Vector2d& p, double margin) const {
    if (ccw.size() < 3) return false;
    for (std::size_t i = 0; i < ccw.size(); ++i) {
      const Eigen::Vector2d a = ccw[i], b = ccw[(i + 1) % ccw.size()];
      const Eigen::Vector2d e = b - a;
      const double cross = e.x() * (p - a).y() - e.y() * (p - a).x();
      if (cross < -margin * e.norm()) return false;
    }
    return true;
  }
};

// Andrew's monotone chain.
Hull2 convexHull(std::vector<Eigen::Vector2d> pts) {
  Hull2 h;
  if (pts.size() < 3) return h;
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  std::vector<Eigen::Vector2d> out(2 * pts.size());
  std::size_t k = 0;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(out[k - 2], out[k - 1], pts[i]) <= 0) --k;
    out[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(out[k - 2], out[k - 1], pts[i - 1]) <= 0) --k;
    out[k++] = pts[i - 1];
  }
  out.resize(k - 1);
  h.ccw = out;
  return h;
}

void planeBasis(const Eigen::Vector3d& n, Eigen::Vector3d* e1, Eigen::Vector3d* e2) {
  *e1 = n.unitOrthogonal();
  *e2 = n.cross(*e1);
}

// The plane a x + b y + c z + e = 0 of frame S, oriented toward the sensor.
Plane orientPlane(const Eigen::Vector3d& abc, double e, const Eigen::Vector3d& sensor) {
  const Plane p = Plane::fromCoefficients(abc.x(), abc.y(), abc.z(), e);
  return p.signedDistance(sensor) < 0 ? p.flipped() : p;
}

}  // namespace

SceneSegmentation segmentScene(const PointCloud& scan, const SegmentationOptions& opt) {
  opt.validate();
  if (scan.points.empty()) throw InputError("scan: the cloud is empty");
  if (static_cast<std::size_t>(scan.width) * static_cast<std::size_t>(scan.height) != scan.points.size())
    throw InputError("scan: width*height != number of points");
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);

  const Eigen::Matrix3d R_WS = scan.sensor_orientation.normalized().toRotationMatrix();
  const Eigen::Vector3d o_W = scan.sensor_origin;
  const std::size_t n = scan.points.size();

  SceneSegmentation result;
  result.cloud = scan;
  result.cloud.normals.assign(n, Eigen::Vector3f::Constant(kNaN));

  // Crop, and the points in the sensor frame.
  Cloud::Ptr cloud_S(new Cloud);
  cloud_S->width = static_cast<std::uint32_t>(scan.width);
  cloud_S->height = static_cast<std::uint32_t>(scan.height);
  cloud_S->is_dense = false;
  cloud_S->points.resize(n);
  const Eigen::Matrix3f R_SW = R_WS.transpose().cast<float>();
  const Eigen::Vector3f o_Wf = o_W.cast<float>();
  int finite = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3f& p = result.cloud.points[i];
    bool keep = p.allFinite();
    if (keep) {
      const float r = (p - o_Wf).norm();
      keep = r >= opt.min_range_m && r <= opt.max_range_m;
    }
    if (!keep) {
      p.setConstant(kNaN);
      (*cloud_S)[i].getVector3fMap().setConstant(kNaN);
    } else {
      (*cloud_S)[i].getVector3fMap() = R_SW * (p - o_Wf);
      ++finite;
    }
  }
  result.finite_points = finite;
  if (finite == 0) throw InputError("scan: no finite point within the workspace (" + std::to_string(opt.min_range_m) +
                                    " .. " + std::to_string(opt.max_range_m) + " m from the sensor)");

  // Normals (sensor frame), oriented toward the sensor (the origin of S).
  Normals::Ptr normals_S(new Normals);
  std::vector<int> valid;  // unorganized: indices of finite points
  Cloud::Ptr compact(new Cloud);
  if (scan.organized()) {
    // PCL's integral-image normals read outside an image smaller than the smoothing window
    // (a 4 x 3 organized PCD crashed in computeFeatureFull).
    const int min_px = 2 * static_cast<int>(std::ceil(opt.normal_smoothing_px)) + 2;
    if (scan.width < min_px || scan.height < min_px)
      throw InputError("scan: organized image of " + std::to_string(scan.width) + " x " + std::to_string(scan.height) +
                       " pixels is smaller than the normal window (needs at least " + std::to_string(min_px) + " x " +
                       std::to_string(min_px) + ")");
    pcl::IntegralImageNormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setNormalEstimationMethod(ne.COVARIANCE_MATRIX);
    ne.setMaxDepthChangeFactor(static_cast<float>(opt.normal_max_depth_change));
    ne.setNormalSmoothingSize(static_cast<float>(opt.normal_smoothing_px));
    ne.setDepthDependentSmoothing(true);
    ne.setInputCloud(cloud_S);
    ne.compute(*normals_S);
  } else {
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite((*cloud_S)[i].x)) valid.push_back(static_cast<int>(i));
    compact->points.reserve(valid.size());
    for (int i : valid) compact->push_back((*cloud_S)[i]);
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    ne.setSearchMethod(tree);
    ne.setKSearch(std::min<int>(opt.normal_k, std::max<int>(3, static_cast<int>(valid.size()) - 1)));
    ne.setViewPoint(0.f, 0.f, 0.f);
    ne.setInputCloud(compact);
    Normals nc;
    if (valid.size() >= 3) ne.compute(nc);
    normals_S->points.assign(n, pcl::Normal(kNaN, kNaN, kNaN));
    normals_S->width = static_cast<std::uint32_t>(n);
    normals_S->height = 1;
    for (std::size_t k = 0; k < nc.size(); ++k) (*normals_S)[valid[k]] = nc[k];
  }
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3f nv = (*normals_S)[i].getNormalVector3fMap();
    const Eigen::Vector3f p = (*cloud_S)[i].getVector3fMap();
    if (!nv.allFinite() || !p.allFinite() || nv.squaredNorm() < 1e-12) continue;
    if (nv.dot(-p) < 0) nv = -nv;
    nv.normalize();
    (*normals_S)[i].getNormalVector3fMap() = nv;
    result.cloud.normals[i] = R_WS.cast<float>() * nv;
  }

  // Support plane (in S, then the scan frame).
  const Eigen::Vector3d o_S = Eigen::Vector3d::Zero();
  Plane plane_S;
  std::vector<int> plane_idx;
  if (scan.organized()) {
    pcl::OrganizedMultiPlaneSegmentation<pcl::PointXYZ, pcl::Normal, pcl::Label> mps;
    mps.setMinInliers(static_cast<unsigned>(opt.plane_min_inliers));
    mps.setAngularThreshold(opt.plane_angular_threshold_rad);
    mps.setDistanceThreshold(opt.plane_distance_threshold_m);
    mps.setInputNormals(normals_S);
    mps.setInputCloud(cloud_S);
    std::vector<pcl::ModelCoefficients> coeffs;
    std::vector<pcl::PointIndices> inliers;
    mps.segment(coeffs, inliers);
    std::size_t best = inliers.size();
    for (std::size_t k = 0; k < inliers.size(); ++k)
      if (best == inliers.size() || inliers[k].indices.size() > inliers[best].indices.size()) best = k;
    if (best < inliers.size() && coeffs[best].values.size() == 4) {
      const auto& c = coeffs[best].values;
      plane_S = orientPlane(Eigen::Vector3d(c[0], c[1], c[2]), c[3], o_S);
      plane_idx.assign(inliers[best].indices.begin(), inliers[best].indices.end());
    }
  } else if (compact->size() >= 3) {
    pcl::SACSegmentation<pcl::PointXYZ> sac;
    sac.setOptimizeCoefficients(true);
    sac.setModelType(pcl::SACMODEL_PLANE);
    sac.setMethodType(pcl::SAC_RANSAC);
    sac.setMaxIterations(opt.ransac_iterations);
    sac.setDistanceThreshold(opt.plane_distance_threshold_m);
    sac.setInputCloud(compact);
    pcl::ModelCoefficients c;
    pcl::PointIndices in;
    sac.segment(in, c);
    if (static_cast<int>(in.indices.size()) >= opt.plane_min_inliers && c.values.size() == 4) {
      plane_S = orientPlane(Eigen::Vector3d(c.values[0], c.values[1], c.values[2]), c.values[3], o_S);
      for (int k : in.indices) plane_idx.push_back(valid[k]);
    }
  }
  if (static_cast<int>(plane_idx.size()) < opt.plane_min_inliers) {
    result.note = "no supporting plane with >= " + std::to_string(opt.plane_min_inliers) + " points";
    return result;
  }
  result.plane_found = true;
  result.plane.normal = R_WS * plane_S.normal;
  result.plane.d = plane_S.d + result.plane.normal.dot(o_W);
  result.plane_inliers = static_cast<int>(plane_idx.size());
  result.plane_indices = plane_idx;

  // Points above the table (and above its hull).
  Eigen::Vector3d e1, e2;
  planeBasis(plane_S.normal, &e1, &e2);
  std::vector<Eigen::Vector2d> table2;
  const std::size_t hull_step = std::max<std::size_t>(1, plane_idx.size() / 20000);
  for (std::size_t k = 0; k < plane_idx.size(); k += hull_step) {
    const Eigen::Vector3d p = (*cloud_S)[plane_idx[k]].getVector3fMap().cast<double>();
    table2.emplace_back(e1.dot(p), e2.dot(p));
  }
  const Hull2 hull = convexHull(table2);
  std::vector<char> candidate(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f pf = (*cloud_S)[i].getVector3fMap();
    if (!pf.allFinite()) continue;
    const Eigen::Vector3d p = pf.cast<double>();
    const double h = plane_S.signedDistance(p);
    if (h < opt.min_height_m || h > opt.max_height_m) continue;
    if (opt.require_above_support && !hull.contains(Eigen::Vector2d(e1.dot(p), e2.dot(p)), 0.0)) continue;
    candidate[i] = 1;
  }

  // Connected components of the candidates.
  std::vector<std::vector<int>> clusters;
  if (scan.organized()) {
    pcl::PointCloud<pcl::Label>::Ptr labels(new pcl::PointCloud<pcl::Label>);
    labels->width = cloud_S->width;
    labels->height = cloud_S->height;
    labels->points.resize(n);
    for (std::size_t i = 0; i < n; ++i) (*labels)[i].label = candidate[i] ? 0u : 1u;
    auto comparator = std::make_shared<pcl::EuclideanClusterComparator<pcl::PointXYZ, pcl::Label>>();
    comparator->setInputCloud(cloud_S);
    comparator->setLabels(labels);
    // PCL 1.13 quirk: EuclideanClusterComparator joins two points only if BOTH labels are in the
    // "exclude" set (the set acts as an include list), so it gets the candidates' label.
    auto exclude = std::make_shared<std::set<std::uint32_t>>();
    exclude->insert(0u);
    comparator->setExcludeLabels(exclude);
    comparator->setDistanceThreshold(static_cast<float>(opt.cluster_tolerance_m), false);
    pcl::PointCloud<pcl::Label> out_labels;
    std::vector<pcl::PointIndices> comps;
    pcl::OrganizedConnectedComponentSegmentation<pcl::PointXYZ, pcl::Label> occs(comparator);
    occs.setInputCloud(cloud_S);
    occs.segment(out_labels, comps);
    for (auto& c : comps) {
      if (c.indices.empty() || !candidate[c.indices.front()]) continue;
      const int sz = static_cast<int>(c.indices.size());
      if (sz < opt.min_object_points || sz > opt.max_object_points) continue;
      clusters.emplace_back(c.indices.begin(), c.indices.end());
    }
  } else {
    Cloud::Ptr cand(new Cloud);
    std::vector<int> cand_idx;
    for (std::size_t i = 0; i < n; ++i)
      if (candidate[i]) {
        cand->push_back((*cloud_S)[i]);
        cand_idx.push_back(static_cast<int>(i));
      }
    if (!cand->empty()) {
      pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
      tree->setInputCloud(cand);
      pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
      ec.setClusterTolerance(opt.cluster_tolerance_m);
      ec.setMinClusterSize(opt.min_object_points);
      ec.setMaxClusterSize(opt.max_object_points);
      ec.setSearchMethod(tree);
      ec.setInputCloud(cand);
      std::vector<pcl::PointIndices> comps;
      ec.extract(comps);
      for (auto& c : comps) {
        std::vector<int> idx;
        for (int k : c.indices) idx.push_back(cand_idx[k]);
        clusters.push_back(std::move(idx));
      }
    }
  }
  std::sort(clusters.begin(), clusters.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });

  for (auto& idx : clusters) {
    std::sort(idx.begin(), idx.end());
    SegmentedObject obj;
    obj.id = static_cast<int>(result.objects.size());
    obj.indices = idx;
    obj.bbox.setEmpty();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int i : idx) {
      const Eigen::Vector3d p = result.cloud.points[i].cast<double>();
      obj.bbox.extend(p);
      sum += p;
    }
    obj.centroid = sum / static_cast<double>(idx.size());
    PointCloud& oc = obj.cloud;
    oc.sensor_origin = scan.sensor_origin;
    oc.sensor_orientation = scan.sensor_orientation;
    const bool has_rgb = scan.rgb.size() == n;
    if (scan.organized()) {
      int u0 = scan.width, v0 = scan.height, u1 = -1, v1 = -1;
      for (int i : idx) {
        const int u = i % scan.width, v = i / scan.width;
        u0 = std::min(u0, u);
        v0 = std::min(v0, v);
        u1 = std::max(u1, u);
        v1 = std::max(v1, v);
      }
      obj.window_u0 = u0;
      obj.window_v0 = v0;
      oc.width = u1 - u0 + 1;
      oc.height = v1 - v0 + 1;
      const std::size_t m = static_cast<std::size_t>(oc.width) * oc.height;
      oc.points.assign(m, Eigen::Vector3f::Constant(kNaN));
      oc.normals.assign(m, Eigen::Vector3f::Constant(kNaN));
      if (has_rgb) oc.rgb.assign(m, Eigen::Matrix<std::uint8_t, 3, 1>::Zero());
      for (int i : idx) {
        const int u = i % scan.width - u0, v = i / scan.width - v0;
        const std::size_t j = static_cast<std::size_t>(v) * oc.width + u;
        oc.points[j] = result.cloud.points[i];
        oc.normals[j] = result.cloud.normals[i];
        if (has_rgb) oc.rgb[j] = scan.rgb[i];
      }
      if (oc.height == 1) {  // keep a one-row window organized-looking only if it really is an image
        oc.height = 1;
      }
    } else {
      oc.width = static_cast<int>(idx.size());
      oc.height = 1;
      for (int i : idx) {
        oc.points.push_back(result.cloud.points[i]);
        oc.normals.push_back(result.cloud.normals[i]);
        if (has_rgb) oc.rgb.push_back(scan.rgb[i]);
      }
    }
    result.objects.push_back(std::move(obj));
  }
  if (result.objects.empty()) result.note = "no object above the supporting plane";
  return result;
}

}  // namespace raygrasp

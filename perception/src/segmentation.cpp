// Table-top segmentation with PCL (segmentation.hpp). Clouds are processed in the sensor frame
// (where the integral-image normals and the supervoxels' single-camera transform expect z to be
// depth); results are returned in the scan frame.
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
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/organized_multi_plane_segmentation.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/hull2d.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/perception/camera.hpp"
#include "supervoxel_lccp.hpp"

namespace raygrasp {

void SegmentationOptions::validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw InputError(std::string("segmentation options: ") + what);
  };
  need(min_range_m >= 0 && max_range_m > min_range_m && std::isfinite(max_range_m),
       "need 0 <= min_range_m < max_range_m");
  need(normal_max_depth_change > 0, "normal_max_depth_change must be > 0");
  need(normal_smoothing_px >= 1, "normal_smoothing_px must be >= 1");
  need(normal_k >= 3, "normal_k must be >= 3");
  need(plane_min_inliers >= 3, "plane_min_inliers must be >= 3");
  need(plane_angular_threshold_rad > 0 && plane_angular_threshold_rad < 1.6,
       "plane_angular_threshold_rad in (0, pi/2)");
  need(plane_distance_threshold_m > 0, "plane_distance_threshold_m must be > 0");
  need(ransac_iterations >= 1, "ransac_iterations must be >= 1");
  need(min_height_m >= 0 && max_height_m > min_height_m, "need 0 <= min_height_m < max_height_m");
  need(cluster_tolerance_m > 0, "cluster_tolerance_m must be > 0");
  need(min_object_points >= 1 && max_object_points >= min_object_points,
       "need 1 <= min_object_points <= max_object_points");
  need(voxel_resolution_m >= 0.001 && voxel_resolution_m <= 0.1, "voxel_resolution_m must be in [0.001, 0.1]");
  need(seed_resolution_m >= voxel_resolution_m && seed_resolution_m <= 1.0,
       "seed_resolution_m must be in [voxel_resolution_m, 1]");
  need(spatial_importance >= 0 && normal_importance >= 0 && std::isfinite(spatial_importance + normal_importance),
       "supervoxel importances must be finite and >= 0");
  need(concavity_tolerance_deg >= 0 && concavity_tolerance_deg <= 90, "concavity_tolerance_deg must be in [0, 90]");
  need(smoothness_threshold > 0 && std::isfinite(smoothness_threshold), "smoothness_threshold must be > 0");
  need(lccp_k_factor == 0 || lccp_k_factor == 1, "lccp_k_factor must be 0 or 1");
  need(min_segment_supervoxels >= 0, "min_segment_supervoxels must be >= 0");
  need(support_gap_m >= 0 && support_gap_m <= 0.1, "support_gap_m must be in [0, 0.1]");
  need(depth_discontinuity_ratio > 0 && depth_discontinuity_ratio <= 1, "depth_discontinuity_ratio must be in (0, 1]");
  need(floor_min_rise_m >= 0 && floor_min_rise_m <= min_height_m, "floor_min_rise_m must be in [0, min_height_m]");
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
using Cloud = pcl::PointCloud<pcl::PointXYZ>;
using Normals = pcl::PointCloud<pcl::Normal>;

void planeBasis(const Eigen::Vector3d& n, Eigen::Vector3d* e1, Eigen::Vector3d* e2) {
  *e1 = n.unitOrthogonal();
  *e2 = n.cross(*e1);
}

// The plane a x + b y + c z + e = 0 of frame S, oriented toward the sensor.
Plane orientPlane(const Eigen::Vector3d& abc, double e, const Eigen::Vector3d& sensor) {
  const Plane p = Plane::fromCoefficients(abc.x(), abc.y(), abc.z(), e);
  return p.signedDistance(sensor) < 0 ? p.flipped() : p;
}

// Stage 1: the workspace crop. Points outside [min_range, max_range] from the sensor become NaN
// in `cropped` (the scan frame); `cloud_S` holds the same points in the sensor frame.
int cropToSensorFrame(const PointCloud& scan, const SegmentationOptions& opt, PointCloud* cropped, Cloud* cloud_S) {
  const Eigen::Matrix3d R_WS = scan.sensor_orientation.normalized().toRotationMatrix();
  const std::size_t n = scan.points.size();
  cloud_S->width = static_cast<std::uint32_t>(scan.width);
  cloud_S->height = static_cast<std::uint32_t>(scan.height);
  cloud_S->is_dense = false;
  cloud_S->points.resize(n);
  const Eigen::Matrix3f R_SW = R_WS.transpose().cast<float>();
  const Eigen::Vector3f o_Wf = scan.sensor_origin.cast<float>();
  int finite = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3f& p = cropped->points[i];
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
  return finite;
}

// Stage 2: normals in the sensor frame, oriented toward the sensor (the origin of S); also
// written to `cropped->normals` in the scan frame. `valid` gets the finite points' indices and
// `compact` those points (unorganized clouds only).
void estimateNormals(const PointCloud& scan, const SegmentationOptions& opt, const Cloud::Ptr& cloud_S,
                     PointCloud* cropped, Normals* normals_S, std::vector<int>* valid, Cloud* compact) {
  const std::size_t n = scan.points.size();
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
      if (std::isfinite((*cloud_S)[i].x)) valid->push_back(static_cast<int>(i));
    compact->points.reserve(valid->size());
    for (int i : *valid) compact->push_back((*cloud_S)[i]);
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    ne.setSearchMethod(tree);
    ne.setKSearch(std::min<int>(opt.normal_k, std::max<int>(3, static_cast<int>(valid->size()) - 1)));
    ne.setViewPoint(0.f, 0.f, 0.f);
    Cloud::Ptr compact_ptr(new Cloud(*compact));
    ne.setInputCloud(compact_ptr);
    Normals nc;
    if (valid->size() >= 3) ne.compute(nc);
    normals_S->points.assign(n, pcl::Normal(kNaN, kNaN, kNaN));
    normals_S->width = static_cast<std::uint32_t>(n);
    normals_S->height = 1;
    for (std::size_t k = 0; k < nc.size(); ++k) (*normals_S)[(*valid)[k]] = nc[k];
  }
  const Eigen::Matrix3f R_WS = scan.sensor_orientation.normalized().toRotationMatrix().cast<float>();
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3f nv = (*normals_S)[i].getNormalVector3fMap();
    const Eigen::Vector3f p = (*cloud_S)[i].getVector3fMap();
    if (!nv.allFinite() || !p.allFinite() || nv.squaredNorm() < 1e-12) continue;
    if (nv.dot(-p) < 0) nv = -nv;
    nv.normalize();
    (*normals_S)[i].getNormalVector3fMap() = nv;
    cropped->normals[i] = R_WS * nv;
  }
}

// Stage 3: the support plane in S (the largest planar region of an organized cloud; RANSAC with
// PCL's fixed seed otherwise) and its inliers. False if none has plane_min_inliers points.
bool findSupportPlane(const PointCloud& scan, const SegmentationOptions& opt, const Cloud::Ptr& cloud_S,
                      const Normals::Ptr& normals_S, const std::vector<int>& valid, const Cloud& compact,
                      Plane* plane_S, std::vector<int>* plane_idx) {
  const Eigen::Vector3d o_S = Eigen::Vector3d::Zero();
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
      *plane_S = orientPlane(Eigen::Vector3d(c[0], c[1], c[2]), c[3], o_S);
      // OMPS returns connected planar regions: objects standing on the table cut it into several,
      // and the largest region alone would leave part of the table outside its extent. The table
      // is every point of that plane (within the distance threshold, normal within the angular
      // threshold), as RANSAC takes it, refitted by least squares.
      const double cos_max = std::cos(opt.plane_angular_threshold_rad);
      std::vector<int> all;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (std::size_t i = 0; i < cloud_S->size(); ++i) {
        const Eigen::Vector3f p = (*cloud_S)[i].getVector3fMap();
        const Eigen::Vector3f nv = (*normals_S)[i].getNormalVector3fMap();
        if (!p.allFinite() || !nv.allFinite()) continue;
        if (std::abs(plane_S->signedDistance(p.cast<double>())) > opt.plane_distance_threshold_m) continue;
        if (std::abs(nv.cast<double>().dot(plane_S->normal)) < cos_max) continue;
        all.push_back(static_cast<int>(i));
        mean += p.cast<double>();
      }
      if (all.size() >= inliers[best].indices.size()) {
        mean /= static_cast<double>(all.size());
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (int i : all) {
          const Eigen::Vector3d q = (*cloud_S)[i].getVector3fMap().cast<double>() - mean;
          cov += q * q.transpose();
        }
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
        const Eigen::Vector3d n = es.eigenvectors().col(0);
        *plane_S = orientPlane(n, -n.dot(mean), o_S);
        *plane_idx = std::move(all);
      } else {
        plane_idx->assign(inliers[best].indices.begin(), inliers[best].indices.end());
      }
    }
  } else if (compact.size() >= 3) {
    Cloud::Ptr compact_ptr(new Cloud(compact));
    pcl::SACSegmentation<pcl::PointXYZ> sac;
    sac.setOptimizeCoefficients(true);
    sac.setModelType(pcl::SACMODEL_PLANE);
    sac.setMethodType(pcl::SAC_RANSAC);
    sac.setMaxIterations(opt.ransac_iterations);
    sac.setDistanceThreshold(opt.plane_distance_threshold_m);
    sac.setInputCloud(compact_ptr);
    pcl::ModelCoefficients c;
    pcl::PointIndices in;
    sac.segment(in, c);
    if (static_cast<int>(in.indices.size()) >= opt.plane_min_inliers && c.values.size() == 4) {
      *plane_S = orientPlane(Eigen::Vector3d(c.values[0], c.values[1], c.values[2]), c.values[3], o_S);
      for (int k : in.indices) plane_idx->push_back(valid[k]);
    }
  }
  return static_cast<int>(plane_idx->size()) >= opt.plane_min_inliers;
}

// The object record of one segment: box, centroid and its points (an image window for organized
// scans, see SegmentedObject).
SegmentedObject makeObject(const PointCloud& scan, const PointCloud& cropped, std::vector<int> idx) {
  std::sort(idx.begin(), idx.end());
  SegmentedObject obj;
  obj.indices = idx;
  obj.bbox.setEmpty();
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i : idx) {
    const Eigen::Vector3d p = cropped.points[i].cast<double>();
    obj.bbox.extend(p);
    sum += p;
  }
  obj.centroid = sum / static_cast<double>(idx.size());
  PointCloud& oc = obj.cloud;
  oc.sensor_origin = scan.sensor_origin;
  oc.sensor_orientation = scan.sensor_orientation;
  const std::size_t n = scan.points.size();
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
      oc.points[j] = cropped.points[i];
      oc.normals[j] = cropped.normals[i];
      if (has_rgb) oc.rgb[j] = scan.rgb[i];
    }
  } else {
    oc.width = static_cast<int>(idx.size());
    oc.height = 1;
    for (int i : idx) {
      oc.points.push_back(cropped.points[i]);
      oc.normals.push_back(cropped.normals[i]);
      if (has_rgb) oc.rgb.push_back(scan.rgb[i]);
    }
  }
  return obj;
}

// A segment's height band above the table: robust lowest and highest heights (the k-th point
// from either end, k = 0.5 % of its points, so that a stray pixel moves neither).
struct Band {
  double low = 0, high = 0;
};

Band heightBand(const std::vector<int>& members, const std::vector<float>& height) {
  std::vector<float> h;
  h.reserve(members.size());
  for (int i : members) h.push_back(height[i]);
  Band b;
  if (h.empty()) return b;
  const std::size_t k = std::min(h.size() - 1, h.size() / 200);
  std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(k), h.end());
  b.low = h[k];
  std::nth_element(h.begin(), h.end() - 1 - static_cast<std::ptrdiff_t>(k), h.end());
  b.high = h[h.size() - 1 - k];
  return b;
}

// Segment `a` joins segment `into`: members and adjacency.
void absorb(Segments* seg, std::size_t a, std::size_t into) {
  auto& dst = seg->members[into];
  dst.insert(dst.end(), seg->members[a].begin(), seg->members[a].end());
  std::sort(dst.begin(), dst.end());
  seg->members[a].clear();
  for (std::size_t c : seg->neighbours[a]) {
    if (c == into) continue;
    seg->neighbours[c].erase(a);
    seg->neighbours[c].insert(into);
    seg->neighbours[into].insert(c);
  }
  seg->neighbours[into].erase(a);
  seg->neighbours[a].clear();
}

// The junction of two adjacent segments: the points of `a` within `reach` of some point of `b`,
// their centroid and mean normal. False if there are none.
struct Junction {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

bool junctionSide(const Cloud& cloud_S, const Normals& normals_S, const std::vector<int>& a, const std::vector<int>& b,
                  double reach, Junction* out) {
  auto key = [reach](const Eigen::Vector3f& p) {
    return std::array<long, 3>{static_cast<long>(std::floor(p.x() / reach)),
                               static_cast<long>(std::floor(p.y() / reach)),
                               static_cast<long>(std::floor(p.z() / reach))};
  };
  std::map<std::array<long, 3>, std::vector<int>> grid;  // b's points, cell = reach
  for (int i : b) grid[key(cloud_S[i].getVector3fMap())].push_back(i);
  std::size_t count = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
  const double r2 = reach * reach;
  for (int i : a) {
    const Eigen::Vector3f p = cloud_S[i].getVector3fMap();
    const Eigen::Vector3f nv = normals_S[i].getNormalVector3fMap();
    if (!nv.allFinite()) continue;
    const auto k = key(p);
    bool hit = false;
    for (long dx = -1; dx <= 1 && !hit; ++dx)
      for (long dy = -1; dy <= 1 && !hit; ++dy)
        for (long dz = -1; dz <= 1 && !hit; ++dz) {
          const auto it = grid.find({k[0] + dx, k[1] + dy, k[2] + dz});
          if (it == grid.end()) continue;
          for (int j : it->second)
            if ((cloud_S[j].getVector3fMap() - p).squaredNorm() <= r2) {
              hit = true;
              break;
            }
        }
    if (!hit) continue;
    c += p.cast<double>();
    n += nv.cast<double>();
    ++count;
  }
  if (count == 0 || n.norm() < 1e-9) return false;
  out->centroid = c / static_cast<double>(count);
  out->normal = n.normalized();
  return true;
}

// Whether segment `a` is seen past the edge of segment `b` rather than attached to it: across
// their boundary in the organized image (pixel pairs of 4-neighbours, one in each), the pairs
// where `a` lies behind `b` by more than `ratio` of the depth (b occludes a) outnumber the pairs
// that are depth-continuous. The inside of a container's far wall, seen over its front rim,
// meets the outer wall that way: along the rim it is hidden behind the front wall and touches it
// only at the rim's two ends; a handle or a piece of the same surface is attached along the
// boundary. False when the cloud has no image or the two share no image boundary (no evidence).
bool occludedBy(const Cloud& cloud_S, const std::vector<int>& owner, const std::vector<int>& members_a, std::size_t b,
                double ratio) {
  if (cloud_S.height <= 1) return false;
  const int w = static_cast<int>(cloud_S.width), h = static_cast<int>(cloud_S.height);
  const int ib = static_cast<int>(b);
  std::size_t continuous = 0, behind = 0;
  for (int i : members_a) {
    const int u = i % w, v = i / w;
    const float za = cloud_S[i].z;
    const int step[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& d : step) {
      const int uu = u + d[0], vv = v + d[1];
      if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
      const int j = vv * w + uu;
      if (owner[j] != ib) continue;
      const float zb = cloud_S[j].z;
      const double tol = ratio * std::min(za, zb);
      if (za > zb + tol)
        ++behind;
      else if (zb <= za + tol)
        ++continuous;
    }
  }
  return behind > continuous;
}

// Dropouts walked through past a lower edge: the shadow a depth camera leaves there spans a few
// pixels at table-top range.
constexpr int kLowerEdgeReachPx = 10;

struct LowerEdge {
  std::size_t on_b = 0, on_table = 0, on_other = 0;  ///< on_other: a segment other than a and b
};

// What the lower edge of segment `a` borders in the organized image (issue 16). From each pixel of
// `a` whose neighbour one pixel "down" (the image direction of -plane normal at that point, by the
// pinhole `cam`) is outside `a`, the first measured pixel in that direction outside `a` (dropouts,
// the shadow a depth camera leaves beside an edge, walked through up to `reach_px` pixels): in
// segment `b`, in another segment, in the table band (below `table_height`) or something else.
// Where the lower edge borders the table band, the unseen space behind it (along the camera's rays
// past `a`'s lowest seen points) reaches the table: an object whose bottom turns away from the
// camera (a can or a banana lying on the table, seen from above) shows its lowest point
// centimetres above the table and stands there out of sight. Where it borders a third segment,
// `a` is seen over or beside that one and its foot may stand behind it. A handle or a collar
// hangs on its body: its lower edge borders the body.
LowerEdge lowerEdge(const Cloud& cloud_S, const CameraIntrinsics& cam, const Plane& plane_S,
                    const std::vector<float>& height, const std::vector<int>& owner, const std::vector<int>& members_a,
                    std::size_t a, std::size_t b, double table_height, int reach_px) {
  LowerEdge e;
  const int w = static_cast<int>(cloud_S.width), h = static_cast<int>(cloud_S.height);
  const int ia = static_cast<int>(a), ib = static_cast<int>(b);
  for (int i : members_a) {
    const Eigen::Vector3d p = cloud_S[i].getVector3fMap().cast<double>();
    double u0, v0, u1, v1;
    if (!cam.project(p, &u0, &v0) || !cam.project(p - 0.01 * plane_S.normal, &u1, &v1)) continue;
    const double du = u1 - u0, dv = v1 - v0, len = std::hypot(du, dv);
    if (!(len > 1e-6)) continue;
    const int u = i % w, v = i / w;
    auto at = [&](int k) {
      const int uu = u + static_cast<int>(std::lround(k * du / len)),
                vv = v + static_cast<int>(std::lround(k * dv / len));
      return (uu < 0 || vv < 0 || uu >= w || vv >= h) ? -1 : vv * w + uu;
    };
    const int first = at(1);
    if (first < 0 || owner[first] == ia) continue;
    for (int k = 1; k <= reach_px; ++k) {
      const int j = at(k);
      if (j < 0) break;
      if (owner[j] == ia) continue;
      if (!std::isfinite(cloud_S[j].z)) continue;
      if (owner[j] == ib)
        ++e.on_b;
      else if (owner[j] >= 0)
        ++e.on_other;
      else if (std::isfinite(height[j]) && height[j] < table_height)
        ++e.on_table;
      break;  // the first measured pixel past the edge decides (anything else counts for neither)
    }
  }
  return e;
}

// Regions of the table band (heights below min_height_m) that the organized image shows enclosed
// by objects: connected (4-neighbours, depth-continuous within `ratio` of the depth), and every
// pixel around them finite and in a segment: no path to the table through table pixels, the
// image border, unmeasured pixels or a depth discontinuity. Seen over an object's rim, such a
// region is the object's floor (a bowl's or a box's inside bottom, as low as the table within a
// sensor's noise), not the table; OSD labels it a part of its own. A region must hold `min_points`
// pixels and rise `min_rise` above the table around it (the table seen through a gap or a
// handle's loop lies on the table's plane). In pixel order, deterministic.
std::vector<std::vector<int>> enclosedFloors(const Cloud& cloud_S, const std::vector<float>& height,
                                             const std::vector<int>& owner, double min_height, double ratio,
                                             int min_points, double min_rise) {
  std::vector<std::vector<int>> floors;
  if (cloud_S.height <= 1) return floors;
  const int w = static_cast<int>(cloud_S.width), h = static_cast<int>(cloud_S.height);
  const std::size_t n = cloud_S.size();
  // Unmeasured pixels (dropouts inside a region, shadows beside objects) are walked through:
  // a dropout inside a floor leaves it enclosed, a shadow reaching the table joins the table.
  auto unmeasured = [&](std::size_t i) { return !std::isfinite(cloud_S[i].z); };
  auto band = [&](std::size_t i) { return !unmeasured(i) && std::isfinite(height[i]) && height[i] < min_height; };
  std::vector<int> seen(n, 0);  // 1 + the seed of the region a pixel was walked from
  const int step[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  std::vector<int> region, queue;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (seen[seed] || !band(seed)) continue;
    region.clear();
    queue.assign(1, static_cast<int>(seed));
    const int id = static_cast<int>(seed) + 1;
    seen[seed] = id;
    bool enclosed = true;
    while (!queue.empty()) {
      const int i = queue.back();
      queue.pop_back();
      const bool measured = !unmeasured(i);
      if (measured) region.push_back(i);
      const int u = i % w, v = i / w;
      const float zi = cloud_S[i].z;
      for (const auto& d : step) {
        const int uu = u + d[0], vv = v + d[1];
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) {
          enclosed = false;
          continue;
        }
        const int j = vv * w + uu;
        if (unmeasured(j) || band(j)) {
          const float zj = cloud_S[j].z;
          if (measured && !unmeasured(j) && std::abs(zi - zj) > ratio * std::min(zi, zj)) {
            enclosed = false;  // a table-band pixel across a depth discontinuity
            continue;
          }
          if (!seen[j]) {
            seen[j] = id;
            queue.push_back(j);
          }
        } else if (owner[j] < 0) {
          enclosed = false;  // a measured pixel in no segment (beyond the height band)
        }
      }
    }
    if (!enclosed || static_cast<int>(region.size()) < min_points) continue;
    // Raised above the table around it: the region's median height against the median of the
    // table-band pixels in its image box grown by the box's size on each side (the plane's local
    // offset there), so the table seen through a gap or a handle's loop is not taken for a floor.
    int u0 = w, v0 = h, u1 = -1, v1 = -1;
    std::vector<float> inner;
    for (int i : region) {
      u0 = std::min(u0, i % w), u1 = std::max(u1, i % w);
      v0 = std::min(v0, i / w), v1 = std::max(v1, i / w);
      inner.push_back(height[i]);
    }
    const int gu = u1 - u0 + 1, gv = v1 - v0 + 1;
    std::vector<float> around;
    for (int v = std::max(0, v0 - gv); v <= std::min(h - 1, v1 + gv); ++v)
      for (int u = std::max(0, u0 - gu); u <= std::min(w - 1, u1 + gu); ++u) {
        const std::size_t j = static_cast<std::size_t>(v) * w + u;
        if (band(j) && seen[j] != id) around.push_back(height[j]);
      }
    if (around.size() < region.size()) continue;  // too little table around to compare with
    auto median = [](std::vector<float>* x) {
      std::nth_element(x->begin(), x->begin() + static_cast<std::ptrdiff_t>(x->size() / 2), x->end());
      return (*x)[x->size() / 2];
    };
    const float rise = median(&inner) - median(&around);
    if (rise < min_rise) continue;
    std::sort(region.begin(), region.end());
    floors.push_back(region);
  }
  return floors;
}

// Support reasoning over LCCP's segments (the support relations of Silberman et al., ECCV 2012;
// Jia et al., CVPR 2013). LCCP cuts at every concave edge, so one object whose surface turns
// concavely comes out in pieces: a mug's handle, the inside of its far wall seen over the rim, a
// bottle's collar under sensor noise. A rigid object on a table rests on the table or on top of
// another object; two rules join the pieces that do neither as separate objects would:
//   1. Hanging: a segment whose lowest point is more than support_gap_m above the table band
//      (min_height_m) does not stand on the table. If it is not on top of an adjacent segment
//      (its lowest point is below that neighbour's top), does not carry it (the neighbour's
//      lowest point is below its own top) and does not rise above it (its top is not above the
//      neighbour's), it hangs inside the neighbour's height band and is part of it, unless the
//      organized image shows it seen past the neighbour's edge (occludedBy: mostly behind it
//      across their boundary), not attached to it, or its lower edge borders the table band more
//      than the neighbour (lowerEdge: its foot may stand on the table out of sight), or borders
//      the table band and other segments more than the neighbour while their junction bends by a
//      right angle or more (junction normals pointing apart: two bodies side by side meet at a
//      crease, one surface cut by noise or a rim bends less; a can seen over a bottle, beside a
//      taller box, its foot hidden behind the bottle). An object behind another, foot hidden, is
//      mostly seen from over the front one's top, so it rises above it; the inside of a container
//      seen over its rim is hidden behind the front wall along their boundary: OSD (Richtsfeld et
//      al., IROS 2012) labels it a part of its own, as it does a bowl's inside.
//   2. Shallow stacking: a segment on top of an adjacent one is part of it when their junction
//      bends by less than twice LCCP's concavity tolerance (mean normals of the points of each
//      within seed_resolution_m of the other: averaging over the junction removes the noise that
//      made single supervoxel edges concave). An object resting on another meets its top face at
//      its own sides, a bend near 90 degrees; a bend of a few degrees is one surface's profile.
// Height comparisons between two segments allow twice support_gap_m (two noisy ends). Smallest
// segments first, repeated until none merges; of several candidates the largest neighbour takes
// the segment. Adjacency is LCCP's (supervoxels touching in the octree). `cam` is the organized
// image's pinhole fit (null without one: the lower-edge test has no evidence and rule 1 joins).
void mergeBySupport(const Cloud& cloud_S, const Normals& normals_S, const std::vector<float>& height,
                    const Plane& plane_S, const CameraIntrinsics* cam, const SegmentationOptions& opt, Segments* seg) {
  const std::size_t m = seg->members.size();
  std::vector<Band> band(m);
  for (std::size_t s = 0; s < m; ++s) band[s] = heightBand(seg->members[s], height);
  const double grounded = opt.min_height_m + opt.support_gap_m;
  const double pair_gap = 2 * opt.support_gap_m;
  const double cos_shallow = std::cos(std::min(90.0, 2 * opt.concavity_tolerance_deg) * kPi / 180.0);
  std::vector<int> owner(cloud_S.size(), -1);  // segment of each pixel (organized images)
  if (cloud_S.height > 1)
    for (std::size_t s = 0; s < m; ++s)
      for (int i : seg->members[s]) owner[i] = static_cast<int>(s);
  // Cosine of the bend across the junction of a and b (-1 without a junction).
  auto junctionCos = [&](std::size_t a, std::size_t b) {
    Junction ja, jb;
    if (!junctionSide(cloud_S, normals_S, seg->members[a], seg->members[b], opt.seed_resolution_m, &ja) ||
        !junctionSide(cloud_S, normals_S, seg->members[b], seg->members[a], opt.seed_resolution_m, &jb))
      return -1.0;
    return ja.normal.dot(jb.normal);
  };
  auto partOf = [&](std::size_t a, std::size_t b) {
    const bool on_top = band[a].low >= band[b].high - pair_gap;
    if (!on_top) {
      if (band[a].low <= grounded) return false;                 // stands on the table
      if (band[b].low >= band[a].high - pair_gap) return false;  // b is on top of a
      if (band[a].high > band[b].high + pair_gap) return false;  // rises above b
      if (occludedBy(cloud_S, owner, seg->members[a], b, opt.depth_discontinuity_ratio)) return false;
      if (cam) {  // its lower edge borders the table more than b: it may stand there, unseen
        const LowerEdge e = lowerEdge(cloud_S, *cam, plane_S, height, owner, seg->members[a], a, b, opt.min_height_m,
                                      kLowerEdgeReachPx);
        if (e.on_table > e.on_b) return false;
        if (e.on_table + e.on_other > e.on_b && junctionCos(a, b) <= 0) return false;
      }
      return true;  // hangs on b
    }
    return junctionCos(a, b) >= cos_shallow;
  };
  for (bool changed = true; changed;) {
    changed = false;
    std::vector<std::size_t> order;
    for (std::size_t s = 0; s < m; ++s)
      if (!seg->members[s].empty()) order.push_back(s);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return seg->members[a].size() < seg->members[b].size(); });
    for (std::size_t a : order) {
      if (seg->members[a].empty()) continue;
      std::size_t into = m;
      for (std::size_t b : seg->neighbours[a]) {
        if (b == a || seg->members[b].empty()) continue;
        if (into != m && seg->members[b].size() <= seg->members[into].size()) continue;
        if (partOf(a, b)) into = b;
      }
      if (into == m) continue;
      if (cloud_S.height > 1)
        for (int i : seg->members[a]) owner[i] = static_cast<int>(into);
      absorb(seg, a, into);
      band[into].low = std::min(band[into].low, band[a].low);
      band[into].high = std::max(band[into].high, band[a].high);
      changed = true;
    }
  }
}

// Objects standing on an object (issue 16): the support reasoning of the table, applied to a
// horizontal top face inside a segment. LCCP joins an object lying on a box's top face to the box
// wherever the object's underside curves away from the camera: there the two surfaces meet at a
// convex edge. A segment's top face is a set of at least min_object_points / 2 points whose
// normals lie within plane_angular_threshold_rad of the table's and whose heights lie within
// support_gap_m of one another, more than support_gap_m above the table band. The segment's points
// more than min_height_m above the face (its table band) are clustered (Euclidean, 2 x
// voxel_resolution_m: the supervoxel octree's adjacency); a cluster of at least min_object_points
// points of which most project, along the table's normal, into the face's convex hull stands on
// the face: it is an object of its own, as an object on the table is not part of the table. A box
// has nothing above its own top face; a bowl's rim and a mug's wall rise around their floor, not
// over it. The segment's remainder must keep min_object_points points. Faces from the densest
// window down; new segments are searched in turn (a stack of three). Deterministic: in member
// order.
void splitStacked(const Cloud& cloud_S, const Normals& normals_S, const std::vector<float>& height,
                  const Plane& plane_S, const SegmentationOptions& opt, Segments* seg) {
  const double cos_face = std::cos(opt.plane_angular_threshold_rad);
  const double grounded = opt.min_height_m + opt.support_gap_m;
  const std::size_t min_face = static_cast<std::size_t>(std::max(3, opt.min_object_points / 2));
  const std::size_t min_obj = static_cast<std::size_t>(opt.min_object_points);
  Eigen::Vector3d e1, e2;
  planeBasis(plane_S.normal, &e1, &e2);
  auto flat = [&](int i) {
    const Eigen::Vector3d p = cloud_S[i].getVector3fMap().cast<double>();
    return Eigen::Vector2d(e1.dot(p), e2.dot(p));
  };
  for (std::size_t s = 0; s < seg->members.size(); ++s) {
    if (seg->members[s].size() < 2 * min_obj) continue;
    // Candidate face points: horizontal normals above the table band, by height.
    std::vector<std::pair<float, int>> cand;
    for (int i : seg->members[s]) {
      const Eigen::Vector3f nv = normals_S[i].getNormalVector3fMap();
      if (!nv.allFinite() || !std::isfinite(height[i]) || height[i] <= grounded) continue;
      if (nv.cast<double>().dot(plane_S.normal) >= cos_face) cand.emplace_back(height[i], i);
    }
    std::sort(cand.begin(), cand.end());
    bool split = false;
    for (int attempt = 0; attempt < 4 && !split && cand.size() >= min_face; ++attempt) {
      // The densest window of heights 2 x support_gap_m wide.
      std::size_t best_lo = 0, best_n = 0;
      for (std::size_t lo = 0, hi = 0; lo < cand.size(); ++lo) {
        while (hi < cand.size() && cand[hi].first <= cand[lo].first + 2 * opt.support_gap_m) ++hi;
        if (hi - lo > best_n) best_n = hi - lo, best_lo = lo;
      }
      if (best_n < min_face) break;
      const float face_h = cand[best_lo + best_n / 2].first;
      std::vector<Eigen::Vector2d> face2;
      for (std::size_t k = best_lo; k < best_lo + best_n; ++k) face2.push_back(flat(cand[k].second));
      std::vector<Eigen::Vector2d> hull;
      for (int k : convexHull2d(face2)) hull.push_back(face2[k]);
      cand.erase(cand.begin() + static_cast<std::ptrdiff_t>(best_lo),
                 cand.begin() + static_cast<std::ptrdiff_t>(best_lo + best_n));
      std::vector<int> above;
      for (int i : seg->members[s])
        if (height[i] > face_h + opt.min_height_m) above.push_back(i);
      if (above.size() < min_obj || seg->members[s].size() - above.size() < min_obj) continue;
      Cloud::Ptr pts(new Cloud);
      pts->points.reserve(above.size());
      for (int i : above) pts->push_back(cloud_S[i]);
      pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
      tree->setInputCloud(pts);
      pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
      ec.setClusterTolerance(2 * opt.voxel_resolution_m);
      ec.setMinClusterSize(static_cast<int>(min_obj));
      ec.setMaxClusterSize(std::numeric_limits<int>::max());
      ec.setSearchMethod(tree);
      ec.setInputCloud(pts);
      std::vector<pcl::PointIndices> clusters;
      ec.extract(clusters);
      std::vector<char> moved(cloud_S.size(), 0);
      std::size_t moved_n = 0;
      std::vector<std::vector<int>> parts;
      for (const auto& c : clusters) {
        std::size_t in = 0;
        for (int k : c.indices) in += insideConvexPolygon(hull, flat(above[k]), 0.0);
        if (2 * in < c.indices.size()) continue;
        if (seg->members[s].size() - moved_n - c.indices.size() < min_obj) continue;
        std::vector<int> part;
        for (int k : c.indices) part.push_back(above[k]);
        std::sort(part.begin(), part.end());
        for (int i : part) moved[i] = 1;
        moved_n += part.size();
        parts.push_back(std::move(part));
      }
      if (parts.empty()) continue;
      std::vector<int> rest;
      for (int i : seg->members[s])
        if (!moved[i]) rest.push_back(i);
      seg->members[s] = std::move(rest);
      for (auto& part : parts) {
        seg->members.push_back(std::move(part));
        seg->neighbours.emplace_back(std::set<std::size_t>{s});
        seg->neighbours[s].insert(seg->members.size() - 1);
      }
      split = true;
    }
    if (split) --s;  // the remainder may carry another stack on another face
  }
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
  Cloud::Ptr cloud_S(new Cloud);
  result.finite_points = cropToSensorFrame(scan, opt, &result.cloud, cloud_S.get());
  if (result.finite_points == 0)
    throw InputError("scan: no finite point within the workspace (" + std::to_string(opt.min_range_m) + " .. " +
                     std::to_string(opt.max_range_m) + " m from the sensor)");

  Normals::Ptr normals_S(new Normals);
  std::vector<int> valid;
  Cloud compact;
  estimateNormals(scan, opt, cloud_S, &result.cloud, normals_S.get(), &valid, &compact);

  Plane plane_S;
  std::vector<int> plane_idx;
  if (!findSupportPlane(scan, opt, cloud_S, normals_S, valid, compact, &plane_S, &plane_idx)) {
    result.note = "no supporting plane with >= " + std::to_string(opt.plane_min_inliers) + " points";
    return result;
  }
  result.plane_found = true;
  result.plane.normal = R_WS * plane_S.normal;
  result.plane.d = plane_S.d + result.plane.normal.dot(o_W);
  result.plane_inliers = static_cast<int>(plane_idx.size());
  result.plane_indices = plane_idx;

  // The table's extent: the convex hull of its inliers in the plane.
  Eigen::Vector3d e1, e2;
  planeBasis(plane_S.normal, &e1, &e2);
  std::vector<Eigen::Vector2d> table2;
  const std::size_t hull_step = std::max<std::size_t>(1, plane_idx.size() / 20000);
  for (std::size_t k = 0; k < plane_idx.size(); k += hull_step) {
    const Eigen::Vector3d p = (*cloud_S)[plane_idx[k]].getVector3fMap().cast<double>();
    table2.emplace_back(e1.dot(p), e2.dot(p));
  }
  std::vector<Eigen::Vector2d> hull;
  for (int i : convexHull2d(table2)) hull.push_back(table2[i]);
  for (const Eigen::Vector2d& q : hull) {
    const Eigen::Vector3d p_S = q.x() * e1 + q.y() * e2 + plane_S.d * plane_S.normal;
    result.table_hull.push_back(R_WS * p_S + o_W);
  }

  // Everything in the height band is segmented, on the table or not.
  std::vector<int> above;
  std::vector<float> height(n, kNaN);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3f pf = (*cloud_S)[i].getVector3fMap();
    if (!pf.allFinite()) continue;
    const double h = plane_S.signedDistance(pf.cast<double>());
    height[i] = static_cast<float>(h);
    if (h >= opt.min_height_m && h <= opt.max_height_m) above.push_back(static_cast<int>(i));
  }
  std::vector<Eigen::Vector3f> above_S;
  above_S.reserve(above.size());
  for (int i : above) above_S.push_back((*cloud_S)[i].getVector3fMap());
  Segments segments = segmentSupervoxelsLccp(above_S, scan.organized(), opt);
  for (auto& members : segments.members)
    for (int& k : members) k = above[k];
  if (opt.support_merge) {
    CameraIntrinsics cam;
    const bool has_cam = scan.organized() && estimateIntrinsics(scan, &cam);
    mergeBySupport(*cloud_S, *normals_S, height, plane_S, has_cam ? &cam : nullptr, opt, &segments);
  }
  if (opt.split_stacked) splitStacked(*cloud_S, *normals_S, height, plane_S, opt, &segments);
  if (scan.organized() && opt.enclosed_floors) {
    std::vector<int> owner(n, -1);
    for (std::size_t s = 0; s < segments.members.size(); ++s)
      for (int i : segments.members[s]) owner[i] = static_cast<int>(s);
    for (auto& floor : enclosedFloors(*cloud_S, height, owner, opt.min_height_m, opt.depth_discontinuity_ratio,
                                      opt.min_object_points, opt.floor_min_rise_m)) {
      segments.members.push_back(std::move(floor));
      segments.neighbours.emplace_back();
    }
  }

  // A segment is on the table when most of its points project into the table's hull (the
  // ExtractPolygonalPrismData idiom, per segment): things beyond the table's edge are not. Its
  // foot need not be seen: an object behind another is often visible only above it.
  const std::size_t m = segments.members.size();
  std::vector<char> inside(m, 0);
  for (std::size_t s = 0; s < m; ++s) {
    const auto& idx = segments.members[s];
    std::size_t in = 0;
    for (int i : idx) {
      const Eigen::Vector3d p = (*cloud_S)[i].getVector3fMap().cast<double>();
      in += !opt.require_above_support || insideConvexPolygon(hull, Eigen::Vector2d(e1.dot(p), e2.dot(p)), 0.0);
    }
    inside[s] = !idx.empty() && 2 * in >= idx.size();
  }
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return segments.members[a].size() > segments.members[b].size();
  });
  for (std::size_t s : order) {
    const int size = static_cast<int>(segments.members[s].size());
    if (size < opt.min_object_points || size > opt.max_object_points) continue;
    SegmentedObject obj = makeObject(scan, result.cloud, segments.members[s]);
    if (inside[s]) {
      obj.id = static_cast<int>(result.objects.size());
      result.objects.push_back(std::move(obj));
    } else {
      OffTableSegment off;
      off.indices = std::move(obj.indices);
      off.bbox = obj.bbox;
      off.centroid = obj.centroid;
      off.reason = "outside the table's extent";
      result.off_table.push_back(std::move(off));
    }
  }
  if (result.objects.empty()) result.note = "no object above the supporting plane";
  return result;
}

}  // namespace raygrasp

// Supervoxels + LCCP (supervoxel_lccp.hpp). PCL's templates are instantiated from its headers
// (PCL_NO_PRECOMPILE), as in segmentation.cpp.
#include "supervoxel_lccp.hpp"

#define PCL_NO_PRECOMPILE
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <map>

// The point-wise sums PCL's supervoxels need for an x y z point (declared by
// supervoxel_clustering.hpp and defined in libpcl_segmentation, which this project does not link:
// its relocations alone cost ~1.8 s at every start of the binary, see perception/CMakeLists.txt).
template <>
void pcl::octree::OctreePointCloudAdjacencyContainer<pcl::PointXYZ, pcl::SupervoxelClustering<pcl::PointXYZ>::VoxelData>::addPoint(
    const pcl::PointXYZ& p) {
  ++num_points_;
  data_.xyz_ += p.getVector3fMap();
}

template <>
void pcl::octree::OctreePointCloudAdjacencyContainer<pcl::PointXYZ, pcl::SupervoxelClustering<pcl::PointXYZ>::VoxelData>::computeData() {
  data_.xyz_ /= static_cast<float>(num_points_);
}

namespace raygrasp {

Segments segmentSupervoxelsLccp(const std::vector<Eigen::Vector3f>& points_S, bool single_camera,
                                const SegmentationOptions& opt) {
  Segments out;
  if (points_S.empty()) return out;
  pcl::PointCloud<pcl::PointXYZ>::Ptr input(new pcl::PointCloud<pcl::PointXYZ>);
  input->points.resize(points_S.size());
  for (std::size_t k = 0; k < points_S.size(); ++k) (*input)[k].getVector3fMap() = points_S[k];
  input->width = static_cast<std::uint32_t>(points_S.size());
  input->height = 1;
  pcl::SupervoxelClustering<pcl::PointXYZ> sv(static_cast<float>(opt.voxel_resolution_m),
                                              static_cast<float>(opt.seed_resolution_m));
  sv.setUseSingleCameraTransform(single_camera);
  sv.setInputCloud(input);
  sv.setColorImportance(0.0f);
  sv.setSpatialImportance(static_cast<float>(opt.spatial_importance));
  sv.setNormalImportance(static_cast<float>(opt.normal_importance));
  std::map<std::uint32_t, pcl::Supervoxel<pcl::PointXYZ>::Ptr> supervoxels;
  sv.extract(supervoxels);
  if (supervoxels.empty()) return out;
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  sv.getSupervoxelAdjacency(adjacency);

  pcl::LCCPSegmentation<pcl::PointXYZ> lccp;
  lccp.setConcavityToleranceThreshold(static_cast<float>(opt.concavity_tolerance_deg));
  lccp.setSanityCheck(opt.lccp_sanity_check);
  lccp.setSmoothnessCheck(true, static_cast<float>(opt.voxel_resolution_m), static_cast<float>(opt.seed_resolution_m),
                          static_cast<float>(opt.smoothness_threshold));
  lccp.setKFactor(static_cast<std::uint32_t>(opt.lccp_k_factor));
  lccp.setMinSegmentSize(static_cast<std::uint32_t>(opt.min_segment_supervoxels));
  lccp.setInputSupervoxels(supervoxels, adjacency);
  lccp.segment();
  std::map<std::uint32_t, std::uint32_t> sv_to_segment;
  lccp.getSupervoxelToSegmentMap(sv_to_segment);
  std::map<std::uint32_t, std::set<std::uint32_t>> segment_adjacency;
  lccp.getSegmentAdjacencyMap(segment_adjacency);

  // Segment labels -> dense slots in label order (std::map: deterministic).
  std::map<std::uint32_t, std::size_t> slot;
  for (const auto& entry : sv_to_segment) slot.emplace(entry.second, 0);
  std::size_t next = 0;
  for (auto& entry : slot) entry.second = next++;
  out.members.resize(slot.size());
  out.neighbours.resize(slot.size());
  // Supervoxel label of every input point (0: in no supervoxel), in input order.
  const pcl::PointCloud<pcl::PointXYZL>::Ptr labelled = sv.getLabeledCloud();
  for (std::size_t k = 0; k < labelled->size() && k < points_S.size(); ++k) {
    const std::uint32_t label = (*labelled)[k].label;
    if (label == 0) continue;
    const auto it = sv_to_segment.find(label);
    if (it == sv_to_segment.end()) continue;
    out.members[slot.at(it->second)].push_back(static_cast<int>(k));
  }
  for (const auto& [segment, others] : segment_adjacency) {
    const auto a = slot.find(segment);
    if (a == slot.end()) continue;
    for (std::uint32_t o : others) {
      const auto b = slot.find(o);
      if (b != slot.end() && b->second != a->second) out.neighbours[a->second].insert(b->second);
    }
  }
  return out;
}

}  // namespace raygrasp

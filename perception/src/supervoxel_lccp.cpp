// Supervoxels + LCCP (supervoxel_lccp.hpp). PCL's templates are instantiated from its headers
// (PCL_NO_PRECOMPILE), as in segmentation.cpp.
#include "supervoxel_lccp.hpp"

#define PCL_NO_PRECOMPILE
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <algorithm>
#include <map>
#include <set>

// The point-wise sums PCL's supervoxels need for an x y z point (declared by
// supervoxel_clustering.hpp and defined in libpcl_segmentation, which this project does not link:
// its relocations alone cost ~1.8 s at every start of the binary, see perception/CMakeLists.txt).
template <>
void pcl::octree::OctreePointCloudAdjacencyContainer<
    pcl::PointXYZ, pcl::SupervoxelClustering<pcl::PointXYZ>::VoxelData>::addPoint(const pcl::PointXYZ& p) {
  ++num_points_;
  data_.xyz_ += p.getVector3fMap();
}

template <>
void pcl::octree::OctreePointCloudAdjacencyContainer<
    pcl::PointXYZ, pcl::SupervoxelClustering<pcl::PointXYZ>::VoxelData>::computeData() {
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
  // PCL's own small-segment merge walks the supervoxel graph in vertex order, which for its
  // boost::setS graph is heap-address order: the result could change with the process's memory
  // layout. The merge is done below in a canonical order instead.
  lccp.setMinSegmentSize(0);
  lccp.setInputSupervoxels(supervoxels, adjacency);
  lccp.segment();
  std::map<std::uint32_t, std::uint32_t> sv_to_segment;
  lccp.getSupervoxelToSegmentMap(sv_to_segment);
  std::map<std::uint32_t, std::set<std::uint32_t>> segment_adjacency;
  lccp.getSegmentAdjacencyMap(segment_adjacency);

  // LCCP's segment labels follow its graph's vertex order (heap addresses, see above). Segments
  // are renumbered canonically: by their first input point.
  const pcl::PointCloud<pcl::PointXYZL>::Ptr labelled = sv.getLabeledCloud();
  std::map<std::uint32_t, std::size_t> slot;  // LCCP label -> slot, in first-point order
  for (std::size_t k = 0; k < labelled->size() && k < points_S.size(); ++k) {
    const std::uint32_t label = (*labelled)[k].label;
    const auto it = label == 0 ? sv_to_segment.end() : sv_to_segment.find(label);
    if (it != sv_to_segment.end()) slot.emplace(it->second, slot.size());
  }
  out.members.resize(slot.size());
  out.neighbours.resize(slot.size());
  std::vector<std::set<std::uint32_t>> supervoxels_of(slot.size());
  for (std::size_t k = 0; k < labelled->size() && k < points_S.size(); ++k) {
    const std::uint32_t label = (*labelled)[k].label;
    if (label == 0) continue;  // in no supervoxel
    const auto it = sv_to_segment.find(label);
    if (it == sv_to_segment.end()) continue;
    const std::size_t s = slot.at(it->second);
    out.members[s].push_back(static_cast<int>(k));
    supervoxels_of[s].insert(label);
  }
  for (const auto& [segment, others] : segment_adjacency) {
    const auto a = slot.find(segment);
    if (a == slot.end()) continue;
    for (std::uint32_t o : others) {
      const auto b = slot.find(o);
      if (b != slot.end() && b->second != a->second) {
        out.neighbours[a->second].insert(b->second);
        out.neighbours[b->second].insert(a->second);
      }
    }
  }
  // LCCP's small-segment rule (Stein et al.: segments of at most min_segment_supervoxels
  // supervoxels join their largest neighbour), smallest first, ties by slot; a segment without
  // neighbours stays.
  const std::size_t min_sv = static_cast<std::size_t>(std::max(0, opt.min_segment_supervoxels));
  for (bool changed = min_sv > 0; changed;) {
    changed = false;
    std::size_t a = out.members.size();
    for (std::size_t s = 0; s < out.members.size(); ++s) {
      if (out.members[s].empty() || out.neighbours[s].empty() || supervoxels_of[s].size() > min_sv) continue;
      if (a == out.members.size() || supervoxels_of[s].size() < supervoxels_of[a].size()) a = s;
    }
    if (a == out.members.size()) break;
    std::size_t into = out.members.size();
    for (std::size_t b : out.neighbours[a])
      if (into == out.members.size() || supervoxels_of[b].size() > supervoxels_of[into].size()) into = b;
    auto& dst = out.members[into];
    dst.insert(dst.end(), out.members[a].begin(), out.members[a].end());
    std::sort(dst.begin(), dst.end());
    out.members[a].clear();
    supervoxels_of[into].insert(supervoxels_of[a].begin(), supervoxels_of[a].end());
    supervoxels_of[a].clear();
    for (std::size_t c : out.neighbours[a]) {
      out.neighbours[c].erase(a);
      if (c != into) {
        out.neighbours[c].insert(into);
        out.neighbours[into].insert(c);
      }
    }
    out.neighbours[a].clear();
    changed = true;
  }
  return out;
}

}  // namespace raygrasp

#pragma once
// Segmentation score of a labelled mOSD table-top scene, with the definitions of
// ../shared/tools/osd-score.py (issue 16): a part is a label >= 20 with >= 500 finite points; it is
// segmented when one segment has IoU >= 0.5 with it; a segment is false when its IoU is < 0.2
// with every part. The labels are read only to score, never by the segmentation.
#include <algorithm>
#include <cstdint>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/perception/segmentation.hpp"

namespace raygrasp::osd {

struct Labelled {
  PointCloud scan;
  std::vector<std::uint32_t> label;
  std::map<std::uint32_t, std::vector<int>> parts;  ///< label >= 20 with >= 500 finite points, sorted
};

inline Labelled load(const std::string& path) {
  Labelled s;
  s.scan = loadPcd(path);
  s.label = loadPcdLabels(path);
  std::map<std::uint32_t, std::vector<int>> all;
  for (std::size_t i = 0; i < s.label.size() && i < s.scan.points.size(); ++i)
    if (s.scan.points[i].allFinite() && s.label[i] >= 20) all[s.label[i]].push_back(static_cast<int>(i));
  for (auto& [l, idx] : all)
    if (idx.size() >= 500) s.parts[l] = idx;
  return s;
}

inline double iou(const std::vector<int>& a_sorted, const std::vector<int>& b_sorted) {
  std::vector<int> common;
  std::set_intersection(a_sorted.begin(), a_sorted.end(), b_sorted.begin(), b_sorted.end(), std::back_inserter(common));
  const double uni = static_cast<double>(a_sorted.size() + b_sorted.size() - common.size());
  return uni > 0 ? static_cast<double>(common.size()) / uni : 0.0;
}

struct Score {
  int parts = 0, segmented = 0, segments = 0, false_segments = 0;
  std::map<std::uint32_t, int> object_of_part;  ///< part label -> object id
};

inline Score score(const Labelled& s, const SceneSegmentation& seg) {
  Score sc;
  sc.parts = static_cast<int>(s.parts.size());
  sc.segments = static_cast<int>(seg.objects.size());
  for (const SegmentedObject& o : seg.objects) {
    double best = 0;
    for (const auto& [l, idx] : s.parts) {
      const double v = iou(o.indices, idx);  // both sorted
      best = std::max(best, v);
      if (v >= 0.5) sc.object_of_part[l] = o.id;
    }
    sc.false_segments += best < 0.2;
  }
  sc.segmented = static_cast<int>(sc.object_of_part.size());
  return sc;
}

}  // namespace raygrasp::osd

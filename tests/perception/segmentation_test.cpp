#include "raygrasp/perception/segmentation.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/perception/scan_io.hpp"

using namespace raygrasp;

namespace {
const std::string kMug = std::string(RAYGRASP_DATA_DIR) + "/scans/table_scene_mug_stereo_textured.pcd";
}

TEST(Segmentation, MugSceneGivesTableAndMug) {
  const PointCloud scan = loadPcd(kMug);
  auto t0 = std::chrono::steady_clock::now();
  const SceneSegmentation seg = segmentScene(scan);
  auto t1 = std::chrono::steady_clock::now();
  std::printf("segment %.1f ms plane n=(%.3f %.3f %.3f) d=%.3f inliers %d objects %zu\n",
              std::chrono::duration<double, std::milli>(t1 - t0).count(), seg.plane.normal.x(), seg.plane.normal.y(),
              seg.plane.normal.z(), seg.plane.d, seg.plane.inliers, seg.objects.size());
  for (auto& o : seg.objects)
    std::printf(" obj %d: %zu pts bbox (%.3f %.3f %.3f)-(%.3f %.3f %.3f) window %dx%d\n", o.id, o.indices.size(),
                o.bbox.min().x(), o.bbox.min().y(), o.bbox.min().z(), o.bbox.max().x(), o.bbox.max().y(),
                o.bbox.max().z(), o.cloud.width, o.cloud.height);
  ASSERT_TRUE(seg.plane_found);
  ASSERT_FALSE(seg.objects.empty());
}

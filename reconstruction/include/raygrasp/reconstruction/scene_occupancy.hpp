#pragma once
// Scene occupancy from a scan: the scan's rays through a region around the objects are inserted
// into an OctoMap (hand/occupancy.hpp) from the sensor origin, giving occupied cells at the
// surface, free cells in front of it and unknown cells behind it (the unseen backs), and the
// occupancy the planner checks the hand against once an object's model is complete.

#include <Eigen/Geometry>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/point_cloud.hpp"
#include "raygrasp/geometry/occupancy.hpp"

namespace raygrasp {

struct SceneOccupancyOptions {
  double resolution_m = 0.005;  ///< cell size
  /// Unused (kept for source compatibility): every ray is traversed exactly; thinning them
  /// left cells that only a dropped ray crossed unknown.
  bool downsample = true;
  void validate() const;  ///< InputError naming the invalid field
};

/// Inserts every finite point of `scan` (scan frame, from scan.sensor_origin) whose ray passes
/// through `region_W`: points inside the region end in an occupied cell; rays to points beyond
/// it only clear the cells they cross (up to the region's far side). Cells of the region no ray
/// crossed stay unknown: hidden behind a surface, or outside the field of view.
OccupancyMap buildSceneOccupancy(const PointCloud& scan, const Eigen::AlignedBox3d& region_W,
                                 const SceneOccupancyOptions& options = {});

struct PlanningOccupancyOptions {
  /// Thickness of the shell around the object's model left to the mesh (the fingertip pads must
  /// reach its surface): the hand's pad radius plus one cell is the natural choice.
  double shell_m = 0.015;
  void validate() const;  ///< InputError naming the invalid field
};

struct PlanningOccupancy {
  /// The scene map with the object's own cells released: unknown cells inside the model's volume
  /// or within shell_m of its surface, and occupied cells within one cell diagonal of the surface
  /// (the object's seen surface), are Free. Everything else is as in the scene map.
  OccupancyMap map{0.005};
  /// Cells released (unknown -> free, occupied -> free).
  long long released_unknown = 0, released_occupied = 0;
  /// The model's inside could be told from its outside (the surface dilated by the shell is a
  /// closed barrier); false: only the shell was released (the rest of the unseen volume stays
  /// an obstacle, which is conservative). Also false when the shell is wider than the model's
  /// half thickness: then the whole volume is shell.
  bool volume_found = false;
};

/// The occupancy the planner checks the hand against when it grasps `model_W` (the completed or
/// partial model of one object, in the map's frame): unknown space counts as occupied except the
/// model's own volume and a thin shell around its surface, which the model itself represents as
/// an obstacle (CollisionWorld::setObject); seen free space is free; everything occupied that is
/// not this object stays an obstacle. Use it with the unknown-as-occupied box of the whole
/// scene region. The volume is found by flood-filling the outside of the surface dilated by the
/// shell, on the map's grid, so gaps in the model narrower than twice the shell do not leak.
PlanningOccupancy planningOccupancy(const OccupancyMap& scene, const TriangleMesh& model_W,
                                    const PlanningOccupancyOptions& options = {});

}  // namespace raygrasp

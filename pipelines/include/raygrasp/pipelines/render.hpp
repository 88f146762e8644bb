#pragma once
// Pictures of grasps (PNG, a small z-buffer rasteriser with OpenCV inside) and a coloured PLY
// scene export (object + hand + contacts + friction cones) that opens in MeshLab or Open3D.
//
// Every picture shows the object (shaded mesh, or the scan's points in their colours), each
// grasp's contacts with their friction cones (apex at the contact, opening outward along the
// normal n with half-angle atan(friction): the directions a finger may push from), the posed
// hand as a translucent overlay, and each grasp's label and quality as text. Grasp i has colour
// i of a fixed palette; contacts on completed (hypothesised) surface are drawn hollow.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/point_cloud.hpp"

namespace raygrasp {

struct RenderContact {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();  ///< outward unit normal of the object
  bool completed = false;                          ///< lies on completed (unseen) surface
};

struct RenderGrasp {
  std::vector<RenderContact> contacts;
  double friction = 0.5;  ///< Coulomb mu (> 0): the cone half-angle is atan(mu)
  double quality = 0.0;   ///< shown as text ("Q=...")
  /// The certified interval, shown after Q when both are finite ("Q=... in [lower, upper]").
  double quality_lower = std::numeric_limits<double>::quiet_NaN();
  double quality_upper = std::numeric_limits<double>::quiet_NaN();
  bool soft = false;    ///< soft-finger contacts: "soft" after mu
  std::string label;    ///< e.g. "best", "#2", "mug/0"; shown before the quality
  TriangleMesh hand_W;  ///< the posed hand in W; may be empty
};

struct RenderOptions {
  int width_px = 1024, height_px = 768;
  /// renderGraspPng: the direction the camera looks along (W); the camera is placed to fit the
  /// object, the grasps and the hand in the picture.
  Eigen::Vector3d view_dir_W = Eigen::Vector3d(-1.0, -0.6, -0.7);
  Eigen::Vector3d up_W = Eigen::Vector3d::UnitZ();  ///< points up in the picture
  double cone_length_m = -1.0;  ///< friction cone length; < 0: 12% of the scene's bounding-box diagonal
  double hand_alpha = 0.35;     ///< opacity of the hand overlay, 0..1
  int max_grasps = 3;           ///< grasps drawn (the first ones: best first); <= 0: all
  std::string title;            ///< optional first text line (e.g. the mesh file name)
  /// Throws InputError on a size outside 64x64..8000x8000, a zero/non-finite view or up
  /// direction (or view parallel to up), alpha outside [0, 1].
  void validate() const;
};

/// The object mesh shaded (Lambert, two-sided), with the grasps over it. InputError on a broken
/// mesh (validateMesh), bad options, bad grasps (non-finite contacts, friction <= 0) or an
/// unwritable path. Written atomically.
void renderGraspPng(const std::string& path, const TriangleMesh& object_W, const std::vector<RenderGrasp>& grasps,
                    const RenderOptions& options = {});

/// The scan from the sensor's view (camera at scan.sensor_origin with scan.sensor_orientation,
/// looking along its +z, +y down: the PCD convention), points in their RGB colours (or shaded by
/// depth when the scan has none), each object mesh as a tinted translucent overlay, and each
/// object's best grasp. Points, objects and grasps are in one frame W, the frame the sensor
/// pose is given in. `options.view_dir_W` / `up_W` are not used. InputError when the scan has no
/// finite point in front of the sensor, and as renderGraspPng.
void renderScenePng(const std::string& path, const PointCloud& scan, const std::vector<TriangleMesh>& objects,
                    const std::vector<RenderGrasp>& best_per_object, const RenderOptions& options = {});

/// A binary PLY with vertex colours: the object (grey), each grasp's hand (blue, if any), its
/// contacts as small spheres (red; orange when completed) and its friction cones (green).
/// `cone_length_m` < 0: 12% of the object's bounding-box diagonal. Written atomically.
void writeScenePly(const std::string& path, const TriangleMesh& object, const std::vector<RenderGrasp>& grasps,
                   double cone_length_m = -1.0);

/// The triangle mesh of a friction cone (apex at p, axis +n, half-angle atan(mu), `segments`
/// side triangles plus a closing cap), as drawn in the pictures and the PLY.
TriangleMesh frictionConeMesh(const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, double friction, double length_m,
                              int segments = 24);

}  // namespace raygrasp

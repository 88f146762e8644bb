// Regression tests of the scan -> grasps flow on synthetic scans of YCB meshes with known pose:
// the object is segmented; every contact lies within 3 mm of the TRUE full mesh; the best grasp
// is force-closure when re-evaluated with the true mesh's normals (closest-point normals); the
// posed hand does not penetrate the true mesh.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/grasping/candidates.hpp"
#include "raygrasp/grasping/robust_contact.hpp"
#include "raygrasp/perception/segmentation.hpp"
#include "raygrasp/reconstruction/partial_mesh.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/hand_model.hpp"
#include "raygrasp/perception/scan_io.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"
#include "raygrasp/pipelines/scan_flow.hpp"
#include "triangle_distance.hpp"

using namespace raygrasp;
namespace fs = std::filesystem;

namespace {

using raygrasp::test::closestOnTriangle;

struct Closest {
  double distance = std::numeric_limits<double>::infinity();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

Closest closestOnMesh(const TriangleMesh& m, const Eigen::Vector3d& p) {
  Closest best;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d& a = m.vertices[t[0]];
    const Eigen::Vector3d& b = m.vertices[t[1]];
    const Eigen::Vector3d& c = m.vertices[t[2]];
    const double d = (closestOnTriangle(p, a, b, c) - p).norm();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (d < best.distance - 1e-12 && n.norm() > 1e-15) {
      best.distance = d;
      best.normal = n.normalized();
    }
  }
  return best;
}

TriangleMesh transformed(const TriangleMesh& m, const Eigen::Isometry3d& X) {
  TriangleMesh out = m;
  for (auto& v : out.vertices) v = X * v;
  return out;
}

struct Case {
  const char* mesh;
  double az_deg, el_deg, dist_m, noise;
  const char* hand;
};
// gtest prints a parameter with PrintTo (ctest lists it): the case's values, not its bytes.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.mesh << " az " << c.az_deg << " deg, el " << c.el_deg << " deg, " << c.dist_m << " m, noise " << c.noise
      << " m, " << c.hand;
}

class SyntheticScanFlow : public ::testing::TestWithParam<Case> {};

}  // namespace

// The whole flow on each case's hand: the parallel jaw, the gripper a table-top robot carries
// (both objects fit its 8 cm opening).
TEST_P(SyntheticScanFlow, GraspsHoldOnTheTrueMesh) {
  const Case c = GetParam();
  const TriangleMesh mesh_O = loadMesh(std::string(RAYGRASP_DATA_DIR) + "/objects/" + c.mesh);
  SyntheticView view;
  view.azimuth_rad = c.az_deg * M_PI / 180;
  view.elevation_rad = c.el_deg * M_PI / 180;
  view.distance_m = c.dist_m;
  SyntheticScanOptions sopt;
  sopt.table = true;
  sopt.noise_sigma_m = c.noise;
  sopt.seed = 3;
  const SyntheticScan scan = renderSyntheticScan(mesh_O, view, sopt);
  const fs::path dir = fs::temp_directory_path() / ("rg_synth_" + std::to_string(::getpid()) + "_" + c.mesh);
  fs::create_directories(dir);
  const std::string pcd = (dir / "scan.pcd").string();
  writePcd(pcd, scan.cloud);

  ScanFlowOptions opt;
  opt.hand = c.hand;
  opt.candidates = 150;
  opt.threads = 2;
  opt.write_picture = false;
  const ScanFlowResult r = runScanFlow(pcd, opt, (dir / "out").string());
  const nlohmann::json& s = r.summary;
  ASSERT_TRUE(s.contains("objects"));
  // The object is segmented: exactly one, and its box overlaps the true mesh's box.
  ASSERT_EQ(s["objects"].size(), 1u) << s.dump(1);
  const TriangleMesh true_S = transformed(mesh_O, scan.X_SO);
  const MeshProperties props = computeMassProperties(true_S);
  const auto& obj = s["objects"][0];
  for (int k = 0; k < 3; ++k) {
    EXPECT_LT(obj["bbox"]["min"][k].get<double>(), props.bbox_max[k]);
    EXPECT_GT(obj["bbox"]["max"][k].get<double>(), props.bbox_min[k]);
  }
  ASSERT_EQ(r.exit_status, 0) << r.reason << "\n" << obj.dump(1);
  ASSERT_GE(obj["grasps"].size(), 1u);

  // The best grasp holds on the true mesh (issue 16: every contact within 3 mm), and so does every
  // contact on seen surface of the others; their contacts on completed surface lie within 5 mm
  // (the completed surface's own 95th-percentile distance to the truth on these views, README
  // `bench_completion`). On a noisy view the measured surface itself lies off the truth by the
  // sensor's depth noise, sigma = noise_sigma_m * z^2 (SyntheticScanOptions): the bounds add 2 sigma.
  for (std::size_t gi = 0; gi < obj["grasps"].size(); ++gi) {
    const auto& g = obj["grasps"][gi];
    for (std::size_t k = 0; k < g["contacts"].size(); ++k) {
      const auto& ct = g["contacts"][k];
      const Eigen::Vector3d p(ct["position"][0].get<double>(), ct["position"][1].get<double>(),
                              ct["position"][2].get<double>());
      const double depth_sigma_m = c.noise * p.z() * p.z();
      const double bound = (gi == 0 || !g["completed"][k].get<bool>() ? 0.003 : 0.005) + 2 * depth_sigma_m;
      EXPECT_LT(closestOnMesh(true_S, p).distance, bound) << "grasp " << gi << " contact " << p.transpose();
    }
  }

  // Contacts on the completed (hypothesised) part are flagged: a contact is unflagged exactly
  // when it lies on a triangle of the partial (seen) model, which comes first in completed.ply.
  const TriangleMesh partial = loadMesh((dir / "out" / "objects" / "0" / "partial.ply").string());
  ASSERT_TRUE(obj["completion"]["completed"].get<bool>()) << obj["completion"].dump();
  ASSERT_EQ(obj["completion"]["model"]["kind"], "stitched");
  for (const auto& g : obj["grasps"]) {
    ASSERT_EQ(g["completed"].size(), g["contacts"].size());
    ASSERT_EQ(g["triangles"].size(), g["contacts"].size());
    for (std::size_t k = 0; k < g["contacts"].size(); ++k) {
      const bool on_seen = g["triangles"][k].get<int>() < obj["partial_triangles"].get<int>();
      EXPECT_EQ(g["completed"][k].get<bool>(), !on_seen) << "contact " << k;
      const Eigen::Vector3d p(g["contacts"][k]["position"][0].get<double>(),
                              g["contacts"][k]["position"][1].get<double>(),
                              g["contacts"][k]["position"][2].get<double>());
      if (on_seen) {
        EXPECT_LT(closestOnMesh(partial, p).distance, 1e-5) << "seen contact off the partial model";
      }
    }
  }

  // The best grasp, re-evaluated with the true mesh's normals at the closest points.
  const auto& best = obj["grasps"][0];
  Grasp g;
  g.friction = best["friction"].get<double>();
  if (best.contains("torque_origin"))
    for (int k = 0; k < 3; ++k) g.torque_origin[k] = best["torque_origin"][k].get<double>();
  if (best.contains("torque_scale")) g.torque_scale = best["torque_scale"].get<double>();
  for (const auto& ct : best["contacts"]) {
    Contact k;
    k.position = Eigen::Vector3d(ct["position"][0].get<double>(), ct["position"][1].get<double>(),
                                 ct["position"][2].get<double>());
    k.normal = closestOnMesh(true_S, k.position).normal;
    g.contacts.push_back(k);
  }
  if (g.contacts.size() == 2) {
    // Two contacts: force-closure with soft (torsional-friction) pads exactly when the pair is
    // antipodal (Nguyen 1988): the contact line inside both true friction cones.
    const Eigen::Vector3d line = (g.contacts[1].position - g.contacts[0].position).normalized();
    const double cone = std::atan(g.friction);
    EXPECT_LT(std::acos(std::clamp(line.dot(-g.contacts[0].normal), -1.0, 1.0)), cone) << "contact 0 off its cone";
    EXPECT_LT(std::acos(std::clamp((-line).dot(-g.contacts[1].normal), -1.0, 1.0)), cone) << "contact 1 off its cone";
  } else {
    const QualityResult q = evaluateQuality(g, Measure::Q1);
    EXPECT_TRUE(q.force_closure) << q.summary();
  }

  // The posed hand does not penetrate the true mesh (pads may touch it at their contacts).
  const HandModel hand = HandModel::load(opt.hand);
  HandPose pose;
  pose.reachable = true;
  ASSERT_TRUE(best.contains("X_WH"));
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) pose.X_WH.matrix()(row, col) = best["X_WH"][row][col].get<double>();
  for (const auto& f : best["joint_angles"]) {
    Eigen::VectorXd q_f(f.size());
    for (std::size_t j = 0; j < f.size(); ++j) q_f[j] = f[j].get<double>();
    pose.joint_angles.push_back(q_f);
  }
  CollisionWorld world;
  world.setObject(true_S);
  const CollisionResult col = world.check(hand, pose);
  EXPECT_FALSE(col.collision) << col.first_pair;
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Ycb, SyntheticScanFlow,
                         ::testing::Values(Case{"tomato_soup_can.obj", 30, 35, 0.6, 0.0, "parallel_jaw"},
                                           // Viewed along its symmetry plane (the mirror completion's
                                           // assumption), with sensor noise.
                                           Case{"mustard_bottle.obj", 0, 30, 0.7, 0.002, "parallel_jaw"}),
                         [](const auto& info) {
                           std::string n = info.param.mesh;
                           const int az = static_cast<int>(info.param.az_deg);
                           return n.substr(0, n.find('.')) + "_az" + (az < 0 ? "m" : "") + std::to_string(std::abs(az));
                         });

// On a noisy scanned surface one triangle's normal scatters by tens of degrees; a flat pad rests
// on the surface over its footprint. The pad-footprint normal (the plane through the robust-
// placement circle's hits, r = the jaw's 8 mm pad) must be closer to the TRUE normal than the
// triangle normal, on synthetic stereo-like scans of YCB meshes. True normal: the area-weighted
// normal of the true mesh within 4 mm of the point; only where the true surface is smooth over
// the footprint (area-weighted normals within 12 mm have a resultant length >= 0.97).
TEST(PadFootprintNormal, CloserToTheTrueNormalThanTheScanTriangle) {
  for (const char* name : {"tomato_soup_can.obj", "mustard_bottle.obj"}) {
    const TriangleMesh mesh_O = loadMesh(std::string(RAYGRASP_DATA_DIR) + "/objects/" + name);
    SyntheticView view;
    view.azimuth_rad = 0.5;
    view.elevation_rad = 0.6;
    view.distance_m = 0.7;
    SyntheticScanOptions sopt;
    sopt.table = true;
    sopt.noise_sigma_m = 0.003;
    sopt.seed = 5;
    const SyntheticScan scan = renderSyntheticScan(mesh_O, view, sopt);
    const SceneSegmentation seg = segmentScene(scan.cloud);
    ASSERT_EQ(seg.objects.size(), 1u) << name;
    const TriangleMesh partial = buildPartialMesh(seg.objects[0].cloud);
    ASSERT_GT(partial.triangles.size(), 1000u) << name;
    const TriangleMesh true_S = transformed(mesh_O, scan.X_SO);
    std::vector<Eigen::Vector3d> centroid, area_normal;  // of the true mesh's triangles
    for (const auto& f : true_S.triangles) {
      const Eigen::Vector3d &a = true_S.vertices[f[0]], &b = true_S.vertices[f[1]], &c = true_S.vertices[f[2]];
      centroid.push_back((a + b + c) / 3.0);
      area_normal.push_back(0.5 * (b - a).cross(c - a));
    }
    auto trueNormal = [&](const Eigen::Vector3d& p, double radius, double* resultant) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double area = 0.0;
      for (std::size_t t = 0; t < centroid.size(); ++t)
        if ((centroid[t] - p).squaredNorm() < radius * radius) {
          sum += area_normal[t];
          area += area_normal[t].norm();
        }
      if (resultant) *resultant = area > 0 ? sum.norm() / area : 0.0;
      return sum.norm() > 0 ? Eigen::Vector3d(sum.normalized()) : Eigen::Vector3d::Zero();
    };
    const RayCaster caster(partial);
    const SurfaceSampler sampler(partial);
    RobustnessOptions ro;
    ro.radius_m = 0.008;
    ro.height_m = 0.008;
    ro.footprint_plane = true;
    SplitMix64 rng(11);
    auto angle = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
    };
    std::vector<double> tri_err, pad_err;
    for (int s = 0; s < 1500 && pad_err.size() < 150; ++s) {
      int t = -1;
      const Eigen::Vector3d p = sampler.sample(rng, &t);
      const Eigen::Vector3i& f = partial.triangles[t];
      const Eigen::Vector3d n_tri = (partial.vertices[f[1]] - partial.vertices[f[0]])
                                        .cross(partial.vertices[f[2]] - partial.vertices[f[0]])
                                        .normalized();
      double resultant = 0.0;
      const Eigen::Vector3d n_true = trueNormal(p, 0.004, nullptr);
      trueNormal(p, 0.012, &resultant);
      if (n_true.isZero() || resultant < 0.97) continue;  // off the object, or not smooth there
      const RobustnessProbe probe = probeRobustness(caster, p, n_tri, ro);
      if (probe.footprint_hits < 6) continue;  // the footprint leaves the seen surface
      tri_err.push_back(angle(n_tri, n_true));
      pad_err.push_back(angle(probe.footprint_normal_W, n_true));
    }
    ASSERT_GE(pad_err.size(), 100u) << name;
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    const double tri_med = median(tri_err), pad_med = median(pad_err);
    std::printf("%s: median normal error triangle %.1f deg, pad footprint %.1f deg (%zu contacts)\n", name, tri_med,
                pad_med, pad_err.size());
    EXPECT_LT(pad_med, 0.6 * tri_med) << name;
    EXPECT_LT(pad_med, 8.0) << name;
  }
}

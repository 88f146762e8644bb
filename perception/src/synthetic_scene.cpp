// Cluttered table-top scenes with per-object ground truth (synthetic_scan.hpp): seeded placement
// of resting meshes with FCL distance and collision queries, rendered by the virtual depth camera.
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/hull2d.hpp"
#include "raygrasp/geometry/random.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/perception/synthetic_scan.hpp"

namespace raygrasp {
namespace {

using MeshBvh = fcl::BVHModel<fcl::OBBRSSd>;

// A resting pose of a mesh: its frame O in a rest frame R whose origin is under the centre of the
// footprint's bounding box, the lowest point at z = 0; the footprint radius about that origin.
struct RestPose {
  Eigen::Isometry3d X_RO = Eigen::Isometry3d::Identity();
  double radius_m = 0.0;
};

// A mesh ready for placement: its stable resting poses, FCL's BVH and a ray caster (containment).
struct Placeable {
  const TriangleMesh* mesh = nullptr;
  std::vector<RestPose> rests;
  std::shared_ptr<MeshBvh> bvh;
  std::unique_ptr<RayCaster> caster;
};

RestPose restOn(const TriangleMesh& m, const Eigen::Matrix3d& R) {
  RestPose r;
  Eigen::AlignedBox3d box;
  for (const auto& v : m.vertices) box.extend(R * v);
  r.X_RO.linear() = R;
  r.X_RO.translation() = -Eigen::Vector3d(box.center().x(), box.center().y(), box.min().z());
  for (const auto& v : m.vertices) r.radius_m = std::max(r.radius_m, (r.X_RO * v).head<2>().norm());
  return r;
}

// Stable when tipping it takes a tilt of 15 degrees or more: the centre of mass projects inside
// the convex hull of the vertices within 0.5 mm of the bottom (the contact polygon) by at least
// tan(15 deg) times its height. A can on its side (a line contact, or the narrow facets of a
// faceted mesh) rolls; a box stands on any face that is not too narrow for its height.
bool stable(const TriangleMesh& m, const RestPose& r, const Eigen::Vector3d& com_O) {
  std::vector<Eigen::Vector2d> feet;
  for (const auto& v : m.vertices) {
    const Eigen::Vector3d w = r.X_RO * v;
    if (w.z() <= 0.0005) feet.push_back(w.head<2>());
  }
  const std::vector<int> hull = convexHull2d(feet);
  if (hull.size() < 3) return false;
  std::vector<Eigen::Vector2d> ccw;
  for (int i : hull) ccw.push_back(feet[i]);
  const Eigen::Vector3d c = r.X_RO * com_O;
  return insideConvexPolygon(ccw, c.head<2>(), -std::tan(15.0 * M_PI / 180.0) * std::max(0.0, c.z()));
}

Placeable makePlaceable(const TriangleMesh& m) {
  Placeable p;
  p.mesh = &m;
  const MeshProperties props = computeMassProperties(m);
  // The mesh as given (z up) first, then on each other face of its bounding box, when stable.
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d downs[] = {I,
                                   Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                                   Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                                   Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                                   Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                                   Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix()};
  p.rests.push_back(restOn(m, I));
  for (int i = 1; i < 6; ++i) {
    const RestPose r = restOn(m, downs[i]);
    if (stable(m, r, props.center_of_mass)) p.rests.push_back(r);
  }
  p.bvh = std::make_shared<MeshBvh>();
  std::vector<fcl::Vector3d> verts(m.vertices.begin(), m.vertices.end());
  std::vector<fcl::Triangle> tris;
  tris.reserve(m.triangles.size());
  for (const auto& t : m.triangles) tris.emplace_back(t[0], t[1], t[2]);
  p.bvh->beginModel();
  p.bvh->addSubModel(verts, tris);
  p.bvh->endModel();
  p.caster = std::make_unique<RayCaster>(m);
  return p;
}

struct Placed {
  int mesh = 0;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  ///< rest-frame origin in W (footprint centre)
  double radius_m = 0.0;                             ///< footprint radius about centre
  double top_z = 0.0;
};

Eigen::Isometry3d restPose(const RestPose& r, const Eigen::Vector3d& at, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = at;
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X * r.X_RO;
}

// Gap between two posed meshes: 0 when they collide or one holds the other (a mesh wholly inside
// another crosses none of its triangles, so FCL's triangle tests alone would miss it).
double gap(const Placeable& a, const Eigen::Isometry3d& X_WA, const Placeable& b, const Eigen::Isometry3d& X_WB) {
  const fcl::Transform3d ta(X_WA.matrix()), tb(X_WB.matrix());
  fcl::CollisionRequestd creq;
  fcl::CollisionResultd cres;
  if (fcl::collide(a.bvh.get(), ta, b.bvh.get(), tb, creq, cres) > 0) return 0.0;
  if (a.caster->inside(X_WA.inverse() * (X_WB * b.mesh->vertices[0])) ||
      b.caster->inside(X_WB.inverse() * (X_WA * a.mesh->vertices[0])))
    return 0.0;
  fcl::DistanceRequestd dreq;
  fcl::DistanceResultd dres;
  fcl::distance(a.bvh.get(), ta, b.bvh.get(), tb, dreq, dres);
  return std::max(0.0, dres.min_distance);
}

double gapToAll(const std::vector<Placeable>& meshes, const std::vector<Placed>& placed, const Placeable& p,
                const RestPose& rest, const Eigen::Isometry3d& X_WO) {
  double g = std::numeric_limits<double>::infinity();
  const Eigen::Vector2d c = (X_WO * (rest.X_RO.inverse() * Eigen::Vector3d::Zero())).head<2>();
  for (const Placed& q : placed) {
    // Bounding circles farther apart than the current minimum cannot lower it.
    if ((c - q.centre).norm() - rest.radius_m - q.radius_m > g) continue;
    g = std::min(g, gap(p, X_WO, meshes[q.mesh], q.X_WO));
    if (g <= 0) return 0.0;
  }
  return g;
}

bool insideRegion(const TriangleMesh& m, const Eigen::Isometry3d& X_WO, const ClutterOptions& opt) {
  for (const auto& v : m.vertices) {
    const Eigen::Vector3d w = X_WO * v;
    if (std::abs(w.x()) > opt.region_half_x_m || std::abs(w.y()) > opt.region_half_y_m) return false;
  }
  return true;
}

double topZ(const TriangleMesh& m, const Eigen::Isometry3d& X_WO) {
  double z = -std::numeric_limits<double>::infinity();
  for (const auto& v : m.vertices) z = std::max(z, (X_WO * v).z());
  return z;
}

// The support test of a stacked object: a vertical ray through each of its lowest vertices
// (within 2 mm of its bottom) meets the carrier's top within 2 mm of the carrier's highest point.
bool supportedBy(const Placeable& top, const Eigen::Isometry3d& X_WT, const Placeable& carrier, const Placed& c) {
  const Eigen::Isometry3d X_CW = c.X_WO.inverse();
  double bottom = std::numeric_limits<double>::infinity();
  for (const auto& v : top.mesh->vertices) bottom = std::min(bottom, (X_WT * v).z());
  int feet = 0;
  for (const auto& v : top.mesh->vertices) {
    const Eigen::Vector3d w = X_WT * v;
    if (w.z() > bottom + 0.002) continue;
    RayHit hit;
    const Eigen::Vector3d from = X_CW * Eigen::Vector3d(w.x(), w.y(), c.top_z + 0.05);
    const Eigen::Vector3d down = X_CW.linear() * -Eigen::Vector3d::UnitZ();
    if (!carrier.caster->firstHit(from, down, &hit, 0.0, 1.0)) return false;
    if ((c.X_WO * hit.point).z() < c.top_z - 0.002) return false;
    ++feet;
  }
  return feet > 0;
}

}  // namespace

void ClutterOptions::validate() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("clutter: " + what);
  };
  need(count >= 1 && count <= 64, "object count must be 1..64, found " + std::to_string(count));
  need(region_half_x_m > 0 && region_half_y_m > 0 && region_half_x_m <= 5 && region_half_y_m <= 5,
       "placement region must be within (0, 5] m");
  // A touching gap of 0 could never be reached: the placement's distance query reports 0 for
  // meshes in contact, which it cannot tell from interpenetrating ones.
  need(max_gap_m >= 0 && max_gap_m <= 1 && touching_gap_m > 0 && touching_gap_m <= max_gap_m + 1e-9,
       "gaps must be 0 < touching <= max <= 1 m");
  need(touching_fraction >= 0 && touching_fraction <= 1, "touching fraction must be in [0, 1]");
  need(tries_per_object >= 1, "tries per object must be >= 1");
  need(!stack || count >= 2, "stacking needs at least 2 objects");
}

std::vector<SceneObject> placeClutter(const std::vector<TriangleMesh>& meshes_O, const ClutterOptions& opt) {
  opt.validate();
  if (meshes_O.empty()) throw InputError("clutter: no meshes");
  std::vector<Placeable> meshes;
  meshes.reserve(meshes_O.size());
  for (std::size_t i = 0; i < meshes_O.size(); ++i) {
    validateMesh(meshes_O[i], "clutter mesh " + std::to_string(i));
    meshes.push_back(makePlaceable(meshes_O[i]));
  }
  SplitMix64 rng(opt.seed);
  // Mesh order: a seeded shuffle of the list, cycled.
  std::vector<int> order(meshes.size());
  std::iota(order.begin(), order.end(), 0);
  auto shuffle = [&] {
    for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.next() % i]);
  };
  shuffle();
  std::vector<Placed> placed;
  for (int k = 0; k < opt.count; ++k) {
    if (k > 0 && k % static_cast<int>(order.size()) == 0) shuffle();
    const RestPose* rest = nullptr;
    const bool stacked = opt.stack && k == opt.count - 1;
    bool done = false;
    for (int attempt = 0; attempt < opt.tries_per_object && !done; ++attempt) {
      // The stacked object is the first mesh of the order, from its drawn one on, that some
      // placed object's top carries: its attempts cycle through the meshes.
      const int mi = order[(k + (stacked ? attempt : 0)) % order.size()];
      const Placeable& p = meshes[mi];
      rest = &p.rests[rng.next() % p.rests.size()];
      const double yaw = rng.uniform(0.0, 2 * M_PI);
      Eigen::Isometry3d X;
      if (stacked) {
        const Placed& c = placed[rng.next() % placed.size()];
        const Eigen::Vector2d off(rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01));
        X = restPose(
            *rest, Eigen::Vector3d(c.centre.x() + off.x(), c.centre.y() + off.y(), c.top_z + opt.touching_gap_m), yaw);
        if (!supportedBy(p, X, meshes[c.mesh], c) || gapToAll(meshes, placed, p, *rest, X) <= 0) continue;
      } else if (placed.empty()) {
        X = restPose(*rest,
                     Eigen::Vector3d(rng.uniform(-opt.region_half_x_m, opt.region_half_x_m),
                                     rng.uniform(-opt.region_half_y_m, opt.region_half_y_m), 0.0),
                     yaw);
      } else {
        // Push toward a placed neighbour along a random direction, from where the bounding
        // circles are clear, until the gap to the nearest object is the drawn gap.
        const Placed& nb = placed[rng.next() % placed.size()];
        const double phi = rng.uniform(0.0, 2 * M_PI);
        const double want =
            rng.uniform() < opt.touching_fraction ? opt.touching_gap_m : rng.uniform(opt.touching_gap_m, opt.max_gap_m);
        const Eigen::Vector2d dir(std::cos(phi), std::sin(phi));
        auto at = [&](double s) {
          const Eigen::Vector2d c = nb.centre + s * dir;
          return restPose(*rest, Eigen::Vector3d(c.x(), c.y(), 0.0), yaw);
        };
        double s_ok = rest->radius_m + nb.radius_m + want + 0.01;
        if (gapToAll(meshes, placed, p, *rest, at(s_ok)) < want) continue;
        const double step = 0.005;
        double s_bad = -1;
        for (double s = s_ok - step; s > -step; s -= step) {
          if (gapToAll(meshes, placed, p, *rest, at(std::max(0.0, s))) < want) {
            s_bad = std::max(0.0, s);
            break;
          }
          s_ok = std::max(0.0, s);
        }
        if (s_bad < 0) continue;
        while (s_ok - s_bad > 1e-4) {
          const double mid = 0.5 * (s_ok + s_bad);
          (gapToAll(meshes, placed, p, *rest, at(mid)) < want ? s_bad : s_ok) = mid;
        }
        X = at(s_ok);
      }
      if (!insideRegion(*p.mesh, X, opt)) continue;
      Placed q;
      q.mesh = mi;
      q.X_WO = X;
      q.centre = (X * (rest->X_RO.inverse() * Eigen::Vector3d::Zero())).head<2>();
      q.radius_m = rest->radius_m;
      q.top_z = topZ(*p.mesh, X);
      placed.push_back(q);
      done = true;
    }
    if (!done)
      throw InputError("no room for " + std::to_string(opt.count) + " objects: object " + std::to_string(k + 1) +
                       (stacked ? " finds no flat top to rest on" : " does not fit in the placement region") +
                       " after " + std::to_string(opt.tries_per_object) + " tries");
  }
  std::vector<SceneObject> out;
  for (const Placed& q : placed) out.push_back({q.mesh, q.X_WO});
  return out;
}

SyntheticView randomTableView(unsigned long seed) {
  SplitMix64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  SyntheticView v;
  v.azimuth_rad = rng.uniform(0.0, 2 * M_PI);
  v.elevation_rad = rng.uniform(40.0, 60.0) * M_PI / 180.0;
  v.distance_m = rng.uniform(0.7, 1.0);
  return v;
}

SyntheticScene renderSyntheticScene(const std::vector<TriangleMesh>& meshes_O, const std::vector<SceneObject>& objects,
                                    const SyntheticView& view, const SyntheticScanOptions& options) {
  if (objects.empty()) throw InputError("synthetic scene: no objects");
  std::vector<TriangleMesh> posed;
  std::vector<int> object_of_triangle;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const SceneObject& o = objects[k];
    if (o.mesh < 0 || o.mesh >= static_cast<int>(meshes_O.size()))
      throw InputError("synthetic scene: object " + std::to_string(k) + " names no mesh");
    TriangleMesh m = meshes_O[o.mesh];
    for (auto& v : m.vertices) v = o.X_WO * v;
    object_of_triangle.insert(object_of_triangle.end(), m.triangles.size(), static_cast<int>(k));
    posed.push_back(std::move(m));
  }
  const TriangleMesh merged = mergeMeshes(posed);
  SyntheticScene out;
  std::vector<int> tri;
  out.scan = renderSyntheticScan(merged, view, options, &tri);
  out.labels.assign(tri.size(), 0);
  out.object_pixels.assign(objects.size(), 0);
  for (std::size_t i = 0; i < tri.size(); ++i) {
    if (tri[i] < 0 || !out.scan.cloud.points[i].allFinite()) continue;
    const int k = object_of_triangle[tri[i]];
    out.labels[i] = k + 1;
    ++out.object_pixels[k];
  }
  return out;
}

}  // namespace raygrasp

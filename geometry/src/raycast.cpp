// RayCaster on Embree 3. Embree works in float; hit points are recomputed in double from the
// barycentric coordinates, so they lie on the (double) triangle to rounding.
#include "raygrasp/geometry/raycast.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

namespace {

// One Embree device for the process: creating one per caster costs thread-pool start-up.
RTCDevice sharedDevice() {
  struct Holder {
    RTCDevice device = nullptr;
    Holder() { device = rtcNewDevice(nullptr); }
    ~Holder() {
      if (device != nullptr) rtcReleaseDevice(device);
    }
  };
  static Holder holder;
  RAYGRASP_CHECK(holder.device != nullptr, "Embree device creation failed");
  return holder.device;
}

struct RawHit {
  float t;
  unsigned prim;
  float u, v;
};

struct CollectContext {
  RTCIntersectContext ctx;  // must be first: Embree hands back a pointer to it
  std::vector<RawHit>* hits;
  float t_min;
};

void collectFilter(const RTCFilterFunctionNArguments* args) {
  // Record every hit and reject it, so traversal visits all of them.
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    auto* cc = reinterpret_cast<CollectContext*>(args->context);
    const float t = RTCRayN_tfar(args->ray, args->N, i);
    cc->hits->push_back(RawHit{t, RTCHitN_primID(args->hit, args->N, i), RTCHitN_u(args->hit, args->N, i),
                               RTCHitN_v(args->hit, args->N, i)});
    args->valid[i] = 0;
  }
}

float toFloatT(double t) {
  if (!(t < static_cast<double>(std::numeric_limits<float>::max()))) return std::numeric_limits<float>::infinity();
  return static_cast<float>(t);
}

}  // namespace

struct RayCaster::Impl {
  TriangleMesh mesh;
  std::vector<Eigen::Vector3d> normals;
  RTCScene scene = nullptr;

  RayHit makeHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, unsigned prim, float u, float v) const {
    RayHit h;
    h.triangle = static_cast<int>(prim);
    const Eigen::Vector3i& tri = mesh.triangles[prim];
    const double bu = std::clamp(static_cast<double>(u), 0.0, 1.0);
    const double bv = std::clamp(static_cast<double>(v), 0.0, 1.0 - bu);
    h.point = (1.0 - bu - bv) * mesh.vertices[tri[0]] + bu * mesh.vertices[tri[1]] + bv * mesh.vertices[tri[2]];
    h.t = (h.point - origin).dot(dir);
    h.normal = normals[prim];
    h.entering = dir.dot(h.normal) < 0.0;
    return h;
  }
};

RayCaster::RayCaster(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  validateMesh(mesh, "RayCaster mesh");
  impl_->mesh = mesh;
  impl_->normals.resize(mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    const Eigen::Vector3d n =
        (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    const double len = n.norm();
    impl_->normals[i] = len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
  }
  RTCDevice device = sharedDevice();
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                         3 * sizeof(float), mesh.vertices.size()));
  auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                            3 * sizeof(unsigned), mesh.triangles.size()));
  RAYGRASP_CHECK(vb != nullptr && ib != nullptr, "Embree buffer allocation failed");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    for (int k = 0; k < 3; ++k) vb[3 * i + k] = static_cast<float>(mesh.vertices[i][k]);
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i)
    for (int k = 0; k < 3; ++k) ib[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE) {
    rtcReleaseScene(scene);
    RAYGRASP_CHECK(false, "Embree scene build failed with error " + std::to_string(static_cast<int>(err)));
  }
  impl_->scene = scene;
}

namespace {
// One Embree ray query record, with no hit yet.
RTCRayHit makeRayHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, double t_min, double t_max) {
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(origin.x());
  rh.ray.org_y = static_cast<float>(origin.y());
  rh.ray.org_z = static_cast<float>(origin.z());
  rh.ray.dir_x = static_cast<float>(unit_dir.x());
  rh.ray.dir_y = static_cast<float>(unit_dir.y());
  rh.ray.dir_z = static_cast<float>(unit_dir.z());
  rh.ray.tnear = static_cast<float>(std::max(0.0, t_min));
  rh.ray.tfar = toFloatT(t_max);
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

}  // namespace

RayCaster::~RayCaster() {
  if (impl_ && impl_->scene != nullptr) rtcReleaseScene(impl_->scene);
}

const TriangleMesh& RayCaster::mesh() const { return impl_->mesh; }

bool RayCaster::firstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, RayHit* hit,
                         double t_min, double t_max) const {
  RTCRayHit rh = makeRayHit(origin, unit_dir, t_min, t_max);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  if (hit != nullptr) *hit = impl_->makeHit(origin, unit_dir, rh.hit.primID, rh.hit.u, rh.hit.v);
  return true;
}

std::vector<RayHit> RayCaster::allHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, double t_min,
                                       double t_max) const {
  std::vector<RawHit> raw;
  CollectContext cc;
  rtcInitIntersectContext(&cc.ctx);
  cc.ctx.filter = collectFilter;
  cc.hits = &raw;
  cc.t_min = static_cast<float>(t_min);
  RTCRayHit rh = makeRayHit(origin, unit_dir, t_min, t_max);
  rtcIntersect1(impl_->scene, &cc.ctx, &rh);

  // Embree may report a primitive more than once (BVH leaves overlap): keep one per primitive.
  std::sort(raw.begin(), raw.end(), [](const RawHit& a, const RawHit& b) {
    return a.prim != b.prim ? a.prim < b.prim : a.t < b.t;
  });
  raw.erase(std::unique(raw.begin(), raw.end(), [](const RawHit& a, const RawHit& b) { return a.prim == b.prim; }),
            raw.end());
  std::vector<RayHit> hits;
  hits.reserve(raw.size());
  for (const RawHit& r : raw) {
    RayHit h = impl_->makeHit(origin, unit_dir, r.prim, r.u, r.v);
    if (h.t > t_min && h.t < t_max) hits.push_back(h);
  }
  std::sort(hits.begin(), hits.end(), [](const RayHit& a, const RayHit& b) {
    return a.t != b.t ? a.t < b.t : a.triangle < b.triangle;
  });
  // A ray through a shared edge or vertex hits each adjacent triangle at the same t: one crossing.
  std::vector<RayHit> merged;
  merged.reserve(hits.size());
  for (const RayHit& h : hits) {
    if (!merged.empty() && merged.back().entering == h.entering &&
        std::abs(merged.back().t - h.t) <= 1e-9 * (1.0 + std::abs(h.t)))
      continue;
    merged.push_back(h);
  }
  return merged;
}

}  // namespace raygrasp

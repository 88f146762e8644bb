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

// Ericson, Real-Time Collision Detection (2005) §5.1.5: the point of triangle abc closest to p.
Eigen::Vector3d closestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

struct PointQueryData {
  const TriangleMesh* mesh;
  Eigen::Vector3d p;
  ClosestPoint best;
  bool found = false;
};

bool pointQueryCallback(RTCPointQueryFunctionArguments* args) {
  auto* d = static_cast<PointQueryData*>(args->userPtr);
  const Eigen::Vector3i& t = d->mesh->triangles[args->primID];
  const Eigen::Vector3d q =
      closestOnTriangle(d->p, d->mesh->vertices[t[0]], d->mesh->vertices[t[1]], d->mesh->vertices[t[2]]);
  const double dist = (q - d->p).norm();
  if (d->found &&
      !(dist < d->best.distance || (dist == d->best.distance && static_cast<int>(args->primID) < d->best.triangle)))
    return false;
  d->found = true;
  d->best.distance = dist;
  d->best.point = q;
  d->best.triangle = static_cast<int>(args->primID);
  // Shrink the search sphere, a little wider than the float distance so float rounding in
  // Embree's bounds never drops an equally close triangle.
  const float r = static_cast<float>(dist) * 1.0001f + 1e-9f;
  if (r < args->query->radius) {
    args->query->radius = r;
    return true;
  }
  return false;
}

// A fixed direction no axis-aligned face is parallel to, for inside tests.
const Eigen::Vector3d kProbeDir = Eigen::Vector3d(0.5773, 0.5779, 0.5768).normalized();

float toFloatT(double t) {
  if (!(t < static_cast<double>(std::numeric_limits<float>::max()))) return std::numeric_limits<float>::infinity();
  return static_cast<float>(t);
}

}  // namespace

struct RayCaster::Impl {
  TriangleMesh mesh;
  std::vector<Eigen::Vector3d> normals;
  RTCScene scene = nullptr;
  std::vector<int> piece_of;  ///< per triangle
  int pieces = 1;
  bool union_of_pieces = false;
  double diag = 0.0;
  Eigen::AlignedBox3d box;

  // Hits in (t_min, t_max) sorted by t, one per primitive (no edge merging).
  std::vector<RayHit> rawHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                              double t_max) const;
  // Per piece: is p inside it (nearest crossing of a ray from p is an exit)? `skip`: a piece
  // not to test (-1: none).
  std::vector<char> insidePieces(const Eigen::Vector3d& p, const Eigen::Vector3d& dir, double t_min) const;
  void labelPieces();
  std::vector<RayHit> unionHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                                double t_max) const;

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
  impl_->labelPieces();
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

bool RayCaster::firstHit(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, RayHit* hit, double t_min,
                         double t_max) const {
  if (impl_->union_of_pieces) {
    const std::vector<RayHit> hits = impl_->unionHits(origin, unit_dir, t_min, t_max);
    if (hits.empty()) return false;
    if (hit != nullptr) *hit = hits.front();
    return true;
  }
  RTCRayHit rh = makeRayHit(origin, unit_dir, t_min, t_max);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  if (hit != nullptr) *hit = impl_->makeHit(origin, unit_dir, rh.hit.primID, rh.hit.u, rh.hit.v);
  return true;
}

std::vector<RayHit> RayCaster::Impl::rawHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir,
                                             double t_min, double t_max) const {
  std::vector<RawHit> raw;
  CollectContext cc;
  rtcInitIntersectContext(&cc.ctx);
  cc.ctx.filter = collectFilter;
  cc.hits = &raw;
  cc.t_min = static_cast<float>(t_min);
  RTCRayHit rh = makeRayHit(origin, unit_dir, t_min, t_max);
  rtcIntersect1(scene, &cc.ctx, &rh);

  // Embree may report a primitive more than once (BVH leaves overlap): keep one per primitive.
  std::sort(raw.begin(), raw.end(),
            [](const RawHit& a, const RawHit& b) { return a.prim != b.prim ? a.prim < b.prim : a.t < b.t; });
  raw.erase(std::unique(raw.begin(), raw.end(), [](const RawHit& a, const RawHit& b) { return a.prim == b.prim; }),
            raw.end());
  std::vector<RayHit> hits;
  hits.reserve(raw.size());
  for (const RawHit& r : raw) {
    RayHit h = makeHit(origin, unit_dir, r.prim, r.u, r.v);
    if (h.t > t_min && h.t < t_max) hits.push_back(h);
  }
  std::sort(hits.begin(), hits.end(),
            [](const RayHit& a, const RayHit& b) { return a.t != b.t ? a.t < b.t : a.triangle < b.triangle; });
  return hits;
}

namespace {
// A ray through a shared edge or vertex hits each adjacent triangle at the same t: one crossing.
// With `piece_of`, only hits of the same piece merge.
std::vector<RayHit> mergeCrossings(const std::vector<RayHit>& hits, const std::vector<int>* piece_of) {
  std::vector<RayHit> merged;
  merged.reserve(hits.size());
  for (const RayHit& h : hits) {
    bool dup = false;
    for (auto it = merged.rbegin(); it != merged.rend(); ++it) {
      if (!(std::abs(it->t - h.t) <= 1e-9 * (1.0 + std::abs(h.t)))) break;
      if (it->entering == h.entering && (piece_of == nullptr || (*piece_of)[it->triangle] == (*piece_of)[h.triangle])) {
        dup = true;
        break;
      }
      if (piece_of == nullptr) break;
    }
    if (!dup) merged.push_back(h);
  }
  return merged;
}
}  // namespace

void RayCaster::Impl::labelPieces() {
  // Triangles sharing an edge are one piece (union-find); a piece is closed when each of its
  // edges is used an even number of times (twice for a manifold).
  const int nt = static_cast<int>(mesh.triangles.size());
  std::vector<int> parent(nt);
  for (int i = 0; i < nt; ++i) parent[i] = i;
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<std::pair<std::pair<int, int>, int>> edges;
  edges.reserve(3 * static_cast<std::size_t>(nt));
  for (int i = 0; i < nt; ++i)
    for (int k = 0; k < 3; ++k) {
      int a = mesh.triangles[i][k], b = mesh.triangles[i][(k + 1) % 3];
      if (a > b) std::swap(a, b);
      edges.push_back({{a, b}, i});
    }
  std::sort(edges.begin(), edges.end());
  bool all_even = true;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j].first == edges[i].first) {
      const int ra = find(edges[i].second), rb = find(edges[j].second);
      if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      ++j;
    }
    if ((j - i) % 2 != 0) all_even = false;
    i = j;
  }
  piece_of.assign(nt, 0);
  std::vector<int> label(nt, -1);
  pieces = 0;
  for (int i = 0; i < nt; ++i) {
    const int r = find(i);
    if (label[r] < 0) label[r] = pieces++;
    piece_of[i] = label[r];
  }
  union_of_pieces = pieces > 1 && all_even;
  box.setEmpty();
  for (const auto& v : mesh.vertices) box.extend(v);
  diag = box.diagonal().norm();
}

std::vector<char> RayCaster::Impl::insidePieces(const Eigen::Vector3d& p, const Eigen::Vector3d& dir,
                                                double t_min) const {
  std::vector<char> in(pieces, 0), seen(pieces, 0);
  for (const RayHit& h : rawHits(p, dir, t_min, 1e30)) {
    const int k = piece_of[h.triangle];
    if (seen[k]) continue;
    seen[k] = 1;
    in[k] = h.entering ? 0 : 1;  // the nearest crossing leaves the piece: p is inside it
  }
  return in;
}

std::vector<RayHit> RayCaster::Impl::unionHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                                               double t_max) const {
  // The line is walked from a point outside the bounding box, where no piece contains it, so
  // the count of pieces containing the point is known; a crossing is the union's when it takes
  // that count from 0 to 1 (entering) or from 1 to 0 (leaving). Only those in (t_min, t_max)
  // are returned, with t measured from `origin`.
  const double back = (origin - box.center()).norm() + diag + 1.0;
  const Eigen::Vector3d start = origin - back * dir;
  std::vector<char> in(pieces, 0);
  int count = 0;
  std::vector<RayHit> out;
  for (RayHit h : mergeCrossings(rawHits(start, dir, 0.0, back + t_max), &piece_of)) {
    const int k = piece_of[h.triangle];
    const bool was = in[k] != 0;
    const bool now = h.entering;
    if (was == now) continue;  // a repeated crossing (grazing ray): no change
    in[k] = now ? 1 : 0;
    const int before = count;
    count += now ? 1 : -1;
    const bool boundary = (before == 0 && count == 1) || (before == 1 && count == 0);
    h.t = (h.point - origin).dot(dir);
    if (boundary && h.t > t_min && h.t < t_max) out.push_back(h);
  }
  return out;
}

std::vector<RayHit> RayCaster::allHits(const Eigen::Vector3d& origin, const Eigen::Vector3d& unit_dir, double t_min,
                                       double t_max) const {
  if (impl_->union_of_pieces) return impl_->unionHits(origin, unit_dir, t_min, t_max);
  return mergeCrossings(impl_->rawHits(origin, unit_dir, t_min, t_max), nullptr);
}

bool RayCaster::closestPoint(const Eigen::Vector3d& p, ClosestPoint* out, double max_distance) const {
  PointQueryData d;
  d.mesh = &impl_->mesh;
  d.p = p;
  RTCPointQuery q;
  q.x = static_cast<float>(p.x());
  q.y = static_cast<float>(p.y());
  q.z = static_cast<float>(p.z());
  q.time = 0.0f;
  q.radius = toFloatT(max_distance);
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(impl_->scene, &q, &ctx, pointQueryCallback, &d);
  if (!d.found || !(d.best.distance <= max_distance)) return false;
  if (out != nullptr) *out = d.best;
  return true;
}

int RayCaster::numPieces() const { return impl_->pieces; }
bool RayCaster::isUnionOfPieces() const { return impl_->union_of_pieces; }

bool RayCaster::inside(const Eigen::Vector3d& p) const {
  if (impl_->union_of_pieces) {
    for (char c : impl_->insidePieces(p, kProbeDir, 0.0))
      if (c) return true;
    return false;
  }
  RayHit h;
  return firstHit(p, kProbeDir, &h) && !h.entering;
}

bool RayCaster::isSurface(const Eigen::Vector3d& p, int triangle) const {
  if (!impl_->union_of_pieces) return true;
  RAYGRASP_CHECK(triangle >= 0 && triangle < static_cast<int>(impl_->piece_of.size()), "isSurface: triangle in range");
  const int own = impl_->piece_of[triangle];
  // Along the face normal's side: the ray starts on its own piece, which is skipped.
  const std::vector<char> in = impl_->insidePieces(p, kProbeDir, 1e-12 * (1.0 + impl_->diag));
  for (int k = 0; k < impl_->pieces; ++k)
    if (k != own && in[k]) return false;
  return true;
}

}  // namespace raygrasp

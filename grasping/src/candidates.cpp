#include "raygrasp/grasping/candidates.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"

namespace raygrasp {

std::uint64_t candidateSeed(std::uint64_t seed, std::uint64_t index) {
  SplitMix64 a(seed);
  const std::uint64_t s = a.next();
  SplitMix64 b(s ^ (index * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull));
  return b.next();
}

SurfaceSampler::SurfaceSampler(const TriangleMesh& mesh) : mesh_(&mesh) {
  cumulative_area_.resize(mesh.triangles.size());
  double acc = 0.0;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    acc += 0.5 * (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]).norm();
    cumulative_area_[i] = acc;
  }
  RAYGRASP_CHECK(acc > 0.0, "SurfaceSampler needs a mesh with area (validateMesh first)");
}

SurfaceSampler::SurfaceSampler(const RayCaster& caster) : SurfaceSampler(caster.mesh()) {
  if (!caster.isUnionOfPieces()) return;
  const TriangleMesh& mesh = *mesh_;
  // The triangle cut into kSplit^2 congruent sub-triangles (lines parallel to its edges); their
  // centroids are the probes.
  constexpr int kSplit = 5;
  std::vector<Eigen::Vector3d> bary;  // barycentric (w0, w1, w2)
  for (int i = 0; i < kSplit; ++i)
    for (int j = 0; i + j < kSplit; ++j) {
      bary.emplace_back((i + 1.0 / 3.0) / kSplit, (j + 1.0 / 3.0) / kSplit, 0.0);  // upward sub-triangle
      if (i + j + 1 < kSplit) bary.emplace_back((i + 2.0 / 3.0) / kSplit, (j + 2.0 / 3.0) / kSplit, 0.0);  // downward
    }
  for (auto& w : bary) w.z() = 1.0 - w.x() - w.y();
  double acc = 0.0, prev = 0.0;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    const double area = cumulative_area_[i] - prev;
    prev = cumulative_area_[i];
    int boundary = 0;
    for (const Eigen::Vector3d& w : bary) {
      const Eigen::Vector3d x = w.x() * mesh.vertices[t[0]] + w.y() * mesh.vertices[t[1]] + w.z() * mesh.vertices[t[2]];
      if (caster.isSurface(x, static_cast<int>(i))) ++boundary;
    }
    // sampleSurface's rejection keeps a drawn triangle's exposed part only, so a weight of the
    // full area keeps the draws area-uniform on the boundary; only triangles whose probes are
    // all internal are down-weighted.
    acc += boundary > 0 ? area : area / 50.0;
    cumulative_area_[i] = acc;
  }
}

Eigen::Vector3d SurfaceSampler::sample(SplitMix64& rng, int* triangle) const {
  const double x = rng.uniform() * cumulative_area_.back();
  auto it = std::upper_bound(cumulative_area_.begin(), cumulative_area_.end(), x);
  if (it == cumulative_area_.end()) --it;
  const int ti = static_cast<int>(it - cumulative_area_.begin());
  const Eigen::Vector3i& t = mesh_->triangles[ti];
  // Uniform in the triangle: sqrt trick (Osada et al. 2002).
  const double r1 = std::sqrt(rng.uniform()), r2 = rng.uniform();
  if (triangle != nullptr) *triangle = ti;
  return (1.0 - r1) * mesh_->vertices[t[0]] + r1 * (1.0 - r2) * mesh_->vertices[t[1]] + r1 * r2 * mesh_->vertices[t[2]];
}

bool SurfaceSampler::sampleSurface(SplitMix64& rng, const RayCaster& caster, Eigen::Vector3d* p, int* triangle) const {
  for (int draw = 0; draw < 32; ++draw) {
    int t = -1;
    const Eigen::Vector3d x = sample(rng, &t);
    if (caster.isSurface(x, t)) {
      *p = x;
      if (triangle != nullptr) *triangle = t;
      return true;
    }
  }
  return false;
}

namespace {

// The finger ray from outside toward the centre along -d; contact = first (entering) surface point.
bool contactFromOutside(const RayCaster& caster, const Eigen::Vector3d& c, const Eigen::Vector3d& d, double L,
                        CandidateContacts* out, const char* name) {
  RayHit h;
  ++out->rays;
  if (!caster.firstHit(c + L * d, -d, &h, 0.0, L)) {
    out->failure = std::string(name) + " meets no surface before the centre";
    return false;
  }
  if (!h.entering) {
    out->failure = std::string(name) + " meets an inward-facing surface first";
    return false;
  }
  out->p_W.push_back(h.point);
  out->n_W.push_back(h.normal);
  out->triangles.push_back(h.triangle);
  return true;
}

}  // namespace

CandidateContacts generateCandidate(const RayCaster& caster, const SurfaceSampler& sampler, int num_contacts,
                                    double friction, SplitMix64& rng, const RobustnessOptions* footprint) {
  RAYGRASP_CHECK(num_contacts >= 2 && num_contacts <= 4, "2..4 contacts");
  RAYGRASP_CHECK(friction > 0.0, "friction > 0");
  const TriangleMesh& mesh = caster.mesh();
  CandidateContacts out;

  // 1. Contact 1, area-uniform on the boundary.
  int t1 = -1;
  Eigen::Vector3d p1;
  if (!sampler.sampleSurface(rng, caster, &p1, &t1)) {
    out.failure = "no boundary point drawn (internal faces only)";
    return out;
  }
  const Eigen::Vector3i& tri = mesh.triangles[t1];
  Eigen::Vector3d n1 =
      (mesh.vertices[tri[1]] - mesh.vertices[tri[0]]).cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]]).normalized();
  if (footprint != nullptr) {
    const RobustnessProbe probe = probeRobustness(caster, p1, n1, *footprint);
    out.rays += probe.rays;
    n1 = probe.footprint_normal_W;
  }

  // 2. Ray 2: -n1 tilted by |N(0, atan mu)|, capped below 90 deg so it still goes inward.
  const double sigma = std::atan(friction);
  const double tilt = std::min(std::abs(rng.normal()) * sigma, 85.0 * M_PI / 180.0);
  const double azimuth = rng.uniform(0.0, 2.0 * M_PI);
  const Eigen::Vector3d e1 = anyPerpendicular(n1), e2 = n1.cross(e1);
  const Eigen::Vector3d d2 =
      (std::cos(tilt) * (-n1) + std::sin(tilt) * (std::cos(azimuth) * e1 + std::sin(azimuth) * e2)).normalized();

  // 3. Contact 2: an inside -> outside crossing of ray 2 (random among several).
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh.vertices) box.extend(v);
  const double diag = (box.max() - box.min()).norm();
  ++out.rays;
  std::vector<RayHit> hits = caster.allHits(p1, d2, 1e-9 * diag + 1e-12, 2.0 * diag);
  hits.erase(std::remove_if(hits.begin(), hits.end(), [t1](const RayHit& h) { return h.entering || h.triangle == t1; }),
             hits.end());
  if (hits.empty()) {
    out.failure = "ray 2 never leaves the object";
    return out;
  }
  const RayHit& exit = hits[rng.index(static_cast<int>(hits.size()))];
  out.p_W = {p1, exit.point};
  out.n_W = {n1, exit.normal};
  out.triangles = {t1, exit.triangle};

  // 4. Centre and axis.
  const Eigen::Vector3d c = 0.5 * (p1 + exit.point);
  out.center_W = c;
  const double gap = (p1 - exit.point).norm();
  if (!(gap > 1e-9 * diag)) {
    out.failure = "contacts 1 and 2 coincide";
    return out;
  }
  if (num_contacts == 2) {
    out.ok = true;
    return out;
  }
  const Eigen::Vector3d a = (p1 - exit.point) / gap;
  const Eigen::Vector3d b1 = anyPerpendicular(a), b2 = a.cross(b1);
  const double psi = rng.uniform(0.0, 2.0 * M_PI);
  auto around = [&](double azim) { return std::cos(azim) * b1 + std::sin(azim) * b2; };
  const double L = 2.0 * diag;  // from well outside the object

  // 5. Rays 5a / 5b and contacts 3 / 4.
  if (num_contacts == 3) {
    const double phi = rng.uniform(M_PI / 2.0, 2.0 * M_PI / 3.0);  // 90 .. 120 deg from contact 1
    const Eigen::Vector3d d3 = std::cos(phi) * a + std::sin(phi) * around(psi);
    if (!contactFromOutside(caster, c, d3, L, &out, "ray 5a")) return out;
  } else {
    const double phi = rng.uniform(M_PI / 2.0, 2.0 * M_PI / 3.0);  // 90 .. 120 deg from contact 1
    const double sep = rng.uniform(2.0 * M_PI / 3.0, M_PI);        // 120 .. 180 deg apart around a
    const Eigen::Vector3d d3 = std::cos(phi) * a + std::sin(phi) * around(psi);
    const Eigen::Vector3d d4 = std::cos(phi) * a + std::sin(phi) * around(psi + sep);
    if (!contactFromOutside(caster, c, d3, L, &out, "ray 5a")) return out;
    if (!contactFromOutside(caster, c, d4, L, &out, "ray 5b")) return out;
  }
  out.ok = true;
  return out;
}

}  // namespace raygrasp

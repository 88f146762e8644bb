#pragma once
// Ray-cast grasp candidates (Borst, Fischer & Hirzinger 1999, §5) and the seeded random stream
// they draw from.
//
// 1. Contact 1: a point drawn area-uniformly on the surface, n1 its outward normal.
// 2. Ray 2 from contact 1 into the object along -n1, tilted by a Gaussian angle whose standard
//    deviation is the friction-cone half angle atan(mu) (uniform azimuth).
// 3. Contact 2: where ray 2 leaves the object (an inside -> outside crossing), drawn uniformly
//    among all such crossings on non-convex objects. Two fingers stop here.
// 4. The centre point c = (p1 + p2) / 2 and the grasp axis a = unit(p1 - p2).
// 5. Rays 5a (3 and 4 fingers) and 5b (4 fingers), d = cos(phi) a + sin(phi) u(azimuth), tilted
//    away from contact 1 (the thumb, which opposes the other fingers) by phi ~ U[90, 120] deg:
//    - 3 fingers: from the configuration perpendicular to the axis (phi = 90) to the planar
//      120-degree one (phi = 120);
//    - 4 fingers: the two rays are also separated in azimuth around a by U[120, 180] deg, so the
//      draws span the planar 120-degree configuration (phi = 120, both rays in one plane with a:
//      thumb at 0, fingers at 120, 180, 240 deg), the perpendicular cross (phi = 90, 180 apart)
//      and the tetrahedral one (phi = 109.47, 120 apart).
//    The contact is the first surface point met by a ray cast from outside the object toward the
//    centre, c + L d -> c (the finger approaches from outside along d), which is entering.
// Contact 1 is meant for the thumb; the planner assigns the others to fingers (see planner.hpp).

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/geometry/random.hpp"
#include "raygrasp/grasping/robust_contact.hpp"

namespace raygrasp {

/// The seed of candidate `index` of a plan seeded with `seed`: independent of threads and of n.
std::uint64_t candidateSeed(std::uint64_t seed, std::uint64_t index);

/// Area-uniform sampling of surface points.
class SurfaceSampler {
 public:
  explicit SurfaceSampler(const TriangleMesh& mesh);
  /// For `caster`'s mesh. On a union of overlapping pieces (RayCaster::isUnionOfPieces) a
  /// triangle none of whose 25 sub-triangle centroids is boundary is drawn with 1/50 of its
  /// area (the others with their area), and sampleSurface rejects internal draws: most of a
  /// V-HACD decomposition's faces lie inside another piece, and drawing by area alone would
  /// spend nearly every draw on them. Area-uniform on the boundary except for the exposed slivers
  /// of triangles whose probes all miss them.
  explicit SurfaceSampler(const RayCaster& caster);
  /// A point on triangle *triangle (area-weighted), uniform inside it.
  Eigen::Vector3d sample(SplitMix64& rng, int* triangle) const;
  /// sample() redrawn (up to 32 times) until the point is on the solid's boundary
  /// (RayCaster::isSurface: a face inside another piece of a union mesh is not surface; on a
  /// single piece the first draw is kept). False if every draw was internal.
  bool sampleSurface(SplitMix64& rng, const RayCaster& caster, Eigen::Vector3d* p, int* triangle) const;

 private:
  const TriangleMesh* mesh_;
  std::vector<double> cumulative_area_;
};

struct CandidateContacts {
  bool ok = false;
  std::string failure;                    ///< why not ok, e.g. "ray 2 has no exit"
  std::vector<Eigen::Vector3d> p_W, n_W;  ///< contacts and outward unit normals
  std::vector<int> triangles;
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();
  int rays = 0;  ///< rays cast
};

/// One candidate with `num_contacts` (2, 3 or 4) contacts. `friction` > 0 sets the ray-2 spread.
/// With `footprint` set, n1 (the axis of ray 2 and contact 1's normal) is contact 1's
/// pad-footprint normal (probeRobustness with these options) instead of its triangle's normal:
/// on a noisy scanned surface the triangle normal is off by tens of degrees, and the pair would
/// be drawn around a direction the pad does not see.
CandidateContacts generateCandidate(const RayCaster& caster, const SurfaceSampler& sampler, int num_contacts,
                                    double friction, SplitMix64& rng, const RobustnessOptions* footprint = nullptr);

}  // namespace raygrasp

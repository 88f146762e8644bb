// The planner as stages over candidate records: set-up -> a generator stage (contacts: §5 +
// §7 + the §6 spread/support filters, then the hand pose search; approach / antipodal: the
// hand-first stage) -> the quality and ranking stage -> best of n -> certification of the kept
// grasps. Every candidate starts Pending and ends in exactly one outcome. Candidates are
// independent (own seed, own record), so any stage may run them in any order on any number of
// threads (forEachIndex) without changing the result.
#include "raygrasp/grasping/planner.hpp"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <cmath>
#include <limits>
#include <sstream>
#include <functional>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/geometry/occupancy.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/grasping/candidates.hpp"
#include "raygrasp/grasping/quality.hpp"
#include "raygrasp/grasping/robust_contact.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/hand/finger_closing.hpp"
#include "raygrasp/hand/kinematics.hpp"
#include "quality_core.hpp"

namespace raygrasp {

namespace {
using Clock = std::chrono::steady_clock;

// One arena per thread count for the whole process. With Debian's oneTBB 2021.8 a task_arena
// made after an earlier one was destroyed often gets no worker at all (measured: benchmarks/
// bench_planner's repeated 2-thread plans ran every candidate on the calling thread from the
// second plan on), so arenas are kept, not made per call. task_arena::execute is thread-safe.
tbb::task_arena& arenaFor(int threads) {
  static std::mutex mutex;
  static std::map<int, std::unique_ptr<tbb::task_arena>> arenas;
  std::lock_guard<std::mutex> lock(mutex);
  auto& a = arenas[threads];
  if (!a) a = std::make_unique<tbb::task_arena>(threads);
  return *a;
}

// fn(i) for i in [0, n): in order on the calling thread with one thread, else in the thread
// count's arena (any order; fn must only touch slot i's state).
template <class Fn>
void forEachIndex(int threads, int n, const Fn& fn) {
  if (n <= 0) return;
  if (threads == 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  arenaFor(threads).execute([&] {
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 1), [&](const tbb::blocked_range<int>& r) {
      for (int i = r.begin(); i != r.end(); ++i) fn(i);
    });
  });
}

struct CandidateRecord {
  CandidateOutcome outcome = CandidateOutcome::Pending;
  PlannedGrasp grasp;
  std::vector<FingertipTarget> targets;  // contacts generator: the pose search's input
  double score = 0.0;                    // ranking key (rankingScore)
  double t_gen = 0, t_robust = 0, t_filter = 0, t_collision = 0, t_quality = 0;
  long long rays = 0;
};

// The ranking key of a grasp whose quality is known, and whether it is accepted. Two point
// contacts are never force-closure (quality 0); a parallel jaw holds by the pads' torsional
// friction when the pair is antipodal (Nguyen 1988): the contact line inside both friction
// cones. With point contacts such pairs rank by their margin to the cone boundary; with soft
// contacts (torsional friction > 0) the pads' torsion makes antipodal (and nearly antipodal)
// pairs force-closure, so the certified quality accepts and ranks them, as for more fingers,
// and the margin is only reported.
// Whether a grasp's ranking score is its certified quality (rankingScore): every grasp but a
// two-contact one with point contacts, which ranks by its antipodal margin.
bool scoreIsQuality(const PlannedGrasp& g, bool soft) { return g.contacts.size() != 2 || soft; }

bool rankingScore(PlannedGrasp& g, double friction, bool soft, double* score) {
  if (g.contacts.size() == 2) {
    const Contact& c0 = g.contacts[0].contact;
    const Contact& c1 = g.contacts[1].contact;
    const Eigen::Vector3d line = (c1.position - c0.position).normalized();
    const double a0 = std::acos(std::clamp(line.dot(-c0.normal), -1.0, 1.0));
    const double a1 = std::acos(std::clamp((-line).dot(-c1.normal), -1.0, 1.0));
    g.antipodal_margin_rad = std::atan(friction) - std::max(a0, a1);
    if (!scoreIsQuality(g, soft)) {
      *score = g.antipodal_margin_rad;
      return g.antipodal_margin_rad > 0.0;
    }
  }
  *score = g.quality.value;
  return g.quality.force_closure;
}

// Soft contacts when the hand's pads give torsional friction (planner_contact.cpp).
void setContactModel(PlannedGrasp& grasp, double gamma_m) {
  if (gamma_m > 0.0) {
    grasp.contact_model = ContactModel::Soft;
    grasp.torsional_friction_m = gamma_m;
  }
}

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Rotation taking unit a to unit b. When they point apart (a.b < 0), a half turn about a
// perpendicular of a first takes a to -a, and the shortest-arc rotation takes -a on to b: the
// shortest-arc quaternion of nearly opposite vectors is ill-conditioned (its error grows as
// eps / (1 + a.b): ~1e-6 rad for an approach straight down a hand's axis), and the approach
// generator measures the hand's travel along R a with a front sampled for a (approachDistance).
Eigen::Matrix3d rotationTaking(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  if (a.dot(b) >= 0.0) return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
  const Eigen::Matrix3d half = Eigen::AngleAxisd(M_PI, a.unitOrthogonal()).toRotationMatrix();
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(-a), b).toRotationMatrix() * half;
}

// The pads of a hand at one point of its closing path, across the approach axis z_H: the
// closing axis and opening (the pad pair farthest apart across the approach: the thumb against
// the other fingers' mean for a hand whose thumb opposes them, or two fingers facing each other,
// the object then centred on the circle through them and the thumb; the opening is the gap
// between the pads' surfaces), where the object's centre goes across the approach, and the
// pads' mean depth along it.
struct PadSpan {
  double t = 0.0;                                     ///< fraction of the closing path
  double opening = 0.0;                               ///< m
  double depth = 0.0;                                 ///< the pads' mean depth along the approach in H
  Eigen::Vector3d mid_H = Eigen::Vector3d::Zero();    ///< across the approach
  Eigen::Vector3d axis_H = Eigen::Vector3d::UnitX();  ///< unit, across the approach
};

PadSpan padSpan(const HandModel& hand, const std::vector<Eigen::VectorXd>& q) {
  const int k = hand.numFingers();
  const Eigen::Vector3d z_H = hand.approachAxis_H();
  PadSpan span;
  std::vector<Eigen::Vector3d> pads;
  for (int f = 0; f < k; ++f) {
    const Eigen::Vector3d p_H = fingertipFK(hand, f, q[f]).p_H;
    span.depth += p_H.dot(z_H) / k;
    pads.push_back(p_H - p_H.dot(z_H) * z_H);
  }
  Eigen::Vector3d others = Eigen::Vector3d::Zero();
  for (int f = 1; f < k; ++f) others += pads[f] / (k - 1);
  Eigen::Vector3d u = others - pads[0];
  for (int f = 1; f < k; ++f)
    for (int g = f + 1; g < k; ++g)
      if ((pads[g] - pads[f]).norm() > 1.2 * u.norm()) u = pads[g] - pads[f];
  span.opening = u.norm() - 2.0 * hand.padRadius_m();
  span.mid_H = 0.5 * (others + pads[0]);
  for (int f = 1; f < k; ++f)
    for (int g = f + 1; g < k; ++g) {
      if ((pads[g] - pads[f] - u).norm() > 1e-12) continue;
      // Two fingers facing each other with the thumb between them: the object goes where it
      // touches all three pads, the centre of the circle through them (across the approach).
      const Eigen::Vector3d e = (pads[g] - pads[f]).normalized(), m0 = 0.5 * (pads[f] + pads[g]);
      const Eigen::Vector3d w = pads[0] - m0 - (pads[0] - m0).dot(e) * e;  // thumb off the pair's line
      const double h = 0.5 * (pads[g] - pads[f]).norm();
      span.mid_H = m0;
      if (w.norm() > 1e-9) {
        const double x = (w.squaredNorm() - h * h) / (2.0 * w.norm());  // centre along w from m0
        span.mid_H = m0 + x * w.normalized();
        span.opening = 2.0 * (std::hypot(x, h) - hand.padRadius_m());
      }
    }
  span.axis_H = u.norm() > 1e-9 ? Eigen::Vector3d(u.normalized()) : z_H.unitOrthogonal();
  return span;
}

// Where a preshape takes a cross-section of a body extruded along the approach (issue 14; the
// placement GraspIt!'s auto-grasp leaves to its random approaches), its centre on the line e from
// the thumb's pad towards the other pads' mean. Two shapes of half-width R: a round section (a
// disk of radius R across the approach axis) and a slab (two parallel planes R either side of
// the centre across e, unbounded along the approach and along the pads' row, z x e): the long
// section a row of fingers lies along, thumb and fingers closing onto its two faces. Each pad
// follows its closing path (sampled at kPathSteps points) until it first comes within R + pad
// radius of the centre (disk) or of its plane through the centre (slab); there it touches with
// the section's inward normal (radial; +-e). A centre is valid when no pad starts inside, at
// least `need` pads touch, each within the pad-angle limit of its face (a pad that meets the
// section with its side or back closes on nothing: closeAndRecord's rule), and the touching
// pads' inward normals leave no angular gap of pi or more (disk: they span the section's plane
// without friction; a wider gap, which friction alone closes, mostly fails the certified 3-D
// test on real bodies) or touch both faces (slab: the normals +-e leave a gap of exactly pi).
// So a preshape whose pads sweep past a narrow section before they face it, or reach it only
// with their tips turned back towards the palm, takes no such section. The fit is the middle of
// the longest run of valid centres (2 mm apart), so a section that is not quite round is still
// taken; its depth is the touching pads' mean depth along the approach where they touch, which
// for fingertips that curl in towards the palm lies below their open depth.
enum class SectionShape { Disk, Slab };

struct DiskFit {
  bool ok = false;
  Eigen::Vector3d centre_H = Eigen::Vector3d::Zero();  ///< across the approach
  double depth = 0.0;
  std::vector<int> touch_step;      ///< per finger: the path sample where its pad touches; -1: none
  std::vector<double> touch_angle;  ///< per finger touching: its inward normal's angle about the approach
};

constexpr int kPathSteps = 64;
constexpr double kDiskStep_m = 2e-3;

// Pads that must touch for a closing to hold: both of a two-finger hand's, three of more.
int padsNeeded(int fingers) { return fingers == 2 ? 2 : 3; }

// Per finger: its pad's centre and face normal at the kPathSteps + 1 samples of its closing
// path from the preshape q_pre (hand frame).
struct PadPaths {
  std::vector<std::vector<Eigen::Vector3d>> p_H, n_H;
};

PadPaths padPaths(const HandModel& hand, const std::vector<Eigen::VectorXd>& q_pre) {
  const int k = hand.numFingers();
  PadPaths paths{std::vector<std::vector<Eigen::Vector3d>>(k), std::vector<std::vector<Eigen::Vector3d>>(k)};
  for (int f = 0; f < k; ++f)
    for (int s = 0; s <= kPathSteps; ++s) {
      const auto tip = fingertipFK(hand, f, closingPath(hand, f, q_pre[f], static_cast<double>(s) / kPathSteps));
      paths.p_H[f].push_back(tip.p_H);
      paths.n_H[f].push_back(tip.n_H);
    }
  return paths;
}

// The touching pads hold the section: at least `need` of them, their inward normals' angles
// (about the approach axis) leaving no gap of max_gap or more.
bool padsHoldSection(std::vector<double> angles, int need, double max_gap) {
  if (static_cast<int>(angles.size()) < need) return false;
  std::sort(angles.begin(), angles.end());
  double gap = angles.front() + 2.0 * M_PI - angles.back();
  for (std::size_t g = 1; g < angles.size(); ++g) gap = std::max(gap, angles[g] - angles[g - 1]);
  return gap < max_gap;
}

double sectionMaxGap(SectionShape shape) { return shape == SectionShape::Slab ? M_PI + 1e-6 : M_PI; }

// Per preshape: fits[j] for R = j * kDiskStep_m, j = 0 .. while R is below half the opening.
std::vector<DiskFit> diskFits(const HandModel& hand, const std::vector<Eigen::VectorXd>& q_pre, const PadSpan& span0,
                              SectionShape shape) {
  const int k = hand.numFingers();
  const int need = padsNeeded(k);
  const bool slab = shape == SectionShape::Slab;
  const Eigen::Vector3d z = hand.approachAxis_H();
  const double r = hand.padRadius_m(), max_angle = hand.maxPadAngle_rad();
  const double max_gap = sectionMaxGap(shape);
  const PadPaths paths = padPaths(hand, q_pre);
  const std::vector<std::vector<Eigen::Vector3d>>&pad = paths.p_H, &normal = paths.n_H;
  // The search line: through the span's centre, from the thumb's pad towards the others' mean.
  Eigen::Vector3d others = Eigen::Vector3d::Zero();
  for (int f = 1; f < k; ++f) others += pad[f][0] / (k - 1);
  Eigen::Vector3d e = others - pad[0][0];
  e -= e.dot(z) * z;
  e = e.norm() > 1e-9 ? Eigen::Vector3d(e.normalized()) : span0.axis_H;
  const Eigen::Vector3d e1 = e, e2 = z.cross(e);
  const double reach = 0.5 * std::max(span0.opening, 0.0) + 4.0 * r;
  const int half = static_cast<int>(std::ceil(reach / kDiskStep_m));
  const int radii = static_cast<int>(std::ceil(0.5 * span0.opening / kDiskStep_m));
  std::vector<std::vector<DiskFit>> line(std::max(radii, 0), std::vector<DiskFit>(2 * half + 1));
  std::vector<std::vector<double>> dist(k, std::vector<double>(kPathSteps + 1));
  std::vector<std::vector<Eigen::Vector3d>> inward(k, std::vector<Eigen::Vector3d>(kPathSteps + 1));
  for (int x = -half; x <= half; ++x) {
    const Eigen::Vector3d c = span0.mid_H + x * kDiskStep_m * e;
    for (int f = 0; f < k; ++f)
      for (int s = 0; s <= kPathSteps; ++s) {
        Eigen::Vector3d d = pad[f][s] - c;
        d -= d.dot(z) * z;
        if (slab) d = d.dot(e) * e;
        dist[f][s] = d.norm();
        inward[f][s] = d.norm() > 1e-12 ? Eigen::Vector3d(-d.normalized()) : Eigen::Vector3d(-e);
      }
    for (int j = 0; j < radii; ++j) {
      const double R = j * kDiskStep_m;
      std::vector<double> angles;
      std::vector<int> step(k, -1);
      std::vector<double> angle(k, 0.0);
      double depth = 0.0;
      bool inside = false;
      for (int f = 0; f < k && !inside; ++f)
        for (int s = 0; s <= kPathSteps; ++s) {
          if (dist[f][s] > R + r) continue;
          if (s == 0) {
            inside = true;
            break;
          }
          if (std::acos(std::clamp(normal[f][s].dot(inward[f][s]), -1.0, 1.0)) <= max_angle) {
            angles.push_back(std::atan2(inward[f][s].dot(e2), inward[f][s].dot(e1)));
            step[f] = s;
            angle[f] = angles.back();
            depth += pad[f][s].dot(z);
          }
          break;
        }
      if (inside || !padsHoldSection(angles, need, max_gap)) continue;
      DiskFit& fit = line[j][x + half];
      fit.ok = true;
      fit.centre_H = c;
      fit.depth = depth / static_cast<double>(angles.size());
      fit.touch_step = std::move(step);
      fit.touch_angle = std::move(angle);
    }
  }
  // Per radius, the middle of the longest run of valid centres.
  std::vector<DiskFit> fits(line.size());
  for (std::size_t j = 0; j < line.size(); ++j) {
    int best_len = 0;
    for (int a = 0; a < static_cast<int>(line[j].size());) {
      if (!line[j][a].ok) {
        ++a;
        continue;
      }
      int b = a;
      while (b + 1 < static_cast<int>(line[j].size()) && line[j][b + 1].ok) ++b;
      if (b - a + 1 > best_len) {
        best_len = b - a + 1;
        fits[j] = line[j][(a + b) / 2];
      }
      a = b + 1;
    }
  }
  return fits;
}

// diskFits depends only on the hand's kinematics and the preshape, so it is computed once per
// hand and preshape and shared by every later plan (issue 14: it costs ~3 ms of dlr4 set-up).
// The key is the hand's source and name, the preshape's joint values and a fingerprint of its
// kinematics (pad radius; every pad's frame at the preshape and at its joint limits; exact, hex
// floats): hands built in memory or reloaded from an edited file under one name differ there.
std::shared_ptr<const std::vector<DiskFit>> cachedDiskFits(const HandModel& hand, const std::vector<Eigen::VectorXd>& q,
                                                           const PadSpan& span0, SectionShape shape) {
  std::ostringstream key;
  key << (shape == SectionShape::Slab ? "slab" : "disk") << '\n'
      << hand.source() << '\n'
      << hand.name() << std::hexfloat;
  for (const Eigen::VectorXd& q_f : q) {
    key << '|';
    for (Eigen::Index d = 0; d < q_f.size(); ++d) key << ' ' << q_f[d];
  }
  key << '|' << hand.padRadius_m();
  for (int f = 0; f < hand.numFingers(); ++f)
    for (const Eigen::VectorXd& q_f : {q[f], hand.jointLower(f), hand.jointUpper(f)}) {
      const PadFrame pad = fingertipFK(hand, f, q_f);
      for (int d = 0; d < 3; ++d) key << ' ' << pad.p_H[d] << ' ' << pad.n_H[d];
    }
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const std::vector<DiskFit>>> cache;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(key.str());
    if (it != cache.end()) return it->second;
  }
  auto fits = std::make_shared<const std::vector<DiskFit>>(diskFits(hand, q, span0, shape));
  std::lock_guard<std::mutex> lock(mutex);
  return cache.emplace(key.str(), fits).first->second;
}

// The fit of a section of width w: the grid radius at or above w / 2 (not ok beyond the grid).
const DiskFit* diskFitFor(const std::vector<DiskFit>& fits, double width) {
  const int j = static_cast<int>(std::ceil(0.5 * width / kDiskStep_m - 1e-9));
  if (j < 0 || j >= static_cast<int>(fits.size()) || !fits[j].ok) return nullptr;
  return &fits[j];
}

// Everything the stages share; read-only once set up.
struct PlanContext {
  const TriangleMesh& mesh;
  const HandModel& hand;
  const PlannerOptions& o;
  int k = 0, threads = 1;
  Generator generator = Generator::Contacts;
  bool has_support = false;
  Plane support_W;  ///< unit normal, when has_support
  double clearance = 0.0, diag = 0.0;
  RobustnessOptions robust;
  std::unique_ptr<RayCaster> caster;
  std::unique_ptr<SurfaceSampler> sampler;
  CollisionWorld world;
  Eigen::Vector3d torque_origin = Eigen::Vector3d::Zero();
  double torque_scale = 1.0;
  double gamma_m = 0.0;  ///< torsional friction of the pads; > 0: soft contacts
  // Hand-first generators.
  std::vector<std::string> preshape_names;
  std::vector<std::vector<Eigen::VectorXd>> preshapes;
  double standoff_max = 0.0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  ///< of the mesh vertices
  ClosingScene scene;
  std::vector<std::vector<int>> coupled_groups;  ///< fingers tied by cross-finger couplings (2+ each)
  std::vector<PadSpan> span;                     ///< per preshape: its pads in the preshape
  std::vector<std::shared_ptr<const std::vector<DiskFit>>>
      disk_fits;  ///< per preshape: round sections (cachedDiskFits)
  std::vector<std::shared_ptr<const std::vector<DiskFit>>> slab_fits;  ///< per preshape: slabs (cachedDiskFits)
  std::vector<PadPaths> pad_paths;     ///< per preshape: its pads along their closing paths
  std::vector<bool> judged;            ///< per preshape: it takes some round section, so its fits decide where it goes
  std::vector<bool> slab_judged;       ///< per preshape: it takes some slab, so its slab fits decide where it goes
  std::vector<double> palm_clearance;  ///< per preshape: the pads' midpoint ahead of the palm's front
  std::vector<ApproachFront> fronts;   ///< per preshape: approachDistance's ray origins along the approach axis
  double max_opening = 0.0;            ///< the widest preshape opening (PadSpan::opening)
  PlanContext(const TriangleMesh& m, const HandModel& h, const PlannerOptions& opt) : mesh(m), hand(h), o(opt) {}
};

// Outward unit normal of triangle t.
Eigen::Vector3d faceNormal(const TriangleMesh& mesh, int t) {
  const Eigen::Vector3i& tri = mesh.triangles[t];
  return (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
      .cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]])
      .normalized();
}

// ---- Contacts generator ---------------------------------------------------------------------

// §5 generation, §7 robust placement, §6 spread and support filters: cheap and alike for all
// candidates; needs only the ray caster. Survivors stay Pending with their pose-search targets.
void contactsStage(const PlanContext& c, int i, CandidateRecord& rec) {
  const PlannerOptions& o = c.o;
  const int k = c.k;
  SplitMix64 rng(candidateSeed(o.seed, static_cast<std::uint64_t>(i)));
  Clock::time_point t0 = Clock::now();
  const CandidateContacts cand =
      generateCandidate(*c.caster, *c.sampler, k, o.friction, rng, o.pad_footprint_normals ? &c.robust : nullptr);
  rec.rays += cand.rays;
  Clock::time_point t1 = Clock::now();
  rec.t_gen = secondsBetween(t0, t1);
  if (!cand.ok) {
    rec.outcome = CandidateOutcome::GenerationFailed;
    return;
  }
  PlannedGrasp& g = rec.grasp;
  g.candidate = i;
  g.friction = o.friction;
  setContactModel(g, c.gamma_m);
  for (int j = 0; j < k; ++j) {
    PlacedContact pc;
    if (o.robust_placement) {
      pc = placeRobustly(*c.caster, cand.p_W[j], cand.n_W[j], cand.triangles[j], c.robust);
    } else {
      const RobustnessProbe probe = probeRobustness(*c.caster, cand.p_W[j], cand.n_W[j], c.robust);
      pc.p_W = cand.p_W[j];
      pc.n_W = cand.n_W[j];
      pc.triangle = cand.triangles[j];
      pc.robustness = probe.robustness;
      pc.rays = probe.rays;
      pc.footprint_n_W = probe.footprint_normal_W;
    }
    rec.rays += pc.rays;
    PlannedContact meta;
    meta.contact.position = pc.p_W;
    meta.contact.normal = o.pad_footprint_normals ? pc.footprint_n_W : pc.n_W;
    meta.triangle = pc.triangle;
    meta.robustness = pc.robustness;
    meta.moved = pc.moved;
    meta.completed = !o.completed_triangles.empty() && o.completed_triangles[pc.triangle] != 0;
    g.contacts.push_back(meta);
  }
  Clock::time_point t2 = Clock::now();
  rec.t_robust = secondsBetween(t1, t2);

  // §6 filters, cheapest first.
  std::vector<FingertipTarget> targets(k);
  for (int j = 0; j < k; ++j) {
    targets[j].p_W = g.contacts[j].contact.position;
    targets[j].n_W = g.contacts[j].contact.normal;
  }
  const bool spread_ok = spreadFeasible(c.hand, targets);
  bool support_ok = true;
  if (spread_ok && c.has_support)
    for (const auto& t : targets)
      if (c.support_W.signedDistance(t.p_W) < c.clearance) support_ok = false;
  rec.t_filter = secondsBetween(t2, Clock::now());
  if (!spread_ok)
    rec.outcome = CandidateOutcome::Spread;
  else if (!support_ok)
    rec.outcome = CandidateOutcome::Support;
  else
    rec.targets = std::move(targets);  // only survivors keep theirs
}

// The hand filter (§6) for the Pending records: one pose search per survivor over the
// finger-to-contact assignments and its seeds; with the world given it keeps the palm out of
// the object and takes the first reachable collision-free pose. The few survivors cost ~100x
// the others, so with several threads all their seeds form one queue, seed-major (seed 0 of
// every survivor first): a thread is never left alone with one candidate's seeds, and a search
// that ends early rarely has later seeds solved in vain. The choice walks each search's seeds in
// order, so the result is the same for any thread count. Then the verdict: Reach, Collision,
// or the contacts in finger order.
void poseStage(const PlanContext& c, const HandPoseOptions& pose_options, std::vector<CandidateRecord>& records) {
  std::vector<int> alive;
  for (int i = 0; i < static_cast<int>(records.size()); ++i)
    if (records[i].outcome == CandidateOutcome::Pending) alive.push_back(i);
  const int m = static_cast<int>(alive.size());
  if (m == 0) return;
  std::vector<PoseSearch> searches;
  searches.reserve(m);
  for (int j = 0; j < m; ++j) {
    const Clock::time_point t0 = Clock::now();
    searches.emplace_back(c.hand, records[alive[j]].targets, pose_options);
    records[alive[j]].t_collision += secondsBetween(t0, Clock::now());
  }
  std::vector<std::vector<PoseSeed>> seeds_of(m);
  std::vector<std::vector<double>> seconds_of(m);
  std::vector<std::pair<int, int>> queue;  // (survivor, seed), seed-major
  int max_seeds = 0;
  for (int j = 0; j < m; ++j) {
    seeds_of[j].resize(searches[j].numSeeds());
    seconds_of[j].assign(searches[j].numSeeds(), 0.0);
    max_seeds = std::max(max_seeds, searches[j].numSeeds());
  }
  for (int s = 0; s < max_seeds; ++s)
    for (int j = 0; j < m; ++j)
      if (s < searches[j].numSeeds()) queue.emplace_back(j, s);
  std::vector<std::atomic<int>> first_end(m);
  for (auto& e : first_end) e.store(std::numeric_limits<int>::max());
  std::atomic<std::size_t> next{0};
  // One worker per thread pulls from the queue; a seed after one that ended its search is skipped.
  forEachIndex(c.threads, c.threads, [&](int) {
    for (std::size_t q; (q = next.fetch_add(1)) < queue.size();) {
      const auto [j, s] = queue[q];
      if (first_end[j].load() < s) continue;
      const Clock::time_point t0 = Clock::now();
      seeds_of[j][s] = searches[j].solveSeed(s);
      seconds_of[j][s] = secondsBetween(t0, Clock::now());
      if (PoseSearch::endsSearch(seeds_of[j][s])) {
        int cur = first_end[j].load();
        while (s < cur && !first_end[j].compare_exchange_weak(cur, s)) {}
      }
    }
  });
  for (int j = 0; j < m; ++j) {
    const int f = first_end[j].load();
    seeds_of[j].resize(f == std::numeric_limits<int>::max() ? searches[j].numSeeds() : f + 1);
    CandidateRecord& rec = records[alive[j]];
    for (double t : seconds_of[j]) rec.t_collision += t;  // seeds solved in vain too (0 when skipped)
    const HandPose pose = PoseSearch::choose(seeds_of[j]);
    rec.targets = {};
    if (!pose.reachable) {
      rec.outcome = CandidateOutcome::Reach;
      continue;
    }
    if (pose.collision) {
      rec.outcome = CandidateOutcome::Collision;
      continue;
    }
    PlannedGrasp& g = rec.grasp;
    g.X_WH = pose.X_WH;
    g.joint_angles = pose.joint_angles;
    // Contacts in finger order, so contacts[i] is finger i's.
    std::vector<PlannedContact> reordered(c.k);
    for (int f = 0; f < c.k; ++f) {
      const int src = pose.target_of_finger.empty() ? f : pose.target_of_finger[f];
      reordered[f] = g.contacts[src];
      reordered[f].finger = f;
    }
    g.contacts = std::move(reordered);
  }
}

// ---- Hand-first generators ------------------------------------------------------------------

// Issue 14: in a scan, approaches come from the sensor's side or from above; never from below
// the table (a direction rising more than 10 deg against the support normal).
bool approachAllowed(const PlanContext& c, const Eigen::Vector3d& a_W, const Eigen::Vector3d& p_W) {
  if (c.has_support && a_W.dot(c.support_W.normal) > std::sin(10.0 * M_PI / 180.0)) return false;
  if (!c.o.view_point_W.allFinite()) return true;
  const Eigen::Vector3d away = p_W - c.o.view_point_W;  // from the sensor to the object
  if (away.norm() > 0.0 && a_W.dot(away.normalized()) >= 0.0) return true;
  return c.has_support && a_W.dot(-c.support_W.normal) >= std::cos(M_PI / 4.0);
}

// The hand in its preshape at X_WH is free: no collision (object but the pads, support, other
// fingers, occupancy) and no pad centre inside the object; with `pads_off_surface` also no pad
// sphere reaching into the object by more than the closing's contact tolerance (a pad that
// starts in the surface stops there at once, its contact up to a pad radius inside the
// object). A pad sphere reaching into the
// support is tested first, analytically (the collision world's pad spheres against its plane):
// a jaw rolled so that one finger is under the table fails there without an FCL query.
bool preshapeFree(const PlanContext& c, const Eigen::Isometry3d& X_WH, const std::vector<Eigen::VectorXd>& q,
                  long long* rays, bool pads_off_surface = false) {
  std::vector<Eigen::Vector3d> pads(c.k);
  for (int f = 0; f < c.k; ++f) {
    pads[f] = X_WH * fingertipFK(c.hand, f, q[f]).p_H;
    if (c.o.check_collision && c.has_support && c.support_W.signedDistance(pads[f]) < c.hand.padRadius_m())
      return false;
  }
  const double overlap = c.hand.padRadius_m() - FingerClosingOptions{}.contact_tolerance_m;
  for (int f = 0; f < c.k; ++f) {
    ++*rays;
    if (c.caster->inside(pads[f])) return false;
    ClosestPoint cp;
    if (pads_off_surface && overlap > 0.0 && c.caster->closestPoint(pads[f], &cp, overlap)) return false;
  }
  if (!c.o.check_collision) return true;
  HandPose pose;
  pose.reachable = true;
  pose.X_WH = X_WH;
  pose.joint_angles = q;
  return !c.world.check(c.hand, pose).collision;
}

// The fingers closed from q_pre at X_WH (closeFinger each), fingers tied by a cross-finger
// coupling (URDF <mimic>, e.g. a jaw driven by one motor) stopped together where the first of
// them stops, so the coupling holds in the closed posture.
std::vector<FingerClosing> closeHand(const PlanContext& c, const Eigen::Isometry3d& X_WH,
                                     const std::vector<Eigen::VectorXd>& q_pre, bool link_contacts = false) {
  std::vector<FingerClosing> closed(c.k);
  FingerClosingOptions closing;
  closing.link_contacts = link_contacts;
  for (int f = 0; f < c.k; ++f) closed[f] = closeFinger(c.hand, f, X_WH, q_pre[f], c.scene, closing);
  for (const std::vector<int>& group : c.coupled_groups) {
    double t = 1.0;
    for (int f : group) t = std::min(t, closed[f].t);
    for (int f : group) {
      if (closed[f].t <= t) continue;
      closed[f].t = t;
      closed[f].q = closingPath(c.hand, f, q_pre[f], t);
      closed[f].stop = FingerStop::Open;  // held back by its master: touching is decided below
    }
  }
  return closed;
}

// A finger held back short of the object counts as touching when its pad is within
// kCoupledGap_m of the surface (the planner's pose tolerance, HandPoseOptions: 1 mm); its
// contact is then the surface point nearest the pad.
constexpr double kCoupledGap_m = 1e-3;

bool touchesAfterAll(const PlanContext& c, int f, const Eigen::Isometry3d& X_WH, FingerClosing& fc) {
  const Eigen::Vector3d centre = X_WH * fingertipFK(c.hand, f, fc.q).p_H;
  ClosestPoint cp;
  if (!c.caster->closestPoint(centre, &cp, c.hand.padRadius_m() + kCoupledGap_m)) return false;
  if (cp.distance < 1e-12) return false;
  fc.stop = FingerStop::Contact;
  fc.p_W = cp.point;
  fc.n_W = (centre - cp.point) / cp.distance;
  fc.triangle = cp.triangle;
  return true;
}

// Closes every finger from the preshape; the contacts are where the pads stop (a finger that
// touches nothing keeps its preshape and adds none; so does one whose pad meets the surface
// more than maxPadAngle_rad() off its face, the hand model's reach rule for a pad contact).
// A power grasp (`palm` non-null; issue 14: three_finger) also takes the stops of the fingers'
// links: a finger whose link meets the object first touches there (the link's nearest object
// point where the swept closing stops it), one whose pad meets it touches there whatever the
// pad angle (the tip's rounded side holds as well as its face), and the palm touches where the
// approach stopped it (`palm`: the approach ray's hit, when the palm was the first part to
// meet the object and is within kCoupledGap_m of it).
// A two-finger hand whose coupled fingers do not both touch is re-centred once along the line
// between the pads by half the gap and closed again (a coupled jaw centres on the object as its
// fingers close). Fills the record's grasp, or rejects it (FewContacts, Collision).
void closeAndRecord(const PlanContext& c, int i, Eigen::Isometry3d X_WH, const std::vector<Eigen::VectorXd>& q_pre,
                    int preshape, CandidateRecord& rec, bool power = false, const ApproachHit* palm = nullptr) {
  const int need = padsNeeded(c.k);
  PlannedGrasp& g = rec.grasp;
  g.candidate = i;
  g.friction = c.o.friction;
  setContactModel(g, c.gamma_m);
  g.preshape = c.preshape_names[preshape];
  Clock::time_point t0 = Clock::now();
  std::vector<FingerClosing> closed = closeHand(c, X_WH, q_pre, power);
  if (c.k == 2 && !c.coupled_groups.empty()) {
    const int first = closed[0].t <= closed[1].t ? 0 : 1, other = 1 - first;
    FingerClosing alone = closeFinger(c.hand, other, X_WH, q_pre[other], c.scene);
    if (closed[first].stop == FingerStop::Contact && alone.stop == FingerStop::Contact && alone.t > closed[other].t) {
      const Eigen::Vector3d gap =
          X_WH * fingertipFK(c.hand, other, alone.q).p_H - X_WH * fingertipFK(c.hand, other, closed[other].q).p_H;
      if (gap.norm() > kCoupledGap_m) {
        X_WH.pretranslate(0.5 * gap);
        closed = closeHand(c, X_WH, q_pre);
      }
    }
  }
  g.X_WH = X_WH;
  g.joint_angles = q_pre;
  int touching = 0;
  for (int f = 0; f < c.k; ++f) {
    FingerClosing& fc = closed[f];
    if (fc.stop == FingerStop::Open && !c.coupled_groups.empty()) touchesAfterAll(c, f, X_WH, fc);
    g.joint_angles[f] = fc.q;
    if (power && fc.stop == FingerStop::Link && !fc.link.empty()) {
      fc.stop = FingerStop::Contact;  // the link's stop on the object
      ++touching;
      continue;
    }
    if (fc.stop != FingerStop::Contact) continue;
    if (power) {
      ++touching;
      continue;
    }
    const Eigen::Vector3d n_pad = X_WH.linear() * fingertipFK(c.hand, f, fc.q).n_H;
    if (angleBetween(n_pad, -fc.n_W) > c.hand.maxPadAngle_rad()) {
      fc.stop = FingerStop::Link;  // touches, but not with its pad
      continue;
    }
    ++touching;
  }
  if (palm != nullptr) ++touching;
  if (touching < need) {
    rec.t_collision += secondsBetween(t0, Clock::now());
    rec.outcome = CandidateOutcome::FewContacts;
    return;
  }
  if (c.o.check_collision) {
    HandPose pose;
    pose.reachable = true;
    pose.X_WH = X_WH;
    pose.joint_angles = g.joint_angles;
    if (c.world.check(c.hand, pose).collision) {
      rec.t_collision += secondsBetween(t0, Clock::now());
      rec.outcome = CandidateOutcome::Collision;
      return;
    }
  }
  Clock::time_point t1 = Clock::now();
  rec.t_collision += secondsBetween(t0, t1);
  // §7: the pads rest where they touch, so the contacts are not moved; their robustness (and,
  // with pad_footprint_normals, the footprint normal) is measured there.
  auto add = [&](const Eigen::Vector3d& p_W, const Eigen::Vector3d& n_W, int triangle, int finger,
                 const std::string& link) {
    const RobustnessProbe probe = probeRobustness(*c.caster, p_W, n_W, c.robust);
    rec.rays += probe.rays;
    PlannedContact meta;
    meta.contact.position = p_W;
    meta.contact.normal = c.o.pad_footprint_normals ? probe.footprint_normal_W : n_W;
    meta.triangle = triangle;
    meta.robustness = probe.robustness;
    meta.completed = !c.o.completed_triangles.empty() && c.o.completed_triangles[triangle] != 0;
    meta.finger = finger;
    meta.link = link;
    g.contacts.push_back(meta);
  };
  for (int f = 0; f < c.k; ++f)
    if (closed[f].stop == FingerStop::Contact) add(closed[f].p_W, closed[f].n_W, closed[f].triangle, f, closed[f].link);
  if (palm != nullptr) add(palm->p_W, palm->n_W, palm->triangle, -1, palm->link);  // the palm: finger -1
  rec.t_robust += secondsBetween(t1, Clock::now());
  // Completed surface the scan refutes (issue 16: seen through, off the seen silhouette) is not
  // known to be the object's: the closing is given up, and the generator tries its next point.
  if (c.o.completed_contact_on_object &&
      std::any_of(g.contacts.begin(), g.contacts.end(), [&](const PlannedContact& pc) {
        return pc.completed && !c.o.completed_contact_on_object(pc.contact.position);
      })) {
    g.contacts.clear();
    rec.outcome = CandidateOutcome::OffObject;
  }
}

// The section is wider than any round section the preshapes' pads take (diskFits).
bool noFit(const PlanContext& c, double width) {
  for (const auto& fits : c.disk_fits)
    for (int j = static_cast<int>(fits->size()) - 1; j >= 0; --j)
      if ((*fits)[j].ok) {
        if (width <= 2.0 * j * kDiskStep_m) return false;
        break;
      }
  return true;
}

// Whether preshape j, posed at X_WH, closes onto the section of its fit before its pads meet the
// support: the fit's touching pads whose paths keep their centres at least a pad radius above it
// up to the touch (the closing stops a pad on the support: FingerStop::Support) still hold the
// section (padsHoldSection). A pad's path is not straight across the approach: a preshape that
// opens its pads wide by extending the fingers' base joints swings them deeper along the approach
// as they close, and a wide opening tilted with the approach puts one side's pads lower, so near
// a table the pads of such a preshape can meet the table before a low object's side.
bool closesClearOfSupport(const PlanContext& c, int j, const DiskFit& fit, SectionShape shape,
                          const Eigen::Isometry3d& X_WH) {
  if (!c.has_support) return true;
  std::vector<double> angles;
  for (int f = 0; f < c.k; ++f) {
    if (fit.touch_step[f] < 0) continue;
    bool clear = true;
    for (int s = 0; s <= fit.touch_step[f] && clear; ++s)
      clear = c.support_W.signedDistance(X_WH * c.pad_paths[j].p_H[f][s]) >= c.hand.padRadius_m();
    if (clear) angles.push_back(fit.touch_angle[f]);
  }
  return padsHoldSection(angles, padsNeeded(c.k), sectionMaxGap(shape));
}

int drawPreshape(const PlanContext& c, SplitMix64& rng) {
  if (!c.o.preshape.empty()) {
    for (std::size_t j = 0; j < c.preshape_names.size(); ++j)
      if (c.preshape_names[j] == c.o.preshape) return static_cast<int>(j);
  }
  return rng.index(static_cast<int>(c.preshapes.size()));
}

// The direction across the approach a_W in which the object is thinnest (its vertex covariance
// projected on the plane normal to a_W, least eigenvector): the fingers close across it.
Eigen::Vector3d thinnestAcross(const PlanContext& c, const Eigen::Vector3d& a_W) {
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - a_W * a_W.transpose();
  const Eigen::Matrix3d C = P * c.covariance * P + a_W * a_W.transpose() * (c.covariance.trace() + 1.0);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
  return es.eigenvectors().col(0);
}

// The hand in preshape j, its closing axis rolled onto u (plus `roll_noise`), the point centre_H
// of H on the line through p + shift u along a, far behind the object.
Eigen::Isometry3d handOnLine(const PlanContext& c, const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& u, double shift, int j, const Eigen::Vector3d& centre_H,
                             double roll_noise) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Matrix3d R0 = rotationTaking(c.hand.approachAxis_H(), a);
  // Roll that takes the preshape's closing axis onto u.
  const Eigen::Vector3d u_W = R0 * c.span[j].axis_H;
  const double roll = std::atan2(u_W.cross(u).dot(a), u_W.dot(u)) + roll_noise;
  X.linear() = Eigen::AngleAxisd(roll, a).toRotationMatrix() * R0;
  X.translation() = p + shift * u - (c.diag + 0.5) * a;
  X.translation() -= X.linear() * centre_H;
  return X;
}

// A power grasp (issue 14: three_finger) for the approach a at p: the hand in preshape j goes in
// along a until its palm touches the object (kPowerGap_m short; the palm's front sampled at
// 5 mm, so the first touch is found to a fraction of a millimetre on a round body), the fingers
// ignored: the section then lies in the cage between palm and fingers, if it fits there
// (preshapeFree). The hand gets there along a, or sliding in from the side along +-v (the
// direction across a and the closing axis u, where the cage is open between the fingers); the
// path must be free (ray-sampled as the approach). The fingers then close with link contacts
// (closeAndRecord). False, the record untouched but for its counters, when it cannot be placed.
bool powerGrasp(const PlanContext& c, int i, const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                const Eigen::Vector3d& u, double shift, int j, double roll_noise, Clock::time_point t0,
                CandidateRecord& rec) {
  constexpr double kPowerGap_m = 2e-4;
  const std::vector<Eigen::VectorXd>& q_pre = c.preshapes[j];
  Eigen::Isometry3d X = handOnLine(c, p, a, u, shift, j, c.span[j].mid_H, roll_noise);
  const double far = c.diag + 0.5;
  int rays = 0;
  double to_object = 0.0;
  ApproachHit first;
  const double palm =
      approachDistance(c.hand, X, q_pre, a, c.scene, 2.0 * far + c.diag, 5e-3, &rays, &to_object, &first, true);
  rec.rays += rays;
  if (!std::isfinite(to_object) || !std::isfinite(palm)) return false;
  const bool table_first = palm < to_object;  // the palm would meet the support first
  const double in = table_first ? palm - 1e-3 : to_object - kPowerGap_m;
  X.translation() += in * a;
  const Eigen::Vector3d v = a.cross(u).normalized();
  bool path = false;
  for (const Eigen::Vector3d& dir : {a, v, Eigen::Vector3d(-v)}) {
    if (path) break;
    if (dir != a && !approachAllowed(c, dir, p)) continue;
    const double travel = dir == a ? in : far;
    Eigen::Isometry3d X0 = X;
    X0.translation() -= travel * dir;
    rays = 0;
    const double clear = approachDistance(c.hand, X0, q_pre, dir, c.scene, travel + 1.0, 0.01, &rays);
    rec.rays += rays;
    path = clear >= travel - kPowerGap_m - 1e-9;
  }
  if (!path) return false;
  const Clock::time_point t1 = Clock::now();
  const bool free = preshapeFree(c, X, q_pre, &rec.rays);
  rec.t_collision += secondsBetween(t1, Clock::now());
  if (!free) return false;
  rec.t_gen = secondsBetween(t0, Clock::now()) - rec.t_collision;
  closeAndRecord(c, i, X, q_pre, j, rec, true, table_first ? nullptr : &first);
  return true;
}

// provablyNotForceClosure of a closed hand-first grasp, its torque frame the plan's.
bool closedNotForceClosure(const PlanContext& c, PlannedGrasp& g) {
  g.torque_origin = c.torque_origin;
  g.torque_scale = c.torque_scale;
  return provablyNotForceClosure(g.grasp(), c.o.measure);
}

// One candidate of the approach generator (issue 14; GraspIt!'s auto-grasp, Simox GraspStudio):
// an area-uniform boundary point p and an approach a (its inward normal tilted, over a table
// drawn towards straight down; never from below the table or the sensor's far side), the
// direction u across a the fingers close along (the object's thinnest, or a uniform roll of
// it), and a depth behind p where the pads are to close: a fraction of the object's thickness
// along a. The object's width along u there (and whether the section is round or a slab) picks
// a preshape that takes it; the hand is placed where that preshape's closing pads meet such a
// section (diskFits), moved in along a until they are at that depth (or it comes within its
// standoff of touching), checked free in its preshape, and closed.
// Approaches whose hand cannot get its pads there are redrawn (up to kAttempts per candidate,
// from the candidate's own stream, so the candidate still depends on (seed, i) only): a
// candidate is one approach that reaches its depth, its rejections count once.
void approachStage(const PlanContext& c, int i, CandidateRecord& rec) {
  SplitMix64 rng(candidateSeed(c.o.seed, static_cast<std::uint64_t>(i)));
  const Clock::time_point t0 = Clock::now();
  CandidateOutcome failure = CandidateOutcome::GenerationFailed;
  // Up to kAttempts approaches per candidate: the first whose hand gets its pads to their depth
  // and is free in its preshape is closed (16 keep the stage near 1 ms a candidate on the
  // shared objects, issue 14's speed goal).
  constexpr int kAttempts = 16;
  // Power grasps (below) sweep every link with FCL, ~10x a fingertip attempt: a candidate tries
  // at most kPowerAttempts, so that a hand that cannot cage a section (dlr4 on a box wider than
  // its opening) does not pay for one at every attempt.
  constexpr int kPowerAttempts = 2;
  int power_attempts = 0;
  constexpr int kClosings = 2;
  int closings = 0;
  constexpr int kDepths = 5;
  constexpr int kApproaches = 3;
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    Eigen::Vector3d p, a, n;
    bool drawn = false, allowed = false;
    // The approach for a boundary point p with outward normal n: its inward normal tilted, over
    // a table drawn towards straight down.
    auto drawApproach = [&](SplitMix64& r) {
      const double tilt = std::min(std::abs(r.normal()) * c.o.approach_tilt_rad, 3.0 * c.o.approach_tilt_rad);
      const double azimuth = r.uniform(0.0, 2.0 * M_PI);
      const double down = c.has_support ? r.uniform(0.0, 1.0) : 0.0;
      const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
      const Eigen::Vector3d t =
          -(std::cos(tilt) * n + std::sin(tilt) * (std::cos(azimuth) * e1 + std::sin(azimuth) * e2));
      return Eigen::Vector3d((t - down * c.support_W.normal).normalized());
    };
    for (int draw = 0; draw < 8 && !allowed; ++draw) {
      int tri = -1;
      drawn = c.sampler->sampleSurface(rng, *c.caster, &p, &tri);
      if (!drawn) break;
      n = faceNormal(c.mesh, tri);
      a = drawApproach(rng);
      allowed = approachAllowed(c, a, p);
    }
    if (!drawn) break;
    if (!allowed) {
      failure = std::max(failure, CandidateOutcome::Approach);
      continue;
    }
    const double standoff = rng.uniform(2e-3, std::max(2e-3, c.standoff_max));
    double depth_fraction = rng.uniform(0.3, 0.6);
    const bool aligned = rng.uniform() < 0.75;
    const double roll_noise = 0.35 * rng.normal();
    const double roll_uniform = rng.uniform(0.0, 2.0 * M_PI);
    const bool flip = rng.uniform() < 0.5;
    const double preshape_u = rng.uniform();
    // Two more approaches for the same point, from a stream of their own (seed, i, attempt), so
    // that the candidate's main stream, and with it every attempt that keeps its drawn approach,
    // does not depend on them; the allowed one whose section the pads can best squeeze is taken
    // (below).
    SplitMix64 alt_rng(candidateSeed(c.o.seed ^ 0xa17e'7a7e'a1b2'c3d4ULL,
                                     static_cast<std::uint64_t>(i) * kAttempts + static_cast<std::uint64_t>(attempt)));
    Eigen::Vector3d alternatives[kApproaches];
    alternatives[0] = a;
    for (int k = 1; k < kApproaches; ++k) alternatives[k] = drawApproach(alt_rng);

    // Fingertip grasps: the pads close at a depth behind p where the object has a cross-section,
    // a fraction of its thickness along a (the ray from p to its exit), across the direction u
    // the fingers close along (the thinnest one across a, or a uniform roll of it). The depth is
    // where the section across u is widest among fractions 0.25 .. 0.65 of the thickness, of the
    // sections the widest preshape opening still takes, the drawn fraction jittering it by
    // +-0.05 (without such a section, the drawn fraction). The widest section is the body's
    // equator along the approach: its normals there lie most nearly across a, so the pads
    // squeeze the body instead of pushing it along a (a pad on a shoulder or a cap pushes it out
    // of the hand). Of the point's approaches, the one whose section's two boundary normals lean
    // least along it is taken (the same reason), the drawn one on a tie, when none has a
    // section the hand opens to, or for a power grasp's section.
    struct Section {
      double thickness = 0.0, fraction = -1.0, lean = 2.0, width = 0.0;
      Eigen::Vector3d u = Eigen::Vector3d::Zero();
    };
    auto section = [&](const Eigen::Vector3d& a_try) {
      Section sec;
      ++rec.rays;
      // Where the ray leaves the solid: crossings counted from inside at p (+1 entering, -1
      // leaving), so the faces of overlapping pieces that a mesh left open (no union semantics
      // in the ray caster) do not end it at the first internal face.
      int layers = 1;
      for (const RayHit& h : c.caster->allHits(p, a_try, 1e-9 * c.diag + 1e-12, 2.0 * c.diag)) {
        layers += h.entering ? 1 : -1;
        sec.thickness = h.t;
        if (layers <= 0) break;
      }
      sec.u = thinnestAcross(c, a_try) * (flip ? -1.0 : 1.0);
      if (!aligned) sec.u = Eigen::AngleAxisd(roll_uniform, a_try) * sec.u;
      double widest = 0.0;
      for (int k = 0; k < kDepths; ++k) {
        const Eigen::Vector3d mk = p + (0.25 + 0.1 * k) * sec.thickness * a_try;
        ++rec.rays;
        const std::vector<RayHit> cut = c.caster->allHits(mk - c.diag * sec.u, sec.u, 0.0, 2.0 * c.diag);
        const double w = cut.empty() ? 0.0 : cut.back().t - cut.front().t;
        if (w > widest && w + 4e-3 <= c.max_opening) {
          widest = w;
          sec.width = w;
          sec.fraction = 0.25 + 0.1 * k;
          sec.lean = std::max(std::abs(cut.front().normal.dot(a_try)), std::abs(cut.back().normal.dot(a_try)));
        }
      }
      return sec;
    };
    Section chosen = section(a);
    // Sections wider than every preshape's fit are power grasps' (the palm against the body):
    // the drawn approach is kept for them, and an alternative is taken only with a fit.
    for (int k = 1; k < kApproaches && !noFit(c, chosen.width); ++k) {
      if (!approachAllowed(c, alternatives[k], p)) continue;
      const Section other = section(alternatives[k]);
      if (other.fraction >= 0.0 && !noFit(c, other.width) && other.lean < chosen.lean) {
        chosen = other;
        a = alternatives[k];
      }
    }
    const double thickness = chosen.thickness;
    const Eigen::Vector3d u = chosen.u;
    if (chosen.fraction >= 0.0) depth_fraction = chosen.fraction + (depth_fraction - 0.45) / 3.0;
    // The object's width along u through the pads' point: the span of its boundary crossings.
    const Eigen::Vector3d m = p + depth_fraction * thickness * a;
    ++rec.rays;
    const std::vector<RayHit> across = c.caster->allHits(m - c.diag * u, u, 0.0, 2.0 * c.diag);
    const double width = across.empty() ? 0.0 : across.back().t - across.front().t;
    // The hand goes in on the line through the middle of that span, not through p: a tilted
    // approach meets a round body off its axis.
    const double shift = across.empty() ? 0.0 : 0.5 * (across.front().t + across.back().t) - c.diag;
    // The section's length across both a and u: a section at most 1.5 times longer than wide is
    // taken as round (the preshapes whose diskFits take it), a longer one as a slab, which a row
    // of fingers can lie along (any preshape whose opening takes the width).
    const Eigen::Vector3d v = a.cross(u).normalized();
    ++rec.rays;
    const std::vector<RayHit> along = c.caster->allHits(m + shift * u - c.diag * v, v, 0.0, 2.0 * c.diag);
    const double length = along.empty() ? 0.0 : along.back().t - along.front().t;
    const bool round = length <= 1.5 * width;
    // Where preshape j takes the section (diskFits): a round one by its disk fit; a slab, which
    // a row of fingers can lie along, by its slab fit, else its disk fit. nullptr: neither.
    auto sectionFit = [&](int j, SectionShape* shape) -> const DiskFit* {
      const DiskFit* slab = round ? nullptr : diskFitFor(*c.slab_fits[j], width);
      *shape = slab != nullptr ? SectionShape::Slab : SectionShape::Disk;
      return slab != nullptr ? slab : diskFitFor(*c.disk_fits[j], width);
    };
    // The preshape: the fixed one, else one drawn among those that take the section (diskFits:
    // a pinch does not close round a can, the widest opening misses a pen), preferring the
    // drawn one.
    int preshape = -1;
    if (!c.o.preshape.empty()) {
      preshape = drawPreshape(c, rng);
    } else {
      std::vector<int> fits;
      // Those whose fit takes the section; else those the fits cannot judge (no fit of the
      // section's shape at any size: a row of fingers pinching) whose opening takes it; else,
      // for a round section, any whose opening takes it (a body that is not a prism along the
      // approach may still be held where no prism is).
      SectionShape shape = SectionShape::Disk;
      for (int j = 0; j < static_cast<int>(c.preshapes.size()); ++j)
        if (sectionFit(j, &shape) != nullptr) fits.push_back(j);
      for (int pass = 0; pass < (round ? 2 : 1) && fits.empty(); ++pass)
        for (int j = 0; j < static_cast<int>(c.preshapes.size()); ++j)
          if ((pass == 1 || !(round ? c.judged[j] : c.slab_judged[j])) && c.span[j].opening >= width + 4e-3)
            fits.push_back(j);
      if (!fits.empty())
        preshape = fits[std::min<int>(static_cast<int>(fits.size()) - 1, static_cast<int>(preshape_u * fits.size()))];
    }
    // A section wider than every round section the preshapes' pads take (issue 14:
    // three_finger, whose fingertips lean inwards and close round nothing wider than ~24 mm)
    // may still be held in a power grasp (powerGrasp): where the fingertip placement below
    // cannot be placed or its pads do not close on it, the same approach is tried as one.
    const bool wide = noFit(c, width);
    const int power_preshape = !c.o.preshape.empty() ? drawPreshape(c, rng)
                                                     : std::min<int>(static_cast<int>(c.preshapes.size()) - 1,
                                                                     static_cast<int>(preshape_u * c.preshapes.size()));
    // A power grasp that is placed and closes on enough ends the candidate (its record
    // replaces this one's); else the attempt goes on as without it.
    auto power = [&] {
      if (!wide || power_attempts >= kPowerAttempts) return false;
      ++power_attempts;
      CandidateRecord power_rec;
      power_rec.t_collision = rec.t_collision;
      power_rec.rays = rec.rays;
      const bool placed = powerGrasp(c, i, p, a, u, shift, power_preshape, aligned ? roll_noise : 0.0, t0, power_rec);
      if (placed && power_rec.outcome != CandidateOutcome::FewContacts &&
          power_rec.outcome != CandidateOutcome::OffObject) {
        rec = std::move(power_rec);
        return true;
      }
      rec.t_collision = power_rec.t_collision;
      rec.rays = power_rec.rays;
      return false;
    };
    if (preshape < 0 || c.span[preshape].opening < width + 4e-3) {
      if (power()) return;
      failure = std::max(failure, CandidateOutcome::Spread);
      continue;
    }

    const std::vector<Eigen::VectorXd>& q_pre = c.preshapes[preshape];
    // Where the section goes in the hand: the preshape's fit for the section, else the pads'
    // centre and depth in the preshape.
    SectionShape fit_shape = SectionShape::Disk;
    const DiskFit* fit = sectionFit(preshape, &fit_shape);
    const Eigen::Vector3d centre_H = fit != nullptr ? fit->centre_H : c.span[preshape].mid_H;
    const double pad_depth = fit != nullptr ? fit->depth : c.span[preshape].depth;
    Eigen::Isometry3d X = handOnLine(c, p, a, u, shift, preshape, centre_H, aligned ? roll_noise : 0.0);
    const double far = c.diag + 0.5;  // behind the object, farther than any hand part reaches
    int rays = 0;
    double to_object = 0.0;
    const double d = approachDistance(c.fronts[preshape], X, a, c.scene, 2.0 * far + c.diag, &rays, &to_object);
    rec.rays += rays;
    if (!std::isfinite(to_object)) {
      if (power()) return;
      continue;  // GenerationFailed unless a later attempt gets further
    }
    // The hand goes in until the pads are at m, or until it comes within its standoff of
    // touching the object or the table.
    const double in = std::min({far + depth_fraction * thickness - pad_depth, to_object - standoff, d - 1e-3});
    // A hand stopped well short of that (a fingertip or the palm meets the object first) would
    // close its pads on nothing: the next approach instead.
    if (in < far + depth_fraction * thickness - pad_depth - 0.5 * thickness * depth_fraction - 0.005) {
      if (power()) return;
      failure = std::max(failure, CandidateOutcome::PalmCollision);
      continue;
    }
    X.translation() += in * a;
    // Pads that would meet the table before the section (closesClearOfSupport) close on too
    // little: the next approach instead, the closing saved.
    if (fit != nullptr && !closesClearOfSupport(c, preshape, *fit, fit_shape, X)) {
      if (power()) return;
      failure = std::max(failure, CandidateOutcome::FewContacts);
      continue;
    }
    const Clock::time_point t1 = Clock::now();
    const bool free = preshapeFree(c, X, q_pre, &rec.rays, true);
    rec.t_collision += secondsBetween(t1, Clock::now());
    if (!free) {
      if (power()) return;
      failure = std::max(failure, CandidateOutcome::PalmCollision);
      continue;
    }
    rec.t_gen = secondsBetween(t0, Clock::now()) - rec.t_collision;  // sampling and approach rays
    closeAndRecord(c, i, X, q_pre, preshape, rec);
    if (rec.outcome == CandidateOutcome::FewContacts) {
      // The pads closed on too little: the same approach as a power grasp, if it can be placed.
      const CandidateOutcome pads = rec.outcome;
      rec.outcome = CandidateOutcome::Pending;
      if (!power()) rec.outcome = pads;
    }
    // A hand that closed on too little, collides closed, or closed on contacts that provably
    // cannot hold the object (provablyNotForceClosure), gives the approach up while the candidate
    // has closings left (kClosings: a closing costs a few attempts' rays).
    if (rec.outcome == CandidateOutcome::Pending && rec.grasp.contacts.size() >= 3 &&
        closedNotForceClosure(c, rec.grasp)) {
      rec.outcome = CandidateOutcome::NotForceClosure;
      rec.grasp.contacts.clear();
    }
    const bool closed_badly =
        rec.outcome == CandidateOutcome::FewContacts || rec.outcome == CandidateOutcome::Collision ||
        rec.outcome == CandidateOutcome::NotForceClosure || rec.outcome == CandidateOutcome::OffObject;
    if (!closed_badly || ++closings >= kClosings || attempt + 1 == kAttempts) return;
    failure = std::max(failure, rec.outcome);
    rec.outcome = CandidateOutcome::Pending;
  }
  rec.t_gen = secondsBetween(t0, Clock::now()) - rec.t_collision;
  rec.outcome = failure;
}

// Over a table, the open jaw's pads must clear it by their radius (preshapeFree's analytic
// test) and a millimetre: the clearance the jaw's pads keep above the table.
double jawTableClearance(const PlanContext& c) { return c.hand.padRadius_m() + 1e-3; }

// The jaw's closing line across the antipodal pair p1 (finger 0) - p2, as a unit vector from p2
// towards p1: the pair's own line, unless over a table the open jaw's lower pad (`half_open`
// from the pads' midpoint along it) would be nearer the table than its clearance. Then (issue
// 16) the line is turned towards the table's plane, along the arc from the pair's line to its
// projection onto the plane, by the least angle that clears the table, or as far as both
// contacts' friction cones (normals m1, m2, half-angle `cone`) allow: two spherical caps smaller
// than a hemisphere meet in a convex set, so the allowed part of the arc is an interval from the
// pair's own line, and the lower pad rises monotonically along it (both bisected). The pads close
// along the line and find their contacts where they stop, so it need only keep both surfaces'
// normals inside the cones. A pair drawn down a curved side (a banana's, a can's lying down) is
// steeper than an 80 mm opening allows that low over the table, while the jaw closes on the
// same two sides level.
Eigen::Vector3d jawClosingLine(const PlanContext& c, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                               const Eigen::Vector3d& m1, const Eigen::Vector3d& m2, double cone, double half_open) {
  const Eigen::Vector3d u = (p1 - p2).normalized();
  if (!c.has_support) return u;
  const Eigen::Vector3d& up = c.support_W.normal;
  const double h = c.support_W.signedDistance(0.5 * (p1 + p2)), need = jawTableClearance(c);
  const auto clears = [&](const Eigen::Vector3d& v) { return h - half_open * std::abs(v.dot(up)) >= need; };
  const Eigen::Vector3d level = u - u.dot(up) * up;
  if (clears(u) || level.norm() < 1e-6) return u;  // a pair along the normal has no level direction
  // u points from the pair's second contact to its first: inside the cones when -u is within
  // the cone about finger 0's inward normal -m1 and u within finger 1's, -m2.
  const auto holds = [&](const Eigen::Vector3d& v) {
    return angleBetween(-v, -m1) <= cone && angleBetween(v, -m2) <= cone;
  };
  const Eigen::Vector3d flat = level.normalized();
  const auto along = [&](double t) { return ((1.0 - t) * u + t * flat).normalized(); };
  double allowed = 1.0;  // the arc's end inside both cones
  if (!holds(flat)) {
    double lo = 0.0, hi = 1.0;  // along(lo) holds (the pair's own line), along(hi) does not
    for (int k = 0; k < 12; ++k) {
      const double t = 0.5 * (lo + hi);
      (holds(along(t)) ? lo : hi) = t;
    }
    allowed = lo;
  }
  if (!clears(along(allowed))) return along(allowed);
  double lo = 0.0, hi = allowed;  // along(lo) does not clear, along(hi) does
  for (int k = 0; k < 12; ++k) {
    const double t = 0.5 * (lo + hi);
    (clears(along(t)) ? hi : lo) = t;
  }
  return along(hi);
}

// The point the jaw's pads close on: the pair's midpoint, raised over a table until the open
// jaw's lower pad on the closing line u (`half_open` from it) clears the table when it would not
// (issue 16: a pad sphere of radius r reaches no contact less than r above the table; on a low
// object the pads close higher up the same sides, where they stop on it).
Eigen::Vector3d jawMidpoint(const PlanContext& c, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                            const Eigen::Vector3d& u, double half_open) {
  const Eigen::Vector3d mid = 0.5 * (p1 + p2);
  if (!c.has_support) return mid;
  const Eigen::Vector3d& up = c.support_W.normal;
  const double lowest = c.support_W.signedDistance(mid) - half_open * std::abs(u.dot(up));
  const double need = jawTableClearance(c);
  return lowest < need ? Eigen::Vector3d(mid + (need - lowest) * up) : mid;
}

// One antipodal candidate (Dex-Net / GPD style): a boundary point, a ray into the object tilted
// inside the friction cone and its first exit; the open jaw placed across the pair at up to
// jaw_rolls rolls about its axis, then closed. A point whose exit normal is outside the cone
// is given up only after kJawTilts rays (the drawn tilt, then the bisector of the inward normal
// and the exit's outward normal, which for a locally smooth body turns the line towards both
// normals, kept inside the cone); a pair that does not fit the stroke, or whose jaw is placed
// free at no roll, is redrawn (up to kJawPoints points per candidate, from the candidate's own
// stream: the candidate still depends on (seed, i) only, and is the first pair that reaches
// the closing). A candidate that reaches none counts once, at the farthest stage any of its
// points got to (generation, spread, friction cone, approach, palm collision).
void antipodalStage(const PlanContext& c, int i, CandidateRecord& rec) {
  SplitMix64 rng(candidateSeed(c.o.seed, static_cast<std::uint64_t>(i)));
  const Clock::time_point t0 = Clock::now();
  const double cone = std::atan(c.o.friction);
  // 8 points keep a candidate under ~1 ms on the shared objects (issue 14's speed goal) while
  // a pair's geometric tests (rays, one FCL check per roll) stay far cheaper than its quality.
  constexpr int kJawPoints = 8;
  constexpr int kJawTilts = 3;
  const int preshape = drawPreshape(c, rng);
  const std::vector<Eigen::VectorXd>& q_pre = c.preshapes[preshape];
  // The jaw in H: its closing axis (finger 0's pad from finger 1's, across the approach axis)
  // and the pads' midpoint in the preshape.
  const Eigen::Vector3d pad0 = fingertipFK(c.hand, 0, q_pre[0]).p_H, pad1 = fingertipFK(c.hand, 1, q_pre[1]).p_H;
  const Eigen::Vector3d z_H = c.hand.approachAxis_H();
  Eigen::Vector3d y_H = pad0 - pad1;
  y_H -= y_H.dot(z_H) * z_H;
  if (y_H.norm() < 1e-9) {
    rec.t_gen = secondsBetween(t0, Clock::now());
    rec.outcome = CandidateOutcome::GenerationFailed;
    return;
  }
  y_H.normalize();
  const Eigen::Vector3d mid_H = 0.5 * (pad0 + pad1);
  const double half_open = 0.5 * (pad0 - pad1).norm();
  Eigen::Matrix3d B_H;
  B_H << y_H, z_H, y_H.cross(z_H);
  // The stages a pair passes in order; a candidate that closes none reports its farthest.
  const CandidateOutcome stages[] = {CandidateOutcome::GenerationFailed, CandidateOutcome::Spread,
                                     CandidateOutcome::FrictionCone,     CandidateOutcome::Approach,
                                     CandidateOutcome::PalmCollision,    CandidateOutcome::FewContacts,
                                     CandidateOutcome::Collision,        CandidateOutcome::OffObject};
  int farthest = 0;
  auto reached = [&](int stage) { farthest = std::max(farthest, stage); };
  // Pairs the open jaw cannot be placed across over the table (below) are drawn again without
  // counting as points, up to kJawDraws draws (rays only, no FCL query).
  constexpr int kJawDraws = 4 * kJawPoints;
  int draws = 0;
  for (int point = 0; point < kJawPoints && draws < kJawDraws; ++point, ++draws) {
    Eigen::Vector3d p1;
    int t1 = -1;
    const bool drawn = c.sampler->sampleSurface(rng, *c.caster, &p1, &t1);
    // Inside half the cone, area-uniform: pairs with a margin left for the exit's normal.
    const double tilt = 0.5 * cone * std::sqrt(rng.uniform());
    const double azimuth = rng.uniform(0.0, 2.0 * M_PI);
    const double roll0 = rng.uniform(0.0, 2.0 * M_PI);
    if (!drawn) break;
    const Eigen::Vector3d n1 = faceNormal(c.mesh, t1);
    const Eigen::Vector3d e1 = n1.unitOrthogonal(), e2 = n1.cross(e1);
    Eigen::Vector3d d =
        -(std::cos(tilt) * n1 + std::sin(tilt) * (std::cos(azimuth) * e1 + std::sin(azimuth) * e2)).normalized();
    Eigen::Vector3d p2, n2, m1 = n1, m2;
    bool pair_ok = false;
    for (int ray = 0; ray < kJawTilts && !pair_ok; ++ray) {
      ++rec.rays;
      const std::vector<RayHit> hits = c.caster->allHits(p1, d, 1e-9 * c.diag + 1e-12, 2.0 * c.diag);
      const RayHit* exit = nullptr;
      for (const RayHit& h : hits)
        if (!h.entering && h.triangle != t1) {
          exit = &h;
          break;
        }
      if (exit == nullptr) break;
      p2 = exit->point;
      n2 = exit->normal;
      std::vector<FingertipTarget> pair(2);
      pair[0].p_W = p1;
      pair[0].n_W = n1;
      pair[1].p_W = p2;
      pair[1].n_W = n2;
      reached(1);
      if ((p2 - p1).norm() < 1e-9 * c.diag || !spreadFeasible(c.hand, pair)) break;
      reached(2);
      const Eigen::Vector3d line = (p2 - p1).normalized();
      // With pad_footprint_normals (scans) the cone test uses the normals the grasp's contacts
      // get: the planes the pads rest on, not one noisy triangle's.
      m1 = n1;
      m2 = n2;
      if (c.o.pad_footprint_normals) {
        const RobustnessProbe f1 = probeRobustness(*c.caster, p1, n1, c.robust),
                              f2 = probeRobustness(*c.caster, p2, n2, c.robust);
        rec.rays += f1.rays + f2.rays;
        m1 = f1.footprint_normal_W;
        m2 = f2.footprint_normal_W;
      }
      if (std::max(angleBetween(line, -m1), angleBetween(-line, -m2)) <= cone) {
        pair_ok = true;
        break;
      }
      // The next ray: the bisector of the inward normal and the exit's outward normal, held
      // inside half the cone about the inward normal.
      Eigen::Vector3d next = (-m1 + m2).normalized();
      if (!next.allFinite() || next.dot(-n1) <= 0.0) break;
      const double off = angleBetween(next, -n1);
      if (off > 0.5 * cone) {
        const Eigen::Vector3d side = (next - next.dot(-n1) * -n1).normalized();
        next = (std::cos(0.5 * cone) * -n1 + std::sin(0.5 * cone) * side).normalized();
      }
      if (angleBetween(next, d) < 1e-3) break;  // the same ray again
      d = next;
    }
    if (!pair_ok) continue;
    reached(3);
    bool closed_on_nothing = false;
    const Eigen::Vector3d u = jawClosingLine(c, p1, p2, m1, m2, cone, half_open);  // finger 0 goes to p1
    const Eigen::Vector3d b1 = u.unitOrthogonal(), b2 = u.cross(b1);
    const Eigen::Vector3d mid_W = jawMidpoint(c, p1, p2, u, half_open);
    // A line raised off the object (a pair low on a body lower than the pads' clearance) is
    // placed at no roll: the pair is drawn again.
    if (mid_W != 0.5 * (p1 + p2)) {
      ++rec.rays;
      if (!c.caster->inside(mid_W)) {
        reached(4);
        --point;
        continue;
      }
    }
    const Clock::time_point t1c = Clock::now();
    // Over a table the first roll is the one nearest straight down (the others follow evenly
    // spaced), jittered by up to +-30 deg; else a uniform one.
    double start = roll0;
    if (c.has_support) {
      const Eigen::Vector3d down = -c.support_W.normal - (-c.support_W.normal).dot(u) * u;
      if (down.norm() > 1e-6) start = std::atan2(down.dot(b2), down.dot(b1)) + (roll0 / M_PI - 1.0) * (M_PI / 6.0);
    }
    // Every roll at the depth its palm allows first; only if none is free there, every roll once
    // more backing out along its approach (below).
    const int rolls = std::max(1, c.o.jaw_rolls);
    for (int pass_roll = 0; pass_roll < 2 * rolls; ++pass_roll) {
      const int r = pass_roll % rolls;
      const bool back_off = pass_roll >= rolls;
      const double roll = start + 2.0 * M_PI * r / rolls;
      const Eigen::Vector3d a = std::cos(roll) * b1 + std::sin(roll) * b2;
      if (!approachAllowed(c, a, mid_W)) continue;
      reached(4);
      // A ray from the pads' midpoint towards the palm: where it leaves the object must be
      // short of the palm's front, else the open jaw's palm would be in the object. Such a jaw
      // goes in only as deep as its palm allows (GPD's hand search: as far forward as
      // collision-free): the pads close on the same section line, a pad radius short of the
      // palm meeting the surface there, and the closing finds the contacts at that depth (a
      // pair deep down a tall box's sides becomes a grasp below its top, issue 16).
      RayHit back;
      ++rec.rays;
      double slide = 0.0;
      if (c.caster->firstHit(mid_W, -a, &back, 0.0, 2.0 * c.diag) && back.t > c.palm_clearance[preshape])
        slide = back.t - c.palm_clearance[preshape] + c.hand.padRadius_m();
      if (slide > 0.0 && slide >= back.t) continue;  // the pads would end up outside the object
      Eigen::Matrix3d B_W;
      B_W << u, a, u.cross(a);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = B_W * B_H.transpose();
      X.translation() = mid_W - slide * a - X.linear() * mid_H;
      // A jaw whose open hand collides at every roll (the scene's unknown space, the table) backs
      // out along the approach (Simox GraspStudio's approach movement) in steps of a pad radius,
      // up to 3, while its pads stay on the object's side of the exit (issue 14: the mug scan).
      bool free = !back_off && preshapeFree(c, X, q_pre, &rec.rays);
      for (int step = 1; step <= 3 && back_off && !free; ++step) {
        const double out = slide + step * c.hand.padRadius_m();
        if (!(out < back.t)) break;
        X.translation() = mid_W - out * a - X.linear() * mid_H;
        free = preshapeFree(c, X, q_pre, &rec.rays);
      }
      if (!free) continue;
      rec.t_collision += secondsBetween(t1c, Clock::now());
      rec.t_gen = secondsBetween(t0, Clock::now()) - rec.t_collision;
      closeAndRecord(c, i, X, q_pre, preshape, rec);
      // A jaw that closes on one pad only, collides closed, or closes on completed surface the
      // scan refutes, gives the point up (the next point, if any is left).
      const bool last = point + 1 == kJawPoints;
      if (last || (rec.outcome != CandidateOutcome::FewContacts && rec.outcome != CandidateOutcome::Collision &&
                   rec.outcome != CandidateOutcome::OffObject))
        return;
      reached(static_cast<int>(std::find(std::begin(stages), std::end(stages), rec.outcome) - std::begin(stages)));
      rec.outcome = CandidateOutcome::Pending;
      closed_on_nothing = true;
      break;
    }
    if (!closed_on_nothing) rec.t_collision += secondsBetween(t1c, Clock::now());
  }
  rec.t_gen = secondsBetween(t0, Clock::now()) - rec.t_collision;
  rec.outcome = stages[farthest];
}

// ---- Quality and ranking --------------------------------------------------------------------

// `beat`: the score a refinement step must exceed to replace its grasp (0: none). Where the
// score is the certified quality, its evaluation stops once the upper bound is below it: such a
// step cannot be picked whatever the rest of its evaluation gives, so the plan is the same.
void scoreStage(const PlanContext& c, CandidateRecord& rec, double beat = 0.0) {
  if (rec.outcome != CandidateOutcome::Pending) return;
  PlannedGrasp& g = rec.grasp;
  g.torque_origin = c.torque_origin;
  g.torque_scale = c.torque_scale;
  const Clock::time_point t0 = Clock::now();
  QualityOptions quality = c.o.ranking_quality;
  if (beat > 0.0 && scoreIsQuality(g, c.gamma_m > 0.0)) quality.stop_below = beat;
  g.quality = evaluateQuality(g.grasp(), c.o.measure, quality);
  rec.outcome = rankingScore(g, c.o.friction, c.gamma_m > 0.0, &rec.score) ? CandidateOutcome::Accepted
                                                                           : CandidateOutcome::NotForceClosure;
  rec.t_quality = secondsBetween(t0, Clock::now());
}

// Local refinement of the approach generator's running best (issue 14, Fig. 7; as GraspIt!'s
// planners and Simox's grasp refinement search around a grasp for a better one): every
// accepted candidate among the refine_top (2) best of the accepted candidates up to it is
// re-placed refine_steps times per round: turned about the approach axis (N(0, 0.15 rad)) and tilted
// (N(0, 0.08 rad)) about its contacts' centroid, shifted across and along the approach
// (N(0, 3 mm) each), the steps halving each round. Each placement must be free in the grasp's
// preshape; it is closed from there and scored as a candidate is. The best that ranks higher
// replaces the grasp (ties: the lower step), so the plan's best climbs towards its local optimum
// and plans of different seeds end nearer one another; the second best gives a plan whose best
// sits in a poor basin a second one to climb in. Whether candidate i is refined depends on
// the candidates 0..i only, and its steps' draws on (seed, i, round) only, so candidate i still
// depends on (seed, i) alone (a plan of n candidates is the first n of a longer one) and the
// result is the same for any thread count (every step fills its own slot). Power grasps (link
// contacts) are left as they are.
void refineStage(const PlanContext& c, std::vector<CandidateRecord>& records) {
  const PlannerOptions& o = c.o;
  if (!o.refine || o.refine_steps <= 0 || o.refine_rounds <= 0) return;
  // The candidates among the refine_top best of the accepted candidates up to them: a candidate
  // is refined unless refine_top accepted candidates before it rank at least as high (`top`
  // holds the refine_top highest scores so far, highest first).
  std::vector<int> best;
  std::vector<double> top;
  for (int i = 0; i < static_cast<int>(records.size()); ++i) {
    if (records[i].outcome != CandidateOutcome::Accepted) continue;
    const double score = records[i].score;
    const auto at = std::find_if(top.begin(), top.end(), [score](double v) { return v < score; });
    const bool ranks = at - top.begin() < o.refine_top;
    top.insert(at, score);
    if (static_cast<int>(top.size()) > o.refine_top) top.pop_back();
    if (!ranks) continue;
    if (std::none_of(records[i].grasp.contacts.begin(), records[i].grasp.contacts.end(),
                     [](const PlannedContact& pc) { return !pc.link.empty(); }))
      best.push_back(i);
  }
  const int m = o.refine_steps;
  const Eigen::Vector3d z_H = c.hand.approachAxis_H();
  for (int round = 0; round < o.refine_rounds; ++round) {
    const double scale = std::ldexp(1.0, -round);
    std::vector<CandidateRecord> trials(best.size() * m);
    forEachIndex(c.threads, static_cast<int>(trials.size()), [&](int t) {
      const int i = best[t / m];
      const CandidateRecord& base = records[i];
      CandidateRecord& trial = trials[t];
      const PlannedGrasp& g = base.grasp;
      const int preshape = static_cast<int>(std::find(c.preshape_names.begin(), c.preshape_names.end(), g.preshape) -
                                            c.preshape_names.begin());
      if (preshape >= static_cast<int>(c.preshapes.size())) {
        trial.outcome = CandidateOutcome::GenerationFailed;
        return;
      }
      // Step t % m of this grasp's round: its draws skip those of the steps before it.
      SplitMix64 rng(candidateSeed(o.seed ^ 0x7e71'4e5e'a2c4'0b1dULL,
                                   static_cast<std::uint64_t>(i) * 64 + static_cast<std::uint64_t>(round)));
      double draws[6] = {};
      for (int s = 0; s <= t % m; ++s)
        for (double& d : draws) d = rng.normal();
      const Eigen::Vector3d a = (g.X_WH.linear() * z_H).normalized();
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (const PlannedContact& pc : g.contacts)
        centroid += pc.contact.position / static_cast<double>(g.contacts.size());
      const Eigen::Vector3d e1 = a.unitOrthogonal(), e2 = a.cross(e1);
      const Eigen::Vector3d tilt_axis = (draws[1] * e1 + draws[2] * e2).normalized();
      const Eigen::Matrix3d turn = (Eigen::AngleAxisd(scale * 0.15 * draws[0], a) *
                                    Eigen::AngleAxisd(scale * 0.08 * std::hypot(draws[1], draws[2]), tilt_axis))
                                       .toRotationMatrix();
      Eigen::Isometry3d X = g.X_WH;
      X.linear() = turn * X.linear();
      X.translation() = centroid + turn * (g.X_WH.translation() - centroid) +
                        scale * 3e-3 * (draws[3] * e1 + draws[4] * e2 + draws[5] * a);
      const std::vector<Eigen::VectorXd>& q_pre = c.preshapes[preshape];
      const Clock::time_point t0 = Clock::now();
      const bool free = preshapeFree(c, X, q_pre, &trial.rays);
      trial.t_collision += secondsBetween(t0, Clock::now());
      if (!free) {
        trial.outcome = CandidateOutcome::PalmCollision;
        return;
      }
      closeAndRecord(c, i, X, q_pre, preshape, trial);
      if (trial.outcome != CandidateOutcome::Pending) return;
      // A step replaces a grasp only where each pad rests on its contact (its centre a pad radius
      // from it, within 0.5 mm): a closing that stopped a pad short of the surface it reports is
      // not an improvement.
      for (const PlannedContact& pc : trial.grasp.contacts) {
        if (pc.finger < 0 || !pc.link.empty()) continue;
        const Eigen::Vector3d pad = X * fingertipFK(c.hand, pc.finger, trial.grasp.joint_angles[pc.finger]).p_H;
        if (std::abs((pad - pc.contact.position).norm() - c.hand.padRadius_m()) > 5e-4) {
          trial.outcome = CandidateOutcome::FewContacts;
          return;
        }
      }
      if (closedNotForceClosure(c, trial.grasp)) {
        trial.outcome = CandidateOutcome::NotForceClosure;
        return;
      }
      scoreStage(c, trial, base.score);
    });
    for (std::size_t b = 0; b < best.size(); ++b) {
      CandidateRecord& rec = records[best[b]];
      int pick = -1;
      double score = rec.score;
      for (int s = 0; s < m; ++s) {
        const CandidateRecord& trial = trials[b * m + s];
        rec.t_collision += trial.t_collision;
        rec.t_quality += trial.t_quality;
        rec.t_robust += trial.t_robust;
        rec.rays += trial.rays;
        if (trial.outcome == CandidateOutcome::Accepted && trial.score > score) {
          score = trial.score;
          pick = s;
        }
      }
      if (pick < 0) continue;
      CandidateRecord& trial = trials[b * m + pick];
      trial.t_gen = rec.t_gen;
      trial.t_collision = rec.t_collision;
      trial.t_quality = rec.t_quality;
      trial.t_robust = rec.t_robust;
      trial.t_filter = rec.t_filter;
      trial.rays = rec.rays;
      rec = std::move(trial);
    }
  }
}

}  // namespace

const char* generatorName(Generator g) {
  switch (g) {
    case Generator::Default:
      return "default";
    case Generator::Contacts:
      return "contacts";
    case Generator::Approach:
      return "approach";
    case Generator::Antipodal:
      return "antipodal";
  }
  return "unknown";
}

// A certificate that a closed grasp is not force-closure, found cheaply: a wrench direction u
// with h(u) <= 0 (the exact support function of its wrench space, wrenchSupport), i.e. a
// direction no contact force can push the object in (Ferrari-Canny: force closure holds iff
// h > 0 in every direction). It is sought from the 12 axis directions and 20 fixed spread ones;
// the 4 with the lowest h then take a few subgradient steps down h on the unit sphere (the
// maximiser w of h(u) = u.w is its subgradient). Sound either way: a grasp is only rejected
// with a direction that proves it; a closure the search misses goes on to the certified test.
// ~100 support evaluations of a few contacts each: far below one certified quality (~1 ms).
bool provablyNotForceClosure(const Grasp& grasp, Measure measure) {
  static const std::vector<Wrench> starts = [] {
    std::vector<Wrench> u;
    for (int k = 0; k < 6; ++k)
      for (double sign : {1.0, -1.0}) {
        Wrench e = Wrench::Zero();
        e[k] = sign;
        u.push_back(e);
      }
    SplitMix64 rng(0x5eedf0c1ULL);
    for (int j = 0; j < 20; ++j) {
      Wrench w;
      for (int k = 0; k < 6; ++k) w[k] = rng.normal();
      u.push_back(w.normalized());
    }
    return u;
  }();
  // The cones once for every evaluation (wrenchSupport would build them per direction).
  const detail::ConeSet cones = detail::makeCones(grasp);
  std::vector<std::pair<double, int>> order;
  for (int j = 0; j < static_cast<int>(starts.size()); ++j) {
    const double h = detail::gwsSupport(cones, measure, starts[j], nullptr);
    if (h <= 0.0) return true;
    order.emplace_back(h, j);
  }
  std::sort(order.begin(), order.end());
  for (int s = 0; s < 4; ++s) {
    Wrench u = starts[order[s].second];
    double step = 0.5;
    for (int it = 0; it < 16; ++it) {
      Wrench w;
      const double h = detail::gwsSupport(cones, measure, u, &w);
      if (h <= 0.0) return true;
      const Wrench tangent = w - w.dot(u) * u;
      if (tangent.norm() < 1e-12) break;
      u = (u - step * tangent.normalized()).normalized();
      step *= 0.7;
    }
  }
  return false;
}

Generator parseGenerator(const std::string& name) {
  std::string s = name;
  for (char& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  for (Generator g : {Generator::Approach, Generator::Antipodal, Generator::Contacts, Generator::Default})
    if (s == generatorName(g)) return g;
  throw InputError("generator: expected approach, antipodal, contacts or default, found '" + name + "'");
}

Generator resolveGenerator(Generator g, int fingers) {
  if (g != Generator::Default) return g;
  return fingers == 2 ? Generator::Antipodal : Generator::Approach;
}

PlannerStats& PlannerStats::operator+=(const PlannerStats& s) {
  candidates += s.candidates;
  generation_failed += s.generation_failed;
  spread += s.spread;
  support += s.support;
  reach += s.reach;
  collision += s.collision;
  not_force_closure += s.not_force_closure;
  accepted += s.accepted;
  approach += s.approach;
  friction_cone += s.friction_cone;
  palm_collision += s.palm_collision;
  few_contacts += s.few_contacts;
  off_object += s.off_object;
  generation_s += s.generation_s;
  robust_s += s.robust_s;
  filter_s += s.filter_s;
  collision_s += s.collision_s;
  quality_s += s.quality_s;
  refine_s += s.refine_s;
  setup_s += s.setup_s;
  loop_wall_s += s.loop_wall_s;
  total_wall_s += s.total_wall_s;
  rays_cast += s.rays_cast;
  return *this;
}

Grasp PlannedGrasp::grasp() const {
  Grasp g;
  g.contacts.reserve(contacts.size());
  for (const PlannedContact& c : contacts) g.contacts.push_back(c.contact);
  g.friction = friction;
  g.torque_origin = torque_origin;
  g.torque_scale = torque_scale;
  g.contact_model = contact_model;
  g.torsional_friction_m = torsional_friction_m;
  return g;
}

const char* candidateOutcomeName(CandidateOutcome o) {
  switch (o) {
    case CandidateOutcome::Pending:
      return "pending";
    case CandidateOutcome::GenerationFailed:
      return "generation_failed";
    case CandidateOutcome::Approach:
      return "approach";
    case CandidateOutcome::FrictionCone:
      return "friction_cone";
    case CandidateOutcome::PalmCollision:
      return "palm_collision";
    case CandidateOutcome::FewContacts:
      return "few_contacts";
    case CandidateOutcome::Spread:
      return "spread";
    case CandidateOutcome::Support:
      return "support";
    case CandidateOutcome::Reach:
      return "reach";
    case CandidateOutcome::Collision:
      return "collision";
    case CandidateOutcome::NotForceClosure:
      return "not_force_closure";
    case CandidateOutcome::OffObject:
      return "off_object";
    case CandidateOutcome::Accepted:
      return "accepted";
  }
  return "unknown";
}

void PlannerOptions::validate() const {
  auto fail = [](const std::string& m) { throw InputError("planner options: " + m); };
  if (num_candidates < 1 || num_candidates > 10000000)
    fail("candidates must be 1..10000000, found " + std::to_string(num_candidates));
  if (threads < 0 || threads > 1024) fail("threads must be 0 (all cores) .. 1024, found " + std::to_string(threads));
  if (const std::string e = frictionError(friction); !e.empty()) fail(e);
  quality.validate();
  ranking_quality.validate();
  hand_pose.validate();
  if (support.mode == SupportMode::Plane &&
      (!support.plane_W.normal.allFinite() || !(support.plane_W.normal.norm() > 0.0) ||
       !std::isfinite(support.plane_W.d)))
    fail("support plane needs a finite non-zero normal and finite offset");
  if (!std::isfinite(support_clearance_m)) fail("support clearance must be finite");
  // Robustness is reported even without placement, so these always matter.
  if (!std::isfinite(robust_radius_m) || !std::isfinite(robust_height_m)) fail("robust radius / height must be finite");
  if (robust_rays < 3 || robust_rays > 256) fail("robust rays must be 3..256, found " + std::to_string(robust_rays));
  if (!(torque_scale <= 0.0) && !std::isfinite(torque_scale)) fail("torque scale must be finite");
  if (!(approach_tilt_rad >= 0.0 && approach_tilt_rad <= 1.0)) fail("approach tilt must be in [0, 1] rad");
  if (!std::isfinite(standoff_max_m) || standoff_max_m > 1.0) fail("standoff max must be finite and <= 1 m");
  if (jaw_rolls < 1 || jaw_rolls > 64) fail("jaw rolls must be 1..64, found " + std::to_string(jaw_rolls));
  if (refine_steps < 0 || refine_steps > 64 || refine_rounds < 0 || refine_rounds > 16 || refine_top < 1 ||
      refine_top > 64)
    fail("refinement must be 0..64 steps, 0..16 rounds, 1..64 of the running best");
  if (!view_point_W.allFinite() && !view_point_W.hasNaN()) fail("view point must be finite or NaN");
}

std::string PlanResult::summary() const {
  std::ostringstream os;
  os << stats.candidates << " candidates: " << stats.accepted << " accepted, rejected " << stats.generation_failed
     << " generation, " << stats.spread << " spread, " << stats.support << " support, " << stats.reach << " reach, "
     << stats.collision << " collision, " << stats.not_force_closure << " not force-closure";
  if (generator != Generator::Contacts)
    os << ", " << stats.approach << " approach, " << stats.friction_cone << " friction cone, " << stats.palm_collision
       << " palm collision, " << stats.few_contacts << " few contacts, " << stats.off_object << " off object";
  os << " [" << generatorName(generator) << "]";
  if (!grasps.empty()) os << "; best " << grasps.front().quality.value;
  os << " (" << stats.total_wall_s * 1e3 << " ms)";
  return os.str();
}

PlanResult planGrasps(const TriangleMesh& mesh_W, const HandModel& hand, const PlannerOptions& options) {
  const Clock::time_point t_start = Clock::now();
  options.validate();
  validateMesh(mesh_W, "planner mesh");
  if (!options.completed_triangles.empty() && options.completed_triangles.size() != mesh_W.triangles.size()) {
    std::ostringstream os;
    os << "planner options: completed_triangles has " << options.completed_triangles.size() << " flags for "
       << mesh_W.triangles.size() << " triangles (expected one per triangle or none)";
    throw InputError(os.str());
  }
  const int k = hand.numFingers();
  RAYGRASP_CHECK(k >= 2 && k <= 4, "hand with 2..4 fingers");
  const double gamma_m = plannedTorsionalFriction_m(hand, options);  // > 0: soft contacts

  PlanResult result;
  PlanContext c(mesh_W, hand, options);
  c.k = k;
  c.gamma_m = gamma_m;
  c.generator = resolveGenerator(options.generator, k);
  result.generator = c.generator;
  if (c.generator == Generator::Antipodal && k != 2)
    throw InputError("planner options: generator antipodal needs a two-finger hand, '" + hand.name() + "' has " +
                     std::to_string(k) + " fingers");
  const bool hand_first = c.generator != Generator::Contacts;
  if (hand_first) {
    c.preshape_names = hand.preshapeNames();
    if (!options.preshape.empty()) hand.preshapeJoints(options.preshape);  // InputError naming the preshapes
    for (const auto& name : c.preshape_names) c.preshapes.push_back(hand.preshapeJoints(name));
  }
  const int cores = std::max(1, tbb::info::default_concurrency());
  c.threads = options.threads > 0 ? std::min(options.threads, cores) : cores;
  // The support plane first: the candidate filters need it before the mass properties are in.
  Eigen::AlignedBox3d bbox_W;
  for (const auto& v : mesh_W.vertices) bbox_W.extend(v);
  c.diag = (bbox_W.max() - bbox_W.min()).norm();
  switch (options.support.mode) {
    case SupportMode::Auto:
      c.has_support = true;
      c.support_W = Plane{Eigen::Vector3d::UnitZ(), bbox_W.min().z()};  // z-up meshes rest on their lowest point
      break;
    case SupportMode::Plane: {
      const double len = options.support.plane_W.normal.norm();
      c.has_support = true;
      c.support_W = Plane{options.support.plane_W.normal / len, options.support.plane_W.d / len};
      break;
    }
    case SupportMode::None:
      break;
  }
  result.has_support = c.has_support;
  result.support_W = c.support_W;
  const double pad = hand.padRadius_m();
  c.clearance = options.support_clearance_m >= 0.0 ? options.support_clearance_m : pad;
  c.robust.radius_m = options.robust_radius_m > 0.0 ? options.robust_radius_m : pad;
  c.robust.height_m = options.robust_height_m > 0.0 ? options.robust_height_m : pad;
  c.robust.rays = options.robust_rays;
  c.robust.footprint_plane = options.pad_footprint_normals;
  c.robust.validate();
  if (hand_first) {
    // 0.3 of how far the open fingertips reach beyond the palm origin along the approach.
    double reach = 0.0;
    for (const auto& q : c.preshapes)
      for (int f = 0; f < k; ++f) reach = std::max(reach, fingertipFK(hand, f, q[f]).p_H.dot(hand.approachAxis_H()));
    c.standoff_max = options.standoff_max_m > 0.0 ? options.standoff_max_m : 0.3 * reach;
    // Per preshape, how far the pads' midpoint is ahead of the palm's front (the foremost point
    // of the parts off the fingers) along the approach.
    for (std::size_t j = 0; j < c.preshapes.size(); ++j) {
      HandPose open;
      open.reachable = true;
      open.joint_angles = c.preshapes[j];
      double front = -std::numeric_limits<double>::infinity();
      const Eigen::Vector3d z = hand.approachAxis_H();
      for (const HandShape& sh : posedHandShapes(hand, open)) {
        if (sh.finger >= 0) continue;
        const Eigen::Matrix3d& R = sh.X_WS.linear();
        const Eigen::Vector3d zs = R.transpose() * z;  // the approach axis in the shape's frame
        const double o = sh.X_WS.translation().dot(z);
        switch (sh.type) {
          case HandShape::Type::Box:
            front = std::max(front, o + 0.5 * sh.size.cwiseProduct(zs.cwiseAbs()).sum());
            break;
          case HandShape::Type::Sphere:
            front = std::max(front, o + sh.size.x());
            break;
          case HandShape::Type::Cylinder:
            front = std::max(front, o + 0.5 * sh.size.y() * std::abs(zs.z()) +
                                        sh.size.x() * std::sqrt(std::max(0.0, 1.0 - zs.z() * zs.z())));
            break;
          case HandShape::Type::Mesh:
            for (const auto& v : sh.mesh->vertices) front = std::max(front, (sh.X_WS * v).dot(z));
            break;
        }
      }
      double mid = 0.0;
      for (int f = 0; f < k; ++f) mid += fingertipFK(hand, f, c.preshapes[j][f]).p_H.dot(z) / k;
      c.palm_clearance.push_back(std::isfinite(front) ? mid - front : std::numeric_limits<double>::infinity());
      c.fronts.push_back(approachFront(hand, c.preshapes[j], z, 0.01));
    }
    // Fingers tied across fingers (union of the couplings' finger pairs).
    std::vector<int> group(k);
    for (int f = 0; f < k; ++f) group[f] = f;
    std::function<int(int)> root = [&](int f) { return group[f] == f ? f : group[f] = root(group[f]); };
    for (const auto& cp : hand.fingerCouplings()) group[root(cp.finger)] = root(cp.master_finger);
    for (int r = 0; r < k; ++r) {
      std::vector<int> members;
      for (int f = 0; f < k; ++f)
        if (root(f) == r) members.push_back(f);
      if (members.size() > 1) c.coupled_groups.push_back(members);
    }
    // Per preshape, its pads in the preshape (opening, centre, depth, closing axis) and where
    // its closing pads take round sections and slabs (diskFits).
    for (const auto& q : c.preshapes) {
      c.span.push_back(padSpan(hand, q));
      c.max_opening = std::max(c.max_opening, c.span.back().opening);
      c.disk_fits.push_back(cachedDiskFits(hand, q, c.span.back(), SectionShape::Disk));
      c.slab_fits.push_back(cachedDiskFits(hand, q, c.span.back(), SectionShape::Slab));
      c.pad_paths.push_back(padPaths(hand, q));
      c.slab_judged.push_back(
          std::any_of(c.slab_fits.back()->begin(), c.slab_fits.back()->end(), [](const DiskFit& f) { return f.ok; }));
      c.judged.push_back(
          std::any_of(c.disk_fits.back()->begin(), c.disk_fits.back()->end(), [](const DiskFit& f) { return f.ok; }));
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& v : mesh_W.vertices) mean += v / static_cast<double>(mesh_W.vertices.size());
    c.covariance.setZero();
    for (const auto& v : mesh_W.vertices) c.covariance += (v - mean) * (v - mean).transpose();
    c.covariance /= static_cast<double>(mesh_W.vertices.size());
  }

  const int n = options.num_candidates;
  std::vector<CandidateRecord> records(n);

  // ---- Set-up: mass properties, the ray caster's BVH and the collision world are independent.
  // With several threads the BVH is built here while a worker builds the collision world; the
  // contacts generator's first stage starts as soon as the BVH is in (it does not need the
  // collision world), the hand-first stages wait for everything.
  auto mass = [&] { result.mesh_properties = computeMassProperties(mesh_W); };
  auto rays = [&] {
    c.caster = std::make_unique<RayCaster>(mesh_W);
    c.sampler = std::make_unique<SurfaceSampler>(*c.caster);
  };
  auto objects = [&] {
    if (!options.check_collision) return;
    c.world.setObject(mesh_W);
    if (options.occupancy != nullptr) c.world.addOccupancy(*options.occupancy, options.unknown_as_occupied);
  };
  auto contacts = [&](int i) { contactsStage(c, i, records[i]); };
  Clock::time_point t_loop;
  if (c.threads == 1) {
    // In a one-thread arena: Embree builds its BVH with TBB, and outside an arena it would take
    // every core (a --threads 1 plan, e.g. one of several shards run side by side, must not).
    arenaFor(1).execute([&] {
      mass();
      rays();
      objects();
    });
    t_loop = Clock::now();
    if (!hand_first) forEachIndex(1, n, contacts);
  } else {
    arenaFor(c.threads).execute([&] {
      tbb::task_group tg;
      tg.run(objects);
      tg.run(mass);
      // Isolated: while Embree waits inside its own parallel build this thread must not pick up
      // the collision world, which would hold back the BVH and with it every candidate.
      tbb::this_task_arena::isolate([&] { rays(); });
      t_loop = Clock::now();
      if (!hand_first)
        tbb::parallel_for(tbb::blocked_range<int>(0, n, 1), [&](const tbb::blocked_range<int>& r) {
          for (int i = r.begin(); i != r.end(); ++i) contacts(i);
        });
      tg.wait();
    });
  }
  const double setup_s = secondsBetween(t_start, t_loop);
  const MeshProperties& props = result.mesh_properties;
  c.torque_origin = options.torque_origin.allFinite() ? options.torque_origin : props.center_of_mass;
  c.torque_scale =
      options.torque_scale > 0.0 ? options.torque_scale : (props.max_radius_m > 0.0 ? 1.0 / props.max_radius_m : 1.0);
  result.torque_origin = c.torque_origin;
  result.torque_scale = c.torque_scale;
  if (options.check_collision && c.has_support) c.world.addSupportPlane(c.support_W);

  // ---- Generator stages.
  if (hand_first) {
    c.scene.object = c.caster.get();
    c.scene.object_box = bbox_W;
    c.scene.has_support = c.has_support;
    c.scene.support_W = c.support_W;
    c.scene.world = options.check_collision ? &c.world : nullptr;
    if (c.generator == Generator::Approach)
      forEachIndex(c.threads, n, [&](int i) { approachStage(c, i, records[i]); });
    else
      forEachIndex(c.threads, n, [&](int i) { antipodalStage(c, i, records[i]); });
  } else if (options.check_collision) {
    HandPoseOptions pose_options = options.hand_pose;
    pose_options.collision_world = &c.world;
    if (c.has_support && pose_options.approach_hint_W.isZero())
      pose_options.approach_hint_W = -c.support_W.normal;  // from above the table
    poseStage(c, pose_options, records);
  }

  // ---- Quality and ranking of every candidate still pending.
  forEachIndex(c.threads, n, [&](int i) { scoreStage(c, records[i]); });
  if (hand_first && c.generator == Generator::Approach) refineStage(c, records);
  const Clock::time_point t_end = Clock::now();

  // ---- Best of n.
  PlannerStats& st = result.stats;
  st.candidates = n;
  result.outcomes.resize(n);
  result.candidate_quality.assign(n, 0.0);
  std::vector<int> accepted;
  for (int i = 0; i < n; ++i) {
    const CandidateRecord& rec = records[i];
    result.outcomes[i] = rec.outcome;
    st.generation_s += rec.t_gen;
    st.robust_s += rec.t_robust;
    st.filter_s += rec.t_filter;
    st.collision_s += rec.t_collision;
    st.quality_s += rec.t_quality;
    st.rays_cast += rec.rays;
    switch (rec.outcome) {
      case CandidateOutcome::Pending:
        RAYGRASP_CHECK(false, "every candidate has an outcome");
        break;
      case CandidateOutcome::GenerationFailed:
        ++st.generation_failed;
        break;
      case CandidateOutcome::Approach:
        ++st.approach;
        break;
      case CandidateOutcome::FrictionCone:
        ++st.friction_cone;
        break;
      case CandidateOutcome::PalmCollision:
        ++st.palm_collision;
        break;
      case CandidateOutcome::FewContacts:
        ++st.few_contacts;
        break;
      case CandidateOutcome::Spread:
        ++st.spread;
        break;
      case CandidateOutcome::Support:
        ++st.support;
        break;
      case CandidateOutcome::Reach:
        ++st.reach;
        break;
      case CandidateOutcome::Collision:
        ++st.collision;
        break;
      case CandidateOutcome::NotForceClosure:
        ++st.not_force_closure;
        break;
      case CandidateOutcome::OffObject:
        ++st.off_object;
        break;
      case CandidateOutcome::Accepted:
        ++st.accepted;
        result.candidate_quality[i] = rec.score;
        accepted.push_back(i);
        break;
    }
  }
  std::stable_sort(accepted.begin(), accepted.end(), [&](int a, int b) { return records[a].score > records[b].score; });
  const std::size_t keep =
      options.max_grasps > 0 ? std::min<std::size_t>(accepted.size(), options.max_grasps) : accepted.size();
  result.grasps.reserve(keep);
  for (std::size_t j = 0; j < keep; ++j) result.grasps.push_back(std::move(records[accepted[j]].grasp));

  // ---- Certify the kept grasps to the requested tolerance (slot per grasp).
  const Clock::time_point t_refine = Clock::now();
  forEachIndex(c.threads, static_cast<int>(keep), [&](int j) {
    PlannedGrasp& g = result.grasps[j];
    g.quality = evaluateQuality(g.grasp(), options.measure, options.quality);
  });
  if (k > 2 || gamma_m > 0.0)
    std::stable_sort(result.grasps.begin(), result.grasps.end(),
                     [](const PlannedGrasp& a, const PlannedGrasp& b) { return a.quality.value > b.quality.value; });
  st.refine_s = secondsBetween(t_refine, Clock::now());
  st.setup_s = setup_s;
  st.loop_wall_s = secondsBetween(t_loop, t_end);
  st.total_wall_s = secondsBetween(t_start, Clock::now());
  return result;
}

}  // namespace raygrasp

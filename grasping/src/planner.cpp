// The planner: candidates (§5) -> robust placement (§7) -> filters in order of cost (§6) ->
// quality (§3-4) -> best of n. Candidates are independent (own seed, own result slot), so TBB
// may run them in any order on any number of threads without changing the result.
#include "raygrasp/grasping/planner.hpp"

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <cmath>
#include <limits>
#include <sstream>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/geometry/raycast.hpp"
#include "raygrasp/grasping/candidates.hpp"
#include "raygrasp/grasping/robust_contact.hpp"
#include "raygrasp/hand/collision.hpp"
#include "raygrasp/geometry/occupancy.hpp"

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

struct CandidateRecord {
  CandidateOutcome outcome = CandidateOutcome::GenerationFailed;
  PlannedGrasp grasp;
  double score = 0.0;  // ranking key: quality, or the antipodal margin for two fingers
  double t_gen = 0, t_robust = 0, t_filter = 0, t_collision = 0, t_quality = 0;
  long long rays = 0;
};
}  // namespace

const char* candidateOutcomeName(CandidateOutcome o) {
  switch (o) {
    case CandidateOutcome::GenerationFailed: return "generation_failed";
    case CandidateOutcome::Spread: return "spread";
    case CandidateOutcome::Support: return "support";
    case CandidateOutcome::Reach: return "reach";
    case CandidateOutcome::Collision: return "collision";
    case CandidateOutcome::NotForceClosure: return "not_force_closure";
    case CandidateOutcome::Accepted: return "accepted";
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
  if (support.mode == SupportMode::Plane && (!support.plane_W.normal.allFinite() ||
                                             !(support.plane_W.normal.norm() > 0.0) || !std::isfinite(support.plane_W.d)))
    fail("support plane needs a finite non-zero normal and finite offset");
  if (!std::isfinite(support_clearance_m)) fail("support clearance must be finite");
  // Robustness is reported even without placement, so these always matter.
  if (!std::isfinite(robust_radius_m) || !std::isfinite(robust_height_m))
    fail("robust radius / height must be finite");
  if (robust_rays < 3 || robust_rays > 256) fail("robust rays must be 3..256, found " + std::to_string(robust_rays));
  if (!(torque_scale <= 0.0) && !std::isfinite(torque_scale)) fail("torque scale must be finite");
}

std::string PlanResult::summary() const {
  std::ostringstream os;
  os << stats.candidates << " candidates: " << stats.accepted << " accepted, rejected " << stats.generation_failed
     << " generation, " << stats.spread << " spread, " << stats.support << " support, " << stats.reach << " reach, "
     << stats.collision << " collision, " << stats.not_force_closure << " not force-closure";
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
  const int cores = std::max(1, tbb::info::default_concurrency());
  const int threads = options.threads > 0 ? std::min(options.threads, cores) : cores;
  // The support plane first: the candidate filters need it before the mass properties are in.
  Eigen::AlignedBox3d bbox_W;
  for (const auto& v : mesh_W.vertices) bbox_W.extend(v);
  switch (options.support.mode) {
    case SupportMode::Auto:
      result.has_support = true;
      result.support_W = Plane{Eigen::Vector3d::UnitZ(), bbox_W.min().z()};  // z-up meshes rest on their lowest point
      break;
    case SupportMode::Plane: {
      const double len = options.support.plane_W.normal.norm();
      result.has_support = true;
      result.support_W = Plane{options.support.plane_W.normal / len, options.support.plane_W.d / len};
      break;
    }
    case SupportMode::None: break;
  }
  const double pad = hand.padRadius_m();
  const double clearance = options.support_clearance_m >= 0.0 ? options.support_clearance_m : pad;
  RobustnessOptions robust;
  robust.radius_m = options.robust_radius_m > 0.0 ? options.robust_radius_m : pad;
  robust.height_m = options.robust_height_m > 0.0 ? options.robust_height_m : pad;
  robust.rays = options.robust_rays;
  robust.footprint_plane = options.pad_footprint_normals;
  robust.validate();

  const int n = options.num_candidates;
  std::vector<CandidateRecord> records(n);
  std::vector<std::vector<FingertipTarget>> targets_of(n);
  std::unique_ptr<RayCaster> caster_ptr;
  std::unique_ptr<SurfaceSampler> sampler_ptr;
  CollisionWorld world;

  // Stage 1 of a candidate (§5 generation, §7 robust placement, §6 spread and support
  // filters): cheap and alike for all candidates; it needs only the ray caster.
  auto contactsOf = [&](int i) {
    const RayCaster& caster = *caster_ptr;
    CandidateRecord& rec = records[i];
    SplitMix64 rng(candidateSeed(options.seed, static_cast<std::uint64_t>(i)));
    Clock::time_point t0 = Clock::now();
    const CandidateContacts cand =
        generateCandidate(caster, *sampler_ptr, k, options.friction, rng, options.pad_footprint_normals ? &robust : nullptr);
    rec.rays += cand.rays;
    Clock::time_point t1 = Clock::now();
    rec.t_gen = secondsBetween(t0, t1);
    if (!cand.ok) return;  // GenerationFailed

    PlannedGrasp& g = rec.grasp;
    g.candidate = i;
    g.grasp.friction = options.friction;
    if (gamma_m > 0.0) {
      g.grasp.contact_model = ContactModel::Soft;
      g.grasp.torsional_friction_m = gamma_m;
    }
    for (int c = 0; c < k; ++c) {
      PlacedContact pc;
      if (options.robust_placement) {
        pc = placeRobustly(caster, cand.p_W[c], cand.n_W[c], cand.triangles[c], robust);
      } else {
        const RobustnessProbe probe = probeRobustness(caster, cand.p_W[c], cand.n_W[c], robust);
        pc.p_W = cand.p_W[c];
        pc.n_W = cand.n_W[c];
        pc.triangle = cand.triangles[c];
        pc.robustness = probe.robustness;
        pc.rays = probe.rays;
        pc.footprint_n_W = probe.footprint_normal_W;
      }
      rec.rays += pc.rays;
      Contact contact;
      contact.position = pc.p_W;
      contact.normal = options.pad_footprint_normals ? pc.footprint_n_W : pc.n_W;
      g.grasp.contacts.push_back(contact);
      PlannedContact meta;
      meta.triangle = pc.triangle;
      meta.robustness = pc.robustness;
      meta.moved = pc.moved;
      meta.completed = !options.completed_triangles.empty() && options.completed_triangles[pc.triangle] != 0;
      g.contacts.push_back(meta);
    }
    Clock::time_point t2 = Clock::now();
    rec.t_robust = secondsBetween(t1, t2);

    // §6 filters, cheapest first.
    std::vector<FingertipTarget>& targets = targets_of[i];
    targets.resize(k);
    for (int c = 0; c < k; ++c) {
      targets[c].p_W = g.grasp.contacts[c].position;
      targets[c].n_W = g.grasp.contacts[c].normal;
    }
    const bool spread_ok = spreadFeasible(hand, targets);
    bool support_ok = true;
    if (spread_ok && result.has_support)
      for (const auto& t : targets)
        if (result.support_W.signedDistance(t.p_W) < clearance) support_ok = false;
    rec.t_filter = secondsBetween(t2, Clock::now());
    rec.outcome = !spread_ok ? CandidateOutcome::Spread
                             : (!support_ok ? CandidateOutcome::Support : CandidateOutcome::NotForceClosure);
    if (rec.outcome != CandidateOutcome::NotForceClosure) targets = {};  // only survivors keep theirs
  };

  // Set-up and stage 1. Mass properties, the ray caster's BVH and the collision world's triangle
  // tree are independent; with several threads the BVH is built here while a worker builds the
  // collision world, and the candidates' first stage starts as soon as the BVH is in (it does
  // not need the collision world).
  auto mass = [&] { result.mesh_properties = computeMassProperties(mesh_W); };
  auto rays = [&] {
    caster_ptr = std::make_unique<RayCaster>(mesh_W);
    sampler_ptr = std::make_unique<SurfaceSampler>(caster_ptr->mesh());
  };
  auto objects = [&] {
    if (!options.check_collision) return;
    world.setObject(mesh_W);
    if (options.occupancy != nullptr) world.addOccupancy(*options.occupancy, options.unknown_as_occupied);
  };
  // Set-up time: until the candidates can start (with several threads the collision world
  // and mass properties are still being built then).
  Clock::time_point t_loop;
  if (threads == 1) {
    // In a one-thread arena: Embree builds its BVH with TBB, and outside an arena it would take
    // every core (a --threads 1 plan, e.g. one of several shards run side by side, must not).
    arenaFor(1).execute([&] {
      mass();
      rays();
      objects();
    });
    t_loop = Clock::now();
    for (int i = 0; i < n; ++i) contactsOf(i);
  } else {
    arenaFor(threads).execute([&] {
      tbb::task_group tg;
      tg.run(objects);
      tg.run(mass);
      // Isolated: while Embree waits inside its own parallel build this thread must not pick up
      // the collision world, which would hold back the BVH and with it every candidate.
      tbb::this_task_arena::isolate([&] { rays(); });
      t_loop = Clock::now();
      tbb::parallel_for(tbb::blocked_range<int>(0, n, 1), [&](const tbb::blocked_range<int>& r) {
        for (int i = r.begin(); i != r.end(); ++i) contactsOf(i);
      });
      tg.wait();
    });
  }
  const double setup_s = secondsBetween(t_start, t_loop);
  const MeshProperties& props = result.mesh_properties;
  result.torque_origin = options.torque_origin.allFinite() ? options.torque_origin : props.center_of_mass;
  result.torque_scale = options.torque_scale > 0.0 ? options.torque_scale
                                                   : (props.max_radius_m > 0.0 ? 1.0 / props.max_radius_m : 1.0);
  if (options.check_collision && result.has_support) world.addSupportPlane(result.support_W);
  HandPoseOptions pose_options = options.hand_pose;
  if (options.check_collision) pose_options.collision_world = &world;
  if (result.has_support && pose_options.approach_hint_W.isZero()) pose_options.approach_hint_W = -result.support_W.normal;  // from above the table

  // Survivors of stage 1 (NotForceClosure marks "not decided yet" until quality is known).
  std::vector<int> alive;
  for (int i = 0; i < n; ++i)
    if (records[i].outcome == CandidateOutcome::NotForceClosure) alive.push_back(i);

  // Stage 2, the hand filter (§6): one pose search per survivor over the finger-to-contact
  // assignments and its seeds; with the world given it keeps the palm out of the object and
  // takes the first reachable collision-free pose. The few survivors cost ~100x the others,
  // so with several threads all their seeds form one queue, seed-major (seed 0 of every
  // survivor first): a thread is never left alone with one candidate's seeds, and a search
  // that ends early rarely has later seeds solved in vain. The choice walks each search's
  // seeds in order, so the result is the same for any thread count.
  std::vector<HandPose> pose_of(alive.size());  // per survivor
  if (options.check_collision && !alive.empty()) {
    const int m = static_cast<int>(alive.size());
    std::vector<PoseSearch> searches;
    searches.reserve(m);
    for (int j = 0; j < m; ++j) {
      const Clock::time_point t0 = Clock::now();
      searches.emplace_back(hand, targets_of[alive[j]], pose_options);
      records[alive[j]].t_collision += secondsBetween(t0, Clock::now());
    }
    std::vector<std::vector<PoseSeed>> seeds_of(m);
    std::vector<std::vector<double>> seconds_of(m);
    for (int j = 0; j < m; ++j) {
      seeds_of[j].resize(searches[j].numSeeds());
      seconds_of[j].assign(searches[j].numSeeds(), 0.0);
    }
    auto solve = [&](int j, int s) {
      const Clock::time_point t0 = Clock::now();
      seeds_of[j][s] = searches[j].solveSeed(s);
      seconds_of[j][s] = secondsBetween(t0, Clock::now());
    };
    std::vector<int> ends(m);  // one past the last seed choose() needs
    if (threads == 1) {
      for (int j = 0; j < m; ++j) {
        ends[j] = searches[j].numSeeds();
        for (int s = 0; s < ends[j]; ++s) {
          solve(j, s);
          if (PoseSearch::endsSearch(seeds_of[j][s])) ends[j] = s + 1;
        }
      }
    } else {
      std::vector<std::pair<int, int>> queue;  // (survivor, seed), seed-major
      int max_seeds = 0;
      for (const auto& sr : searches) max_seeds = std::max(max_seeds, sr.numSeeds());
      for (int s = 0; s < max_seeds; ++s)
        for (int j = 0; j < m; ++j)
          if (s < searches[j].numSeeds()) queue.emplace_back(j, s);
      std::vector<std::atomic<int>> first_end(m);
      for (auto& e : first_end) e.store(std::numeric_limits<int>::max());
      std::atomic<std::size_t> next{0};
      arenaFor(threads).execute([&] {
        tbb::parallel_for(0, threads, [&](int) {
          for (std::size_t q; (q = next.fetch_add(1)) < queue.size();) {
            const auto [j, s] = queue[q];
            if (first_end[j].load() < s) continue;  // an earlier seed already ended this search
            solve(j, s);
            if (PoseSearch::endsSearch(seeds_of[j][s])) {
              int cur = first_end[j].load();
              while (s < cur && !first_end[j].compare_exchange_weak(cur, s)) {
              }
            }
          }
        }, tbb::simple_partitioner());
      });
      for (int j = 0; j < m; ++j) {
        const int f = first_end[j].load();
        ends[j] = f == std::numeric_limits<int>::max() ? searches[j].numSeeds() : f + 1;
      }
    }
    for (int j = 0; j < m; ++j) {
      seeds_of[j].resize(ends[j]);
      CandidateRecord& rec = records[alive[j]];
      for (double t : seconds_of[j]) rec.t_collision += t;  // seeds solved in vain too (0 when skipped)
      pose_of[j] = PoseSearch::choose(seeds_of[j]);
    }
  }

  // Stage 3: the pose's verdict, then the quality.
  auto finish = [&](int j) {
    const int i = alive[j];
    CandidateRecord& rec = records[i];
    PlannedGrasp& g = rec.grasp;
    g.grasp.torque_origin = result.torque_origin;
    g.grasp.torque_scale = result.torque_scale;
    if (options.check_collision) {
      const HandPose& pose = pose_of[j];
      if (!pose.reachable) { rec.outcome = CandidateOutcome::Reach; return; }
      if (pose.collision) { rec.outcome = CandidateOutcome::Collision; return; }
      g.X_WH = pose.X_WH;
      g.joint_angles = pose.joint_angles;
      // Contacts in finger order, so grasp.contacts[i] is finger i's.
      Grasp reordered = g.grasp;
      std::vector<PlannedContact> meta(k);
      for (int c = 0; c < k; ++c) {
        const int src = pose.target_of_finger.empty() ? c : pose.target_of_finger[c];
        reordered.contacts[c] = g.grasp.contacts[src];
        meta[c] = g.contacts[src];
      }
      g.grasp = std::move(reordered);
      g.contacts = std::move(meta);
    }
    Clock::time_point t4 = Clock::now();
    g.quality = evaluateQuality(g.grasp, options.measure, options.ranking_quality);
    if (k == 2) {
      // Two point contacts are never force-closure (quality 0); a parallel jaw holds by the
      // pads' torsional friction when the pair is antipodal (Nguyen 1988): the contact line
      // inside both friction cones. With point contacts such pairs rank by their margin to the
      // cone boundary; with soft contacts (gamma_m > 0) the pads' torsion makes antipodal (and
      // nearly antipodal) pairs force-closure, so the certified quality accepts and ranks them,
      // as for more fingers, and the margin is only reported.
      const Eigen::Vector3d line = (g.grasp.contacts[1].position - g.grasp.contacts[0].position).normalized();
      const double a0 = std::acos(std::clamp(line.dot(-g.grasp.contacts[0].normal), -1.0, 1.0));
      const double a1 = std::acos(std::clamp((-line).dot(-g.grasp.contacts[1].normal), -1.0, 1.0));
      g.antipodal_margin_rad = std::atan(options.friction) - std::max(a0, a1);
    }
    if (k == 2 && !(gamma_m > 0.0)) {
      rec.score = g.antipodal_margin_rad;
      rec.outcome = g.antipodal_margin_rad > 0.0 ? CandidateOutcome::Accepted : CandidateOutcome::NotForceClosure;
    } else {
      rec.score = g.quality.value;
      rec.outcome = g.quality.force_closure ? CandidateOutcome::Accepted : CandidateOutcome::NotForceClosure;
    }
    rec.t_quality = secondsBetween(t4, Clock::now());
  };
  if (threads == 1) {
    for (int j = 0; j < static_cast<int>(alive.size()); ++j) finish(j);
  } else {
    arenaFor(threads).execute([&] {
      tbb::parallel_for(0, static_cast<int>(alive.size()), [&](int j) { finish(j); });
    });
  }
  const Clock::time_point t_end = Clock::now();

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
      case CandidateOutcome::GenerationFailed: ++st.generation_failed; break;
      case CandidateOutcome::Spread: ++st.spread; break;
      case CandidateOutcome::Support: ++st.support; break;
      case CandidateOutcome::Reach: ++st.reach; break;
      case CandidateOutcome::Collision: ++st.collision; break;
      case CandidateOutcome::NotForceClosure: ++st.not_force_closure; break;
      case CandidateOutcome::Accepted:
        ++st.accepted;
        result.candidate_quality[i] = rec.score;
        accepted.push_back(i);
        break;
    }
  }
  std::stable_sort(accepted.begin(), accepted.end(), [&](int a, int b) {
    return records[a].score > records[b].score;
  });
  const std::size_t keep = options.max_grasps > 0 ? std::min<std::size_t>(accepted.size(), options.max_grasps)
                                                  : accepted.size();
  result.grasps.reserve(keep);
  for (std::size_t j = 0; j < keep; ++j) result.grasps.push_back(std::move(records[accepted[j]].grasp));
  // Certify the kept grasps to the requested tolerance (in parallel too; slot per grasp).
  const Clock::time_point t_refine = Clock::now();
  auto refine = [&](std::size_t j) {
    PlannedGrasp& g = result.grasps[j];
    g.quality = evaluateQuality(g.grasp, options.measure, options.quality);
  };
  if (threads == 1) {
    for (std::size_t j = 0; j < keep; ++j) refine(j);
  } else {
    arenaFor(threads).execute([&] {
      tbb::parallel_for(std::size_t(0), keep, [&](std::size_t j) { refine(j); });
    });
  }
  if (k > 2 || gamma_m > 0.0)
    std::stable_sort(result.grasps.begin(), result.grasps.end(), [](const PlannedGrasp& a, const PlannedGrasp& b) {
      return a.quality.value > b.quality.value;
    });
  st.refine_s = secondsBetween(t_refine, Clock::now());
  st.setup_s = setup_s;
  st.loop_wall_s = secondsBetween(t_loop, t_end);
  st.total_wall_s = secondsBetween(t_start, Clock::now());
  return result;
}

}  // namespace raygrasp

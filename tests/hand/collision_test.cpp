// Collision of the posed hand: known free / colliding configurations of a parallel-jaw grasp on a
// 4 cm cube against the mesh, a support plane, an octree, and unknown space in explicit mode.
#include "raygrasp/hand/collision.hpp"

#include <gtest/gtest.h>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>

#include "hand_impl.hpp"
#include "raygrasp/geometry/math.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/primitives.hpp"
#include "raygrasp/hand/kinematics.hpp"
#include "raygrasp/geometry/occupancy.hpp"

using raygrasp::CollisionWorld;
using raygrasp::FingertipTarget;
using raygrasp::HandModel;
using raygrasp::HandPose;
using raygrasp::kPi;
using raygrasp::Occupancy;
using raygrasp::OccupancyMap;
using raygrasp::TriangleMesh;

namespace {

TriangleMesh boxMesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.triangles.emplace_back(t[0], t[1], t[2]);
  return m;
}

// The cube [-2, 2] x [-2, 2] x [0, 4] cm on the table z = 0.
const Eigen::Vector3d kLo(-0.02, -0.02, 0.0), kHi(0.02, 0.02, 0.04);

// Parallel jaw from above, contacts at mid height on the +-x faces, `inset` metres inside them.
HandPose jawGrasp(const HandModel& h, double inset = 0.0) {
  std::vector<FingertipTarget> t(2);
  t[0].p_W = Eigen::Vector3d(0.02 - inset, 0, 0.02);
  t[0].n_W = Eigen::Vector3d(1, 0, 0);
  t[1].p_W = Eigen::Vector3d(-0.02 + inset, 0, 0.02);
  t[1].n_W = Eigen::Vector3d(-1, 0, 0);
  raygrasp::HandPoseOptions opt;
  opt.approach_hint_W = Eigen::Vector3d(0, 0, -1);
  HandPose p = raygrasp::poseFromContacts(h, t, opt);
  EXPECT_TRUE(p.reachable) << p.reason;
  return p;
}

double signedVolume(const TriangleMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles) v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  return v;
}
}  // namespace

TEST(Collision, ObjectMesh) {
  const HandModel h = HandModel::builtin("parallel_jaw");
  CollisionWorld world;
  world.setObject(boxMesh(kLo, kHi));
  const HandPose pose = jawGrasp(h);
  const auto free = world.check(h, pose);
  EXPECT_FALSE(free.collision) << free.first_pair;
  EXPECT_TRUE(free.first_pair.empty());

  // Pads pushed 2 mm into the faces: the pads may overlap the object at the contacts, nothing
  // else touches it.
  EXPECT_FALSE(world.check(h, jawGrasp(h, 0.002)).collision);
  // 15 mm inside: the finger bodies behind the pads now cut the cube.
  const auto deep = world.check(h, jawGrasp(h, 0.015));
  EXPECT_TRUE(deep.collision);
  EXPECT_NE(deep.first_pair.find("finger"), std::string::npos) << deep.first_pair;
  EXPECT_NE(deep.first_pair.find("vs object"), std::string::npos) << deep.first_pair;

  // A taller object (top at 7 cm) reaches the hand body (its underside is at 6.5 cm).
  CollisionWorld tall;
  tall.setObject(boxMesh(kLo, Eigen::Vector3d(0.02, 0.02, 0.07)));
  const auto r = tall.check(h, pose);
  EXPECT_TRUE(r.collision);
  EXPECT_EQ(r.first_pair, "hand vs object");
  EXPECT_THROW(world.setObject(TriangleMesh{}), raygrasp::InputError);
}

TEST(Collision, SupportPlane) {
  const HandModel h = HandModel::builtin("parallel_jaw");
  const HandPose pose = jawGrasp(h);  // pad spheres reach down to z = 12 mm
  CollisionWorld table;
  table.addSupportPlane(raygrasp::Plane{Eigen::Vector3d(0, 0, 1), 0.0});
  EXPECT_FALSE(table.check(h, pose).collision);
  CollisionWorld high;
  high.addSupportPlane(raygrasp::Plane{Eigen::Vector3d(0, 0, 2), 2 * 0.014});  // z = 14 mm, normal not unit
  const auto r = high.check(h, pose);
  EXPECT_TRUE(r.collision);
  EXPECT_NE(r.first_pair.find("vs support plane"), std::string::npos) << r.first_pair;
  CollisionWorld just_below;
  just_below.addSupportPlane(raygrasp::Plane{Eigen::Vector3d(0, 0, 1), 0.011});
  EXPECT_FALSE(just_below.check(h, pose).collision);
}

TEST(Collision, FingersAgainstEachOther) {
  const HandModel h = HandModel::builtin("dlr4");
  HandPose pose;
  pose.joint_angles = {h.nominalJoints(0), h.nominalJoints(1), h.nominalJoints(2), h.nominalJoints(3)};
  for (auto& q : pose.joint_angles) q << 0.0, 0.1, 0.1;
  CollisionWorld empty;
  const auto open = empty.check(h, pose);
  EXPECT_FALSE(open.collision) << open.first_pair;
  // Curled further, the thumb tip meets the middle fingertip opposite it.
  for (auto& q : pose.joint_angles) q << 0.0, 0.2, 0.2;
  const auto curled = empty.check(h, pose);
  EXPECT_TRUE(curled.collision);
  EXPECT_NE(curled.first_pair.find("thumb"), std::string::npos) << curled.first_pair;
  for (auto& q : pose.joint_angles) q << 0.0, 0.1, 0.1;
  // Index (y = -35 mm) and middle (y = 0) abducted towards each other by 30 deg: 55 mm
  // proximal links of radius 8 mm cross.
  pose.joint_angles[1][0] = -0.52;  // +x abduction axis: a negative angle swings the tip to +y
  pose.joint_angles[2][0] = 0.52;
  const auto r = empty.check(h, pose);
  EXPECT_TRUE(r.collision);
  EXPECT_NE(r.first_pair.find("index"), std::string::npos) << r.first_pair;
  EXPECT_NE(r.first_pair.find("middle"), std::string::npos) << r.first_pair;
}

TEST(Collision, Octree) {
  const HandModel h = HandModel::builtin("parallel_jaw");
  const HandPose pose = jawGrasp(h);
  OccupancyMap map(0.005);
  map.setBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.1, -0.15, 0), Eigen::Vector3d(0.1, 0.15, 0.2)), Occupancy::Free);
  map.setBox(Eigen::AlignedBox3d(kLo, kHi), Occupancy::Occupied);
  {
    CollisionWorld w;
    w.addOccupancy(map, Eigen::AlignedBox3d());
    const auto r = w.check(h, pose);
    EXPECT_FALSE(r.collision) << r.first_pair;  // the cube's cells at the contacts are excluded
  }
  // Pads 15 mm deep: the finger bodies hit the cube's occupied cells.
  {
    CollisionWorld w;
    w.addOccupancy(map, Eigen::AlignedBox3d());
    const auto r = w.check(h, jawGrasp(h, 0.015));
    EXPECT_TRUE(r.collision);
    EXPECT_NE(r.first_pair.find("occupied cell"), std::string::npos) << r.first_pair;
  }
  // One occupied voxel inside the hand body's volume (the body's long side is along the jaw
  // axis, world x here).
  map.setCell(Eigen::Vector3d(0.05, 0.0, 0.09), Occupancy::Occupied);
  {
    CollisionWorld w;
    w.addOccupancy(map, Eigen::AlignedBox3d());
    const auto r = w.check(h, pose);
    EXPECT_TRUE(r.collision);
    EXPECT_EQ(r.first_pair.rfind("hand vs occupied cell", 0), 0u) << r.first_pair;
  }
}

TEST(Collision, UnknownSpaceOnlyInExplicitMode) {
  const HandModel h = HandModel::builtin("parallel_jaw");
  const HandPose pose = jawGrasp(h);
  // Known: the cube (occupied) and free space up to z = 7 cm. The hand body (z >= 6.5 cm) is
  // partly in unknown space.
  OccupancyMap map(0.005);
  map.setBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.15, -0.15, 0), Eigen::Vector3d(0.15, 0.15, 0.07)), Occupancy::Free);
  map.setBox(Eigen::AlignedBox3d(kLo, kHi), Occupancy::Occupied);
  CollisionWorld as_free;  // FCL's convention: unknown = free
  as_free.addOccupancy(map, Eigen::AlignedBox3d());
  EXPECT_FALSE(as_free.check(h, pose).collision);
  CollisionWorld elsewhere;  // explicit box away from the hand
  elsewhere.addOccupancy(map, Eigen::AlignedBox3d(Eigen::Vector3d(0.5, 0.5, 0), Eigen::Vector3d(0.6, 0.6, 0.1)));
  EXPECT_FALSE(elsewhere.check(h, pose).collision);
  CollisionWorld explicit_mode;
  explicit_mode.addOccupancy(map, Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, 0), Eigen::Vector3d(0.2, 0.2, 0.3)));
  const auto r = explicit_mode.check(h, pose);
  EXPECT_TRUE(r.collision);
  EXPECT_EQ(r.first_pair.rfind("hand vs unknown cell", 0), 0u) << r.first_pair;
  // Explicit box ending below the hand body: free again.
  CollisionWorld low_box;
  low_box.addOccupancy(map, Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, 0), Eigen::Vector3d(0.2, 0.2, 0.064)));
  const auto low = low_box.check(h, pose);
  EXPECT_FALSE(low.collision) << low.first_pair;
}

TEST(Collision, ConcurrentChecksAgree) {
  const HandModel h = HandModel::builtin("parallel_jaw");
  CollisionWorld world;
  world.setObject(boxMesh(kLo, kHi));
  world.addSupportPlane(raygrasp::Plane{Eigen::Vector3d::UnitZ(), 0.0});
  OccupancyMap map(0.01);
  map.setBox(Eigen::AlignedBox3d(Eigen::Vector3d(-0.15, -0.15, 0), Eigen::Vector3d(0.15, 0.15, 0.2)), Occupancy::Free);
  world.addOccupancy(map, Eigen::AlignedBox3d(Eigen::Vector3d(-0.2, -0.2, 0), Eigen::Vector3d(0.2, 0.2, 0.3)));
  const HandPose free_pose = jawGrasp(h, 0.0);
  HandPose low = free_pose;
  low.X_WH.translation().z() -= 0.05;
  const bool expect_free = world.check(h, free_pose).collision;
  const bool expect_low = world.check(h, low).collision;
  EXPECT_FALSE(expect_free);
  EXPECT_TRUE(expect_low);  // 5 cm lower: the pads go through the table
  std::vector<std::thread> threads;
  std::vector<int> mismatches(4, 0);
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < 50; ++i) {
        mismatches[t] += world.check(h, free_pose).collision != expect_free;
        mismatches[t] += world.check(h, low).collision != expect_low;
      }
    });
  for (auto& th : threads) th.join();
  for (int m : mismatches) EXPECT_EQ(m, 0);
}

TEST(Collision, PosedHandMeshIsClosedAndOutward) {
  // Every primitive is a closed, outward-wound shell: the mesh's signed volume is the sum of the
  // primitives' volumes (up to tessellation, which only loses volume).
  for (const char* name : {"dlr4", "three_finger", "parallel_jaw"}) {
    const HandModel h = HandModel::builtin(name);
    HandPose pose;
    pose.X_WH = Eigen::Translation3d(0.3, -0.2, 0.5) * Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized());
    const TriangleMesh mesh = raygrasp::posedHandMesh(h, pose);
    double analytic = 0.0;
    for (const auto& s : raygrasp::posedHandShapes(h, pose)) {
      if (s.type == raygrasp::HandShape::Type::Box) analytic += s.size.prod();
      if (s.type == raygrasp::HandShape::Type::Cylinder) analytic += kPi * s.size.x() * s.size.x() * s.size.y();
      if (s.type == raygrasp::HandShape::Type::Sphere) analytic += 4.0 / 3.0 * kPi * std::pow(s.size.x(), 3);
    }
    const double v = signedVolume(mesh);
    EXPECT_GT(v, 0.93 * analytic) << name;
    EXPECT_LE(v, analytic * (1 + 1e-9)) << name;
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) ASSERT_LT(t[k], static_cast<int>(mesh.vertices.size()));
  }
}

TEST(Collision, PoseSearchReportsCollisions) {
  // With a world given, poseFromContacts reports the collision state of what it returns (and
  // keeps searching past colliding seeds). From above the jaw grasp on the cube is free.
  const HandModel h = HandModel::builtin("parallel_jaw");
  CollisionWorld world;
  world.setObject(boxMesh(kLo, kHi));
  world.addSupportPlane(raygrasp::Plane{Eigen::Vector3d::UnitZ(), 0.0});
  std::vector<FingertipTarget> t(2);
  t[0].p_W = Eigen::Vector3d(0.02, 0, 0.02);
  t[0].n_W = Eigen::Vector3d(1, 0, 0);
  t[1].p_W = Eigen::Vector3d(-0.02, 0, 0.02);
  t[1].n_W = Eigen::Vector3d(-1, 0, 0);
  raygrasp::HandPoseOptions opt;
  opt.collision_world = &world;
  for (const Eigen::Vector3d& hint : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1)}) {
    opt.approach_hint_W = hint;
    const HandPose p = raygrasp::poseFromContacts(h, t, opt);
    ASSERT_TRUE(p.reachable) << p.reason;
    const auto r = world.check(h, p);
    EXPECT_EQ(p.collision, r.collision);
    EXPECT_EQ(p.collision_pair, r.first_pair);
  }
  opt.approach_hint_W = Eigen::Vector3d(0, 0, -1);
  EXPECT_FALSE(raygrasp::poseFromContacts(h, t, opt).collision);
}

TEST(Collision, ObjectTreeAgreesWithFclBvh) {
  // The object check (own AABB tree, FCL's primitive-triangle test at the leaves) against an
  // independent reference: fcl::collide of every non-pad primitive with an FCL OBBRSS BVHModel.
  // Random dlr4 poses (palm around the object, random joints) on a faceted sphere and on a cube
  // of 12 large triangles; both answers must agree on every pose, with both outcomes present.
  const HandModel h = HandModel::builtin("dlr4");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  for (const TriangleMesh& mesh : {raygrasp::makeIcosphereMesh(0.04, 3), boxMesh(kLo, kHi)}) {
    CollisionWorld world;
    world.setObject(mesh);
    auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
    bvh->beginModel();
    for (const auto& t : mesh.triangles)
      bvh->addTriangle(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
    bvh->endModel();
    int hits = 0, free = 0;
    for (int trial = 0; trial < 150; ++trial) {
      HandPose pose;
      pose.X_WH.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
      pose.X_WH.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.12;
      for (int f = 0; f < h.numFingers(); ++f) {
        const Eigen::VectorXd lo = h.jointLower(f), hi = h.jointUpper(f);
        Eigen::VectorXd q(lo.size());
        for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = lo[i] + u01(rng) * (hi[i] - lo[i]);
        pose.joint_angles.push_back(q);
      }
      bool reference = false;
      for (const raygrasp::HandShape& s : raygrasp::posedHandShapes(h, pose)) {
        if (s.pad) continue;
        std::shared_ptr<fcl::CollisionGeometryd> g;
        if (s.type == raygrasp::HandShape::Type::Box)
          g = std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
        if (s.type == raygrasp::HandShape::Type::Cylinder) g = std::make_shared<fcl::Cylinderd>(s.size.x(), s.size.y());
        if (s.type == raygrasp::HandShape::Type::Sphere) g = std::make_shared<fcl::Sphered>(s.size.x());
        fcl::CollisionRequestd req;
        fcl::CollisionResultd res;
        if (fcl::collide(g.get(), fcl::Transform3d(s.X_WS), bvh.get(), fcl::Transform3d::Identity(), req, res) > 0) {
          reference = true;
          break;
        }
      }
      const auto r = world.check(h, pose);
      const bool object_hit = r.collision && r.first_pair.find("vs object") != std::string::npos;
      // The object is checked first, so a finger-finger report means the object was free.
      EXPECT_EQ(object_hit, reference) << "trial " << trial << ": " << r.first_pair;
      (reference ? hits : free)++;
    }
    EXPECT_GT(hits, 15);
    EXPECT_GT(free, 15);
  }
}

// The Franka Hand's body is a mesh (the upstream STL), convex to the rounding of its facets, so
// it is checked as a convex solid: random 8-25 mm boxes around it collide exactly when they meet
// the solid. The reference is independent of FCL: points sampled densely on the STL's triangles
// (at most `spacing` apart) inside the box mean the surface crosses it (a hit); with no sample
// within `spacing` of the box, the box is wholly inside the body (a hit) or wholly outside (free),
// told by its centre against the STL's facet planes (inside: more than 1 mm behind every one).
// Boxes in between are skipped. The fingers sit open and away from every box (their links are
// pads: they may touch the object).
TEST(Collision, FrankaMeshBodyAgainstBoxes) {
  const HandModel h = HandModel::builtin("franka_hand");
  HandPose pose;
  pose.reachable = true;
  pose.joint_angles = {Eigen::VectorXd::Constant(1, 0.04), Eigen::VectorXd::Constant(1, 0.04)};
  const raygrasp::HandShape* body = nullptr;
  const auto shapes = raygrasp::posedHandShapes(h, pose);
  for (const auto& s : shapes)
    if (s.type == raygrasp::HandShape::Type::Mesh) body = &s;
  ASSERT_NE(body, nullptr);
  EXPECT_EQ(body->link, "panda_hand");
  std::vector<Eigen::Vector3d> samples;
  double spacing = 0.0;
  constexpr int kN = 80;
  for (const auto& t : body->mesh->triangles) {
    const Eigen::Vector3d a = body->mesh->vertices[t[0]], b = body->mesh->vertices[t[1]],
                          c = body->mesh->vertices[t[2]];
    spacing = std::max(spacing, std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()}) / kN);
    for (int i = 0; i <= kN; ++i)
      for (int j = 0; i + j <= kN; ++j) samples.push_back(a + (b - a) * (double(i) / kN) + (c - a) * (double(j) / kN));
  }
  ASSERT_LT(spacing, 3e-3);
  std::mt19937_64 rng(18);
  std::uniform_real_distribution<double> ux(-0.05, 0.05), uy(-0.12, 0.12), uz(-0.04, 0.057), us(0.008, 0.025);
  // Height of a point over the body's facet planes (the largest; negative inside the body).
  auto over_facets = [&](const Eigen::Vector3d& p) {
    double worst = -1e9;
    for (const auto& t : body->mesh->triangles) {
      const Eigen::Vector3d a = body->mesh->vertices[t[0]], b = body->mesh->vertices[t[1]],
                            c = body->mesh->vertices[t[2]];
      worst = std::max(worst, (b - a).cross(c - a).normalized().dot(p - a));
    }
    return worst;
  };
  int hits = 0, frees = 0, contained = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::Vector3d c(ux(rng), uy(rng), uz(rng));
    const Eigen::Vector3d half = 0.5 * Eigen::Vector3d(us(rng), us(rng), us(rng));
    const Eigen::AlignedBox3d box(c - half, c + half);
    bool crosses = false;
    double nearest = 1e9;
    for (const auto& p : samples) {
      if (box.contains(p)) crosses = true;
      nearest = std::min(nearest, box.exteriorDistance(p));
    }
    if (!crosses && nearest <= spacing) continue;  // grazing: undecided by the samples
    const double centre_over = over_facets(c);
    if (!crosses && std::abs(centre_over) <= 1e-3) continue;  // undecided by the facet planes
    const bool within = !crosses && centre_over < 0.0;
    const bool meets = crosses || within;
    CollisionWorld world;
    world.setObject(boxMesh(box.min(), box.max()));
    const raygrasp::CollisionResult r = world.check(h, pose);
    EXPECT_EQ(r.collision, meets) << "box " << box.min().transpose() << " .. " << box.max().transpose();
    if (r.collision) {
      EXPECT_EQ(r.first_pair, "panda_hand vs object");
    }
    (meets ? hits : frees)++;
    contained += within ? 1 : 0;
  }
  EXPECT_GT(hits, 40);
  EXPECT_GT(frees, 40);
  EXPECT_GT(contained, 10);
}

namespace {

// The Franka Hand with its body replaced by a non-convex mesh: a 45 mm ball whose top cap is
// pressed in into a crater (the cap mirrored about z = 15 mm), written as OBJ beside a copy of
// the built-in URDF and YAML. It is closed and outward, and its hull is far larger than it, so
// it is checked triangle against triangle.
HandModel frankaWithDentedBody(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  TriangleMesh body = raygrasp::makeIcosphereMesh(0.045, 3);
  for (auto& v : body.vertices)
    if (v.z() > 0.015) v.z() = 0.03 - v.z();
  std::ofstream obj(dir / "dented.obj");
  for (const auto& v : body.vertices) obj << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : body.triangles) obj << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
  obj.close();
  const fs::path data = fs::path(RAYGRASP_SOURCE_DIR) / "hand" / "data";
  auto slurp = [](const fs::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  std::string urdf = slurp(data / "franka_hand.urdf");
  const std::string stl = "package://franka_description/meshes/collision/hand.stl";
  const auto at = urdf.find(stl);
  if (at == std::string::npos) throw std::runtime_error("franka_hand.urdf no longer names " + stl);
  urdf.replace(at, stl.size(), (dir / "dented.obj").string());
  std::ofstream(dir / "franka_hand.urdf") << urdf;
  std::ofstream(dir / "franka_hand.yaml") << slurp(data / "franka_hand.yaml");
  return HandModel::fromFile((dir / "franka_hand.yaml").string());
}

}  // namespace

// The Franka body (convex to 0.74 mm of facet rounding; its hull adds 0.01 % to its volume) is
// checked as a convex solid; the dented ball (its hull adds a third) as triangles.
TEST(Collision, ConvexMeshLinksAreCheckedAsConvexSolids) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("raygrasp_collision_test_convex_" + std::to_string(::getpid()));
  const HandModel dented = frankaWithDentedBody(dir);
  std::filesystem::remove_all(dir);
  HandPose pose;
  pose.reachable = true;
  pose.joint_angles = {Eigen::VectorXd::Constant(1, 0.04), Eigen::VectorXd::Constant(1, 0.04)};
  for (const auto& [hand, convex] : {std::pair<HandModel, bool>{HandModel::builtin("franka_hand"), true},
                                     std::pair<HandModel, bool>{dented, false}}) {
    int meshes = 0;
    for (const auto& s : raygrasp::posedHandShapes(hand, pose))
      if (s.type == raygrasp::HandShape::Type::Mesh) {
        ++meshes;
        EXPECT_EQ(raygrasp::meshIsConvexPolytope(s), convex) << s.link;
      }
    EXPECT_EQ(meshes, 1);
  }
}

// A non-convex mesh link checked many times against one object: the first checks build a BVH of
// the object triangles near the link, later ones use the whole object's BVH (CollisionWorld's
// switch once the per-check BVHs have taken twice the object's triangles). The answers must be
// the same as a fresh world's, whose first check of each pose builds only the per-check BVH.
TEST(Collision, MeshLinkAnswersDoNotDependOnHowOftenTheObjectWasChecked) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("raygrasp_collision_test_" + std::to_string(::getpid()));
  const HandModel h = frankaWithDentedBody(dir);
  std::filesystem::remove_all(dir);
  const TriangleMesh ball = raygrasp::makeIcosphereMesh(0.03, 3);
  CollisionWorld shared;
  shared.setObject(ball);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int hits = 0, frees = 0;
  for (int trial = 0; trial < 300; ++trial) {
    HandPose pose;
    pose.reachable = true;
    pose.joint_angles = {Eigen::VectorXd::Constant(1, 0.04), Eigen::VectorXd::Constant(1, 0.04)};
    pose.X_WH.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    pose.X_WH.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.08;
    CollisionWorld fresh;
    fresh.setObject(ball);
    const raygrasp::CollisionResult a = shared.check(h, pose), b = fresh.check(h, pose);
    ASSERT_EQ(a.collision, b.collision) << "trial " << trial << ": " << a.first_pair << " / " << b.first_pair;
    EXPECT_EQ(a.first_pair, b.first_pair) << "trial " << trial;
    (a.collision && a.first_pair == "panda_hand vs object" ? hits : frees)++;
  }
  EXPECT_GT(hits, 30);
  EXPECT_GT(frees, 30);
}

// The Franka Hand grasping a 5 cm cube from above: free; lowered until its body meets the cube:
// the body's mesh is what collides.
TEST(Collision, FrankaGraspOnACube) {
  const HandModel h = HandModel::builtin("franka_hand");
  const Eigen::Vector3d lo(-0.025, -0.025, 0.0), hi(0.025, 0.025, 0.05);
  std::vector<FingertipTarget> t(2);
  t[0].p_W = Eigen::Vector3d(0, 0.025, 0.035);
  t[0].n_W = Eigen::Vector3d(0, 1, 0);
  t[1].p_W = Eigen::Vector3d(0, -0.025, 0.035);
  t[1].n_W = Eigen::Vector3d(0, -1, 0);
  raygrasp::HandPoseOptions opt;
  opt.approach_hint_W = Eigen::Vector3d(0, 0, -1);
  const HandPose p = raygrasp::poseFromContacts(h, t, opt);
  ASSERT_TRUE(p.reachable) << p.reason;
  // The mimic holds: both fingers open by half the cube's width.
  EXPECT_NEAR(p.joint_angles[0][0], 0.025, 1e-6);
  EXPECT_NEAR(p.joint_angles[1][0], 0.025, 1e-6);
  CollisionWorld world;
  world.setObject(boxMesh(lo, hi));
  EXPECT_FALSE(world.check(h, p).collision) << world.check(h, p).first_pair;
  HandPose low = p;
  low.X_WH.translation() += 0.04 * (p.X_WH.linear() * h.approachAxis_H());
  const raygrasp::CollisionResult r = world.check(h, low);
  EXPECT_TRUE(r.collision);
  EXPECT_EQ(r.first_pair, "panda_hand vs object");
}

// The palm-seeding samples: one per cube of the spacing, the spacing the bounding-box diagonal /
// 50 on a graspable object; on a surface of square metres (a mesh read in the wrong units) the
// spacing widens so that the count stays bounded instead of growing with the area.
TEST(Collision, ObjectSamplesStayBoundedOnHugeSurfaces) {
  CollisionWorld small;
  const double half = 0.03;  // a 6 cm cube: diagonal 6 sqrt(3) cm, spacing 2.08 mm
  small.setObject(raygrasp::makeBoxMesh(Eigen::Vector3d::Constant(half)));
  EXPECT_NEAR(small.objectSampleSpacing_m(), 2 * half * std::sqrt(3.0) / 50.0, 1e-12);
  // A face of side 6 cm holds (60 / 2.08)^2 ~ 830 cubes of the spacing; six faces ~5,000.
  EXPECT_GT(small.objectSamples_W().size(), 2000u);
  EXPECT_LT(small.objectSamples_W().size(), 8000u);

  CollisionWorld huge;
  const double big = 30.0;  // a 60 m cube: 21,600 m^2 of surface
  huge.setObject(raygrasp::makeBoxMesh(Eigen::Vector3d::Constant(big)));
  const double area = 6 * (2 * big) * (2 * big);
  EXPECT_NEAR(huge.objectSampleSpacing_m(), std::sqrt(area / 200000.0), 1e-9);
  // At most one sample per cube of the spacing: ~200,000 on the surface (edges and corners
  // share cubes, a face's grid can straddle one extra row).
  EXPECT_LT(huge.objectSamples_W().size(), 260000u);
  EXPECT_GT(huge.objectSamples_W().size(), 100000u);
}

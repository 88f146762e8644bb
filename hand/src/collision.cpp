// Collision of the posed hand (FCL primitives; URDF mesh geometry as an FCL convex polytope when
// it is one, else an FCL BVH model)
// against the object mesh (an AABB tree whose leaves use FCL's primitive-triangle test), support planes
// (FCL halfspaces), other fingers, and occupancy (OctoMap cells tested with FCL boxes).
#include "raygrasp/hand/collision.hpp"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/detail/gjk_solver_libccd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <unordered_set>
#include <sstream>
#include <utility>

#include "hand_impl.hpp"
#include "raygrasp/geometry/convex_hull.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/mesh.hpp"
#include "raygrasp/geometry/occupancy.hpp"
#include "raygrasp/hand/kinematics.hpp"

namespace raygrasp {

namespace {
using Geometry = fcl::CollisionGeometryd;

struct OccupancyLayer {
  std::shared_ptr<const OccupancyMap> map;   ///< a copy: the world outlives the caller's map
  std::vector<Eigen::AlignedBox3d> unknown;  ///< unknown regions inside the explicit box, clipped
  Eigen::AlignedBox3d unknown_bounds;
  double res = 0.0;
};

using MeshBvh = fcl::BVHModel<fcl::OBBRSSd>;

// A hand mesh's collision geometry (HandShape::collision_geometry): its BVH, and its convex hull
// as an FCL convex polytope when the mesh is convex. A convex link is checked as a convex solid,
// like the boxes and cylinders: GJK against each nearby object triangle and occupancy cell, with
// no BVH built per check, and an object triangle wholly inside the link collides. A non-convex
// link is checked triangle against triangle (FCL's BVH test), which sees only crossing surfaces.
struct MeshCollision {
  MeshBvh bvh;
  std::shared_ptr<const fcl::Convexd> convex;  ///< null unless the mesh is a closed convex polytope
};

const MeshCollision& meshCollision(const HandShape& s) {
  RAYGRASP_CHECK(s.collision_geometry != nullptr, "mesh shape without its collision geometry");
  return *static_cast<const MeshCollision*>(s.collision_geometry.get());
}

// The mesh as a convex polytope, or null: its convex hull (Qhull), when the mesh is a closed,
// outward solid (its vertices welded where their coordinates are equal: an STL file repeats each
// vertex per triangle) whose hull adds at most 0.5 % to its volume. Such a link is convex up to
// the rounding of its file's facets, and its hull only adds to what collides (never a missed
// collision).
std::shared_ptr<const fcl::Convexd> convexPolytope(const TriangleMesh& input) {
  TriangleMesh mesh;
  std::map<std::array<double, 3>, int> welded;
  std::vector<int> to(input.vertices.size());
  for (std::size_t i = 0; i < input.vertices.size(); ++i) {
    const Eigen::Vector3d& v = input.vertices[i];
    const auto [it, added] =
        welded.emplace(std::array<double, 3>{v.x(), v.y(), v.z()}, static_cast<int>(mesh.vertices.size()));
    if (added) mesh.vertices.push_back(v);
    to[i] = it->second;
  }
  for (const auto& t : input.triangles) mesh.triangles.emplace_back(to[t[0]], to[t[1]], to[t[2]]);
  const MeshProperties props = computeMassProperties(mesh);
  if (!props.closed || !(props.volume_m3 > 0.0) || mesh.vertices.size() < 4) return nullptr;
  TriangleMesh hull;
  try {
    hull = convexHullMesh(mesh.vertices);
  } catch (const InputError&) {
    return nullptr;  // flat
  }
  if (computeMassProperties(hull).volume_m3 > 1.005 * props.volume_m3) return nullptr;
  auto vertices = std::make_shared<std::vector<Eigen::Vector3d>>(hull.vertices);
  auto faces = std::make_shared<std::vector<int>>();
  faces->reserve(4 * hull.triangles.size());
  for (const auto& t : hull.triangles) faces->insert(faces->end(), {3, t[0], t[1], t[2]});
  auto convex = std::make_shared<fcl::Convexd>(vertices, static_cast<int>(hull.triangles.size()), faces);
  convex->computeLocalAABB();
  return convex;
}

struct PosedPrimitive {
  const HandShape* shape = nullptr;
  std::shared_ptr<const Geometry> geom;
  fcl::Transform3d tf;
  Eigen::AlignedBox3d aabb;
};

std::shared_ptr<const Geometry> makeGeometry(const HandShape& s) {
  std::shared_ptr<Geometry> g;
  switch (s.type) {
    case HandShape::Type::Box:
      g = std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
      break;
    case HandShape::Type::Cylinder:
      g = std::make_shared<fcl::Cylinderd>(s.size.x(), s.size.y());
      break;
    case HandShape::Type::Sphere:
      g = std::make_shared<fcl::Sphered>(s.size.x());
      break;
    case HandShape::Type::Mesh: {
      // The model's convex polytope or BVH, shared read-only by every check (built at load).
      const MeshCollision& m = meshCollision(s);
      if (m.convex) return m.convex;
      return std::shared_ptr<const Geometry>(s.collision_geometry, &m.bvh);
    }
  }
  g->computeLocalAABB();
  return g;
}

// A mesh shape's bounding box in its own frame S.
Eigen::AlignedBox3d meshLocalBox(const HandShape& s) {
  const MeshBvh& bvh = meshCollision(s).bvh;
  return Eigen::AlignedBox3d(bvh.aabb_local.min_, bvh.aabb_local.max_);
}

Eigen::AlignedBox3d worldAabb(const HandShape& s) {
  if (s.type == HandShape::Type::Mesh) {
    const Eigen::AlignedBox3d local = meshLocalBox(s);
    const Eigen::Vector3d e = s.X_WS.linear().cwiseAbs() * (0.5 * local.sizes());
    const Eigen::Vector3d c = s.X_WS * local.center();
    return Eigen::AlignedBox3d(c - e, c + e);
  }
  Eigen::Vector3d h;
  switch (s.type) {
    case HandShape::Type::Box:
      h = 0.5 * s.size;
      break;
    case HandShape::Type::Cylinder:
      h = Eigen::Vector3d(s.size.x(), s.size.x(), 0.5 * s.size.y());
      break;
    default:
      h = Eigen::Vector3d::Constant(s.size.x());
      break;
  }
  const Eigen::Vector3d e = s.X_WS.linear().cwiseAbs() * h;
  const Eigen::Vector3d c = s.X_WS.translation();
  return Eigen::AlignedBox3d(c - e, c + e);
}

bool collide(const Geometry* a, const fcl::Transform3d& ta, const Geometry* b, const fcl::Transform3d& tb) {
  fcl::CollisionRequestd req;  // boolean query: one contact, no contact data
  fcl::CollisionResultd res;
  return fcl::collide(a, ta, b, tb, req, res) > 0;
}

std::string where(const Eigen::Vector3d& c) {
  std::ostringstream os;
  os.precision(4);
  os << "(" << c.x() << ", " << c.y() << ", " << c.z() << ")";
  return os.str();
}

// Distance from point p to a box (0 inside).
double boxDistance(const Eigen::AlignedBox3d& b, const Eigen::Vector3d& p) {
  return (p - p.cwiseMax(b.min()).cwiseMin(b.max())).norm();
}
double boxFarthest(const Eigen::AlignedBox3d& b, const Eigen::Vector3d& p) {
  Eigen::Vector3d d;
  for (int a = 0; a < 3; ++a) d[a] = std::max(std::abs(p[a] - b.min()[a]), std::abs(p[a] - b.max()[a]));
  return d.norm();
}

struct Zone {
  Eigen::Vector3d c;
  double r;
};

// Does `cell` (occupied or unknown-as-occupied) collide with the primitive, ignoring the parts
// inside the contact zones? Cells overlapping a zone are split down to voxel size; voxels that
// touch a zone are ignored.
bool cellHits(const Eigen::AlignedBox3d& cell, const PosedPrimitive& prim, const std::vector<Zone>& zones, double res) {
  if (!cell.intersects(prim.aabb)) return false;
  bool touches = false;
  for (const Zone& z : zones) {
    if (boxDistance(cell, z.c) >= z.r) continue;
    if (boxFarthest(cell, z.c) <= z.r) return false;  // entirely inside a contact zone
    touches = true;
  }
  if (touches) {
    if (cell.sizes().maxCoeff() <= 1.01 * res) return false;
    const Eigen::Vector3d mid = cell.center();
    for (int c = 0; c < 8; ++c) {
      Eigen::Vector3d lo, hi;
      for (int a = 0; a < 3; ++a) {
        const bool upper = (c >> a) & 1;
        // Split at a voxel boundary so the pieces stay voxel-aligned.
        double m = std::round(mid[a] / res) * res;
        if (m <= cell.min()[a] || m >= cell.max()[a]) m = mid[a];
        lo[a] = upper ? m : cell.min()[a];
        hi[a] = upper ? cell.max()[a] : m;
      }
      if ((hi - lo).minCoeff() <= 0.0) continue;
      if (cellHits(Eigen::AlignedBox3d(lo, hi), prim, zones, res)) return true;
    }
    return false;
  }
  const Eigen::Vector3d sz = cell.sizes();
  fcl::Boxd box(sz.x(), sz.y(), sz.z());
  fcl::Transform3d tf = fcl::Transform3d::Identity();
  tf.translation() = cell.center();
  return collide(prim.geom.get(), prim.tf, &box, tf);
}

// The object's triangles in a binary AABB tree (median split on the longest centroid axis, up
// to 4 triangles per leaf): built in a few milliseconds where FCL's OBBRSS fit takes ~100 ms on
// a 16k-triangle mesh. The leaf test is FCL's own primitive-triangle test (the libccd GJK solver
// that fcl::collide uses for meshes by default), so the answer is FCL's.
struct TriangleTree {
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  ///< children; leaf when left < 0
    int begin = 0, end = 0;     ///< triangle range in `tri` (leaves)
  };
  std::vector<Node> nodes;
  std::vector<std::array<Eigen::Vector3d, 3>> tri;  ///< triangles in leaf order
  std::vector<Eigen::AlignedBox3d> tri_box;

  /// The whole object as one FCL BVH, built on first use and read-only after, shared by every
  /// check of every thread (meshHitsTree).
  const MeshBvh& bvh() const {
    std::call_once(bvh_once_, [this] {
      auto m = std::make_unique<MeshBvh>();
      m->beginModel(static_cast<int>(tri.size()), static_cast<int>(3 * tri.size()));
      for (const auto& t : tri) m->addTriangle(t[0], t[1], t[2]);
      m->endModel();
      m->computeLocalAABB();
      bvh_ = std::move(m);
    });
    return *bvh_;
  }
  mutable std::once_flag bvh_once_;
  mutable std::unique_ptr<MeshBvh> bvh_;
  /// Object triangles put into per-check BVHs so far (meshHitsTree's switch to bvh()).
  mutable std::atomic<std::size_t> subset_triangles_{0};

  void build(const TriangleMesh& mesh) {
    const int n = static_cast<int>(mesh.triangles.size());
    // Centroids and indices side by side, partitioned in place: each level's scans and
    // nth_element then stream through memory instead of gathering three vertices per triangle
    // through indices (setObject on the banana: 4.4 -> 3.5 ms; subdivided to 1M triangles:
    // ~1.9 -> ~0.85 s). The boxes are filled bottom-up afterwards (a node's box is the union of
    // its children's), so the tree is the one a top-down scan gives.
    struct Item {
      Eigen::Vector3d c;
      int index;
    };
    std::vector<Item> items(n);
    for (int i = 0; i < n; ++i) {
      const auto& t = mesh.triangles[i];
      items[i] = {(mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3.0, i};
    }
    nodes.clear();
    nodes.reserve(2 * (n / 2 + 1));
    struct Job {
      int node, begin, end;
    };
    std::vector<Job> stack;
    nodes.emplace_back();
    stack.push_back({0, 0, n});
    while (!stack.empty()) {
      const Job j = stack.back();
      stack.pop_back();
      if (j.end - j.begin <= 4) {
        nodes[j.node].begin = j.begin;
        nodes[j.node].end = j.end;
        continue;
      }
      Eigen::AlignedBox3d cbox;
      for (int i = j.begin; i < j.end; ++i) cbox.extend(items[i].c);
      int axis = 0;
      cbox.sizes().maxCoeff(&axis);
      const int mid = (j.begin + j.end) / 2;
      std::nth_element(items.begin() + j.begin, items.begin() + mid, items.begin() + j.end,
                       [axis](const Item& a, const Item& b) { return a.c[axis] < b.c[axis]; });
      const int l = static_cast<int>(nodes.size());
      nodes.emplace_back();
      nodes.emplace_back();
      nodes[j.node].left = l;
      nodes[j.node].right = l + 1;
      stack.push_back({l + 1, mid, j.end});
      stack.push_back({l, j.begin, mid});
    }
    tri.resize(n);
    tri_box.resize(n);
    for (int i = 0; i < n; ++i) {
      const auto& t = mesh.triangles[items[i].index];
      tri[i] = {mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]};
      tri_box[i] = Eigen::AlignedBox3d(tri[i][0]);
      tri_box[i].extend(tri[i][1]);
      tri_box[i].extend(tri[i][2]);
    }
    // Children are created after their parent, so a reverse sweep sees them first.
    for (int k = static_cast<int>(nodes.size()) - 1; k >= 0; --k) {
      Node& node = nodes[k];
      node.box.setEmpty();
      if (node.left < 0) {
        for (int i = node.begin; i < node.end; ++i) node.box.extend(tri_box[i]);
      } else {
        node.box.extend(nodes[node.left].box);
        node.box.extend(nodes[node.right].box);
      }
    }
  }
};

// An oriented box bounding a primitive, for culling: centre c, axes R (columns), half extents h.
struct Obb {
  Eigen::Vector3d c;
  Eigen::Matrix3d R;
  Eigen::Vector3d h;
  Eigen::Vector3d world_half;  ///< half extents of its world AABB (|R| h)
};

// Separating-axis test on the 3 world and 3 box axes: false only if the two are disjoint (the 9
// edge-edge axes are skipped, so some disjoint pairs pass: culling stays conservative).
bool obbMayOverlap(const Obb& o, const Eigen::AlignedBox3d& b) {
  const Eigen::Vector3d m = b.center(), e = 0.5 * b.sizes();
  const Eigen::Vector3d d = o.c - m;
  if ((d.cwiseAbs() - e - o.world_half).maxCoeff() > 0.0) return false;
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d ax = o.R.col(j);
    if (std::abs(ax.dot(d)) > o.h[j] + e.dot(ax.cwiseAbs())) return false;
  }
  return true;
}

template <class Shape>
bool shapeHitsTree(const Shape& shape, const fcl::Transform3d& tf, const Obb& obb, const TriangleTree& tree) {
  if (tree.nodes.empty()) return false;
  fcl::detail::GJKSolver_libccd<double> solver;
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const TriangleTree::Node& nd = tree.nodes[stack[--top]];
    if (!obbMayOverlap(obb, nd.box)) continue;
    if (nd.left < 0) {
      for (int i = nd.begin; i < nd.end; ++i) {
        if (!obbMayOverlap(obb, tree.tri_box[i])) continue;
        const auto& t = tree.tri[i];
        if (solver.shapeTriangleIntersect(shape, tf, t[0], t[1], t[2])) return true;
      }
      continue;
    }
    RAYGRASP_CHECK(top + 2 <= 128, "triangle tree deeper than 64 levels");
    stack[top++] = nd.right;
    stack[top++] = nd.left;
  }
  return false;
}

// A mesh shape's oriented bounding box in W (its local box, posed).
Obb meshObb(const HandShape& s) {
  const Eigen::AlignedBox3d local = meshLocalBox(s);
  Obb o;
  o.c = s.X_WS * local.center();
  o.R = s.X_WS.linear();
  o.h = 0.5 * local.sizes();
  o.world_half = o.R.cwiseAbs() * o.h;
  return o;
}

// A mesh shape against the object, triangle against triangle (fcl::collide, OBBRSS): the object
// triangles whose boxes meet the mesh's oriented bounding box go into a BVH of their own, until
// the triangles so put in exceed twice the object's; from then on the whole object's BVH, built
// once, serves every check (a big hand mesh near a big model, checked many times). Any triangle
// that meets the mesh has a box that meets its bounding box, so both give the whole object's
// answer. A palm clear of the object, the usual case, builds nothing.
bool meshHitsTree(const HandShape& s, const Geometry* g, const fcl::Transform3d& tf, const TriangleTree& tree) {
  if (tree.nodes.empty()) return false;
  const Obb o = meshObb(s);
  std::vector<int> hits;
  std::vector<int> stack{0};
  while (!stack.empty()) {
    const TriangleTree::Node& nd = tree.nodes[stack.back()];
    stack.pop_back();
    if (!obbMayOverlap(o, nd.box)) continue;
    if (nd.left < 0) {
      for (int i = nd.begin; i < nd.end; ++i)
        if (obbMayOverlap(o, tree.tri_box[i])) hits.push_back(i);
      continue;
    }
    stack.push_back(nd.right);
    stack.push_back(nd.left);
  }
  if (hits.empty()) return false;
  if (tree.subset_triangles_.fetch_add(hits.size()) + hits.size() > 2 * tree.tri.size())
    return collide(g, tf, &tree.bvh(), fcl::Transform3d::Identity());
  MeshBvh part;
  part.beginModel(static_cast<int>(hits.size()), static_cast<int>(3 * hits.size()));
  for (int i : hits) part.addTriangle(tree.tri[i][0], tree.tri[i][1], tree.tri[i][2]);
  part.endModel();
  part.computeLocalAABB();
  return collide(g, tf, &part, fcl::Transform3d::Identity());
}

bool primitiveHitsTree(const HandShape& s, const Geometry* g, const fcl::Transform3d& tf, const TriangleTree& tree) {
  if (s.type == HandShape::Type::Mesh) {
    if (!meshCollision(s).convex) return meshHitsTree(s, g, tf, tree);
    return shapeHitsTree(*meshCollision(s).convex, tf, meshObb(s), tree);
  }
  Obb o;
  o.c = s.X_WS.translation();
  o.R = s.X_WS.linear();
  o.h = Eigen::Vector3d::Constant(s.size.x());
  switch (s.type) {
    case HandShape::Type::Box:
      o.h = 0.5 * s.size;
      break;
    case HandShape::Type::Cylinder:
      o.h = Eigen::Vector3d(s.size.x(), s.size.x(), 0.5 * s.size.y());
      break;
    case HandShape::Type::Sphere:
      o.h = Eigen::Vector3d::Constant(s.size.x());
      break;
    case HandShape::Type::Mesh:
      break;  // meshHitsTree
  }
  o.world_half = o.R.cwiseAbs() * o.h;
  switch (s.type) {
    case HandShape::Type::Box:
      return shapeHitsTree(*static_cast<const fcl::Boxd*>(g), tf, o, tree);
    case HandShape::Type::Cylinder:
      return shapeHitsTree(*static_cast<const fcl::Cylinderd*>(g), tf, o, tree);
    case HandShape::Type::Sphere:
      return shapeHitsTree(*static_cast<const fcl::Sphered*>(g), tf, o, tree);
    case HandShape::Type::Mesh:
      break;  // meshHitsTree
  }
  return false;
}

}  // namespace

std::shared_ptr<const void> meshCollisionGeometry(const TriangleMesh& mesh) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) throw InputError("mesh collision geometry: the mesh is empty");
  auto m = std::make_shared<MeshCollision>();
  m->bvh.beginModel(static_cast<int>(mesh.triangles.size()), static_cast<int>(mesh.vertices.size()));
  std::vector<fcl::Triangle> tris;
  tris.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) tris.emplace_back(t[0], t[1], t[2]);
  m->bvh.addSubModel(mesh.vertices, tris);
  m->bvh.endModel();
  m->bvh.computeLocalAABB();
  m->convex = convexPolytope(mesh);
  return m;
}

bool meshIsConvexPolytope(const HandShape& s) {
  return s.type == HandShape::Type::Mesh && meshCollision(s).convex != nullptr;
}

struct CollisionWorld::Impl {
  std::shared_ptr<const TriangleTree> object;
  std::vector<Eigen::Vector3d> samples;
  double sample_spacing = 0.0;
  std::vector<std::shared_ptr<fcl::Halfspaced>> planes;
  std::vector<OccupancyLayer> layers;
};

CollisionWorld::CollisionWorld() : impl_(std::make_unique<Impl>()) {}
CollisionWorld::~CollisionWorld() = default;
CollisionWorld::CollisionWorld(CollisionWorld&&) noexcept = default;
CollisionWorld& CollisionWorld::operator=(CollisionWorld&&) noexcept = default;

void CollisionWorld::setObject(const TriangleMesh& mesh_W) {
  if (mesh_W.vertices.empty() || mesh_W.triangles.empty())
    throw InputError("CollisionWorld::setObject: the object mesh is empty");
  const int nv = static_cast<int>(mesh_W.vertices.size());
  for (const auto& t : mesh_W.triangles)
    if ((t.array() < 0).any() || (t.array() >= nv).any())
      throw InputError("CollisionWorld::setObject: triangle index out of range [0, " + std::to_string(nv) + ")");
  for (const auto& v : mesh_W.vertices)
    if (!v.allFinite()) throw InputError("CollisionWorld::setObject: non-finite vertex");
  auto tree = std::make_shared<TriangleTree>();
  tree->build(mesh_W);
  impl_->object = tree;

  // Surface samples, at most one per cube of side s (first come first kept: deterministic). A
  // surface of area A holds about A / s^2 of them: s grows past 10 mm on a surface so large that
  // they would outnumber kMaxObjectSamples (they only seed the palm's placement, check() is exact).
  Eigen::AlignedBox3d box;
  for (const auto& v : mesh_W.vertices) box.extend(v);
  double area = 0;
  for (const auto& t : mesh_W.triangles)
    area +=
        0.5 *
        (mesh_W.vertices[t.y()] - mesh_W.vertices[t.x()]).cross(mesh_W.vertices[t.z()] - mesh_W.vertices[t.x()]).norm();
  constexpr double kMaxObjectSamples = 200000;
  const double s =
      std::max(std::clamp(box.diagonal().norm() / 50.0, 1.5e-3, 1e-2), std::sqrt(area / kMaxObjectSamples));
  impl_->sample_spacing = s;
  impl_->samples.clear();
  std::unordered_set<std::uint64_t> taken;
  auto add = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d g = ((p - box.min()) / s).array().floor();
    // Through int64: a point on a triangle can round to just below box.min() (cell -1), and a
    // negative double cast straight to an unsigned type is undefined behaviour.
    auto cell = [](double c) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(c)) & 0x1FFFFF; };
    const std::uint64_t key = cell(g.x()) | (cell(g.y()) << 21) | (cell(g.z()) << 42);
    if (taken.insert(key).second) impl_->samples.push_back(p);
  };
  for (const auto& v : mesh_W.vertices) add(v);
  for (const auto& t : mesh_W.triangles) {
    const Eigen::Vector3d &a = mesh_W.vertices[t.x()], &b = mesh_W.vertices[t.y()], &c = mesh_W.vertices[t.z()];
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    if (!(longest > s)) continue;
    const int m = static_cast<int>(std::min(std::ceil(longest / s), 1000.0));
    for (int i = 0; i <= m; ++i)
      for (int j = 0; i + j <= m; ++j) add(a + (b - a) * (double(i) / m) + (c - a) * (double(j) / m));
  }
}

const std::vector<Eigen::Vector3d>& CollisionWorld::objectSamples_W() const { return impl_->samples; }
double CollisionWorld::objectSampleSpacing_m() const { return impl_->sample_spacing; }

void CollisionWorld::addSupportPlane(const Plane& plane_W) {
  const Eigen::Vector3d& n_W = plane_W.normal;
  if (!n_W.allFinite() || !std::isfinite(plane_W.d) || n_W.norm() < 1e-12)
    throw InputError("CollisionWorld::addSupportPlane: need a finite non-zero normal and a finite offset");
  const double len = n_W.norm();
  auto hs = std::make_shared<fcl::Halfspaced>(n_W / len, plane_W.d / len);  // solid side: n.x <= d
  hs->computeLocalAABB();
  impl_->planes.push_back(hs);
}

void CollisionWorld::addOccupancy(const OccupancyMap& map, const Eigen::AlignedBox3d& unknown_as_occupied) {
  OccupancyLayer layer;
  layer.map = std::make_shared<const OccupancyMap>(map.clone());
  layer.res = map.resolution_m();
  // Precompute the unknown regions inside the box once: check() then tests them like occupied
  // cells (FCL's own OcTree collision would treat them as free).
  if (!unknown_as_occupied.isEmpty()) {
    const Eigen::AlignedBox3d region = layer.map->snapToVoxels(unknown_as_occupied);
    layer.map->visitRegions(region, [&](const Eigen::AlignedBox3d& cube, Occupancy st) {
      if (st == Occupancy::Unknown) {
        layer.unknown.push_back(cube.intersection(region));
        layer.unknown_bounds.extend(layer.unknown.back());
      }
      return false;
    });
  }
  impl_->layers.push_back(std::move(layer));
}

CollisionResult CollisionWorld::check(const HandModel& hand, const HandPose& pose) const {
  CollisionResult result;
  const std::vector<HandShape> shapes = posedHandShapes(hand, pose);
  std::vector<PosedPrimitive> prims(shapes.size());
  std::vector<Eigen::Vector3d> pad_centres;
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    prims[i].shape = &shapes[i];
    prims[i].geom = makeGeometry(shapes[i]);
    prims[i].tf = shapes[i].X_WS;
    prims[i].aabb = worldAabb(shapes[i]);
    if (shapes[i].pad && shapes[i].type == HandShape::Type::Sphere &&
        std::abs(shapes[i].size.x() - hand.padRadius_m()) < 1e-15)
      pad_centres.push_back(shapes[i].X_WS.translation());
  }
  auto hit = [&](const PosedPrimitive& p, const std::string& other) {
    result.collision = true;
    result.first_pair = p.shape->link + " vs " + other;
    return result;
  };

  // 1. Object: every part except the fingertip pads (which touch it at the contacts by design).
  if (impl_->object) {
    for (const auto& p : prims)
      if (!p.shape->pad && primitiveHitsTree(*p.shape, p.geom.get(), p.tf, *impl_->object)) return hit(p, "object");
  }
  // 2. Support planes: every part, pads included.
  for (const auto& plane : impl_->planes) {
    const fcl::Transform3d I = fcl::Transform3d::Identity();
    for (const auto& p : prims)
      if (collide(p.geom.get(), p.tf, plane.get(), I)) return hit(p, "support plane");
  }
  // 3. Fingers against each other.
  for (std::size_t i = 0; i < prims.size(); ++i) {
    const int fi = prims[i].shape->finger;
    if (fi < 0) continue;
    for (std::size_t j = i + 1; j < prims.size(); ++j) {
      const int fj = prims[j].shape->finger;
      if (fj < 0 || fj == fi || !prims[i].aabb.intersects(prims[j].aabb)) continue;
      if (collide(prims[i].geom.get(), prims[i].tf, prims[j].geom.get(), prims[j].tf))
        return hit(prims[i], prims[j].shape->link);
    }
  }
  // 4. Occupancy: occupied cells, and unknown regions inside the explicit box. Cells near the
  //    contacts (within pad radius + one voxel of a pad centre) are the object's own surface.
  for (const auto& layer : impl_->layers) {
    std::vector<Zone> zones;
    for (const auto& c : pad_centres) zones.push_back({c, hand.padRadius_m() + layer.res});
    for (const auto& p : prims) {
      Eigen::Vector3d at;
      if (layer.map->visitRegions(p.aabb, [&](const Eigen::AlignedBox3d& cube, Occupancy st) {
            if (st != Occupancy::Occupied || !cellHits(cube, p, zones, layer.res)) return false;
            at = cube.center();
            return true;
          }))
        return hit(p, "occupied cell at " + where(at));
      if (!layer.unknown_bounds.isEmpty() && layer.unknown_bounds.intersects(p.aabb))
        for (const auto& u : layer.unknown)
          if (cellHits(u, p, zones, layer.res)) return hit(p, "unknown cell at " + where(u.center()));
    }
  }
  return result;
}

CollisionResult CollisionWorld::checkFinger(const HandModel& hand, const HandPose& pose, int finger) const {
  CollisionResult result;
  for (const HandShape& s : posedHandShapes(hand, pose)) {
    if (s.finger != finger) continue;
    const std::shared_ptr<const Geometry> g = makeGeometry(s);  // local AABB computed
    const fcl::Transform3d tf(s.X_WS);
    if (!s.pad && impl_->object && primitiveHitsTree(s, g.get(), tf, *impl_->object)) {
      result.collision = true;
      result.first_pair = s.link + " vs object";
      return result;
    }
    for (const auto& plane : impl_->planes)
      if (collide(g.get(), tf, plane.get(), fcl::Transform3d::Identity())) {
        result.collision = true;
        result.first_pair = s.link + " vs support plane";
        return result;
      }
  }
  return result;
}

}  // namespace raygrasp

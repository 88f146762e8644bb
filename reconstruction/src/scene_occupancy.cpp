// Scene occupancy: the scan's rays through the region, one per cell, ray-cast from the sensor;
// and the planning occupancy of one object (its own cells released to its model).
#include "raygrasp/reconstruction/scene_occupancy.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>
#include <vector>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

void SceneOccupancyOptions::validate() const {
  if (!(resolution_m >= 0.001 && resolution_m <= 1.0))
    throw InputError("occupancy options: resolution_m must be in [0.001, 1] m, found " + std::to_string(resolution_m));
}

void PlanningOccupancyOptions::validate() const {
  if (!(shell_m >= 0.0 && shell_m <= 0.1))
    throw InputError("planning occupancy options: shell_m must be in [0, 0.1] m, found " + std::to_string(shell_m));
}

namespace {

// Segment o + t (p - o), t in [0, 1], against the box (slabs): the entry and exit parameters.
bool clipSegment(const Eigen::Vector3d& o, const Eigen::Vector3d& p, const Eigen::AlignedBox3d& box, double* t0,
                 double* t1) {
  double lo = 0.0, hi = 1.0;
  const Eigen::Vector3d d = p - o;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < box.min()[a] || o[a] > box.max()[a]) return false;
      continue;
    }
    double ta = (box.min()[a] - o[a]) / d[a], tb = (box.max()[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    lo = std::max(lo, ta);
    hi = std::min(hi, tb);
    if (lo > hi) return false;
  }
  *t0 = lo;
  *t1 = hi;
  return true;
}

constexpr double kFar = 1e300;  // no site: farther than any squared distance on a grid

// The squared distance of every sample q in [0, n) to the nearest q' plus f(q') (f = kFar: no
// site there), exact on integer samples: the lower envelope of the parabolas (q - q')^2 + f(q')
// (Felzenszwalb & Huttenlocher, Distance Transforms of Sampled Functions, 2012). v, z: scratch
// of n and n + 1 entries.
void distanceTransform1d(const double* f, int n, double* d, int* v, double* z) {
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] >= kFar) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -std::numeric_limits<double>::infinity();
      z[1] = std::numeric_limits<double>::infinity();
      continue;
    }
    // Where the new parabola meets the envelope's last one; those it hides are dropped (the
    // first one spans from -inf: never).
    const auto meet = [&](int p) { return ((f[q] + double(q) * q) - (f[p] + double(p) * p)) / (2.0 * q - 2.0 * p); };
    double s = meet(v[k]);
    while (s <= z[k]) s = meet(v[--k]);
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  if (k < 0) {
    std::fill(d, d + n, kFar);
    return;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    d[q] = (double(q) - v[k]) * (double(q) - v[k]) + f[v[k]];
  }
}

}  // namespace

OccupancyMap buildSceneOccupancy(const PointCloud& scan, const Eigen::AlignedBox3d& region_W,
                                 const SceneOccupancyOptions& opt) {
  opt.validate();
  OccupancyMap map(opt.resolution_m);
  if (region_W.isEmpty()) return map;
  const Eigen::Vector3d o = scan.sensor_origin;
  const double res = opt.resolution_m, inv = 1.0 / res;
  // The region's voxels (voxel i spans [i res, (i + 1) res), the map's grid) in a dense array:
  // 0 unknown, 1 free (some ray crossed it), 2 occupied (some ray ended in it; wins, as in one
  // OctoMap batch). Every ray is traversed exactly (Amanatides & Woo) from where it enters the
  // region: thinning the rays (one per entry or end cell) left cells that only a dropped ray
  // crossed unknown - on the mug scan, cells above the rim that then blocked every posed hand.
  const Eigen::Vector3i i0 = (region_W.min().array() * inv).floor().cast<int>();
  const Eigen::Vector3i i1 = (region_W.max().array() * inv).floor().cast<int>();
  const Eigen::Vector3i n = i1 - i0 + Eigen::Vector3i::Ones();
  if (!o.allFinite()) throw InputError("scene occupancy: the scan's sensor origin must be finite");
  if (static_cast<double>(n.x()) * n.y() * n.z() > 1e15)
    throw InputError("scene occupancy: region too large for the resolution (more than 1e15 cells)");
  // Dense for a table-top region (~1e5 cells); a hash map when the objects span a whole room.
  const std::size_t cells = static_cast<std::size_t>(n.x()) * n.y() * n.z();
  const bool dense = cells <= 20000000;
  const std::size_t sx = 1, sy = static_cast<std::size_t>(n.x()), sz = sy * n.y();  // index strides
  const std::size_t strides[3] = {sx, sy, sz};
  auto cellOf = [&](const Eigen::Vector3d& q) -> Eigen::Vector3i {
    return Eigen::Vector3i((q.array() * inv).floor().cast<int>()).cwiseMax(i0).cwiseMin(i1);
  };
  // One ray: mark(cell index, 1) for the cells crossed before the end cell; the end cell is
  // marked 2 (occupied) when the point is in the region, else 1 too (the ray goes on beyond it).
  const auto traverse = [&](const Eigen::Vector3f& p, const auto& mark) {
    if (!p.allFinite()) return;
    const Eigen::Vector3d q = p.cast<double>();
    double t0, t1;
    if (!clipSegment(o, q, region_W, &t0, &t1)) return;
    const bool ends_inside = t1 >= 1.0;  // the point itself is in the region
    const Eigen::Vector3d a = o + t0 * (q - o), b = ends_inside ? q : Eigen::Vector3d(o + t1 * (q - o));
    const Eigen::Vector3i end = cellOf(b) - i0;
    Eigen::Vector3i c = cellOf(a) - i0;  // grid coordinates from here on
    const Eigen::Vector3d d = b - a;
    Eigen::Vector3i step;
    Eigen::Vector3d t_max, t_delta;
    for (int k = 0; k < 3; ++k) {
      step[k] = d[k] > 0 ? 1 : (d[k] < 0 ? -1 : 0);
      if (step[k] == 0) {
        t_max[k] = t_delta[k] = std::numeric_limits<double>::infinity();
        continue;
      }
      const double boundary = (c[k] + i0[k] + (step[k] > 0 ? 1 : 0)) * res;
      t_max[k] = (boundary - a[k]) / d[k];
      t_delta[k] = res / std::abs(d[k]);
    }
    std::size_t i = c.z() * sz + c.y() * sy + c.x();
    const std::size_t i_end = end.z() * sz + end.y() * sy + end.x();
    for (int guard = 0; guard < n.sum() + 3; ++guard) {
      if (i == i_end) break;
      mark(i, 1);
      int k = 0;
      if (t_max[1] < t_max[k]) k = 1;
      if (t_max[2] < t_max[k]) k = 2;
      if (t_max[k] > 1.0) break;
      c[k] += step[k];
      t_max[k] += t_delta[k];
      if (c[k] < 0 || c[k] >= n[k]) break;
      i = step[k] > 0 ? i + strides[k] : i - strides[k];
    }
    mark(i_end, ends_inside ? 2 : 1);
  };
  if (dense) {
    // The rays in parallel: a cell's final state is the largest mark any ray gives it, whatever
    // the order (a 1 only replaces a 0, a 2 anything), so any thread count gives the same grid.
    std::vector<std::atomic<std::uint8_t>> marks(cells);  // value-initialised: 0
    const auto mark = [&](std::size_t i, std::uint8_t v) {
      std::atomic<std::uint8_t>& m = marks[i];
      if (v == 2) {
        m.store(2, std::memory_order_relaxed);
      } else if (m.load(std::memory_order_relaxed) == 0) {
        std::uint8_t zero = 0;
        m.compare_exchange_strong(zero, 1, std::memory_order_relaxed);
      }
    };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, scan.points.size(), 4096),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t k = r.begin(); k < r.end(); ++k) traverse(scan.points[k], mark);
                      });
    std::vector<std::uint8_t> state(cells);
    for (std::size_t i = 0; i < cells; ++i) state[i] = marks[i].load(std::memory_order_relaxed);
    // The dense grid becomes the octree in one bottom-up pass (OccupancyMap::fromGrid: the same
    // tree as setting each known cell).
    return OccupancyMap::fromGrid(res, i0, n, state);
  }
  std::unordered_map<std::size_t, std::uint8_t> sparse;
  for (const auto& p : scan.points)
    traverse(p, [&](std::size_t i, std::uint8_t v) {
      std::uint8_t& m = sparse[i];
      m = std::max(m, v);
    });
  // The sparse grid cell by cell in index order.
  std::vector<std::pair<std::size_t, std::uint8_t>> sorted(sparse.begin(), sparse.end());
  std::sort(sorted.begin(), sorted.end());  // a deterministic insertion order
  for (const auto& [i, v] : sorted) {
    if (v == 0) continue;
    const Eigen::Vector3i d(static_cast<int>(i % n.x()), static_cast<int>(i / n.x() % n.y()),
                            static_cast<int>(i / (static_cast<std::size_t>(n.x()) * n.y())));
    const Eigen::Vector3d centre = (i0 + d).cast<double>().array() * res + 0.5 * res;
    map.setCell(centre, v == 2 ? Occupancy::Occupied : Occupancy::Free);
  }
  return map;
}

PlanningOccupancy planningOccupancy(const OccupancyMap& scene, const TriangleMesh& model_W,
                                    const PlanningOccupancyOptions& opt) {
  opt.validate();
  validateMesh(model_W, "planning occupancy: object model");
  const double res = scene.resolution_m();
  PlanningOccupancy out;

  // The grid: map voxels (voxel i spans [i res, (i + 1) res)) over the model's box grown by the
  // shell and two cells, so that its boundary layer is outside the dilated surface.
  Eigen::AlignedBox3d box;
  for (const auto& v : model_W.vertices) box.extend(v);
  const double grow = opt.shell_m + 2.0 * res;
  const Eigen::Vector3i i0 = ((box.min().array() - grow) / res).floor().cast<int>();
  const Eigen::Vector3i i1 = ((box.max().array() + grow) / res).floor().cast<int>();
  const Eigen::Vector3i n = i1 - i0 + Eigen::Vector3i::Ones();
  if (static_cast<double>(n.x()) * n.y() * n.z() > 2e7)
    throw InputError("planning occupancy: object model too large for the map resolution (more than 2e7 cells)");
  const auto index = [&](int x, int y, int z) { return (static_cast<std::size_t>(z) * n.y() + y) * n.x() + x; };
  const std::size_t total = static_cast<std::size_t>(n.x()) * n.y() * n.z();
  const auto cellOf = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3i(((p.array() / res).floor().cast<int>() - i0.array()).matrix());
  };
  const auto centre = [&](int x, int y, int z) -> Eigen::Vector3d {
    return (Eigen::Vector3d(x + i0.x(), y + i0.y(), z + i0.z()).array() + 0.5) * res;
  };

  // 1. Surface cells: each triangle sampled at most half a cell apart.
  std::vector<std::uint8_t> surface(total, 0);
  std::vector<Eigen::Vector3i> surface_cells;
  for (const auto& t : model_W.triangles) {
    const Eigen::Vector3d a = model_W.vertices[t[0]], b = model_W.vertices[t[1]], c = model_W.vertices[t[2]];
    const double edge = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int m = std::max(1, static_cast<int>(std::ceil(edge / (0.5 * res))));
    for (int u = 0; u <= m; ++u)
      for (int v = 0; u + v <= m; ++v) {
        const Eigen::Vector3d p = a + (b - a) * (double(u) / m) + (c - a) * (double(v) / m);
        const Eigen::Vector3i k = cellOf(p);
        std::uint8_t& s = surface[index(k.x(), k.y(), k.z())];
        if (!s) {
          s = 1;
          surface_cells.push_back(k);
        }
      }
  }

  // 2. The shell: cells whose centre is within shell_m of a surface cell's centre, plus half a
  //    cell for the surface's position inside its cell; `near`: within one cell diagonal. Both
  //    from the exact squared distance (in cells) to the nearest surface cell centre, by the
  //    separable lower-envelope transform of Felzenszwalb & Huttenlocher (2012), one pass per
  //    axis: a cost per grid cell whatever the radius (it grows with the hand: tens of cells).
  std::vector<double> d2(total, kFar);
  for (const auto& k : surface_cells) d2[index(k.x(), k.y(), k.z())] = 0.0;
  {
    const int longest = n.maxCoeff();
    std::vector<double> f(longest), d(longest), z(longest + 1);
    std::vector<int> v(longest);
    for (int axis = 0; axis < 3; ++axis) {
      const int len = n[axis];
      const std::size_t stride = axis == 0   ? 1
                                 : axis == 1 ? static_cast<std::size_t>(n.x())
                                             : std::size_t(n.x()) * n.y();
      const int a1 = axis == 0 ? 1 : 0, a2 = axis == 2 ? 1 : 2;  // the other two axes
      for (int j = 0; j < n[a2]; ++j)
        for (int i = 0; i < n[a1]; ++i) {
          Eigen::Vector3i start = Eigen::Vector3i::Zero();
          start[a1] = i;
          start[a2] = j;
          const std::size_t base = index(start.x(), start.y(), start.z());
          for (int q = 0; q < len; ++q) f[q] = d2[base + q * stride];
          distanceTransform1d(f.data(), len, d.data(), v.data(), z.data());
          for (int q = 0; q < len; ++q) d2[base + q * stride] = d[q];
        }
    }
  }
  const double shell_cells = opt.shell_m / res + 0.5;
  std::vector<std::uint8_t> shell(total, 0), near(total, 0);
  for (std::size_t i = 0; i < total; ++i) {
    shell[i] = d2[i] <= shell_cells * shell_cells + 1e-9;
    near[i] = d2[i] <= 3.0 + 1e-9;
  }

  // The scene's state over the grid and the scene's known voxels together (one traversal of the
  // octree; 0 unknown, 1 free, 2 occupied), released cells set free there and the octree built
  // from it in one pass (OccupancyMap::fromGrid). A scene known over too large a box for a
  // dense grid is copied and its released cells set one by one instead.
  Eigen::Vector3i u0 = i0, u1 = i1;
  const Eigen::AlignedBox3d known = scene.knownBounds();
  if (!known.isEmpty()) {
    u0 = u0.cwiseMin((known.min().array() / res + 0.5).floor().cast<int>().matrix());
    u1 = u1.cwiseMax((known.max().array() / res - 0.5).floor().cast<int>().matrix());
  }
  const Eigen::Vector3i nu = u1 - u0 + Eigen::Vector3i::Ones();
  const bool whole = static_cast<double>(nu.x()) * nu.y() * nu.z() <= 2e7;
  const Eigen::Vector3i g0 = whole ? u0 : i0, gn = whole ? nu : n;
  std::vector<std::uint8_t> scene_state = scene.toGrid(g0, gn);
  const auto scene_index = [&](int x, int y, int z) {  // grid cell (x, y, z) in scene_state
    return (static_cast<std::size_t>(z + i0.z() - g0.z()) * gn.y() + (y + i0.y() - g0.y())) * gn.x() +
           (x + i0.x() - g0.x());
  };
  if (!whole) out.map = scene.clone();

  // 3. Outside: flood fill (6-connected) from the grid's boundary through cells off the shell.
  std::vector<std::uint8_t> outside(total, 0);
  std::vector<Eigen::Vector3i> stack;
  auto seed = [&](int x, int y, int z) {
    const std::size_t i = index(x, y, z);
    if (!shell[i] && !outside[i]) {
      outside[i] = 1;
      stack.emplace_back(x, y, z);
    }
  };
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x)
        if (x == 0 || y == 0 || z == 0 || x == n.x() - 1 || y == n.y() - 1 || z == n.z() - 1) seed(x, y, z);
  while (!stack.empty()) {
    const Eigen::Vector3i k = stack.back();
    stack.pop_back();
    for (int a = 0; a < 3; ++a)
      for (int s : {-1, 1}) {
        Eigen::Vector3i q = k;
        q[a] += s;
        if (q[a] < 0 || q[a] >= n[a]) continue;
        seed(q.x(), q.y(), q.z());
      }
  }

  // 4. Release: unknown cells of the shell and the inside, occupied cells next to the surface
  //    or inside (the object's own).
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const std::size_t i = index(x, y, z);
        if (outside[i]) continue;
        const bool inside = !shell[i];
        if (inside) out.volume_found = true;
        std::uint8_t& st = scene_state[scene_index(x, y, z)];
        const bool release = st == 0 || (st == 2 && (inside || near[i]));
        if (!release) continue;
        ++(st == 0 ? out.released_unknown : out.released_occupied);
        if (whole)
          st = 1;
        else
          out.map.setCell(centre(x, y, z), Occupancy::Free);
      }
  if (whole) out.map = OccupancyMap::fromGrid(res, g0, gn, scene_state);
  return out;
}

}  // namespace raygrasp

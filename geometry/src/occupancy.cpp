// Scene occupancy on an OctoMap OcTree.
#include "raygrasp/geometry/occupancy.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "occupancy_impl.hpp"
#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

namespace detail {

Eigen::AlignedBox3d snapToVoxels(const Eigen::AlignedBox3d& box_W, double res) {
  if (box_W.isEmpty()) return Eigen::AlignedBox3d();
  Eigen::Vector3d lo, hi;
  for (int a = 0; a < 3; ++a) {
    const double i0 = std::ceil(box_W.min()[a] / res - 0.5);
    const double i1 = std::floor(box_W.max()[a] / res - 0.5);
    if (i1 < i0) return Eigen::AlignedBox3d();
    lo[a] = i0 * res;
    hi[a] = (i1 + 1.0) * res;
  }
  return Eigen::AlignedBox3d(lo, hi);
}

namespace {
bool visitNode(const octomap::OcTree& tree, const octomap::OcTreeNode* node, const Eigen::Vector3i& i0, int size_vox,
               double res, const Eigen::AlignedBox3d& region,
               const std::function<bool(const Eigen::AlignedBox3d&, Occupancy)>& fn) {
  const Eigen::Vector3d lo = i0.cast<double>() * res;
  const Eigen::AlignedBox3d cube(lo, lo + Eigen::Vector3d::Constant(size_vox * res));
  if (!cube.intersects(region)) return false;
  // A face-touching cube has zero overlap volume: skip it.
  const Eigen::AlignedBox3d overlap = cube.intersection(region);
  if ((overlap.sizes().array() <= 0.0).any()) return false;
  if (!node) return fn(cube, Occupancy::Unknown);
  if (!tree.nodeHasChildren(node) || size_vox == 1)
    return fn(cube, tree.isNodeOccupied(node) ? Occupancy::Occupied : Occupancy::Free);
  const int h = size_vox / 2;
  for (unsigned c = 0; c < 8; ++c) {
    const Eigen::Vector3i ci = i0 + Eigen::Vector3i((c & 1) ? h : 0, (c & 2) ? h : 0, (c & 4) ? h : 0);
    const octomap::OcTreeNode* child = tree.nodeChildExists(node, c) ? tree.getNodeChild(node, c) : nullptr;
    if (visitNode(tree, child, ci, h, res, region, fn)) return true;
  }
  return false;
}
}  // namespace

bool visitOctree(const octomap::OcTree& tree, const Eigen::AlignedBox3d& region_W,
                 const std::function<bool(const Eigen::AlignedBox3d&, Occupancy)>& fn) {
  if (region_W.isEmpty()) return false;
  const int half = 32768;  // OctoMap key of coordinate 0 (16 levels)
  return visitNode(tree, tree.getRoot(), Eigen::Vector3i::Constant(-half), 2 * half, tree.getResolution(), region_W,
                   fn);
}

}  // namespace detail

bool OccupancyMap::visitRegions(const Eigen::AlignedBox3d& region_W,
                                const std::function<bool(const Eigen::AlignedBox3d&, Occupancy)>& fn) const {
  return detail::visitOctree(*impl_->tree, region_W, fn);
}

Eigen::AlignedBox3d OccupancyMap::snapToVoxels(const Eigen::AlignedBox3d& box_W) const {
  return detail::snapToVoxels(box_W, resolution_m());
}

OccupancyMap::OccupancyMap(double resolution_m) : impl_(std::make_unique<Impl>()) {
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m))
    throw InputError("OccupancyMap: resolution_m must be finite and > 0, found " + std::to_string(resolution_m));
  impl_->tree = std::make_shared<octomap::OcTree>(resolution_m);
}
OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

double OccupancyMap::resolution_m() const { return impl_->tree->getResolution(); }

void OccupancyMap::insertScan(const std::vector<Eigen::Vector3f>& points_W, const Eigen::Vector3d& sensor_origin_W,
                              double max_range_m) {
  if (!sensor_origin_W.allFinite()) throw InputError("OccupancyMap::insertScan: sensor origin must be finite");
  octomap::Pointcloud cloud;
  cloud.reserve(points_W.size());
  for (const auto& p : points_W)
    if (p.allFinite()) cloud.push_back(p.x(), p.y(), p.z());
  if (cloud.size() == 0) return;
  impl_->mutableTree().insertPointCloud(
      cloud, octomap::point3d(float(sensor_origin_W.x()), float(sensor_origin_W.y()), float(sensor_origin_W.z())),
      max_range_m > 0.0 ? max_range_m : -1.0);
}

Occupancy OccupancyMap::query(const Eigen::Vector3d& p_W) const {
  octomap::OcTreeKey key;
  if (!impl_->tree->coordToKeyChecked(p_W.x(), p_W.y(), p_W.z(), key)) return Occupancy::Unknown;
  const octomap::OcTreeNode* n = impl_->tree->search(key);
  if (!n) return Occupancy::Unknown;
  return impl_->tree->isNodeOccupied(n) ? Occupancy::Occupied : Occupancy::Free;
}

void OccupancyMap::setCell(const Eigen::Vector3d& p_W, Occupancy state) {
  if (state == Occupancy::Unknown)
    throw InputError("OccupancyMap::setCell: a cell can be set Free or Occupied, not Unknown");
  octomap::OcTreeKey key;
  if (!p_W.allFinite() || !impl_->tree->coordToKeyChecked(p_W.x(), p_W.y(), p_W.z(), key))
    throw InputError("OccupancyMap::setCell: point outside the map's range");
  auto& t = impl_->mutableTree();
  t.setNodeValue(key, state == Occupancy::Occupied ? t.getClampingThresMaxLog() : t.getClampingThresMinLog());
}

void OccupancyMap::setBox(const Eigen::AlignedBox3d& box_W, Occupancy state) {
  if (state == Occupancy::Unknown)
    throw InputError("OccupancyMap::setBox: a box can be set Free or Occupied, not Unknown");
  const double res = resolution_m();
  const Eigen::AlignedBox3d s = detail::snapToVoxels(box_W, res);
  if (s.isEmpty()) return;
  const Eigen::Vector3i n = ((s.sizes() / res).array().round()).cast<int>();
  if (static_cast<double>(n.x()) * n.y() * n.z() > 5e7)
    throw InputError("OccupancyMap::setBox: box too large for the resolution (more than 5e7 voxels)");
  for (int i = 0; i < n.x(); ++i)
    for (int j = 0; j < n.y(); ++j)
      for (int k = 0; k < n.z(); ++k) setCell(s.min() + res * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5), state);
}

bool OccupancyMap::empty() const { return impl_->tree->size() == 0; }

Eigen::AlignedBox3d OccupancyMap::knownBounds() const {
  if (impl_->known_bounds) return *impl_->known_bounds;
  Eigen::AlignedBox3d b;
  const auto& t = *impl_->tree;
  for (auto it = t.begin_leafs(), end = t.end_leafs(); it != end; ++it) {
    const double h = 0.5 * it.getSize();
    const Eigen::Vector3d c(it.getX(), it.getY(), it.getZ());
    b.extend(c - Eigen::Vector3d::Constant(h));
    b.extend(c + Eigen::Vector3d::Constant(h));
  }
  return b;
}

void OccupancyMap::forEachCell(const Eigen::AlignedBox3d& box_W, Occupancy state,
                               const std::function<void(const Eigen::AlignedBox3d&)>& fn) const {
  const Eigen::AlignedBox3d s = detail::snapToVoxels(box_W, resolution_m());
  detail::visitOctree(*impl_->tree, s, [&](const Eigen::AlignedBox3d& cube, Occupancy st) {
    if (st == state) fn(cube.intersection(s));
    return false;
  });
}

OccupancyMap::CellCounts OccupancyMap::countCells(const Eigen::AlignedBox3d& box_W) const {
  CellCounts c;
  const double res = resolution_m();
  const double vox = res * res * res;
  const Eigen::AlignedBox3d s = detail::snapToVoxels(box_W, res);
  detail::visitOctree(*impl_->tree, s, [&](const Eigen::AlignedBox3d& cube, Occupancy st) {
    const Eigen::Vector3d sz = cube.intersection(s).sizes();
    const auto n = static_cast<std::size_t>(std::llround(sz.x() * sz.y() * sz.z() / vox));
    (st == Occupancy::Free ? c.free : st == Occupancy::Occupied ? c.occupied : c.unknown) += n;
    return false;
  });
  return c;
}

// The .bt header is written and parsed here: OctoMap's own readBinary/writeBinary print progress
// on stderr, and library code stays silent. Format: see octomap::AbstractOccupancyOcTree.
void OccupancyMap::writeBinary(const std::string& path) const {
  auto& t = *impl_->tree;
  std::ostringstream os;
  os.precision(17);
  os << "# Octomap OcTree binary file\n# (written by raygrasp)\n";
  os << "id " << t.getTreeType() << "\n";
  os << "size " << t.size() << "\n";
  os << "res " << t.getResolution() << "\n";
  os << "data\n";
  t.writeBinaryData(os);
  if (!os) throw InputError(path + ": could not serialise the occupancy map");
  writeFileAtomic(path, os.str());
}

OccupancyMap OccupancyMap::readBinary(const std::string& path) {
  const std::string data = readFile(path);
  std::istringstream is(data);
  auto fail = [&](const std::string& what) -> void {
    throw InputError(path + ": not a binary OctoMap OcTree (.bt) file: " + what);
  };
  std::string line;
  if (!std::getline(is, line) || line.compare(0, 28, "# Octomap OcTree binary file") != 0)
    fail("expected the header '# Octomap OcTree binary file'");
  std::string id;
  double res = 0.0;
  std::size_t size = 0;
  bool have_data = false;
  while (!have_data && std::getline(is, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "id")
      ls >> id;
    else if (key == "res")
      ls >> res;
    else if (key == "size")
      ls >> size;
    else if (key == "data")
      have_data = true;
    else
      fail("unexpected header line '" + line + "'");
  }
  if (!have_data) fail("no 'data' line");
  if (id != "OcTree") fail("tree type '" + id + "', expected 'OcTree'");
  if (!(res > 0.0) || !std::isfinite(res)) fail("bad resolution");
  OccupancyMap m(res);
  if (size > 0) {
    m.impl_->tree->readBinaryData(is);
    if (!is || m.impl_->tree->size() != size) fail("truncated or corrupt data");
  }
  return m;
}

OccupancyMap OccupancyMap::clone() const {
  OccupancyMap m(resolution_m());
  m.impl_->tree = impl_->tree;
  m.impl_->known_bounds = impl_->known_bounds;
  return m;
}

namespace {

constexpr int kKeyOffset = 32768;  // OctoMap's key of voxel index 0 (16 levels)
constexpr int kLevels = 16;

void checkGrid(const Eigen::Vector3i& i0, const Eigen::Vector3i& n, const char* what) {
  if ((n.array() < 1).any() || (i0.array() < -kKeyOffset).any() ||
      ((i0 + n).array().cast<long long>() > kKeyOffset).any())
    throw InputError(std::string(what) + ": grid outside the map's range");
}

// The state of the voxels of `grid_*` inside the cube of `size` voxels at key `k0`, from the
// octree node covering that cube (null: unknown).
void fillGrid(const octomap::OcTree& tree, const octomap::OcTreeNode* node, const Eigen::Vector3i& k0, int size,
              const Eigen::Vector3i& g0, const Eigen::Vector3i& n, std::uint8_t* out) {
  const Eigen::Vector3i lo = k0.cwiseMax(g0), hi = (k0.array() + size).matrix().cwiseMin(g0 + n);
  if ((lo.array() >= hi.array()).any()) return;
  if (size == 1 || !tree.nodeHasChildren(node)) {
    const std::uint8_t v = tree.isNodeOccupied(node) ? 2 : 1;
    for (int z = lo.z(); z < hi.z(); ++z)
      for (int y = lo.y(); y < hi.y(); ++y) {
        std::uint8_t* row = out + (static_cast<std::size_t>(z - g0.z()) * n.y() + (y - g0.y())) * n.x();
        std::fill(row + (lo.x() - g0.x()), row + (hi.x() - g0.x()), v);
      }
    return;
  }
  const int h = size / 2;
  for (unsigned c = 0; c < 8; ++c)
    if (tree.nodeChildExists(node, c))
      fillGrid(tree, tree.getNodeChild(node, c),
               k0 + Eigen::Vector3i((c & 1) ? h : 0, (c & 2) ? h : 0, (c & 4) ? h : 0), h, g0, n, out);
}

}  // namespace

std::vector<std::uint8_t> OccupancyMap::toGrid(const Eigen::Vector3i& i0, const Eigen::Vector3i& n) const {
  checkGrid(i0, n, "OccupancyMap::toGrid");
  std::vector<std::uint8_t> out(static_cast<std::size_t>(n.x()) * n.y() * n.z(), 0);
  const octomap::OcTree& t = *impl_->tree;
  if (t.getRoot())
    fillGrid(t, t.getRoot(), Eigen::Vector3i::Zero(), 1 << kLevels, i0 + Eigen::Vector3i::Constant(kKeyOffset), n,
             out.data());
  return out;
}

OccupancyMap OccupancyMap::fromGrid(double resolution_m, const Eigen::Vector3i& i0, const Eigen::Vector3i& n,
                                    const std::vector<std::uint8_t>& state) {
  OccupancyMap map(resolution_m);
  checkGrid(i0, n, "OccupancyMap::fromGrid");
  if (state.size() != static_cast<std::size_t>(n.x()) * n.y() * n.z())
    throw InputError("OccupancyMap::fromGrid: the grid holds " + std::to_string(state.size()) + " voxels, expected " +
                     std::to_string(static_cast<std::size_t>(n.x()) * n.y() * n.z()));
  // A pyramid over OctoMap's keys: level L holds the cubes of 2^L voxels (key >> L) meeting the
  // grid, each 0 (all unknown), 1 (all free), 2 (all occupied) or 3 (mixed). Uniform known cubes
  // are the pruned leaves, mixed ones the inner nodes, all-unknown ones are absent.
  const Eigen::Vector3i k0 = i0 + Eigen::Vector3i::Constant(kKeyOffset), k1 = k0 + n - Eigen::Vector3i::Ones();
  struct Level {
    Eigen::Vector3i lo, n;
    std::vector<std::uint8_t> cls;
    std::uint8_t at(const Eigen::Vector3i& c) const {
      const Eigen::Vector3i d = c - lo;
      if ((d.array() < 0).any() || (d.array() >= n.array()).any()) return 0;
      return cls[(static_cast<std::size_t>(d.z()) * n.y() + d.y()) * n.x() + d.x()];
    }
  };
  std::array<Level, kLevels + 1> levels;
  levels[0].lo = k0;
  levels[0].n = n;
  levels[0].cls.resize(state.size());
  Eigen::Vector3i b_lo = n, b_hi = Eigen::Vector3i::Constant(-1);  // the known voxels' bounds
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const std::size_t i = (static_cast<std::size_t>(z) * n.y() + y) * n.x() + x;
        const std::uint8_t v = state[i];
        if (v > 2) throw InputError("OccupancyMap::fromGrid: voxel states are 0, 1 or 2, found " + std::to_string(v));
        levels[0].cls[i] = v;
        if (v) {
          b_lo = b_lo.cwiseMin(Eigen::Vector3i(x, y, z));
          b_hi = b_hi.cwiseMax(Eigen::Vector3i(x, y, z));
        }
      }
  if ((b_hi.array() < 0).any()) {
    map.impl_->known_bounds = Eigen::AlignedBox3d();
    return map;  // nothing known
  }
  for (int L = 1; L <= kLevels; ++L) {
    Level& lv = levels[L];
    const Level& below = levels[L - 1];
    lv.lo = Eigen::Vector3i(k0.x() >> L, k0.y() >> L, k0.z() >> L);
    lv.n = Eigen::Vector3i(k1.x() >> L, k1.y() >> L, k1.z() >> L) - lv.lo + Eigen::Vector3i::Ones();
    lv.cls.assign(static_cast<std::size_t>(lv.n.x()) * lv.n.y() * lv.n.z(), 0);
    // Per axis, the two children's coordinates in the level below (-1: outside it, unknown),
    // as offsets into its array.
    std::array<std::vector<std::array<long long, 2>>, 3> child;
    const std::size_t below_stride[3] = {1, static_cast<std::size_t>(below.n.x()),
                                         static_cast<std::size_t>(below.n.x()) * below.n.y()};
    for (int a = 0; a < 3; ++a) {
      child[a].resize(static_cast<std::size_t>(lv.n[a]));
      for (int x = 0; x < lv.n[a]; ++x)
        for (int h = 0; h < 2; ++h) {
          const int c = 2 * (lv.lo[a] + x) + h - below.lo[a];
          child[a][x][h] = c >= 0 && c < below.n[a] ? static_cast<long long>(c * below_stride[a]) : -1;
        }
    }
    std::size_t i = 0;
    for (int z = 0; z < lv.n.z(); ++z)
      for (int y = 0; y < lv.n.y(); ++y)
        for (int x = 0; x < lv.n.x(); ++x, ++i) {
          std::uint8_t v = 0;
          bool first = true;
          for (int k = 0; k < 8 && v != 3; ++k) {
            const long long cx = child[0][x][k & 1], cy = child[1][y][(k >> 1) & 1], cz = child[2][z][(k >> 2) & 1];
            const std::uint8_t c = cx < 0 || cy < 0 || cz < 0 ? 0 : below.cls[static_cast<std::size_t>(cx + cy + cz)];
            if (first) {
              v = c;
              first = false;
            } else if (c != v) {
              v = 3;
            }
          }
          lv.cls[i] = v;
        }
  }
  // The root (level 16) is mixed: a grid of at most 2^31 voxels never fills the key space.
  if (levels[kLevels].cls[0] != 3) throw InputError("OccupancyMap::fromGrid: grid too large");
  // OctoMap's binary stream (AbstractOccupancyOcTree::readBinaryData): per inner node, depth
  // first, two bytes of two bits per child (10 free leaf, 01 occupied leaf, 11 inner, 00 none).
  std::string bits;
  const auto emit = [&](const auto& self, int L, const Eigen::Vector3i& c) -> void {
    std::uint8_t bytes[2] = {0, 0};
    std::uint8_t cls[8];
    for (int k = 0; k < 8; ++k) {
      cls[k] = levels[L - 1].at(2 * c + Eigen::Vector3i(k & 1, (k >> 1) & 1, (k >> 2) & 1));
      const int shift = 2 * (k & 3);
      bytes[k >> 2] |= static_cast<std::uint8_t>((cls[k] == 1 ? 1 : cls[k] == 2 ? 2 : cls[k] == 3 ? 3 : 0) << shift);
    }
    bits.push_back(static_cast<char>(bytes[0]));
    bits.push_back(static_cast<char>(bytes[1]));
    for (int k = 0; k < 8; ++k)
      if (cls[k] == 3) self(self, L - 1, 2 * c + Eigen::Vector3i(k & 1, (k >> 1) & 1, (k >> 2) & 1));
  };
  emit(emit, kLevels, Eigen::Vector3i::Zero());
  std::istringstream is(bits);
  octomap::OcTree& t = *map.impl_->tree;
  t.readBinaryData(is);
  if (!is) throw InputError("OccupancyMap::fromGrid: could not build the octree");
  // readBinaryData leaves the root at the occupied bound; setNodeValue keeps every inner node
  // at the maximum of its children.
  t.getRoot()->setLogOdds(t.getRoot()->getMaxChildLogOdds());
  const Eigen::Vector3d lo = (i0 + b_lo).cast<double>() * resolution_m;
  const Eigen::Vector3d hi = (i0 + b_hi + Eigen::Vector3i::Ones()).cast<double>() * resolution_m;
  map.impl_->known_bounds = Eigen::AlignedBox3d(lo, hi);
  return map;
}

}  // namespace raygrasp

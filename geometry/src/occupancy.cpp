// Scene occupancy on an OctoMap OcTree.
#include "raygrasp/geometry/occupancy.hpp"

#include <octomap/OcTree.h>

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
  impl_->tree->insertPointCloud(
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
  auto& t = *impl_->tree;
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
  m.impl_->tree = std::make_shared<octomap::OcTree>(*impl_->tree);
  return m;
}

}  // namespace raygrasp

// Scan files: PCD (header validated and data decoded here, as PCL's PCDReader reads them: the
// point-major layout of the header's fields, binary_compressed unpacked from LZF and field-major
// order), depth PNG (libpng), binary PCD writer. Not PCL's reader: libpcl_io brings VTK and ~70
// libraries into the process start-up (issue 16).
#include "raygrasp/perception/scan_io.hpp"

#include "raygrasp/perception/camera.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <vector>

#include "raygrasp/geometry/atomic_file.hpp"
#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/png.hpp"
#include "voxel_budget.hpp"

namespace raygrasp {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  long long width = -1, height = -1, points = -1;
  std::string data;
  std::size_t data_offset = 0;
  long long point_step = 0;
  double viewpoint[7] = {0, 0, 0, 1, 0, 0, 0};  ///< tx ty tz qw qx qy qz
};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

long long parseCount(const std::string& token, const std::string& key, const std::string& path) {
  std::size_t used = 0;
  long long v = -1;
  try {
    v = std::stoll(token, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != token.size() || v < 0)
    throw InputError(path + ": PCD header " + key + " expects a non-negative integer, found '" + token + "'");
  return v;
}

// Validates the header and that the data section really holds POINTS points, so that the decoder
// below never reads past the end of a lying file.
PcdHeader validatePcd(const std::string& path, const std::string& bytes) {
  PcdHeader h;
  std::size_t pos = 0;
  bool have_version = false;
  while (pos < bytes.size()) {
    std::size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) end = bytes.size();
    std::string line = bytes.substr(pos, end - pos);
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    std::string key;
    is >> key;
    std::vector<std::string> tok;
    for (std::string t; is >> t;) tok.push_back(t);
    // PCL's reader matches the keywords case-sensitively and without VERSION takes an older
    // layout (a misspelt 'VERSiON' made pcl::PCDReader::read dereference null: fuzz_pcd), so
    // the header is held to PCL's spelling.
    const std::string upper_key = [&] {
      std::string u = key;
      for (char& ch : u) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      return u;
    }();
    static const char* const kKeys[] = {"VERSION", "FIELDS", "SIZE",      "TYPE",   "COUNT",
                                        "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
    for (const char* k : kKeys)
      if (upper_key == k && key != k)
        throw InputError(path + ": PCD header keyword '" + key + "' must be written '" + k + "'");
    key = lower(key);
    if (key == "version") {
      have_version = true;
    } else if (key == "fields") {
      h.fields = tok;
    } else if (key == "size") {
      for (auto& t : tok) h.sizes.push_back(static_cast<int>(parseCount(t, "SIZE", path)));
    } else if (key == "type") {
      for (auto& t : tok) {
        if (t.size() != 1 || std::string("IUF").find(static_cast<char>(std::toupper(t[0]))) == std::string::npos)
          throw InputError(path + ": PCD header TYPE expects I, U or F, found '" + t + "'");
        h.types.push_back(static_cast<char>(std::toupper(t[0])));
      }
    } else if (key == "count") {
      for (auto& t : tok) h.counts.push_back(static_cast<int>(parseCount(t, "COUNT", path)));
    } else if (key == "width") {
      if (tok.size() != 1) throw InputError(path + ": PCD header WIDTH expects one integer");
      h.width = parseCount(tok[0], "WIDTH", path);
    } else if (key == "height") {
      if (tok.size() != 1) throw InputError(path + ": PCD header HEIGHT expects one integer");
      h.height = parseCount(tok[0], "HEIGHT", path);
    } else if (key == "points") {
      if (tok.size() != 1) throw InputError(path + ": PCD header POINTS expects one integer");
      h.points = parseCount(tok[0], "POINTS", path);
    } else if (key == "viewpoint") {
      if (tok.size() != 7) throw InputError(path + ": PCD header VIEWPOINT expects 7 numbers (tx ty tz qw qx qy qz)");
      for (std::size_t k = 0; k < tok.size(); ++k) {
        const std::string& t = tok[k];
        char* e = nullptr;
        const double v = std::strtod(t.c_str(), &e);
        if (e == t.c_str() || *e != '\0' || !std::isfinite(v))
          throw InputError(path + ": PCD header VIEWPOINT has a non-numeric value '" + t + "'");
        h.viewpoint[k] = v;
      }
    } else if (key == "data") {
      if (tok.size() != 1) throw InputError(path + ": PCD header DATA expects ascii, binary or binary_compressed");
      h.data = lower(tok[0]);
      h.data_offset = std::min(pos, bytes.size());
      break;
    } else {
      throw InputError(path + ": not a PCD file (unexpected header line '" + line.substr(0, 40) + "')");
    }
  }
  if (h.data.empty()) throw InputError(path + ": not a PCD file (no DATA line in the header)");
  if (!have_version) throw InputError(path + ": not a PCD file (no VERSION line in the header)");
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
    throw InputError(path + ": PCD DATA must be ascii, binary or binary_compressed, found '" + h.data + "'");
  if (h.fields.empty()) throw InputError(path + ": PCD header has no FIELDS");
  if (h.counts.empty()) h.counts.assign(h.fields.size(), 1);
  if (h.sizes.size() != h.fields.size() || h.types.size() != h.fields.size() || h.counts.size() != h.fields.size())
    throw InputError(path + ": PCD header FIELDS/SIZE/TYPE/COUNT have different lengths");
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    const int s = h.sizes[i];
    if (s != 1 && s != 2 && s != 4 && s != 8)
      throw InputError(path + ": PCD field '" + h.fields[i] + "' has SIZE " + std::to_string(s) +
                       " (expected 1, 2, 4 or 8)");
    if (h.types[i] == 'F' && s != 4 && s != 8)
      throw InputError(path + ": PCD float field '" + h.fields[i] + "' must have SIZE 4 or 8");
    if (h.counts[i] < 1 || h.counts[i] > 100000)
      throw InputError(path + ": PCD field '" + h.fields[i] + "' has an invalid COUNT");
    h.point_step += static_cast<long long>(s) * h.counts[i];
  }
  for (const char* axis : {"x", "y", "z"}) {
    auto it = std::find(h.fields.begin(), h.fields.end(), axis);
    if (it == h.fields.end()) throw InputError(path + ": PCD has no '" + std::string(axis) + "' field");
    if (h.types[it - h.fields.begin()] != 'F')
      throw InputError(path + ": PCD field '" + std::string(axis) + "' is not a float");
    // Coordinates are scalars; PCL's reader mis-sizes its buffers on vector-valued x/y/z (found by fuzz_pcd).
    if (h.counts[it - h.fields.begin()] != 1)
      throw InputError(path + ": PCD field '" + std::string(axis) + "' must have COUNT 1");
  }
  if (h.width < 0) throw InputError(path + ": PCD header has no WIDTH");
  if (h.height < 0) h.height = 1;
  if (h.points < 0) h.points = h.width * h.height;
  if (h.width > (1LL << 31) || h.height > (1LL << 31) || h.width * h.height != h.points)
    throw InputError(path + ": PCD header WIDTH*HEIGHT (" + std::to_string(h.width) + "*" + std::to_string(h.height) +
                     ") != POINTS (" + std::to_string(h.points) + ")");
  if (h.points == 0) throw InputError(path + ": PCD has no points (POINTS 0)");
  const long long available = static_cast<long long>(bytes.size() - h.data_offset);
  const long long needed = h.points * h.point_step;
  if (h.data == "binary") {
    if (available < needed)
      throw InputError(path + ": PCD is truncated: header promises " + std::to_string(h.points) + " points (" +
                       std::to_string(needed) + " bytes), file holds " + std::to_string(available) + " bytes of data");
  } else if (h.data == "binary_compressed") {
    if (available < 8) throw InputError(path + ": PCD is truncated: no compressed data block");
    std::uint32_t sizes[2];
    std::memcpy(sizes, bytes.data() + h.data_offset, 8);
    if (static_cast<long long>(sizes[1]) != needed)
      throw InputError(path + ": PCD header promises " + std::to_string(h.points) + " points (" +
                       std::to_string(needed) + " bytes) but the compressed block holds " + std::to_string(sizes[1]) +
                       " bytes");
    if (static_cast<long long>(sizes[0]) > available - 8 || sizes[0] == 0)
      throw InputError(path + ": PCD is truncated: compressed block of " + std::to_string(sizes[0]) +
                       " bytes, file holds " + std::to_string(available - 8));
  } else {  // ascii: one line per point with all values
    long long expected_tokens = 0;
    for (int c : h.counts) expected_tokens += c;
    long long lines = 0;
    std::size_t p = h.data_offset;
    while (p < bytes.size() && lines < h.points) {
      std::size_t e = bytes.find('\n', p);
      if (e == std::string::npos) e = bytes.size();
      std::istringstream is(bytes.substr(p, e - p));
      p = e + 1;
      long long tokens = 0;
      for (std::string t; is >> t;) ++tokens;
      if (tokens == 0) continue;
      if (tokens != expected_tokens)
        throw InputError(path + ": PCD ascii line " + std::to_string(lines + 1) + " has " + std::to_string(tokens) +
                         " values, expected " + std::to_string(expected_tokens));
      ++lines;
    }
    if (lines < h.points)
      throw InputError(path + ": PCD is truncated: header promises " + std::to_string(h.points) +
                       " points, file holds " + std::to_string(lines));
  }
  return h;
}

// The decoded data: point i's value of a field at base + i * stride (point-major: the offset in
// each point's point_step bytes; binary_compressed: field-major, in the unpacked buffer).
struct PcdField {
  std::string name;
  std::size_t offset = 0;
  int size = 0;
  char type = 'F';
  const std::uint8_t* base = nullptr;
  std::size_t stride = 0;
  const std::uint8_t* at(std::size_t i) const { return base + i * stride; }
};
struct PcdBlob {
  std::vector<PcdField> fields;
  std::size_t point_step = 0, points = 0;
  std::string file;                          ///< the file (binary: the data, read in place)
  std::unique_ptr<std::uint8_t[]> unpacked;  ///< binary_compressed or ascii: the decoded data
  const PcdField* find(const std::string& name) const {
    for (const auto& f : fields)
      if (f.name == name) return &f;
    return nullptr;
  }
};

double readScalar(const std::uint8_t* p, const PcdField& f) {
  if (f.type == 'F' && f.size == 4) {
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
  if (f.type == 'F' && f.size == 8) {
    double v;
    std::memcpy(&v, p, 8);
    return v;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

// LZF (liblzf's format, as PCL writes binary_compressed): literal runs (control < 32: that many
// + 1 bytes follow) and back references (length control >> 5 (+ a byte if 7) + 2, distance from
// the low 5 bits and the next byte + 1). False on any reference or run outside the buffers.
bool lzfDecompress(const std::uint8_t* in, std::size_t in_len, std::uint8_t* out, std::size_t out_len) {
  std::size_t ip = 0, op = 0;
  while (ip < in_len) {
    std::size_t ctrl = in[ip++];
    if (ctrl < 32) {
      ++ctrl;
      if (ip + ctrl > in_len || op + ctrl > out_len) return false;
      std::memcpy(out + op, in + ip, ctrl);
      ip += ctrl;
      op += ctrl;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_len) return false;
        len += in[ip++];
      }
      if (ip >= in_len) return false;
      const std::size_t back = ((ctrl & 0x1f) << 8) + in[ip++] + 1;
      len += 2;
      if (back > op || op + len > out_len) return false;
      for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - back];  // may overlap
    }
  }
  return op == out_len;
}

// One ascii value into `dst` (the field's type and size), as PCL's reader parses it: "nan" in
// any case is NaN, otherwise the number (a malformed one reads as atof's value).
void parseAscii(const std::string& t, const PcdField& f, std::uint8_t* dst) {
  const bool is_nan = t.size() == 3 && std::tolower(static_cast<unsigned char>(t[0])) == 'n' &&
                      std::tolower(static_cast<unsigned char>(t[1])) == 'a' &&
                      std::tolower(static_cast<unsigned char>(t[2])) == 'n';
  const auto put = [&](auto v) { std::memcpy(dst, &v, sizeof v); };
  if (f.type == 'F') {
    const double v = is_nan ? std::numeric_limits<double>::quiet_NaN() : std::strtod(t.c_str(), nullptr);
    if (f.size == 4)
      put(static_cast<float>(v));
    else
      put(v);
    return;
  }
  long long v = 0;
  if (!is_nan) {
    char* e = nullptr;
    v = f.type == 'U' ? static_cast<long long>(std::strtoull(t.c_str(), &e, 10)) : std::strtoll(t.c_str(), &e, 10);
    if (e == t.c_str()) v = static_cast<long long>(std::atof(t.c_str()));
  }
  switch (f.size) {
    case 1:
      put(static_cast<std::uint8_t>(v));
      break;
    case 2:
      put(static_cast<std::uint16_t>(v));
      break;
    case 4:
      put(static_cast<std::uint32_t>(v));
      break;
    default:
      put(static_cast<std::uint64_t>(v));
  }
}

}  // namespace

namespace {

// The file's data after the header checks (validatePcd), holding the header's number of
// points; InputError naming `path` otherwise.
PcdHeader readPcdBlob(const std::string& path, PcdBlob* blob) {
  blob->file = readFile(path);
  const std::string& bytes = blob->file;
  if (bytes.empty()) throw InputError(path + ": scan file is empty");
  const PcdHeader h = validatePcd(path, bytes);
  blob->points = static_cast<std::size_t>(h.points);
  blob->point_step = static_cast<std::size_t>(h.point_step);
  std::vector<std::size_t> widths;  // bytes of each field per point (size x count)
  std::size_t offset = 0;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    blob->fields.push_back({h.fields[i], offset, h.sizes[i], h.types[i]});
    widths.push_back(static_cast<std::size_t>(h.sizes[i]) * h.counts[i]);
    offset += widths.back();
  }
  const std::size_t n = blob->points, step = blob->point_step;
  const auto* src = reinterpret_cast<const std::uint8_t*>(bytes.data()) + h.data_offset;
  if (h.data == "binary") {
    for (auto& f : blob->fields) {
      f.base = src + f.offset;
      f.stride = step;
    }
  } else if (h.data == "binary_compressed") {
    std::uint32_t sizes[2];
    std::memcpy(sizes, src, 8);
    // Uninitialised: a stream that claims more than it holds fails before the pages are touched.
    blob->unpacked.reset(new std::uint8_t[n * step]);
    if (!lzfDecompress(src + 8, sizes[0], blob->unpacked.get(), n * step))
      throw InputError(path + ": PCD data could not be decoded (corrupt compressed data section)");
    // Field-major: every point's first field, then every point's second, ...
    std::size_t base = 0;
    for (std::size_t f = 0; f < widths.size(); ++f) {
      blob->fields[f].base = blob->unpacked.get() + base;
      blob->fields[f].stride = widths[f];
      base += n * widths[f];
    }
  } else {  // ascii, one point per non-empty line (validatePcd counted the values)
    blob->unpacked.reset(new std::uint8_t[n * step]());
    for (auto& f : blob->fields) {
      f.base = blob->unpacked.get() + f.offset;
      f.stride = step;
    }
    std::size_t p = h.data_offset, point = 0;
    std::string token;
    while (p < bytes.size() && point < n) {
      std::size_t e = bytes.find('\n', p);
      if (e == std::string::npos) e = bytes.size();
      std::size_t q = p, f = 0, k = 0, values = 0;
      std::uint8_t* dst = blob->unpacked.get() + point * step;
      while (q < e) {
        while (q < e && (bytes[q] == ' ' || bytes[q] == '\t' || bytes[q] == '\r')) ++q;
        if (q >= e) break;
        std::size_t r = q;
        while (r < e && bytes[r] != ' ' && bytes[r] != '\t' && bytes[r] != '\r') ++r;
        token.assign(bytes, q, r - q);
        q = r;
        while (f < blob->fields.size() && k >= static_cast<std::size_t>(h.counts[f])) {
          ++f;
          k = 0;
        }
        if (f >= blob->fields.size()) break;
        const PcdField& fd = blob->fields[f];
        parseAscii(token, fd, dst + fd.offset + k * static_cast<std::size_t>(fd.size));
        ++k;
        ++values;
      }
      p = e + 1;
      if (values > 0) ++point;
    }
    if (point < n) throw InputError(path + ": PCD data holds fewer points than its header says");
  }
  return h;
}

}  // namespace

PointCloud loadPcd(const std::string& path) { return loadPcd(path, ScanLoadOptions{}); }

namespace {

// The share of a cloud's finite points (a sample of about 5,000) in front of a sensor at its
// sensor_origin with orientation R_WS (along the sensor's +z); 1 for a cloud without one.
double shareInFront(const PointCloud& cloud, const Eigen::Quaterniond& R_WS) {
  const Eigen::Vector3d z_W = R_WS.toRotationMatrix().col(2);
  const std::size_t n = cloud.size();
  std::size_t front = 0, total = 0;
  for (std::size_t i = 0; i < n; i += std::max<std::size_t>(1, n / 5000)) {
    if (!cloud.points[i].allFinite()) continue;
    ++total;
    front += (cloud.points[i].cast<double>() - cloud.sensor_origin).dot(z_W) > 0 ? 1 : 0;
  }
  return total ? static_cast<double>(front) / total : 1.0;
}

}  // namespace

PointCloud loadPcd(const std::string& path, const ScanLoadOptions& budget, ScanLoadInfo* info) {
  std::ifstream probe(path, std::ios::binary);
  if (!probe) throw InputError(path + ": cannot open scan file");
  // Point budget, part 1 (issue 19): a file far over it is refused from its header alone,
  // before the whole file is read into memory.
  if (budget.max_points > 0) {
    std::string head(65536, '\0');
    probe.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(probe.gcount()));
    std::istringstream lines(head);
    long long width = -1, height = 1, points = -1;
    for (std::string line; std::getline(lines, line);) {
      std::istringstream is(line);
      std::string key;
      long long v = -1;
      is >> key >> v;
      if (key == "WIDTH") width = v;
      if (key == "HEIGHT") height = v;
      if (key == "POINTS") points = v;
      if (key == "DATA") break;
    }
    if (points < 0 && width >= 0 && height >= 0) points = width * height;
    const long long cap = static_cast<long long>(budget.max_points);
    if (points > cap * static_cast<long long>(ScanLoadOptions::kRefuseFactor))
      throw InputError(path + ": PCD holds " + std::to_string(points) + " points, more than " +
                           std::to_string(ScanLoadOptions::kRefuseFactor) + " x the point budget max_points (" +
                           std::to_string(cap) +
                           ") that are read and downsampled; raise it or downsample the file first",
                       "max_points");
    if (height > 1 && points > cap)
      throw InputError(path + ": organized PCD of " + std::to_string(width) + " x " + std::to_string(height) + " = " +
                           std::to_string(points) + " points is above the point budget max_points (" +
                           std::to_string(cap) + "; an image is never downsampled); raise it",
                       "max_points");
  }
  probe.close();
  PcdBlob blob;
  const PcdHeader header = readPcdBlob(path, &blob);
  const std::size_t n = blob.points;
  const double* vp = header.viewpoint;
  const Eigen::Vector4f origin(static_cast<float>(vp[0]), static_cast<float>(vp[1]), static_cast<float>(vp[2]), 0.0f);
  const Eigen::Quaternionf orientation(static_cast<float>(vp[3]), static_cast<float>(vp[4]), static_cast<float>(vp[5]),
                                       static_cast<float>(vp[6]));

  PointCloud cloud;
  cloud.width = static_cast<int>(header.width);
  cloud.height = static_cast<int>(header.height);
  cloud.points.resize(n);
  const PcdField* fx = blob.find("x");
  const PcdField* fy = blob.find("y");
  const PcdField* fz = blob.find("z");
  if (!fx || !fy || !fz) throw InputError(path + ": PCD has no x/y/z fields");
  const PcdField* frgb = blob.find("rgba");
  if (!frgb) frgb = blob.find("rgb");
  if (frgb && frgb->size != 4) frgb = nullptr;  // F, U or I of 4 bytes: a packed 0xRRGGBB
  const PcdField* fnx = blob.find("normal_x");
  const PcdField* fny = blob.find("normal_y");
  const PcdField* fnz = blob.find("normal_z");
  const bool normals = fnx && fny && fnz;
  if (frgb) cloud.rgb.resize(n);
  if (normals) cloud.normals.resize(n);
  int finite = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3f p(static_cast<float>(readScalar(fx->at(i), *fx)), static_cast<float>(readScalar(fy->at(i), *fy)),
                      static_cast<float>(readScalar(fz->at(i), *fz)));
    if (!p.allFinite())
      p.setConstant(kNaN);
    else
      ++finite;
    cloud.points[i] = p;
    if (frgb) {
      std::uint32_t packed;
      std::memcpy(&packed, frgb->at(i), 4);
      cloud.rgb[i] << static_cast<std::uint8_t>((packed >> 16) & 0xff), static_cast<std::uint8_t>((packed >> 8) & 0xff),
          static_cast<std::uint8_t>(packed & 0xff);
    }
    if (normals) {
      Eigen::Vector3f nv(static_cast<float>(readScalar(fnx->at(i), *fnx)),
                         static_cast<float>(readScalar(fny->at(i), *fny)),
                         static_cast<float>(readScalar(fnz->at(i), *fnz)));
      if (!nv.allFinite()) nv.setConstant(kNaN);
      cloud.normals[i] = nv;
    }
  }
  if (finite == 0) throw InputError(path + ": scan has no finite point (all " + std::to_string(n) + " are NaN/inf)");
  if (!origin.head<3>().allFinite() || !orientation.coeffs().allFinite() || orientation.norm() < 1e-6)
    throw InputError(path + ": PCD VIEWPOINT is not a valid pose");
  cloud.sensor_origin = origin.head<3>().cast<double>();
  cloud.sensor_orientation = orientation.cast<double>().normalized();
  // Files written by old PCL versions (e.g. PCL's own table_scene_mug_stereo_textured.pcd) carry
  // VIEWPOINT 0 0 0 0 1 0 0, a half turn about x that would put every point behind the sensor.
  // A scan cannot see behind itself: in that case the orientation is taken as the identity.
  if (shareInFront(cloud, cloud.sensor_orientation) < 0.05 &&
      shareInFront(cloud, Eigen::Quaterniond::Identity()) > 0.95)
    cloud.sensor_orientation = Eigen::Quaterniond::Identity();
  // An organized scan whose VIEWPOINT does not project its points onto their pixels was moved to
  // another frame without it (pcl::transformPointCloud keeps the cloud's sensor pose as it was):
  // its pixel grid still fixes the camera, found by resection. Every use of the sensor pose
  // (the supporting plane's up side, seen free space, the completion's visibility checks) needs
  // the true one.
  ResectedView resected;
  CameraIntrinsics stated;
  const bool resect = cloud.organized() && !estimateIntrinsics(cloud, &stated) && resectOrganizedView(cloud, &resected);
  if (resect) {
    cloud.sensor_origin = resected.origin_W;
    cloud.sensor_orientation = resected.R_WS;
  }
  // Point budget, part 2: a big unorganized cloud is voxel-downsampled (voxel_budget.hpp).
  if (info) {
    *info = ScanLoadInfo{n, n, 0.0};
    info->viewpoint_resected = resect;
    info->viewpoint_rms_px = resect ? resected.rms_px : 0.0;
  }
  if (budget.max_points > 0 && !cloud.organized() && n > budget.max_points)
    detail::voxelDownsampleToBudget(cloud, budget.max_points, info);
  return cloud;
}

std::vector<std::uint32_t> loadPcdLabels(const std::string& path, const std::string& field) {
  PcdBlob blob;
  readPcdBlob(path, &blob);
  const std::size_t n = blob.points;
  const PcdField* f = blob.find(field);
  if (!f) throw InputError(path + ": PCD has no '" + field + "' field");
  if (f->type == 'F' || f->size > 4) throw InputError(path + ": PCD field '" + field + "' is not an integer field");
  std::vector<std::uint32_t> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t v = 0;
    std::memcpy(&v, f->at(i), static_cast<std::size_t>(f->size));
    out[i] = v;
  }
  return out;
}

PointCloud loadDepthPng(const std::string& path, const CameraIntrinsics& k, double depth_scale_m) {
  std::ifstream probe(path, std::ios::binary);
  if (!probe) throw InputError(path + ": cannot open depth image");
  probe.close();
  if (!(depth_scale_m > 0) || !std::isfinite(depth_scale_m)) throw InputError(path + ": depth scale must be > 0");
  // libpng, not OpenCV's imgcodecs: see geometry/png.hpp (process start-up cost of GDAL).
  const PngImage depth = decodePng(readFile(path), path);
  if (depth.channels != 1 || depth.bit_depth != 16)
    throw InputError(path + ": expected a 16-bit single-channel depth PNG, found " + std::to_string(depth.channels) +
                     " channel(s) of " + std::to_string(depth.bit_depth) + "-bit");
  if ((k.width > 0 && depth.width != k.width) || (k.height > 0 && depth.height != k.height))
    throw InputError(path + ": depth image is " + std::to_string(depth.width) + "x" + std::to_string(depth.height) +
                     " but the intrinsics say " + std::to_string(k.width) + "x" + std::to_string(k.height));
  // A lens-distorted image goes onto its pinhole grid first: the back-projection below, the
  // resection and every seen-free-space test assume a pinhole camera.
  std::vector<std::uint16_t> undistorted;
  if (k.distorted()) {
    try {
      undistorted = undistortDepthImage(depth.samples, depth.width, depth.height, k);
    } catch (const InputError& e) {
      throw InputError(path + ": " + e.what());
    }
  }
  const std::vector<std::uint16_t>& samples = k.distorted() ? undistorted : depth.samples;
  PointCloud cloud;
  cloud.width = depth.width;
  cloud.height = depth.height;
  cloud.points.assign(static_cast<std::size_t>(depth.width) * depth.height, Eigen::Vector3f::Constant(kNaN));
  int finite = 0;
  for (int v = 0; v < depth.height; ++v) {
    const std::uint16_t* row = samples.data() + static_cast<std::size_t>(v) * depth.width;
    for (int u = 0; u < depth.width; ++u) {
      if (row[u] == 0) continue;
      const double z = row[u] * depth_scale_m;
      cloud.points[static_cast<std::size_t>(v) * depth.width + u] = Eigen::Vector3f(
          static_cast<float>((u - k.cx) * z / k.fx), static_cast<float>((v - k.cy) * z / k.fy), static_cast<float>(z));
      ++finite;
    }
  }
  if (finite == 0) throw InputError(path + ": depth image has no valid depth (all pixels are 0)");
  return cloud;
}

namespace {
std::string extensionOf(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return lower(path.substr(dot + 1));
}
}  // namespace

bool isDepthImagePath(const std::string& path) { return extensionOf(path) == "png"; }

PointCloud loadScan(const std::string& path, const std::string& intrinsics_path, double depth_units_per_m) {
  return loadScan(path, intrinsics_path, ScanLoadOptions{}, nullptr, depth_units_per_m);
}

PointCloud loadScan(const std::string& path, const std::string& intrinsics_path, const ScanLoadOptions& budget,
                    ScanLoadInfo* info, double depth_units_per_m) {
  const std::string ext = extensionOf(path);
  if (ext == "pcd") return loadPcd(path, budget, info);
  if (ext == "png") {
    if (intrinsics_path.empty())
      throw InputError(path + ": a depth PNG needs a camera intrinsics file (fx fy cx cy: YAML, JSON or OpenCV YAML)",
                       "intrinsics_path");
    if (!(depth_units_per_m > 0) || !std::isfinite(depth_units_per_m))
      throw InputError(path + ": depth scale must be a finite number > 0 (units per metre)", "depth_units_per_m");
    PointCloud cloud = loadDepthPng(path, loadIntrinsics(intrinsics_path), 1.0 / depth_units_per_m);
    if (info) *info = ScanLoadInfo{cloud.size(), cloud.size(), 0.0};
    return cloud;
  }
  if (ext == "ply") {
    PointCloud cloud = loadPlyPoints(path);
    const std::size_t n = cloud.size();
    // A PLY carries no sensor pose: the sensor is at the origin, looking along +z (a camera's
    // optical frame), or along -z with +y up (the half turn about x that Open3D's and the
    // OpenGL convention apply), whichever has the points in front of it.
    if (shareInFront(cloud, Eigen::Quaterniond::Identity()) < 0.05)
      cloud.sensor_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
    if (info) *info = ScanLoadInfo{n, n, 0.0};
    if (budget.max_points > 0 && n > budget.max_points) detail::voxelDownsampleToBudget(cloud, budget.max_points, info);
    return cloud;
  }
  throw InputError(path + ": unknown scan format (expected .pcd, a .ply point cloud or a 16-bit depth .png)");
}

namespace {

// The header of writePcd and writeLabelledPcd, up to and including "DATA binary".
std::string pcdHeader(const PointCloud& cloud, const std::string& comment, const char* fields) {
  std::ostringstream os;
  os << "# .PCD v0.7 - Point Cloud Data file format\n";
  std::istringstream cs(comment);
  for (std::string line; std::getline(cs, line);) os << "# " << line << "\n";
  const Eigen::Quaterniond q = cloud.sensor_orientation.normalized();
  os.precision(17);
  os << "VERSION 0.7\n"
     << fields << "WIDTH " << cloud.width << "\nHEIGHT " << cloud.height << "\nVIEWPOINT " << cloud.sensor_origin.x()
     << " " << cloud.sensor_origin.y() << " " << cloud.sensor_origin.z() << " " << q.w() << " " << q.x() << " " << q.y()
     << " " << q.z() << "\nPOINTS " << cloud.points.size() << "\nDATA binary\n";
  return os.str();
}

std::uint32_t packRgb(const Eigen::Matrix<std::uint8_t, 3, 1>& c) {
  return (static_cast<std::uint32_t>(c[0]) << 16) | (static_cast<std::uint32_t>(c[1]) << 8) | c[2];
}

void checkCloudToWrite(const std::string& path, const PointCloud& cloud) {
  if (cloud.points.empty()) throw InputError(path + ": refusing to write an empty cloud");
  if (static_cast<std::size_t>(cloud.width) * cloud.height != cloud.points.size())
    throw InputError(path + ": cloud width*height != number of points");
  if (!cloud.rgb.empty() && cloud.rgb.size() != cloud.points.size())
    throw InputError(path + ": rgb size differs from points");
}

}  // namespace

void writePcd(const std::string& path, const PointCloud& cloud, const std::string& comment) {
  checkCloudToWrite(path, cloud);
  const bool rgb = !cloud.rgb.empty();
  std::string out = pcdHeader(cloud, comment,
                              rgb ? "FIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                                  : "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n");
  const std::size_t step = rgb ? 16 : 12;
  const std::size_t head = out.size();
  out.resize(head + step * cloud.points.size());
  char* dst = &out[head];
  for (std::size_t i = 0; i < cloud.points.size(); ++i, dst += step) {
    std::memcpy(dst, cloud.points[i].data(), 12);
    if (rgb) {
      const std::uint32_t packed = packRgb(cloud.rgb[i]);
      std::memcpy(dst + 12, &packed, 4);
    }
  }
  writeFileAtomic(path, out);
}

void writeLabelledPcd(const std::string& path, const PointCloud& cloud, const std::vector<std::uint32_t>& labels,
                      const std::string& comment) {
  checkCloudToWrite(path, cloud);
  if (labels.size() != cloud.points.size()) throw InputError(path + ": label count differs from points");
  std::string out =
      pcdHeader(cloud, comment, "FIELDS label x y z rgba\nSIZE 4 4 4 4 4\nTYPE U F F F U\nCOUNT 1 1 1 1 1\n");
  const std::size_t step = 20;
  const std::size_t head = out.size();
  out.resize(head + step * cloud.points.size());
  char* dst = &out[head];
  for (std::size_t i = 0; i < cloud.points.size(); ++i, dst += step) {
    const std::uint32_t rgba = 0xff000000u | (cloud.rgb.empty() ? 0u : packRgb(cloud.rgb[i]));
    std::memcpy(dst, &labels[i], 4);
    std::memcpy(dst + 4, cloud.points[i].data(), 12);
    std::memcpy(dst + 16, &rgba, 4);
  }
  writeFileAtomic(path, out);
}

}  // namespace raygrasp

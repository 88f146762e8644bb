#include "mesh_header_check.hpp"

#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp::detail {
namespace {

std::uintmax_t fileSize(std::ifstream& in) {
  in.seekg(0, std::ios::end);
  const auto end = in.tellg();
  in.seekg(0);
  return end < 0 ? 0 : static_cast<std::uintmax_t>(end);
}

int plyTypeBytes(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 1;
}

void refuse(const std::string& path, const std::string& what, double declared, std::uintmax_t size) {
  std::ostringstream os;
  os << path << ": header declares " << what << " (at least " << static_cast<std::uintmax_t>(declared)
     << " bytes) but the file holds only " << size << " bytes (truncated or lying header)";
  throw InputError(os.str());
}

void checkPly(std::ifstream& in, const std::string& path, std::uintmax_t size) {
  std::string line;
  bool binary = false;
  double min_bytes = 0.0, element_bytes = 0.0, count = 0.0;
  std::string summary;
  auto close_element = [&] { min_bytes += count * (binary ? element_bytes : 2.0); };
  for (int n = 0; n < 10000 && std::getline(in, line); ++n) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") {
      std::string f;
      ls >> f;
      binary = f.rfind("binary", 0) == 0;
    } else if (key == "element") {
      close_element();
      std::string name;
      ls >> name >> count;
      if (!ls || count < 0) throw InputError(path + ": malformed PLY element line '" + line + "'");
      element_bytes = 0.0;
      summary += (summary.empty() ? "" : ", ") + std::to_string(static_cast<std::uintmax_t>(count)) + " " + name;
    } else if (key == "property") {
      std::string type;
      ls >> type;
      // A list costs at least its count field (an empty list).
      element_bytes += type == "list" ? (ls >> type, plyTypeBytes(type)) : plyTypeBytes(type);
    } else if (key == "end_header") {
      close_element();
      if (min_bytes > static_cast<double>(size)) refuse(path, summary, min_bytes, size);
      return;
    }
  }
  throw InputError(path + ": PLY header has no end_header line (truncated or not a PLY file)");
}

// Assimp's OFF reader clamps an out-of-range face index to the last vertex and accepts a file
// with fewer faces than its header declares, so a broken file would load as a different mesh:
// the body is checked line by line here (ASCII OFF, one vertex or face per line, '#' comments).
void checkOffBody(std::ifstream& in, const std::string& path, std::uintmax_t nv, std::uintmax_t nf) {
  std::string line;
  auto next = [&](std::istringstream* ls) {
    while (std::getline(in, line)) {
      const auto first = line.find_first_not_of(" \t\r");
      if (first == std::string::npos || line[first] == '#') continue;
      ls->clear();
      ls->str(line);
      return true;
    }
    return false;
  };
  auto lying = [&](const std::string& what) {
    std::ostringstream os;
    os << path << ": header declares " << nv << " vertices, " << nf << " faces but " << what
       << " (truncated or lying header)";
    throw InputError(os.str());
  };
  std::istringstream ls;
  for (std::uintmax_t i = 0; i < nv; ++i) {
    double x, y, z;
    if (!next(&ls)) lying("the file ends after " + std::to_string(i) + " vertices");
    if (!(ls >> x >> y >> z)) {
      std::ostringstream os;
      os << path << ": OFF vertex " << i << " is not three numbers: '" << line.substr(0, 80) << "'";
      throw InputError(os.str());
    }
  }
  for (std::uintmax_t f = 0; f < nf; ++f) {
    if (!next(&ls)) lying("the file ends after " + std::to_string(f) + " faces");
    long long k = -1;
    if (!(ls >> k) || k < 1 || k > 1000) {
      std::ostringstream os;
      os << path << ": OFF face " << f << " does not start with a vertex count in 1..1000: '" << line.substr(0, 80) << "'";
      throw InputError(os.str());
    }
    for (long long j = 0; j < k; ++j) {
      long long idx = -1;
      if (!(ls >> idx) || idx < 0 || static_cast<std::uintmax_t>(idx) >= nv) {
        std::ostringstream os;
        os << path << ": OFF face " << f << " has a missing or out-of-range vertex index (expected " << k
           << " indices in 0.." << (nv == 0 ? 0 : nv - 1) << "): '" << line.substr(0, 80) << "'";
        throw InputError(os.str());
      }
    }
  }
}

void checkOff(std::ifstream& in, const std::string& path, std::uintmax_t size) {
  std::string line;
  std::getline(in, line);  // "OFF" (possibly followed by the counts)
  std::istringstream first(line.substr(line.find("OFF") + 3));
  double nv = -1, nf = -1;
  if (!(first >> nv >> nf)) {
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream ls(line);
      if (!(ls >> nv >> nf)) return;  // let the parser report it
      break;
    }
  }
  if (nv < 0 || nf < 0) return;
  // "x y z\n" is at least 6 bytes, "3 a b c\n" at least 8.
  const double min_bytes = nv * 6.0 + nf * 8.0;
  if (min_bytes > static_cast<double>(size))
    refuse(path, std::to_string(static_cast<std::uintmax_t>(nv)) + " vertices, " +
                     std::to_string(static_cast<std::uintmax_t>(nf)) + " faces",
           min_bytes, size);
  checkOffBody(in, path, static_cast<std::uintmax_t>(nv), static_cast<std::uintmax_t>(nf));
}

}  // namespace

void checkMeshHeaderSizes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // the loader reports unreadable files
  const std::uintmax_t size = fileSize(in);
  char magic[4] = {0, 0, 0, 0};
  in.read(magic, 3);
  in.seekg(0);
  const std::string head(magic, 3);
  if (head == "ply") checkPly(in, path, size);
  else if (head == "OFF" || head == "COF" || head == "NOF") checkOff(in, path, size);
}

}  // namespace raygrasp::detail

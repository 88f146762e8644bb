#include "mesh_header_check.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp::detail {
namespace {

std::uintmax_t fileSize(std::ifstream& in) {
  in.seekg(0, std::ios::end);
  const auto end = in.tellg();
  in.seekg(0);
  return end < 0 ? 0 : static_cast<std::uintmax_t>(end);
}

// An unknown type counts as one byte here: the bound on the data's size stays a lower bound.
int plyTypeBytes(const std::string& t) { return std::max(1, plyScalarBytes(t)); }

void refuse(const std::string& path, const std::string& what, double declared, std::uintmax_t size) {
  std::ostringstream os;
  os << path << ": header declares " << what << " (at least " << static_cast<std::uintmax_t>(declared)
     << " bytes) but the file holds only " << size << " bytes (truncated or lying header)";
  throw InputError(os.str());
}

std::string plural(const std::string& element) {
  if (element == "vertex") return "vertices";
  if (element == "face") return "faces";
  return element + " elements";
}

std::string excerpt(const std::string& line) {
  std::string s = line.substr(0, 60);
  for (char& c : s)
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  return s + (line.size() > 60 ? "..." : "");
}

bool isNumber(const std::string& token) {
  if (token.empty()) return false;
  errno = 0;
  char* end = nullptr;
  (void)std::strtod(token.c_str(), &end);
  return end == token.c_str() + token.size();
}

bool isCount(const std::string& token, std::uintmax_t* value) {
  if (token.empty() || token.size() > 12) return false;
  std::uintmax_t v = 0;
  for (char c : token) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    v = v * 10 + static_cast<std::uintmax_t>(c - '0');
  }
  *value = v;
  return true;
}

struct PlyProperty {
  bool list = false;
};
struct PlyElement {
  std::string name;
  std::uintmax_t count = 0;
  std::vector<PlyProperty> properties;
};

// ASCII PLY: Assimp reads one element record per line; a record that does not match its
// properties, or a file that ends early, would load as a different mesh (missing vertices read as
// zeros). Every record is checked, so a lying count says so instead of "flat" or "degenerate".
void checkPlyAsciiBody(std::ifstream& in, const std::string& path, const std::vector<PlyElement>& elements) {
  std::string line;
  std::uintmax_t line_no = 0;
  auto next = [&] {
    while (std::getline(in, line)) {
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.find_first_not_of(" \t") != std::string::npos) return true;
    }
    return false;
  };
  for (const PlyElement& e : elements) {
    for (std::uintmax_t i = 0; i < e.count; ++i) {
      std::ostringstream os;
      os << path << ": truncated or lying PLY header: expected " << e.count << " " << plural(e.name) << ", found " << i;
      if (!next()) throw InputError(os.str() + " (the file ends there)");
      std::istringstream ls(line);
      const std::vector<std::string> tok{std::istream_iterator<std::string>(ls), std::istream_iterator<std::string>()};
      std::size_t k = 0;
      bool ok = true;
      for (const PlyProperty& p : e.properties) {
        if (!ok) break;
        std::uintmax_t n = 1;
        if (p.list) ok = k < tok.size() && isCount(tok[k++], &n) && n <= 100000;
        for (std::uintmax_t j = 0; ok && j < n; ++j) ok = k < tok.size() && isNumber(tok[k++]);
      }
      if (!ok || k != tok.size())
        throw InputError(os.str() + " (data line " + std::to_string(line_no) + " '" + excerpt(line) + "' is not a " +
                         e.name + " record of " + std::to_string(e.properties.size()) + " properties)");
    }
  }
}

void checkPly(std::ifstream& in, const std::string& path, std::uintmax_t size) {
  std::string line;
  bool binary = false;
  std::vector<PlyElement> elements;
  double min_bytes = 0.0, element_bytes = 0.0;
  std::string summary;
  auto close_element = [&] {
    if (!elements.empty()) min_bytes += static_cast<double>(elements.back().count) * (binary ? element_bytes : 2.0);
  };
  for (int n = 0; n < 10000 && std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "format") {
      std::string f;
      ls >> f;
      binary = f.rfind("binary", 0) == 0;
    } else if (key == "element") {
      close_element();
      PlyElement e;
      std::string count;
      ls >> e.name >> count;
      if (!ls || !isCount(count, &e.count))
        throw InputError(path + ": malformed PLY element line '" + excerpt(line) + "'");
      element_bytes = 0.0;
      summary += (summary.empty() ? "" : ", ") + std::to_string(e.count) + " " + e.name;
      elements.push_back(e);
    } else if (key == "property") {
      if (elements.empty()) throw InputError(path + ": PLY property before any element: '" + excerpt(line) + "'");
      std::string type;
      ls >> type;
      const bool list = type == "list";
      // A list costs at least its count field (an empty list).
      element_bytes += list ? (ls >> type, plyTypeBytes(type)) : plyTypeBytes(type);
      elements.back().properties.push_back({list});
    } else if (key == "end_header") {
      close_element();
      if (min_bytes > static_cast<double>(size)) refuse(path, summary, min_bytes, size);
      if (!binary) checkPlyAsciiBody(in, path, elements);
      return;
    }
  }
  throw InputError(path + ": PLY header has no end_header line (truncated or not a PLY file)");
}

// OFF as Assimp 5.2 reads it (OFFLoader.cpp): an optional [ST][C][N][4][n]OFF keyword (the
// counts alone are allowed too), the three counts (comments and line breaks between tokens are
// skipped), then one vertex per line and one face per line, blank lines skipped but not comments.
// Assimp clamps an out-of-range index to the last vertex, silently drops faces of 0 or more than
// 9 corners, accepts fewer vertex lines than declared, and crashed (fuzz_mesh, SEGV) on a
// headerless file whose faces it dropped: so the whole body is checked the same way here.
class OffReader {
 public:
  OffReader(std::string text, std::string path) : s_(std::move(text)), path_(std::move(path)) {
    const auto nul = s_.find('\0');  // Assimp's buffer ends at the first NUL
    if (nul != std::string::npos) s_.resize(nul);
  }

  void check(std::uintmax_t size) {
    nextToken();
    std::size_t p = pos_;
    if (s_.compare(p, 2, "ST") == 0) p += 2;
    if (p < s_.size() && s_[p] == 'C') ++p;
    if (p < s_.size() && s_[p] == 'N') ++p;
    if (p < s_.size() && s_[p] == '4') ++p;
    const bool dimension = p < s_.size() && s_[p] == 'n';
    if (dimension) ++p;
    if (s_.compare(p, 3, "OFF") == 0) {
      pos_ = p + 3;
      if (dimension) fail("nOFF (vertices of a declared dimension) is not supported");
    } else if (p != pos_) {
      fail("expected the OFF keyword, found '" + excerpt(s_.substr(pos_, 20)) + "'");
    }
    const std::uintmax_t nv = count("vertex count"), nf = count("face count");
    (void)count("edge count");
    nextToken();
    // "x y z\n" is at least 6 bytes, "3 a b c\n" at least 8.
    const double min_bytes = static_cast<double>(nv) * 6.0 + static_cast<double>(nf) * 8.0;
    if (min_bytes > static_cast<double>(size))
      refuse(path_, std::to_string(nv) + " vertices, " + std::to_string(nf) + " faces", min_bytes, size);
    if (nv == 0 || nf == 0) fail("declares no vertices or no faces");
    std::string line;
    for (std::uintmax_t i = 0; i < nv; ++i) {
      if (!nextLine(&line)) lying(nv, nf, "the file ends after " + std::to_string(i) + " vertices");
      std::istringstream ls(line);
      std::string x, y, z;
      if (!(ls >> x >> y >> z) || !isNumber(x) || !isNumber(y) || !isNumber(z))
        fail("vertex " + std::to_string(i) + " is not three numbers: '" + excerpt(line) + "'");
    }
    for (std::uintmax_t f = 0; f < nf; ++f) {
      if (!nextLine(&line)) lying(nv, nf, "the file ends after " + std::to_string(f) + " faces");
      std::istringstream ls(line);
      std::string tok;
      std::uintmax_t k = 0;
      if (!(ls >> tok) || !isCount(tok, &k) || k < 1 || k > 9)
        fail("face " + std::to_string(f) + " does not start with a corner count in 1..9: '" + excerpt(line) + "'");
      for (std::uintmax_t j = 0; j < k; ++j) {
        std::uintmax_t idx = 0;
        if (!(ls >> tok) || !isCount(tok, &idx) || idx >= nv)
          fail("face " + std::to_string(f) + " has a missing or out-of-range vertex index (expected " +
               std::to_string(k) + " indices in 0.." + std::to_string(nv - 1) + "): '" + excerpt(line) + "'");
      }
    }
  }

 private:
  static bool lineEnd(char c) { return c == '\n' || c == '\r' || c == '\f'; }
  static bool space(char c) { return c == ' ' || c == '\t'; }

  [[noreturn]] void fail(const std::string& what) const { throw InputError(path_ + ": OFF " + what); }
  [[noreturn]] void lying(std::uintmax_t nv, std::uintmax_t nf, const std::string& what) const {
    throw InputError(path_ + ": header declares " + std::to_string(nv) + " vertices, " + std::to_string(nf) +
                     " faces but " + what + " (truncated or lying header)");
  }

  // Skips blanks, line ends and '#' comment lines.
  void nextToken() {
    for (;;) {
      while (pos_ < s_.size() && (space(s_[pos_]) || lineEnd(s_[pos_]))) ++pos_;
      if (pos_ < s_.size() && s_[pos_] == '#') {
        while (pos_ < s_.size() && !lineEnd(s_[pos_])) ++pos_;
        continue;
      }
      return;
    }
  }

  std::uintmax_t count(const char* what) {
    nextToken();
    const std::size_t start = pos_;
    while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    std::uintmax_t v = 0;
    const bool end_ok = pos_ == s_.size() || space(s_[pos_]) || lineEnd(s_[pos_]) || s_[pos_] == '#';
    if (!end_ok || !isCount(s_.substr(start, pos_ - start), &v) || v > 0xffffffffu)
      fail(std::string("header: expected the ") + what + " (a whole number), found '" + excerpt(s_.substr(start, 20)) +
           "'");
    return v;
  }

  // Assimp's GetNextLine: a line of at most 4095 characters, then every following line end.
  bool nextLine(std::string* line) {
    if (pos_ >= s_.size()) return false;
    const std::size_t start = pos_;
    while (pos_ < s_.size() && !lineEnd(s_[pos_])) ++pos_;
    if (pos_ - start >= 4096) fail("line longer than 4095 characters");
    line->assign(s_, start, pos_ - start);
    while (pos_ < s_.size() && lineEnd(s_[pos_])) ++pos_;
    return true;
  }

  std::string s_, path_;
  std::size_t pos_ = 0;
};

bool endsWithOff(const std::string& path) {
  if (path.size() < 4) return false;
  std::string ext = path.substr(path.size() - 4);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".off";
}

}  // namespace

int plyScalarBytes(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

void checkMeshHeaderSizes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return;  // the loader reports unreadable files
  const std::uintmax_t size = fileSize(in);
  char magic[4] = {0, 0, 0, 0};
  in.read(magic, 3);
  in.seekg(0);
  const std::string head(magic, 3);
  std::string lower = head;
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (lower == "ply") {
    // The magic line is exactly "ply". Assimp takes any case and then never returns on such a
    // header (fuzz_mesh: "pLy", an ascii body).
    std::string first;
    std::getline(in, first);
    if (!first.empty() && first.back() == '\r') first.pop_back();
    if (first != "ply")
      throw InputError(path + ": a PLY file begins with the line 'ply', found '" + excerpt(first) + "'");
    in.seekg(0);
    checkPly(in, path, size);
  } else if (endsWithOff(path) || head == "OFF" || head == "COF" || head == "NOF" || head == "STO" || head == "4OF") {
    // The whole file, as Assimp reads it too (mesh files are small next to what it allocates).
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    OffReader(std::move(text), path).check(size);
  }
}

}  // namespace raygrasp::detail

#pragma once
// The built-in hand files (hand/data/*), embedded at configure time (see hand/CMakeLists.txt).
#include <cstddef>
#include <string>
#include <vector>

namespace raygrasp::detail {

struct EmbeddedFile {
  const char* name;     ///< path below hand/data/, e.g. "dlr4.yaml", "franka_description/meshes/collision/hand.stl"
  const char* content;  ///< whole file (binary files may hold NUL bytes: use size)
  std::size_t size;     ///< bytes in content
};

const std::vector<EmbeddedFile>& embeddedHandFiles();

}  // namespace raygrasp::detail

#pragma once
// The built-in hand files (hand/data/*), embedded at configure time (see hand/CMakeLists.txt).
#include <string>
#include <vector>

namespace raygrasp::detail {

struct EmbeddedFile {
  const char* name;     ///< file name, e.g. "dlr4.yaml"
  const char* content;  ///< whole file
};

const std::vector<EmbeddedFile>& embeddedHandFiles();

}  // namespace raygrasp::detail

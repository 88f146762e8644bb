#pragma once
#include <string>

namespace raygrasp {

/// Writes `content` to `path` atomically: a temporary file in the same folder, flushed, then
/// renamed over `path`. A reader never sees a partly written file; on failure nothing is left
/// behind and InputError names the path and the reason (e.g. unwritable folder).
void writeFileAtomic(const std::string& path, const std::string& content);

/// Reads a whole file; InputError if it cannot be opened or read.
std::string readFile(const std::string& path);

}  // namespace raygrasp

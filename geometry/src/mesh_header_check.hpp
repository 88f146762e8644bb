#pragma once
#include <string>

namespace raygrasp::detail {

/// Refuses (InputError) PLY and OFF files whose header declares more elements than the file can
/// hold, before Assimp would try to allocate or parse them (a lying header otherwise means a
/// multi-gigabyte allocation or a minutes-long parse). Other formats pass through.
void checkMeshHeaderSizes(const std::string& path);

}  // namespace raygrasp::detail

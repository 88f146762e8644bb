#pragma once
#include <string>

namespace raygrasp::detail {

/// Refuses (InputError) PLY and OFF files whose header declares more elements than the file can
/// hold, before Assimp would try to allocate or parse them (a lying header otherwise means a
/// multi-gigabyte allocation or a minutes-long parse). Other formats pass through.
void checkMeshHeaderSizes(const std::string& path);

/// Bytes of one PLY scalar property of type `type` ("float", "uchar", "int32", ...); 0 for a
/// type PLY does not define.
int plyScalarBytes(const std::string& type);

}  // namespace raygrasp::detail

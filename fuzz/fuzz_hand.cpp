// Fuzzes the hand description reader: the input is split at the first NUL byte into a YAML
// sidecar and the URDF it names.
#include <algorithm>

#include "fuzz_common.hpp"
#include "raygrasp/hand/hand_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const uint8_t* nul = std::find(data, data + size, uint8_t{0});
  const size_t yaml_size = static_cast<size_t>(nul - data);
  const std::string urdf = raygrasp::fuzz::writeInput(nul == data + size ? nul : nul + 1,
                                                      nul == data + size ? 0 : size - yaml_size - 1, ".urdf");
  // The YAML names "hand.urdf" relative to itself; keep both in one folder.
  const std::string dir = "/tmp/rg_fuzz_hand_" + std::to_string(::getpid());
  std::string cmd_dir = dir;
  ::mkdir(cmd_dir.c_str(), 0755);
  std::rename(urdf.c_str(), (dir + "/hand.urdf").c_str());
  const std::string yaml = dir + "/hand.yaml";
  std::ofstream(yaml, std::ios::binary).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(yaml_size));
  raygrasp::fuzz::expectOnlyInputErrors([&] { (void)raygrasp::HandModel::fromFile(yaml); });
  return 0;
}

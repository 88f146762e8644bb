#pragma once
// A test hand for the power-grasp path (issue 14): the shipped three_finger with its inner
// flexion joints' zero turned to straight up along the approach (the BH8-282's zero lies across
// the palm, three_finger.yaml), so the open fingertips lean inwards by the outer joints' 40 deg
// offset, ~28 mm apart: its pads close round no section wider than ~24 mm, and a wider section
// can only be held by palm and finger links. Writes the hand's YAML and URDF into `dir` and
// returns the YAML's path (HandModel::load / --hand take it).
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace raygrasp::test {

inline std::string writeLeaningThreeFinger(const std::filesystem::path& dir) {
  auto read = [](const std::string& file) {
    std::ifstream in(std::string(RAYGRASP_SOURCE_DIR) + "/hand/data/" + file);
    if (!in) throw std::runtime_error("cannot read hand/data/" + file);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  std::string urdf = read("three_finger.urdf");
  const std::string pitched = " rpy=\"0 1.48352986 ";
  int turned = 0;
  for (std::size_t at = urdf.find(pitched); at != std::string::npos; at = urdf.find(pitched, at), ++turned)
    urdf.replace(at, pitched.size(), " rpy=\"0 0 ");
  if (turned != 3) throw std::runtime_error("three_finger.urdf: expected 3 pitched inner joints");
  std::string yaml = read("three_finger.yaml");
  yaml = yaml.substr(0, yaml.find("\npreshapes:")) +
         "\npreshapes:\n"
         "  - {name: cylindrical, joints: {finger1_spread: 0.0, finger2_spread: 0.0}}\n"
         "  - {name: spherical, joints: {finger1_spread: 1.0472, finger2_spread: 1.0472}}\n"
         "  - {name: wide, joints: {finger1_spread: 1.5708, finger2_spread: 1.5708}}\n";
  const std::string name_line = "name: three_finger";
  yaml.replace(yaml.find(name_line), name_line.size(), "name: leaning_three_finger");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "leaning_three_finger.urdf") << urdf;
  const std::string urdf_line = "urdf: three_finger.urdf";
  yaml.replace(yaml.find(urdf_line), urdf_line.size(), "urdf: leaning_three_finger.urdf");
  const std::filesystem::path yaml_path = dir / "leaning_three_finger.yaml";
  std::ofstream(yaml_path) << yaml;
  return yaml_path.string();
}

}  // namespace raygrasp::test

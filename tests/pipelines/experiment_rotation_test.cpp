// raygrasp experiment rotation (paper Fig. 4): files, the CSV's content against the certified
// interval (inscribed pyramids can only lose quality), the symmetry period, determinism, bad input.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "pipelines/cli_runner.hpp"

namespace raygrasp {
namespace {

using test::runCli;
using test::slurp;

std::string tmpDir(const std::string& name) {
  const std::string d = "/tmp/rg_rotation_" + std::to_string(::getpid()) + "_" + name;
  std::filesystem::remove_all(d);
  return d;
}

std::vector<std::vector<std::string>> readCsv(const std::string& path) {
  std::istringstream in(slurp(path));
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

TEST(ExperimentRotation, WritesCsvPngJsonConsistentWithTheCertifiedInterval) {
  const std::string dir = tmpDir("ok");
  const auto r = runCli({"experiment", "rotation", "--grasps", "2", "--steps", "6", "--out", dir});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = readCsv(dir + "/rotation.csv");
  ASSERT_EQ(rows.size(), 1u + 2 * 2 * 6);
  EXPECT_EQ(rows[0][0], "grasp");
  EXPECT_EQ(rows[0][5], "linearized_q1");
  std::map<std::pair<int, int>, std::vector<double>> by;  // (grasp, edges) -> values
  for (size_t i = 1; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 9u);
    const int g = std::stoi(rows[i][0]), k = std::stoi(rows[i][1]), step = std::stoi(rows[i][2]);
    const double rot = std::stod(rows[i][3]), lin = std::stod(rows[i][5]);
    const double lower = std::stod(rows[i][6]), upper = std::stod(rows[i][7]);
    EXPECT_TRUE(k == 4 || k == 8);
    // Steps cover one symmetry period 2 pi / k.
    EXPECT_NEAR(rot, 2 * M_PI / k * step / 6.0, 1e-8);
    EXPECT_GE(lower, 0.05);  // --min-quality default
    EXPECT_LE(lower, upper);
    // An inscribed pyramid lies inside the exact cone: never above the certified upper bound.
    EXPECT_LE(lin, upper * (1 + 1e-9)) << "grasp " << g << " edges " << k;
    EXPECT_GE(lin, 0.0);
    by[{g, k}].push_back(lin);
  }
  EXPECT_EQ(by.size(), 4u);
  // The linearised value really depends on the rotation (the point of Fig. 4).
  for (const auto& [key, v] : by) {
    EXPECT_GT(*std::max_element(v.begin(), v.end()) - *std::min_element(v.begin(), v.end()), 0.0)
        << "grasp " << key.first << " edges " << key.second;
  }
  const std::string png = slurp(dir + "/rotation.png");
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const auto j = nlohmann::json::parse(slurp(dir + "/rotation.json"));
  EXPECT_EQ(j["grasps"].get<int>(), 2);
  for (const auto& item : j["results"]) {
    const double exact = item["certified"]["value"].get<double>();
    for (const char* k : {"4_edges", "8_edges"}) {
      EXPECT_LE(item[k]["min"].get<double>(), item[k]["max"].get<double>());
      EXPECT_LE(item[k]["max"].get<double>(), item["certified"]["upper"].get<double>() * (1 + 1e-9));
      EXPECT_NEAR(item[k]["spread_relative"].get<double>(),
                  (item[k]["max"].get<double>() - item[k]["min"].get<double>()) / exact, 1e-9);
    }
  }
  // Seeded: the same command gives the same table.
  const std::string dir2 = tmpDir("again");
  ASSERT_EQ(runCli({"experiment", "rotation", "--grasps", "2", "--steps", "6", "--out", dir2}).exit_code, 0);
  EXPECT_EQ(slurp(dir + "/rotation.csv"), slurp(dir2 + "/rotation.csv"));
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(dir2);
}

TEST(ExperimentRotation, BadInputExits2WithOneLine) {
  const std::string dir = tmpDir("bad");
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"experiment", "rotation", "--steps", "1", "--out", dir},
        {"experiment", "rotation", "--grasps", "0", "--out", dir},
        {"experiment", "rotation", "--friction", "-1", "--out", dir},
        {"experiment", "rotation"},
        {"experiment", "rotation", "--out", "/proc/rg_cannot_write_here"}}) {
    const auto r = runCli(args);
    EXPECT_EQ(r.exit_code, 2) << args.back() << "\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/rotation.csv"));
}

}  // namespace
}  // namespace raygrasp

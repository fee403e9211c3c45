// The evovox command as a user runs it: exit codes, errors and machine-readable output.

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

namespace {

struct CliRun {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

CliRun run(const std::string& arguments) {
  const std::string command = std::string(EVOVOX_CLI_PATH) + " " + arguments + " 2>&1";
  CliRun result;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), buffer.size(), pipe)) result.output += buffer.data();
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

TEST(Cli, ModesOnTheDefaultBeam) {
  const CliRun r = run("modes --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output);
  EXPECT_EQ(doc["status"], "converged");
  EXPECT_EQ(doc["nodes"], 1301);
  EXPECT_EQ(doc["elements"], 400);
  ASSERT_EQ(doc["frequencies_hz"].size(), 10u);
  // All-stiff 40x10 beam of 1 mm voxels (checked against ccx in test_calculix at nu = 0).
  EXPECT_NEAR(doc["frequencies_hz"][0].get<double>(), 3056.6, 1.0);
}

TEST(Cli, SoftFillIsSlowerBySqrtTen) {
  const auto stiff = nlohmann::json::parse(run("modes --json --fill stiff").output);
  const auto soft = nlohmann::json::parse(run("modes --json --fill soft").output);
  for (int i = 0; i < 10; ++i) {
    EXPECT_NEAR(stiff["frequencies_hz"][i].get<double>() / soft["frequencies_hz"][i].get<double>(), std::sqrt(10.0), 1e-6);
  }
}

TEST(Cli, LayoutFileAnd3dShape) {
  const auto dir = std::filesystem::temp_directory_path() / "evovox_cli_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream out(dir / "l.json");
    out << R"({"size": [4, 2, 1], "voxel_size_m": 0.002, "layers": [["1212", "2121"]]})";
  }
  const CliRun r = run("modes --layout " + (dir / "l.json").string() + " --modes 3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(nlohmann::json::parse(r.output)["frequencies_hz"].size(), 3u);
  const CliRun three = run("modes --shape 6x3x2 --modes 4");
  EXPECT_EQ(three.exit_code, 0) << three.output;
  EXPECT_NE(three.output.find("H20"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(Cli, BadUsageExitsWithTwoAndSaysWhy) {
  const CliRun unknown_material = run("modes --fill gold");
  EXPECT_EQ(unknown_material.exit_code, 2);
  EXPECT_NE(unknown_material.output.find("--fill = 'gold'"), std::string::npos) << unknown_material.output;

  const CliRun bad_shape = run("modes --shape 40by10");
  EXPECT_EQ(bad_shape.exit_code, 2);
  EXPECT_NE(bad_shape.output.find("--shape"), std::string::npos) << bad_shape.output;

  const CliRun bad_face = run("modes --clamp left");
  EXPECT_EQ(bad_face.exit_code, 2);
  EXPECT_NE(bad_face.output.find("x-min"), std::string::npos) << bad_face.output;

  const CliRun no_file = run("modes --layout /nonexistent.json");
  EXPECT_EQ(no_file.exit_code, 2);

  const CliRun bad_library = run("modes --materials nowhere");
  EXPECT_EQ(bad_library.exit_code, 2);
  EXPECT_NE(bad_library.output.find("unknown material library"), std::string::npos) << bad_library.output;

  EXPECT_EQ(run("modes --modes 0").exit_code, 2);
  EXPECT_EQ(run("frobnicate").exit_code, 2);
  EXPECT_EQ(run("modes --help").exit_code, 0);
}

TEST(Cli, FreeFreeWithSkippedRigidModes) {
  const CliRun r = run("modes --clamp none --skip-rigid --json --modes 4");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto doc = nlohmann::json::parse(r.output);
  for (const auto& rigid : doc["rigid_body"]) EXPECT_FALSE(rigid.get<bool>());
  EXPECT_GT(doc["frequencies_hz"][0].get<double>(), 1000.0);
}

}  // namespace

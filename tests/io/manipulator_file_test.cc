// Good manipulator description files: every kind and form of the schema read into the values
// the test computes from the text itself.
#include "densik/io/manipulator_file.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace densik::io {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

ManipulatorFile Parse(const std::string& text) { return ParseManipulatorFile(text, "test.yaml"); }

void ExpectPose(const Pose2& pose, double x, double y, double theta) {
  EXPECT_NEAR(pose.x(), x, 1e-12);
  EXPECT_NEAR(pose.y(), y, 1e-12);
  EXPECT_NEAR(std::remainder(pose.theta() - theta, 2 * std::numbers::pi), 0.0, 1e-12);
}

TEST(ManipulatorFile, ReadsARevoluteArmWithItsBaseAndScaledDefaults) {
  const ManipulatorFile file = Parse(R"(
name: arm
base: {x: 1.5, y: -2, theta: 0.5}
modules:
  - kind: revolute
    length: 0.5
    angles: [-0.4, 0, 0.4]
    repeat: 3
)");
  const Manipulator& arm = file.arm.manipulator;
  EXPECT_EQ(arm.name(), "arm");
  EXPECT_EQ(file.arm.length_unit, "m");
  ExpectPose(arm.base(), 1.5, -2.0, 0.5);
  ASSERT_EQ(arm.num_modules(), 3);
  EXPECT_TRUE(arm.identical_modules());
  ASSERT_EQ(arm.module(2).states.size(), 3u);
  ExpectPose(arm.module(2).states[0].transform, 0.5 * std::cos(-0.4), 0.5 * std::sin(-0.4), -0.4);
  // Scale 0.5: cells of 0.05, tolerance 0.1, sectors 0.05 and 0.1, L^2 0.025.
  EXPECT_DOUBLE_EQ(file.arm.settings.density.cell_size, 0.05);
  EXPECT_EQ(file.arm.settings.density.orientation_bins, 60);
  EXPECT_DOUBLE_EQ(file.arm.settings.tolerance, 0.1);
  EXPECT_DOUBLE_EQ(file.arm.settings.sectors.b_arm, 0.05);
  EXPECT_DOUBLE_EQ(file.arm.settings.sectors.c_arm, 0.1);
  EXPECT_DOUBLE_EQ(file.arm.settings.length_scale_squared, 0.025);
  EXPECT_EQ(file.name_location.file, "test.yaml");
  EXPECT_EQ(file.name_location.line, 2);
  EXPECT_EQ(file.name_location.column, 7);
  EXPECT_EQ(file.module_names, (std::vector<std::string>{"", "", ""}));
}

TEST(ManipulatorFile, ConvertsCentimetresMillimetresAndDegrees) {
  const ManipulatorFile cm = Parse(R"(
name: arm
unit: cm
angle_unit: deg
base: [10, 20, 90]
modules:
  - {kind: revolute, length: 25, count: 3, step: 30}
density: {cell_size: 2, orientation_bins: 36}
tolerance: 5
)");
  ExpectPose(cm.arm.manipulator.base(), 0.1, 0.2, 90 * kDegree);
  ExpectPose(cm.arm.manipulator.module(0).states[2].transform, 0.25 * std::cos(30 * kDegree),
             0.25 * std::sin(30 * kDegree), 30 * kDegree);
  EXPECT_DOUBLE_EQ(cm.arm.settings.density.cell_size, 0.02);
  EXPECT_EQ(cm.arm.settings.density.orientation_bins, 36);
  EXPECT_DOUBLE_EQ(cm.arm.settings.tolerance, 0.05);
  // Sectors still follow the modules: 0.1 and 0.2 of the 0.25 m scale.
  EXPECT_DOUBLE_EQ(cm.arm.settings.sectors.b_arm, 0.025);

  const ManipulatorFile mm = Parse(R"(
name: arm
unit: mm
modules: [{kind: prismatic, axis: [0, 2], extensions: [0, 150]}]
)");
  ExpectPose(mm.arm.manipulator.module(0).states[1].transform, 0.0, 0.15, 0.0);
}

TEST(ManipulatorFile, ReadsEveryKind) {
  const ManipulatorFile file = Parse(R"(
name: every-kind
modules:
  - {kind: prismatic, extensions: [0.1, 0.2]}
  - {kind: prismatic, axis: 0.5, extensions: [0.3]}
  - kind: fixed
    transform: {x: 0.1, y: 0.2, theta: 0.3}
  - kind: fixed
    transform: [0.4, 0, 0]
    body: [[0, 0], [0.2, 0.1], [0.4, 0]]
  - kind: binary
    states: [[0.2, 0, 0], {x: 0.1, theta: -0.2}]
  - kind: custom
    states:
      - {x: 0.3, y: 0.1, theta: 0.2, body: [[0, 0], [0.3, 0.1]]}
      - {x: 0.3}
      - [0.25, -0.1, -0.2]
)");
  const Manipulator& arm = file.arm.manipulator;
  ASSERT_EQ(arm.num_modules(), 6);
  EXPECT_FALSE(arm.identical_modules());
  ExpectPose(arm.module(0).states[1].transform, 0.2, 0.0, 0.0);  // default axis: x
  ExpectPose(arm.module(1).states[0].transform, 0.3 * std::cos(0.5), 0.3 * std::sin(0.5), 0.0);
  ASSERT_EQ(arm.module(2).states.size(), 1u);
  ExpectPose(arm.module(2).states[0].transform, 0.1, 0.2, 0.3);
  // The default body: proximal origin to distal origin.
  EXPECT_EQ(arm.module(2).states[0].body, (std::vector<Eigen::Vector2d>{{0.0, 0.0}, {0.1, 0.2}}));
  EXPECT_EQ(arm.module(3).states[0].body,
            (std::vector<Eigen::Vector2d>{{0.0, 0.0}, {0.2, 0.1}, {0.4, 0.0}}));
  ASSERT_EQ(arm.module(4).states.size(), 2u);
  ExpectPose(arm.module(4).states[1].transform, 0.1, 0.0, -0.2);
  ASSERT_EQ(arm.module(5).states.size(), 3u);
  ExpectPose(arm.module(5).states[0].transform, 0.3, 0.1, 0.2);
  EXPECT_EQ(arm.module(5).states[0].body, (std::vector<Eigen::Vector2d>{{0.0, 0.0}, {0.3, 0.1}}));
  ExpectPose(arm.module(5).states[2].transform, 0.25, -0.1, -0.2);
}

TEST(ManipulatorFile, NamesTheModulesOfNamedEntries) {
  const ManipulatorFile file = Parse(R"(
name: named
modules:
  - {kind: revolute, name: shoulder, length: 1, angles: [0]}
  - {kind: revolute, length: 1, angles: [0]}
  - {kind: revolute, name: finger, length: 0.5, angles: [0, 1], repeat: 2}
)");
  EXPECT_EQ(file.module_names,
            (std::vector<std::string>{"shoulder", "", "finger[0]", "finger[1]"}));
}

TEST(ManipulatorFile, ReadsAFileFromDisk) {
  const std::filesystem::path path = std::filesystem::path(testing::TempDir()) / "disk.yaml";
  {
    std::ofstream out(path);
    out << "name: disk\nmodules: [{kind: revolute, length: 1, count: 1, step: 0}]\n";
  }
  const ManipulatorFile file = ReadManipulatorFile(path);
  EXPECT_EQ(file.arm.manipulator.name(), "disk");
  EXPECT_EQ(file.name_location.file, path.string());
}

TEST(CheckDistinctNames, RefusesTheSecondFileOfAName) {
  const ManipulatorFile a = ParseManipulatorFile(
      "name: same\nmodules: [{kind: fixed, transform: [1, 0, 0]}]\n", "a.yaml");
  const ManipulatorFile b = ParseManipulatorFile(
      "# b\nname: other\nmodules: [{kind: fixed, transform: [1, 0, 0]}]\n", "b.yaml");
  const ManipulatorFile c = ParseManipulatorFile(
      "\n\nname: same\nmodules: [{kind: fixed, transform: [1, 0, 0]}]\n", "c.yaml");
  EXPECT_NO_THROW(CheckDistinctNames(std::vector<ManipulatorFile>{a, b}));
  try {
    CheckDistinctNames(std::vector<ManipulatorFile>{a, b, c});
    FAIL() << "no error";
  } catch (const FileError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("c.yaml:3:7: name:"), std::string::npos) << message;
    EXPECT_NE(message.find("a.yaml:1"), std::string::npos) << message;
    EXPECT_EQ(e.key(), "name");
  }
}

}  // namespace
}  // namespace densik::io

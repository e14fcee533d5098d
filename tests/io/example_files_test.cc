// The example manipulators of examples/manipulators: what each file says, checked against
// numbers written here from the files' text, and densities whose mass counts the
// configurations.
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "densik/density.h"
#include "densik/density_memory.h"
#include "densik/io/manipulator_file.h"

namespace densik::io {
namespace {

const std::filesystem::path kExamples = DENSIK_EXAMPLES_DIR;
constexpr double kDegree = std::numbers::pi / 180.0;

ManipulatorFile Example(const std::string& name) { return ReadManipulatorFile(kExamples / name); }

double Configurations(const Manipulator& arm, int first_module) {
  double n = 1.0;
  for (int i = first_module; i < arm.num_modules(); ++i) n *= arm.module(i).states.size();
  return n;
}

// The densities of every section hold one unit of mass per configuration, within the 16-bit
// codes' rounding, and take no more memory than estimated.
void ExpectDensitiesCountConfigurations(const ArmModel& model) {
  const SectionDensities densities =
      SectionDensities::Build(model.manipulator, model.settings.density);
  for (int i = 0; i + 1 < model.manipulator.num_modules(); ++i) {
    const double expected = Configurations(model.manipulator, i + 1);
    EXPECT_NEAR(densities.AfterModule(i).TotalMass(), expected, 2e-3 * expected) << i;
  }
  EXPECT_LE(densities.memory_bytes(),
            EstimateDensityMemoryBytes(model.manipulator, model.settings.density));
}

struct Frame {
  double x = 0, y = 0, theta = 0;
};
Frame Then(const Frame& f, double x, double y, double theta) {
  return {f.x + x * std::cos(f.theta) - y * std::sin(f.theta),
          f.y + x * std::sin(f.theta) + y * std::cos(f.theta), f.theta + theta};
}
void ExpectAt(const Pose2& pose, const Frame& f) {
  EXPECT_NEAR(pose.x(), f.x, 1e-12);
  EXPECT_NEAR(pose.y(), f.y, 1e-12);
  EXPECT_NEAR(std::remainder(pose.theta() - f.theta, 2 * std::numbers::pi), 0.0, 1e-12);
}

TEST(ExampleFiles, MixedArmAlternatesRevoluteAndPrismaticModules) {
  const ManipulatorFile file = Example("mixed-prismatic-revolute.yaml");
  const Manipulator& arm = file.arm.manipulator;
  ASSERT_EQ(arm.num_modules(), 8);
  EXPECT_FALSE(arm.identical_modules());
  EXPECT_EQ(file.module_names[0], "joint-1");
  EXPECT_EQ(file.module_names[7], "slide-4");
  EXPECT_EQ(LengthScale(arm), 0.25);
  EXPECT_DOUBLE_EQ(file.arm.settings.density.cell_size, 0.025);
  // Joints at +18, -36, 0, +36 degrees; slides at 0.1, 0.25, 0.175, 0.1.
  const std::vector<int> states = {3, 0, 0, 2, 2, 1, 4, 0};
  Frame f;
  f = Then(f, 0.25 * std::cos(18 * kDegree), 0.25 * std::sin(18 * kDegree), 18 * kDegree);
  f = Then(f, 0.1, 0, 0);
  f = Then(f, 0.25 * std::cos(-36 * kDegree), 0.25 * std::sin(-36 * kDegree), -36 * kDegree);
  f = Then(f, 0.25, 0, 0);
  f = Then(f, 0.25, 0, 0);
  f = Then(f, 0.175, 0, 0);
  f = Then(f, 0.25 * std::cos(36 * kDegree), 0.25 * std::sin(36 * kDegree), 36 * kDegree);
  f = Then(f, 0.1, 0, 0);
  ExpectAt(arm.EndEffector(states), f);
  ExpectDensitiesCountConfigurations(file.arm);
}

TEST(ExampleFiles, BinaryArmHasTwoStatesPerModule) {
  const ManipulatorFile file = Example("binary-12.yaml");
  const Manipulator& arm = file.arm.manipulator;
  ASSERT_EQ(arm.num_modules(), 12);
  EXPECT_TRUE(arm.identical_modules());
  for (const Module& m : arm.modules()) ASSERT_EQ(m.states.size(), 2u);
  std::vector<int> states(12, 0);
  states[0] = states[5] = 1;
  Frame f;
  for (int s : states) f = s ? Then(f, 0.19, 0.05, 24 * kDegree) : Then(f, 0.2, 0, 0);
  ExpectAt(arm.EndEffector(states), f);
  ExpectDensitiesCountConfigurations(file.arm);
}

TEST(ExampleFiles, TrussArmHasThreeStatesWithOutlinedBodies) {
  const ManipulatorFile file = Example("truss-8.yaml");
  const Manipulator& arm = file.arm.manipulator;
  ASSERT_EQ(arm.num_modules(), 8);
  EXPECT_EQ(file.module_names[3], "truss[3]");
  const Module& truss = arm.module(0);
  ASSERT_EQ(truss.states.size(), 3u);
  ExpectAt(truss.states[1].transform, {0.1967, 0.0312, 18 * kDegree});
  ASSERT_EQ(truss.states[2].body.size(), 5u);
  EXPECT_EQ(truss.states[2].body[2], Eigen::Vector2d(0.2122, 0.0164));
  // The outline closes on the base plate.
  EXPECT_EQ(truss.states[0].body.front(), truss.states[0].body.back());
  // The distal plate of each bent state is 10 cm wide and centred on the distal origin.
  for (int s : {1, 2}) {
    const ModuleState& state = truss.states[static_cast<size_t>(s)];
    const Eigen::Vector2d mid = 0.5 * (state.body[2] + state.body[3]);
    EXPECT_NEAR((mid - state.transform.translation()).norm(), 0.0, 1e-3) << s;
    EXPECT_NEAR((state.body[2] - state.body[3]).norm(), 0.1, 1e-3) << s;
  }
  ExpectDensitiesCountConfigurations(file.arm);
}

TEST(ExampleFiles, EveryExampleHasDistinctName) {
  std::vector<ManipulatorFile> files;
  for (const auto& entry : std::filesystem::directory_iterator(kExamples)) {
    if (entry.path().extension() == ".yaml") files.push_back(ReadManipulatorFile(entry.path()));
  }
  EXPECT_EQ(files.size(), 5u);
  EXPECT_NO_THROW(CheckDistinctNames(files));
}

}  // namespace
}  // namespace densik::io

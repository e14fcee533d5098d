#include "densik/arm_model.h"

#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "densik/module.h"
#include "densik/module_kinds.h"

namespace densik {
namespace {

constexpr double kStep = 18.0 * std::numbers::pi / 180.0;

Manipulator PaperArmOfModuleLength(double length) {
  return Manipulator("paper", std::vector<Module>(17, MakeRevoluteModule(5, kStep, length)));
}

TEST(LengthScale, IsExactlyOneForThePaperArmAndATenthAtATenthPerModule) {
  EXPECT_EQ(LengthScale(MakePaperManipulator(17)), 1.0);
  EXPECT_EQ(LengthScale(MakePaperManipulator(3)), 1.0);
  EXPECT_EQ(LengthScale(PaperArmOfModuleLength(0.1)), 0.1);
}

TEST(LengthScale, IsTheMeanReachOfTheModulesThatReach) {
  // Reaches 1.0 and 0.5; the zero-length link (a single body point) does not count.
  const Manipulator arm("mixed", {MakeRevoluteModuleFromAngles({-0.3, 0.3}, 1.0),
                                  MakeFixedModule({Pose2(), std::vector<Eigen::Vector2d>{{0, 0}}}),
                                  MakePrismaticModule(0.0, {0.25, 0.5})});
  EXPECT_DOUBLE_EQ(LengthScale(arm), 0.75);
  const Manipulator nothing("points",
                            {MakeFixedModule({Pose2(), std::vector<Eigen::Vector2d>{{0, 0}}})});
  EXPECT_EQ(LengthScale(nothing), 1.0);
}

TEST(ScaledArmSettings, AtScaleOneAreThePapersDefaults) {
  const ArmSettings s = ScaledArmSettings(1.0);
  EXPECT_EQ(s.density.cell_size, 0.1);
  EXPECT_EQ(s.density.orientation_bins, 60);
  EXPECT_EQ(s.tolerance, 0.2);
  EXPECT_EQ(s.sectors.b_arm, 0.1);
  EXPECT_EQ(s.sectors.c_arm, 0.2);
  EXPECT_EQ(s.length_scale_squared, 0.1);
  // And the library's own defaults, which the built-in arms have always used.
  EXPECT_EQ(s.density.cell_size, DensityGridSpec{}.cell_size);
  EXPECT_EQ(s.tolerance, kDefaultTolerance);
  EXPECT_EQ(s.sectors.c_arm, SectorSpec{}.c_arm);
  EXPECT_EQ(s.length_scale_squared, kDefaultLengthScaleSquared);
}

TEST(ScaledArmSettings, LengthsScaleLinearlyAndTheErrorWeightQuadratically) {
  const ArmSettings s = ScaledArmSettings(0.1);
  EXPECT_DOUBLE_EQ(s.density.cell_size, 0.01);
  EXPECT_EQ(s.density.orientation_bins, 60);
  EXPECT_DOUBLE_EQ(s.tolerance, 0.02);
  EXPECT_DOUBLE_EQ(s.sectors.b_arm, 0.01);
  EXPECT_DOUBLE_EQ(s.sectors.c_arm, 0.02);
  EXPECT_DOUBLE_EQ(s.length_scale_squared, 0.001);
}

TEST(ScaledArmSettings, RejectsAScaleThatIsNotPositiveAndFinite) {
  EXPECT_THROW(ScaledArmSettings(0.0), std::invalid_argument);
  EXPECT_THROW(ScaledArmSettings(-1.0), std::invalid_argument);
  EXPECT_THROW(ScaledArmSettings(std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_THROW(ScaledArmSettings(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

TEST(ArmModel, CarriesTheScaledDefaultsIntoItsSolveOptions) {
  const ArmModel model = MakeArmModel(PaperArmOfModuleLength(0.1), "m");
  EXPECT_EQ(model.length_unit, "m");
  EXPECT_EQ(model.manipulator.num_modules(), 17);
  EXPECT_DOUBLE_EQ(model.settings.density.cell_size, 0.01);
  const SolveOptions options = model.DefaultSolveOptions();
  EXPECT_DOUBLE_EQ(options.tolerance, 0.02);
  EXPECT_DOUBLE_EQ(options.length_scale_squared, 0.001);
  EXPECT_EQ(options.avoidance, SolveOptions{}.avoidance);
}

}  // namespace
}  // namespace densik

// The estimate of density memory against the memory of densities actually built.
#include "densik/density_memory.h"

#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "densik/density.h"
#include "densik/module.h"
#include "densik/module_kinds.h"

namespace densik {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

void ExpectBoundsTheBuild(const Manipulator& arm, const DensityGridSpec& spec) {
  const size_t estimate = EstimateDensityMemoryBytes(arm, spec);
  const size_t actual = SectionDensities::Build(arm, spec).memory_bytes();
  EXPECT_GE(estimate, actual);
  EXPECT_LE(estimate, 4 * actual);
  std::cout << arm.name() << ": estimate " << estimate << " bytes, built " << actual << "\n";
}

TEST(DensityMemoryEstimate, BoundsThePaperArmsDensities) {
  ExpectBoundsTheBuild(MakePaperManipulator(17), {});
  ExpectBoundsTheBuild(MakePaperManipulator(6), {0.05, 60});
}

// Non-identical modules (the build adds them at the base) with turns that fall between bins,
// so that the mass splits between two bins.
TEST(DensityMemoryEstimate, BoundsAMixedArmsDensities) {
  const Module revolute = MakeRevoluteModuleFromAngles({-25 * kDegree, 0.0, 25 * kDegree}, 0.6);
  const Module prismatic = MakePrismaticModule(0.0, {0.2, 0.4, 0.6});
  const Module truss = MakeCustomModule({{Pose2(0.5, 0.0, 0.0), std::nullopt},
                                         {Pose2(0.45, 0.12, 0.3), std::nullopt},
                                         {Pose2(0.45, -0.12, -0.3), std::nullopt}});
  const Manipulator arm("mixed",
                        {revolute, prismatic, truss, revolute, prismatic, truss, revolute});
  ASSERT_FALSE(arm.identical_modules());
  ExpectBoundsTheBuild(arm, {0.06, 60});
  // Mirror-asymmetric states: nothing folds.
  const Module lopsided = MakeRevoluteModuleFromAngles({0.0, 10 * kDegree, 50 * kDegree}, 0.5);
  ExpectBoundsTheBuild(Manipulator("lopsided", {lopsided, prismatic, lopsided, prismatic}),
                       {0.05, 72});
}

// A longer chain of differing modules, where a bound that inflated at every turn would run
// away: revolute joints alternating with prismatic stages (the mixed example, twice).
TEST(DensityMemoryEstimate, BoundsALongMixedArmsDensities) {
  const Module joint = MakeRevoluteModule(5, 18 * kDegree, 0.25);
  const Module slide = MakePrismaticModule(0.0, {0.1, 0.175, 0.25});
  std::vector<Module> modules;
  for (int i = 0; i < 8; ++i) {
    modules.push_back(joint);
    modules.push_back(slide);
  }
  ExpectBoundsTheBuild(Manipulator("mixed-16", modules), {0.025, 60});
}

TEST(DensityMemoryEstimate, IsZeroForOneModuleAndSaturatesForAnAbsurdGrid) {
  EXPECT_EQ(EstimateDensityMemoryBytes(MakePaperManipulator(1), {}), 0u);
  EXPECT_EQ(EstimateDensityMemoryBytes(MakePaperManipulator(17), {1e-300, 60}),
            std::numeric_limits<size_t>::max());
  // Far beyond memory, yet counted without building or looping over the bins.
  EXPECT_GT(EstimateDensityMemoryBytes(MakePaperManipulator(17), {0.1, 1 << 30}), size_t{1} << 40);
}

TEST(DensityMemoryEstimate, RejectsABadGridSpec) {
  EXPECT_THROW(EstimateDensityMemoryBytes(MakePaperManipulator(3), {0.0, 60}),
               std::invalid_argument);
  EXPECT_THROW(EstimateDensityMemoryBytes(MakePaperManipulator(3), {0.1, 0}),
               std::invalid_argument);
}

}  // namespace
}  // namespace densik

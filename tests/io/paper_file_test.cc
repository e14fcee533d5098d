// examples/manipulators/paper-17.yaml against the built-in paper-17, and the same arm at 0.1 m
// per module against the unit arm on scaled targets.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "../common/identical_densities.h"
#include "densik/arm_model.h"
#include "densik/density.h"
#include "densik/io/manipulator_file.h"
#include "densik/io/map_file.h"
#include "densik/map_io.h"
#include "densik/sectors.h"
#include "densik/solver.h"

namespace densik::io {
namespace {

const std::filesystem::path kExamples = DENSIK_EXAMPLES_DIR;
const std::filesystem::path kBench = std::filesystem::path(DENSIK_TEST_DATA_DIR) / "bench";

// Every 28th benchmark target: 300 spread over the whole set.
std::vector<Pose2> SomeBenchmarkTargets() {
  const std::vector<Pose2> all = LoadTargetsCsv(kBench / "targets.csv");
  std::vector<Pose2> some;
  for (size_t i = 0; i < all.size(); i += 28) some.push_back(all[i]);
  return some;
}

class PaperFile : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    file_ = std::make_unique<ManipulatorFile>(ReadManipulatorFile(kExamples / "paper-17.yaml"));
    builtin_ = std::make_unique<ArmModel>(MakeArmModel(MakePaperManipulator(17)));
    file_densities_ = std::make_unique<SectionDensities>(
        SectionDensities::Build(file_->arm.manipulator, file_->arm.settings.density));
    builtin_densities_ = std::make_unique<SectionDensities>(
        SectionDensities::Build(builtin_->manipulator, DensityGridSpec{}));
  }
  static void TearDownTestSuite() {
    file_.reset();
    builtin_.reset();
    file_densities_.reset();
    builtin_densities_.reset();
  }
  static std::unique_ptr<ManipulatorFile> file_;
  static std::unique_ptr<ArmModel> builtin_;
  static std::unique_ptr<SectionDensities> file_densities_;
  static std::unique_ptr<SectionDensities> builtin_densities_;
};
std::unique_ptr<ManipulatorFile> PaperFile::file_;
std::unique_ptr<ArmModel> PaperFile::builtin_;
std::unique_ptr<SectionDensities> PaperFile::file_densities_;
std::unique_ptr<SectionDensities> PaperFile::builtin_densities_;

TEST_F(PaperFile, IsTheBuiltInArmWithTheBuiltInSettings) {
  const Manipulator& arm = file_->arm.manipulator;
  const Manipulator builtin = MakePaperManipulator(17);
  EXPECT_EQ(ModelFingerprint(arm), ModelFingerprint(builtin));
  ASSERT_EQ(arm.num_modules(), 17);
  EXPECT_TRUE(arm.identical_modules());
  EXPECT_TRUE(arm.module(0).SameStatesAs(builtin.module(0), 0.0));
  EXPECT_EQ(arm.base().x(), 0.0);
  EXPECT_EQ(arm.base().y(), 0.0);
  EXPECT_EQ(arm.base().theta(), 0.0);
  // The library's defaults, which the built-in arm is served with.
  const ArmSettings& s = file_->arm.settings;
  EXPECT_EQ(s.density.cell_size, DensityGridSpec{}.cell_size);
  EXPECT_EQ(s.density.orientation_bins, DensityGridSpec{}.orientation_bins);
  EXPECT_EQ(s.tolerance, kDefaultTolerance);
  EXPECT_EQ(s.sectors.b_arm, SectorSpec{}.b_arm);
  EXPECT_EQ(s.sectors.c_arm, SectorSpec{}.c_arm);
  EXPECT_EQ(s.length_scale_squared, kDefaultLengthScaleSquared);
}

TEST_F(PaperFile, BuildsTheBuiltInArmsDensities) {
  test::ExpectIdenticalDensities(*file_densities_, *builtin_densities_);
}

TEST_F(PaperFile, AnswersTheBenchmarkAsTheBuiltInArm) {
  const Solver from_file(file_->arm.manipulator, *file_densities_);
  const Solver builtin(builtin_->manipulator, *builtin_densities_);
  const OccupancyGrid grid = io::LoadMapServerMap(kBench / "map_1000.yaml");
  const ObstacleField file_field(file_->arm.manipulator, grid, file_->arm.settings.sectors);
  const ObstacleField builtin_field(builtin_->manipulator, grid);
  const SolveOptions file_options = file_->arm.DefaultSolveOptions();
  int converged = 0;
  for (const Pose2& target : SomeBenchmarkTargets()) {
    const Solution a = from_file.Solve(target, nullptr, file_options);
    const Solution b = builtin.Solve(target);
    ASSERT_EQ(a.states, b.states);
    EXPECT_EQ(a.error, b.error);
    const Solution c = from_file.Solve(target, &file_field, file_options);
    const Solution d = builtin.Solve(target, &builtin_field);
    ASSERT_EQ(c.states, d.states);
    EXPECT_EQ(c.collision_free, d.collision_free);
    EXPECT_EQ(c.converged, d.converged);
    converged += c.converged;
  }
  EXPECT_GT(converged, 0);  // the comparison covers answers that matter
}

// The decimetre arm: every length a tenth, so the solver faces the same problem in other
// units and must pick the same states.
TEST(DecimetrePaperFile, HasThePapersDefaultsScaledByATenth) {
  const ManipulatorFile file = ReadManipulatorFile(kExamples / "paper-17-decimetre.yaml");
  EXPECT_EQ(LengthScale(file.arm.manipulator), 0.1);
  const ArmSettings& s = file.arm.settings;
  EXPECT_EQ(s.density.cell_size, 0.1 * 0.1);
  EXPECT_EQ(s.density.orientation_bins, 60);
  EXPECT_EQ(s.tolerance, 0.2 * 0.1);
  EXPECT_EQ(s.sectors.b_arm, 0.1 * 0.1);
  EXPECT_EQ(s.sectors.c_arm, 0.2 * 0.1);
  EXPECT_EQ(s.length_scale_squared, 0.1 * 0.1 * 0.1);
  EXPECT_NEAR(file.arm.manipulator.module(0).states[4].transform.x(),
              0.1 * std::cos(36 * std::numbers::pi / 180), 1e-15);
}

TEST(DecimetrePaperFile, AnswersScaledTargetsWithTheUnitArmsStates) {
  const ManipulatorFile file = ReadManipulatorFile(kExamples / "paper-17-decimetre.yaml");
  const SectionDensities small_densities =
      SectionDensities::Build(file.arm.manipulator, file.arm.settings.density);
  const Manipulator unit = MakePaperManipulator(17);
  const SectionDensities unit_densities = SectionDensities::Build(unit);
  const Solver small(file.arm.manipulator, small_densities);
  const Solver unit_solver(unit, unit_densities);
  const SolveOptions options = file.arm.DefaultSolveOptions();
  int same = 0, total = 0;
  for (const Pose2& target : SomeBenchmarkTargets()) {
    const Pose2 scaled(0.1 * target.x(), 0.1 * target.y(), target.theta());
    const Solution a = small.Solve(scaled, nullptr, options);
    const Solution b = unit_solver.Solve(target);
    ++total;
    same += a.states == b.states;
    EXPECT_EQ(a.converged, b.converged);
    EXPECT_NEAR(a.error, 0.1 * b.error, 1e-9);
  }
  EXPECT_EQ(same, total);
}

}  // namespace
}  // namespace densik::io

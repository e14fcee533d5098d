// SolveOptions::base: the arm's base per query. Moving the base, the target and the obstacles
// by one rigid motion gives the same states, with frames moved by that motion: rotations by a
// multiple of 90 degrees (which permute a grid's cells exactly) and any angle (a grid with yaw).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "../common/rigid_motion.h"
#include "densik/collision.h"
#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/search.h"
#include "densik/sectors.h"
#include "densik/solver.h"

namespace densik {
namespace {

// A grid with a few blocks of occupied cells in front of the arm.
OccupancyGrid BlockGrid() {
  const int width = 80, height = 64;
  std::vector<uint8_t> cells(static_cast<size_t>(width * height), 0);
  for (auto [x0, y0] : {std::pair{20, 40}, {45, 10}, {60, 45}}) {
    for (int y = y0; y < y0 + 5; ++y) {
      for (int x = x0; x < x0 + 4; ++x) cells[static_cast<size_t>(y * width + x)] = 1;
    }
  }
  return OccupancyGrid(Eigen::Vector2d(-1.0, -3.0), 0.125, width, height, cells, false);
}

class BaseOverrideTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    arm_ = new Manipulator(MakePaperManipulator(6));
    densities_ = new SectionDensities(SectionDensities::Build(*arm_));
  }
  static void TearDownTestSuite() {
    delete densities_;
    delete arm_;
  }
  static std::vector<Pose2> Targets() {
    std::vector<Pose2> targets;
    for (double x = 2.0; x <= 5.5; x += 0.7) {
      for (double y = -2.5; y <= 2.5; y += 0.9) targets.emplace_back(x, y, 0.3 * y);
    }
    return targets;
  }
  static Manipulator* arm_;
  static SectionDensities* densities_;
};
Manipulator* BaseOverrideTest::arm_ = nullptr;
SectionDensities* BaseOverrideTest::densities_ = nullptr;

TEST_F(BaseOverrideTest, MovingBaseTargetAndGridTogetherGivesTheSameStates) {
  const Solver solver(*arm_, *densities_);
  const Searcher searcher(*arm_, *densities_);
  const OccupancyGrid grid = BlockGrid();
  const ObstacleField field(*arm_, grid);
  int compared = 0;
  for (int quarter_turns : {0, 1, 2, 3}) {
    const double tx = 2.5, ty = -1.25;
    const Pose2 motion(tx, ty, quarter_turns * std::numbers::pi / 2.0);
    const OccupancyGrid moved_grid = test::QuarterTurned(grid, quarter_turns, tx, ty);
    const ObstacleField moved_field(*arm_, moved_grid);
    SolveOptions moved;
    moved.base = motion;
    for (const Pose2& target : Targets()) {
      const Pose2 moved_target = motion * target;
      const Solution a = solver.Solve(target, &field);
      const Solution b = solver.Solve(moved_target, &moved_field, moved);
      ASSERT_EQ(a.states, b.states) << "quarter turns " << quarter_turns;
      // Independently: forward kinematics from the given base, error, collisions.
      const std::vector<Pose2> frames = arm_->ForwardKinematics(b.states, motion);
      for (size_t k = 0; k < frames.size(); ++k) {
        EXPECT_NEAR(b.frames[k].x(), frames[k].x(), 1e-9);
        EXPECT_NEAR(b.frames[k].y(), frames[k].y(), 1e-9);
        const Pose2 expected = motion * a.frames[k];
        EXPECT_NEAR(b.frames[k].x(), expected.x(), 1e-9);
        EXPECT_NEAR(b.frames[k].y(), expected.y(), 1e-9);
      }
      EXPECT_NEAR(b.error, PoseError(frames.back(), moved_target, kDefaultLengthScaleSquared),
                  1e-12);
      // The collision test of the same arm built with its base at `motion`.
      const Manipulator based(arm_->name(), arm_->modules(), motion);
      EXPECT_EQ(b.first_colliding_module, FirstCollidingModule(moved_grid, based, b.states));
      EXPECT_EQ(a.first_colliding_module, b.first_colliding_module);
      EXPECT_EQ(a.converged, b.converged);

      SearchOptions search = PresetOptions(SearchPreset::kBalanced);
      const SearchResult sa = searcher.Search(target, &field, search);
      search.solve.base = motion;
      const SearchResult sb = searcher.Search(moved_target, &moved_field, search);
      EXPECT_EQ(sa.solution.states, sb.solution.states);
      EXPECT_EQ(sa.verdict, sb.verdict);
      ++compared;
    }
  }
  EXPECT_GT(compared, 100);
}

// Any angle: the grid keeps its cells and turns with the motion (its yaw). The targets are moved
// off the density cells' edges, where a rounding of the moved target (1e-16) could pick the
// neighbouring cell, so that only the motion is tested.
TEST_F(BaseOverrideTest, AMotionByAnyAngleGivesTheSameStates) {
  const Solver solver(*arm_, *densities_);
  const OccupancyGrid grid = BlockGrid();
  const ObstacleField field(*arm_, grid);
  int same = 0, compared = 0, avoided = 0;
  for (const Pose2& motion : {Pose2(0.3, -0.7, 0.7), Pose2(-2.0, 1.5, -2.1), Pose2(5.0, 4.0, 2.9),
                              Pose2(0.0, 0.0, -0.35)}) {
    const OccupancyGrid moved_grid = test::RigidlyMoved(grid, motion);
    const ObstacleField moved_field(*arm_, moved_grid);
    const Manipulator based(arm_->name(), arm_->modules(), motion);
    SolveOptions moved;
    moved.base = motion;
    for (const Pose2& t : Targets()) {
      const Pose2 target(t.x() + 0.0123, t.y() + 0.0371, t.theta() + 0.0017);
      const Solution a = solver.Solve(target, &field);
      const Solution b = solver.Solve(motion * target, &moved_field, moved);
      same += a.states == b.states;
      ++compared;
      avoided += a.states != solver.Solve(target).states;
      // Independently of the first answer: forward kinematics, error and collisions of the
      // arm built with its base at `motion` over the turned grid.
      const std::vector<Pose2> frames = based.ForwardKinematics(b.states);
      EXPECT_NEAR(b.frames.back().x(), frames.back().x(), 1e-9);
      EXPECT_NEAR(b.frames.back().y(), frames.back().y(), 1e-9);
      EXPECT_NEAR(b.error, PoseError(frames.back(), motion * target, kDefaultLengthScaleSquared),
                  1e-12);
      EXPECT_EQ(b.first_colliding_module, FirstCollidingModule(moved_grid, based, b.states));
    }
  }
  EXPECT_EQ(same, compared);
  EXPECT_GT(avoided, 0);  // the blocks change some answers: the grid's turn is exercised
}

TEST_F(BaseOverrideTest, UnsetBaseIsTheManipulatorsAndANonFiniteOneIsRefused) {
  const Solver solver(*arm_, *densities_);
  SolveOptions options;
  options.base = arm_->base();
  EXPECT_EQ(solver.Solve(Pose2(4, 1, 0)).states,
            solver.Solve(Pose2(4, 1, 0), nullptr, options).states);
  options.base = Pose2(0, std::nan(""), 0);
  EXPECT_THROW(solver.Solve(Pose2(4, 1, 0), nullptr, options), std::invalid_argument);
}

}  // namespace
}  // namespace densik

// Safe reconfiguration, checked by reference geometry: a revolute switch is a rotation of the
// rest of the chain about the switching joint, so every plan's intermediate configurations and
// motions are re-checked with the reference segment-versus-cell test, the motions sampled twice
// as finely as the planner's bound; plans that say no order exists are checked against every
// order.
#include "densik/transition.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "densik/manipulator.h"
#include "densik/module_kinds.h"
#include "densik/obstacle_map.h"
#include "test_geometry.h"

namespace densik {
namespace {

using Points = std::vector<Eigen::Vector2d>;

OccupancyGrid ToGrid(const test::ReferenceGrid& r) {
  return OccupancyGrid(r.origin, r.resolution, r.width, r.height, r.cells, r.outside_occupied);
}

test::ReferenceGrid EmptyGrid(double resolution = 0.1) {
  test::ReferenceGrid grid;
  grid.origin = Eigen::Vector2d(-8.0, -8.0);
  grid.resolution = resolution;
  grid.width = grid.height = static_cast<int>(std::lround(16.0 / resolution));
  grid.cells.assign(static_cast<size_t>(grid.width * grid.height), 0);
  return grid;
}

// Random discs of occupied cells, none within 1.2 of the base.
test::ReferenceGrid Discs(std::mt19937* rng) {
  test::ReferenceGrid grid = EmptyGrid(0.1);
  std::uniform_real_distribution<double> coord(-7.0, 7.0), radius(0.3, 1.0);
  for (int d = 0; d < 8; ++d) {
    const Eigen::Vector2d c(coord(*rng), coord(*rng));
    const double r = radius(*rng);
    if (c.norm() < r + 1.2) continue;
    for (int iy = 0; iy < grid.height; ++iy) {
      for (int ix = 0; ix < grid.width; ++ix) {
        const Eigen::Vector2d p =
            grid.origin + grid.resolution * Eigen::Vector2d(ix + 0.5, iy + 0.5);
        if ((p - c).norm() <= r) grid.cells[static_cast<size_t>(iy * grid.width + ix)] = 1;
      }
    }
  }
  return grid;
}

// Joint positions of the paper arm, base first, then the tip.
Points JointPoints(std::span<const int> states) {
  Points points{Eigen::Vector2d::Zero()};
  for (const test::Frame& f : test::ChainFrames(test::PaperJoints(states))) {
    points.emplace_back(f.x, f.y);
  }
  return points;
}

bool ChainCollides(const test::ReferenceGrid& grid, const Points& joints) {
  for (size_t k = 0; k + 1 < joints.size(); ++k) {
    if (grid.SegmentCollides(joints[k], joints[k + 1])) return true;
  }
  return false;
}

// Whether rotating modules m.. about joint m from config[m] to `to_state` hits an occupied
// cell, sampled so that no point moves more than an eighth of a cell between samples.
bool ReferenceMotionCollides(const test::ReferenceGrid& grid, std::vector<int> config, int m,
                             int to_state) {
  const Points joints = JointPoints(config);
  const double turn = test::PaperAngle(to_state) - test::PaperAngle(config[m]);
  double radius = 0.0;
  for (size_t k = m; k < joints.size(); ++k)
    radius = std::max(radius, (joints[k] - joints[m]).norm());
  const int intervals =
      static_cast<int>(std::ceil(radius * std::abs(turn) / (grid.resolution / 8)));
  for (int s = 1; s < intervals; ++s) {
    const double a = turn * s / intervals;
    Points moved = joints;
    for (size_t k = m + 1; k < joints.size(); ++k) {
      const Eigen::Vector2d d = joints[k] - joints[m];
      moved[k] = joints[m] + Eigen::Vector2d(std::cos(a) * d.x() - std::sin(a) * d.y(),
                                             std::sin(a) * d.x() + std::cos(a) * d.y());
    }
    if (ChainCollides(grid, moved)) return true;
  }
  return false;
}

// Whether applying `order` from `from` passes only collision-free configurations and motions.
bool ReferenceOrderIsSafe(const test::ReferenceGrid& grid, std::vector<int> config,
                          const std::vector<Switch>& order) {
  if (ChainCollides(grid, JointPoints(config))) return false;
  for (const Switch& s : order) {
    if (config[s.module] != s.from_state) return false;
    if (ReferenceMotionCollides(grid, config, s.module, s.to_state)) return false;
    config[s.module] = s.to_state;
    if (ChainCollides(grid, JointPoints(config))) return false;
  }
  return true;
}

std::vector<int> RandomStates(std::mt19937* rng, int modules) {
  std::uniform_int_distribution<int> state(0, 4);
  std::vector<int> s(static_cast<size_t>(modules));
  for (int& v : s) v = state(*rng);
  return s;
}

TEST(TransitionTest, NothingToSwitchIsSafeAndEmpty) {
  const Manipulator arm = MakePaperManipulator(6);
  const std::vector<int> states{0, 1, 2, 3, 4, 2};
  const Transition t = PlanTransition(ToGrid(EmptyGrid()), arm, states, states, Pose2());
  EXPECT_EQ(t.status, TransitionStatus::kSafe);
  EXPECT_TRUE(t.switches.empty());
}

TEST(TransitionTest, FreeSpaceSwitchesEveryDifferingModuleOnceTipFirst) {
  const Manipulator arm = MakePaperManipulator(6);
  const std::vector<int> from{0, 1, 2, 3, 4, 2}, to{4, 1, 0, 3, 2, 2};
  const Transition t = PlanTransition(ToGrid(EmptyGrid()), arm, from, to, Pose2());
  ASSERT_EQ(t.status, TransitionStatus::kSafe);
  const std::vector<Switch> expected{{4, 4, 2}, {2, 2, 0}, {0, 0, 4}};
  EXPECT_EQ(t.switches, expected);
}

// A cell that the arm only touches along its edge when straight, entered by any small turn:
// both end configurations are free, the motion between them is not.
TEST(TransitionTest, AMotionThroughAnObstacleIsRefused) {
  const Manipulator arm = MakePaperManipulator(2);
  test::ReferenceGrid reference = EmptyGrid(0.1);
  const Eigen::Vector2i cell = reference.CellOf(Eigen::Vector2d(1.55, 0.05));
  reference.cells[static_cast<size_t>(cell.y() * reference.width + cell.x())] = 1;
  const OccupancyGrid grid = ToGrid(reference);
  const std::vector<int> from{0, 2}, to{4, 2};
  EXPECT_TRUE(SwitchMotionCollides(grid, arm, from, 0, 4, Pose2()));
  const Transition t = PlanTransition(grid, arm, from, to, Pose2());
  EXPECT_EQ(t.status, TransitionStatus::kNone);
  // Turning the tip module alone passes nowhere near it.
  EXPECT_EQ(PlanTransition(grid, arm, from, std::vector<int>{0, 4}, Pose2()).status,
            TransitionStatus::kSafe);
}

TEST(TransitionTest, NoBodyPointMovesMoreThanAQuarterCellBetweenSamples) {
  std::mt19937 rng(7);
  const std::vector<Manipulator> arms{
      MakePaperManipulator(5),
      Manipulator("prismatic", {MakePrismaticModule(0.3, {0.5, 1.0, 1.7}),
                                MakeRevoluteModuleFromAngles({-1.2, 0.0, 2.5}, 0.8),
                                MakePrismaticModule(-0.4, {0.2, 0.9})})};
  const double resolution = 0.05;
  for (const Manipulator& arm : arms) {
    for (int trial = 0; trial < 40; ++trial) {
      std::vector<int> config;
      for (const Module& m : arm.modules()) {
        config.push_back(std::uniform_int_distribution<int>(0, int(m.states.size()) - 1)(rng));
      }
      const int module = std::uniform_int_distribution<int>(0, arm.num_modules() - 1)(rng);
      const int to =
          std::uniform_int_distribution<int>(0, int(arm.module(module).states.size()) - 1)(rng);
      const int intervals = SwitchMotionSamples(arm, config, module, to, resolution) + 1;
      std::vector<int> after = config;
      after[module] = to;
      auto bodies_at = [&](double t) {
        return SwitchMotionBodies(arm, config, module, to, Pose2(), t);
      };
      for (int s = 0; s < intervals; ++s) {
        const auto a = bodies_at(double(s) / intervals), b = bodies_at(double(s + 1) / intervals);
        for (size_t k = 0; k < a.size(); ++k) {
          for (size_t j = 0; j < a[k].size(); ++j) {
            ASSERT_LE((a[k][j] - b[k][j]).norm(), 0.25 * resolution + 1e-12) << arm.name();
          }
        }
      }
      // The motion starts and ends at the two configurations.
      for (auto [t, states] : {std::pair{0.0, config}, {1.0, after}}) {
        const std::vector<Pose2> frames = arm.ForwardKinematics(states);
        const auto bodies = bodies_at(t);
        for (int k = module; k < arm.num_modules(); ++k) {
          const Pose2 proximal = k == 0 ? Pose2() : frames[k - 1];
          const Points& body = arm.module(k).states[states[k]].body;
          for (size_t j = 0; j < body.size(); ++j) {
            EXPECT_LT((bodies[k - module][j] - proximal * body[j]).norm(), 1e-9);
          }
        }
      }
    }
  }
}

// Random circle fields and configuration pairs: every safe plan holds under the reference
// check; every "none" is confirmed by trying every order (up to four switches).
TEST(TransitionTest, PlansAgreeWithTheReferenceGeometry) {
  std::mt19937 rng(2026);
  const Manipulator arm = MakePaperManipulator(6);
  int safe = 0, none = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const test::ReferenceGrid reference = Discs(&rng);
    const OccupancyGrid grid = ToGrid(reference);
    std::vector<int> from = RandomStates(&rng, 6), to = from;
    if (ChainCollides(reference, JointPoints(from))) continue;
    const int switches = 1 + trial % 4;
    for (int k = 0; k < switches; ++k)
      to[std::uniform_int_distribution<int>(0, 5)(rng)] = RandomStates(&rng, 1)[0];
    if (ChainCollides(reference, JointPoints(to))) continue;
    const Transition t = PlanTransition(grid, arm, from, to, Pose2());
    ASSERT_NE(t.status, TransitionStatus::kUndecided);
    // The field's distance map changes the time, not the verdict.
    const ObstacleField field(arm, grid);
    const Transition with_field = PlanTransition(&field, arm, from, to, Pose2());
    EXPECT_EQ(with_field.status, t.status);
    EXPECT_EQ(with_field.switches, t.switches);
    if (t.status == TransitionStatus::kSafe) {
      ++safe;
      EXPECT_TRUE(ReferenceOrderIsSafe(reference, from, t.switches)) << "trial " << trial;
      std::vector<int> end = from;
      for (const Switch& s : t.switches) end[s.module] = s.to_state;
      EXPECT_EQ(end, to);
      continue;
    }
    ++none;
    std::vector<Switch> order;
    for (int m = 0; m < 6; ++m) {
      if (from[m] != to[m]) order.push_back({m, from[m], to[m]});
    }
    std::sort(order.begin(), order.end(), [](auto& a, auto& b) { return a.module < b.module; });
    do {
      EXPECT_FALSE(ReferenceOrderIsSafe(reference, from, order)) << "trial " << trial;
    } while (std::next_permutation(order.begin(), order.end(),
                                   [](auto& a, auto& b) { return a.module < b.module; }));
  }
  EXPECT_GT(safe, 20);
  EXPECT_GT(none, 3);
}

TEST(TransitionTest, TheMotionBudgetLeavesThePlanUndecided) {
  const Manipulator arm = MakePaperManipulator(6);
  const std::vector<int> from{0, 1, 2, 3, 4, 2}, to{4, 3, 0, 1, 2, 0};
  TransitionOptions options;
  options.max_motions = 2;
  const Transition t = PlanTransition(ToGrid(EmptyGrid()), arm, from, to, Pose2(), options);
  EXPECT_EQ(t.status, TransitionStatus::kUndecided);
  EXPECT_LE(t.motions_checked, 2);
}

TEST(TransitionTest, InvalidConfigurationsAreRefused) {
  const Manipulator arm = MakePaperManipulator(3);
  const OccupancyGrid grid = ToGrid(EmptyGrid());
  EXPECT_THROW(
      PlanTransition(grid, arm, std::vector<int>{0, 1}, std::vector<int>{0, 1, 2}, Pose2()),
      std::invalid_argument);
  EXPECT_THROW(
      PlanTransition(grid, arm, std::vector<int>{0, 1, 5}, std::vector<int>{0, 1, 2}, Pose2()),
      std::invalid_argument);
}

}  // namespace
}  // namespace densik

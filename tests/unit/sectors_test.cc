#include "densik/sectors.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <random>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "test_geometry.h"

namespace densik {
namespace {

using test::PaperAngle;
using test::ReferenceGrid;

constexpr int kModules = 17;

ReferenceGrid ReferenceOf(const OccupancyGrid& grid) {
  return {grid.origin(), grid.resolution(), grid.width(),
          grid.height(), grid.cells(),      grid.outside_occupied()};
}

// The benchmark's grid (origin (-1, -6), 200 x 190 cells of 0.1) with a random circle field.
OccupancyGrid BenchmarkGrid(uint64_t seed, bool outside_occupied = false) {
  const OccupancyGrid g = RasterizeCircles(RandomCircleField(seed), {-1.0, -6.0}, 0.1, 200, 190);
  return OccupancyGrid(g.origin(), g.resolution(), g.width(), g.height(), g.cells(),
                       outside_occupied);
}

Eigen::Vector2d Direction(double angle) { return {std::cos(angle), std::sin(angle)}; }

// The cross of `arm` cells each way around a cell, as a list.
std::vector<Eigen::Vector2i> Cross(const Eigen::Vector2i& c, int arm) {
  std::vector<Eigen::Vector2i> out = {c};
  for (int d = 1; d <= arm; ++d) {
    out.emplace_back(c.x() - d, c.y());
    out.emplace_back(c.x() + d, c.y());
    out.emplace_back(c.x(), c.y() - d);
    out.emplace_back(c.x(), c.y() + d);
  }
  return out;
}

std::vector<std::pair<int, int>> Sorted(const std::vector<Eigen::Vector2i>& cells) {
  std::vector<std::pair<int, int>> out;
  for (const Eigen::Vector2i& c : cells) out.emplace_back(c.x(), c.y());
  std::sort(out.begin(), out.end());
  return out;
}

// Distance from p to the segment a-b.
double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (a + t * d - p).norm();
}

// A random proximal frame: half of them near a disc of the field, so that sectors meet
// obstacles, the others anywhere over (and a little beyond) the grid.
struct FrameSampler {
  std::vector<Circle> circles;
  std::mt19937 rng;
  Pose2 operator()() {
    std::uniform_real_distribution<double> angle(-test::kPi, test::kPi);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    if (!circles.empty() && unit(rng) < 0.5) {
      const Circle& c = circles[static_cast<size_t>(rng() % circles.size())];
      const double r = c.radius + 2.5 * unit(rng);
      const Eigen::Vector2d p = c.center + r * Direction(angle(rng));
      return Pose2(p.x(), p.y(), angle(rng));
    }
    return Pose2(-1.5 + 21.0 * unit(rng), -6.5 + 20.0 * unit(rng), angle(rng));
  }
};

class SectorGeometryTest : public ::testing::TestWithParam<bool> {
 protected:
  SectorGeometryTest()
      : manipulator_(MakePaperManipulator(kModules)),
        grid_(BenchmarkGrid(1000, GetParam())),
        reference_(ReferenceOf(grid_)),
        field_(manipulator_, grid_) {}

  Manipulator manipulator_;
  OccupancyGrid grid_;
  ReferenceGrid reference_;
  ObstacleField field_;
};

TEST_P(SectorGeometryTest, ArmsAndModules) {
  EXPECT_EQ(field_.num_modules(), kModules);
  EXPECT_EQ(field_.b_arm_cells(), 1);
  EXPECT_EQ(field_.c_arm_cells(), 2);
  EXPECT_EQ(field_.grid().cells(), grid_.cells());
  EXPECT_EQ(field_.grid().outside_occupied(), GetParam());
}

TEST_P(SectorGeometryTest, SectorAHoldsTheCellsUnderTheBody) {
  FrameSampler sample{RandomCircleField(1000), std::mt19937(5)};
  int with_duplicates = 0, total = 0, body_cells_missed = 0, body_cells = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int module = trial % kModules;
    const int state = (trial / kModules) % 5;
    const Pose2 frame = sample();
    const SectorCells cells = field_.Cells(module, state, frame);
    const Eigen::Vector2d joint = frame.translation();
    const Eigen::Vector2d tip = joint + Direction(frame.theta() + PaperAngle(state));
    // One sample per map cell of body length: ten for a unit module on a 0.1 grid.
    ASSERT_EQ(cells.a.size(), 10u);
    const double half_diagonal = 0.5 * std::sqrt(2.0) * 0.1;
    const Eigen::Vector2d along = tip - joint;
    std::vector<double> progress;
    const std::vector<Eigen::Vector2i> entered = reference_.CellsEntered(joint, tip, true);
    for (size_t k = 0; k < cells.a.size(); ++k) {
      const Eigen::Vector2i& c = cells.a[k];
      const Eigen::Vector2d centre =
          grid_.origin() + 0.1 * Eigen::Vector2d(c.x() + 0.5, c.y() + 0.5);
      ASSERT_LE(DistanceToSegment(centre, joint, tip), half_diagonal + 1e-12);
      // The body passes through the cell's interior (the sample point lies inside it).
      ASSERT_NE(std::find(entered.begin(), entered.end(), c), entered.end());
      progress.push_back((centre - joint).dot(along));
      if (k > 0) {
        // Samples one cell apart: consecutive cells are neighbours (8-connected) or equal.
        const Eigen::Vector2i step = c - cells.a[k - 1];
        ASSERT_LE(std::max(std::abs(step.x()), std::abs(step.y())), 1);
      }
    }
    // Ordered from the joint to the tip, and spanning the body: the first within one cell of
    // the joint, the last within one cell of the tip.
    for (size_t k = 1; k < progress.size(); ++k) {
      ASSERT_GE(progress[k], progress[k - 1] - 2 * half_diagonal);
    }
    EXPECT_LE(progress.front(), 0.1 + half_diagonal);
    EXPECT_GE(progress.back(), 0.9 - half_diagonal);
    const std::vector<std::pair<int, int>> sorted_a = Sorted(cells.a);
    const std::set<std::pair<int, int>> distinct(sorted_a.begin(), sorted_a.end());
    with_duplicates += distinct.size() < cells.a.size();
    // How many of the cells the body enters sector A leaves out.
    for (const Eigen::Vector2i& c : entered) {
      body_cells_missed += distinct.count({c.x(), c.y()}) == 0;
    }
    body_cells += static_cast<int>(entered.size());
    ++total;
  }
  std::cout << "sector A: " << with_duplicates << " of " << total
            << " candidate bodies list a cell twice; " << body_cells_missed << " of " << body_cells
            << " cells entered by the bodies are not in A\n";
  RecordProperty("a_with_duplicates", with_duplicates);
  RecordProperty("a_cells_missed", body_cells_missed);
}

TEST_P(SectorGeometryTest, SectorAIsDistinctForAxisAlignedBodies) {
  // Bodies along the axes, starting on a grid line: samples 0.1 apart fall in ten different
  // cells, and those are all the cells the body enters.
  for (const Pose2& frame :
       {Pose2(2.0, 1.04, 0.0), Pose2(5.07, -2.0, test::kPi / 2), Pose2(9.0, 3.06, test::kPi)}) {
    const SectorCells cells = field_.Cells(4, 2, frame);
    const std::vector<std::pair<int, int>> sorted = Sorted(cells.a);
    const std::set<std::pair<int, int>> distinct(sorted.begin(), sorted.end());
    EXPECT_EQ(distinct.size(), 10u);
    const Eigen::Vector2d tip = frame.translation() + Direction(frame.theta());
    EXPECT_EQ(sorted, Sorted(reference_.CellsEntered(frame.translation(), tip)));
  }
}

TEST_P(SectorGeometryTest, SectorsBAndCAreCrossesAtTheNextDistalEnds) {
  FrameSampler sample{RandomCircleField(1000), std::mt19937(6)};
  for (int trial = 0; trial < 1000; ++trial) {
    const int module = trial % kModules;
    const int state = (trial / 3) % 5;
    const Pose2 frame = sample();
    const SectorCells cells = field_.Cells(module, state, frame);
    const double theta1 = frame.theta() + PaperAngle(state);
    const Eigen::Vector2d end0 = frame.translation() + Direction(theta1);
    std::vector<Eigen::Vector2i> b, c;
    if (module + 1 < kModules) {
      for (int next = 0; next < 5; ++next) {
        // Module i + 1 in each of its states: a cross of one cell each way at its distal end.
        const double theta2 = theta1 + PaperAngle(next);
        const Eigen::Vector2d end1 = end0 + Direction(theta2);
        for (const Eigen::Vector2i& cell : Cross(reference_.CellOf(end1), 1)) b.push_back(cell);
        if (module + 2 < kModules) {
          // Module i + 2 in the same state as module i + 1 (sectors.h): a cross of two cells
          // each way at its distal end.
          const Eigen::Vector2d end2 = end1 + Direction(theta2 + PaperAngle(next));
          for (const Eigen::Vector2i& cell : Cross(reference_.CellOf(end2), 2)) {
            c.push_back(cell);
          }
        }
      }
    }
    SCOPED_TRACE("module " + std::to_string(module) + " state " + std::to_string(state));
    ASSERT_EQ(cells.b.size(), module + 1 < kModules ? 25u : 0u);
    ASSERT_EQ(cells.c.size(), module + 2 < kModules ? 45u : 0u);
    ASSERT_EQ(Sorted(cells.b), Sorted(b));
    ASSERT_EQ(Sorted(cells.c), Sorted(c));
  }
}

TEST_P(SectorGeometryTest, CountsAreTheOccupiedCellsOfEachSector) {
  FrameSampler sample{RandomCircleField(1000), std::mt19937(7)};
  int nonzero_a = 0, nonzero_b = 0, nonzero_c = 0;
  auto occupied = [&](const std::vector<Eigen::Vector2i>& cells) {
    int n = 0;
    for (const Eigen::Vector2i& c : cells) n += reference_.Occupied(c.x(), c.y());
    return n;
  };
  for (int trial = 0; trial < 4000; ++trial) {
    const int module = trial % kModules;
    const int state = (trial / 7) % 5;
    const Pose2 frame = sample();
    const SectorCells cells = field_.Cells(module, state, frame);
    const SectorCounts abc = field_.Count(module, state, frame, Avoidance::kABC);
    ASSERT_EQ(abc.a, occupied(cells.a)) << "trial " << trial;
    ASSERT_EQ(abc.b, occupied(cells.b)) << "trial " << trial;
    ASSERT_EQ(abc.c, occupied(cells.c)) << "trial " << trial;
    const SectorCounts ab = field_.Count(module, state, frame, Avoidance::kAB);
    EXPECT_EQ(ab.a, abc.a);
    EXPECT_EQ(ab.b, abc.b);
    EXPECT_EQ(ab.c, 0);
    const SectorCounts a = field_.Count(module, state, frame, Avoidance::kA);
    EXPECT_EQ(a.a, abc.a);
    EXPECT_EQ(a.b, 0);
    EXPECT_EQ(a.c, 0);
    const SectorCounts none = field_.Count(module, state, frame, Avoidance::kNone);
    EXPECT_EQ(none.a + none.b + none.c, 0);
    nonzero_a += abc.a > 0;
    nonzero_b += abc.b > 0;
    nonzero_c += abc.c > 0;
  }
  // The frames meet obstacles often enough for the comparison to mean something.
  EXPECT_GT(nonzero_a, 200);
  EXPECT_GT(nonzero_b, 200);
  EXPECT_GT(nonzero_c, 200);
}

TEST_P(SectorGeometryTest, BodyVerdictMatchesTheIndependentEdgeRule) {
  FrameSampler sample{RandomCircleField(1000), std::mt19937(8)};
  int colliding = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const int module = trial % kModules;
    const int state = (trial / 5) % 5;
    const Pose2 frame = sample();
    const Eigen::Vector2d joint = frame.translation();
    const Eigen::Vector2d tip = joint + Direction(frame.theta() + PaperAngle(state));
    const bool expected = reference_.SegmentCollides(joint, tip);
    colliding += expected;
    ASSERT_EQ(field_.BodyCollides(module, state, frame), expected)
        << "trial " << trial << " frame (" << frame.x() << ", " << frame.y() << ", "
        << frame.theta() << ")";
  }
  EXPECT_GT(colliding, 400);
  EXPECT_LT(colliding, 3600);
}

INSTANTIATE_TEST_SUITE_P(Outside, SectorGeometryTest, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) {
                           return info.param ? std::string("Occupied") : std::string("Free");
                         });

TEST(SectorGeometryEdgeTest, LastModulesHaveNoSectorsAhead) {
  const Manipulator arm = MakePaperManipulator(kModules);
  const ObstacleField field(arm, BenchmarkGrid(1001));
  for (int state = 0; state < 5; ++state) {
    const Pose2 frame(3.0, 2.0, 0.3);
    const SectorCells last = field.Cells(kModules - 1, state, frame);
    EXPECT_EQ(last.a.size(), 10u);
    EXPECT_TRUE(last.b.empty());
    EXPECT_TRUE(last.c.empty());
    const SectorCells second_last = field.Cells(kModules - 2, state, frame);
    EXPECT_EQ(second_last.b.size(), 25u);
    EXPECT_TRUE(second_last.c.empty());
    EXPECT_EQ(field.Points(kModules - 1, state).a.size(), 10u);
    EXPECT_TRUE(field.Points(kModules - 1, state).b.empty());
    EXPECT_EQ(field.Points(kModules - 3, state).c.size(), 5u);
  }
}

TEST(SectorGeometryEdgeTest, MixedChainsKeepEachModulesOwnSectors) {
  // Equal modules followed by equal modules share their sector data; here modules 0 and 3,
  // and 1 and 4, may share, 2 and 5 (one with modules ahead, one without) may not. Each
  // module's B and C points must still be the distal ends of its own successors' states.
  const Module five = MakeRevoluteModule(5, 18.0 * test::kDegree, 1.0);
  const Module three = MakeRevoluteModule(3, 30.0 * test::kDegree, 0.6);
  const std::vector<Module> modules = {five, five, three, five, five, three, five};
  const Manipulator arm("mixed-7", modules);
  const OccupancyGrid grid = BenchmarkGrid(1002);
  const ObstacleField field(arm, grid);
  const ReferenceGrid reference = ReferenceOf(grid);
  FrameSampler sample{RandomCircleField(1002), std::mt19937(8)};
  const int p = static_cast<int>(modules.size());
  ASSERT_EQ(field.num_modules(), p);
  for (int i = 0; i < p; ++i) {
    const auto& states = modules[static_cast<size_t>(i)].states;
    ASSERT_EQ(field.num_states(i), static_cast<int>(states.size()));
    for (int s = 0; s < field.num_states(i); ++s) {
      const ObstacleField::StatePoints& points = field.Points(i, s);
      const Pose2& own = states[static_cast<size_t>(s)].transform;
      const size_t expected_b = i + 1 < p ? modules[static_cast<size_t>(i) + 1].states.size() : 0;
      const size_t expected_c = i + 2 < p ? expected_b : 0;
      ASSERT_EQ(points.b.size(), expected_b) << "module " << i;
      ASSERT_EQ(points.c.size(), expected_c) << "module " << i;
      for (size_t n = 0; n < expected_b; ++n) {
        const Pose2 end1 = own * modules[static_cast<size_t>(i) + 1].states[n].transform;
        EXPECT_LT((points.b[n] - end1.translation()).norm(), 1e-12) << "module " << i;
        if (n < expected_c) {
          // Module i + 2 in the same state as module i + 1, or its last state (sectors.h).
          const auto& after = modules[static_cast<size_t>(i) + 2].states;
          const Pose2 end2 = end1 * after[std::min(n, after.size() - 1)].transform;
          EXPECT_LT((points.c[n] - end2.translation()).norm(), 1e-12) << "module " << i;
        }
      }
      // The counts are those of the module's own cells.
      for (int trial = 0; trial < 40; ++trial) {
        const Pose2 frame = sample();
        const SectorCells cells = field.Cells(i, s, frame);
        const SectorCounts counts = field.Count(i, s, frame, Avoidance::kABC);
        auto occupied = [&](const std::vector<Eigen::Vector2i>& list) {
          int n = 0;
          for (const Eigen::Vector2i& c : list) n += reference.Occupied(c.x(), c.y());
          return n;
        };
        ASSERT_EQ(counts.a, occupied(cells.a)) << "module " << i << " state " << s;
        ASSERT_EQ(counts.b, occupied(cells.b)) << "module " << i << " state " << s;
        ASSERT_EQ(counts.c, occupied(cells.c)) << "module " << i << " state " << s;
      }
    }
  }
}

TEST(SectorGeometryEdgeTest, ArmsAreRoundedToWholeCells) {
  const Manipulator arm = MakePaperManipulator(4);
  const OccupancyGrid tenth(Eigen::Vector2d(0, 0), 0.1, 10, 10, std::vector<uint8_t>(100, 0));
  const OccupancyGrid quarter(Eigen::Vector2d(0, 0), 0.25, 10, 10, std::vector<uint8_t>(100, 0));
  const ObstacleField wide(arm, tenth, {.b_arm = 0.3, .c_arm = 0.5});
  EXPECT_EQ(wide.b_arm_cells(), 3);
  EXPECT_EQ(wide.c_arm_cells(), 5);
  EXPECT_EQ(wide.Cells(0, 2, Pose2()).b.size(), 5u * 13u);
  EXPECT_EQ(wide.Cells(0, 2, Pose2()).c.size(), 5u * 21u);
  const ObstacleField coarse(arm, quarter);  // 0.1 / 0.25 and 0.2 / 0.25 round to 0 and 1
  EXPECT_EQ(coarse.b_arm_cells(), 1);
  EXPECT_EQ(coarse.c_arm_cells(), 1);
  // A unit body on a 0.25 grid: four samples.
  EXPECT_EQ(coarse.Cells(0, 2, Pose2()).a.size(), 4u);
  EXPECT_THROW(ObstacleField(arm, tenth, {.b_arm = -0.1, .c_arm = 0.2}), std::invalid_argument);
  EXPECT_THROW(ObstacleField(arm, tenth, {.b_arm = 0.1, .c_arm = std::nan("")}),
               std::invalid_argument);
}

// Count answers a candidate whose sectors lie in free space from the distance map without
// reading its cells. One occupied cell, frames all around it at every distance up to beyond
// the sectors' reach: each count is the reference's, zero and non-zero alike, for every
// variant and both kinds of outside.
TEST(SectorGeometryEdgeTest, CountsNearALoneOccupiedCellMatchTheReference) {
  const Manipulator arm = MakePaperManipulator(kModules);
  for (const bool outside_occupied : {false, true}) {
    SCOPED_TRACE(outside_occupied ? "outside occupied" : "outside free");
    std::vector<uint8_t> cells(100 * 100, 0);
    cells[50 * 100 + 50] = 1;  // the cell [5, 5.1) x [5, 5.1)
    const OccupancyGrid grid(Eigen::Vector2d(0, 0), 0.1, 100, 100, cells, outside_occupied);
    const ReferenceGrid reference = ReferenceOf(grid);
    const ObstacleField field(arm, grid);
    auto occupied = [&](const std::vector<Eigen::Vector2i>& sector) {
      int n = 0;
      for (const Eigen::Vector2i& c : sector) n += reference.Occupied(c.x(), c.y());
      return n;
    };
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    int zero = 0, nonzero = 0;
    for (int trial = 0; trial < 6000; ++trial) {
      const double angle = 2.0 * test::kPi * unit(rng);
      const double distance = 4.5 * unit(rng);
      const Pose2 frame(5.05 + distance * std::cos(angle), 5.05 + distance * std::sin(angle),
                        -test::kPi + 2.0 * test::kPi * unit(rng));
      const int module = trial % kModules;
      const int state = (trial / 3) % 5;
      const SectorCells sectors = field.Cells(module, state, frame);
      const int a = occupied(sectors.a), b = occupied(sectors.b), c = occupied(sectors.c);
      const SectorCounts abc = field.Count(module, state, frame, Avoidance::kABC);
      const SectorCounts ab = field.Count(module, state, frame, Avoidance::kAB);
      const SectorCounts only_a = field.Count(module, state, frame, Avoidance::kA);
      ASSERT_EQ(abc.a, a) << "trial " << trial;
      ASSERT_EQ(abc.b, b) << "trial " << trial;
      ASSERT_EQ(abc.c, c) << "trial " << trial;
      ASSERT_EQ(ab.a, a) << "trial " << trial;
      ASSERT_EQ(ab.b, b) << "trial " << trial;
      ASSERT_EQ(only_a.a, a) << "trial " << trial;
      (a + b + c > 0 ? nonzero : zero) += 1;
    }
    EXPECT_GT(zero, 1000);
    EXPECT_GT(nonzero, 100);
  }
}

TEST(SectorGeometryEdgeTest, EmptyGridHasNoObstacles) {
  const Manipulator arm = MakePaperManipulator(kModules);
  const ObstacleField field(arm, OccupancyGrid());
  const SectorCounts counts = field.Count(3, 1, Pose2(1, 2, 3), Avoidance::kABC);
  EXPECT_EQ(counts.a + counts.b + counts.c, 0);
  EXPECT_FALSE(field.BodyCollides(3, 1, Pose2(1, 2, 3)));
}

TEST(ObstacleStrengthTest, WeightsOfEquation11) {
  const SectorCounts counts{2, 3, 4};
  const SectorWeights paper;  // (1e10, 10, 1)
  EXPECT_EQ(paper.a, 1e10);
  EXPECT_EQ(paper.b, 10.0);
  EXPECT_EQ(paper.c, 1.0);
  EXPECT_EQ(ObstacleStrength(counts, paper, Avoidance::kNone), 0.0);
  EXPECT_EQ(ObstacleStrength(counts, paper, Avoidance::kA), 2e10);
  EXPECT_EQ(ObstacleStrength(counts, paper, Avoidance::kAB), 2e10 + 30.0);
  EXPECT_EQ(ObstacleStrength(counts, paper, Avoidance::kABC), 2e10 + 30.0 + 4.0);
  const SectorWeights custom{1.0, 2.0, 3.0};
  EXPECT_EQ(ObstacleStrength(counts, custom, Avoidance::kABC), 2.0 + 6.0 + 12.0);
  EXPECT_EQ(ObstacleStrength({0, 0, 0}, paper, Avoidance::kABC), 0.0);
  // Eq. 12: K_o = 1 / k_o, or 1 without obstacles.
  EXPECT_EQ(ObstacleFactor(0.0), 1.0);
  EXPECT_EQ(ObstacleFactor(4.0), 0.25);
  EXPECT_DOUBLE_EQ(ObstacleFactor(2e10), 5e-11);
  // One cell in A outweighs any plausible number of B and C cells.
  EXPECT_LT(ObstacleFactor(ObstacleStrength({1, 0, 0}, paper, Avoidance::kABC)),
            ObstacleFactor(ObstacleStrength({0, 500, 500}, paper, Avoidance::kABC)));
}

}  // namespace
}  // namespace densik

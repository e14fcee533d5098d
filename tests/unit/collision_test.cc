#include "densik/collision.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "test_geometry.h"

namespace densik {
namespace {

using test::ReferenceGrid;

// A grid and its independent twin, both made from the same list of occupied cells.
struct TwinGrids {
  OccupancyGrid grid;
  ReferenceGrid reference;
};

TwinGrids MakeGrids(const Eigen::Vector2d& origin, double resolution, int width, int height,
                    const std::vector<Eigen::Vector2i>& occupied, bool outside_occupied = false) {
  std::vector<uint8_t> cells(static_cast<size_t>(width) * height, 0);
  for (const Eigen::Vector2i& c : occupied) cells[static_cast<size_t>(c.y()) * width + c.x()] = 1;
  ReferenceGrid reference{origin, resolution, width, height, cells, outside_occupied};
  return {OccupancyGrid(origin, resolution, width, height, cells, outside_occupied), reference};
}

// The deterministic cases run on two grid frames: 0.1 cells at the origin, and 0.25 cells with
// an origin that is not a multiple of the resolution. Points are given in cell units.
struct GridFrame {
  Eigen::Vector2d origin;
  double resolution;
};

class EdgeRuleTest : public ::testing::TestWithParam<GridFrame> {
 protected:
  OccupancyGrid Grid(const std::vector<Eigen::Vector2i>& occupied, bool outside = false,
                     int width = 10, int height = 10) const {
    return OccupancyGrid(GetParam().origin, GetParam().resolution, width, height,
                         CellsOf(occupied, width, height), outside);
  }
  static std::vector<uint8_t> CellsOf(const std::vector<Eigen::Vector2i>& occupied, int width,
                                      int height) {
    std::vector<uint8_t> cells(static_cast<size_t>(width) * height, 0);
    for (const Eigen::Vector2i& c : occupied) cells[static_cast<size_t>(c.y()) * width + c.x()] = 1;
    return cells;
  }
  // World point of a position in cell units.
  Eigen::Vector2d W(double u, double v) const {
    return GetParam().origin + GetParam().resolution * Eigen::Vector2d(u, v);
  }
  bool Collides(const OccupancyGrid& grid, double u0, double v0, double u1, double v1) const {
    const bool forward = SegmentCollides(grid, W(u0, v0), W(u1, v1));
    const bool backward = SegmentCollides(grid, W(u1, v1), W(u0, v0));
    EXPECT_EQ(forward, backward) << "direction matters for (" << u0 << ", " << v0 << ")-(" << u1
                                 << ", " << v1 << ")";
    return forward;
  }
};

TEST_P(EdgeRuleTest, SegmentThroughACellInteriorCollides) {
  const OccupancyGrid grid = Grid({{3, 3}});
  EXPECT_TRUE(Collides(grid, 3.5, 1.0, 3.5, 6.0));   // vertical through the middle
  EXPECT_TRUE(Collides(grid, 1.0, 3.5, 6.0, 3.5));   // horizontal
  EXPECT_TRUE(Collides(grid, 2.2, 2.1, 4.1, 4.3));   // diagonal
  EXPECT_TRUE(Collides(grid, 3.2, 3.2, 3.8, 3.7));   // entirely inside
  EXPECT_TRUE(Collides(grid, 3.4, 3.6, 3.4, 3.6));   // a point inside
  EXPECT_TRUE(Collides(grid, 3.0, 3.5, 5.0, 3.5));   // starts on the left edge, goes in
  EXPECT_TRUE(Collides(grid, 3.0, 3.0, 4.0, 4.0));   // corner to corner: the diagonal
  EXPECT_FALSE(Collides(grid, 4.5, 1.0, 4.5, 6.0));  // next column
  EXPECT_FALSE(Collides(grid, 0.5, 0.5, 2.9, 2.9));  // stops short
  EXPECT_FALSE(Collides(grid, 3.0, 3.0, 3.0, 3.0));  // a point on the corner
  EXPECT_FALSE(Collides(grid, 3.5, 3.0, 3.5, 3.0));  // a point on an edge
  // Without any occupied cell nothing collides.
  EXPECT_FALSE(Collides(Grid({}), 0.5, 0.5, 9.5, 9.5));
}

TEST_P(EdgeRuleTest, SegmentAlongAGridLineNextToAnObstacleIsFree) {
  const OccupancyGrid grid = Grid({{3, 3}});
  EXPECT_FALSE(Collides(grid, 3.0, 0.0, 3.0, 8.0));  // along the left edge
  EXPECT_FALSE(Collides(grid, 4.0, 0.5, 4.0, 9.5));  // along the right edge
  EXPECT_FALSE(Collides(grid, 0.0, 3.0, 9.0, 3.0));  // along the bottom edge
  EXPECT_FALSE(Collides(grid, 1.5, 4.0, 7.5, 4.0));  // along the top edge
  EXPECT_FALSE(Collides(grid, 3.0, 3.0, 4.0, 3.0));  // exactly the bottom edge
  EXPECT_FALSE(Collides(grid, 4.0, 2.0, 4.0, 3.0));  // ends at a corner
  // Between two occupied cells sharing that edge: still only edges are touched.
  const OccupancyGrid pair = Grid({{2, 3}, {3, 3}, {3, 4}, {4, 4}});
  EXPECT_FALSE(Collides(pair, 3.0, 0.0, 3.0, 4.0));
  EXPECT_FALSE(Collides(pair, 3.0, 4.0, 9.0, 4.0));
  // Off the line by a visible amount, it collides.
  EXPECT_TRUE(Collides(grid, 3.01, 0.0, 3.01, 8.0));
  EXPECT_TRUE(Collides(grid, 0.0, 3.99, 9.0, 3.99));
}

TEST_P(EdgeRuleTest, SegmentThroughACornerBetweenDiagonalCells) {
  const OccupancyGrid diagonal = Grid({{0, 1}, {1, 0}});
  EXPECT_FALSE(Collides(diagonal, 0.0, 0.0, 2.0, 2.0));
  EXPECT_FALSE(Collides(diagonal, 0.5, 0.5, 1.5, 1.5));  // through the corner (1, 1)
  const OccupancyGrid anti = Grid({{0, 0}, {1, 1}});
  EXPECT_FALSE(Collides(anti, 0.0, 2.0, 2.0, 0.0));
  EXPECT_FALSE(Collides(anti, 0.2, 1.8, 1.7, 0.3));
  // But once a cell on the diagonal is occupied, the segment enters it.
  EXPECT_TRUE(Collides(Grid({{0, 1}, {1, 0}, {0, 0}}), 0.0, 0.0, 2.0, 2.0));
  EXPECT_TRUE(Collides(Grid({{0, 1}, {1, 0}, {1, 1}}), 0.0, 0.0, 2.0, 2.0));
  // A slightly steeper segment through the same corner region enters (0, 1).
  EXPECT_TRUE(Collides(diagonal, 0.0, 0.0, 1.9, 2.0));
}

TEST_P(EdgeRuleTest, SegmentClippingACornerCollidesWherePointSamplingMisses) {
  const std::vector<Eigen::Vector2i> occupied = {{1, 1}};
  const OccupancyGrid grid = Grid(occupied);
  // On the line u + v = 2.03, inside cell (1, 1) only for u in (1, 1.03): parameters
  // t in (0.615, 0.638) of the segment below.
  const double u0 = 0.2, v0 = 1.83, u1 = 1.5, v1 = 0.53;
  EXPECT_TRUE(Collides(grid, u0, v0, u1, v1));
  // Sampling eleven points along it (every 10% of its length) sees nothing.
  int sampled_hits = 0;
  for (int k = 0; k <= 10; ++k) {
    const double t = k / 10.0;
    sampled_hits += grid.OccupiedAt(W(u0 + t * (u1 - u0), v0 + t * (v1 - v0)));
  }
  EXPECT_EQ(sampled_hits, 0);
  // Ending just past the corner enters the cell; ending exactly on it does not.
  EXPECT_TRUE(Collides(grid, 0.0, 0.0, 1.01, 1.01));
  EXPECT_FALSE(Collides(grid, 0.0, 0.0, 1.0, 1.0));
  EXPECT_FALSE(Collides(grid, 0.0, 2.0, 1.0, 1.0));
}

TEST_P(EdgeRuleTest, OutsideTheGrid) {
  const OccupancyGrid open = Grid({}, /*outside=*/false);
  const OccupancyGrid closed = Grid({}, /*outside=*/true);
  EXPECT_FALSE(Collides(open, 5.0, 5.0, 12.0, 5.5));
  EXPECT_TRUE(Collides(closed, 5.0, 5.0, 12.0, 5.5));     // leaves through the right side
  EXPECT_TRUE(Collides(closed, 5.5, 5.5, 5.5, -0.5));     // leaves through the bottom
  EXPECT_TRUE(Collides(closed, -3.0, -3.0, -1.0, -2.0));  // entirely outside
  EXPECT_TRUE(Collides(closed, -0.5, 5.5, -0.5, 5.5));    // a point outside
  EXPECT_FALSE(Collides(open, -3.0, -3.0, -1.0, -2.0));
  EXPECT_FALSE(Collides(closed, 0.5, 0.5, 9.5, 9.5));   // inside
  EXPECT_FALSE(Collides(closed, 5.0, 5.0, 10.0, 5.5));  // ends on the boundary
  // Along the boundary: only the edges of the outside cells are touched (edge rule).
  EXPECT_FALSE(Collides(closed, 0.0, 2.0, 0.0, 8.0));
  EXPECT_FALSE(Collides(closed, 1.0, 10.0, 9.0, 10.0));
  // Obstacles outside the grid never make an open grid collide; occupied cells inside still do.
  const OccupancyGrid with_cell = Grid({{9, 5}}, false);
  EXPECT_TRUE(Collides(with_cell, 5.0, 5.5, 15.0, 5.5));
  EXPECT_FALSE(Collides(with_cell, 5.0, 4.5, 15.0, 4.5));
}

TEST_P(EdgeRuleTest, SegmentCellsListsTheEnteredCellsByColumnThenRow) {
  const OccupancyGrid grid = Grid({});
  auto cells = [&](double u0, double v0, double u1, double v1) {
    return SegmentCells(grid, W(u0, v0), W(u1, v1));
  };
  using Cells = std::vector<Eigen::Vector2i>;
  EXPECT_EQ(cells(0.5, 2.5, 4.5, 2.5), (Cells{{0, 2}, {1, 2}, {2, 2}, {3, 2}, {4, 2}}));
  EXPECT_EQ(cells(4.5, 2.5, 0.5, 2.5), (Cells{{0, 2}, {1, 2}, {2, 2}, {3, 2}, {4, 2}}));
  EXPECT_EQ(cells(1.5, 3.5, 1.5, 0.5), (Cells{{1, 0}, {1, 1}, {1, 2}, {1, 3}}));
  EXPECT_EQ(cells(0.0, 0.0, 2.0, 2.0), (Cells{{0, 0}, {1, 1}}));
  EXPECT_EQ(cells(0.5, 0.5, 2.5, 1.5), (Cells{{0, 0}, {1, 0}, {1, 1}, {2, 1}}));
  EXPECT_TRUE(cells(3.0, 0.0, 3.0, 9.0).empty());
  EXPECT_EQ(cells(2.5, 2.5, 2.5, 2.5), (Cells{{2, 2}}));
  // Clipped to the grid.
  EXPECT_EQ(cells(-5.0, 0.5, 1.5, 0.5), (Cells{{0, 0}, {1, 0}}));
  EXPECT_EQ(cells(8.5, 9.5, 12.0, 9.5), (Cells{{8, 9}, {9, 9}}));
  EXPECT_TRUE(cells(-5.0, -5.0, -1.0, -1.0).empty());
}

INSTANTIATE_TEST_SUITE_P(TwoFrames, EdgeRuleTest,
                         ::testing::Values(GridFrame{{0.0, 0.0}, 0.1},
                                           GridFrame{{-1.3, 0.7}, 0.25}),
                         [](const ::testing::TestParamInfo<GridFrame>& info) {
                           return info.index == 0 ? std::string("Tenth") : std::string("Quarter");
                         });

// True when a coordinate in cell units is within `margin` of a grid line.
bool NearLine(double u, double margin) { return std::abs(u - std::round(u)) < margin; }

// True when the segment (cell units) passes within `margin` of a grid vertex or runs within
// `margin` of a grid line at an end point: the cases where floating-point rounding, or the
// library's deliberate snapping of coordinates within 1e-9 cells to the lines, could
// legitimately decide differently from the exact reference.
bool Ambiguous(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double margin) {
  if (NearLine(a.x(), margin) || NearLine(a.y(), margin) || NearLine(b.x(), margin) ||
      NearLine(b.y(), margin)) {
    return true;
  }
  for (int axis = 0; axis < 2; ++axis) {
    const int other = 1 - axis;
    const double lo = std::min(a[axis], b[axis]), hi = std::max(a[axis], b[axis]);
    if (hi - lo < 1e-12) continue;
    for (double line = std::ceil(lo); line <= hi; line += 1.0) {
      const double t = (line - a[axis]) / (b[axis] - a[axis]);
      if (NearLine(a[other] + t * (b[other] - a[other]), margin)) return true;
    }
  }
  return false;
}

struct RandomCase {
  Eigen::Vector2d origin;
  double resolution;
  int width, height;
  bool outside_occupied;
  uint32_t seed;
};

class RandomCrossCheckTest : public ::testing::TestWithParam<RandomCase> {};

// Thousands of random segments of length 0-2 (world units) over a random grid with 20%
// occupancy, compared with the independent segment-versus-open-square test.
TEST_P(RandomCrossCheckTest, AgreesWithIndependentClipping) {
  const RandomCase& rc = GetParam();
  std::mt19937 rng(rc.seed);
  std::bernoulli_distribution occupied(0.2);
  std::vector<Eigen::Vector2i> cells;
  for (int iy = 0; iy < rc.height; ++iy) {
    for (int ix = 0; ix < rc.width; ++ix) {
      if (occupied(rng)) cells.emplace_back(ix, iy);
    }
  }
  const TwinGrids twins =
      MakeGrids(rc.origin, rc.resolution, rc.width, rc.height, cells, rc.outside_occupied);
  const ReferenceGrid& ref = twins.reference;
  const double w = rc.width * rc.resolution, h = rc.height * rc.resolution;
  std::uniform_real_distribution<double> ux(rc.origin.x() - 0.3, rc.origin.x() + w + 0.3);
  std::uniform_real_distribution<double> uy(rc.origin.y() - 0.3, rc.origin.y() + h + 0.3);
  std::uniform_real_distribution<double> length(0.0, 2.0);
  std::uniform_real_distribution<double> angle(-test::kPi, test::kPi);
  std::uniform_int_distribution<int> kind(0, 9);
  int checked = 0, collisions = 0, skipped = 0;
  while (checked < 5000) {
    const Eigen::Vector2d a(ux(rng), uy(rng));
    Eigen::Vector2d b;
    switch (kind(rng)) {
      case 0:  // a point
        b = a;
        break;
      case 1:  // horizontal, off the grid lines
        b = a + Eigen::Vector2d(length(rng), 0.0);
        break;
      case 2:  // vertical
        b = a + Eigen::Vector2d(0.0, -length(rng));
        break;
      default: {
        const double l = length(rng), t = angle(rng);
        b = a + l * Eigen::Vector2d(std::cos(t), std::sin(t));
      }
    }
    if (Ambiguous(ref.ToCells(a), ref.ToCells(b), 1e-7)) {
      ++skipped;
      continue;
    }
    ++checked;
    const bool expected = ref.SegmentCollides(a, b);
    collisions += expected;
    ASSERT_EQ(SegmentCollides(twins.grid, a, b), expected)
        << "segment (" << a.transpose() << ")-(" << b.transpose() << ")";
    ASSERT_EQ(SegmentCells(twins.grid, a, b), ref.CellsEntered(a, b))
        << "segment (" << a.transpose() << ")-(" << b.transpose() << ")";
    // A body polyline of two pieces collides when either piece does.
    const Eigen::Vector2d c = b + Eigen::Vector2d(0.05, 0.31);
    if (!Ambiguous(ref.ToCells(b), ref.ToCells(c), 1e-7)) {
      const Pose2 frame(0.3, -0.2, 0.4);
      const Eigen::Vector2d pa = frame.Between(Pose2(a.x(), a.y(), 0)).translation();
      const Eigen::Vector2d pb = frame.Between(Pose2(b.x(), b.y(), 0)).translation();
      const Eigen::Vector2d pc = frame.Between(Pose2(c.x(), c.y(), 0)).translation();
      const std::vector<Eigen::Vector2d> body = {pa, pb, pc};
      // Rounding through the frame moves the points by ~1e-16: still far from the lines.
      ASSERT_EQ(BodyCollides(twins.grid, frame, body), expected || ref.SegmentCollides(b, c));
    }
  }
  // The cases are not all trivially one way.
  EXPECT_GT(collisions, checked / 5);
  EXPECT_LT(collisions, checked * 19 / 20);
  EXPECT_LT(skipped, checked / 10);
  RecordProperty("colliding", collisions);
}

INSTANTIATE_TEST_SUITE_P(Grids, RandomCrossCheckTest,
                         ::testing::Values(RandomCase{{0.0, 0.0}, 0.1, 40, 30, false, 1},
                                           RandomCase{{-0.73, 0.41}, 0.1, 40, 30, true, 2},
                                           RandomCase{{-1.3, 0.7}, 0.25, 16, 12, false, 3},
                                           RandomCase{{2.0, -6.0}, 0.25, 16, 12, true, 4}));

// Found by tests/fuzz (put_obstacle_map, UBSan): a map with its origin at x = 1e308 put the arm
// near (0, 0) more than the double range of cells from the grid; the clip computed inf - inf
// and converted the NaN to an integer.
TEST(FarSegmentTest, GridCoordinatesBeyondTheDoubleRange) {
  std::vector<uint8_t> cells(24 * 24, 1);
  const OccupancyGrid far(Eigen::Vector2d(1e308, -2.0), 0.0055626846462680036, 24, 24, cells);
  EXPECT_FALSE(SegmentCollides(far, Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0)));
  EXPECT_TRUE(SegmentCells(far, Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0)).empty());
  EXPECT_EQ(far.CellOf(Eigen::Vector2d(0, 0)).x(), std::numeric_limits<int>::min());
  const OccupancyGrid far_walled(Eigen::Vector2d(1e308, -2.0), 0.0055626846462680036, 24, 24, cells,
                                 /*outside_occupied=*/true);
  EXPECT_TRUE(SegmentCollides(far_walled, Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0)));

  // A segment that does cross a grid of cells of 1e-300, its ends 1e310 cells away on either
  // side: the part on the grid is traced, through row 5 only.
  std::vector<uint8_t> one(10 * 10, 0);
  one[5 * 10 + 3] = 1;  // cell (3, 5)
  const OccupancyGrid tiny(Eigen::Vector2d(0, 0), 1e-300, 10, 10, one);
  const Eigen::Vector2d a(-1e10, 5.5e-300), b(1e10, 5.5e-300);
  EXPECT_TRUE(SegmentCollides(tiny, a, b));
  const std::vector<Eigen::Vector2i> entered = SegmentCells(tiny, a, b);
  ASSERT_EQ(entered.size(), 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(entered[static_cast<size_t>(i)], Eigen::Vector2i(i, 5));
  // The same line one row up misses the occupied cell.
  EXPECT_FALSE(
      SegmentCollides(tiny, Eigen::Vector2d(-1e10, 6.5e-300), Eigen::Vector2d(1e10, 6.5e-300)));
}

TEST(BodyCollidesTest, FollowsTheFrameAndEveryPieceOfThePolyline) {
  // 0.1 grid at the origin, one occupied cell covering [0.5, 0.6) x [0.3, 0.4).
  const TwinGrids twins = MakeGrids({0.0, 0.0}, 0.1, 10, 10, {{5, 3}});
  const std::vector<Eigen::Vector2d> l_shape = {{0.0, 0.0}, {0.3, 0.0}, {0.3, 0.3}};
  // Frame at (0.2, 0.05): the vertical piece runs along x = 0.5 (a grid line): free.
  EXPECT_FALSE(BodyCollides(twins.grid, Pose2(0.2, 0.05, 0.0), l_shape));
  // Shifted by half a cell, the vertical piece passes through the cell.
  EXPECT_TRUE(BodyCollides(twins.grid, Pose2(0.25, 0.05, 0.0), l_shape));
  // Rotated by 90 degrees about (0.85, 0.05), the L points left and up: its second piece
  // runs from (0.85, 0.35) to (0.55, 0.35), through the cell.
  EXPECT_TRUE(BodyCollides(twins.grid, Pose2(0.85, 0.05, test::kPi / 2), l_shape));
  // A single-point body collides only strictly inside an occupied cell.
  const std::vector<Eigen::Vector2d> point = {{0.0, 0.0}};
  EXPECT_TRUE(BodyCollides(twins.grid, Pose2(0.55, 0.35, 1.0), point));
  EXPECT_FALSE(BodyCollides(twins.grid, Pose2(0.5, 0.35, 1.0), point));
  EXPECT_FALSE(BodyCollides(twins.grid, Pose2(0.55, 0.35, 1.0), {}));
}

TEST(FirstCollidingModuleTest, StraightArmOnAndOffAGridLine) {
  const Manipulator arm = MakePaperManipulator(17);
  const std::vector<int> straight(17, 2);
  // Grid over x in [-1, 19), y in [-6.05, 12.95): the x axis runs through the middle of row
  // 60. Cell (65, 60) covers [5.5, 5.6) x [-0.05, 0.05): on module 5's body (x from 5 to 6).
  {
    const TwinGrids twins = MakeGrids({-1.0, -6.05}, 0.1, 200, 190, {{65, 60}, {105, 60}});
    EXPECT_EQ(FirstCollidingModule(twins.grid, arm, straight), 5);
  }
  {
    const TwinGrids twins = MakeGrids({-1.0, -6.05}, 0.1, 200, 190, {{105, 60}});
    EXPECT_EQ(FirstCollidingModule(twins.grid, arm, straight), 9);
  }
  {
    // The tip at (17, 0): a cell beyond it does not count, one just before it does.
    EXPECT_EQ(FirstCollidingModule(MakeGrids({-1.0, -6.05}, 0.1, 200, 190, {{180, 60}}).grid, arm,
                                   straight),
              -1);
    EXPECT_EQ(FirstCollidingModule(MakeGrids({-1.0, -6.05}, 0.1, 200, 190, {{179, 60}}).grid, arm,
                                   straight),
              16);
  }
  // Grid with origin (-1, -6): the x axis is the line between rows 59 and 60. Fill both rows
  // along the whole arm: the straight arm only touches edges and is free.
  std::vector<Eigen::Vector2i> both_sides;
  for (int ix = 0; ix < 200; ++ix) {
    both_sides.emplace_back(ix, 59);
    both_sides.emplace_back(ix, 60);
  }
  const TwinGrids lined = MakeGrids({-1.0, -6.0}, 0.1, 200, 190, both_sides);
  EXPECT_EQ(FirstCollidingModule(lined.grid, arm, straight), -1);
  // Any bend leaves the line into an occupied row.
  std::vector<int> bent = straight;
  bent[7] = 3;
  EXPECT_EQ(FirstCollidingModule(lined.grid, arm, bent), 7);
  EXPECT_THROW(FirstCollidingModule(lined.grid, arm, std::vector<int>(16, 2)),
               std::invalid_argument);
  EXPECT_THROW(FirstCollidingModule(lined.grid, arm, std::vector<int>(17, 5)),
               std::invalid_argument);
}

TEST(FirstCollidingModuleTest, MatchesTheIndependentCheckOnRandomConfigurations) {
  const Manipulator arm = MakePaperManipulator(17);
  const std::vector<Circle> circles = RandomCircleField(7);
  const OccupancyGrid grid = RasterizeCircles(circles, {-1.0, -6.0}, 0.1, 200, 190);
  const ReferenceGrid ref{grid.origin(), grid.resolution(), grid.width(),
                          grid.height(), grid.cells(),      false};
  std::mt19937 rng(99);
  std::uniform_int_distribution<int> state(0, 4);
  int colliding = 0;
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<int> states(17);
    for (int& s : states) s = state(rng);
    const std::vector<test::Frame> frames = test::ChainFrames(test::PaperJoints(states));
    const int expected = ref.FirstCollidingBody({0.0, 0.0}, frames);
    colliding += expected >= 0;
    ASSERT_EQ(FirstCollidingModule(grid, arm, states), expected) << "trial " << trial;
  }
  EXPECT_GT(colliding, 10);
  EXPECT_LT(colliding, 490);
}

}  // namespace
}  // namespace densik

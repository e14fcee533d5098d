// Grids with a yaw: the same world as an axis-aligned grid gives the same answers, and the
// exact collision test agrees with fine point sampling at any yaw.
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "densik/collision.h"
#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/section_densities.h"
#include "densik/sectors.h"
#include "densik/solver.h"

namespace densik {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2;

// A field of discs on an axis-aligned grid; origin off the 1/8 lattice so that no sample point
// of the arm falls on a grid line.
OccupancyGrid AxisAligned() {
  const std::vector<Circle> circles = RandomCircleField(7);
  return RasterizeCircles(circles, {-1.03125, -6.03125}, 0.125, 160, 152);
}

// The same cells as `g`, stored in a grid turned by 90 degrees: cell (i, j) of the rotated grid
// covers x in origin.x - [j + 1, j] r, y in origin.y + [i, i + 1] r, which is cell
// (w - 1 - j, i) of `g` when origin = g.origin + (w r, 0).
OccupancyGrid TurnedBy90(const OccupancyGrid& g) {
  const int w = g.width(), h = g.height();
  std::vector<uint8_t> cells(static_cast<size_t>(w) * h);
  for (int j = 0; j < w; ++j) {
    for (int i = 0; i < h; ++i) cells[i + static_cast<size_t>(j) * h] = g.Occupied(w - 1 - j, i);
  }
  const Eigen::Vector2d origin = g.origin() + Eigen::Vector2d(w * g.resolution(), 0.0);
  return OccupancyGrid(origin, g.resolution(), h, w, std::move(cells), false, kHalfPi);
}

TEST(RotatedGridTest, NinetyDegreesPermutesCellsExactly) {
  const OccupancyGrid g = AxisAligned();
  const OccupancyGrid r = TurnedBy90(g);
  EXPECT_EQ(r.cos_yaw(), 0.0);
  EXPECT_EQ(r.sin_yaw(), 1.0);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> x(-2, 20), y(-7, 14);
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector2d p(x(rng), y(rng));
    ASSERT_EQ(g.OccupiedAt(p), r.OccupiedAt(p)) << p.transpose();
  }
}

TEST(RotatedGridTest, NinetyDegreesGivesTheSameVerdictsAndAnswers) {
  const OccupancyGrid g = AxisAligned();
  const OccupancyGrid r = TurnedBy90(g);
  const Manipulator arm = MakePaperManipulator(17);
  const SectionDensities densities = SectionDensities::Build(arm);
  const Solver solver(arm, densities);
  const ObstacleField field_g(arm, g), field_r(arm, r);
  int compared = 0, free = 0;
  for (int n = 0; n < 8400; n += 97) {
    const int i = n / (14 * 30), j = (n / 30) % 14, k = n % 30;
    const Pose2 target(18.0 * i / 19.0, 12.0 * j / 13.0,
                       -std::numbers::pi + 2 * std::numbers::pi * k / 30);
    for (Avoidance a : {Avoidance::kA, Avoidance::kAB, Avoidance::kABC}) {
      SolveOptions options;
      options.avoidance = a;
      const Solution sg = solver.Solve(target, &field_g, options);
      const Solution sr = solver.Solve(target, &field_r, options);
      ASSERT_EQ(sg.states, sr.states) << "target " << n;
      ASSERT_EQ(sg.collision_free, sr.collision_free);
      ASSERT_EQ(FirstCollidingModule(g, arm, sg.states), FirstCollidingModule(r, arm, sg.states));
      free += sg.collision_free;
      ++compared;
    }
  }
  EXPECT_GT(free, 0);
  EXPECT_LT(free, compared);  // the field blocks some answers: the comparison has teeth
}

// Fine sampling along a segment: occupied if any sample's cell is. Sampling can miss a corner
// clipped by less than its step, so only segments on which two steps agree are compared.
bool SampledCollides(const OccupancyGrid& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                     int samples) {
  for (int s = 0; s <= samples; ++s) {
    const double t = static_cast<double>(s) / samples;
    if (grid.OccupiedAt(a + t * (b - a))) return true;
  }
  return false;
}

TEST(RotatedGridTest, GeneralYawAgreesWithPointSampling) {
  const OccupancyGrid base = AxisAligned();
  const OccupancyGrid g(base.origin(), base.resolution(), base.width(), base.height(), base.cells(),
                        false, 0.3);
  EXPECT_EQ(g.yaw(), 0.3);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> x(-8, 20), y(-8, 16), step(-1.0, 1.0);
  int hits = 0, checked = 0;
  for (int k = 0; k < 4000; ++k) {
    const Eigen::Vector2d a(x(rng), y(rng));
    const Eigen::Vector2d b = a + Eigen::Vector2d(step(rng), step(rng));
    const bool coarse = SampledCollides(g, a, b, 2000);
    const bool fine = SampledCollides(g, a, b, 20000);
    if (coarse != fine) continue;  // grazes a corner: sampling cannot decide
    ASSERT_EQ(SegmentCollides(g, a, b), fine) << a.transpose() << " -> " << b.transpose();
    hits += fine;
    ++checked;
  }
  EXPECT_GT(hits, 100);
  EXPECT_GT(checked, 3900);
  // A cell's centre maps back to the cell, and a point just inside each corner too.
  for (int iy = 0; iy < g.height(); iy += 17) {
    for (int ix = 0; ix < g.width(); ix += 13) {
      EXPECT_EQ(g.CellOf(g.CellCenter(ix, iy)), Eigen::Vector2i(ix, iy));
      EXPECT_EQ(g.OccupiedAt(g.CellCenter(ix, iy)), g.Occupied(ix, iy));
    }
  }
  // The world point R(0.3) (u, v) r + origin has grid coordinates (u, v).
  const double c = std::cos(0.3), s = std::sin(0.3), r = g.resolution();
  const Eigen::Vector2d p =
      g.origin() + r * Eigen::Vector2d(c * 10.5 - s * 20.25, s * 10.5 + c * 20.25);
  EXPECT_EQ(g.CellOf(p), Eigen::Vector2i(10, 20));
}

TEST(RotatedGridTest, SectorCountsFollowTheRotation) {
  // A single occupied cell; a module lying on it counts it in sector A in the rotated grid
  // exactly where the world puts it.
  std::vector<uint8_t> cells(40 * 40, 0);
  cells[20 + 5 * 40] = 1;  // cell (20, 5)
  const double yaw = 0.7;
  const OccupancyGrid g({0.0, 0.0}, 0.1, 40, 40, cells, false, yaw);
  const Manipulator arm = MakePaperManipulator(3);
  const ObstacleField field(arm, g);
  const Eigen::Vector2d centre = g.CellCenter(20, 5);
  // Module 0's states: a body from its frame along its x axis; place the frame so that the
  // body passes through the cell's centre, in the cell's direction.
  const double heading = std::atan2(centre.y(), centre.x());
  const Pose2 on(centre.x() - 0.5 * std::cos(heading), centre.y() - 0.5 * std::sin(heading),
                 heading);
  const Pose2 away(centre.x() + 3.0, centre.y() + 3.0, heading);
  bool counted = false;
  for (int state = 0; state < static_cast<int>(arm.module(0).states.size()); ++state) {
    const bool collides = BodyCollides(g, on, arm.module(0).states[state].body);
    const SectorCounts near = field.Count(0, state, on, Avoidance::kA);
    // A's samples lie on the body: one in the occupied cell means the body enters it.
    if (near.a > 0) {
      EXPECT_TRUE(collides) << "state " << state;
    }
    counted = counted || near.a > 0;
    EXPECT_EQ(field.Count(0, state, away, Avoidance::kA).a, 0);
  }
  EXPECT_TRUE(counted);
}

}  // namespace
}  // namespace densik

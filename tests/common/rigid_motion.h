// Obstacle grids moved by a rigid motion of the plane, for the tests that move a base, its
// targets and its obstacles together and expect the same states.
#pragma once

#include <cstdint>
#include <vector>

#include "densik/obstacle_map.h"
#include "densik/se2.h"

namespace densik::test {

/// The grid turned by quarter_turns * 90 degrees about the world origin, then moved by
/// (tx, ty), as a grid without yaw: an exact permutation of its cells with a moved origin.
inline OccupancyGrid QuarterTurned(const OccupancyGrid& g, int quarter_turns, double tx,
                                   double ty) {
  OccupancyGrid grid = g;
  for (int q = 0; q < quarter_turns; ++q) {
    // (x, y) -> (-y, x): cell (i, j) becomes (H - 1 - j, i) of a grid H wide and W high.
    const int w = grid.width(), h = grid.height();
    std::vector<uint8_t> cells(grid.cells().size());
    for (int j = 0; j < h; ++j) {
      for (int i = 0; i < w; ++i) {
        cells[static_cast<size_t>(i * h + (h - 1 - j))] =
            grid.cells()[static_cast<size_t>(j * w + i)];
      }
    }
    const Eigen::Vector2d origin(-(grid.origin().y() + h * grid.resolution()), grid.origin().x());
    grid = OccupancyGrid(origin, grid.resolution(), h, w, cells, grid.outside_occupied());
  }
  return OccupancyGrid(grid.origin() + Eigen::Vector2d(tx, ty), grid.resolution(), grid.width(),
                       grid.height(), grid.cells(), grid.outside_occupied());
}

/// The grid moved by any rigid motion: the same cells, its origin moved and its yaw turned.
inline OccupancyGrid RigidlyMoved(const OccupancyGrid& grid, const Pose2& motion) {
  return OccupancyGrid(motion * grid.origin(), grid.resolution(), grid.width(), grid.height(),
                       grid.cells(), grid.outside_occupied(), grid.yaw() + motion.theta());
}

}  // namespace densik::test

// Exact collision tests between manipulator bodies and occupancy grids.
//
// The edge rule (docs/DESIGN.md section 2): a body collides when it enters the open interior of an
// occupied cell. Touching only an edge or a corner does not count, so a straight arm along a
// grid line next to an obstacle is free. Coordinates within 1e-9 cells of a grid line are
// taken to lie on it, so that poses computed in floating point behave as their exact values.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/se2.h"

namespace densik {

/// Cells of the grid (inside its bounds) whose open interior the segment a-b enters, ordered
/// by column then row. Exposed for tests and drawing.
std::vector<Eigen::Vector2i> SegmentCells(const OccupancyGrid& grid, const Eigen::Vector2d& a,
                                          const Eigen::Vector2d& b);

/// Whether the segment a-b (world frame) enters an occupied cell. A segment leaving the grid
/// counts as colliding when the outside is occupied.
bool SegmentCollides(const OccupancyGrid& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b);

/// Whether a body polyline (in the frame `frame`) enters an occupied cell.
bool BodyCollides(const OccupancyGrid& grid, const Pose2& frame,
                  std::span<const Eigen::Vector2d> body);

/// Index of the first module (base first) whose body collides in the configuration `states`,
/// or -1 when the configuration is collision-free.
/// @throws std::invalid_argument when `states` is not valid for the manipulator.
int FirstCollidingModule(const OccupancyGrid& grid, const Manipulator& manipulator,
                         std::span<const int> states);

}  // namespace densik

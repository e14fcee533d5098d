// Where the tools get their obstacles and targets: map_server files, the paper's random circle
// fields, target CSV files or the paper's target grid.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "densik/obstacle_map.h"
#include "densik/se2.h"

namespace densik::tools {

/// The grid the paper's circle fields are drawn on (as densik-sim): origin (-1, -6), cells of
/// 0.1, 200 x 190, covering every centre the field may hold plus the largest radius.
inline constexpr double kFieldOriginX = -1.0;
inline constexpr double kFieldOriginY = -6.0;
inline constexpr double kFieldResolution = 0.1;
inline constexpr int kFieldWidth = 200;
inline constexpr int kFieldHeight = 190;

/// A random field of `circles` discs (radius 0.3-1.0, centres as in the paper) drawn with
/// `seed`, rasterized on the field grid. The same seed gives the same field everywhere.
/// @throws std::invalid_argument when circles < 0.
OccupancyGrid CircleFieldGrid(int circles, uint64_t seed);

/// The paper's target grid: 20 x 14 x 30 poses, x = 18 i / 19,
/// y = 12 j / 13, theta = -pi + 2 pi k / 30.
std::vector<Pose2> PaperTargets();

/// Targets whose position lies in a free cell of `grid` (the benchmark skips the others).
std::vector<Pose2> FreeTargets(const std::vector<Pose2>& targets, const OccupancyGrid& grid);

}  // namespace densik::tools

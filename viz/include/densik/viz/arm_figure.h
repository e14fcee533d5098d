// An arm over its obstacle map: the occupied cells, each drawn configuration's chain from the
// base through its module frames with its joints, and its target pose with the heading.
#pragma once

#include <string>
#include <vector>

#include "densik/obstacle_map.h"
#include "densik/se2.h"

namespace densik::viz {

/// One configuration drawn, in its colour (e.g. "#1f77b4").
struct DrawnArm {
  std::vector<Pose2> frames;  ///< The module frames, base excluded.
  Pose2 target;
  std::string colour;
};

struct ArmFigure {
  const OccupancyGrid* grid = nullptr;  ///< Null: free space.
  Pose2 base;
  std::vector<DrawnArm> arms;
  std::string caption;
};

/// The figure as SVG, world y up, 800 pixels along its longer side: everything drawn (the
/// whole grid, the base, every frame and target) with a margin of one length unit.
std::string ArmFigureSvg(const ArmFigure& figure);

}  // namespace densik::viz

// SVG drawings for the tools: an arm over its obstacle map.
#pragma once

#include <span>
#include <string>

#include "densik/obstacle_map.h"
#include "densik/se2.h"

namespace densik::tools {

/// An SVG of a configuration: the occupied cells of `grid` (may be null: free space), the chain
/// from `base` through the module frames (red when it collides), the joints and the target
/// pose with its heading. World y points up.
std::string ArmSvg(const OccupancyGrid* grid, const Pose2& base, std::span<const Pose2> frames,
                   const Pose2& target, bool collision_free, const std::string& caption);

}  // namespace densik::tools

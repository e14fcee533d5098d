// The content digest of an occupancy grid, computed exactly as densik-server computes a map_id,
// so that the client can name a map by id before (or without) uploading it.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "densik/obstacle_map.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik {

/// SHA-256 of CanonicalGridBytes as 64 lowercase hexadecimal digits: the map_id
/// PutObstacleMap returns for this grid.
std::string GridDigestHex(const OccupancyGrid& grid);
/// @copydoc GridDigestHex(const OccupancyGrid&)
std::string GridDigestHex(const v1::OccupancyGrid& grid);

}  // namespace densik

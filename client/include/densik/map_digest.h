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

/// The canonical byte encoding of a grid that its map_id hashes: the tag
/// "densik.v1.OccupancyGrid\n", origin x, origin y and resolution as IEEE-754 doubles
/// (little-endian, -0 written as +0), width and height as little-endian uint32, then one byte
/// per cell normalized to 0 (free) or 1 (occupied), row-major. outside_occupied is not part of
/// it (a per-request option).
std::vector<uint8_t> CanonicalGridBytes(double origin_x, double origin_y, double resolution,
                                        uint32_t width, uint32_t height,
                                        std::span<const uint8_t> cells);

/// SHA-256 of CanonicalGridBytes as 64 lowercase hexadecimal digits: the map_id
/// PutObstacleMap returns for this grid.
std::string GridDigestHex(const OccupancyGrid& grid);
/// @copydoc GridDigestHex(const OccupancyGrid&)
std::string GridDigestHex(const v1::OccupancyGrid& grid);

}  // namespace densik

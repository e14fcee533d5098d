// Core poses and grids in their densik.v1 messages, for the server, the client library, the
// tools and the tests. Reading a grid from a request, with its checks, is request_validation.h.
#pragma once

#include "densik/obstacle_map.h"
#include "densik/se2.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::wire {

/// Writes `pose` into `out`: x, y and theta as the pose holds them (theta in [-pi, pi)).
void ToWire(const Pose2& pose, v1::Pose2D* out);
v1::Pose2D ToWire(const Pose2& pose);
/// The pose a message holds, unchecked (a server's answer; requests go through ToPose).
Pose2 FromWire(const v1::Pose2D& pose);

/// A core grid on the wire: origin, resolution, size and the cells as 0/1 bytes (row-major,
/// as OccupancyGrid holds them). Whether cells beyond the grid count as occupied is a field of
/// the request, not of the grid.
v1::OccupancyGrid ToWire(const OccupancyGrid& grid);

}  // namespace densik::wire

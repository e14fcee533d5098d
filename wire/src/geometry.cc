#include "densik/wire/geometry.h"

#include <cstdint>
#include <string>

namespace densik::wire {

void ToWire(const Pose2& pose, v1::Pose2D* out) {
  out->set_x(pose.x());
  out->set_y(pose.y());
  out->set_theta(pose.theta());
}

v1::Pose2D ToWire(const Pose2& pose) {
  v1::Pose2D out;
  ToWire(pose, &out);
  return out;
}

Pose2 FromWire(const v1::Pose2D& pose) { return Pose2(pose.x(), pose.y(), pose.theta()); }

v1::OccupancyGrid ToWire(const OccupancyGrid& grid) {
  v1::OccupancyGrid out;
  out.mutable_origin()->set_x(grid.origin().x());
  out.mutable_origin()->set_y(grid.origin().y());
  out.set_resolution(grid.resolution());
  out.set_yaw(grid.yaw());
  out.set_width(static_cast<uint32_t>(grid.width()));
  out.set_height(static_cast<uint32_t>(grid.height()));
  out.set_cells(std::string(grid.cells().begin(), grid.cells().end()));
  return out;
}

}  // namespace densik::wire

// Poses and grids to their messages and back (a grid back through request validation).
#include "densik/wire/geometry.h"

#include <gtest/gtest.h>

#include "densik/wire/request_validation.h"

namespace densik::wire {
namespace {

TEST(WireGeometry, PoseRoundTrip) {
  const Pose2 pose(1.25, -3.5, 2.0);
  const v1::Pose2D wire = ToWire(pose);
  EXPECT_EQ(wire.x(), pose.x());
  EXPECT_EQ(wire.theta(), pose.theta());
  const Pose2 back = FromWire(wire);
  EXPECT_EQ(back.x(), pose.x());
  EXPECT_EQ(back.y(), pose.y());
  EXPECT_EQ(back.theta(), pose.theta());
  Pose2 validated;
  ASSERT_TRUE(ToPose(wire, "target", &validated).ok());
  EXPECT_EQ(validated.theta(), pose.theta());
}

TEST(WireGeometry, GridRoundTrip) {
  const OccupancyGrid grid(Eigen::Vector2d(-1.0, 2.0), 0.5, 3, 2, {0, 1, 1, 0, 0, 1});
  const v1::OccupancyGrid wire = ToWire(grid);
  EXPECT_EQ(wire.width(), 3u);
  EXPECT_EQ(wire.height(), 2u);
  EXPECT_EQ(wire.cells(), std::string("\0\1\1\0\0\1", 6));
  OccupancyGrid back;
  ASSERT_TRUE(ToGrid(wire, "grid", {}, /*outside_occupied=*/true, &back).ok());
  EXPECT_EQ(back.origin(), grid.origin());
  EXPECT_EQ(back.resolution(), grid.resolution());
  EXPECT_EQ(back.cells(), grid.cells());
  EXPECT_TRUE(back.outside_occupied());
}

TEST(WireGeometry, GridYawRoundTrip) {
  const OccupancyGrid grid(Eigen::Vector2d(1.0, -2.0), 0.25, 2, 1, {1, 0}, false, 0.3);
  const v1::OccupancyGrid wire = ToWire(grid);
  EXPECT_EQ(wire.yaw(), 0.3);
  OccupancyGrid back;
  ASSERT_TRUE(ToGrid(wire, "grid", {}, false, &back).ok());
  EXPECT_EQ(back.yaw(), 0.3);
  EXPECT_EQ(back.cells(), grid.cells());
  // An unrotated grid leaves the field at its default.
  EXPECT_EQ(ToWire(OccupancyGrid(Eigen::Vector2d(0, 0), 1.0, 1, 1, {0})).yaw(), 0.0);
}

}  // namespace
}  // namespace densik::wire

// A Solve answer on the wire: the server's conversion (densik/wire/response.h) and the client's
// (densik::ToSolveResult) give back every figure of the solution exactly, the frames travel
// packed in field 12, and a malformed frames field cannot make the client read past its end.
// The other way, the poses and grids a client sends (densik/wire/geometry.h) arrive as the
// server reads them (ToPose, ToGrid) unchanged.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>

#include "densik/client.h"
#include "densik/manipulator.h"
#include "densik/wire/geometry.h"
#include "densik/wire/request_validation.h"
#include "densik/wire/response.h"

namespace densik {
namespace {

Solution SomeSolution() {
  const Manipulator arm = MakePaperManipulator(17);
  Solution s;
  for (int k = 0; k < arm.num_modules(); ++k) s.states.push_back((3 * k + 1) % 5);
  s.frames = arm.ForwardKinematics(s.states);
  s.end_effector = s.frames.back();
  s.error = 0.123456789;
  s.collision_free = false;
  s.first_colliding_module = 6;
  s.converged = false;
  s.solve_time = std::chrono::nanoseconds(4321);
  return s;
}

TEST(RequestWireTest, PosesAndGridsArriveAsSent) {
  const Pose2 target(16.25, -3.5, -2.75);
  Pose2 read;
  ASSERT_TRUE(wire::ToPose(wire::ToWire(target), "target", &read).ok());
  EXPECT_EQ(read.x(), target.x());
  EXPECT_EQ(read.y(), target.y());
  EXPECT_EQ(read.theta(), target.theta());

  // Not square, and an origin off zero.
  const std::vector<uint8_t> cells = {0, 1, 0, 0, 1, 1, 0, 0, 0, 0, 0, 1};
  const OccupancyGrid grid({-1.5, 2.25}, 0.125, 4, 3, cells, /*outside_occupied=*/false);
  const v1::OccupancyGrid sent = wire::ToWire(grid);
  EXPECT_EQ(sent.origin().x(), -1.5);
  EXPECT_EQ(sent.origin().y(), 2.25);
  EXPECT_EQ(sent.resolution(), 0.125);
  EXPECT_EQ(sent.width(), 4u);
  EXPECT_EQ(sent.height(), 3u);
  EXPECT_EQ(sent.cells(), std::string(cells.begin(), cells.end()));
  OccupancyGrid received;
  ASSERT_TRUE(
      wire::ToGrid(sent, "grid", wire::RequestLimits{}, /*outside_occupied=*/true, &received).ok());
  EXPECT_EQ(received.origin(), grid.origin());
  EXPECT_EQ(received.resolution(), grid.resolution());
  EXPECT_EQ(received.width(), grid.width());
  EXPECT_EQ(received.height(), grid.height());
  EXPECT_EQ(received.cells(), grid.cells());
  EXPECT_TRUE(received.outside_occupied());  // the request's flag, not the grid's
}

TEST(AnswerWireTest, EveryFigureSurvivesTheRoundTripExactly) {
  const Solution s = SomeSolution();
  v1::SolveResponse sent;
  wire::FromSolution(s, v1::OUTCOME_COLLISION, &sent);
  v1::SolveResponse received;
  ASSERT_TRUE(received.ParseFromString(sent.SerializeAsString()));
  const SolveResult r = ToSolveResult(grpc::Status::OK, received);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.solution.states, s.states);
  ASSERT_EQ(r.solution.frames.size(), s.frames.size());
  for (size_t k = 0; k < s.frames.size(); ++k) {
    EXPECT_EQ(r.solution.frames[k].x(), s.frames[k].x()) << "frame " << k;
    EXPECT_EQ(r.solution.frames[k].y(), s.frames[k].y()) << "frame " << k;
    EXPECT_EQ(r.solution.frames[k].theta(), s.frames[k].theta()) << "frame " << k;
  }
  EXPECT_EQ(r.solution.end_effector.x(), s.end_effector.x());
  EXPECT_EQ(r.solution.end_effector.theta(), s.end_effector.theta());
  EXPECT_EQ(r.solution.error, s.error);
  EXPECT_EQ(r.solution.collision_free, s.collision_free);
  EXPECT_EQ(r.solution.first_colliding_module, s.first_colliding_module);
  EXPECT_EQ(r.solution.converged, s.converged);
  EXPECT_EQ(r.solution.solve_time, s.solve_time);
  EXPECT_EQ(r.outcome, v1::OUTCOME_COLLISION);
}

// Field 12, wire type 2 (packed): one tag byte, a two-byte length, then 17 * 3 doubles.
TEST(AnswerWireTest, FramesArePackedInField12) {
  const Solution s = SomeSolution();
  v1::SolveResponse only_frames;
  wire::FromSolution(s, v1::OUTCOME_COLLISION, &only_frames);
  v1::SolveResponse frames;
  *frames.mutable_frames() = only_frames.frames();
  const std::string wire = frames.SerializeAsString();
  const size_t payload = 17 * 3 * sizeof(double);
  ASSERT_EQ(wire.size(), 1 + 2 + payload);
  EXPECT_EQ(static_cast<unsigned char>(wire[0]), (12u << 3) | 2u);
  EXPECT_EQ(static_cast<unsigned char>(wire[1]), (payload & 0x7f) | 0x80);
  EXPECT_EQ(static_cast<unsigned char>(wire[2]), payload >> 7);
}

// A server that sent a partial triple: the client keeps the whole triples only.
TEST(AnswerWireTest, APartialTripleIsDropped) {
  v1::SolveResponse response;
  for (int k = 0; k < 7; ++k) response.add_frames(0.5 * k);
  const SolveResult r = ToSolveResult(grpc::Status::OK, response);
  ASSERT_EQ(r.solution.frames.size(), 2u);
  EXPECT_EQ(r.solution.frames[1].x(), 1.5);
  EXPECT_EQ(r.solution.frames[1].y(), 2.0);
  EXPECT_NEAR(r.solution.frames[1].theta(), 2.5, 1e-12);
}

}  // namespace
}  // namespace densik

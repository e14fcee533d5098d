// A solution through a SolveResponse and back: every figure exact; and the requests a client
// builds read back as the server reads them.
#include "densik/wire/response.h"

#include <gtest/gtest.h>

#include "densik/wire/request_validation.h"
#include "densik/wire/solve_request.h"

namespace densik::wire {
namespace {

TEST(WireResponse, SolutionRoundTrip) {
  Solution s;
  s.states = {0, 4, 2};
  s.frames = {Pose2(1.0, 0.0, 0.1), Pose2(2.0, 0.5, -0.3), Pose2(2.5, 1.5, 1.0)};
  s.end_effector = s.frames.back();
  s.error = 0.125;
  s.collision_free = false;
  s.first_colliding_module = 1;
  s.converged = false;
  s.solve_time = std::chrono::nanoseconds(12345000);
  SearchResult result;
  result.solution = s;
  result.verdict = Verdict::kBlocked;
  result.nodes = 77;
  v1::SolveResponse response;
  FromSearchResult(result, v1::OUTCOME_COLLISION, &response);
  EXPECT_EQ(response.verdict(), v1::VERDICT_BLOCKED);
  EXPECT_EQ(response.search_nodes(), 77);
  EXPECT_EQ(response.outcome(), v1::OUTCOME_COLLISION);
  Solution back;
  FromResponse(response, &back);
  EXPECT_EQ(back.states, s.states);
  ASSERT_EQ(back.frames.size(), 3u);
  EXPECT_EQ(back.frames[1].y(), 0.5);
  EXPECT_EQ(back.end_effector.theta(), s.end_effector.theta());
  EXPECT_EQ(back.error, s.error);
  EXPECT_EQ(back.first_colliding_module, 1);
  EXPECT_EQ(back.solve_time, s.solve_time);
  response.mutable_frames()->RemoveLast();  // a partial triple is dropped
  FromResponse(response, &back);
  EXPECT_EQ(back.frames.size(), 2u);
}

TEST(WireResponse, ClientRequestReadsBackAsSent) {
  SolveSettings settings;
  settings.avoidance = Avoidance::kA;
  settings.tolerance = 0.3;
  settings.search_mode = v1::SEARCH_MODE_BEAM;
  settings.beam_width = 9;
  const OccupancyGrid grid(Eigen::Vector2d(0.0, 0.0), 0.5, 2, 2, {0, 1, 0, 0});
  const v1::SolveRequest by_id =
      MakeSolveRequest(Pose2(3.0, 1.0, 0.2), ObstacleMap(grid), settings);
  EXPECT_EQ(by_id.map_id(), ObstacleMap(grid).id());
  const v1::SolveRequest inline_grid =
      MakeSolveRequest(Pose2(3.0, 1.0, 0.2), ObstacleMap(grid, MapTransfer::kInline), settings);
  SolveQuery query;
  ASSERT_TRUE(ToSolveQuery(inline_grid, {}, &query).ok());
  EXPECT_EQ(query.options.solve.avoidance, Avoidance::kA);
  EXPECT_EQ(query.options.solve.tolerance, 0.3);
  EXPECT_EQ(query.options.mode, SearchMode::kBeam);
  EXPECT_EQ(query.options.beam_width, 9);
  ASSERT_EQ(query.obstacles.kind, ObstacleSpec::Kind::kInlineGrid);
  EXPECT_EQ(query.obstacles.grid->cells(), grid.cells());
}

TEST(WireResponse, SwitchesAgainstThePresentConfiguration) {
  Solution solution;
  solution.states = {0, 2, 4, 1};
  v1::SolveResponse none;
  SetSwitches(std::vector<int>{}, solution, false, &none);
  EXPECT_FALSE(none.has_switches());
  v1::SolveResponse counted;
  SetSwitches(std::vector<int>{0, 1, 4, 3}, solution, true, &counted);
  EXPECT_EQ(counted.switches(), 2);
  EXPECT_TRUE(counted.switches_minimal());
}

TEST(WireResponse, PutObstacleMapAnswer) {
  Digest id{};
  id[0] = 0xab;
  v1::PutObstacleMapResponse response;
  ToPutObstacleMapResponse(id, true, 123, &response);
  EXPECT_EQ(response.map_id().substr(0, 4), "ab00");
  EXPECT_TRUE(response.already_present());
  EXPECT_EQ(response.bytes(), 123u);
}

}  // namespace
}  // namespace densik::wire

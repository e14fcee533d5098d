// SolvePath over the wire: the benchmark's paths over map_1000, every waypoint's answer checked
// independently (forward kinematics, error, collisions, switches recounted from the previous
// configuration, transitions re-checked), against following the same path one Solve at a time,
// and the validation of every field.
#include <algorithm>
#include <cstdio>
#include <vector>

#include "densik/map_io.h"
#include "densik/wire/error_reason.h"
#include "test_support.h"

namespace densik::test {
namespace {

class SolvePathTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server::ServerConfig config = TestConfig();
    config.limits.max_batch = 100;
    server_ = StartServer(config).release();
    server_->BuildReachTables();
    map_ = new OccupancyGrid(BenchMap(0));
    paths_ = new std::vector<std::vector<Pose2>>(LoadPathsCsv(kBenchDir / "paths.csv"));
  }
  static void TearDownTestSuite() {
    delete server_;
    delete map_;
    delete paths_;
  }
  void SetUp() override { stub_ = v1::InverseKinematics::NewStub(Connect(server_->port())); }

  static void Configure(v1::SolveOptions* options) {
    options->set_preset(v1::SEARCH_PRESET_BALANCED);
    options->set_time_budget_ms(1000.0);  // no cut searches, under sanitizers too
  }

  v1::SolvePathRequest PathRequest(const std::vector<Pose2>& path, const std::vector<int>& start) {
    v1::SolvePathRequest request;
    for (const Pose2& p : path) *request.add_waypoints() = ToWire(p);
    *request.mutable_grid() = ToWire(*map_);
    Configure(request.mutable_options());
    for (int s : start) request.add_current_states(s);
    return request;
  }

  // Where a controller starts: the answer to the path's first waypoint.
  std::vector<int> StartOf(const std::vector<Pose2>& path) {
    v1::SolveRequest request;
    *request.mutable_target() = ToWire(path.front());
    *request.mutable_grid() = ToWire(*map_);
    Configure(request.mutable_options());
    v1::SolveResponse r;
    EXPECT_TRUE(stub_->Solve(Context().get(), request, &r).ok());
    return {r.states().begin(), r.states().end()};
  }

  // Following the path one fewest-switches Solve at a time: the switches in all.
  int Following(const std::vector<Pose2>& path, std::vector<int> arm) {
    int total = 0;
    for (const Pose2& target : path) {
      v1::SolveRequest request;
      *request.mutable_target() = ToWire(target);
      *request.mutable_grid() = ToWire(*map_);
      Configure(request.mutable_options());
      request.mutable_options()->set_objective(v1::OBJECTIVE_FEWEST_SWITCHES);
      for (int s : arm) request.add_current_states(s);
      v1::SolveResponse r;
      EXPECT_TRUE(stub_->Solve(Context().get(), request, &r).ok());
      if (!r.converged()) continue;
      total += r.switches();
      arm.assign(r.states().begin(), r.states().end());
    }
    return total;
  }

  // Checks every waypoint's answer; the switches in all.
  int ExpectValid(const std::vector<Pose2>& path, std::vector<int> arm,
                  const v1::SolvePathResponse& r, bool transitions) {
    EXPECT_EQ(static_cast<size_t>(r.waypoints_size()), path.size());
    int total = 0, converged = 0;
    for (int k = 0; k < r.waypoints_size(); ++k) {
      const v1::SolveResponse& w = r.waypoints(k);
      ExpectConsistent(w, path[static_cast<size_t>(k)], map_);
      int switches = 0;
      for (size_t m = 0; m < arm.size(); ++m) switches += arm[m] != w.states(static_cast<int>(m));
      EXPECT_EQ(w.switches(), switches) << "waypoint " << k;
      if (!w.converged()) continue;
      // Planning, a converged answer without a safe order is not taken: the arm stays.
      if (transitions && w.transition_status() != v1::TRANSITION_SAFE) {
        EXPECT_NE(w.transition_status(), v1::TRANSITION_STATUS_UNSPECIFIED);
        ++unsafe_;
        continue;
      }
      if (transitions) ExpectSafeTransition(arm, w, *map_);
      ++converged;
      total += switches;
      arm.assign(w.states().begin(), w.states().end());
    }
    EXPECT_EQ(r.converged_waypoints(), converged);
    EXPECT_EQ(r.total_switches(), total);
    return total;
  }

  int unsafe_ = 0;
  static server::Server* server_;
  static OccupancyGrid* map_;
  static std::vector<std::vector<Pose2>>* paths_;
  std::unique_ptr<v1::InverseKinematics::Stub> stub_;
};

server::Server* SolvePathTest::server_ = nullptr;
OccupancyGrid* SolvePathTest::map_ = nullptr;
std::vector<std::vector<Pose2>>* SolvePathTest::paths_ = nullptr;

TEST_F(SolvePathTest, PathsSwitchNoMoreThanFollowingThemOneSolveAtATime) {
  int path_total = 0, following_total = 0, converged = 0;
  std::vector<double> wall_ms;
  for (size_t p = 0; p < paths_->size(); p += 20) {
    const std::vector<Pose2>& path = (*paths_)[p];
    const std::vector<int> start = StartOf(path);
    v1::SolvePathResponse r;
    const grpc::Status s = stub_->SolvePath(Context().get(), PathRequest(path, start), &r);
    ASSERT_TRUE(s.ok()) << s.error_message();
    path_total += ExpectValid(path, start, r, false);
    following_total += Following(path, start);
    converged += r.converged_waypoints();
    wall_ms.push_back(r.wall_time_us() / 1000.0);
  }
  std::sort(wall_ms.begin(), wall_ms.end());
  std::printf("5 paths: %d converged waypoints, %d switches (following: %d), median %.1f ms\n",
              converged, path_total, following_total, wall_ms[wall_ms.size() / 2]);
  EXPECT_GT(converged, 150);
  EXPECT_LE(path_total, following_total);
}

TEST_F(SolvePathTest, PlannedPathsHaveSafeTransitionsEveryStep) {
  int converged = 0;
  for (size_t p = 0; p < paths_->size(); p += 20) {
    const std::vector<Pose2>& path = (*paths_)[p];
    const std::vector<int> start = StartOf(path);
    v1::SolvePathRequest request = PathRequest(path, start);
    request.mutable_options()->set_plan_transition(true);
    v1::SolvePathResponse r;
    const grpc::Status s = stub_->SolvePath(Context().get(), request, &r);
    ASSERT_TRUE(s.ok()) << s.error_message();
    ExpectValid(path, start, r, true);
    converged += r.converged_waypoints();
  }
  std::printf("%d waypoints moved to with safe transitions, %d converged without one\n", converged,
              unsafe_);
  // Nearly every converged waypoint (175 of 200 without planning) has a safe step to it.
  EXPECT_GE(converged, 160);
}

TEST_F(SolvePathTest, EveryFieldIsValidated) {
  const std::vector<Pose2>& path = paths_->front();
  const std::vector<int> start(17, 2);
  auto expect_error = [&](v1::SolvePathRequest request, grpc::StatusCode code,
                          const std::string& field) {
    v1::SolvePathResponse r;
    const grpc::Status s = stub_->SolvePath(Context().get(), request, &r);
    EXPECT_EQ(s.error_code(), code) << field << ": " << s.error_message();
    EXPECT_NE(s.error_message().find(field), std::string::npos) << s.error_message();
  };
  v1::SolvePathRequest empty = PathRequest(path, start);
  empty.clear_waypoints();
  expect_error(empty, grpc::StatusCode::INVALID_ARGUMENT, "waypoints");
  expect_error(PathRequest(path, {}), grpc::StatusCode::INVALID_ARGUMENT, "current_states");
  expect_error(PathRequest(path, std::vector<int>(16, 2)), grpc::StatusCode::INVALID_ARGUMENT,
               "current_states");
  for (int candidates : {0, 17}) {
    v1::SolvePathRequest r = PathRequest(path, start);
    r.set_candidates(candidates);
    expect_error(r, grpc::StatusCode::INVALID_ARGUMENT, "candidates");
  }
  v1::SolvePathRequest long_path = PathRequest(std::vector<Pose2>(101, path.front()), start);
  expect_error(long_path, grpc::StatusCode::RESOURCE_EXHAUSTED, "waypoints");
  v1::SolvePathRequest bad = PathRequest(path, start);
  bad.mutable_waypoints(3)->set_x(std::nan(""));
  expect_error(bad, grpc::StatusCode::INVALID_ARGUMENT, "waypoints[3]");
  // Still serving.
  v1::SolvePathResponse r;
  EXPECT_TRUE(stub_->SolvePath(Context().get(), PathRequest(path, start), &r).ok());
}

TEST_F(SolvePathTest, APathPastItsDeadlineEndsWithDeadlineExceeded) {
  std::vector<Pose2> path;
  for (int k = 0; k < 2; ++k) path.insert(path.end(), (*paths_)[k].begin(), (*paths_)[k].end());
  v1::SolvePathRequest request = PathRequest(path, std::vector<int>(17, 2));
  request.mutable_options()->set_preset(v1::SEARCH_PRESET_EXACT);
  request.set_candidates(16);
  v1::SolvePathResponse r;
  const grpc::Status s = stub_->SolvePath(Context(0.02).get(), request, &r);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << s.error_message();
  v1::SolvePathResponse after;  // and the server goes on
  EXPECT_TRUE(
      stub_->SolvePath(Context().get(), PathRequest((*paths_)[0], std::vector<int>(17, 2)), &after)
          .ok());
}

}  // namespace
}  // namespace densik::test

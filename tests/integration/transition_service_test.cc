// Safe reconfiguration over the wire (SolveOptions.plan_transition): a controller's paths over a
// benchmark map, every transition the server calls safe re-checked without the planner's code
// (test_support.h ExpectSafeTransition), and the validation of the option.
#include <vector>

#include "densik/map_io.h"
#include "densik/wire/error_reason.h"
#include "test_support.h"

namespace densik::test {
namespace {

class TransitionServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server_ = StartServer().release();
    server_->BuildReachTables();
    map_ = new OccupancyGrid(BenchMap(0));
  }
  static void TearDownTestSuite() {
    delete server_;
    delete map_;
  }
  void SetUp() override { stub_ = v1::InverseKinematics::NewStub(Connect(server_->port())); }

  v1::SolveRequest Request(const Pose2& target, const std::vector<int>& present,
                           v1::SearchPreset preset, bool fewest) {
    v1::SolveRequest request;
    *request.mutable_target() = ToWire(target);
    *request.mutable_grid() = ToWire(*map_);
    request.mutable_options()->set_preset(preset);
    request.mutable_options()->set_time_budget_ms(1000.0);  // exact searches under sanitizers
    if (fewest) request.mutable_options()->set_objective(v1::OBJECTIVE_FEWEST_SWITCHES);
    request.mutable_options()->set_plan_transition(!present.empty());
    for (int s : present) request.add_current_states(s);
    return request;
  }

  struct Counts {
    int converged = 0, safe = 0, none = 0, undecided = 0;
  };

  // Follows five paths from their first converged answer; checks every answer.
  Counts FollowPaths(v1::SearchPreset preset, bool fewest) {
    Counts counts;
    const std::vector<std::vector<Pose2>> paths = LoadPathsCsv(kBenchDir / "paths.csv");
    for (size_t p = 0; p < paths.size(); p += 20) {
      std::vector<int> present;
      for (const Pose2& target : paths[p]) {
        v1::SolveResponse r;
        const grpc::Status s = stub_->Solve(
            Context().get(), Request(target, present, preset, fewest && !present.empty()), &r);
        EXPECT_TRUE(s.ok()) << s.error_message();
        ExpectConsistent(r, target, map_);
        if (!r.converged()) {
          EXPECT_EQ(r.transition_status(), v1::TRANSITION_STATUS_UNSPECIFIED);
          continue;
        }
        if (!present.empty()) {
          ++counts.converged;
          counts.safe += r.transition_status() == v1::TRANSITION_SAFE;
          counts.none += r.transition_status() == v1::TRANSITION_NONE;
          counts.undecided += r.transition_status() == v1::TRANSITION_UNDECIDED;
          EXPECT_NE(r.transition_status(), v1::TRANSITION_STATUS_UNSPECIFIED);
          if (r.transition_status() == v1::TRANSITION_SAFE) ExpectSafeTransition(present, r, *map_);
        }
        present.assign(r.states().begin(), r.states().end());
      }
    }
    std::printf("%d converged steps: %d safe, %d none, %d undecided\n", counts.converged,
                counts.safe, counts.none, counts.undecided);
    return counts;
  }

  static server::Server* server_;
  static OccupancyGrid* map_;
  std::unique_ptr<v1::InverseKinematics::Stub> stub_;
};

server::Server* TransitionServiceTest::server_ = nullptr;
OccupancyGrid* TransitionServiceTest::map_ = nullptr;

TEST_F(TransitionServiceTest, FewestSwitchesAnswersComeWithSafeTransitions) {
  const Counts c = FollowPaths(v1::SEARCH_PRESET_BALANCED, true);
  ASSERT_GT(c.converged, 100);
  EXPECT_GE(c.safe * 100, c.converged * 95);
}

TEST_F(TransitionServiceTest, TheExactPresetFindsAnswersWithSafeTransitions) {
  const Counts c = FollowPaths(v1::SEARCH_PRESET_EXACT, true);
  ASSERT_GT(c.converged, 100);
  EXPECT_GE(c.safe * 100, c.converged * 95);
}

// Without the objective, answers far from the present configuration: many switches per step,
// each plan still checked; the search falls back to one with a safe order when it can.
TEST_F(TransitionServiceTest, IndependentAnswersArePlannedAndChecked) {
  const Counts c = FollowPaths(v1::SEARCH_PRESET_BALANCED, false);
  ASSERT_GT(c.converged, 100);
  EXPECT_GT(c.safe, c.converged / 2);
}

TEST_F(TransitionServiceTest, FreeSpaceSwitchesEachDifferingModuleOnce) {
  v1::SolveRequest request;
  *request.mutable_target() = ToWire(Pose2(12.0, 5.0, 0.6));
  request.mutable_options()->set_plan_transition(true);
  const std::vector<int> present(17, 2);
  for (int s : present) request.add_current_states(s);
  v1::SolveResponse r;
  ASSERT_TRUE(stub_->Solve(Context().get(), request, &r).ok());
  ASSERT_TRUE(r.converged());
  EXPECT_EQ(static_cast<int>(r.transition_size()), r.switches());
  const OccupancyGrid empty(Eigen::Vector2d(-20.0, -20.0), 0.1, 400, 400,
                            std::vector<uint8_t>(400 * 400, 0));
  ExpectSafeTransition(present, r, empty);
}

TEST_F(TransitionServiceTest, PlanningWithoutAPresentConfigurationIsRefused) {
  v1::SolveRequest request;
  *request.mutable_target() = ToWire(Pose2(12.0, 5.0, 0.6));
  request.mutable_options()->set_plan_transition(true);
  v1::SolveResponse r;
  const grpc::Status s = stub_->Solve(Context().get(), request, &r);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(s.error_message().find("current_states"), std::string::npos) << s.error_message();
  EXPECT_NE(s.error_message().find("plan_transition"), std::string::npos) << s.error_message();
}

}  // namespace
}  // namespace densik::test

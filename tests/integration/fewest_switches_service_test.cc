// The fewest-switches objective over the wire: a controller's path solved from the arm's present
// configuration, every answer checked independently (forward kinematics, error, collisions,
// switches recounted from the states), against the same path solved waypoint by waypoint, and
// the validation of current_states and the objective.
#include <vector>

#include "densik/map_io.h"
#include "densik/wire/error_reason.h"
#include "test_support.h"

namespace densik::test {
namespace {

class FewestSwitchesServiceTest : public ::testing::Test {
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

  v1::SolveRequest Request(const Pose2& target, const std::vector<int>& present, bool fewest) {
    v1::SolveRequest request;
    *request.mutable_target() = ToWire(target);
    *request.mutable_grid() = ToWire(*map_);
    request.mutable_options()->set_preset(v1::SEARCH_PRESET_EXACT);
    // Time to finish exact searches under the sanitizers too (the server's limit).
    request.mutable_options()->set_time_budget_ms(1000.0);
    if (fewest) request.mutable_options()->set_objective(v1::OBJECTIVE_FEWEST_SWITCHES);
    for (int s : present) request.add_current_states(s);
    return request;
  }

  static server::Server* server_;
  static OccupancyGrid* map_;
  std::unique_ptr<v1::InverseKinematics::Stub> stub_;
};

server::Server* FewestSwitchesServiceTest::server_ = nullptr;
OccupancyGrid* FewestSwitchesServiceTest::map_ = nullptr;

int Hamming(const std::vector<int>& a, const google::protobuf::RepeatedField<int32_t>& b) {
  int n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += a[i] != b[static_cast<int>(i)];
  return n;
}

TEST_F(FewestSwitchesServiceTest, APathSwitchesFewerModulesThanIndependentSolves) {
  const std::vector<std::vector<Pose2>> paths = LoadPathsCsv(kBenchDir / "paths.csv");
  int steps = 0, fewest_total = 0, independent_total = 0, minimal = 0;
  for (size_t p = 0; p < paths.size(); p += 20) {  // 5 paths over map_1000
    std::vector<int> present;
    for (const Pose2& target : paths[p]) {
      if (present.empty()) {
        v1::SolveResponse first;
        ASSERT_TRUE(stub_->Solve(Context().get(), Request(target, {}, false), &first).ok());
        EXPECT_FALSE(first.has_switches());
        if (first.converged()) present.assign(first.states().begin(), first.states().end());
        continue;
      }
      v1::SolveResponse fewest, independent;
      const grpc::Status s = stub_->Solve(Context().get(), Request(target, present, true), &fewest);
      ASSERT_TRUE(s.ok()) << s.error_message();
      ASSERT_TRUE(
          stub_->Solve(Context().get(), Request(target, present, false), &independent).ok());
      ExpectConsistent(fewest, target, map_);
      ASSERT_TRUE(fewest.has_switches());
      EXPECT_EQ(fewest.switches(), Hamming(present, fewest.states()));
      EXPECT_EQ(independent.switches(), Hamming(present, independent.states()));
      EXPECT_FALSE(independent.switches_minimal());
      // Both converge where a configuration exists (unless a budget cut one of the searches);
      // a proved minimum is at most any other's.
      if (fewest.verdict() != v1::VERDICT_NOT_FOUND &&
          independent.verdict() != v1::VERDICT_NOT_FOUND) {
        EXPECT_EQ(fewest.converged(), independent.converged());
      }
      if (!fewest.converged()) continue;
      ++steps;
      fewest_total += fewest.switches();
      independent_total += independent.switches();
      if (fewest.switches_minimal()) {
        ++minimal;
        EXPECT_LE(fewest.switches(), independent.switches());
      }
      present.assign(fewest.states().begin(), fewest.states().end());
    }
  }
  std::printf("%d steps: %d switches with the objective, %d solving each on its own; %d proved\n",
              steps, fewest_total, independent_total, minimal);
  ASSERT_GT(steps, 100);
  EXPECT_GE(minimal, steps * 9 / 10);
  EXPECT_LT(fewest_total * 3, independent_total);  // the objective is worth having
}

TEST_F(FewestSwitchesServiceTest, ABatchCountsSwitchesAgainstOnePresentConfiguration) {
  const std::vector<int> present(17, 2);  // straight along x
  const std::vector<Pose2> targets = {Pose2(16.0, 1.0, 0.2), Pose2(15.5, 1.0, 0.2),
                                      Pose2(12.0, 1.0, 0.2)};
  v1::SolveBatchRequest batch;
  for (const Pose2& t : targets) *batch.add_targets() = ToWire(t);
  batch.mutable_options()->set_objective(v1::OBJECTIVE_FEWEST_SWITCHES);
  batch.mutable_options()->set_preset(v1::SEARCH_PRESET_EXACT);
  batch.mutable_options()->set_time_budget_ms(1000.0);  // time to prove, on a busy machine
  for (int s : present) batch.add_current_states(s);
  v1::SolveBatchResponse answers;
  ASSERT_TRUE(stub_->SolveBatch(Context().get(), batch, &answers).ok());
  ASSERT_EQ(answers.results_size(), 3);
  for (int k = 0; k < answers.results_size(); ++k) {
    const v1::SolveResponse& r = answers.results(k);
    ExpectConsistent(r, targets[static_cast<size_t>(k)], nullptr);
    EXPECT_EQ(r.switches(), Hamming(present, r.states()));
    EXPECT_TRUE(r.converged());
    EXPECT_TRUE(r.switches_minimal());
  }
  EXPECT_GT(answers.results(2).switches(), 0);  // 12 units out needs some modules bent
}

// A controller streams targets only: with follow, each request starts from the last converged
// answer, so the stream's answers equal unary calls that pass those states themselves.
TEST_F(FewestSwitchesServiceTest, AFollowingStreamStartsEachRequestFromTheLastAnswer) {
  const std::vector<Pose2> path = LoadPathsCsv(kBenchDir / "paths.csv")[3];
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto stream = stub_->SolveStream(&context);
  std::vector<int> present;
  int followed = 0;
  for (size_t k = 0; k < path.size(); ++k) {
    v1::SolveRequest request = Request(path[k], {}, k > 0);
    request.set_follow(k == 0);  // the first request turns following on for the stream
    if (k > 0 && present.empty()) request.mutable_options()->clear_objective();
    ASSERT_TRUE(stream->Write(request));
    v1::SolveResponse streamed;
    ASSERT_TRUE(stream->Read(&streamed));
    v1::SolveResponse unary;
    ASSERT_TRUE(
        stub_->Solve(Context().get(), Request(path[k], present, k > 0 && !present.empty()), &unary)
            .ok());
    // The same query: the same answer, unless a time budget cut one of the two searches.
    if (unary.switches_minimal() == streamed.switches_minimal() && unary.has_switches()) {
      EXPECT_EQ(streamed.switches(), unary.switches()) << "waypoint " << k;
    }
    if (unary.switches_minimal() && streamed.switches_minimal()) {
      EXPECT_TRUE(SameAnswer(streamed, unary)) << "waypoint " << k;
    }
    EXPECT_EQ(streamed.has_switches(), !present.empty());
    if (!present.empty()) {
      ++followed;
      EXPECT_EQ(streamed.switches(), Hamming(present, streamed.states()));
    }
    if (streamed.converged()) present.assign(streamed.states().begin(), streamed.states().end());
  }
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_GT(followed, 30);
}

TEST_F(FewestSwitchesServiceTest, CurrentStatesAndTheObjectiveAreValidated) {
  const Pose2 target(10.0, 3.0, 0.5);
  auto expect_invalid = [&](const v1::SolveRequest& request, const std::string& field) {
    v1::SolveResponse response;
    const grpc::Status s = stub_->Solve(Context().get(), request, &response);
    ASSERT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << field;
    const wire::ErrorDetails details = wire::ParseErrorDetails(s);
    EXPECT_EQ(details.reason, wire::ErrorReason::kInvalidField);
    ASSERT_EQ(details.field_violations.size(), 1u);
    EXPECT_EQ(details.field_violations[0].field, field);
  };
  expect_invalid(Request(target, {}, true), "current_states");
  expect_invalid(Request(target, std::vector<int>(16, 0), true), "current_states");
  std::vector<int> out_of_range(17, 1);
  out_of_range[4] = 5;
  expect_invalid(Request(target, out_of_range, false), "current_states[4]");
  v1::SolveRequest unknown = Request(target, std::vector<int>(17, 1), false);
  unknown.mutable_options()->set_objective(static_cast<v1::Objective>(9));
  expect_invalid(unknown, "options.objective");
}

}  // namespace
}  // namespace densik::test

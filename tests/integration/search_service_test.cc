// The search presets over the wire: exact answers checked independently and against the core
// Searcher in-process, proofs of unreachability, the time budget bounded by the deadline, and
// the validation of every search field.
#include <chrono>

#include "densik/reach.h"
#include "densik/search.h"
#include "test_support.h"

namespace densik::test {
namespace {

class SearchServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    server::ServerConfig config = TestConfig();
    config.limits.default_preset = SearchPreset::kBalanced;  // the shipped default
    server_ = StartServer(config).release();
    server_->BuildReachTables();
    reference_ = new Reference();
    reach_ = new ReachTable(ReachTable::Build(reference_->arm));
    searcher_ = new Searcher(reference_->arm, reference_->densities, reach_);
    map_ = new OccupancyGrid(BenchMap(1));
    field_ = new ObstacleField(reference_->arm, *map_);
  }
  static void TearDownTestSuite() {
    delete server_;
    delete searcher_;
    delete reach_;
    delete field_;
    delete map_;
    delete reference_;
  }
  void SetUp() override { stub_ = v1::InverseKinematics::NewStub(Connect(server_->port())); }

  std::string PutMap() {
    v1::PutObstacleMapRequest request;
    *request.mutable_grid() = ToWire(*map_);
    v1::PutObstacleMapResponse response;
    EXPECT_TRUE(stub_->PutObstacleMap(Context().get(), request, &response).ok());
    return response.map_id();
  }

  grpc::Status Solve(const v1::SolveRequest& request, v1::SolveResponse* response,
                     double deadline_s = 30.0) {
    return stub_->Solve(Context(deadline_s).get(), request, response);
  }

  void ExpectServing() {
    v1::SolveRequest request;
    *request.mutable_target() = ToWire(Pose2(10.0, 3.0, 0.5));
    v1::SolveResponse response;
    const grpc::Status s = Solve(request, &response);
    EXPECT_TRUE(s.ok()) << s.error_message();
  }

  static server::Server* server_;
  static Reference* reference_;
  static ReachTable* reach_;
  static Searcher* searcher_;
  static OccupancyGrid* map_;
  static ObstacleField* field_;
  std::unique_ptr<v1::InverseKinematics::Stub> stub_;
};

server::Server* SearchServiceTest::server_ = nullptr;
Reference* SearchServiceTest::reference_ = nullptr;
ReachTable* SearchServiceTest::reach_ = nullptr;
Searcher* SearchServiceTest::searcher_ = nullptr;
OccupancyGrid* SearchServiceTest::map_ = nullptr;
ObstacleField* SearchServiceTest::field_ = nullptr;

TEST_F(SearchServiceTest, ExactFindsWhatGreedyMissesAndMatchesTheCoreSearcher) {
  const std::string map_id = PutMap();
  const std::vector<Pose2> targets = BenchTargets();
  SearchOptions in_process = PresetOptions(SearchPreset::kExact);
  in_process.time_budget = std::chrono::seconds(1);
  int compared = 0, rescued = 0, proved = 0;
  for (size_t k = 0; k < targets.size() && compared < 150; k += 53) {
    const Pose2& target = targets[k];
    if (map_->OccupiedAt(target.translation())) continue;
    const Solution greedy = reference_->solver.Solve(target, field_);
    const SearchResult expected = searcher_->Search(target, field_, in_process);
    if (expected.verdict == Verdict::kNotFound) continue;  // timed out in-process: no answer
    v1::SolveRequest request;
    *request.mutable_target() = ToWire(target);
    request.set_map_id(map_id);
    request.mutable_options()->set_preset(v1::SEARCH_PRESET_EXACT);
    request.mutable_options()->set_time_budget_ms(1000.0);
    v1::SolveResponse response;
    const grpc::Status s = Solve(request, &response);
    ASSERT_TRUE(s.ok()) << s.error_message();
    ExpectConsistent(response, target, map_);
    // A converged answer is the core's; the expansions counted and a blocked search's
    // fallback answer vary when a helper thread joined the search (after 2 ms).
    if (expected.verdict == Verdict::kConverged) ExpectSameAsCore(response, expected.solution);
    EXPECT_EQ(response.verdict(), wire::ToWire(expected.verdict));
    rescued += !greedy.converged && response.converged();
    proved +=
        response.verdict() == v1::VERDICT_UNREACHABLE || response.verdict() == v1::VERDICT_BLOCKED;
    ++compared;
  }
  EXPECT_GE(compared, 100);
  EXPECT_GT(rescued, 10);  // exact converges where the paper's pass does not
  EXPECT_GT(proved, 10);
}

TEST_F(SearchServiceTest, DefaultPresetIsBalancedAndDeterministic) {
  const std::string map_id = PutMap();
  const std::vector<Pose2> targets = BenchTargets();
  const SearchOptions balanced = PresetOptions(SearchPreset::kBalanced);
  int compared = 0;
  for (size_t k = 7; k < targets.size() && compared < 100; k += 71) {
    if (map_->OccupiedAt(targets[k].translation())) continue;
    v1::SolveRequest request;
    *request.mutable_target() = ToWire(targets[k]);
    request.set_map_id(map_id);
    request.mutable_options()->set_time_budget_ms(1000.0);  // the node budget binds first
    v1::SolveResponse response;
    ASSERT_TRUE(Solve(request, &response).ok());
    const SearchResult expected = searcher_->Search(targets[k], field_, balanced);
    ExpectConsistent(response, targets[k], map_);
    ExpectSameAsCore(response, expected.solution);
    EXPECT_EQ(response.verdict(), wire::ToWire(expected.verdict));
    ++compared;
  }
  EXPECT_GE(compared, 50);
}

TEST_F(SearchServiceTest, UnreachableTargetsAreProvedAndClassified) {
  // Within the reach by distance, but no configuration ends there with that orientation:
  // 16.5 units straight out, pointing back at the base.
  for (const v1::SearchPreset preset : {v1::SEARCH_PRESET_BALANCED, v1::SEARCH_PRESET_EXACT}) {
    v1::SolveRequest request;
    *request.mutable_target() = ToWire(Pose2(16.5, 0.0, 3.0));
    request.mutable_options()->set_preset(preset);
    v1::SolveResponse response;
    ASSERT_TRUE(Solve(request, &response).ok());
    EXPECT_EQ(response.verdict(), v1::VERDICT_UNREACHABLE);
    EXPECT_EQ(response.outcome(), v1::OUTCOME_UNREACHABLE);
    ExpectConsistent(response, Pose2(16.5, 0.0, 3.0), nullptr);
  }
  // Out of reach altogether: every preset proves it, the paper's pass included.
  v1::SolveRequest far;
  *far.mutable_target() = ToWire(Pose2(30.0, 0.0, 0.0));
  far.mutable_options()->set_preset(v1::SEARCH_PRESET_FAST);
  v1::SolveResponse response;
  ASSERT_TRUE(Solve(far, &response).ok());
  EXPECT_EQ(response.verdict(), v1::VERDICT_UNREACHABLE);
  EXPECT_EQ(response.search_nodes(), 0);
}

TEST_F(SearchServiceTest, ModesAndParametersReachTheSearcher) {
  const Pose2 target(9.0, 5.0, 1.0);
  v1::SolveRequest request;
  *request.mutable_target() = ToWire(target);
  *request.mutable_grid() = ToWire(*map_);
  request.mutable_options()->set_search_mode(v1::SEARCH_MODE_BEAM);
  request.mutable_options()->set_beam_width(4);
  request.mutable_options()->set_time_budget_ms(1000.0);
  v1::SolveResponse response;
  ASSERT_TRUE(Solve(request, &response).ok());
  SearchOptions beam = PresetOptions(SearchPreset::kBalanced);
  beam.mode = SearchMode::kBeam;
  beam.beam_width = 4;
  ExpectSameAsCore(response, searcher_->Search(target, field_, beam).solution);

  request.mutable_options()->set_search_mode(v1::SEARCH_MODE_GREEDY);
  ASSERT_TRUE(Solve(request, &response).ok());
  ExpectSameAsCore(response, reference_->solver.Solve(target, field_));
  EXPECT_EQ(response.search_nodes(), 0);
}

TEST_F(SearchServiceTest, TheDeadlineBoundsTheSearch) {
  // A target inside a closed ring of obstacles: reachable, but every configuration collides;
  // proving it takes long. A 1 s budget with a 100 ms deadline must answer by the deadline.
  std::vector<uint8_t> cells(200 * 200, 0);
  for (int iy = 0; iy < 200; ++iy) {
    for (int ix = 0; ix < 200; ++ix) {
      const double r = std::hypot(-1.05 + 0.1 * (ix + 0.5) - 10.0, -10.05 + 0.1 * (iy + 0.5));
      if (r > 2.0 && r < 2.5) cells[static_cast<size_t>(iy * 200 + ix)] = 1;
    }
  }
  const OccupancyGrid ring({-1.05, -10.05}, 0.1, 200, 200, cells);
  v1::SolveRequest request;
  *request.mutable_target() = ToWire(Pose2(10.0, 0.3, 0.5));
  *request.mutable_grid() = ToWire(ring);
  request.mutable_options()->set_preset(v1::SEARCH_PRESET_EXACT);
  request.mutable_options()->set_time_budget_ms(1000.0);
  v1::SolveResponse response;
  const auto start = std::chrono::steady_clock::now();
  const grpc::Status s = Solve(request, &response, 0.1);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Either the answer so far came back in time, or the deadline passed in transit.
  if (s.ok()) {
    EXPECT_NE(response.verdict(), v1::VERDICT_CONVERGED);
    EXPECT_FALSE(response.converged());
  } else {
    EXPECT_EQ(s.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  }
  EXPECT_LT(seconds, 0.9);
  ExpectServing();
}

TEST_F(SearchServiceTest, EverySearchFieldIsValidated) {
  struct Case {
    const char* field;
    std::function<void(v1::SolveOptions*)> set;
    grpc::StatusCode code;
  };
  const std::vector<Case> cases = {
      {"options.preset",
       [](v1::SolveOptions* o) { o->set_preset(static_cast<v1::SearchPreset>(42)); },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"options.search_mode",
       [](v1::SolveOptions* o) { o->set_search_mode(static_cast<v1::SearchMode>(42)); },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"options.beam_width", [](v1::SolveOptions* o) { o->set_beam_width(0); },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"options.beam_width", [](v1::SolveOptions* o) { o->set_beam_width(1025); },
       grpc::StatusCode::RESOURCE_EXHAUSTED},
      {"options.node_budget", [](v1::SolveOptions* o) { o->set_node_budget(-1); },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"options.ordered_nodes", [](v1::SolveOptions* o) { o->set_ordered_nodes(-5); },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"options.time_budget_ms", [](v1::SolveOptions* o) { o->set_time_budget_ms(0.0); },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"options.time_budget_ms", [](v1::SolveOptions* o) { o->set_time_budget_ms(std::nan("")); },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"options.time_budget_ms",
       [](v1::SolveOptions* o) { o->set_time_budget_ms(std::numeric_limits<double>::infinity()); },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"options.time_budget_ms", [](v1::SolveOptions* o) { o->set_time_budget_ms(1000.5); },
       grpc::StatusCode::RESOURCE_EXHAUSTED},
  };
  for (const Case& c : cases) {
    for (const bool batch : {false, true}) {
      grpc::Status s;
      if (batch) {
        v1::SolveBatchRequest request;
        *request.add_targets() = ToWire(Pose2(5.0, 5.0, 0.0));
        c.set(request.mutable_options());
        v1::SolveBatchResponse response;
        s = stub_->SolveBatch(Context().get(), request, &response);
      } else {
        v1::SolveRequest request;
        *request.mutable_target() = ToWire(Pose2(5.0, 5.0, 0.0));
        c.set(request.mutable_options());
        v1::SolveResponse response;
        s = Solve(request, &response);
      }
      EXPECT_EQ(s.error_code(), c.code) << c.field << ": " << s.error_message();
      EXPECT_EQ(s.error_message().rfind(c.field, 0), 0u) << s.error_message();
    }
  }
  ExpectServing();
}

}  // namespace
}  // namespace densik::test

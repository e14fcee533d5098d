// Every rule of request validation: the status code, the message naming the field, and the
// details' reason and field violation with that path.
#include "densik/wire/request_validation.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "densik/wire/error_reason.h"

namespace densik::wire {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Checks a rejection: its code, reason, the one field violation's path and the message.
void ExpectRejected(const grpc::Status& s, grpc::StatusCode code, const std::string& field) {
  ASSERT_EQ(s.error_code(), code) << s.error_message();
  const ErrorDetails details = ParseErrorDetails(s);
  EXPECT_EQ(details.reason, code == grpc::StatusCode::INVALID_ARGUMENT
                                ? ErrorReason::kInvalidField
                                : ErrorReason::kLimitExceeded);
  ASSERT_EQ(details.field_violations.size(), 1u) << s.error_message();
  EXPECT_EQ(details.field_violations[0].field, field);
  EXPECT_EQ(s.error_message(), field + ": " + details.field_violations[0].description);
}

void ExpectInvalid(const grpc::Status& s, const std::string& field) {
  ExpectRejected(s, grpc::StatusCode::INVALID_ARGUMENT, field);
}

v1::SolveRequest ValidRequest() {
  v1::SolveRequest request;
  request.mutable_target()->set_x(8.0);
  request.mutable_target()->set_y(4.0);
  request.mutable_target()->set_theta(0.5);
  return request;
}

v1::OccupancyGrid SmallGrid() {
  v1::OccupancyGrid grid;
  grid.mutable_origin()->set_x(-1.0);
  grid.mutable_origin()->set_y(-2.0);
  grid.set_resolution(0.1);
  grid.set_width(20);
  grid.set_height(10);
  grid.set_cells(std::string(200, '\0'));
  return grid;
}

grpc::Status Solve(const v1::SolveRequest& request, const RequestLimits& limits = {}) {
  SolveQuery query;
  return ToSolveQuery(request, limits, &query);
}

TEST(RequestValidation, ValidRequestBecomesAQuery) {
  v1::SolveRequest request = ValidRequest();
  request.set_manipulator("paper-17");
  request.mutable_options()->set_preset(v1::SEARCH_PRESET_EXACT);
  request.mutable_options()->set_avoidance(v1::AVOIDANCE_AB);
  request.mutable_options()->set_outside_occupied(true);
  *request.mutable_grid() = SmallGrid();
  SolveQuery query;
  ASSERT_TRUE(ToSolveQuery(request, {}, &query).ok());
  EXPECT_EQ(query.manipulator, "paper-17");
  EXPECT_DOUBLE_EQ(query.target.x(), 8.0);
  EXPECT_DOUBLE_EQ(query.target.theta(), 0.5);
  EXPECT_EQ(query.options.solve.avoidance, Avoidance::kAB);
  EXPECT_EQ(query.options.mode, PresetOptions(SearchPreset::kExact).mode);
  EXPECT_TRUE(query.outside_occupied);
  ASSERT_EQ(query.obstacles.kind, ObstacleSpec::Kind::kInlineGrid);
  EXPECT_EQ(query.obstacles.grid->width(), 20);
  EXPECT_TRUE(query.obstacles.grid->outside_occupied());
}

TEST(RequestValidation, Target) {
  v1::SolveRequest request = ValidRequest();
  request.clear_target();
  ExpectInvalid(Solve(request), "target");
  for (const char* axis : {"x", "y", "theta"}) {
    request = ValidRequest();
    if (axis == std::string("x")) request.mutable_target()->set_x(kNaN);
    if (axis == std::string("y")) request.mutable_target()->set_y(kInf);
    if (axis == std::string("theta")) request.mutable_target()->set_theta(-kInf);
    ExpectInvalid(Solve(request), std::string("target.") + axis);
  }
}

TEST(RequestValidation, Options) {
  auto with = [](auto set) {
    v1::SolveRequest request = ValidRequest();
    set(request.mutable_options());
    return Solve(request);
  };
  ExpectInvalid(with([](v1::SolveOptions* o) { o->set_avoidance(static_cast<v1::Avoidance>(9)); }),
                "options.avoidance");
  ExpectInvalid(with([](v1::SolveOptions* o) { o->set_tolerance(-0.1); }), "options.tolerance");
  ExpectInvalid(with([](v1::SolveOptions* o) { o->set_tolerance(kNaN); }), "options.tolerance");
  ExpectInvalid(with([](v1::SolveOptions* o) { o->set_preset(static_cast<v1::SearchPreset>(9)); }),
                "options.preset");
  ExpectInvalid(
      with([](v1::SolveOptions* o) { o->set_search_mode(static_cast<v1::SearchMode>(9)); }),
      "options.search_mode");
  ExpectInvalid(with([](v1::SolveOptions* o) { o->set_beam_width(0); }), "options.beam_width");
  ExpectRejected(with([](v1::SolveOptions* o) { o->set_beam_width(1025); }),
                 grpc::StatusCode::RESOURCE_EXHAUSTED, "options.beam_width");
  ExpectInvalid(with([](v1::SolveOptions* o) { o->set_node_budget(-1); }), "options.node_budget");
  ExpectInvalid(with([](v1::SolveOptions* o) { o->set_ordered_nodes(-1); }),
                "options.ordered_nodes");
  ExpectInvalid(with([](v1::SolveOptions* o) { o->set_time_budget_ms(0.0); }),
                "options.time_budget_ms");
  ExpectRejected(with([](v1::SolveOptions* o) { o->set_time_budget_ms(1001.0); }),
                 grpc::StatusCode::RESOURCE_EXHAUSTED, "options.time_budget_ms");
}

TEST(RequestValidation, ExplicitParametersOverrideThePreset) {
  v1::SolveOptions options;
  options.set_preset(v1::SEARCH_PRESET_FAST);
  options.set_search_mode(v1::SEARCH_MODE_BEAM);
  options.set_beam_width(7);
  options.set_time_budget_ms(5.0);
  SearchOptions search;
  bool outside = true;
  ASSERT_TRUE(ToSearchOptions(options, {}, &search, &outside).ok());
  EXPECT_EQ(search.mode, SearchMode::kBeam);
  EXPECT_EQ(search.beam_width, 7);
  EXPECT_EQ(search.time_budget, std::chrono::milliseconds(5));
  EXPECT_FALSE(outside);
  RequestLimits limits;
  limits.default_preset = SearchPreset::kExact;
  ASSERT_TRUE(ToSearchOptions(v1::SolveOptions{}, limits, &search, &outside).ok());
  EXPECT_EQ(search.mode, PresetOptions(SearchPreset::kExact).mode);
}

TEST(RequestValidation, Grid) {
  const RequestLimits limits;
  OccupancyGrid out;
  auto check = [&](auto set, const std::string& field, grpc::StatusCode code) {
    v1::OccupancyGrid grid = SmallGrid();
    set(&grid);
    ExpectRejected(ToGrid(grid, "grid", limits, false, &out), code, field);
  };
  constexpr auto kInvalid = grpc::StatusCode::INVALID_ARGUMENT;
  check([](v1::OccupancyGrid* g) { g->mutable_origin()->set_x(kNaN); }, "grid.origin.x", kInvalid);
  check([](v1::OccupancyGrid* g) { g->mutable_origin()->set_y(kInf); }, "grid.origin.y", kInvalid);
  check([](v1::OccupancyGrid* g) { g->set_resolution(kNaN); }, "grid.resolution", kInvalid);
  check([](v1::OccupancyGrid* g) { g->set_resolution(0.0); }, "grid.resolution", kInvalid);
  check([](v1::OccupancyGrid* g) { g->set_cells("abc"); }, "grid.cells", kInvalid);
  check([](v1::OccupancyGrid* g) { g->set_yaw(kNaN); }, "grid.yaw", kInvalid);
  check([](v1::OccupancyGrid* g) { g->set_yaw(-kInf); }, "grid.yaw", kInvalid);
  check(
      [](v1::OccupancyGrid* g) {
        g->mutable_origin()->set_x(1e308);
        g->set_resolution(1e307);
      },
      "grid", kInvalid);
  check(
      [](v1::OccupancyGrid* g) {
        g->set_width(1 << 13);
        g->set_height(1 << 12);
      },
      "grid", grpc::StatusCode::RESOURCE_EXHAUSTED);
  check([](v1::OccupancyGrid* g) { g->set_resolution(1e-6); }, "grid.resolution",
        grpc::StatusCode::RESOURCE_EXHAUSTED);
}

TEST(RequestValidation, MapId) {
  Digest id{};
  ExpectInvalid(ToMapId("abc", "map_id", &id), "map_id");
  ExpectInvalid(ToMapId(std::string(64, 'A'), "map_id", &id), "map_id");
  ASSERT_TRUE(ToMapId(std::string(64, 'f'), "map_id", &id).ok());
  EXPECT_EQ(id[0], 0xff);
  v1::SolveRequest request = ValidRequest();
  request.set_map_id("xyz");
  ExpectInvalid(Solve(request), "map_id");
}

TEST(RequestValidation, Batch) {
  RequestLimits limits;
  limits.max_batch = 3;
  BatchQuery query;
  v1::SolveBatchRequest request;
  ExpectInvalid(ToBatchQuery(request, limits, &query), "targets");
  for (int k = 0; k < 3; ++k) *request.add_targets() = ValidRequest().target();
  ASSERT_TRUE(ToBatchQuery(request, limits, &query).ok());
  EXPECT_EQ(query.targets.size(), 3u);
  request.mutable_targets(1)->set_y(kNaN);
  ExpectInvalid(ToBatchQuery(request, limits, &query), "targets[1].y");
  *request.add_targets() = ValidRequest().target();
  const grpc::Status over = ToBatchQuery(request, limits, &query);
  ExpectRejected(over, grpc::StatusCode::RESOURCE_EXHAUSTED, "targets");
  EXPECT_EQ(ParseErrorDetails(over).metadata.at("limit"), "3");
}

TEST(RequestValidation, PresentConfigurationAndObjective) {
  v1::SolveRequest request = ValidRequest();
  for (int s : {0, 2, 4}) request.add_current_states(s);
  request.mutable_options()->set_objective(v1::OBJECTIVE_FEWEST_SWITCHES);
  SolveQuery query;
  ASSERT_TRUE(ToSolveQuery(request, {}, &query).ok());
  EXPECT_EQ(query.current_states, (std::vector<int>{0, 2, 4}));
  EXPECT_TRUE(query.fewest_switches);

  v1::SolveRequest none = ValidRequest();
  none.mutable_options()->set_objective(v1::OBJECTIVE_FEWEST_SWITCHES);
  ExpectInvalid(Solve(none), "current_states");
  v1::SolveRequest unknown = ValidRequest();
  unknown.mutable_options()->set_objective(static_cast<v1::Objective>(7));
  ExpectInvalid(Solve(unknown), "options.objective");
  v1::SolveBatchRequest batch;
  batch.add_targets()->set_x(3.0);
  batch.mutable_options()->set_objective(v1::OBJECTIVE_FEWEST_SWITCHES);
  BatchQuery batch_query;
  ExpectInvalid(ToBatchQuery(batch, {}, &batch_query), "current_states");
  batch.add_current_states(1);
  EXPECT_TRUE(ToBatchQuery(batch, {}, &batch_query).ok());
  EXPECT_EQ(batch_query.current_states, (std::vector<int>{1}));
}

TEST(RequestValidation, PresentConfigurationAgainstTheManipulator) {
  const Manipulator arm = MakePaperManipulator(3);
  EXPECT_TRUE(CheckCurrentStates(std::vector<int>{}, arm).ok());
  EXPECT_TRUE(CheckCurrentStates(std::vector<int>{0, 4, 2}, arm).ok());
  ExpectInvalid(CheckCurrentStates(std::vector<int>{0, 4}, arm), "current_states");
  ExpectInvalid(CheckCurrentStates(std::vector<int>{0, 5, 2}, arm), "current_states[1]");
  ExpectInvalid(CheckCurrentStates(std::vector<int>{0, 1, -1}, arm), "current_states[2]");
}

TEST(RequestValidation, UploadedGridIsRequired) {
  OccupancyGrid grid;
  v1::PutObstacleMapRequest request;
  ExpectInvalid(ToUploadedGrid(request, {}, &grid), "grid");
  *request.mutable_grid() = SmallGrid();
  ASSERT_TRUE(ToUploadedGrid(request, {}, &grid).ok());
  EXPECT_FALSE(grid.outside_occupied());
}

}  // namespace
}  // namespace densik::wire
